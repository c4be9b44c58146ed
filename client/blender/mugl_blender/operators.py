"""The add-on's operators: Refresh classes, Generate, Import MUGL file,
Import SMPL-X.

Generate and Refresh run their HTTP calls on a worker thread (jobs.py): from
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


CLASSES = (MUGL_OT_refresh_classes, MUGL_OT_generate, MUGL_OT_import_file,
           MUGL_OT_import_smplx)
