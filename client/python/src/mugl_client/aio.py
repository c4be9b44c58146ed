"""`AsyncClient`: the asyncio twin of Client, on grpc.aio.

    async with mugl_client.AsyncClient("127.0.0.1:50051") as client:
        async for motion in client.generate("hugging", count=4, seed=7):
            ...

Same arguments, results, errors and retries as Client. An AsyncClient
belongs to the event loop it was created on; use it from that loop only.
"""
from __future__ import annotations

import asyncio
from typing import AsyncIterator

import grpc

from . import _channel, _request, _retry
from ._proto import motion_pb2, motion_pb2_grpc
from .client import GENERATE_METHOD, TIMELINE_METHOD
from .errors import RETRYABLE_CODES, error_from_rpc
from .model_info import Action, ModelInfo
from .models import ModelList
from .motion import Motion
from .timeline import Timeline, assemble_timeline


class AsyncClient:
    def __init__(self, target: str, *, tls_root_certs=None,
                 timeout_s: float | None = None, retries: int = 0):
        if retries < 0:
            raise ValueError("retries: must be >= 0")
        self.target = target
        self.timeout_s = timeout_s
        self.retries = int(retries)
        self._channel = _channel.aio_channel(target, tls_root_certs)
        self._stub = motion_pb2_grpc.MotionGeneratorStub(self._channel)
        self._generate = self._channel.unary_stream(
            GENERATE_METHOD,
            request_serializer=motion_pb2.GenerateRequest.SerializeToString,
            response_deserializer=None)
        self._timeline = self._channel.unary_stream(
            TIMELINE_METHOD,
            request_serializer=(
                motion_pb2.GenerateTimelineRequest.SerializeToString),
            response_deserializer=None)

    async def close(self) -> None:
        await self._channel.close()

    async def __aenter__(self) -> "AsyncClient":
        return self

    async def __aexit__(self, *exc) -> None:
        await self.close()

    async def _unary(self, method, request):
        for attempt in range(self.retries + 1):
            try:
                return await method(request, timeout=self.timeout_s)
            except grpc.RpcError as e:
                error = error_from_rpc(e)
                if error.code not in RETRYABLE_CODES or attempt == self.retries:
                    raise error from None
            await asyncio.sleep(_retry.backoff_s(attempt))
        raise AssertionError("unreachable")

    async def actions(self, *, model: str | None = None,
                      model_version=None) -> list[Action]:
        name, version = _request.selector(model, model_version)
        response = await self._unary(
            self._stub.ListActions,
            motion_pb2.ListActionsRequest(model=name, model_version=version))
        return [Action.from_proto(a) for a in response.actions]

    async def model_info(self, *, model: str | None = None,
                         model_version=None) -> ModelInfo:
        name, version = _request.selector(model, model_version)
        return ModelInfo.from_proto(await self._unary(
            self._stub.GetModelInfo,
            motion_pb2.GetModelInfoRequest(model=name, model_version=version)))

    async def list_models(self) -> ModelList:
        return ModelList.from_proto(await self._unary(
            self._stub.ListModels, motion_pb2.ListModelsRequest()))

    def generate(self, action, count: int = 1, seed: int = 0,
                 viewpoint: int = 0, frame: str = "camera",
                 upsample: bool = False, rotations: bool = False, *,
                 model: str | None = None,
                 model_version=None) -> AsyncIterator[Motion]:
        """As Client.generate, as an async iterator."""
        request = _request.generate_request(action, count, seed, viewpoint,
                                            frame, upsample, rotations,
                                            model, model_version)
        return self._generate_stream(request)

    async def _generate_stream(self, request) -> AsyncIterator[Motion]:
        received = 0
        attempt = 0
        while True:
            call = self._generate(request, timeout=self.timeout_s)
            try:
                async for data in call:
                    motion = Motion.from_bytes(data)
                    if motion.index < received:
                        continue
                    request.seed = motion.seed
                    received = motion.index + 1
                    yield motion
                return
            except grpc.RpcError as e:
                error = error_from_rpc(e)
                if error.code not in RETRYABLE_CODES or attempt >= self.retries:
                    raise error from None
            finally:
                call.cancel()
            await asyncio.sleep(_retry.backoff_s(attempt))
            attempt += 1

    async def timeline(self, segments, seed: int = 0, viewpoint: int = 0,
                       frame: str = "camera", upsample: bool = False,
                       rotations: bool = True, *, model: str | None = None,
                       model_version=None, timeout=...) -> Timeline:
        """As Client.timeline, awaitable."""
        request = _request.timeline_request(segments, seed, viewpoint, frame,
                                            upsample, rotations, model,
                                            model_version)
        timeout = self.timeout_s if timeout is ... else timeout
        attempt = 0
        while True:
            call = self._timeline(request, timeout=timeout)
            received = []
            try:
                async for data in call:
                    received.append(data)
                return assemble_timeline(received)
            except grpc.RpcError as e:
                error = error_from_rpc(e)
                if error.code not in RETRYABLE_CODES or attempt >= self.retries:
                    raise error from None
                if received and request.seed == 0:
                    request.seed = motion_pb2.TimelinePart.FromString(
                        received[0]).motion.seed
            finally:
                call.cancel()
            await asyncio.sleep(_retry.backoff_s(attempt))
            attempt += 1
