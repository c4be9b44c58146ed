"""The add-on's operators: Refresh classes, Generate, the Timeline's segment
list (add, remove, move) and Generate timeline, Import MUGL file, Import
SMPL-X.

Generate, Generate timeline and Refresh run their HTTP calls on a worker thread (jobs.py): from
the UI (invoke) as modal operators polling it on a window timer, so Blender
stays responsive; headless or from scripts (execute) by waiting for it. Every
failure is an ERROR report with the server's message. Main thread only.
"""

import bpy
from bpy_extras.io_utils import ImportHelper

from . import http_api, importer, jobs, properties, rig

POLL_INTERVAL_S = 0.1
# The worker's own socket timeouts end it; this only bounds the wait.
EXTRA_WAIT_S = 15.0


def _fetch_motions(address, request, timeout_s):
    """Worker thread: the model's skeleton and the request's motions."""
    model = http_api.model_info(address, timeout_s)
    motions = http_api.generate(address, request, timeout_s)
    return model, motions


def _fetch_timeline(address, request, timeout_s):
    """Worker thread: the model's skeleton and the timeline."""
    model = http_api.model_info(address, timeout_s)
    answer = http_api.generate_timeline(address, request, timeout_s)
    return model, answer


def _fetch_action_names(address, timeout_s):
    return http_api.list_action_names(address, timeout_s)


class _BackgroundOperator:
    """execute() waits for the call; invoke() polls it from a modal timer."""

    _call = None
    _timer = None
    _timeout_s = 10.0

    def start_call(self, context):
        raise NotImplementedError

    def finish(self, context, result):
        raise NotImplementedError

    def _conclude(self, context, outcome):
        if outcome is None:
            self.report({"ERROR"}, f"no answer within {self._timeout_s:g} s")
            return {"CANCELLED"}
        result, error = outcome
        if error is not None:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        return self.finish(context, result)

    def execute(self, context):
        self._call = self.start_call(context)
        return self._conclude(context, self._call.wait(self._timeout_s + EXTRA_WAIT_S))

    def invoke(self, context, event):
        self._call = self.start_call(context)
        manager = context.window_manager
        self._timer = manager.event_timer_add(POLL_INTERVAL_S, window=context.window)
        manager.modal_handler_add(self)
        self._waited_s = 0.0
        context.workspace.status_text_set(f"{self.bl_label}: waiting for mugl-server")
        return {"RUNNING_MODAL"}

    def modal(self, context, event):
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        self._waited_s += POLL_INTERVAL_S
        outcome = self._call.poll()
        if outcome is None and self._waited_s < self._timeout_s + EXTRA_WAIT_S:
            return {"RUNNING_MODAL"}
        context.window_manager.event_timer_remove(self._timer)
        context.workspace.status_text_set(None)
        return self._conclude(context, outcome)


class MUGL_OT_refresh_classes(_BackgroundOperator, bpy.types.Operator):
    """Fetch the class list from mugl-server (GET /v1/actions)"""
    bl_idname = "mugl.refresh_classes"
    bl_label = "Refresh classes"

    def start_call(self, context):
        settings = context.scene.mugl
        self._timeout_s = settings.timeout_s
        return jobs.BackgroundCall(_fetch_action_names, settings.server_address,
                                   settings.timeout_s)

    def finish(self, context, names):
        properties.ACTION_NAMES[:] = names
        self.report({"INFO"}, f"{len(names)} classes")
        return {"FINISHED"}


class MUGL_OT_generate(_BackgroundOperator, bpy.types.Operator):
    """Generate motions on mugl-server and add them as keyframed armatures"""
    bl_idname = "mugl.generate"
    bl_label = "Generate"
    bl_options = {"REGISTER", "UNDO"}

    def start_call(self, context):
        settings = context.scene.mugl
        self._timeout_s = settings.timeout_s
        request = http_api.generate_request(
            settings.class_name, settings.count, settings.seed,
            settings.viewpoint, settings.upsample)
        return jobs.BackgroundCall(_fetch_motions, settings.server_address,
                                   request, settings.timeout_s)

    def finish(self, context, result):
        model, motions = result
        if context.object is not None and context.object.mode != "OBJECT":
            bpy.ops.object.mode_set(mode="OBJECT")
        try:
            empties = rig.build_motions(context, motions, model)
        except (ValueError, KeyError) as error:
            self.report({"ERROR"}, f"cannot build the motions: {error}")
            return {"CANCELLED"}
        people = sum(m["numPeople"] for m in motions)
        self.report({"INFO"}, f"{len(empties)} motions, {people} armatures, "
                              f"{motions[0]['fps']:g} fps")
        return {"FINISHED"}


class MUGL_OT_timeline_segment_add(bpy.types.Operator):
    """Add a segment after the selected one (the panel's Class, own length)"""
    bl_idname = "mugl.timeline_segment_add"
    bl_label = "Add segment"
    bl_options = {"REGISTER", "UNDO"}

    class_name: bpy.props.StringProperty(
        name="Class", default="", description="Its class (default: the panel's Class)")
    seconds: bpy.props.FloatProperty(
        name="Seconds", default=0.0, min=0.0,
        description="Its duration; 0: the clip's own length")

    def execute(self, context):
        settings = context.scene.mugl
        segments = settings.timeline_segments
        segment = segments.add()
        segment.class_name = self.class_name or settings.class_name
        segment.seconds = self.seconds
        where = min(settings.timeline_index + 1, len(segments) - 1) \
            if len(segments) > 1 else 0
        segments.move(len(segments) - 1, where)
        settings.timeline_index = where
        return {"FINISHED"}


class MUGL_OT_timeline_segment_remove(bpy.types.Operator):
    """Remove the selected segment"""
    bl_idname = "mugl.timeline_segment_remove"
    bl_label = "Remove segment"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return len(context.scene.mugl.timeline_segments) > 0

    def execute(self, context):
        settings = context.scene.mugl
        index = settings.timeline_index
        if not 0 <= index < len(settings.timeline_segments):
            self.report({"ERROR"}, "no segment selected")
            return {"CANCELLED"}
        settings.timeline_segments.remove(index)
        settings.timeline_index = max(0, min(index, len(settings.timeline_segments) - 1))
        return {"FINISHED"}


class MUGL_OT_timeline_segment_move(bpy.types.Operator):
    """Move the selected segment up or down"""
    bl_idname = "mugl.timeline_segment_move"
    bl_label = "Move segment"
    bl_options = {"REGISTER", "UNDO"}

    direction: bpy.props.EnumProperty(
        name="Direction", items=(("UP", "Up", "earlier"), ("DOWN", "Down", "later")))

    @classmethod
    def poll(cls, context):
        return len(context.scene.mugl.timeline_segments) > 1

    def execute(self, context):
        settings = context.scene.mugl
        index = settings.timeline_index
        target = index - 1 if self.direction == "UP" else index + 1
        if not (0 <= index < len(settings.timeline_segments) and
                0 <= target < len(settings.timeline_segments)):
            return {"CANCELLED"}
        settings.timeline_segments.move(index, target)
        settings.timeline_index = target
        return {"FINISHED"}


class MUGL_OT_generate_timeline(_BackgroundOperator, bpy.types.Operator):
    """Generate one long motion of the Timeline's segments on mugl-server (POST /v1/timelines:generate): one keyed action per person, markers at the segments"""
    bl_idname = "mugl.generate_timeline"
    bl_label = "Generate timeline"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        if not context.scene.mugl.timeline_segments:
            self.report({"ERROR"}, "the timeline has no segments: add one")
            return {"CANCELLED"}
        return _BackgroundOperator.execute(self, context)

    def invoke(self, context, event):
        if not context.scene.mugl.timeline_segments:
            self.report({"ERROR"}, "the timeline has no segments: add one")
            return {"CANCELLED"}
        return _BackgroundOperator.invoke(self, context, event)

    def start_call(self, context):
        settings = context.scene.mugl
        self._timeout_s = settings.timeout_s
        request = http_api.timeline_request(
            [(s.class_name, s.seconds) for s in settings.timeline_segments],
            settings.seed, settings.viewpoint, settings.upsample)
        return jobs.BackgroundCall(_fetch_timeline, settings.server_address,
                                   request, settings.timeout_s)

    def finish(self, context, result):
        model, answer = result
        if context.object is not None and context.object.mode != "OBJECT":
            bpy.ops.object.mode_set(mode="OBJECT")
        try:
            empty = rig.build_timeline(context, answer, model)
        except (ValueError, KeyError) as error:
            self.report({"ERROR"}, f"cannot build the timeline: {error}")
            return {"CANCELLED"}
        motion = answer["motion"]
        self.report({"INFO"}, f"{empty.name}: {answer['totalFrames']} frames, "
                              f"{len(answer['segments'])} segments, "
                              f"{motion['numPeople']} armatures, {motion['fps']:g} fps")
        return {"FINISHED"}


class _ImportOperator:
    """execute(): the import of self.filepath, its remarks as reports."""

    def execute(self, context):
        notes = []
        try:
            objects = importer.import_file(context, self.filepath, notes)
        except importer.ImportFailed as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        for note in notes:
            self.report({"WARNING"} if "built-in" in note else {"INFO"}, note)
        self.report({"INFO"}, f"imported {len(objects)} objects from {self.filepath}")
        return {"FINISHED"}


class MUGL_OT_import_file(_ImportOperator, bpy.types.Operator, ImportHelper):
    """Import a MUGL glTF/GLB, BVH or SMPL-X file (mugl-client, mugl-sample or the HTTP export)"""
    bl_idname = "mugl.import_file"
    bl_label = "Import MUGL file"
    bl_options = {"REGISTER", "UNDO"}

    filter_glob: bpy.props.StringProperty(default="*.gltf;*.glb;*.bvh;*.npz",
                                          options={"HIDDEN"})


class MUGL_OT_import_smplx(_ImportOperator, bpy.types.Operator, ImportHelper):
    """Import SMPL-X parameters (.npz: --format smplx files, AMASS) onto a MUGL armature"""
    bl_idname = "mugl.import_smplx"
    bl_label = "Import SMPL-X (.npz)"
    bl_options = {"REGISTER", "UNDO"}

    filename_ext = ".npz"
    filter_glob: bpy.props.StringProperty(default="*.npz", options={"HIDDEN"})

    def execute(self, context):
        if not self.filepath.lower().endswith(".npz"):
            self.report({"ERROR"}, f"{self.filepath}: not an .npz file")
            return {"CANCELLED"}
        return _ImportOperator.execute(self, context)


def menu_import(self, context):
    self.layout.operator(MUGL_OT_import_file.bl_idname,
                         text="MUGL motion (.gltf/.glb/.bvh/.npz)")
    self.layout.operator(MUGL_OT_import_smplx.bl_idname,
                         text="SMPL-X motion (.npz, MUGL or AMASS)")


CLASSES = (MUGL_OT_refresh_classes, MUGL_OT_generate,
           MUGL_OT_timeline_segment_add, MUGL_OT_timeline_segment_remove,
           MUGL_OT_timeline_segment_move, MUGL_OT_generate_timeline,
           MUGL_OT_import_file, MUGL_OT_import_smplx)
