"""Building a mugl.v1.GenerateRequest from generate()'s arguments (and a
GenerateTimelineRequest from timeline()'s), and the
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
    _action_into(request, action, "action")
    return request


def _action_into(message, action, where: str) -> None:
    """Sets the oneof action of `message` (a GenerateRequest or a
    TimelineSegment) from a class id or name."""
    if isinstance(action, bool) or not isinstance(action, (int, str)):
        if hasattr(action, "__index__") and not isinstance(action, bool):
            action = int(action)  # numpy integers
        else:
            raise TypeError(f"{where}: a class id (int) or name (str), not "
                            f"{type(action).__name__}")
    if isinstance(action, str):
        message.class_name = action
    else:
        message.class_id = action


def _duration(value, where: str, kind):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        if hasattr(value, "__index__") or hasattr(value, "__float__"):
            return kind(value)  # numpy scalars
        raise TypeError(f"{where}: a number, not {type(value).__name__}")
    return kind(value)


SEGMENT_KEYS = frozenset({"class", "seconds", "frames"})


def timeline_segment(item, index: int) -> "motion_pb2.TimelineSegment":
    """One TimelineSegment from a timeline() segment: a class id or name, a
    (class, seconds) tuple (seconds None: the clip's own length), or a dict
    {"class": ..., "seconds": ...} / {"class": ..., "frames": ...}. Only the
    shape is checked here; the server checks the values (its message names
    the segment)."""
    where = f"segments[{index}]"
    segment = motion_pb2.TimelineSegment()
    seconds = frames = None
    if isinstance(item, dict):
        unknown = sorted(set(map(str, item)) - SEGMENT_KEYS)
        if unknown:
            raise ValueError(f"{where}: unknown key {unknown[0]!r} (a "
                             "segment has \"class\" and \"seconds\" or "
                             "\"frames\")")
        if "class" not in item:
            raise ValueError(f"{where}: no \"class\"")
        action = item["class"]
        seconds, frames = item.get("seconds"), item.get("frames")
        if seconds is not None and frames is not None:
            raise ValueError(f"{where}: \"seconds\" and \"frames\" are both "
                             "set; give one")
    elif isinstance(item, (tuple, list)):
        if len(item) != 2:
            raise ValueError(f"{where}: a (class, seconds) pair, not "
                             f"{len(item)} items")
        action, seconds = item
    else:
        action = item
    _action_into(segment, action, f"{where}.class")
    # proto3 cannot tell a 0 from an unset field (which means the clip's own
    # length), so a 0 is refused here rather than silently changing meaning;
    # other values are the server's to check.
    if seconds is not None:
        segment.seconds = _duration(seconds, f"{where}.seconds", float)
        if segment.seconds == 0:
            raise ValueError(f"{where}.seconds: 0 is not positive (None or "
                             "no seconds: the clip's own length)")
    if frames is not None:
        segment.frames = _duration(frames, f"{where}.frames", int)
        if segment.frames == 0:
            raise ValueError(f"{where}.frames: 0 is not positive")
    return segment


def timeline_request(segments, seed: int = 0, viewpoint: int = 0,
                     frame: str = "camera", upsample: bool = False,
                     rotations: bool = True, model: str | None = None,
                     model_version=None
                     ) -> motion_pb2.GenerateTimelineRequest:
    """A GenerateTimelineRequest from timeline()'s arguments."""
    if frame not in FRAMES:
        raise ValueError(f"frame: {frame!r} is not one of "
                         f"{', '.join(sorted(FRAMES))}")
    if isinstance(segments, (str, bytes, dict)) or not hasattr(
            segments, "__iter__"):
        raise TypeError("segments: a list of segments (a class, a (class, "
                        "seconds) pair or a dict each)")
    request = motion_pb2.GenerateTimelineRequest(
        seed=int(seed), viewpoint=int(viewpoint), frame=FRAMES[frame],
        upsample=bool(upsample), include_rotations=bool(rotations))
    request.model, request.model_version = selector(model, model_version)
    for i, item in enumerate(segments):
        request.segments.append(timeline_segment(item, i))
    return request
