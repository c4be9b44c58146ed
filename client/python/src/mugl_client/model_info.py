"""`Action` and `ModelInfo`: the server's ListActions and GetModelInfo
answers as plain Python values (numpy arrays for the skeleton).

Immutable values; safe to share between threads.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from ._proto import motion_pb2


@dataclasses.dataclass(frozen=True)
class Action:
    id: int
    name: str
    num_people: int
    ntu_action: int  # A001 is 1; 0 if the model does not record it

    @classmethod
    def from_proto(cls, message: motion_pb2.Action) -> "Action":
        return cls(message.id, message.name, message.num_people,
                   message.ntu_action)


@dataclasses.dataclass(frozen=True)
class Provenance:
    kind: str  # "imported", "trained" or "random"
    source_file: str
    source_sha256: str
    details_json: str
    created_utc: str


@dataclasses.dataclass(frozen=True)
class ArchitectureSizes:
    num_classes: int
    num_people: int
    num_joints: int
    num_frames: int
    latent_dim: int
    num_components: int


@dataclasses.dataclass(frozen=True, eq=False)
class ModelInfo:
    model_version: str
    content_sha256: str
    provenance: Provenance
    sizes: ArchitectureSizes
    fps: float
    length_threshold: float
    num_viewpoints: int
    joint_names: tuple[str, ...]
    parents: np.ndarray    # (J,) int32, parents[0] = -1
    rest_pose: np.ndarray  # (J, 3) float32, metres, camera frame
    actions: tuple[Action, ...]
    checkpoint_path: str
    loaded_utc: str
    # Its name on the server, the integer version it is served as, and the
    # labels that name that version now (sorted).
    model: str = ""
    version: int = 0
    labels: tuple[str, ...] = ()

    @classmethod
    def from_proto(cls, m: motion_pb2.ModelInfo) -> "ModelInfo":
        p, s = m.provenance, m.sizes
        joints = len(m.parents)
        return cls(
            model_version=m.model_version,
            content_sha256=m.content_sha256,
            provenance=Provenance(p.kind, p.source_file, p.source_sha256,
                                  p.details_json, p.created_utc),
            sizes=ArchitectureSizes(s.num_classes, s.num_people, s.num_joints,
                                    s.num_frames, s.latent_dim,
                                    s.num_components),
            fps=float(np.float32(m.fps)),
            length_threshold=float(np.float32(m.length_threshold)),
            num_viewpoints=m.num_viewpoints,
            joint_names=tuple(m.joint_names),
            parents=np.array(m.parents, dtype=np.int32),
            rest_pose=np.array(m.rest_pose, dtype=np.float32).reshape(
                joints, 3),
            actions=tuple(Action.from_proto(a) for a in m.actions),
            checkpoint_path=m.checkpoint_path,
            loaded_utc=m.loaded_utc,
            model=m.model,
            version=m.version,
            labels=tuple(m.labels),
        )

    def class_name(self, class_id: int) -> str:
        """The class's name, or "class_<id>" (as the exporters write it)."""
        if 0 <= class_id < len(self.actions):
            return self.actions[class_id].name
        return f"class_{class_id}"
