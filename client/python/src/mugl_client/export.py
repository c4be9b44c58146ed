"""Writing motions in mugl-client's file layouts (docs/formats.md): one JSON
document per motion (schema mugl.motion.v1) and one NPZ archive for several
(schema mugl.npz.v1), with the same keys, order, names and values as
`mugl-client generate --format json|npy`.

Files are written through a temporary file in the same folder and renamed,
so a reader never sees half a file. Functions are pure apart from the file
they write; safe to call from several threads on different paths.
"""
from __future__ import annotations

import json
import os
import re
import tempfile
from typing import Iterable, Sequence

import numpy as np

from .model_info import ModelInfo
from .motion import Motion

MOTION_JSON_SCHEMA = "mugl.motion.v1"
MOTION_NPZ_SCHEMA = "mugl.npz.v1"

FRAME_DESCRIPTIONS = {
    "camera": "NTU RGB+D camera frame: metres, x right, y down, z away from "
              "the camera",
    "y_up_centered": "y up, right-handed: metres, x right, y up, z towards "
                     "the camera; origin at person 1's root joint in frame 0",
}


# --- names -----------------------------------------------------------------
def sanitize_file_name(name: str) -> str:
    """Lower-cased, every run of characters other than [a-z0-9] one "_"."""
    return "_".join(re.findall(r"[a-z0-9]+", name.lower()))


def _index_text(index: int) -> str:
    return f"m{-index:04d}" if index < 0 else f"{index:04d}"


def _class_stem(motion: Motion, info: ModelInfo | None) -> str:
    name = (info.class_name(motion.class_id) if info is not None
            else motion.class_name)
    return (sanitize_file_name(name)
            or sanitize_file_name(f"class_{motion.class_id}"))


def motion_file_stem(motion: Motion, info: ModelInfo | None = None) -> str:
    """`<class>_seed<seed>_<index>`, e.g. hugging_seed7_0003."""
    return (f"{_class_stem(motion, info)}_seed{motion.seed}_"
            f"{_index_text(motion.index)}")


def archive_file_stem(motions: Sequence[Motion],
                      info: ModelInfo | None = None) -> str:
    """The NPZ archive's stem for these motions, as mugl-client names it."""
    if not motions:
        return "motions_0"
    if len(motions) == 1:
        return motion_file_stem(motions[0], info)
    first, last = motions[0], motions[-1]
    if all(m.class_id == first.class_id and m.seed == first.seed
           for m in motions):
        return (f"{_class_stem(first, info)}_seed{first.seed}_"
                f"{_index_text(first.index)}-{_index_text(last.index)}")
    return f"motions_{len(motions)}_{motion_file_stem(first, info)}"


# --- compact JSON with float32 values in their shortest form ----------------
def _float_text(value) -> str:
    # numpy prints the shortest decimal that reads back to the same float32,
    # as the C++ writer (nlohmann::json over float) does.
    return str(np.float32(value))


def _array_text(values: np.ndarray) -> str:
    if values.ndim == 1:
        return "[" + ",".join(map(_float_text, values)) + "]"
    return "[" + ",".join(_array_text(v) for v in values) + "]"


def _json_text(value) -> str:
    if isinstance(value, dict):
        return "{" + ",".join(
            _json_text(k) + ":" + _json_text(v) for k, v in value.items()) + "}"
    if isinstance(value, np.ndarray):
        if value.dtype.kind == "f":
            return _array_text(value)
        return json.dumps(value.tolist(), separators=(",", ":"))
    if isinstance(value, (list, tuple)):
        return "[" + ",".join(_json_text(v) for v in value) + "]"
    if isinstance(value, (float, np.floating)):
        return _float_text(value)
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    return json.dumps(value, ensure_ascii=False)


# --- skeleton in a frame ----------------------------------------------------
def skeleton_in_frame(info: ModelInfo, frame: str) -> tuple[np.ndarray,
                                                            np.ndarray]:
    """(parents, rest_pose) in `frame`: the camera-frame rest pose, or for
    y_up_centered the same with y and z negated (not centred: the motions'
    trajectories carry the centring)."""
    rest = info.rest_pose.astype(np.float32, copy=True)
    if frame == "y_up_centered":
        rest[:, 1:] = -rest[:, 1:]
    elif frame != "camera":
        raise ValueError(f"unknown coordinate frame {frame!r}")
    return info.parents.astype(np.int32), rest


def _check(motion: Motion, info: ModelInfo) -> None:
    joints = len(info.joint_names)
    if len(info.parents) != joints or motion.num_joints != joints:
        raise ValueError(f"motion {motion.index}: {motion.num_joints} joints, "
                         f"the model has {joints}")
    for name, values in (("joints", motion.joints),
                         ("trajectory", motion.trajectory),
                         ("rotations", motion.rotations)):
        if values is not None and not np.all(np.isfinite(values)):
            raise ValueError(f"motion {motion.index}: {name} is not finite")


# --- writing ----------------------------------------------------------------
def _target(path, default_name: str) -> str:
    path = os.fspath(path)
    return os.path.join(path, default_name) if os.path.isdir(path) else path


def _write_atomically(path: str, write) -> None:
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=os.path.basename(path) + ".tmp.",
                               dir=folder)
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def motion_json_text(motion: Motion, info: ModelInfo) -> str:
    """The motion's JSON document (one line plus a newline)."""
    _check(motion, info)
    parents, rest = skeleton_in_frame(info, motion.frame)
    doc = {
        "schema": MOTION_JSON_SCHEMA,
        "model_version": info.model_version,
        "class_id": motion.class_id,
        "class_name": info.class_name(motion.class_id),
        "seed": motion.seed,
        "index": motion.index,
        "num_people": motion.num_people,
        "num_frames": motion.num_frames,
        "fps": np.float32(motion.fps),
        "frame": motion.frame,
        "frame_description": FRAME_DESCRIPTIONS[motion.frame],
        "units": "metres",
        "joint_names": list(info.joint_names),
        "parents": parents,
        "rest_pose": rest,
        "joints": motion.joints,
        "trajectory": motion.trajectory,
    }
    if motion.rotations is not None:
        doc["rotations"] = motion.rotations
    return _json_text(doc) + "\n"


def write_json(motion: Motion, path, info: ModelInfo) -> str:
    """Writes `motion_json_text` to `path` (a file, or a folder to write
    `<stem>.json` into). Returns the path written."""
    target = _target(path, motion_file_stem(motion, info) + ".json")
    text = motion_json_text(motion, info).encode("utf-8")
    _write_atomically(target, lambda f: f.write(text))
    return target


def npz_arrays(motions: Sequence[Motion], info: ModelInfo) -> dict:
    """The archive's arrays, in mugl-client's order."""
    motions = list(motions)
    frame = motions[0].frame if motions else "camera"
    for m in motions:
        _check(m, info)
        if m.frame != frame:
            raise ValueError(f"motion {m.index} is in the {m.frame} frame and "
                             f"motion {motions[0].index} in the {frame}; one "
                             "archive holds motions of one frame")
    parents, rest = skeleton_in_frame(info, frame)
    keys = [f"motion_{i:04d}" for i in range(len(motions))]
    meta = {
        "schema": MOTION_NPZ_SCHEMA,
        "model_version": info.model_version,
        "frame": frame,
        "frame_description": FRAME_DESCRIPTIONS[frame],
        "units": "metres",
        "joint_names": list(info.joint_names),
        "motions": [{
            "key": key,
            "class_id": m.class_id,
            "class_name": info.class_name(m.class_id),
            "seed": m.seed,
            "index": m.index,
            "num_people": m.num_people,
            "num_frames": m.num_frames,
            "fps": np.float32(m.fps),
            "has_rotations": m.rotations is not None,
        } for key, m in zip(keys, motions)],
    }
    meta_bytes = _json_text(meta).encode("utf-8")
    arrays = {
        "metadata": np.frombuffer(meta_bytes, dtype=np.uint8),
        "parents": parents.astype("<i4"),
        "rest_pose": rest.astype("<f4"),
        "class_id": np.array([m.class_id for m in motions], dtype="<i4"),
        "seed": np.array([m.seed for m in motions], dtype="<u8"),
        "index": np.array([m.index for m in motions], dtype="<i8"),
        "num_people": np.array([m.num_people for m in motions], dtype="<i4"),
        "num_frames": np.array([m.num_frames for m in motions], dtype="<i4"),
        "fps": np.array([m.fps for m in motions], dtype="<f4"),
    }
    for key, m in zip(keys, motions):
        arrays[key + "_joints"] = m.joints.astype("<f4")
        arrays[key + "_trajectory"] = m.trajectory.astype("<f4")
        if m.rotations is not None:
            arrays[key + "_rotations"] = m.rotations.astype("<f4")
    return arrays


def write_npz(motions: Iterable[Motion], path, info: ModelInfo) -> str:
    """Writes the motions into one uncompressed .npz (numpy.savez's format)
    at `path` (a file, or a folder to write `<archive stem>.npz` into).
    Returns the path written."""
    motions = list(motions)
    arrays = npz_arrays(motions, info)
    target = _target(path, archive_file_stem(motions, info) + ".npz")
    _write_atomically(target, lambda f: np.savez(f, **arrays))
    return target
