"""The SMPL-X files blender_addon_test.py imports in its smplx mode, made
outside Blender with Debian's Python and the build tree's mugl_client:

  make_smplx_files.py --out DIR [--address 127.0.0.1:PORT]

writes into DIR, each .npz beside a <name>.expected.json holding the joints
its armature must reproduce in Blender's world ({"joints": [T][24][3],
"fps", "rest": "file" or "built-in"}):
- write_smplx of synthetic motions (tests/client/python/smplx_support.py):
  a two-person camera-frame motion at 7.5 fps, z up (_p1, _p2), and a
  one-person y-up motion at 30 fps, y up; expected: the motions' joints;
- a plain AMASS-style SMPL-X file (poses 165 with nonzero hands, trans,
  mocap_frame_rate 60, betas 16, savez_compressed, no mugl_* keys) and an
  SMPL-H-style one (poses 156, mocap_framerate): expected: forward
  kinematics of their parameters on MUGL's published rest pose (the
  add-on's built-in one) within the right eye / hands left out;
- with --address, the server's HTTP SMPL-X export (format=smplx, up z and
  y, hugging seed 7 and drink water seed 11), expected: the server's JSON
  export (y-up) turned z up; passed over with a message while the server
  has no SMPL-X export.
Exits 0, or 1 with a message."""
from __future__ import annotations

import argparse
import io
import json
import os
import pathlib
import sys
import urllib.error
import urllib.request
import zipfile

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "python"))

import mugl_client  # noqa: E402
from smplx_support import (A, expected_world_joints,  # noqa: E402
                           forward_kinematics, model_info,
                           published_rest_pose, rodrigues, synthetic_motion)


def blender_world(world, up):
    """File-world points -> Blender's (z up as is; y up turned by A)."""
    return world @ A.T if up == "y" else world


def write_expected(path, joints, fps, rest):
    with open(str(path)[:-len(".npz")] + ".expected.json", "w") as f:
        json.dump({"joints": np.asarray(joints).tolist(), "fps": fps,
                   "rest": rest}, f)


def fk_of(poses, trans, rest, joints_used):
    local = np.zeros((poses.shape[0], 24, 3))
    local[:, :joints_used] = poses[:, :3 * joints_used].reshape(
        -1, joints_used, 3)
    return forward_kinematics(rest, rodrigues(local)) + trans[:, None, :]


def synthetic_files(out):
    info = model_info()
    pair = synthetic_motion(info, frames=10, people=2, frame="camera", seed=7)
    one = synthetic_motion(info, frames=13, people=1, frame="y_up_centered",
                           seed=5, upsampled=True, index=1)
    made = []
    for motion, up in ((pair, "z"), (one, "y")):
        paths = mugl_client.write_smplx(motion, out, info, up=up)
        world = expected_world_joints(motion, up)
        for p, path in enumerate(paths):
            write_expected(path, blender_world(world[:, p], up), motion.fps,
                           "file")
        made += paths
    # AMASS's own files: no mugl keys, z up, compressed, 16 betas, hands.
    rest = published_rest_pose().astype(np.float64)
    (arrays,) = one.to_smplx(info, "z")
    poses = arrays["poses"].copy()
    poses[:, 75:] = 0.05  # hand poses the armature has no bones for
    amass = out / "amass_style_poses.npz"
    np.savez_compressed(amass, poses=poses, trans=arrays["trans"],
                        betas=np.zeros(16), num_betas=np.array(16),
                        gender=np.array("male"),
                        surface_model_type=np.array("smplx"),
                        mocap_frame_rate=np.array(60.0),
                        mocap_time_length=np.array(len(poses) / 60.0))
    write_expected(amass, fk_of(poses, arrays["trans"], rest, 24), 60.0,
                   "built-in")
    smplh = out / "smplh_style_poses.npz"
    smplh_poses = np.concatenate([poses[:, :66], poses[:, 75:]], axis=1)
    np.savez(smplh, poses=smplh_poses, trans=arrays["trans"],
             mocap_framerate=np.array(120.0), gender=np.array("female"))
    write_expected(smplh, fk_of(smplh_poses, arrays["trans"], rest, 22),
                   120.0, "built-in")
    return made + [str(amass), str(smplh)]


def post(address, query, body):
    request = urllib.request.Request(
        f"http://{address}/v1/motions:export?{query}",
        data=json.dumps(body).encode("utf-8"),
        headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(request, timeout=60) as response:
        return response.read()


def files_of(data, name):
    if data[:2] == b"PK" and name.endswith(".zip"):
        with zipfile.ZipFile(io.BytesIO(data)) as archive:
            return {n: archive.read(n) for n in archive.namelist()}
    return {name: data}


def http_files(out, address):
    made = []
    for class_name, seed in (("hugging", "7"), ("drink water", "11")):
        body = {"className": class_name, "count": 1, "seed": seed,
                "frame": "COORDINATE_FRAME_Y_UP_CENTERED",
                "includeRotations": True}
        export = json.loads(post(address, "format=json&index=0", body))
        yup = np.array(export["joints"], dtype=np.float64)  # (T, P, 24, 3)
        for up in ("z", "y"):
            try:
                data = post(address, f"format=smplx&index=0&up={up}", body)
            except urllib.error.HTTPError as error:
                text = error.read().decode("utf-8", "replace")
                if error.code == 400 and "format" in text:
                    print(f"make_smplx_files: the server has no SMPL-X "
                          f"export yet ({text.strip()}); its files are not "
                          "imported")
                    return made
                raise
            folder = out / f"http_{up}"
            folder.mkdir(exist_ok=True)
            stem = f"{export['class_name'].replace(' ', '_')}_seed{seed}_0000"
            name = stem + (".zip" if export["num_people"] == 2 else ".npz")
            for member, content in sorted(files_of(data, name).items()):
                path = folder / member
                path.write_bytes(content)
                person = 1 if member.endswith("_p2.npz") else 0
                write_expected(path, yup[:, person] @ A.T, export["fps"],
                               "file")
                made.append(str(path))
    return made


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--out", required=True)
    parser.add_argument("--address")
    args = parser.parse_args()
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    made = synthetic_files(out)
    if args.address:
        made += http_files(out, args.address)
    for path in made:
        print(f"make_smplx_files: {os.path.relpath(path, out)}")


if __name__ == "__main__":
    main()
