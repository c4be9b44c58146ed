"""`ModelList`, `ModelStatus`, `ModelVersionStatus`: the server's ListModels
answer (every model it knows, each with its versions, their states and
labels, and the defaults an unpinned call gets) as plain Python values.

Immutable values; safe to share between threads.
"""
from __future__ import annotations

import dataclasses

from ._proto import motion_pb2

_STATE_PREFIX = "MODEL_VERSION_STATE_"


def state_name(state: int) -> str:
    """"LOADING", "AVAILABLE", "UNLOADING", "FAILED" (or "UNSPECIFIED")."""
    try:
        name = motion_pb2.ModelVersionState.Name(state)
    except ValueError:
        return f"STATE_{state}"
    return name[len(_STATE_PREFIX):] if name.startswith(_STATE_PREFIX) \
        else name


@dataclasses.dataclass(frozen=True)
class ModelVersionStatus:
    version: int
    state: str  # "LOADING", "AVAILABLE", "UNLOADING" or "FAILED"
    error: str  # why it failed (FAILED only)
    model_version: str  # the checkpoint's own version, once read
    content_sha256: str
    checkpoint_path: str
    labels: tuple[str, ...]  # the labels that name it now, sorted

    @property
    def available(self) -> bool:
        return self.state == "AVAILABLE"

    @classmethod
    def from_proto(cls, m: motion_pb2.ModelVersionStatus
                   ) -> "ModelVersionStatus":
        return cls(m.version, state_name(m.state), m.error, m.model_version,
                   m.content_sha256, m.checkpoint_path, tuple(m.labels))


@dataclasses.dataclass(frozen=True)
class ModelStatus:
    name: str
    versions: tuple[ModelVersionStatus, ...]  # increasing version
    labels: dict[str, int]  # label -> version, as served now
    pending_labels: dict[str, int]  # labels whose version is not served yet
    default_version: int  # what a call without model_version gets; 0: none

    def version(self, number: int) -> ModelVersionStatus | None:
        """The status of version `number`, or None."""
        for status in self.versions:
            if status.version == number:
                return status
        return None

    @classmethod
    def from_proto(cls, m: motion_pb2.ModelStatus) -> "ModelStatus":
        return cls(m.name,
                   tuple(ModelVersionStatus.from_proto(v) for v in m.versions),
                   dict(sorted(m.labels.items())),
                   dict(sorted(m.pending_labels.items())), m.default_version)


@dataclasses.dataclass(frozen=True)
class ModelList:
    models: tuple[ModelStatus, ...]  # by name
    default_model: str  # what a call without model gets; "" if none

    def model(self, name: str) -> ModelStatus | None:
        """The model called `name`, or None."""
        for status in self.models:
            if status.name == name:
                return status
        return None

    @classmethod
    def from_proto(cls, m: motion_pb2.ListModelsResponse) -> "ModelList":
        return cls(tuple(ModelStatus.from_proto(s) for s in m.models),
                   m.default_model)
