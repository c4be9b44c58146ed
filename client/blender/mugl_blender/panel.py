"""The MUGL panel in the 3-D view's sidebar (N panel, tab "MUGL").

Blender draws it on the main thread; it only lays out scene.mugl and the
operators.
"""

import bpy

from . import properties


class MUGL_PT_panel(bpy.types.Panel):
    bl_label = "MUGL motions"
    bl_idname = "MUGL_PT_panel"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "MUGL"

    def draw(self, context):
        layout = self.layout
        settings = context.scene.mugl
        layout.prop(settings, "server_address")
        row = layout.row(align=True)
        row.prop(settings, "class_name")
        row.operator("mugl.refresh_classes", text="", icon="FILE_REFRESH")
        if not properties.ACTION_NAMES:
            layout.label(text="Refresh to search the server's classes", icon="INFO")
        layout.prop(settings, "count")
        layout.prop(settings, "seed")
        layout.prop(settings, "viewpoint")
        layout.prop(settings, "upsample")
        layout.prop(settings, "timeout_s")
        layout.operator("mugl.generate", icon="ARMATURE_DATA")
        layout.separator()
        layout.operator("mugl.import_file", icon="IMPORT")
        layout.operator("mugl.import_smplx", icon="IMPORT")
