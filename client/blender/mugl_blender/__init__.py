"""MUGL motions in Blender: generate motions or a timeline of action
segments on a mugl-server over its HTTP/JSON API, or import its
glTF/GLB/BVH and SMPL-X (.npz) files, as keyframed armatures.

Standard library only (urllib, json, threading), so it runs in Blender's
own Python, which has no grpcio; the SMPL-X import reads .npz files with the
numpy Blender bundles. docs/blender.md says how to install and
use it. Blender registers it on the main thread.
"""

bl_info = {
    "name": "MUGL motions",
    "author": "mugl-serve",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "View3D > Sidebar > MUGL; File > Import > MUGL motion, SMPL-X motion",
    "description": "Generate two-person motions on a mugl-server, import its files",
    "category": "Animation",
}

import bpy  # noqa: E402

from . import operators, panel, properties  # noqa: E402

_CLASSES = ((properties.MuglTimelineSegment, properties.MuglSettings) +
            operators.CLASSES +
            (panel.MUGL_PT_panel, panel.MUGL_UL_timeline_segments,
             panel.MUGL_PT_timeline))


def register():
    for cls in _CLASSES:
        bpy.utils.register_class(cls)
    bpy.types.Scene.mugl = bpy.props.PointerProperty(type=properties.MuglSettings)
    bpy.types.TOPBAR_MT_file_import.append(operators.menu_import)


def unregister():
    bpy.types.TOPBAR_MT_file_import.remove(operators.menu_import)
    del bpy.types.Scene.mugl
    for cls in reversed(_CLASSES):
        bpy.utils.unregister_class(cls)
