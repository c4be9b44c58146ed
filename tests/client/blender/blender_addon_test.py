"""The MUGL add-on in a headless Blender against a real mugl-server.

Run by blender_addon_test.sh as
  blender -b --factory-startup --python blender_addon_test.py -- \
      --mode generate|gltf|timeline --addon-zip ZIP --address 127.0.0.1:PORT \
      --down-address 127.0.0.1:PORT2 [--gltf-dir DIR]... [--screenshot PNG]
  blender -b --factory-startup --python blender_addon_test.py -- \
      --mode smplx --addon-zip ZIP --smplx-dir DIR
It installs and enables the add-on from its zip, runs its Generate operator,
and checks every bone head's world position on every frame against the
server's JSON export of the same request (1e-4 m); checks the errors an
unknown class and a server that is down report; with --screenshot renders one frame. In gltf
mode it imports the glTF/GLB files of each --gltf-dir (Import MUGL file;
each beside the JSON export of the same request) and checks them the same
way. In timeline mode it drives the Timeline section (the segment list's
operators, Generate timeline, native and 30 fps) against the server's own
answer and JSON export of the same timeline request (docs/blender.md,
"Timeline"). In smplx mode (no server) it imports every .npz under --smplx-dir
(make_smplx_files.py) with Import SMPL-X and checks every bone head on
every frame against the file's <name>.expected.json (1e-4 m) and against
forward kinematics of the file's own parameters, with the scene's fps and
frame range. Exits 0 when all passed, 1 otherwise.
"""

import argparse
import io
import json
import math
import sys
import time
import traceback
import urllib.request
import zipfile

import bpy
from mathutils import Matrix, Vector

TOLERANCE_M = 1e-4
Y_UP_TO_BLENDER = Matrix.Rotation(math.radians(90.0), 3, "X")
failures = []


def check(condition, message):
    if not condition:
        failures.append(message)
        print(f"blender_addon_test: FAIL: {message}", flush=True)
    return condition


def arguments():
    parser = argparse.ArgumentParser()
    parser.add_argument("--addon-zip", required=True)
    parser.add_argument("--address")
    parser.add_argument("--down-address")
    parser.add_argument("--mode", choices=("generate", "gltf", "smplx", "timeline"),
                        default="generate")
    parser.add_argument("--smplx-dir")
    parser.add_argument("--gltf-dir", action="append", default=[])
    parser.add_argument("--screenshot")
    return parser.parse_args(sys.argv[sys.argv.index("--") + 1:])


def json_export(address, request):
    """The server's format=json export of request: {index: motion JSON}."""
    body = json.dumps(request).encode("utf-8")
    http_request = urllib.request.Request(
        f"http://{address}/v1/motions:export?format=json", data=body,
        headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(http_request, timeout=60) as response:
        data = response.read()
    if data[:2] == b"PK":
        with zipfile.ZipFile(io.BytesIO(data)) as archive:
            files = [json.loads(archive.read(n)) for n in archive.namelist()]
    else:
        files = [json.loads(data)]
    return {int(f["index"]): f for f in files}


def expected_point(point):
    return Y_UP_TO_BLENDER @ Vector(point)


def max_bone_error(armature, frame_of, person, export, first_frame):
    """Largest |bone head - JSON joint| over every frame and bone, with the
    positions taken in frame_of's space (the motion's world frame)."""
    scene = bpy.context.scene
    names = export["joint_names"]
    worst = 0.0
    for t in range(export["num_frames"]):
        scene.frame_set(first_frame + t)
        depsgraph = bpy.context.evaluated_depsgraph_get()
        evaluated = armature.evaluated_get(depsgraph)
        to_frame = (frame_of.matrix_world.inverted() if frame_of is not None
                    else Matrix.Identity(4)) @ evaluated.matrix_world
        for j, name in enumerate(names):
            got = to_frame @ evaluated.pose.bones[name].head
            want = expected_point(export["joints"][t][person][j])
            worst = max(worst, (got - want).length)
    return worst


def run_generate(settings, address, class_name, count, seed, upsample):
    settings.server_address = address
    settings.class_name = class_name
    settings.count = count
    settings.seed = seed
    settings.viewpoint = 0
    settings.upsample = upsample
    settings.timeout_s = 20.0
    before = set(bpy.data.objects)
    started = time.monotonic()
    result = bpy.ops.mugl.generate()
    print(f"blender_addon_test: generate {class_name} count={count} "
          f"upsample={upsample}: {result} in {time.monotonic() - started:.2f} s")
    return [o for o in bpy.data.objects if o not in before]


def test_generate(args, settings):
    # The upsampled motion first, removed after its check, so that the
    # native pair is the scene the screenshot shows.
    for upsample, count in ((True, 1), (False, 2)):
        for leftover in [o for o in bpy.data.objects if o.name.startswith("MUGL ")]:
            bpy.data.objects.remove(leftover)
        new = run_generate(settings, args.address, "hugging", count, 7, upsample)
        export = json_export(args.address, {
            "className": "hugging", "count": count, "seed": "7", "viewpoint": 0,
            "frame": "COORDINATE_FRAME_Y_UP_CENTERED", "upsample": upsample,
            "includeRotations": True})
        empties = sorted((o for o in new if o.type == "EMPTY"), key=lambda o: o["mugl_index"])
        check(len(empties) == count, f"{count} motion frames, got {len(empties)}")
        scene = bpy.context.scene
        fps = export[0]["fps"]
        check(abs(scene.render.fps / scene.render.fps_base - fps) < 1e-6,
              f"scene fps {scene.render.fps}/{scene.render.fps_base} != {fps}")
        longest = max(e["num_frames"] for e in export.values())
        check(scene.frame_start == 1 and scene.frame_end == longest,
              f"frame range {scene.frame_start}..{scene.frame_end}, want 1..{longest}")
        for empty in empties:
            motion = export[empty["mugl_index"]]
            people = sorted((o for o in empty.children if o.type == "ARMATURE"),
                            key=lambda o: o.name)
            check(len(people) == motion["num_people"],
                  f"{empty.name}: {len(people)} armatures, want {motion['num_people']}")
            for person, armature in enumerate(people):
                want_name = (f"MUGL hugging seed7 #{motion['index']} person {person + 1}")
                check(armature.name == want_name, f"name {armature.name!r} != {want_name!r}")
                check(len(armature.data.bones) == 24, f"{armature.name}: 24 bones")
                error = max_bone_error(armature, empty, person, motion, 1)
                print(f"blender_addon_test: {armature.name} ({motion['num_frames']} "
                      f"frames, {fps:g} fps): max bone head error {error:.2e} m")
                check(error <= TOLERANCE_M, f"{armature.name}: error {error:.3e} m")
            if len(people) == 2:
                colours = [p.pose.bones[0].bone_group.color_set for p in people]
                check(colours[0] != colours[1], f"people share a colour: {colours}")
        if count == 2:
            check(abs(empties[0].location.x - empties[1].location.x) > 0.5,
                  "the two motions are side by side")


def expect_error(settings, address, class_name, needle, timeout_s):
    settings.server_address = address
    settings.class_name = class_name
    settings.count = 1
    settings.timeout_s = timeout_s
    started = time.monotonic()
    try:
        bpy.ops.mugl.generate()
    except RuntimeError as error:
        elapsed = time.monotonic() - started
        text = str(error)
        print(f"blender_addon_test: {class_name!r} at {address}: report {text!r} "
              f"after {elapsed:.2f} s")
        check(text.startswith("Error:"), f"not an ERROR report: {text!r}")
        check(needle in text, f"{needle!r} not in the report {text!r}")
        check(elapsed < timeout_s + 2.0, f"the report took {elapsed:.1f} s")
        return
    check(False, f"{class_name!r} at {address}: no ERROR report")


def test_errors(args, settings):
    expect_error(settings, args.address, "no such class", "unknown class", 5.0)
    expect_error(settings, args.down_address, "hugging", "cannot reach mugl-server", 5.0)


def test_gltf(args):
    import glob
    import os
    paths = sorted(p for d in args.gltf_dir for p in glob.glob(os.path.join(d, "*.gl*")))
    check(paths, f"no glTF files in {args.gltf_dir}")
    for path in paths:
        stem = os.path.splitext(path)[0]
        with open(stem + ".json") as stream:
            export = json.load(stream)
        clear_scene()
        before = set(bpy.data.objects)
        result = bpy.ops.mugl.import_file(filepath=path)
        check(result == {"FINISHED"}, f"import {path}: {result}")
        new = [o for o in bpy.data.objects if o not in before]
        armatures = [o for o in new if o.type == "ARMATURE"]
        check(len(armatures) == export["num_people"],
              f"{path}: {len(armatures)} armatures, want {export['num_people']}")
        scene = bpy.context.scene
        check(abs(scene.render.fps / scene.render.fps_base - export["fps"]) < 1e-6,
              f"{path}: scene fps {scene.render.fps}/{scene.render.fps_base}")
        check(scene.frame_end - scene.frame_start + 1 == export["num_frames"],
              f"{path}: frames {scene.frame_start}..{scene.frame_end}")
        for armature in armatures:
            check(armature.animation_data and armature.animation_data.action,
                  f"{armature.name}: no active action")
            # Which person: the one whose joints the frame-1 pose matches.
            errors = [max_bone_error(armature, None, p, export, 1)
                      for p in range(export["num_people"])]
            error = min(errors)
            print(f"blender_addon_test: {os.path.basename(path)} {armature.name}: "
                  f"max bone head error {error:.2e} m")
            check(error <= TOLERANCE_M, f"{path} {armature.name}: error {error:.3e} m")


def smplx_fk(path):
    """(T, 24, 3) in Blender's world: smplx's forward kinematics of the
    file's parameters (Rodrigues; root [R_0 | J_0], joint j = parent
    [R_j | J_j - J_parent], + trans) on its mugl_rest_joints or the
    add-on's built-in rest pose, the right eye and hands left out; y-up
    files turned z up."""
    import numpy as np
    from mugl_blender import rig
    with np.load(path) as z:
        poses = np.asarray(z["poses"], dtype=np.float64)
        trans = np.asarray(z["trans"], dtype=np.float64)
        rest = (np.asarray(z["mugl_rest_joints"], dtype=np.float64)
                if "mugl_rest_joints" in z.files else np.array(rig.MUGL_REST_POSE))
        up = (json.loads(str(z["mugl_metadata"]))["up"]
              if "mugl_metadata" in z.files else "z")
    used = 22 if poses.shape[1] == 156 else 24
    aa = np.zeros((len(poses), 24, 3))
    aa[:, :used] = poses[:, :3 * used].reshape(len(poses), used, 3)
    angle = np.linalg.norm(aa, axis=-1, keepdims=True)
    x, y, z_ = np.moveaxis(aa / np.where(angle > 0, angle, 1), -1, 0)
    zero = np.zeros_like(x)
    k = np.stack([zero, -z_, y, z_, zero, -x, -y, x, zero], -1).reshape(
        aa.shape[:-1] + (3, 3))
    local = (np.eye(3) + np.sin(angle)[..., None] * k +
             (1 - np.cos(angle))[..., None] * (k @ k))
    parents = rig.MUGL_PARENTS
    world_r = np.empty_like(local)
    joints = np.empty(aa.shape)
    for j, parent in enumerate(parents):
        if parent < 0:
            world_r[:, j], joints[:, j] = local[:, j], rest[j]
        else:
            world_r[:, j] = world_r[:, parent] @ local[:, j]
            joints[:, j] = joints[:, parent] + np.einsum(
                "tab,b->ta", world_r[:, parent], rest[j] - rest[parent])
    joints += trans[:, None, :]
    if up == "y":
        joints = joints @ np.array(Y_UP_TO_BLENDER).T
    return joints


def max_smplx_error(armature, joints):
    """Largest |bone head - joints[t][j]| (world) over every frame, bone."""
    from mugl_blender import rig
    scene = bpy.context.scene
    worst = 0.0
    for t in range(len(joints)):
        scene.frame_set(1 + t)
        evaluated = armature.evaluated_get(bpy.context.evaluated_depsgraph_get())
        for j, name in enumerate(rig.MUGL_JOINT_NAMES):
            got = evaluated.matrix_world @ evaluated.pose.bones[name].head
            worst = max(worst, (got - Vector(joints[t][j])).length)
    return worst


def test_smplx(args):
    import glob
    import os
    paths = sorted(glob.glob(os.path.join(args.smplx_dir, "**", "*.npz"),
                             recursive=True))
    check(len(paths) >= 5, f"{len(paths)} SMPL-X files in {args.smplx_dir}")
    for path in paths:
        name = os.path.relpath(path, args.smplx_dir)
        with open(path[:-len(".npz")] + ".expected.json") as stream:
            expected = json.load(stream)
        clear_scene()
        before = set(bpy.data.objects)
        result = bpy.ops.mugl.import_smplx(filepath=path)
        check(result == {"FINISHED"}, f"import {name}: {result}")
        armatures = [o for o in bpy.data.objects
                     if o not in before and o.type == "ARMATURE"]
        if not check(len(armatures) == 1, f"{name}: {len(armatures)} armatures"):
            continue
        armature = armatures[0]
        frames = len(expected["joints"])
        scene = bpy.context.scene
        check(abs(scene.render.fps / scene.render.fps_base - expected["fps"]) < 1e-6,
              f"{name}: scene fps {scene.render.fps}/{scene.render.fps_base}, "
              f"want {expected['fps']}")
        check(scene.frame_start == 1 and scene.frame_end == frames,
              f"{name}: frames {scene.frame_start}..{scene.frame_end}, want 1..{frames}")
        check(len(armature.data.bones) == 24, f"{name}: {len(armature.data.bones)} bones")
        check(armature["mugl_rest_pose"] == expected["rest"],
              f"{name}: rest pose {armature['mugl_rest_pose']}, want {expected['rest']}")
        error = max_smplx_error(armature, expected["joints"])
        fk_error = max_smplx_error(armature, smplx_fk(path))
        print(f"blender_addon_test: SMPL-X {name} -> {armature.name} ({frames} frames, "
              f"{expected['fps']:g} fps, rest {expected['rest']}): max bone head "
              f"error {error:.2e} m against the motion, {fk_error:.2e} m against "
              "the file's forward kinematics")
        check(error <= TOLERANCE_M, f"{name}: error {error:.3e} m")
        check(fk_error <= TOLERANCE_M, f"{name}: FK error {fk_error:.3e} m")
    # Import MUGL file takes them too; a file that is no .npz is an ERROR.
    clear_scene()
    check(bpy.ops.mugl.import_file(filepath=paths[0]) == {"FINISHED"},
          "Import MUGL file on an SMPL-X .npz")
    bogus = os.path.join(args.smplx_dir, "not-an-npz.npz")
    with open(bogus, "wb") as stream:
        stream.write(b"not a zip")
    try:
        bpy.ops.mugl.import_smplx(filepath=bogus)
        check(False, "a corrupt .npz imported without an ERROR report")
    except RuntimeError as error:
        check("is not an .npz file" in str(error), f"corrupt .npz: {error}")


def timeline_answer(address, request, export_format=None):
    """POST /v1/timelines:generate (?format=) of request: the JSON answer,
    or the export's bytes."""
    url = f"http://{address}/v1/timelines:generate"
    if export_format:
        url += f"?format={export_format}"
    http_request = urllib.request.Request(
        url, data=json.dumps(request).encode("utf-8"),
        headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(http_request, timeout=60) as response:
        data = response.read()
    return data if export_format else json.loads(data)


TIMELINE_SEGMENTS = (("walking towards", 3.0), ("shaking hands", 0.0),
                     ("hugging", 2.0))


def test_timeline(args, settings):
    """The Timeline section: the list's operators, then Generate timeline
    against the server's own answer and JSON export of the same request:
    one Empty, one armature per person with ONE action over every frame,
    bone heads within 1e-4 m, the scene's fps and frame range, a marker per
    segment named after its class; generating again replaces only the
    add-on's markers; the errors."""
    from mugl_blender import http_api
    for name in ("MUGL_PT_timeline", "MUGL_UL_timeline_segments"):
        check(hasattr(bpy.types, name), f"{name} is not registered")
    segments = settings.timeline_segments
    segments.clear()
    settings.timeline_index = 0
    check(bpy.ops.mugl.generate_timeline.poll(), "Generate timeline cannot run")
    try:
        bpy.ops.mugl.generate_timeline()
        check(False, "an empty timeline generated without an ERROR report")
    except RuntimeError as error:
        check("no segments" in str(error), f"empty timeline: {error}")
    # Add, move, remove: the list ends as TIMELINE_SEGMENTS.
    for class_name, seconds in TIMELINE_SEGMENTS + (("clapping", 1.0),):
        settings.timeline_index = len(segments) - 1
        bpy.ops.mugl.timeline_segment_add(class_name=class_name, seconds=seconds)
    settings.timeline_index = 3
    bpy.ops.mugl.timeline_segment_move(direction="UP")
    order = [s.class_name for s in segments]
    check(order == ["walking towards", "shaking hands", "clapping", "hugging"] and
          settings.timeline_index == 2, f"after moving up: {order}, {settings.timeline_index}")
    bpy.ops.mugl.timeline_segment_move(direction="DOWN")
    check(settings.timeline_index == 3, f"after moving down: {settings.timeline_index}")
    bpy.ops.mugl.timeline_segment_remove()
    listed = [(s.class_name, round(s.seconds, 3)) for s in segments]
    check(listed == list(TIMELINE_SEGMENTS), f"the list is {listed}")
    settings.timeline_index = 0
    settings.class_name = "clapping"
    bpy.ops.mugl.timeline_segment_add()  # the panel's class, after the first
    check([s.class_name for s in segments][:2] == ["walking towards", "clapping"],
          f"add after the selected: {[s.class_name for s in segments]}")
    settings.timeline_index = 1
    bpy.ops.mugl.timeline_segment_remove()
    print(f"blender_addon_test: timeline list {[(s.class_name, s.seconds) for s in segments]}")

    scene = bpy.context.scene
    scene.timeline_markers.new("mine", frame=5)  # the user's own marker
    for upsample in (True, False):
        clear_scene()
        for action in [a for a in bpy.data.actions if a.users == 0]:
            bpy.data.actions.remove(action)  # the last run's, so names repeat
        settings.server_address = args.address
        settings.seed = 7
        settings.viewpoint = 0
        settings.upsample = upsample
        settings.timeout_s = 20.0
        before = set(bpy.data.objects)
        actions_before = set(bpy.data.actions)
        started = time.monotonic()
        result = bpy.ops.mugl.generate_timeline()
        print(f"blender_addon_test: generate timeline upsample={upsample}: {result} "
              f"in {time.monotonic() - started:.2f} s")
        check(result == {"FINISHED"}, f"generate timeline: {result}")
        request = http_api.timeline_request(TIMELINE_SEGMENTS, 7, 0, upsample)
        answer = timeline_answer(args.address, request)
        export = json.loads(timeline_answer(args.address, request, "json"))
        total = answer["totalFrames"]
        check(export["num_frames"] == total, f"export {export['num_frames']} frames, "
              f"the answer {total}")
        new = [o for o in bpy.data.objects if o not in before]
        empties = [o for o in new if o.type == "EMPTY"]
        if not check(len(empties) == 1, f"{len(empties)} timeline Empties"):
            continue
        empty = empties[0]
        check(empty.name == "MUGL timeline seed7", f"the Empty is {empty.name!r}")
        people = sorted((o for o in empty.children if o.type == "ARMATURE"),
                        key=lambda o: o.name)
        check(len(people) == export["num_people"] == 2,
              f"{len(people)} armatures, {export['num_people']} people")
        new_actions = [a for a in bpy.data.actions if a not in actions_before]
        check(len(new_actions) == len(people),
              f"{len(new_actions)} new actions for {len(people)} people")
        fps = export["fps"]
        check(abs(scene.render.fps / scene.render.fps_base - fps) < 1e-6,
              f"scene fps {scene.render.fps}/{scene.render.fps_base} != {fps}")
        check(scene.frame_start == 1 and scene.frame_end == total,
              f"frame range {scene.frame_start}..{scene.frame_end}, want 1..{total}")
        for person, armature in enumerate(people):
            action = armature.animation_data.action
            check(action is not None and action.name == armature.name,
                  f"{armature.name}: action {action and action.name!r}")
            low, high = action.frame_range
            check(low == 1 and high == total,
                  f"{armature.name}: action frames {low}..{high}, want 1..{total}")
            error = max_bone_error(armature, empty, person, export, 1)
            print(f"blender_addon_test: {armature.name} ({total} frames, {fps:g} fps): "
                  f"max bone head error {error:.2e} m")
            check(error <= TOLERANCE_M, f"{armature.name}: error {error:.3e} m")
        want = sorted([(s["className"], 1 + s.get("firstFrame", 0))
                       for s in answer["segments"]] + [("mine", 5)],
                      key=lambda m: (m[1], m[0]))
        got = sorted(((m.name, m.frame) for m in scene.timeline_markers),
                     key=lambda m: (m[1], m[0]))
        check(got == want, f"markers {got}, want {want}")
        segments_json = json.loads(empty["mugl_segments"])
        check([s["className"] for s in segments_json] ==
              [name for name, _ in TIMELINE_SEGMENTS], f"mugl_segments {segments_json}")
        print(f"blender_addon_test: timeline upsample={upsample}: {total} frames at "
              f"{fps:g} fps, markers {got}")

    # The server's message names the segment.
    settings.timeline_index = 1
    bpy.ops.mugl.timeline_segment_add(class_name="waltzing", seconds=1.0)
    try:
        bpy.ops.mugl.generate_timeline()
        check(False, "an unknown segment class generated without an ERROR report")
    except RuntimeError as error:
        text = str(error)
        print(f"blender_addon_test: unknown segment class: report {text!r}")
        check("segments[2].class_name" in text and "unknown class" in text,
              f"the report does not name the segment: {text!r}")
    settings.server_address = args.down_address
    try:
        bpy.ops.mugl.generate_timeline()
        check(False, "a server that is down gave no ERROR report")
    except RuntimeError as error:
        check("cannot reach mugl-server" in str(error), f"server down: {error}")


def clear_scene():
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj)


def export_files(address, request, export_format):
    """The files of ?format=export_format&index=0: {name: bytes}."""
    body = json.dumps(request).encode("utf-8")
    http_request = urllib.request.Request(
        f"http://{address}/v1/motions:export?format={export_format}&index=0",
        data=body, headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(http_request, timeout=60) as response:
        data = response.read()
    with zipfile.ZipFile(io.BytesIO(data)) as archive:
        return {name: archive.read(name) for name in archive.namelist()}


def test_bvh_import(args):
    """Import MUGL file on the BVH export: Blender 3.4's importer needs the
    add-on's 'rU' workaround; both people land in one world frame."""
    import os
    import tempfile
    request = {"className": "hugging", "count": 1, "seed": "7",
               "frame": "COORDINATE_FRAME_Y_UP_CENTERED", "includeRotations": True}
    export = json_export(args.address, request)[0]
    clear_scene()
    folder = tempfile.mkdtemp(prefix="mugl-bvh-")
    for name, data in sorted(export_files(args.address, request, "bvh").items()):
        path = os.path.join(folder, name)
        with open(path, "wb") as stream:
            stream.write(data)
        before = set(bpy.data.objects)
        result = bpy.ops.mugl.import_file(filepath=path)
        check(result == {"FINISHED"}, f"import {name}: {result}")
        armatures = [o for o in bpy.data.objects if o not in before and o.type == "ARMATURE"]
        check(len(armatures) == 1, f"{name}: {len(armatures)} armatures")
        person = 1 if name.endswith("_p2.bvh") else 0
        for armature in armatures:
            error = max_bone_error(armature, None, person, export, 1)
            print(f"blender_addon_test: {name}: max bone head error {error:.2e} m")
            check(error <= TOLERANCE_M, f"{name}: error {error:.3e} m")
    scene = bpy.context.scene
    check(scene.frame_start == 1 and scene.frame_end == export["num_frames"],
          f"BVH frame range {scene.frame_start}..{scene.frame_end}")
    check(abs(scene.render.fps / scene.render.fps_base - export["fps"]) < 1e-6,
          f"BVH scene fps {scene.render.fps}/{scene.render.fps_base}")


def render_screenshot(path):
    """One frame of the generated scene, small, for docs/blender.md."""
    scene = bpy.context.scene
    scene.frame_set(scene.frame_start + (scene.frame_end - scene.frame_start) // 2)
    camera_data = bpy.data.cameras.new("screenshot")
    camera = bpy.data.objects.new("screenshot", camera_data)
    scene.collection.objects.link(camera)
    for name in ("Cube",):
        if name in bpy.data.objects:
            bpy.data.objects.remove(bpy.data.objects[name])
    empties = [o for o in bpy.data.objects if o.type == "EMPTY" and o.name.startswith("MUGL ")]
    centre = sum((e.location for e in empties), Vector()) / max(1, len(empties))
    centre.z = 0.8
    camera.location = centre + Vector((1.0, -5.5, 1.0))
    camera.rotation_euler = (centre - camera.location).to_track_quat("-Z", "Y").to_euler()
    scene.camera = camera
    floor = bpy.data.meshes.new("floor")
    floor.from_pydata([(-4, -4, 0), (8, -4, 0), (8, 6, 0), (-4, 6, 0)], [], [(0, 1, 2, 3)])
    scene.collection.objects.link(bpy.data.objects.new("floor", floor))
    scene.render.resolution_x, scene.render.resolution_y = 640, 360
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "PNG"
    scene.render.image_settings.color_mode = "RGB"
    scene.render.image_settings.compression = 100
    scene.render.filepath = path
    for engine in ("BLENDER_WORKBENCH", "BLENDER_EEVEE", "CYCLES"):
        scene.render.engine = engine
        if engine == "CYCLES":
            scene.cycles.samples = 16
            scene.cycles.device = "CPU"
        try:
            bpy.ops.render.render(write_still=True)
            print(f"blender_addon_test: screenshot {path} rendered with {engine}")
            return
        except RuntimeError as error:
            print(f"blender_addon_test: {engine} cannot render here: {error}")
    print("blender_addon_test: no render engine works headless; no screenshot")


def main():
    args = arguments()
    bpy.ops.preferences.addon_install(filepath=args.addon_zip, overwrite=True)
    bpy.ops.preferences.addon_enable(module="mugl_blender")
    check(hasattr(bpy.context.scene, "mugl"), "the add-on is not enabled")
    if args.mode == "smplx":
        test_smplx(args)
        return
    settings = bpy.context.scene.mugl
    settings.server_address = args.address
    bpy.ops.mugl.refresh_classes()
    from mugl_blender import properties
    check(len(properties.ACTION_NAMES) == 120 and "hugging" in properties.ACTION_NAMES,
          f"class list: {len(properties.ACTION_NAMES)} names")
    hits = properties.search_action_names(None, bpy.context, "HUG")
    check(hits == ["hugging"], f"search 'HUG': {hits}")
    if args.mode == "generate":
        test_errors(args, settings)
        test_generate(args, settings)
        if args.screenshot:
            render_screenshot(args.screenshot)
        test_bvh_import(args)
    elif args.mode == "timeline":
        test_timeline(args, settings)
    else:
        test_gltf(args)


try:
    main()
except Exception:
    traceback.print_exc()
    failures.append("exception")
print(f"blender_addon_test: {'FAILED' if failures else 'passed'} "
      f"({len(failures)} failures)", flush=True)
sys.stdout.flush()
import os  # noqa: E402
os._exit(1 if failures else 0)
