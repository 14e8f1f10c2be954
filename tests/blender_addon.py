# blender_addon.py — run by tests/blender_addon_test.sh inside headless
# Blender: installs the add-on zip, runs File > Import > Video as Motion
# (Kire) on a video, and prints every bone's head at a few frames
# (Blender's Z-up world, metres). With a .glb, the motion goes onto that
# character's armature (Mixamo names) instead.
# Args after --: ZIP VIDEO STRENGTH FRAMES [GLB]
import builtins, os, sys
import bpy

zip_path, video, strength, frames = sys.argv[sys.argv.index("--") + 1:][:4]
glb = sys.argv[sys.argv.index("--") + 5] if len(sys.argv) > sys.argv.index("--") + 5 else None
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.preferences.addon_install(filepath=zip_path, overwrite=True)
bpy.ops.preferences.addon_enable(module="kire_import")
target = None
if glb:
    import numpy
    numpy.bool = bool  # Debian's numpy 1.24 dropped the alias Blender 3.4's glTF importer uses
    bpy.ops.import_scene.gltf(filepath=glb)
    target = next(o for o in bpy.context.scene.objects if o.type == "ARMATURE")
    for o in bpy.context.selected_objects:
        o.select_set(False)
    target.select_set(True)
    bpy.context.view_layer.objects.active = target
result = bpy.ops.import_anim.kire_video(filepath=video, strength=float(strength), apply_to_selected=bool(glb))
print("KIRE_ADDON result", result)
import kire_import.kire_lib
print("KIRE_ADDON backend", kire_import.kire_lib.backend_name())
arm = target or bpy.context.view_layer.objects.active
sc = bpy.context.scene
print("KIRE_ADDON armature %s bones %d frames %d-%d fps %d" % (arm.name, len(arm.data.bones), sc.frame_start, sc.frame_end,
                                                              sc.render.fps))
for f in [int(x) for x in frames.split(",")]:
    sc.frame_set(sc.frame_start + f)
    for b in arm.pose.bones:
        h = arm.matrix_world @ b.head
        t = arm.matrix_world @ b.tail
        print("KIRE_BONE %d %s %.6f %.6f %.6f %.6f %.6f %.6f" % (f, b.name, h.x, h.y, h.z, t.x, t.y, t.z))
