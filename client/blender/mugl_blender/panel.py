"""The MUGL panel in the 3-D view's sidebar (N panel, tab "MUGL"), with its
Timeline section (a sub-panel: the segments' list and Generate timeline).

Blender draws them on the main thread; they only lay out scene.mugl and the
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


class MUGL_UL_timeline_segments(bpy.types.UIList):
    """A row per segment: its class and seconds (0: own length)."""

    def draw_item(self, context, layout, data, item, icon, active_data,
                  active_property, index=0, flt_flag=0):
        row = layout.row(align=True)
        row.label(text=f"{index + 1}")
        row.prop(item, "class_name", text="", emboss=True)
        row.prop(item, "seconds", text="s")


class MUGL_PT_timeline(bpy.types.Panel):
    bl_label = "Timeline"
    bl_idname = "MUGL_PT_timeline"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "MUGL"
    bl_parent_id = "MUGL_PT_panel"

    def draw(self, context):
        layout = self.layout
        settings = context.scene.mugl
        layout.label(text="Segments, in order (seconds 0: own length)")
        row = layout.row()
        row.template_list("MUGL_UL_timeline_segments", "", settings,
                          "timeline_segments", settings, "timeline_index",
                          rows=4)
        buttons = row.column(align=True)
        buttons.operator("mugl.timeline_segment_add", icon="ADD", text="")
        buttons.operator("mugl.timeline_segment_remove", icon="REMOVE", text="")
        buttons.separator()
        buttons.operator("mugl.timeline_segment_move", icon="TRIA_UP",
                         text="").direction = "UP"
        buttons.operator("mugl.timeline_segment_move", icon="TRIA_DOWN",
                         text="").direction = "DOWN"
        layout.label(text="Seed, viewpoint, upsample, deadline: above")
        layout.operator("mugl.generate_timeline", icon="SEQUENCE")
