"""Motion.to_json / mugl_client.write_npz write mugl-client's layouts
(docs/formats.md): for the same request, the same files, keys, order and
values (within 1e-6) as `mugl-client generate --format json|npy`."""
from __future__ import annotations

import json
import subprocess
import zipfile

import numpy as np
import pytest

import mugl_client
from conftest import binary


def mugl_client_export(server, out, fmt, *args):
    result = subprocess.run(
        [str(binary("client/cli/mugl-client")), "--target", server.target,
         "generate", "--format", fmt, "--out", str(out), "--no-progress",
         *args], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    return sorted(p.name for p in out.iterdir())


def assert_same_document(ours, theirs, path=""):
    """Same keys in the same order, same values; floats within 1e-6."""
    assert type(ours) is type(theirs) or (
        isinstance(ours, (int, float)) and isinstance(theirs, (int, float))), \
        path
    if isinstance(theirs, dict):
        assert list(ours) == list(theirs), path
        for key in theirs:
            assert_same_document(ours[key], theirs[key], f"{path}.{key}")
    elif isinstance(theirs, list):
        if theirs and isinstance(theirs[0], (int, float, list)) and all(
                not isinstance(v, (str, dict, bool)) for v in theirs):
            a, b = np.array(ours, dtype=np.float64), np.array(
                theirs, dtype=np.float64)
            assert a.shape == b.shape, path
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-6, err_msg=path)
        else:
            assert len(ours) == len(theirs), path
            for i, (a, b) in enumerate(zip(ours, theirs)):
                assert_same_document(a, b, f"{path}[{i}]")
    elif isinstance(theirs, float):
        assert ours == pytest.approx(theirs, abs=1e-6), path
    else:
        assert ours == theirs, path


@pytest.mark.parametrize("frame,cli_frame", [("camera", "camera"),
                                             ("y_up_centered", "y-up")])
def test_json_equals_mugl_clients_export(server, client, model_info,
                                         tmp_path, frame, cli_frame):
    theirs_dir, ours_dir = tmp_path / "cli", tmp_path / "py"
    ours_dir.mkdir()
    names = mugl_client_export(server, theirs_dir, "json", "--class",
                               "hugging", "--count", "3", "--seed", "7",
                               "--frame", cli_frame)
    written = [m.to_json(ours_dir, model_info) for m in client.generate(
        "hugging", count=3, seed=7, frame=frame, rotations=True)]
    assert sorted(p.rsplit("/", 1)[1] for p in written) == names
    assert names == [f"hugging_seed7_{i:04d}.json" for i in range(3)]
    for name in names:
        theirs_text = (theirs_dir / name).read_text()
        ours_text = (ours_dir / name).read_text()
        assert ours_text.endswith("\n") and "\n" not in ours_text[:-1]
        theirs, ours = json.loads(theirs_text), json.loads(ours_text)
        assert theirs["frame"] == frame and "rotations" in theirs
        assert_same_document(ours, theirs)


def test_json_without_rotations_has_no_rotations_key(server, client,
                                                     model_info, tmp_path):
    theirs_dir = tmp_path / "cli"
    (name,) = mugl_client_export(server, theirs_dir, "json", "--class", "3",
                                 "--seed", "11", "--no-rotations")
    (motion,) = client.generate(3, seed=11)
    path = motion.to_json(tmp_path / "one.json", model_info)
    ours = json.loads(open(path).read())
    assert "rotations" not in ours
    assert_same_document(ours, json.loads((theirs_dir / name).read_text()))
    assert motion.file_stem() + ".json" == name


def test_npz_equals_mugl_clients_export(server, client, model_info,
                                        tmp_path):
    theirs_dir, ours_dir = tmp_path / "cli", tmp_path / "py"
    ours_dir.mkdir()
    (name,) = mugl_client_export(server, theirs_dir, "npy", "--class",
                                 "kicking", "--count", "4", "--seed", "21",
                                 "--upsample")
    motions = list(client.generate("kicking", count=4, seed=21,
                                   upsample=True, rotations=True))
    path = mugl_client.write_npz(motions, ours_dir, model_info)
    assert path.rsplit("/", 1)[1] == name == "kicking_seed21_0000-0003.npz"
    with zipfile.ZipFile(theirs_dir / name) as a, zipfile.ZipFile(path) as b:
        assert [i.filename for i in b.infolist()] == [
            i.filename for i in a.infolist()]
        assert all(i.compress_type == zipfile.ZIP_STORED
                   for i in b.infolist())
    theirs, ours = np.load(theirs_dir / name), np.load(path)
    for key in theirs.files:
        a, b = ours[key], theirs[key]
        assert a.dtype == b.dtype and a.shape == b.shape, key
        if key == "metadata":
            assert_same_document(json.loads(bytes(a).decode()),
                                 json.loads(bytes(b).decode()))
        elif a.dtype.kind == "f":
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-6, err_msg=key)
        else:
            np.testing.assert_array_equal(a, b, err_msg=key)


def test_one_archive_holds_one_frame(client, model_info, tmp_path):
    (camera,) = client.generate(2, seed=1)
    (yup,) = client.generate(2, seed=1, frame="y-up")
    with pytest.raises(ValueError, match="one archive holds motions of one "
                       "frame"):
        mugl_client.write_npz([camera, yup], tmp_path, model_info)
    assert list(tmp_path.iterdir()) == []
