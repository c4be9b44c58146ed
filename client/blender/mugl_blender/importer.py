"""Import MUGL file: glTF/GLB through Blender's glTF importer, BVH through
its BVH importer, each followed by the fixes that make the result play as
the Generate operator's armatures do (motion frame t at scene frame 1 + t,
the scene at the motion's fps, every person's action active); SMPL-X .npz
files through smplx_import.py.

Main thread only (it runs bpy.ops and edits bpy.data).
"""

import builtins
import json
import os
import struct

import bpy

from . import rig, smplx_import


class ImportFailed(Exception):
    """An import that could not be done, with the message to report."""


def _gltf_document(path):
    """The glTF JSON of a .gltf or .glb file."""
    with open(path, "rb") as stream:
        data = stream.read()
    if data[:4] == b"glTF":
        if len(data) < 20:
            raise ImportFailed(f"{path}: a truncated GLB file")
        length, kind = struct.unpack_from("<II", data, 12)
        if kind != 0x4E4F534A:  # "JSON"
            raise ImportFailed(f"{path}: the GLB's first chunk is not JSON")
        data = data[20:20 + length]
    try:
        return json.loads(data.decode("utf-8"))
    except ValueError:
        raise ImportFailed(f"{path} is not a glTF file") from None


def gltf_fps(document):
    """The frame rate of the first animation: its keys are one frame apart
    (extras.fps when the exporter wrote it)."""
    for holder in [document.get("extras")] + [a.get("extras") for a in
                                               document.get("animations", [])]:
        if isinstance(holder, dict) and holder.get("fps"):
            return float(holder["fps"])
    animations = document.get("animations") or []
    if not animations or not animations[0].get("samplers"):
        return None
    accessor = document["accessors"][animations[0]["samplers"][0]["input"]]
    count, low, high = accessor["count"], accessor["min"][0], accessor["max"][0]
    if count < 2 or high <= low:
        return None
    return (count - 1) / (high - low)


def _activate_nla_actions(objects):
    """Blender's glTF importer leaves all but one action in NLA tracks: give
    each object with none active the action of its first strip."""
    for obj in objects:
        data = obj.animation_data
        if data is None or data.action is not None:
            continue
        for track in list(data.nla_tracks):
            if track.strips:
                data.action = track.strips[0].action
                data.nla_tracks.remove(track)
                break


def _retime(objects, import_fps, motion_fps):
    """Keys at t * import_fps (the importer's frames) -> frame 1 + t at
    motion_fps; returns the number of motion frames."""
    scale = motion_fps / import_fps
    last = 0.0
    actions = {o.animation_data.action for o in objects
               if o.animation_data and o.animation_data.action}
    for action in actions:
        for curve in action.fcurves:
            for key in curve.keyframe_points:
                for point in (key.co, key.handle_left, key.handle_right):
                    point.x = rig.FIRST_FRAME + point.x * scale
                last = max(last, key.co.x)
            curve.update()
    return int(round(last)) - rig.FIRST_FRAME + 1


def _run_gltf_importer(path):
    """Blender 3.4's glTF importer uses numpy.bool for meshes, which numpy
    1.24 removed (Debian 12's Blender runs on the system numpy 1.24; the
    official builds bundle an older one). Give it the builtin bool for the
    length of the import call only, as numpy.bool was."""
    try:
        import numpy
    except ImportError:
        return bpy.ops.import_scene.gltf(filepath=path)
    missing = not hasattr(numpy, "bool") or "bool" in getattr(
        numpy, "__former_attrs__", {})
    if missing:
        numpy.bool = bool
    try:
        return bpy.ops.import_scene.gltf(filepath=path)
    finally:
        if missing:
            del numpy.bool


def import_gltf(context, path):
    document = _gltf_document(path)
    motion_fps = gltf_fps(document)
    before = set(bpy.data.objects)
    result = _run_gltf_importer(path)
    if "FINISHED" not in result:
        raise ImportFailed(f"Blender's glTF importer could not read {path}")
    imported = [o for o in bpy.data.objects if o not in before]
    _activate_nla_actions(imported)
    if motion_fps:
        # The importer puts time t at frame t * scene.render.fps (it ignores
        # fps_base, so 7.5 fps cannot be set before it runs).
        frames = _retime(imported, float(context.scene.render.fps), motion_fps)
        rig.set_scene_timing(context.scene, motion_fps, frames)
    return imported


def _open_without_universal_newlines(real_open):
    def patched(file, mode="r", *args, **kwargs):
        if isinstance(mode, str) and "U" in mode:
            mode = mode.replace("U", "") or "r"
        return real_open(file, mode, *args, **kwargs)
    return patched


def bvh_fps(path):
    """1 / the file's Frame Time."""
    with open(path, encoding="utf-8", errors="replace") as stream:
        for line in stream:
            if line.strip().lower().startswith("frame time:"):
                frame_time = float(line.split(":", 1)[1])
                # Frame Time has 6 decimals: 0.133333 -> 7.5, 0.033333 -> 30.
                return round(1.0 / frame_time, 2) if frame_time > 0 else None
    return None


def import_bvh(context, path):
    """Blender 3.4's BVH importer opens with mode 'rU', which Python 3.11
    removed: open() is wrapped for this one call and restored after. The
    scene gets the file's fps (7.5 as 15 / 2) and its frames, 1..F."""
    try:
        motion_fps = bvh_fps(path)
    except (OSError, ValueError):
        raise ImportFailed(f"{path} is not a BVH file") from None
    before = set(bpy.data.objects)
    real_open = builtins.open
    builtins.open = _open_without_universal_newlines(real_open)
    try:
        result = bpy.ops.import_anim.bvh(
            filepath=path, global_scale=1.0, axis_forward="-Z", axis_up="Y",
            frame_start=rig.FIRST_FRAME, use_fps_scale=False,
            update_scene_fps=False, update_scene_duration=False,
            rotate_mode="NATIVE")
    finally:
        builtins.open = real_open
    if "FINISHED" not in result:
        raise ImportFailed(f"Blender's BVH importer could not read {path}")
    imported = [o for o in bpy.data.objects if o not in before]
    ends = [o.animation_data.action.frame_range[1] for o in imported
            if o.animation_data and o.animation_data.action]
    if motion_fps and ends:
        rig.set_scene_timing(context.scene, motion_fps,
                             int(round(max(ends))) - rig.FIRST_FRAME + 1)
    return imported


def import_smplx(context, path, notes=None):
    """An SMPL-X .npz (mugl.smplx.v1 or AMASS) as a keyed armature; `notes`
    gets what the import left out or assumed."""
    try:
        return smplx_import.import_smplx(context, path, notes)
    except smplx_import.SmplxImportFailed as error:
        raise ImportFailed(str(error)) from None


def import_file(context, path, notes=None):
    """Imports one .gltf, .glb, .bvh or SMPL-X .npz file; returns the new
    objects (`notes`, a list, gets the SMPL-X import's remarks)."""
    extension = os.path.splitext(path)[1].lower()
    if extension in (".gltf", ".glb"):
        return import_gltf(context, path)
    if extension == ".bvh":
        return import_bvh(context, path)
    if extension == ".npz":
        return import_smplx(context, path, notes)
    raise ImportFailed(f"{path}: not a .gltf, .glb, .bvh or .npz file")
