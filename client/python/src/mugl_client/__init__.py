"""mugl_client: the Python client of mugl-serve.

Client / AsyncClient (generation, timelines of action segments
(Client.timeline -> Timeline), the models and versions a server
serves: list_models(), model= / model_version= on every model call),
AdminClient (checkpoint swaps), Motion
(numpy arrays), typed errors, and the JSON/NPZ/SMPL-X writers of
mugl-client's layouts. `mugl_client.torch` (needs PyTorch) has
MotionStream, a DataLoader dataset of synthetic motions. See
docs/python.md.
"""
from ._version import __version__
from .admin import AdminClient
from .aio import AsyncClient
from .client import Client
from .errors import (CancelledError, DeadlineExceededError,
                     FailedPreconditionError, InternalError,
                     InvalidArgumentError, MalformedMotionError, MuglError,
                     NotFoundError, PermissionDeniedError,
                     ResourceExhaustedError, UnauthenticatedError,
                     UnavailableError, UnimplementedError)
from .export import write_json, write_npz
from .model_info import Action, ModelInfo
from .models import ModelList, ModelStatus, ModelVersionStatus
from .motion import Motion
from .smplx import write_smplx
from .timeline import Timeline, TimelineSegment

__all__ = [
    "__version__", "Client", "AsyncClient", "AdminClient", "Motion",
    "Timeline", "TimelineSegment",
    "ModelInfo", "Action", "ModelList", "ModelStatus", "ModelVersionStatus",
    "write_json", "write_npz", "write_smplx", "MuglError",
    "CancelledError", "DeadlineExceededError", "FailedPreconditionError",
    "InternalError", "InvalidArgumentError", "MalformedMotionError",
    "NotFoundError", "PermissionDeniedError", "ResourceExhaustedError",
    "UnauthenticatedError", "UnavailableError", "UnimplementedError",
]
