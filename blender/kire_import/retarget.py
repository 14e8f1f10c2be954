# retarget.py — Kire's motion (an imported Kire BVH armature) onto another
# armature whose bones carry Kire or Mixamo names. Each mapped bone turns in
# the world by the same rotation from its rest pose as its Kire bone (so the
# rest poses may differ in roll and proportion, not in facing: both T-posed,
# facing -Y); the hips also travel, scaled by the two hip heights. Bones
# without a counterpart keep their rest pose relative to their parent.

import re

from mathutils import Matrix

KIRE_JOINTS = ["Hips", "Spine", "Chest", "Neck", "Head",
               "LeftShoulder", "LeftArm", "LeftForeArm", "LeftHand",
               "RightShoulder", "RightArm", "RightForeArm", "RightHand",
               "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase",
               "RightUpLeg", "RightLeg", "RightFoot", "RightToeBase"]
# Other names of Kire's joints: Mixamo's upper chest, Unreal/VRM-style words.
ALIASES = {"Chest": ["Spine2", "UpperChest", "Chest"], "Hips": ["Hips", "Pelvis"]}


def plain(name):
    """'mixamorig:LeftArm' or 'mixamorig1:LeftArm' -> 'LeftArm'."""
    return re.sub(r"^.*[:|]", "", re.sub(r"^mixamorig\d*_?", "", name))


def mapping(source, target):
    """{target bone: Kire bone} for every target bone with a counterpart."""
    by_plain = {plain(b.name): b.name for b in target.data.bones}
    out = {}
    for joint in KIRE_JOINTS:
        if joint not in source.data.bones:
            continue
        for word in ALIASES.get(joint, [joint]):
            if word in by_plain and by_plain[word] not in out:
                out[by_plain[word]] = joint
                break
    return out


def rotation(m):
    """The rotation of a 4x4 matrix as a 3x3, without its scale."""
    return m.to_quaternion().to_matrix()


def hierarchy(armature):
    """The armature's bones, parents before children."""
    order, todo = [], [b for b in armature.data.bones if b.parent is None]
    while todo:
        b = todo.pop(0)
        order.append(b)
        todo = list(b.children) + todo
    return order


def apply(source, target, scene):
    """Keys the source's motion on target at every frame of the scene; returns how many bones were mapped."""
    pairs = mapping(source, target)
    if not pairs:
        raise ValueError("no bone of %s has a Kire or Mixamo name" % target.name)
    os_, ot = source.matrix_world, target.matrix_world
    ot_inv = ot.inverted()
    root_t = next(t for t, s in pairs.items() if s == "Hips") if "Hips" in pairs.values() else None
    ratio = 1.0
    if root_t:
        hs = (os_ @ source.data.bones["Hips"].head_local).z
        ht = (ot @ target.data.bones[root_t].head_local).z
        ratio = ht / hs if hs > 1e-6 else 1.0
    rest_s = {s: rotation(os_ @ source.data.bones[s].matrix_local) for s in pairs.values()}
    bones = hierarchy(target)
    if target.animation_data is None:
        target.animation_data_create()
    target.animation_data.action = None
    for b in bones:
        target.pose.bones[b.name].rotation_mode = "QUATERNION"
    for f in range(scene.frame_start, scene.frame_end + 1):
        scene.frame_set(f)
        posed = {}
        for b in bones:
            rest = b.matrix_local
            natural = posed[b.parent.name] @ (b.parent.matrix_local.inverted() @ rest) if b.parent else rest.copy()
            want = natural
            src = pairs.get(b.name)
            if src:
                ps = source.pose.bones[src]
                delta = rotation(os_ @ ps.matrix) @ rest_s[src].inverted()  # world turn from the Kire bone's rest
                rot = rotation(ot).inverted() @ delta @ rotation(ot @ rest)
                loc = natural.translation
                if b.name == root_t:
                    loc = ot_inv @ ((os_ @ ps.head) * ratio)
                want = Matrix.Translation(loc) @ rot.to_4x4()
            posed[b.name] = want
            basis = natural.inverted() @ want
            pb = target.pose.bones[b.name]
            pb.rotation_quaternion = basis.to_quaternion()
            pb.keyframe_insert("rotation_quaternion", frame=f, group=b.name)
            if b.name == root_t:
                pb.location = basis.translation
                pb.keyframe_insert("location", frame=f, group=b.name)
    return len(pairs)
