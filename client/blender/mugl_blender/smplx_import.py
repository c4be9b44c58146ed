"""Import SMPL-X (.npz): SMPL-X parameters onto the add-on's armature.

Reads the `--format smplx` files of mugl-client, mugl-sample and the HTTP
export (schema mugl.smplx.v1, one file per person: `<stem>.npz` or
`<stem>_p1.npz` / `<stem>_p2.npz`) and plain AMASS SMPL-X files (`poses`,
`trans`, `mocap_frame_rate`; SMPL-H's `mocap_framerate` and 156 columns
too). Each file becomes one armature with the 24 joints the model moves
(pelvis .. left_eye), keyed on every frame: each bone's rotation from the
file's axis-angles, the root's location from `trans` + the rest root. The
right eye and the hands (SMPL-X joints 24..54) have no bones and are left
out (the import says so).

The rest pose is the file's `mugl_rest_joints` (SMPL-X's frame: y up,
facing +z); a file without it (plain AMASS) gets the add-on's built-in MUGL
rest pose (rig.MUGL_REST_POSE, the published skeleton.npy), which is not
that file's body shape: the import says so, and bone lengths and the
pelvis height are then those of MUGL's skeleton.

Frames: the file's world W is z up (AMASS, mugl metadata "up": "z", and
every file without metadata), which is Blender's world as it is, or y up
("up": "y"), turned +90 degrees about x into Blender's z up. The rest pose
is stood upright the same way as Generate's (y up -> z up), so with N the
file-to-Blender turn and A the y-up -> z-up turn, bone j's rotation in the
armature is A R_j A^T and the root's N R_0 A^T; the root's head goes to
N (trans + J_0). Forward kinematics of the keyed armature is then smplx's
of the file (root [R_0 | J_0], joint j = parent [R_j | J_j - J_parent],
+ trans) seen in Blender.

Main thread only (it edits bpy.data). Uses numpy (Blender bundles it).
"""

import json
import math
import os
import zipfile

import bpy
from mathutils import Matrix, Vector

from . import rig

NUM_JOINTS = 24
SMPLH_COLUMNS = 156   # root + 21 body + 30 hand joints, no jaw or eyes


class SmplxImportFailed(Exception):
    """An SMPL-X file that could not be imported, with the message."""


def _scalar(data, *keys):
    for key in keys:
        if key in data.files:
            value = data[key]
            return value.item() if value.shape == () else value.ravel()[0].item()
    return None


def read_smplx(path):
    """The file's parameters as plain values: {poses: (T, 3 * joints) numpy,
    trans: (T, 3), fps, up, rest (24, 3) or None, metadata dict or None,
    joints (22 or 24), ignored: nonzero columns left out}."""
    try:
        import numpy
    except ImportError:
        raise SmplxImportFailed("SMPL-X import needs numpy (Blender bundles it)") from None
    try:
        data = numpy.load(path, allow_pickle=False)
    except (OSError, ValueError, zipfile.BadZipFile) as error:
        raise SmplxImportFailed(f"{path} is not an .npz file: {error}") from None
    with data:
        files = set(data.files)
        if "poses" in files:
            poses = numpy.asarray(data["poses"], dtype=numpy.float64)
        elif {"root_orient", "pose_body"} <= files:
            parts = [data["root_orient"], data["pose_body"]]
            parts += [data[k] for k in ("pose_jaw", "pose_eye") if k in files]
            poses = numpy.concatenate([numpy.asarray(p, dtype=numpy.float64)
                                       for p in parts], axis=1)
        else:
            raise SmplxImportFailed(f"{path}: no poses (neither `poses` nor "
                                    "`root_orient` + `pose_body`)")
        if poses.ndim != 2 or poses.shape[0] < 1 or poses.shape[1] < 66 or \
                poses.shape[1] % 3:
            raise SmplxImportFailed(f"{path}: poses has shape {poses.shape}, "
                                    "want (frames, 3 * joints), 22 joints or more")
        frames = poses.shape[0]
        # SMPL-H's joints 22.. are the hands; SMPL-X's are jaw and left eye.
        joints = 22 if poses.shape[1] == SMPLH_COLUMNS or poses.shape[1] < 72 \
            else NUM_JOINTS
        used = poses[:, :3 * joints]
        ignored = poses[:, 3 * joints:]
        trans = (numpy.asarray(data["trans"], dtype=numpy.float64)
                 if "trans" in files else numpy.zeros((frames, 3)))
        if trans.shape != (frames, 3):
            raise SmplxImportFailed(f"{path}: trans has shape {trans.shape}, "
                                    f"want ({frames}, 3)")
        fps = _scalar(data, "mocap_frame_rate", "mocap_framerate")
        metadata = None
        if "mugl_metadata" in files:
            try:
                metadata = json.loads(str(data["mugl_metadata"]))
            except ValueError:
                raise SmplxImportFailed(f"{path}: mugl_metadata is not JSON") from None
        rest = None
        if "mugl_rest_joints" in files:
            rest = numpy.asarray(data["mugl_rest_joints"], dtype=numpy.float64)
            if rest.shape[0] < NUM_JOINTS or rest.shape[1:] != (3,):
                raise SmplxImportFailed(f"{path}: mugl_rest_joints has shape "
                                        f"{rest.shape}, want (24, 3)")
            rest = rest[:NUM_JOINTS]
    up = (metadata or {}).get("up", "z")
    if up not in ("z", "y"):
        raise SmplxImportFailed(f"{path}: mugl_metadata up {up!r} is not z or y")
    if not (numpy.all(numpy.isfinite(used)) and numpy.all(numpy.isfinite(trans))):
        raise SmplxImportFailed(f"{path}: poses or trans are not finite")
    return {"poses": used, "trans": trans, "fps": float(fps) if fps else None,
            "up": up, "rest": rest, "metadata": metadata, "joints": joints,
            "ignored_nonzero": bool(numpy.any(ignored)), "frames": frames}


def _rotation(axis_angle):
    angle = math.sqrt(sum(a * a for a in axis_angle))
    if angle < 1e-12:
        return Matrix.Identity(3)
    return Matrix.Rotation(angle, 3, Vector(axis_angle) / angle)


def _name_and_person(path, metadata):
    stem = os.path.splitext(os.path.basename(path))[0]
    if metadata:
        person = int(metadata.get("person", 1)) - 1
        name = (f"MUGL {metadata.get('class_name', stem)} seed"
                f"{metadata.get('seed', '?')} #{metadata.get('index', 0)} "
                f"person {person + 1}")
        return name, person
    person = 1 if stem.endswith("_p2") else 0
    return f"MUGL {stem}", person


def import_smplx(context, path, notes=None):
    """Imports one SMPL-X .npz as a keyed armature (and its body mesh) in a
    new collection; sets the scene's fps and frame range. `notes` (a list)
    gets what the user should know: the joints left out, a built-in rest
    pose. Returns the new objects."""
    params = read_smplx(path)
    notes = notes if notes is not None else []
    names = list(rig.MUGL_JOINT_NAMES)
    parents = list(rig.MUGL_PARENTS)
    rest = params["rest"]
    if rest is None:
        rest = rig.MUGL_REST_POSE
        notes.append(f"{os.path.basename(path)} has no mugl_rest_joints: the "
                     "add-on's built-in MUGL rest pose is used, not the "
                     "file's body shape (bone lengths and pelvis height are "
                     "MUGL's)")
    ignored = "right eye and hands" if params["joints"] == NUM_JOINTS else \
        "hands (SMPL-H: no jaw or eyes)"
    notes.append(f"{ignored} left out: the armature has the 24 joints MUGL "
                 "moves" + (" (the file rotates some of them)"
                            if params["ignored_nonzero"] else ""))
    if not params["fps"]:
        notes.append(f"{os.path.basename(path)} has no mocap_frame_rate: 30 fps")
    fps = params["fps"] or 30.0
    heads = [rig.to_blender(rest[j]) for j in range(NUM_JOINTS)]
    to_scene = rig.Y_UP_TO_BLENDER if params["up"] == "y" else Matrix.Identity(3)
    upright = rig.Y_UP_TO_BLENDER
    poses, trans = params["poses"], params["trans"]
    used = params["joints"]
    frames = params["frames"]
    # bone_rotation(t, j) for every frame, computed once.
    rotations = []
    for t in range(frames):
        row = []
        for j in range(NUM_JOINTS):
            r = _rotation(poses[t, 3 * j:3 * j + 3]) if j < used else Matrix.Identity(3)
            row.append((to_scene @ r if j == 0 else upright @ r) @ upright.transposed())
        rotations.append(row)
    rest_root = Vector(rest[0])
    root_heads = [to_scene @ (Vector(trans[t]) + rest_root) for t in range(frames)]

    name, person = _name_and_person(path, params["metadata"])
    before = set(bpy.data.objects)
    collection = bpy.data.collections.new(name)
    context.scene.collection.children.link(collection)
    if context.object is not None and context.object.mode != "OBJECT":
        bpy.ops.object.mode_set(mode="OBJECT")
    armature_object = rig.build_person(context, collection, name, heads,
                                       parents, names, person)
    rig.key_pose(armature_object, names, parents, frames,
                 lambda t, j: rotations[t][j], lambda t: root_heads[t],
                 heads[0], rig.FIRST_FRAME)
    armature_object["mugl_source"] = os.path.basename(path)
    armature_object["mugl_fps"] = fps
    armature_object["mugl_up"] = params["up"]
    armature_object["mugl_rest_pose"] = "file" if params["rest"] is not None else "built-in"
    for key in ("class_name", "seed", "index", "model_version"):
        if params["metadata"] and key in params["metadata"]:
            value = params["metadata"][key]
            armature_object[f"mugl_{key}"] = value if isinstance(value, (int, float)) \
                and abs(value) < 2 ** 31 else str(value)
    rig.set_scene_timing(context.scene, fps, frames)
    return [o for o in bpy.data.objects if o not in before]
