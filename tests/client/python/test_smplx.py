"""Motion.to_smplx / mugl_client.write_smplx: the SMPL-X layout
(mugl.smplx.v1, docs/formats.md "SMPL-X"): its keys, dtypes and shapes;
forward kinematics of the written parameters (Rodrigues, smplx's
convention) reproduces the motion's joints in the files' world within
1e-5 m on every frame, for synthetic motions (no server) and for the
server's (native and upsampled, one and two people, either frame); and the
files of `mugl-client generate --format smplx` and `mugl-sample --format
smplx` equal to_smplx's arrays within 1e-6 (skipped while the built
binaries do not know the format)."""
from __future__ import annotations

import json
import re
import subprocess
import zipfile

import numpy as np
import pytest

import mugl_client
from mugl_client import smplx
from conftest import binary
from smplx_support import (SMPLX_KEYS, expected_world_joints, model_info,
                           rodrigues, smplx_file_joints, synthetic_motion)

FK_TOLERANCE_M = 1e-5
CPP_TOLERANCE = 1e-6


@pytest.fixture(scope="module")
def info():
    return model_info()


def max_fk_error(motion, info, up):
    want = expected_world_joints(motion, up)
    worst = 0.0
    for p, arrays in enumerate(motion.to_smplx(info, up)):
        got = smplx_file_joints(arrays)
        worst = max(worst, float(np.abs(got - want[:, p]).max()))
    return worst


# --- the layout --------------------------------------------------------------
@pytest.mark.parametrize("up", ["z", "y"])
@pytest.mark.parametrize("people", [1, 2])
def test_keys_dtypes_shapes(info, up, people):
    motion = synthetic_motion(info, frames=7, people=people, upsampled=True)
    files = motion.to_smplx(info, up=up)
    assert len(files) == people
    for p, arrays in enumerate(files):
        assert set(arrays) == set(SMPLX_KEYS)
        for key, (dtype, shape) in SMPLX_KEYS.items():
            value = arrays[key]
            assert isinstance(value, np.ndarray), key
            want = tuple(7 if s == "T" else s for s in shape)
            assert value.shape == want, key
            if dtype is not None:
                assert value.dtype == np.dtype(dtype), key
        assert arrays["mugl_metadata"].dtype.kind == "U"
        poses = arrays["poses"]
        for key, columns in (("root_orient", slice(0, 3)),
                             ("pose_body", slice(3, 66)),
                             ("pose_jaw", slice(66, 69)),
                             ("pose_eye", slice(69, 75)),
                             ("pose_hand", slice(75, 165))):
            np.testing.assert_array_equal(arrays[key], poses[:, columns], key)
        assert not poses[:, 72:].any()  # right eye and hands: identity
        assert np.abs(poses[:, 69:72]).max() > 0  # the left eye is rotated
        assert not arrays["betas"].any() and int(arrays["num_betas"]) == 10
        assert str(arrays["gender"]) == "neutral"
        assert str(arrays["surface_model_type"]) == "smplx"
        assert float(arrays["mocap_frame_rate"]) == 30.0
        assert float(arrays["mocap_time_length"]) == 7 / 30.0
        np.testing.assert_array_equal(arrays["mugl_rest_joints"],
                                      info.rest_pose.astype(np.float64))
        meta = json.loads(str(arrays["mugl_metadata"]))
        assert meta["schema"] == "mugl.smplx.v1"
        assert (meta["person"], meta["num_people"]) == (p + 1, people)
        assert (meta["up"], meta["num_frames"], meta["fps"]) == (up, 7, 30.0)
        assert meta["upsampled"] is True and meta["betas_fitted"] is False
        assert meta["body_model"] is None
        assert meta["joint_names"] == list(info.joint_names)
        assert len(meta["identity_joints"]) == 31
        assert meta["identity_joints"][0] == "right_eye"
        assert (meta["class_id"], meta["seed"], meta["index"]) == (
            motion.class_id, motion.seed, motion.index)
        assert meta["class_name"] == motion.class_name
        assert meta["model_version"] == info.model_version
        assert isinstance(meta["origin"], str) and meta["origin"]


def test_axis_angles_are_at_most_pi_and_exact_near_0_and_pi():
    cases = np.array([
        [1, 0, 0, 0], [-1, 0, 0, 0], [1, 1e-12, 0, 0], [1, 3e-9, -1e-9, 2e-9],
        [0, 1, 0, 0], [0, 0.6, 0, -0.8], [1e-9, 0, 1, 0], [-1e-9, 0, 1, 0],
        [-0.3, 0.5, 0.5, 0.64], [2, 0, 0, 0],  # not normalised
    ], dtype=np.float64)
    aa = smplx.quaternion_to_axis_angle(cases)
    assert np.all(np.linalg.norm(aa, axis=-1) <= np.pi + 1e-15)
    from smplx_support import quaternion_to_matrix
    np.testing.assert_allclose(rodrigues(aa), quaternion_to_matrix(cases),
                               rtol=0, atol=1e-14)
    np.testing.assert_array_equal(aa[0], [0, 0, 0])
    np.testing.assert_allclose(aa[3], [6e-9, -2e-9, 4e-9], rtol=1e-12)
    with pytest.raises(ValueError, match="zero or not finite"):
        smplx.quaternion_to_axis_angle(np.zeros(4))


# --- forward kinematics --------------------------------------------------------
@pytest.mark.parametrize("frame", ["camera", "y_up_centered"])
@pytest.mark.parametrize("up", ["z", "y"])
@pytest.mark.parametrize("people", [1, 2])
def test_fk_of_the_parameters_gives_the_joints(info, frame, up, people):
    motion = synthetic_motion(info, frames=12, people=people, frame=frame,
                              seed=3 + people)
    error = max_fk_error(motion, info, up)
    assert error < FK_TOLERANCE_M, error


def test_the_same_parameters_from_either_frame(info):
    camera = synthetic_motion(info, frame="camera", seed=9)
    yup = synthetic_motion(info, frame="y_up_centered", seed=9)
    for up in ("z", "y"):
        for a, b in zip(camera.to_smplx(info, up), yup.to_smplx(info, up)):
            assert_same_files(a, b, 1e-6, same_origin=False)


def test_z_up_is_y_up_turned_about_x(info):
    motion = synthetic_motion(info, seed=5)
    for z, y in zip(motion.to_smplx(info, "z"), motion.to_smplx(info, "y")):
        np.testing.assert_allclose(smplx_file_joints(z),
                                   smplx_file_joints(y) @ np.array(
                                       [[1, 0, 0], [0, 0, -1], [0, 1, 0]]).T,
                                   rtol=0, atol=1e-9)
        np.testing.assert_array_equal(z["poses"][:, 3:], y["poses"][:, 3:])


def test_refuses_what_it_cannot_write(info, tmp_path):
    motion = synthetic_motion(info)
    with pytest.raises(ValueError, match="up"):
        motion.to_smplx(info, up="x")
    motion.rotations = None
    with pytest.raises(ValueError, match="no rotations"):
        mugl_client.write_smplx(motion, tmp_path, info)
    assert list(tmp_path.iterdir()) == []


# --- files -------------------------------------------------------------------
def test_write_smplx_names_and_contents(info, tmp_path):
    two = synthetic_motion(info, people=2, seed=7, index=3)
    one = synthetic_motion(info, people=1, seed=7, index=4)
    paths = mugl_client.write_smplx([two, one], tmp_path, info, up="y")
    names = [p.rsplit("/", 1)[1] for p in paths]
    assert names == ["hugging_seed7_0003_p1.npz", "hugging_seed7_0003_p2.npz",
                     "drink_water_seed7_0004.npz"]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(names)
    wanted = two.to_smplx(info, "y") + one.to_smplx(info, "y")
    for path, arrays in zip(paths, wanted):
        with zipfile.ZipFile(path) as archive:
            assert sorted(archive.namelist()) == sorted(
                k + ".npy" for k in SMPLX_KEYS)
            assert all(i.compress_type == zipfile.ZIP_STORED
                       for i in archive.infolist())
        with np.load(path) as loaded:   # no pickles: plain arrays only
            assert_same_files({k: loaded[k] for k in loaded.files}, arrays, 0)
    # A file name for one motion; two people get _p1 / _p2.
    (single,) = mugl_client.write_smplx(one, tmp_path / "one.npz", info)
    assert single.endswith("/one.npz")
    assert [p.rsplit("/", 1)[1] for p in mugl_client.write_smplx(
        two, tmp_path / "pair.npz", info)] == ["pair_p1.npz", "pair_p2.npz"]
    with pytest.raises(ValueError, match="same file"):
        mugl_client.write_smplx([one, one], tmp_path, info)


# --- the server's motions ---------------------------------------------------------
@pytest.mark.parametrize("upsample", [False, True])
@pytest.mark.parametrize("frame", ["camera", "y-up"])
def test_fk_on_generated_motions(client, model_info, upsample, frame):
    motions = list(client.generate("hugging", count=2, seed=7, frame=frame,
                                   upsample=upsample, rotations=True))
    motions += list(client.generate("drink water", count=1, seed=11,
                                    frame=frame, upsample=upsample,
                                    rotations=True))
    assert [m.num_people for m in motions] == [2, 2, 1]
    for m in motions:
        assert m.upsampled == upsample
        for up in ("z", "y"):
            files = m.to_smplx(model_info, up)
            assert float(files[0]["mocap_frame_rate"]) == (
                30.0 if upsample else 7.5)
            error = max_fk_error(m, model_info, up)
            assert error < FK_TOLERANCE_M, (m.class_name, m.index, up, error)


# --- against the C++ export ----------------------------------------------------
def assert_same_files(ours, theirs, tolerance, where="", same_origin=True):
    """Same keys, dtypes, shapes; floats within `tolerance`, except that an
    axis-angle of (almost exactly) 180 degrees may point either way;
    mugl_metadata compared as JSON on the keys of the contract."""
    assert sorted(ours) == sorted(theirs), where
    for key in theirs:
        a, b = np.asarray(ours[key]), np.asarray(theirs[key])
        assert a.shape == b.shape, f"{where} {key}"
        if key == "mugl_metadata":
            assert a.dtype.kind == b.dtype.kind == "U", f"{where} {key}"
            assert_same_metadata(json.loads(str(a)), json.loads(str(b)),
                                 f"{where} {key}", same_origin)
            continue
        assert a.dtype == b.dtype, f"{where} {key}: {a.dtype} {b.dtype}"
        if a.dtype.kind != "f":
            np.testing.assert_array_equal(a, b, err_msg=f"{where} {key}")
            continue
        if key in ("poses", "root_orient", "pose_body", "pose_jaw",
                   "pose_eye", "pose_hand"):
            a, b = a.reshape(-1, 3), b.reshape(-1, 3)
            far = np.abs(a - b).max(axis=-1) > tolerance
            if far.any():  # the same rotation? (both ways round at pi)
                np.testing.assert_allclose(
                    rodrigues(a[far]), rodrigues(b[far]), rtol=0,
                    atol=max(tolerance, 1e-12), err_msg=f"{where} {key}")
                assert np.all(np.linalg.norm(b[far], axis=-1) >
                              np.pi - 1e-3), f"{where} {key}"
                a, b = a[~far], b[~far]
        np.testing.assert_allclose(a, b, rtol=0, atol=tolerance,
                                   err_msg=f"{where} {key}")


CONTRACT_METADATA_KEYS = (
    "schema", "model_version", "class_id", "class_name", "seed", "index",
    "person", "num_people", "num_frames", "fps", "upsampled", "up",
    "joint_names", "betas_fitted", "body_model", "origin", "camera_centre",
    "units", "identity_joints", "identity_note")


def assert_same_metadata(ours, theirs, where, same_origin=True):
    """The contract's keys equal; camera_centre as float32 values (C++
    prints the shortest text of each float, Python the float's exact
    double), and only when both motions came from the same frame (a y-up
    motion has lost its camera centre)."""
    for key in CONTRACT_METADATA_KEYS:
        assert key in theirs, f"{where}: no {key}"
        if key == "camera_centre":
            if not same_origin:
                continue
            if ours[key] is None or theirs[key] is None:
                assert ours[key] is None and theirs[key] is None, where
            else:
                np.testing.assert_array_equal(
                    np.float32(ours[key]), np.float32(theirs[key]),
                    err_msg=f"{where}: {key}")
            continue
        assert ours[key] == theirs[key], f"{where}: {key}"
    assert isinstance(theirs["origin"], str), where
    assert set(theirs["identity_joints"]) == set(ours["identity_joints"]), \
        where


def smplx_help(command):
    """The command's --help if it offers --format smplx, else skip."""
    result = subprocess.run([*command, "--help"], capture_output=True,
                            text=True, timeout=30)
    text = result.stdout + result.stderr
    if "smplx" not in text:
        pytest.skip(f"{command[0]} does not know --format smplx yet (the C++ "
                    "side has not landed in this build)")
    return text


def up_flag(help_text):
    """The up axis option the binary offers (--up or --smplx-up), or None."""
    match = re.search(r"(--(?:smplx-)?up)\b", help_text)
    return match.group(1) if match else None


def load_files(folder):
    out = {}
    for path in sorted(folder.iterdir()):
        with np.load(path) as z:
            out[path.name] = {k: z[k] for k in z.files}
    return out


def ups_to_check(help_text):
    flag = up_flag(help_text)
    return [("z", [])] + ([("y", [flag, "y"])] if flag else [])


def test_equals_mugl_clients_export(server, client, model_info, tmp_path):
    cli = str(binary("client/cli/mugl-client"))
    help_text = smplx_help([cli, "generate"])
    for up, flags in ups_to_check(help_text):
        for class_name, seed, upsample in (("hugging", 7, False),
                                           ("drink water", 11, True)):
            out = tmp_path / f"{up}_{seed}"
            args = [cli, "--target", server.target, "generate", "--class",
                    class_name, "--count", "2", "--seed", str(seed),
                    "--format", "smplx", "--out", str(out), "--no-progress",
                    *flags] + (["--upsample"] if upsample else [])
            result = subprocess.run(args, capture_output=True, text=True,
                                    timeout=60)
            assert result.returncode == 0, result.stderr
            theirs = load_files(out)
            motions = list(client.generate(class_name, count=2, seed=seed,
                                           upsample=upsample, rotations=True))
            ours = {}
            for m in motions:
                for name, arrays in zip(smplx.smplx_file_names(m, model_info),
                                        m.to_smplx(model_info, up)):
                    ours[name] = arrays
            assert sorted(theirs) == sorted(ours)
            for name in ours:
                assert_same_files(ours[name], theirs[name], CPP_TOLERANCE,
                                  f"{up} {name}")


def motions_from_npz(path, upsampled):
    """The motions of a mugl.npz.v1 archive (mugl-sample --format npy)."""
    with np.load(path) as z:
        meta = json.loads(bytes(z["metadata"]).decode("utf-8"))
        motions = []
        for entry in meta["motions"]:
            key = entry["key"]
            motions.append(mugl_client.Motion(
                index=entry["index"], class_id=entry["class_id"],
                class_name=entry["class_name"],
                num_people=entry["num_people"],
                num_frames=entry["num_frames"], fps=float(entry["fps"]),
                num_joints=24, frame=meta["frame"], seed=entry["seed"],
                viewpoint=0, upsampled=upsampled,
                model_version=meta["model_version"],
                joints=z[key + "_joints"], trajectory=z[key + "_trajectory"],
                rotations=z[key + "_rotations"]))
    return motions


def test_equals_mugl_samples_export(checkpoint, model_info, tmp_path):
    sample = str(binary("tools/mugl-sample"))
    help_text = smplx_help([sample])
    for up, flags in ups_to_check(help_text):
        for class_name, seed, upsample in (("hugging", 7, True),
                                           ("drink water", 11, False)):
            common = [sample, "-c", str(checkpoint), "--class", class_name,
                      "--count", "2", "--seed", str(seed)] + (
                          ["--upsample"] if upsample else [])
            npy_dir, out = tmp_path / f"npy_{up}_{seed}", tmp_path / f"{up}_{seed}"
            for fmt, folder, extra in (("npy", npy_dir, []),
                                       ("smplx", out, flags)):
                result = subprocess.run(
                    common + ["--format", fmt, "--out", str(folder), *extra],
                    capture_output=True, text=True, timeout=120)
                assert result.returncode == 0, result.stderr
            (archive,) = npy_dir.iterdir()
            ours = {}
            for m in motions_from_npz(archive, upsample):
                for name, arrays in zip(smplx.smplx_file_names(m, model_info),
                                        m.to_smplx(model_info, up)):
                    ours[name] = arrays
            theirs = load_files(out)
            assert sorted(theirs) == sorted(ours)
            for name in ours:
                assert_same_files(ours[name], theirs[name], CPP_TOLERANCE,
                                  f"{up} {name}")
