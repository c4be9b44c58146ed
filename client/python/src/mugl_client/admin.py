"""`AdminClient`: the ModelAdmin service (its own port, --admin_address):
swapping the server's checkpoint, with the bearer token the server was
given (--admin_token / --admin_token_file).

    admin = mugl_client.AdminClient("127.0.0.1:50052", token_file="token")
    info = admin.load_checkpoint("/models/new.mugl")  # a path on the server

Thread-safe like Client (one channel; calls from any thread).
"""
from __future__ import annotations

import os

from . import _channel, _request, _retry
from ._proto import admin_pb2, admin_pb2_grpc, motion_pb2
from .model_info import ModelInfo

MAX_TOKEN_FILE_BYTES = 1 << 20


def read_token_file(path) -> str:
    """The token in a regular file of at most 1 MiB, whitespace stripped."""
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise ValueError(f"token_file: {path} is not a regular file")
    if os.path.getsize(path) > MAX_TOKEN_FILE_BYTES:
        raise ValueError(f"token_file: {path} is larger than 1 MiB")
    with open(path, encoding="utf-8") as f:
        token = f.read().strip()
    if not token:
        raise ValueError(f"token_file: {path} is empty")
    return token


class AdminClient:
    """`token` or `token_file` (not both): sent as "authorization: Bearer
    <token>" on every call; neither when the server has no token. Other
    arguments as Client."""

    def __init__(self, target: str, *, token: str | None = None,
                 token_file=None, tls_root_certs=None,
                 timeout_s: float | None = None, retries: int = 0):
        if token is not None and token_file is not None:
            raise ValueError("give token or token_file, not both")
        if retries < 0:
            raise ValueError("retries: must be >= 0")
        if token_file is not None:
            token = read_token_file(token_file)
        self._metadata = (() if token is None else
                          (("authorization", f"Bearer {token}"),))
        self.target = target
        self.timeout_s = timeout_s
        self.retries = int(retries)
        self._channel = _channel.sync_channel(target, tls_root_certs)
        self._stub = admin_pb2_grpc.ModelAdminStub(self._channel)

    def close(self) -> None:
        self._channel.close()

    def __enter__(self) -> "AdminClient":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _unary(self, method, request):
        return _retry.call_with_retries(
            lambda: method(request, timeout=self.timeout_s,
                           metadata=self._metadata), self.retries)

    def load_checkpoint(self, path: str, *,
                        model: str | None = None) -> ModelInfo:
        """Loads, verifies, warms up and swaps in the checkpoint at `path` on
        the server's disk as the next version of `model` (default: the
        server's default model); returns the new version's info. On any
        error the old model keeps serving."""
        name, _ = _request.selector(model, None)
        return ModelInfo.from_proto(self._unary(
            self._stub.LoadCheckpoint,
            admin_pb2.LoadCheckpointRequest(path=os.fspath(path), model=name)))

    def model_info(self, *, model: str | None = None,
                   model_version=None) -> ModelInfo:
        name, version = _request.selector(model, model_version)
        return ModelInfo.from_proto(self._unary(
            self._stub.GetModelInfo,
            motion_pb2.GetModelInfoRequest(model=name, model_version=version)))
