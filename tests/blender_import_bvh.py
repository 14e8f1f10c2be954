# blender_import_bvh.py — imports a BVH with Blender's own importer (run by tests/blender_test.sh).
import builtins, bpy, sys
_open = builtins.open
def _open_no_u(f, mode='r', *a, **k):  # Debian's Blender 3.4 BVH importer opens with 'rU' (gone in Python 3.11)
    return _open(f, mode.replace('U', ''), *a, **k)
builtins.open = _open_no_u
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_anim.bvh(filepath=sys.argv[-1], global_scale=0.01, update_scene_fps=True, update_scene_duration=True)
o = bpy.context.selected_objects[0]
sc = bpy.context.scene
sc.frame_set(sc.frame_end // 2)
hips = o.pose.bones['Hips']; hand = o.pose.bones['LeftHand']
print("BLENDER_BVH", o.name, len(o.data.bones), "bones, frames", sc.frame_start, sc.frame_end, "fps", sc.render.fps,
      "hips z %.3f" % (o.matrix_world @ hips.head).z, "hand %.3f %.3f %.3f" % tuple(o.matrix_world @ hand.head))
# Every bone's head at a few frames (Blender's Z-up world, metres), for the comparison with Kire's own FK.
frames = [int(x) for x in sys.argv[-2].split(',')] if len(sys.argv) > 2 and ',' in sys.argv[-2] else []
for f in frames:
    sc.frame_set(sc.frame_start + f)
    for b in o.pose.bones:
        h = o.matrix_world @ b.head
        print("BLENDER_JOINT %d %s %.6f %.6f %.6f" % (f, b.name, h.x, h.y, h.z))
