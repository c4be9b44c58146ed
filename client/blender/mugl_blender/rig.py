"""Motions from the HTTP API -> keyframed armatures in the current scene.

Called by the Generate and Generate timeline operators on Blender's main
thread only (they edit bpy.data). Each motion becomes an Empty, "MUGL
<class> seed<seed> #<index>" (a timeline: "MUGL timeline seed<seed>"), the
motion's world frame, with one armature per person parented to it, so
both people stay in one frame and moving the Empty moves the pair.

Frames: the server sends the y-up frame of docs/formats.md (x right, y up,
z towards the camera, metres); Blender is z up, so a y-up point (x, y, z) is
(x, -z, y) here (a +90 degree turn about x), the people facing -Y (Blender's
front view). The armature's rest pose is the model's rest pose (upright,
the BVH files' rest pose), so each bone's local rotation is the camera-frame
local rotation F R F (F = diag(1, -1, -1)) and the root's R F, as in BVH.
"""

import json
import math

import bpy
from mathutils import Matrix, Quaternion, Vector

# y-up -> Blender's z-up, and the camera <-> y-up flip.
Y_UP_TO_BLENDER = Matrix.Rotation(math.radians(90.0), 3, "X")
FLIP = Matrix.Diagonal((1.0, -1.0, -1.0))

PERSON_COLOURS = ((0.85, 0.25, 0.2, 1.0), (0.2, 0.45, 0.9, 1.0))
PERSON_BONE_THEMES = ("THEME01", "THEME04")  # red, blue
GAP_BETWEEN_MOTIONS_M = 1.0
FIRST_FRAME = 1  # motion frame t is scene frame FIRST_FRAME + t

# The model's skeleton for files that do not carry one (plain AMASS SMPL-X
# files, smplx_import.py): the first 24 SMPL-X joints, their parents, and
# MUGL's rest pose as published (skeleton.npy, metres, SMPL-X's frame: y up,
# facing +z), which GET /v1/model also serves as restPose.
MUGL_JOINT_NAMES = (
    "pelvis", "left_hip", "right_hip", "spine1", "left_knee", "right_knee",
    "spine2", "left_ankle", "right_ankle", "spine3", "left_foot", "right_foot",
    "neck", "left_collar", "right_collar", "head", "left_shoulder",
    "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist",
    "jaw", "left_eye")
MUGL_PARENTS = (-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16,
                17, 18, 19, 15, 15)
MUGL_REST_POSE = (
    (0.0043520, -0.3389465, 0.0189982),
    (0.0762996, -0.4349189, -0.0054816),
    (-0.0728658, -0.4439012, -0.0014278),
    (0.0004243, -0.2260199, -0.0150135),
    (0.1258450, -0.7914620, -0.0197014),
    (-0.1121740, -0.7872297, -0.0234998),
    (0.0133010, -0.1085448, -0.0222463),
    (0.0765692, -1.1797630, -0.0579775),
    (-0.0940660, -1.1815386, -0.0489650),
    (-0.0003998, -0.0607562, 0.0223758),
    (0.1264401, -1.2321916, 0.0537750),
    (-0.1343536, -1.2346357, 0.0634358),
    (-0.0143461, 0.1071119, -0.0257099),
    (0.0466689, 0.0252785, 0.0085233),
    (-0.0512544, 0.0250475, 0.0017045),
    (0.0111353, 0.2531173, -0.0042268),
    (0.1611914, 0.0856840, -0.0118966),
    (-0.1481535, 0.0803675, -0.0184871),
    (0.4052041, 0.0128721, -0.0604800),
    (-0.4085430, 0.0472945, -0.0466157),
    (0.6396669, 0.0417784, -0.0648058),
    (-0.6416379, 0.0447309, -0.0638542),
    (-0.0045861, 0.2530186, -0.0097241),
    (0.0312976, 0.2958139, 0.0637968),
)


def to_blender(point):
    """A y-up point -> Blender's z-up coordinates."""
    return Y_UP_TO_BLENDER @ Vector(point)


def scene_fps(fps):
    """(fps, fps_base) for Blender: 7.5 -> (15, 2.0), 30 -> (30, 1.0)."""
    for base in range(1, 1001):
        scaled = fps * base
        if abs(scaled - round(scaled)) < 1e-4:
            return int(round(scaled)), float(base)
    return int(round(fps)), 1.0


def set_scene_timing(scene, fps, num_frames):
    """Scene rate = the motion's, frames 1..num_frames."""
    scene.render.fps, scene.render.fps_base = scene_fps(fps)
    scene.frame_start = FIRST_FRAME
    scene.frame_end = FIRST_FRAME + max(1, num_frames) - 1


def _motion_arrays(motion):
    """joints[t][p][j] (y-up Vectors), rotations[t][p][j] (Quaternions)."""
    frames, people = motion["numFrames"], motion["numPeople"]
    joints_per_person = motion["numJoints"]
    flat_j = motion["joints"]
    flat_r = motion.get("rotations") or []
    if len(flat_r) != frames * people * joints_per_person * 4:
        raise ValueError("the motion has no rotations (includeRotations)")
    joints, rotations = [], []
    for t in range(frames):
        jt, rt = [], []
        for p in range(people):
            base = (t * people + p) * joints_per_person
            jt.append([Vector(flat_j[3 * (base + j):3 * (base + j) + 3])
                       for j in range(joints_per_person)])
            rt.append([Quaternion(flat_r[4 * (base + j):4 * (base + j) + 4])
                       for j in range(joints_per_person)])
        joints.append(jt)
        rotations.append(rt)
    return joints, rotations


def _bone_tails(heads, parents):
    """A tail per joint: its first child, or half its own bone further on."""
    tails = []
    for j, head in enumerate(heads):
        children = [c for c, p in enumerate(parents) if p == j]
        tail = None
        for c in children:
            if (heads[c] - head).length > 1e-3:
                tail = heads[c].copy()
                break
        if tail is None:
            parent = parents[j]
            direction = (head - heads[parent]) if parent >= 0 else Vector((0, 0, 0.1))
            if direction.length < 1e-3:
                direction = Vector((0.0, 0.0, 0.05))
            tail = head + direction * 0.5
        tails.append(tail)
    return tails


def build_person(context, collection, name, rest, parents, names, person):
    """An armature in the rest pose `rest` (Blender coordinates), with its
    body mesh, in person `person`'s colour. Returns the armature object."""
    armature_object, tails = _build_armature(
        context, collection, name, rest, parents, names, person)
    armature_object["mugl_person"] = person
    _add_body_mesh(collection, armature_object, rest, tails, names, person)
    return armature_object


def _person_material(person):
    name = f"MUGL person {person + 1}"
    material = bpy.data.materials.get(name) or bpy.data.materials.new(name)
    material.diffuse_color = PERSON_COLOURS[person % 2]
    return material


def _add_body_mesh(collection, armature_object, heads, tails, names, person):
    """A tapered box per bone, skinned rigidly to it: armatures alone do not
    render, this makes the people visible in renders and in solid view."""
    vertices, faces = [], []
    groups = []
    for j, (head, tail) in enumerate(zip(heads, tails)):
        axis = tail - head
        length = axis.length
        if length < 1e-4:
            continue
        y = axis.normalized()
        x = y.orthogonal().normalized()
        z = y.cross(x)
        start = len(vertices)
        for end, width in ((head, 0.05 * length + 0.012), (tail, 0.02 * length + 0.006)):
            for sx, sz in ((1, 1), (-1, 1), (-1, -1), (1, -1)):
                vertices.append(end + (x * sx + z * sz) * width)
        faces += [(start + a, start + b, start + c, start + d) for a, b, c, d in
                  ((0, 1, 2, 3), (7, 6, 5, 4), (0, 4, 5, 1), (1, 5, 6, 2),
                   (2, 6, 7, 3), (3, 7, 4, 0))]
        groups.append((names[j], list(range(start, start + 8))))
    mesh = bpy.data.meshes.new(armature_object.name + " body")
    mesh.from_pydata([tuple(v) for v in vertices], [], faces)
    mesh.materials.append(_person_material(person))
    body = bpy.data.objects.new(armature_object.name + " body", mesh)
    collection.objects.link(body)
    for name, indices in groups:
        body.vertex_groups.new(name=name).add(indices, 1.0, "REPLACE")
    body.parent = armature_object
    modifier = body.modifiers.new("Armature", "ARMATURE")
    modifier.object = armature_object
    return body


def _build_armature(context, collection, name, heads, parents, names, person):
    armature = bpy.data.armatures.new(name)
    if hasattr(armature, "show_group_colors"):  # Blender 3.x
        armature.show_group_colors = True
    armature_object = bpy.data.objects.new(name, armature)
    collection.objects.link(armature_object)
    armature_object.color = PERSON_COLOURS[person % 2]
    armature_object.show_in_front = True
    tails = _bone_tails(heads, parents)
    view_layer = context.view_layer
    previous_active = view_layer.objects.active
    view_layer.objects.active = armature_object
    bpy.ops.object.mode_set(mode="EDIT")
    edit_bones = []
    for j, joint in enumerate(names):
        bone = armature.edit_bones.new(joint)
        bone.head, bone.tail, bone.roll = heads[j], tails[j], 0.0
        edit_bones.append(bone)
    for j, parent in enumerate(parents):
        if parent >= 0:
            edit_bones[j].parent = edit_bones[parent]
    bpy.ops.object.mode_set(mode="OBJECT")
    view_layer.objects.active = previous_active
    theme = PERSON_BONE_THEMES[person % 2]
    group = None
    if hasattr(armature_object.pose, "bone_groups"):  # Blender 3.x
        group = armature_object.pose.bone_groups.new(name=f"person {person + 1}")
        group.color_set = theme
    for pose_bone in armature_object.pose.bones:
        if group is not None:
            pose_bone.bone_group = group
        elif hasattr(pose_bone, "color"):  # Blender 4.0 and later
            pose_bone.color.palette = theme
        pose_bone.rotation_mode = "QUATERNION"
    return armature_object, tails


def _keyframe(action, data_path, index, group, values, first_frame):
    curve = action.fcurves.new(data_path=data_path, index=index,
                               action_group=group)
    curve.keyframe_points.add(len(values))
    coordinates = []
    for t, value in enumerate(values):
        coordinates += (first_frame + t, value)
    curve.keyframe_points.foreach_set("co", coordinates)
    curve.keyframe_points.foreach_set("interpolation", [1] * len(values))  # LINEAR
    curve.update()


def key_pose(armature_object, names, parents, frames, bone_rotation,
             root_position, rest_root, first_frame):
    """Keys frames 0..frames-1: each bone's rotation, the root's location.

    bone_rotation(t, j) is bone j's rotation at frame t in the armature's
    space, relative to its parent's (the root's to the armature): a 3x3
    Matrix acting on the rest offsets as they stand in the armature.
    root_position(t) is where the root bone's head goes (armature space);
    rest_root its rest head.
    """
    bones = armature_object.data.bones
    bases = [bones[name].matrix_local.to_3x3() for name in names]
    action = bpy.data.actions.new(armature_object.name)
    armature_object.animation_data_create().action = action
    for j, name in enumerate(names):
        basis = bases[j]
        quaternions = []
        previous = None
        for t in range(frames):
            q = (basis.transposed() @ bone_rotation(t, j) @ basis).to_quaternion()
            if previous is not None and previous.dot(q) < 0.0:
                q.negate()  # the short way between keys
            quaternions.append(q)
            previous = q
        path = f'pose.bones["{name}"].rotation_quaternion'
        for index in range(4):
            _keyframe(action, path, index, name, [q[index] for q in quaternions],
                      first_frame)
        if parents[j] < 0:
            # The root's head goes to root_position(t) = rest_root + d.
            offsets = [basis.transposed() @ (root_position(t) - rest_root)
                       for t in range(frames)]
            path = f'pose.bones["{name}"].location'
            for index in range(3):
                _keyframe(action, path, index, name, [d[index] for d in offsets],
                          first_frame)
    return action


def _animate(armature_object, motion_name, person, joints, rotations,
             rest_root, parents, names, first_frame):
    """Keys every frame of a generated motion (y-up, rotations relative to
    the y-up frame): each bone's rotation, the root's translation."""
    root = parents.index(-1)

    def bone_rotation(t, j):
        local = rotations[t][person][j].to_matrix()
        local = local @ FLIP if parents[j] < 0 else FLIP @ local @ FLIP
        return Y_UP_TO_BLENDER @ local @ Y_UP_TO_BLENDER.transposed()

    key_pose(armature_object, names, parents, len(joints), bone_rotation,
             lambda t: to_blender(joints[t][person][root]), rest_root,
             first_frame)


def build_motions(context, motions, model):
    """Creates every motion of a request side by side along Blender's x.

    Returns the Empties, one per motion (custom properties: class, seed,
    index, fps, model version). Sets the scene's fps and frame range.
    """
    names, parents, rest = _skeleton(model)
    scene = context.scene
    collection = bpy.data.collections.new(
        f"MUGL {motions[0]['className']} seed{motions[0]['seed']}")
    scene.collection.children.link(collection)
    cursor_x = 0.0
    empties = []
    for motion in motions:
        joints, rotations = _motion_arrays(motion)
        points = [to_blender(p) for frame in joints for person in frame for p in person]
        min_x = min(p.x for p in points)
        max_x = max(p.x for p in points)
        floor = min(to_blender(p).z for person in joints[0] for p in person)
        stem = f"MUGL {motion['className']} seed{motion['seed']} #{motion['index']}"
        frame_empty = bpy.data.objects.new(stem, None)
        frame_empty.empty_display_type = "ARROWS"
        frame_empty.empty_display_size = 0.3
        collection.objects.link(frame_empty)
        offset_x = cursor_x - min_x if empties else 0.0
        frame_empty.location = (offset_x, 0.0, -floor)
        cursor_x = offset_x + max_x + GAP_BETWEEN_MOTIONS_M
        for key, value in (("mugl_class", motion["className"]),
                           ("mugl_seed", str(motion["seed"])),
                           ("mugl_index", int(motion["index"])),
                           ("mugl_fps", float(motion["fps"])),
                           ("mugl_model_version", motion.get("modelVersion", ""))):
            frame_empty[key] = value
        _build_people(context, collection, frame_empty, stem, motion, joints,
                      rotations, rest, parents, names)
        empties.append(frame_empty)
    set_scene_timing(scene, float(motions[0]["fps"]),
                     max(m["numFrames"] for m in motions))
    return empties


def _skeleton(model):
    """(names, parents, rest joints in Blender's frame) of GET /v1/model."""
    names = list(model["jointNames"])
    parents = [int(p) for p in model["parents"]]
    flat_rest = model["restPose"]
    # The model's camera-frame rest pose is upright (y up), as BVH's.
    rest = [to_blender(flat_rest[3 * j:3 * j + 3]) for j in range(len(names))]
    return names, parents, rest


def _build_people(context, collection, frame_empty, stem, motion, joints,
                  rotations, rest, parents, names):
    """One keyed armature per person of `motion`, "<stem> person <n>", under
    frame_empty, each with its body mesh; returns the armatures."""
    root = parents.index(-1)
    armatures = []
    for person in range(motion["numPeople"]):
        name = f"{stem} person {person + 1}"
        armature_object, tails = _build_armature(
            context, collection, name, rest, parents, names, person)
        armature_object.parent = frame_empty
        armature_object["mugl_person"] = person
        _animate(armature_object, stem, person, joints, rotations,
                 rest[root], parents, names, FIRST_FRAME)
        _add_body_mesh(collection, armature_object, rest, tails, names, person)
        armatures.append(armature_object)
    return armatures


# The scene property listing the markers the last timeline added, so that
# the next one replaces them and leaves the user's own markers alone.
TIMELINE_MARKERS_PROPERTY = "mugl_timeline_markers"


def _replace_timeline_markers(scene, segments):
    """Markers at each segment's first frame, named after its class; the
    markers of the previous timeline (only those) are removed first."""
    try:
        previous = json.loads(scene.get(TIMELINE_MARKERS_PROPERTY, "[]"))
    except ValueError:
        previous = []
    previous = {(name, frame) for name, frame in previous}
    for marker in list(scene.timeline_markers):
        if (marker.name, marker.frame) in previous:
            scene.timeline_markers.remove(marker)
    added = []
    for segment in segments:
        frame = FIRST_FRAME + segment["firstFrame"]
        scene.timeline_markers.new(segment["className"], frame=frame)
        added.append((segment["className"], frame))
    scene[TIMELINE_MARKERS_PROPERTY] = json.dumps(added)


def build_timeline(context, answer, model):
    """A timeline (POST /v1/timelines:generate's answer, http_api's checked
    form) as one Empty, "MUGL timeline seed<seed>", with one armature per
    person keyed over the whole timeline: ONE action per person, named as
    its armature. The scene gets the timeline's fps and frame range and a
    marker at each segment's first frame named after its class. Returns
    the Empty (custom properties: seed, fps, model version, the segments
    as JSON text)."""
    motion = answer["motion"]
    names, parents, rest = _skeleton(model)
    joints, rotations = _motion_arrays(motion)
    scene = context.scene
    stem = f"MUGL timeline seed{motion['seed']}"
    collection = bpy.data.collections.new(stem)
    scene.collection.children.link(collection)
    floor = min(to_blender(p).z for person in joints[0] for p in person)
    frame_empty = bpy.data.objects.new(stem, None)
    frame_empty.empty_display_type = "ARROWS"
    frame_empty.empty_display_size = 0.3
    collection.objects.link(frame_empty)
    frame_empty.location = (0.0, 0.0, -floor)
    segments = answer["segments"]
    for key, value in (("mugl_seed", str(motion["seed"])),
                       ("mugl_fps", float(motion["fps"])),
                       ("mugl_model_version", motion.get("modelVersion", "")),
                       ("mugl_segments", json.dumps(segments))):
        frame_empty[key] = value
    _build_people(context, collection, frame_empty, stem, motion, joints,
                  rotations, rest, parents, names)
    set_scene_timing(scene, float(motion["fps"]), answer["totalFrames"])
    _replace_timeline_markers(scene, segments)
    return frame_empty
