"""`Timeline`: one long motion made of action segments (docs/timelines.md),
as Client.timeline() returns it: the whole `Motion` (every frame) and where
each segment landed in it.

The server streams a timeline in TimelineParts of at most 256 frames (the
first carries the segments' ranges and the total frame count);
`assemble_timeline` checks the parts and concatenates them. The writers are
the package's (JSON, NPZ, SMPL-X), with the files named
`timeline_seed<seed>` as the server's `POST /v1/timelines:generate?format=`
names them. A Timeline is a plain value; it is not shared between threads by
this package.
"""
from __future__ import annotations

import dataclasses
import os
from typing import TYPE_CHECKING, Iterable

import numpy as np

from ._proto import motion_pb2
from .errors import MalformedMotionError
from .motion import Motion

if TYPE_CHECKING:  # pragma: no cover
    from .model_info import ModelInfo


@dataclasses.dataclass(frozen=True)
class TimelineSegment:
    """Where one requested segment landed: output frames [first_frame,
    first_frame + num_frames) of Timeline.motion."""

    class_id: int
    class_name: str
    first_frame: int
    num_frames: int

    @property
    def end_frame(self) -> int:
        """One past the segment's last frame."""
        return self.first_frame + self.num_frames


@dataclasses.dataclass(eq=False)
class Timeline:
    motion: Motion
    segments: list

    @property
    def fps(self) -> float:
        return self.motion.fps

    @property
    def num_frames(self) -> int:
        return self.motion.num_frames

    @property
    def seed(self) -> int:
        """The timeline's seed (the server's pick when the request said 0)."""
        return self.motion.seed

    @property
    def duration_s(self) -> float:
        return self.motion.num_frames / self.motion.fps

    def segment_at(self, frame: int) -> TimelineSegment:
        """The segment that frame `frame` (0-based) belongs to."""
        if not 0 <= frame < self.motion.num_frames:
            raise IndexError(f"frame {frame} is outside 0 .. "
                             f"{self.motion.num_frames - 1}")
        for segment in self.segments:
            if frame < segment.end_frame:
                return segment
        raise AssertionError("the segments cover every frame")

    def file_stem(self) -> str:
        """`timeline_seed<seed>`, as the server names a timeline's files."""
        return f"timeline_seed{self.motion.seed}"

    def _target(self, path, extension: str) -> str:
        path = os.fspath(path)
        if os.path.isdir(path):
            return os.path.join(path, self.file_stem() + extension)
        return path

    def to_json(self, path, info: "ModelInfo") -> str:
        """Writes the motion as mugl.motion.v1 JSON (Motion.to_json) to
        `path`, a file or a folder to write `timeline_seed<seed>.json` into.
        Returns the path written."""
        from . import export
        return export.write_json(self.motion, self._target(path, ".json"),
                                 info)

    def to_npz(self, path, info: "ModelInfo") -> str:
        """Writes the motion as a mugl.npz.v1 archive (`timeline_seed<seed>
        .npz` in a folder). Returns the path written."""
        from . import export
        return export.write_npz([self.motion], self._target(path, ".npz"),
                                info)

    def to_smplx(self, info: "ModelInfo", up: str = "z") -> list:
        """The motion's SMPL-X parameters, one dict per person
        (Motion.to_smplx); needs a timeline generated with rotations."""
        return self.motion.to_smplx(info, up)

    def write_smplx(self, path, info: "ModelInfo", up: str = "z") -> list:
        """Writes the SMPL-X files: in a folder `timeline_seed<seed>.npz`
        (one person) or `timeline_seed<seed>_p1.npz` and `_p2.npz`; or at
        `path` as write_smplx names one motion's files. Returns the paths."""
        from . import smplx
        return smplx.write_smplx(self.motion, self._target(path, ".npz"),
                                 info, up)


def _segments(part: motion_pb2.TimelinePart) -> list:
    segments = []
    end = 0
    for i, s in enumerate(part.segments):
        if s.first_frame != end or s.num_frames < 0:
            raise MalformedMotionError(
                f"timeline: segment {i} has frames [{s.first_frame}, "
                f"{s.first_frame + s.num_frames}), expected it to start at "
                f"{end}")
        segments.append(TimelineSegment(s.class_id, s.class_name,
                                        s.first_frame, s.num_frames))
        end = s.first_frame + s.num_frames
    if end != part.total_frames:
        raise MalformedMotionError(
            f"timeline: the segments cover {end} frames of "
            f"{part.total_frames}")
    return segments


def assemble_timeline(parts: Iterable[bytes]) -> Timeline:
    """The Timeline of a GenerateTimeline stream (serialized TimelineParts,
    in order). MalformedMotionError if the parts do not fit together: the
    first must carry the segments, which must cover [0, total_frames) in
    order; each part must start where the previous ended and share the
    first's people, joints, rate, frame, seed and rotations; the parts must
    add up to total_frames."""
    first = None
    segments: list = []
    total = received = 0
    joints, trajectory, rotations = [], [], []
    for data in parts:
        part = motion_pb2.TimelinePart.FromString(data)
        if not part.HasField("motion"):
            raise MalformedMotionError(
                f"timeline: the part at frame {part.first_frame} has no "
                "motion")
        motion = Motion.from_bytes(part.motion.SerializeToString())
        if first is None:
            first = motion
            total = part.total_frames
            if total < 1 or not part.segments:
                raise MalformedMotionError(
                    f"timeline: the first part has {len(part.segments)} "
                    f"segments and a total of {total} frames")
            segments = _segments(part)
        elif part.segments or part.total_frames not in (0, total):
            raise MalformedMotionError(
                f"timeline: the part at frame {part.first_frame} has "
                f"{len(part.segments)} segments and a total of "
                f"{part.total_frames} frames (the first said {total})")
        if part.first_frame != received:
            raise MalformedMotionError(
                f"timeline: a part starts at frame {part.first_frame}, "
                f"expected {received}")
        for name in ("num_people", "num_joints", "fps", "frame", "seed",
                     "upsampled", "model_version"):
            if getattr(motion, name) != getattr(first, name):
                raise MalformedMotionError(
                    f"timeline: the part at frame {part.first_frame} has "
                    f"{name} {getattr(motion, name)!r}, the first "
                    f"{getattr(first, name)!r}")
        if (motion.rotations is None) != (first.rotations is None):
            raise MalformedMotionError(
                f"timeline: the part at frame {part.first_frame} "
                f"{'lacks' if motion.rotations is None else 'has'} rotations")
        received += motion.num_frames
        if received > total:
            raise MalformedMotionError(
                f"timeline: the parts hold more than {total} frames")
        joints.append(motion.joints)
        trajectory.append(motion.trajectory)
        if motion.rotations is not None:
            rotations.append(motion.rotations)
    if first is None:
        raise MalformedMotionError("timeline: the server sent no part")
    if received != total:
        raise MalformedMotionError(
            f"timeline: the parts hold {received} frames of {total}")
    whole = dataclasses.replace(
        first, num_frames=total,
        joints=np.concatenate(joints), trajectory=np.concatenate(trajectory),
        rotations=np.concatenate(rotations) if rotations else None)
    return Timeline(motion=whole, segments=segments)
