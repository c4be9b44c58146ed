"""Building a mugl.v1.GenerateRequest from generate()'s arguments, and the
model selectors (model=, model_version=) every model call takes. Pure
functions; thread-safe. Range checks are the server's (its messages name the
field); only types and the frame's name are checked here."""
from __future__ import annotations

from ._proto import motion_pb2

# Frame names generate() accepts -> proto values ("y-up" as in mugl-client).
FRAMES = {
    "camera": motion_pb2.COORDINATE_FRAME_CAMERA,
    "y_up_centered": motion_pb2.COORDINATE_FRAME_Y_UP_CENTERED,
    "y-up": motion_pb2.COORDINATE_FRAME_Y_UP_CENTERED,
    "y_up": motion_pb2.COORDINATE_FRAME_Y_UP_CENTERED,
}


def selector(model: str | None, model_version) -> tuple[str, str]:
    """(model, model_version) as the request fields want them: None is ""
    (the server's default); a version may be given as an int (pins it) or a
    str (a number pins it, a label such as "canary" names one)."""
    if model is None:
        model = ""
    if not isinstance(model, str):
        raise TypeError(f"model: a name (str), not {type(model).__name__}")
    if model_version is None:
        model_version = ""
    elif isinstance(model_version, bool):
        raise TypeError("model_version: a version number or a label, not "
                        "bool")
    elif hasattr(model_version, "__index__"):
        model_version = str(int(model_version))
    elif not isinstance(model_version, str):
        raise TypeError("model_version: a version number (int or str) or a "
                        f"label (str), not {type(model_version).__name__}")
    return model, model_version


def generate_request(action, count: int = 1, seed: int = 0,
                     viewpoint: int = 0, frame: str = "camera",
                     upsample: bool = False,
                     rotations: bool = False, model: str | None = None,
                     model_version=None) -> motion_pb2.GenerateRequest:
    """`action` is a class id (int) or name (str, matched by the server
    case-insensitively); `model` / `model_version` as selector()."""
    if frame not in FRAMES:
        raise ValueError(f"frame: {frame!r} is not one of "
                         f"{', '.join(sorted(FRAMES))}")
    request = motion_pb2.GenerateRequest(
        count=int(count), seed=int(seed), viewpoint=int(viewpoint),
        frame=FRAMES[frame], upsample=bool(upsample),
        include_rotations=bool(rotations))
    request.model, request.model_version = selector(model, model_version)
    if isinstance(action, bool) or not isinstance(action, (int, str)):
        if hasattr(action, "__index__") and not isinstance(action, bool):
            action = int(action)  # numpy integers
        else:
            raise TypeError("action: a class id (int) or name (str), not "
                            f"{type(action).__name__}")
    if isinstance(action, str):
        request.class_name = action
    else:
        request.class_id = action
    return request
