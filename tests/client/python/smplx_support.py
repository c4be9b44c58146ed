"""Helpers of the SMPL-X tests (test_smplx.py here, and the Blender add-on's
SMPL-X import test, which puts this folder on sys.path): a ModelInfo of the
published skeleton, synthetic motions built by forward kinematics (no
server needed), and the forward kinematics of an SMPL-X file's parameters
written independently of mugl_client.smplx (Rodrigues, smplx's convention).
numpy only besides mugl_client."""
from __future__ import annotations

import os
import pathlib

import numpy as np

JOINT_NAMES = (
    "pelvis", "left_hip", "right_hip", "spine1", "left_knee", "right_knee",
    "spine2", "left_ankle", "right_ankle", "spine3", "left_foot", "right_foot",
    "neck", "left_collar", "right_collar", "head", "left_shoulder",
    "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist",
    "jaw", "left_eye")
# The first 24 joints' parents in SMPL-X's kinematic tree.
PARENTS = (-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17,
           18, 19, 15, 15)
F = np.diag([1.0, -1.0, -1.0])
A = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])

SMPLX_KEYS = {  # key: (dtype, shape with T for the frames)
    "poses": ("<f8", ("T", 165)),
    "root_orient": ("<f8", ("T", 3)),
    "pose_body": ("<f8", ("T", 63)),
    "pose_jaw": ("<f8", ("T", 3)),
    "pose_eye": ("<f8", ("T", 6)),
    "pose_hand": ("<f8", ("T", 90)),
    "trans": ("<f8", ("T", 3)),
    "betas": ("<f8", (10,)),
    "num_betas": ("<i8", ()),
    "gender": ("<U7", ()),
    "surface_model_type": ("<U5", ()),
    "mocap_frame_rate": ("<f8", ()),
    "mocap_framerate": ("<f8", ()),  # the SMPL+H-era spelling, same value
    "mocap_time_length": ("<f8", ()),
    "mugl_rest_joints": ("<f8", (24, 3)),
    "mugl_metadata": (None, ()),  # '<U<length>'
}


def published_rest_pose() -> np.ndarray:
    """skeleton.npy of the published release when it is beside the project,
    else a stand-in of the same shape (y up, facing +z)."""
    shared = os.environ.get("MUGL_SHARED_DIR") or str(
        pathlib.Path(__file__).resolve().parents[3].parent / "shared" /
        "mugl-official")
    path = pathlib.Path(shared) / "skeleton.npy"
    if path.is_file():
        return np.load(path).astype(np.float32)
    rng = np.random.default_rng(24)
    rest = np.zeros((24, 3))
    for j in range(1, 24):
        rest[j] = rest[PARENTS[j]] + rng.normal(0.0, 0.12, 3)
    return (rest + [0.0, -0.34, 0.02]).astype(np.float32)


def model_info(rest_pose=None):
    """A mugl_client.ModelInfo with the SMPL-X joints and `rest_pose`."""
    import mugl_client
    from mugl_client._proto import motion_pb2
    rest = published_rest_pose() if rest_pose is None else rest_pose
    message = motion_pb2.ModelInfo(
        model_version="synthetic-test", joint_names=JOINT_NAMES,
        parents=PARENTS, rest_pose=np.asarray(rest).ravel().tolist(), fps=7.5)
    message.actions.add(id=0, name="hugging", num_people=2)
    message.actions.add(id=1, name="drink water", num_people=1)
    return mugl_client.ModelInfo.from_proto(message)


def quaternion_to_matrix(q: np.ndarray) -> np.ndarray:
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.stack([
        1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
        2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
        2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y),
    ], axis=-1).reshape(q.shape[:-1] + (3, 3))


def rodrigues(axis_angle: np.ndarray) -> np.ndarray:
    """(..., 3) axis * angle -> (..., 3, 3), as smplx's batch_rodrigues."""
    v = np.asarray(axis_angle, dtype=np.float64)
    angle = np.linalg.norm(v, axis=-1, keepdims=True)
    axis = v / np.where(angle > 0, angle, 1.0)
    x, y, z = np.moveaxis(axis, -1, 0)
    zero = np.zeros_like(x)
    k = np.stack([zero, -z, y, z, zero, -x, -y, x, zero],
                 axis=-1).reshape(v.shape[:-1] + (3, 3))
    s, c = np.sin(angle)[..., None], np.cos(angle)[..., None]
    return np.eye(3) + s * k + (1 - c) * (k @ k)


def forward_kinematics(rest: np.ndarray, local: np.ndarray) -> np.ndarray:
    """Joints (..., 24, 3) of local rotations (..., 24, 3, 3) on `rest`:
    root [R_0 | J_0], joint j = parent [R_j | J_j - J_parent]."""
    rest = np.asarray(rest, dtype=np.float64)
    shape = local.shape[:-3]
    rotations = np.empty(shape + (24, 3, 3))
    joints = np.empty(shape + (24, 3))
    for j, parent in enumerate(PARENTS):
        if parent < 0:
            rotations[..., j, :, :] = local[..., j, :, :]
            joints[..., j, :] = rest[j]
        else:
            rotations[..., j, :, :] = rotations[..., parent, :, :] @ \
                local[..., j, :, :]
            joints[..., j, :] = joints[..., parent, :] + np.einsum(
                "...ab,b->...a", rotations[..., parent, :, :],
                rest[j] - rest[parent])
    return joints


def smplx_file_joints(arrays) -> np.ndarray:
    """(T, 24, 3): FK of an SMPL-X file's poses on its mugl_rest_joints,
    plus trans (the right eye and hands play no part in joints 0..23)."""
    poses = np.asarray(arrays["poses"], dtype=np.float64)
    local = rodrigues(poses[:, :72].reshape(-1, 24, 3))
    return (forward_kinematics(arrays["mugl_rest_joints"], local) +
            np.asarray(arrays["trans"])[:, None, :])


def expected_world_joints(motion, up: str) -> np.ndarray:
    """The motion's joints in the SMPL-X world, computed here from the
    frame definitions of docs/formats.md."""
    joints = motion.joints.astype(np.float64)
    if motion.frame == "camera":
        joints = joints @ F
        joints = joints - joints[0, 0, 0]
    return joints @ A.T if up == "z" else joints


def _random_quaternions(rng, shape) -> np.ndarray:
    q = rng.normal(size=shape + (4,))
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def synthetic_motion(info, frames=9, people=2, frame="camera", seed=1,
                     upsampled=False, index=0):
    """A mugl_client.Motion whose joints are FK of random rotations (some
    exactly identity, some tiny, some at and near 180 degrees) on info's
    rest pose plus a trajectory, in the camera frame or, converted as the
    server does, in y_up_centered. float32 arrays, as from the server."""
    import mugl_client
    rng = np.random.default_rng(seed)
    q = _random_quaternions(rng, (frames, people, 24))
    q[0, 0, 3] = [1, 0, 0, 0]                        # identity
    q[1 % frames, 0, 4] = [1, 1e-9, -2e-9, 1e-9]      # a tiny rotation
    q[2 % frames, 0, 5] = [0, 0.6, 0.0, 0.8]          # exactly 180 degrees
    q[3 % frames, 0, 6] = [1e-7, 0.0, 1.0, 0.0]       # just under 180
    q[4 % frames, 0, 0] = [0, 1, 0, 0]                # root: F itself
    q[..., 0, :] = q[..., 0, :] * np.sign(rng.normal(size=(frames, people, 1)))
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    q = q.astype(np.float32)
    trajectory = (rng.normal(0.0, 0.3, (frames, people, 3)) +
                  [0.0, 0.0, 2.8]).astype(np.float32)
    joints = forward_kinematics(info.rest_pose, quaternion_to_matrix(
        q.astype(np.float64))) + trajectory[:, :, None, :]
    joints = joints.astype(np.float32)
    if frame == "y_up_centered":
        flipped = joints.astype(np.float64) @ F
        centre = flipped[0, 0, 0].copy()
        joints = (flipped - centre).astype(np.float32)
        trajectory = (trajectory.astype(np.float64) @ F - centre).astype(
            np.float32)
        q = q * np.array([1, 1, -1, -1], dtype=np.float32)
    fps = 30.0 if upsampled else 7.5
    return mugl_client.Motion(
        index=index, class_id=0 if people == 2 else 1,
        class_name="hugging" if people == 2 else "drink water",
        num_people=people, num_frames=frames, fps=fps, num_joints=24,
        frame=frame, seed=seed, viewpoint=0, upsampled=upsampled,
        model_version=info.model_version, joints=joints,
        trajectory=trajectory, rotations=q)
