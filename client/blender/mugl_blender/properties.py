"""The MUGL panel's settings (scene.mugl: the request's fields and the
Timeline section's segments) and the class names last fetched.

Main thread only: Blender calls the search callback and the operators that
fill ACTION_NAMES on it.
"""

import bpy

# The class names of the server last asked (Refresh classes, Generate).
ACTION_NAMES = []


def search_action_names(self, context, edit_text):
    """Class names containing what was typed, for the Class field's search."""
    typed = edit_text.lower()
    return [name for name in ACTION_NAMES if typed in name.lower()]


class MuglTimelineSegment(bpy.types.PropertyGroup):
    """One segment of the Timeline section's list."""
    class_name: bpy.props.StringProperty(
        name="Class", default="hugging", search=search_action_names,
        description="Action class of this segment")
    seconds: bpy.props.FloatProperty(
        name="Seconds", default=0.0, min=0.0, max=120.0, step=50, precision=2,
        description="The segment's duration; 0: the clip's own length")


class MuglSettings(bpy.types.PropertyGroup):
    server_address: bpy.props.StringProperty(
        name="Server", default="127.0.0.1:8080",
        description="mugl-server's HTTP address (--http_address), host:port")
    class_name: bpy.props.StringProperty(
        name="Class", default="hugging", search=search_action_names,
        description="Action class (Refresh classes fetches the server's list)")
    count: bpy.props.IntProperty(
        name="Count", default=1, min=1, max=64,
        description="Motions to generate; they are placed side by side along X")
    seed: bpy.props.IntProperty(
        name="Seed", default=7, min=1,
        description="Same seed, same motions (motion i depends on class, "
                    "viewpoint, seed and i alone)")
    viewpoint: bpy.props.IntProperty(
        name="Viewpoint", default=0, min=0, max=15,
        description="Camera viewpoint of the model (0 to the model's count - 1)")
    upsample: bpy.props.BoolProperty(
        name="Upsample to 30 fps", default=False,
        description="30 fps instead of the model's native 7.5")
    timeline_segments: bpy.props.CollectionProperty(
        type=MuglTimelineSegment, name="Timeline segments",
        description="The timeline's segments, played in order")
    timeline_index: bpy.props.IntProperty(
        name="Segment", default=0, min=0,
        description="The segment selected in the Timeline list")
    timeout_s: bpy.props.FloatProperty(
        name="Deadline (s)", default=10.0, min=0.5, max=300.0,
        description="The request's deadline; past it the call fails with a report")
