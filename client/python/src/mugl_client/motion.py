"""`Motion`: one generated motion as numpy arrays plus its metadata, decoded
from the server's mugl.v1.Motion message.

Arrays are C-ordered float32, frame-major as in the proto: `joints`
(F, P, J, 3), `trajectory` (F, P, 3), `rotations` (F, P, J, 4) quaternions
(w, x, y, z) or None when not requested; F = num_frames, P = num_people
(1 or 2), J = num_joints (24). A Motion is a plain value; it is not shared
between threads by this package.
"""
from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np

from . import wire
from ._proto import motion_pb2
from .errors import MalformedMotionError

if TYPE_CHECKING:  # pragma: no cover
    from .model_info import ModelInfo

# proto CoordinateFrame values <-> the names the exporters write.
FRAME_NAMES = {
    motion_pb2.COORDINATE_FRAME_CAMERA: "camera",
    motion_pb2.COORDINATE_FRAME_Y_UP_CENTERED: "y_up_centered",
}


@dataclasses.dataclass(eq=False)
class Motion:
    index: int
    class_id: int
    class_name: str
    num_people: int
    num_frames: int
    fps: float
    num_joints: int
    frame: str  # "camera" or "y_up_centered"
    seed: int
    viewpoint: int
    upsampled: bool
    model_version: str
    joints: np.ndarray
    trajectory: np.ndarray
    rotations: np.ndarray | None = None
    # The model (its name on the server) and the integer version that
    # generated it; "" and 0 from a server without model names.
    model: str = ""
    version: int = 0

    @classmethod
    def from_bytes(cls, data: bytes) -> "Motion":
        """Decodes a serialized mugl.v1.Motion; MalformedMotionError if its
        arrays do not have the sizes its counts say."""
        message = motion_pb2.Motion.FromString(data)
        try:
            joints, trajectory, rotations = wire.float_arrays(data, message)
        except (ValueError, IndexError) as e:
            raise MalformedMotionError(f"motion {message.index}: {e}") from e
        frames, people, count = (message.num_frames, message.num_people,
                                 message.num_joints)
        if frames < 1 or people < 1 or count < 1:
            raise MalformedMotionError(
                f"motion {message.index}: {people} people, {frames} frames, "
                f"{count} joints")

        def shaped(name, values, shape):
            want = 1
            for size in shape:
                want *= size
            if values.size != want:
                raise MalformedMotionError(
                    f"motion {message.index}: {name} has {values.size} "
                    f"values where {want} belong")
            return values.reshape(shape)

        return cls(
            index=message.index,
            class_id=message.class_id,
            class_name=message.class_name,
            num_people=people,
            num_frames=frames,
            fps=float(np.float32(message.fps)),
            num_joints=count,
            frame=FRAME_NAMES.get(message.frame, "unknown"),
            seed=message.seed,
            viewpoint=message.viewpoint,
            upsampled=message.upsampled,
            model_version=message.model_version,
            joints=shaped("joints", joints, (frames, people, count, 3)),
            trajectory=shaped("trajectory", trajectory, (frames, people, 3)),
            rotations=(None if rotations.size == 0 else shaped(
                "rotations", rotations, (frames, people, count, 4))),
            model=message.model,
            version=message.version,
        )

    def file_stem(self) -> str:
        """`<class>_seed<seed>_<index>`, as mugl-client names its files."""
        from . import export
        return export.motion_file_stem(self)

    def to_json(self, path, info: "ModelInfo") -> str:
        """Writes the motion as mugl-client's JSON (docs/formats.md,
        schema mugl.motion.v1). `path` is a file, or an existing folder to
        write `<stem>.json` into; `info` is the server's model_info() (for
        the skeleton and names). Returns the path written."""
        from . import export
        return export.write_json(self, path, info)

    def to_npz(self, path, info: "ModelInfo") -> str:
        """Writes the motion as mugl-client's NPZ archive (schema
        mugl.npz.v1); see export.write_npz for several motions in one."""
        from . import export
        return export.write_npz([self], path, info)

    def to_smplx(self, info: "ModelInfo", up: str = "z") -> list:
        """The motion's SMPL-X parameters (docs/formats.md, "SMPL-X";
        schema mugl.smplx.v1): one dict of numpy arrays per person, the
        arrays of `mugl-client generate --format smplx`'s files. `up` is
        "z" (AMASS, the default) or "y" (SMPL-X's own). Needs rotations;
        `info` gives the rest pose the parameters are relative to.
        mugl_client.write_smplx writes them."""
        from . import smplx
        return smplx.smplx_arrays(self, info, up)
