# Kire for Blender: File > Import > Video as Motion (Kire).
#
# Picks a video, runs Kire on it (libkire through ctypes, or the installed
# `kire` program when the library is missing), shows progress in the status
# bar (Esc cancels), and creates an armature with the action, or puts the
# motion on the selected armature (Kire or Mixamo joint names).
# Install: Edit > Preferences > Add-ons > Install... > kire_blender.zip.

bl_info = {
    "name": "Kire: Video as Motion",
    "author": "Kire",
    "version": (0, 2, 0),
    "blender": (3, 0, 0),
    "location": "File > Import > Video as Motion (Kire)",
    "description": "A video of a person to 3D character motion with snap (kire)",
    "category": "Import-Export",
}

import os
import shutil
import subprocess
import tempfile
import threading

import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, StringProperty
from bpy_extras.io_utils import ImportHelper

from . import kire_lib, retarget

PRESETS = [("custom", "Strength", "Use the strength below"),
           ("subtle", "Subtle", ""), ("default", "Default", ""), ("anime", "Anime", ""),
           ("snappy", "Snappy", ""), ("cartoon", "Cartoon", ""), ("none", "None", "No emphasis")]
MODELS = [("full", "Full", "BlazePose full (default)"), ("lite", "Lite", "Fastest"), ("heavy", "Heavy", "Slowest")]


def kire_settings(op):
    """The operator's choices as Kire settings (kire_convert_opts_set's names)."""
    s = [("model", op.model)]
    if op.preset == "custom":
        s.append(("strength", "%g" % op.strength))
    else:
        s.append(("preset", op.preset))
    if not op.penetration:
        s.append(("no-penetration", None))
    return s


def import_bvh(path):
    """Blender's own BVH importer (Kire writes centimetres); returns the new armature."""
    import builtins
    real_open = builtins.open

    def open_no_u(f, mode="r", *a, **k):  # Blender 3.4's importer opens with 'rU' (gone in Python 3.11)
        return real_open(f, mode.replace("U", ""), *a, **k)
    builtins.open = open_no_u
    try:
        bpy.ops.import_anim.bvh(filepath=path, global_scale=0.01, update_scene_fps=True, update_scene_duration=True)
    finally:
        builtins.open = real_open
    return bpy.context.view_layer.objects.active


class IMPORT_ANIM_OT_kire_video(bpy.types.Operator, ImportHelper):
    """Turn a video of a person into character motion with Kire"""
    bl_idname = "import_anim.kire_video"
    bl_label = "Video as Motion (Kire)"
    bl_options = {"REGISTER", "UNDO"}

    filter_glob: StringProperty(default="*.mp4;*.m4v;*.mov;*.mkv;*.avi;*.webm", options={"HIDDEN"})
    preset: EnumProperty(name="Emphasis", items=PRESETS, default="custom")
    strength: FloatProperty(name="Strength", description="0 none, 1 default, up to 3", default=1.0, min=0.0, max=3.0)
    model: EnumProperty(name="Pose model", items=MODELS, default="full")
    penetration: BoolProperty(name="Keep limbs out of the body", default=True)
    apply_to_selected: BoolProperty(name="Apply to the selected armature",
                                    description="Put the motion on the selected armature (Kire or Mixamo names)",
                                    default=False)
    keep_bvh: StringProperty(name="Keep the BVH", description="Also save Kire's BVH here (optional)",
                             default="", subtype="FILE_PATH")

    _thread = None
    _timer = None

    def execute(self, context):
        self._tmp = tempfile.mkdtemp(prefix="kire-")
        self._bvh = os.path.join(self._tmp, os.path.splitext(os.path.basename(self.filepath))[0] + ".bvh")
        self._job = kire_lib.Job(self.filepath, self._bvh, kire_settings(self))
        self._target = context.active_object if self.apply_to_selected else None
        if self.apply_to_selected and (self._target is None or self._target.type != "ARMATURE"):
            self.report({"ERROR"}, "Kire: select an armature to apply the motion to, or untick 'Apply to the selected armature'")
            return {"CANCELLED"}
        if bpy.app.background:  # no event loop: convert here and now
            self._job.run()
            return self.finish(context)
        self._thread = threading.Thread(target=self._job.run, daemon=True)
        self._thread.start()
        wm = context.window_manager
        self._timer = wm.event_timer_add(0.2, window=context.window)
        wm.modal_handler_add(self)
        wm.progress_begin(0, 100)
        return {"RUNNING_MODAL"}

    def modal(self, context, event):
        if event.type == "ESC":
            self._job.cancel = True
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        context.workspace.status_text_set("Kire: %s (Esc to cancel)" % self._job.status())
        context.window_manager.progress_update(self._job.percent())
        if self._thread.is_alive():
            return {"RUNNING_MODAL"}
        context.window_manager.event_timer_remove(self._timer)
        context.window_manager.progress_end()
        context.workspace.status_text_set(None)
        return self.finish(context)

    def finish(self, context):
        try:
            if self._job.error:
                self.report({"ERROR"}, "Kire: " + self._job.error)
                return {"CANCELLED"}
            if self.keep_bvh:
                shutil.copyfile(self._bvh, bpy.path.abspath(self.keep_bvh))
            source = import_bvh(self._bvh)
            source.name = "Kire " + os.path.splitext(os.path.basename(self.filepath))[0]
            if self._target is not None:
                n = retarget.apply(source, self._target, context.scene)
                bpy.data.objects.remove(source, do_unlink=True)
                context.view_layer.objects.active = self._target
                self.report({"INFO"}, "Kire: motion put on %s (%d bones)" % (self._target.name, n))
            else:
                self.report({"INFO"}, "Kire: %s, %s" % (source.name, self._job.summary()))
            return {"FINISHED"}
        finally:
            shutil.rmtree(self._tmp, ignore_errors=True)

    def draw(self, context):
        col = self.layout.column()
        col.prop(self, "preset")
        if self.preset == "custom":
            col.prop(self, "strength")
        col.prop(self, "model")
        col.prop(self, "penetration")
        col.prop(self, "apply_to_selected")
        col.label(text="Using " + kire_lib.backend_name())


def menu_import(self, context):
    self.layout.operator(IMPORT_ANIM_OT_kire_video.bl_idname, text="Video as Motion (Kire)")


def register():
    bpy.utils.register_class(IMPORT_ANIM_OT_kire_video)
    bpy.types.TOPBAR_MT_file_import.append(menu_import)


def unregister():
    bpy.types.TOPBAR_MT_file_import.remove(menu_import)
    bpy.utils.unregister_class(IMPORT_ANIM_OT_kire_video)
