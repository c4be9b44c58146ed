"""SMPL-X parameters of a motion: the `--format smplx` layout (schema
mugl.smplx.v1, docs/formats.md "SMPL-X"): one uncompressed .npz per motion
and person, with AMASS's SMPL-X keys (`poses`, `trans`, `betas`,
`mocap_frame_rate`, ...) plus `mugl_rest_joints` and `mugl_metadata`, named
like BVH (`<stem>.npz`, or `<stem>_p1.npz` and `<stem>_p2.npz`).

The math (float64): the motion in its y-up person-centred frame (p_yup =
F p_cam - c, F = diag(1, -1, -1), c = F times person 1's root joint in
frame 0), then the world W = A p_yup for up "z" (AMASS; A turns +90 degrees
about x: (x, y, z) -> (x, -z, y)) or W = p_yup for up "y" (SMPL-X's own).
With M = A F or F: root_orient = M R_0, the other rotations are the
camera-frame local rotations R_j as they are, and trans = W(root joint) -
rest_joints[0]. Forward kinematics as the smplx package does it (root
[R_0 | J_0], joint j = parent [R_j | J_j - J_parent]) on the rest joints
(the model's rest pose, skeleton.npy: y up, facing +z) plus trans then
gives the motion's joints in W.

Pure functions apart from the files write_smplx writes; thread-safe.
"""
from __future__ import annotations

import json
import os
from typing import Iterable

import numpy as np

from .export import _write_atomically, motion_file_stem
from .model_info import ModelInfo
from .motion import Motion

SMPLX_SCHEMA = "mugl.smplx.v1"
UP_AXES = ("z", "y")
NUM_BETAS = 10
NUM_POSE_JOINTS = 55     # SMPL-X: 22 body (root included), jaw, 2 eyes, 30 hand
NUM_MODEL_JOINTS = 24    # the joints the model rotates: 0..23 (left_eye last)
HAND_JOINT_NAMES = tuple(
    f"{side}_{finger}{k}" for side in ("left", "right")
    for finger in ("index", "middle", "pinky", "ring", "thumb")
    for k in (1, 2, 3))
IDENTITY_JOINTS = ("right_eye",) + HAND_JOINT_NAMES
IDENTITY_NOTE = ("the model has no rotation for these joints: their poses "
                 "entries are zero (the identity; flat hands with the smplx "
                 "package's flat_hand_mean=True)")
ORIGIN_TEXT = {
    "z": "z up, metres (AMASS): the y-up frame turned +90 degrees about x, "
         "(x, y, z) -> (x, -z, y); origin at person 1's root joint in frame 0",
    "y": "y up, metres (SMPL-X): x right, y up, z towards the camera; origin "
         "at person 1's root joint in frame 0",
}

# Rotations as quaternions (w, x, y, z): F (180 degrees about x) and A F
# (-90 degrees about x), the M of the module docstring.
_HALF_SQRT2 = np.sqrt(0.5)
_WORLD_QUATERNION = {
    "z": np.array([_HALF_SQRT2, -_HALF_SQRT2, 0.0, 0.0]),
    "y": np.array([0.0, 1.0, 0.0, 0.0]),
}
_F = np.diag([1.0, -1.0, -1.0])
_A = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])


def quaternion_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a * b of (..., 4) arrays (w, x, y, z)."""
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack([aw * bw - ax * bx - ay * by - az * bz,
                     aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw], axis=-1)


def quaternion_to_axis_angle(q: np.ndarray) -> np.ndarray:
    """(..., 4) quaternions (w, x, y, z; normalised here) -> (..., 3) axis *
    angle with the angle in [0, pi], in float64. Robust near 0 (the series
    2 v / w) and near pi (atan2 of the vector part's norm and w >= 0)."""
    q = np.asarray(q, dtype=np.float64)
    norm = np.linalg.norm(q, axis=-1, keepdims=True)
    if np.any(norm == 0) or not np.all(np.isfinite(norm)):
        raise ValueError("a rotation quaternion is zero or not finite")
    q = q / norm
    q = np.where(q[..., :1] < 0, -q, q)  # w >= 0: the angle is at most pi
    w, v = q[..., 0], q[..., 1:]
    s = np.linalg.norm(v, axis=-1)
    small = s < 1e-8
    # angle / s = 2 atan2(s, w) / s; for tiny s, 2 / w (w is then ~1).
    scale = np.where(small, 2.0 / np.where(small, w, 1.0),
                     2.0 * np.arctan2(s, w) / np.where(small, 1.0, s))
    return v * scale[..., None]


def _camera_rotations(motion: Motion) -> np.ndarray:
    """The motion's local rotations as camera-frame quaternions, float64."""
    q = motion.rotations.astype(np.float64)
    if motion.frame == "y_up_centered":
        q = q * np.array([1.0, 1.0, -1.0, -1.0])  # F R F: (w, x, -y, -z)
    elif motion.frame != "camera":
        raise ValueError(f"unknown coordinate frame {motion.frame!r}")
    return q


def yup_joints(motion: Motion) -> np.ndarray:
    """The motion's joints (F, P, J, 3) in its y-up person-centred frame,
    float64 (docs/formats.md, "Coordinate frames")."""
    joints = motion.joints.astype(np.float64)
    if motion.frame == "y_up_centered":
        return joints
    if motion.frame != "camera":
        raise ValueError(f"unknown coordinate frame {motion.frame!r}")
    flipped = joints @ _F
    return flipped - flipped[0, 0, 0]


def world_joints(motion: Motion, up: str = "z") -> np.ndarray:
    """The motion's joints in the SMPL-X files' world W (float64)."""
    _check_up(up)
    joints = yup_joints(motion)
    return joints @ _A.T if up == "z" else joints


def _check_up(up: str) -> None:
    if up not in UP_AXES:
        raise ValueError(f"up: {up!r} is not \"z\" or \"y\"")


def _check(motion: Motion, info: ModelInfo) -> None:
    if motion.rotations is None:
        raise ValueError(f"motion {motion.index} has no rotations: generate "
                         "it with rotations=True for SMPL-X")
    if motion.num_joints != NUM_MODEL_JOINTS or len(info.joint_names) != \
            NUM_MODEL_JOINTS or len(info.rest_pose) != NUM_MODEL_JOINTS:
        raise ValueError(f"motion {motion.index}: SMPL-X needs the model's "
                         f"{NUM_MODEL_JOINTS} joints, it has "
                         f"{motion.num_joints}")
    for name, values in (("joints", motion.joints),
                         ("rotations", motion.rotations)):
        if not np.all(np.isfinite(values)):
            raise ValueError(f"motion {motion.index}: {name} is not finite")


def smplx_metadata(motion: Motion, info: ModelInfo, person: int,
                   up: str) -> dict:
    """The mugl_metadata document of `person` (0-based) of `motion`."""
    return {
        "schema": SMPLX_SCHEMA,
        "model_version": info.model_version,
        "class_id": motion.class_id,
        "class_name": info.class_name(motion.class_id),
        "seed": motion.seed,
        "index": motion.index,
        "person": person + 1,
        "num_people": motion.num_people,
        "num_frames": motion.num_frames,
        "fps": float(motion.fps),
        "upsampled": bool(motion.upsampled),
        "up": up,
        "origin": ORIGIN_TEXT[up],
        "camera_centre": _camera_centre(motion),
        "units": "metres, radians (axis-angle)",
        "joint_names": list(info.joint_names),
        "identity_joints": list(IDENTITY_JOINTS),
        "identity_note": IDENTITY_NOTE,
        "betas_fitted": False,
        "body_model": None,
    }


def _camera_centre(motion: Motion):
    """Person 1's root joint in frame 0 in the camera frame (so that camera
    = F yup + centre), or None for a y-up motion, which has lost it."""
    if motion.frame != "camera" or motion.num_frames == 0:
        return None
    return [float(v) for v in motion.joints[0, 0, 0].astype(np.float64)]


def smplx_arrays(motion: Motion, info: ModelInfo, up: str = "z") -> list:
    """Per person, the arrays of the person's SMPL-X file: a dict of numpy
    arrays with the keys, dtypes and shapes of docs/formats.md ("SMPL-X"),
    mugl_metadata a 0-d '<U' array of JSON text. Without a body model:
    betas zeros(10), the model's rest pose as mugl_rest_joints."""
    _check_up(up)
    _check(motion, info)
    frames = motion.num_frames
    rest = info.rest_pose.astype(np.float64)
    camera_q = _camera_rotations(motion)                    # (F, P, 24, 4)
    root_q = quaternion_multiply(_WORLD_QUATERNION[up], camera_q[:, :, 0])
    world_roots = world_joints(motion, up)[:, :, 0]         # (F, P, 3)
    people = []
    for p in range(motion.num_people):
        poses = np.zeros((frames, NUM_POSE_JOINTS * 3), dtype="<f8")
        poses[:, 0:3] = quaternion_to_axis_angle(root_q[:, p])
        poses[:, 3:NUM_MODEL_JOINTS * 3] = quaternion_to_axis_angle(
            camera_q[:, p, 1:]).reshape(frames, -1)
        meta = json.dumps(smplx_metadata(motion, info, p, up),
                          ensure_ascii=False, separators=(",", ":"))
        people.append({
            "poses": poses,
            "root_orient": poses[:, 0:3].copy(),
            "pose_body": poses[:, 3:66].copy(),
            "pose_jaw": poses[:, 66:69].copy(),
            "pose_eye": poses[:, 69:75].copy(),
            "pose_hand": poses[:, 75:165].copy(),
            "trans": (world_roots[:, p] - rest[0]).astype("<f8"),
            "betas": np.zeros(NUM_BETAS, dtype="<f8"),
            "num_betas": np.array(NUM_BETAS, dtype="<i8"),
            "gender": np.array("neutral", dtype="<U7"),
            "surface_model_type": np.array("smplx", dtype="<U5"),
            "mocap_frame_rate": np.array(motion.fps, dtype="<f8"),
            "mocap_framerate": np.array(motion.fps, dtype="<f8"),
            "mocap_time_length": np.array(frames / motion.fps, dtype="<f8"),
            "mugl_rest_joints": rest.astype("<f8"),
            "mugl_metadata": np.array(meta),
        })
    return people


def smplx_file_names(motion: Motion, info: ModelInfo | None = None) -> list:
    """`<stem>.npz` for one person, `<stem>_p1.npz`, `<stem>_p2.npz` for two
    (as BVH names its files)."""
    stem = motion_file_stem(motion, info)
    if motion.num_people == 1:
        return [stem + ".npz"]
    return [f"{stem}_p{p + 1}.npz" for p in range(motion.num_people)]


def _targets(motion: Motion, path: str, info: ModelInfo) -> list:
    if os.path.isdir(path):
        return [os.path.join(path, n) for n in smplx_file_names(motion, info)]
    if motion.num_people == 1:
        return [path]
    root, extension = os.path.splitext(path)
    return [f"{root}_p{p + 1}{extension or '.npz'}"
            for p in range(motion.num_people)]


def write_smplx(motions: Motion | Iterable[Motion], path, info: ModelInfo,
                up: str = "z") -> list:
    """Writes each person of each motion as an SMPL-X .npz (numpy.savez,
    uncompressed). `path` is an existing folder (files named as
    smplx_file_names) or, for one motion, a file (`x.npz`; `x_p1.npz` and
    `x_p2.npz` for two people). Everything is computed and checked before
    the first file is written. Returns the paths written."""
    if isinstance(motions, Motion):
        motions = [motions]
    motions = list(motions)
    path = os.fspath(path)
    if len(motions) > 1 and not os.path.isdir(path):
        raise ValueError(f"{path} is not a folder: several motions need one")
    planned = []
    for m in motions:
        planned += zip(_targets(m, path, info), smplx_arrays(m, info, up))
    names = [target for target, _ in planned]
    if len(set(names)) != len(names):
        raise ValueError("two motions would be written to the same file")
    for target, arrays in planned:
        _write_atomically(target, lambda f, a=arrays: np.savez(f, **a))
    return names
