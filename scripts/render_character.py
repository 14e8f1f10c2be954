# render_character.py — Blender's own Python (Blender's interface): renders a
# rigged, animated glTF character with a known static perspective camera on
# a floor in a simple room, and exports every frame's true joints and the
# camera in Kire's truth format (metres, world Y up, camera x right, y down,
# z forward). Frames go to PNG; bench/bench_truth.sh encodes them.
#
# blender -b --python scripts/render_character.py -- GLB ACTION OUT_DIR FRAMES ANGLE_DEG WIDTH HEIGHT
import json
import math
import os
import sys

import numpy

numpy.bool = bool  # Debian's numpy 1.24 dropped the alias Blender 3.4's glTF importer uses
import bpy
from mathutils import Vector

args = sys.argv[sys.argv.index("--") + 1:]
glb, action_name, out_dir, n_frames, angle, width, height = args[0], args[1], args[2], int(args[3]), float(args[4]), int(args[5]), int(args[6])
os.makedirs(out_dir, exist_ok=True)

bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.gltf(filepath=glb)
scene = bpy.context.scene
arm = max((o for o in bpy.data.objects if o.type == "ARMATURE"), key=lambda o: len(o.data.bones))
action = next(a for a in bpy.data.actions if a.name.lower().startswith(action_name.lower()) and arm.name in a.name) \
    if any(arm.name in a.name for a in bpy.data.actions) else bpy.data.actions[action_name]
arm.animation_data_create()
arm.animation_data.action = action
f0, f1 = action.frame_range
length = max(f1 - f0, 1.0)

# Scored joints: Kire / Mixamo names (the namespace is dropped).
want = ["Hips", "Neck", "Head", "LeftArm", "RightArm", "LeftForeArm", "RightForeArm", "LeftHand", "RightHand",
        "LeftUpLeg", "RightUpLeg", "LeftLeg", "RightLeg", "LeftFoot", "RightFoot", "LeftToeBase", "RightToeBase"]
bones = {}
for pb in arm.pose.bones:
    short = pb.name.split(":")[-1]
    if short in want:
        bones[short] = pb


def frame_at(k):  # the action, looped, at the scene's rate
    t = f0 + (k * 24.0 / scene.render.fps) % length
    scene.frame_set(int(math.floor(t)), subframe=t - math.floor(t))


def kire(v):  # Blender (Z up, character faces -Y) -> Kire world (Y up, faces +Z)
    return [v.x, v.z, -v.y]


# Characters come in their own units (Soldier is 0.2 m tall): scale the scene to a
# 1.7 m person when it is far from human size.
frame_at(0)
def jpos(n):
    return arm.matrix_world @ bones[n].head
tall0 = jpos("Head").z - min(jpos("LeftFoot").z, jpos("RightFoot").z)
if tall0 < 0.8 or tall0 > 3.0:
    s = 1.45 / tall0
    for o in bpy.data.objects:
        if o.parent is None:
            o.scale = o.scale * s
            o.location = o.location * s
    bpy.context.view_layer.update()
    frame_at(0)
# Which way the character faces (its left side, crossed with up).
left = jpos("LeftArm") - jpos("RightArm")
fwd = left.cross(Vector((0, 0, 1)))
fwd.z = 0
fwd.normalize()

# Camera framing from the joints over the clip.
pts = []
for k in range(n_frames):
    frame_at(k)
    pts += [arm.matrix_world @ pb.head for pb in bones.values()]
lo = Vector((min(p.x for p in pts), min(p.y for p in pts), min(p.z for p in pts)))
hi = Vector((max(p.x for p in pts), max(p.y for p in pts), max(p.z for p in pts)))
centre = (lo + hi) / 2
tall = max(hi.z - lo.z + 0.25, 1.0)
hfov = math.radians(60)
vfov = 2 * math.atan(math.tan(hfov / 2) * height / width)
dist = (tall * 1.3 / 2) / math.tan(vfov / 2) + (hi.y - lo.y) / 2
a = math.radians(angle)
cam_data = bpy.data.cameras.new("cam")
cam_data.sensor_fit = "HORIZONTAL"
cam_data.angle = hfov
cam = bpy.data.objects.new("cam", cam_data)
scene.collection.objects.link(cam)
view = Vector((fwd.x * math.cos(a) - fwd.y * math.sin(a), fwd.x * math.sin(a) + fwd.y * math.cos(a), 0))
cam.location = centre + view * dist
cam.location.z = centre.z
direction = centre - cam.location
direction.z = 0  # a level camera
cam.rotation_euler = direction.to_track_quat("-Z", "Y").to_euler()
scene.camera = cam

# Room: floor at the feet, a back wall; studio lighting (Workbench renders without a display).
floor_z = min(p.z for p in pts) - 0.08
bpy.ops.mesh.primitive_plane_add(size=40, location=(centre.x, centre.y, floor_z))
floor = bpy.context.active_object
mat = bpy.data.materials.new("floor")
mat.diffuse_color = (0.45, 0.40, 0.34, 1)
floor.data.materials.append(mat)
back = centre - view * 4
bpy.ops.mesh.primitive_plane_add(size=40, location=(back.x, back.y, floor_z + 10),
                                 rotation=(math.radians(90), 0, math.atan2(view.y, view.x) - math.pi / 2))
wall = bpy.context.active_object
wmat = bpy.data.materials.new("wall")
wmat.diffuse_color = (0.78, 0.76, 0.72, 1)
wall.data.materials.append(wmat)
scene.render.engine = "BLENDER_WORKBENCH"
scene.display.shading.light = "STUDIO"
scene.display.shading.color_type = "TEXTURE"
scene.render.resolution_x, scene.render.resolution_y = width, height
scene.render.resolution_percentage = 100
scene.render.image_settings.file_format = "PNG"

# World -> camera in Kire's convention.
R = cam.matrix_world.to_3x3()
axes = [kire(R.col[0]), [-c for c in kire(R.col[1])], [-c for c in kire(R.col[2])]]
f_px = width / 2 / math.tan(hfov / 2)
truth = {"format": "kire-truth", "units": "metres; world Y up; pixels from the top-left",
         "source": os.path.basename(glb) + ":" + action.name,
         "camera": {"width": width, "height": height, "f": f_px, "cx": width / 2, "cy": height / 2,
                    "position": kire(cam.location), "world_to_camera": axes, "axes": "camera x right, y down, z forward"},
         "fps": scene.render.fps, "floor_y": floor_z, "joint_names": want, "frames": []}
for k in range(n_frames):
    frame_at(k)
    scene.render.filepath = os.path.join(out_dir, "frame_%04d.png" % k)
    bpy.ops.render.render(write_still=True)
    joints = [kire(arm.matrix_world @ bones[n].head) if n in bones else [0, 0, 0] for n in want]
    truth["frames"].append({"time": k / scene.render.fps, "joints": joints})
with open(os.path.join(out_dir, "truth.json"), "w") as fh:
    json.dump(truth, fh)
print("RENDERED", n_frames, "frames of", truth["source"], "fps", scene.render.fps)
