"""Typed exceptions for failed calls to mugl-server.

Every failed RPC raises a subclass of `MuglError` chosen by its gRPC status
code (e.g. `InvalidArgumentError` for an unknown class), carrying the code and
the server's own message, which names the offending request field first
(proto/mugl/v1/motion.proto lists which code each method returns).
Stateless; safe to use from any thread.
"""
from __future__ import annotations

import grpc


class MuglError(Exception):
    """A call failed. `code` is the grpc.StatusCode, `message` the server's
    message (or gRPC's, when the server was never reached)."""

    code: grpc.StatusCode = grpc.StatusCode.UNKNOWN

    def __init__(self, message: str, code: grpc.StatusCode | None = None):
        super().__init__(message)
        self.message = message
        if code is not None:
            self.code = code

    def __str__(self) -> str:
        return f"{self.code.name}: {self.message}"


class CancelledError(MuglError):
    code = grpc.StatusCode.CANCELLED


class InvalidArgumentError(MuglError):
    code = grpc.StatusCode.INVALID_ARGUMENT


class DeadlineExceededError(MuglError):
    code = grpc.StatusCode.DEADLINE_EXCEEDED


class NotFoundError(MuglError):
    code = grpc.StatusCode.NOT_FOUND


class PermissionDeniedError(MuglError):
    code = grpc.StatusCode.PERMISSION_DENIED


class ResourceExhaustedError(MuglError):
    code = grpc.StatusCode.RESOURCE_EXHAUSTED


class FailedPreconditionError(MuglError):
    code = grpc.StatusCode.FAILED_PRECONDITION


class UnimplementedError(MuglError):
    code = grpc.StatusCode.UNIMPLEMENTED


class InternalError(MuglError):
    code = grpc.StatusCode.INTERNAL


class UnavailableError(MuglError):
    code = grpc.StatusCode.UNAVAILABLE


class UnauthenticatedError(MuglError):
    code = grpc.StatusCode.UNAUTHENTICATED


class MalformedMotionError(MuglError):
    """The server sent a Motion whose arrays do not match its sizes."""

    code = grpc.StatusCode.DATA_LOSS


_BY_CODE = {
    cls.code: cls
    for cls in (CancelledError, InvalidArgumentError, DeadlineExceededError,
                NotFoundError, PermissionDeniedError, ResourceExhaustedError,
                FailedPreconditionError, UnimplementedError, InternalError,
                UnavailableError, UnauthenticatedError)
}

# The codes `retries=` retries (with backoff): the server's queue was full,
# or it could not be reached or was draining.
RETRYABLE_CODES = frozenset(
    {grpc.StatusCode.RESOURCE_EXHAUSTED, grpc.StatusCode.UNAVAILABLE})


def error_from_rpc(error: grpc.RpcError) -> MuglError:
    """The typed exception for a failed call (grpc.RpcError or
    grpc.aio.AioRpcError)."""
    code = error.code() if hasattr(error, "code") else grpc.StatusCode.UNKNOWN
    details = error.details() if hasattr(error, "details") else None
    cls = _BY_CODE.get(code, MuglError)
    return cls(details or str(code), code)
