"""`MotionStream`: a PyTorch IterableDataset of synthetic motions streamed
from a running mugl-server, and `collate_motions` for padded batches.

    stream = MotionStream("127.0.0.1:50051", classes=["hugging", 5],
                          num_motions=10_000, base_seed=1)
    loader = torch.utils.data.DataLoader(stream, batch_size=64,
                                         num_workers=2,
                                         collate_fn=collate_motions)
    for batch in loader:
        batch["joints"]   # (B, T, 2, 24, 3) float32, zero past each length
        batch["lengths"]  # (B,) int64 valid frames
        batch["class_id"] # (B,) int64

The stream is a fixed sequence of requests: request k asks for
`motions_per_request` motions (fewer for the last) of class
classes[k % len(classes)] with seed base_seed + k, so every motion is
identified by a distinct (seed, index) pair and the same base_seed always
gives the same motions. DataLoader worker w of W sends requests
k = w, w + W, w + 2W, ...: the workers' (seed, index) ranges are disjoint, no
motion is ever duplicated, and together they cover the whole sequence. Each
worker opens its own channel (in __iter__, after the fork).

`MotionLoader(stream, batch_size, num_workers=2)` is such a DataLoader that
gives the same batches faster: its workers send compact, unpadded numpy
arrays through the DataLoader's pipe (`pack_motions`) and the batch is padded
in the training process (`unpack_motions`), instead of padded tensors through
shared memory, whose fresh pages every batch must fault in on both sides
(docs/python.md, "Throughput").

Needs PyTorch (Debian: python3-torch); the rest of mugl_client does not.
A MotionStream is a description, safe to pickle into workers; each iterator
belongs to the worker iterating it.
"""
from __future__ import annotations

import copy
import itertools
from typing import Iterator, Sequence

import numpy as np

try:
    import torch as _torch
    from torch.utils.data import IterableDataset, get_worker_info
except ImportError as e:  # pragma: no cover - depends on the machine
    raise ImportError("mugl_client.torch needs PyTorch (Debian: apt-get "
                      "install python3-torch)") from e

from . import _request
from .client import Client

NATIVE_MAX_FRAMES = 64  # the published model's longest motion


def max_frames_for(upsample: bool, native: int = NATIVE_MAX_FRAMES) -> int:
    """Frames of the longest motion: native, or 4 * (native - 1) + 1."""
    return 4 * (native - 1) + 1 if upsample else native


class MotionStream(IterableDataset):
    """Yields one dict per motion: "joints" (T, 2, J, 3) and "trajectory"
    (T, 2, 3) float32 tensors zero-padded to T = max_frames frames and 2
    people, "rotations" (T, 2, J, 4) when `rotations`, and the ints
    "length", "num_people", "class_id", "seed", "index".

    `classes`: ids or names, cycled over requests. `num_motions`: motions in
    the whole stream (over all workers), None for an endless stream.
    `base_seed` >= 1. Longer motions than `max_frames` are an error (the
    default fits every motion of the published model). With padded=False
    the arrays are the motion's own numpy arrays, (F, P, J, 3) etc., as
    pack_motions (MotionLoader) wants them. `model` / `model_version` pin
    the model version every request uses (a training set should not change
    model mid-stream: pin a number). Other arguments as
    Client.generate and Client (`retries` defaults to 2 here: a training job
    should ride out a full queue)."""

    def __init__(self, target: str, classes: Sequence, *,
                 num_motions: int | None = None, base_seed: int = 1,
                 motions_per_request: int = 256, viewpoint: int = 0,
                 frame: str = "camera", upsample: bool = False,
                 rotations: bool = False, max_frames: int | None = None,
                 padded: bool = True, tls_root_certs=None,
                 timeout_s: float | None = 60.0, retries: int = 2,
                 model: str | None = None, model_version=None):
        super().__init__()
        if not classes:
            raise ValueError("classes: give at least one class")
        if base_seed < 1:
            raise ValueError("base_seed: must be >= 1 (0 would let the "
                             "server pick, which is not reproducible)")
        if motions_per_request < 1:
            raise ValueError("motions_per_request: must be >= 1")
        if num_motions is not None and num_motions < 0:
            raise ValueError("num_motions: must be >= 0")
        self.target = target
        self.classes = list(classes)
        self.num_motions = num_motions
        self.base_seed = int(base_seed)
        self.motions_per_request = int(motions_per_request)
        self.viewpoint = viewpoint
        self.frame = frame
        self.upsample = upsample
        self.rotations = rotations
        self.max_frames = max_frames or max_frames_for(upsample)
        self.padded = padded
        self.tls_root_certs = tls_root_certs
        self.timeout_s = timeout_s
        self.retries = retries
        # Checked here, in the parent, rather than in every worker.
        self.model, self.model_version = _request.selector(model,
                                                           model_version)

    # -- the request sequence --
    def num_requests(self) -> int | None:
        if self.num_motions is None:
            return None
        return -(-self.num_motions // self.motions_per_request)

    def request(self, k: int) -> tuple[object, int, int]:
        """(class, seed, count) of request k."""
        count = self.motions_per_request
        if self.num_motions is not None:
            count = min(count, self.num_motions - k * self.motions_per_request)
        return (self.classes[k % len(self.classes)], self.base_seed + k,
                count)

    def requests_of_worker(self, worker: int, workers: int) -> Iterator[int]:
        """The request numbers worker `worker` of `workers` sends."""
        total = self.num_requests()
        if total is None:
            return itertools.count(worker, workers)
        return iter(range(worker, total, workers))

    # -- iteration --
    def __iter__(self) -> Iterator[dict]:
        info = get_worker_info()
        worker, workers = (0, 1) if info is None else (info.id,
                                                       info.num_workers)
        with Client(self.target, tls_root_certs=self.tls_root_certs,
                    timeout_s=self.timeout_s, retries=self.retries) as client:
            for k in self.requests_of_worker(worker, workers):
                action, seed, count = self.request(k)
                for motion in client.generate(
                        action, count=count, seed=seed,
                        viewpoint=self.viewpoint, frame=self.frame,
                        upsample=self.upsample, rotations=self.rotations,
                        model=self.model, model_version=self.model_version):
                    yield self._sample(motion)

    def _pad(self, values: np.ndarray) -> "_torch.Tensor":
        frames, people = values.shape[:2]
        out = np.zeros((self.max_frames, 2) + values.shape[2:],
                       dtype=np.float32)
        out[:frames, :people] = values
        return _torch.from_numpy(out)

    def _sample(self, motion) -> dict:
        if motion.num_frames > self.max_frames or motion.num_people > 2:
            raise ValueError(f"motion {motion.index} (seed {motion.seed}) has "
                             f"{motion.num_frames} frames and "
                             f"{motion.num_people} people; max_frames is "
                             f"{self.max_frames}")
        pad = self._pad if self.padded else (lambda values: values)
        sample = {
            "joints": pad(motion.joints),
            "trajectory": pad(motion.trajectory),
            "length": motion.num_frames,
            "num_people": motion.num_people,
            "class_id": motion.class_id,
            "seed": motion.seed,
            "index": motion.index,
        }
        if self.rotations:
            sample["rotations"] = pad(motion.rotations)
        return sample


def collate_motions(samples: Sequence[dict], trim: bool = True) -> dict:
    """A batch of MotionStream samples: the tensors stacked to (B, T, ...)
    ("joints", "trajectory", "rotations" if present), with T the longest
    length in the batch when `trim` (else the samples' padded length);
    "lengths", "num_people", "class_id", "seed", "index" as (B,) int64
    tensors; "mask" (B, T) bool, True on valid frames."""
    if not samples:
        raise ValueError("collate_motions: no samples")
    lengths = _torch.tensor([s["length"] for s in samples], dtype=_torch.int64)
    frames = int(lengths.max()) if trim else samples[0]["joints"].shape[0]
    batch = {}
    for key in ("joints", "trajectory", "rotations"):
        if key in samples[0]:
            batch[key] = _torch.stack([s[key][:frames] for s in samples])
    batch["lengths"] = lengths
    for key in ("num_people", "class_id", "seed", "index"):
        batch[key] = _torch.tensor([s[key] for s in samples],
                                   dtype=_torch.int64)
    batch["mask"] = (_torch.arange(frames).unsqueeze(0)
                     < lengths.unsqueeze(1))
    return batch


_ARRAYS = ("joints", "trajectory", "rotations")
_INTS = ("lengths", "num_people", "class_id", "seed", "index")


def pack_motions(samples: Sequence[dict]) -> dict:
    """A DataLoader worker's half of a batch (collate_fn), for samples of a
    MotionStream(padded=False): each array key's motions concatenated into
    one flat float32 numpy array, and the ints as (B,) int64 arrays. Numpy,
    not tensors, so that the batch travels pickled through the pipe."""
    if not samples:
        raise ValueError("pack_motions: no samples")
    packed = {"lengths": np.array([s["length"] for s in samples], np.int64)}
    for key in _INTS[1:]:
        packed[key] = np.array([s[key] for s in samples], dtype=np.int64)
    for key in _ARRAYS:
        if key in samples[0]:
            packed[key] = np.concatenate(
                [np.ravel(s[key]) for s in samples]).astype(np.float32,
                                                            copy=False)
            packed[key + "_tail"] = np.array(samples[0][key].shape[2:],
                                             dtype=np.int64)
    return packed


def unpack_motions(packed: dict) -> dict:
    """The training process's half: pack_motions' arrays as the batch
    collate_motions would have made of the same motions (trimmed)."""
    lengths = _torch.from_numpy(packed["lengths"])
    people = packed["num_people"].tolist()
    frames = int(lengths.max())
    count = len(people)
    batch = {}
    for key in _ARRAYS:
        if key not in packed:
            continue
        tail = tuple(packed[key + "_tail"].tolist())
        width = int(np.prod(tail)) if tail else 1
        source = _torch.from_numpy(packed[key])
        out = _torch.zeros((count, frames, 2) + tail, dtype=_torch.float32)
        offset = 0
        for i, (length, p) in enumerate(zip(packed["lengths"].tolist(),
                                             people)):
            size = length * p * width
            out[i, :length, :p] = source[offset:offset + size].view(
                (length, p) + tail)
            offset += size
        batch[key] = out
    for key in _INTS:
        batch[key] = _torch.from_numpy(packed[key])
    batch["mask"] = (_torch.arange(frames).unsqueeze(0)
                     < lengths.unsqueeze(1))
    return batch


class MotionLoader:
    """A DataLoader over `stream` (a MotionStream, switched to unpadded
    samples) yielding collate_motions' batches, with the workers sending
    compact arrays (pack_motions / unpack_motions). Extra keyword arguments
    go to torch.utils.data.DataLoader (e.g. persistent_workers, timeout)."""

    def __init__(self, stream: MotionStream, batch_size: int, *,
                 num_workers: int = 2, **loader_options):
        stream = copy.copy(stream)
        stream.padded = False
        self.loader = _torch.utils.data.DataLoader(
            stream, batch_size=batch_size, num_workers=num_workers,
            collate_fn=pack_motions, **loader_options)

    def __iter__(self) -> Iterator[dict]:
        for packed in self.loader:
            yield unpack_motions(packed)
