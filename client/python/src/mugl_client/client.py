"""`Client`: the blocking client of mugl-server's MotionGenerator service.

    with mugl_client.Client("127.0.0.1:50051") as client:
        for motion in client.generate("hugging", count=4, seed=7):
            print(motion.index, motion.joints.shape)

A Client owns one gRPC channel. Its methods may be called from several
threads at once (gRPC channels are thread-safe); a generate() iterator
belongs to the thread consuming it. Across processes (e.g. DataLoader
workers) make one Client per process: a channel must not cross a fork.
"""
from __future__ import annotations

import time
from typing import Iterator

import grpc

from . import _channel, _request, _retry
from ._proto import motion_pb2, motion_pb2_grpc
from .errors import RETRYABLE_CODES, error_from_rpc
from .model_info import Action, ModelInfo
from .models import ModelList
from .motion import Motion
from .timeline import Timeline, assemble_timeline

GENERATE_METHOD = "/mugl.v1.MotionGenerator/Generate"
TIMELINE_METHOD = "/mugl.v1.MotionGenerator/GenerateTimeline"


class Client:
    """`target` is host:port. `tls_root_certs`: None for plaintext, else the
    PEM roots to trust (bytes, or a file's path). `timeout_s`: the deadline
    of each call (for generate(), of the whole stream), None for none.
    `retries`: how many times a call failing RESOURCE_EXHAUSTED or
    UNAVAILABLE is retried, with exponential backoff (0: never)."""

    def __init__(self, target: str, *, tls_root_certs=None,
                 timeout_s: float | None = None, retries: int = 0):
        if retries < 0:
            raise ValueError("retries: must be >= 0")
        self.target = target
        self.timeout_s = timeout_s
        self.retries = int(retries)
        self._channel = _channel.sync_channel(target, tls_root_certs)
        self._stub = motion_pb2_grpc.MotionGeneratorStub(self._channel)
        # Generate's replies as bytes: Motion.from_bytes reads their float
        # arrays straight from the wire bytes.
        self._generate = self._channel.unary_stream(
            GENERATE_METHOD,
            request_serializer=motion_pb2.GenerateRequest.SerializeToString,
            response_deserializer=None)
        self._timeline = self._channel.unary_stream(
            TIMELINE_METHOD,
            request_serializer=(
                motion_pb2.GenerateTimelineRequest.SerializeToString),
            response_deserializer=None)

    # -- lifetime --
    def close(self) -> None:
        self._channel.close()

    def __enter__(self) -> "Client":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # -- calls --
    def _unary(self, method, request):
        return _retry.call_with_retries(
            lambda: method(request, timeout=self.timeout_s), self.retries)

    def actions(self, *, model: str | None = None,
                model_version=None) -> list[Action]:
        """The model's action classes, in id order. `model` and
        `model_version` pick the model version (default: the server's
        default model and that model's default version; a number or int
        pins a version, a label such as "canary" names one); one the server
        does not serve raises NotFoundError."""
        name, version = _request.selector(model, model_version)
        response = self._unary(
            self._stub.ListActions,
            motion_pb2.ListActionsRequest(model=name, model_version=version))
        return [Action.from_proto(a) for a in response.actions]

    def model_info(self, *, model: str | None = None,
                   model_version=None) -> ModelInfo:
        """What a model version is (name, version, labels, checksum,
        skeleton, classes...); `model` / `model_version` as actions()."""
        name, version = _request.selector(model, model_version)
        return ModelInfo.from_proto(self._unary(
            self._stub.GetModelInfo,
            motion_pb2.GetModelInfoRequest(model=name, model_version=version)))

    def list_models(self) -> ModelList:
        """Every model the server knows, with its versions (their states,
        labels, checkpoints) and the defaults an unpinned call gets."""
        return ModelList.from_proto(self._unary(
            self._stub.ListModels, motion_pb2.ListModelsRequest()))

    def generate(self, action, count: int = 1, seed: int = 0,
                 viewpoint: int = 0, frame: str = "camera",
                 upsample: bool = False, rotations: bool = False, *,
                 model: str | None = None,
                 model_version=None) -> Iterator[Motion]:
        """Yields `count` Motions of class `action` (an id or a name) as they
        stream in, in index order. Motion i is a function of (model, class,
        viewpoint, seed, i, options); seed 0 lets the server pick one (every
        Motion.seed says which). With retries, a call that fails retryably
        part-way is sent again with the seed pinned and resumes after the
        last motion received, so no motion is yielded twice. Raises a
        MuglError subclass (errors.py) when the call fails (NotFoundError
        for a model or version the server does not serve: `model` and
        `model_version` as actions(); every Motion's .model and .version say
        which served it). Closing the iterator early cancels the call."""
        request = _request.generate_request(action, count, seed, viewpoint,
                                            frame, upsample, rotations,
                                            model, model_version)
        return self._generate_stream(request)

    def _generate_stream(self, request) -> Iterator[Motion]:
        received = 0  # motions 0 .. received - 1 have been yielded
        attempt = 0
        while True:
            call = self._generate(request, timeout=self.timeout_s)
            try:
                for data in call:
                    motion = Motion.from_bytes(data)
                    if motion.index < received:
                        continue  # a resumed call repeats the first ones
                    request.seed = motion.seed  # pin a server-picked seed
                    received = motion.index + 1
                    yield motion
                return
            except grpc.RpcError as e:
                error = error_from_rpc(e)
                if error.code not in RETRYABLE_CODES or attempt >= self.retries:
                    raise error from None
            finally:
                call.cancel()  # no-op when the call has finished
            time.sleep(_retry.backoff_s(attempt))
            attempt += 1

    def timeline(self, segments, seed: int = 0, viewpoint: int = 0,
                 frame: str = "camera", upsample: bool = False,
                 rotations: bool = True, *, model: str | None = None,
                 model_version=None, timeout=...) -> Timeline:
        """One continuous motion of action segments (docs/timelines.md), as
        a Timeline: `.motion` (every frame), `.segments` (each segment's
        class and frame range), `.fps`. `segments` is a list of items, each
        a class id or name, a (class, seconds) pair (seconds None: the
        clip's own length) or a dict {"class": ..., "seconds": ...} or
        {"class": ..., "frames": ...} (output frames). The other arguments
        as generate()'s; `timeout` is the call's deadline in seconds (the
        default: the client's timeout_s; None: none). Calls GenerateTimeline
        and concatenates its parts (MalformedMotionError if they do not fit
        together). Raises the MuglError of the call's status, e.g.
        InvalidArgumentError with the server's message naming the segment
        ("segments[1].class_name: unknown class ..."). With retries, a
        retryable failure sends the request again (with the seed pinned
        once the server has picked one)."""
        request = _request.timeline_request(segments, seed, viewpoint, frame,
                                            upsample, rotations, model,
                                            model_version)
        timeout = self.timeout_s if timeout is ... else timeout
        attempt = 0
        while True:
            call = self._timeline(request, timeout=timeout)
            received = []
            try:
                for data in call:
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
                call.cancel()  # no-op when the call has finished
            time.sleep(_retry.backoff_s(attempt))
            attempt += 1
