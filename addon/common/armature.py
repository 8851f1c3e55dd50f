"""Armature objects: the active one, and new ones whose bones are the joints of a Motion (in
Blender space)."""

import bpy
import numpy as np

#: Bones shorter than this fraction of the skeleton's size count as zero-length (Blender deletes
#: zero-length bones when it leaves edit mode, and DeepMimic/CMU/iClone have OFFSET 0 0 0 joints).
ZERO_LENGTH_FRACTION = 1e-3


def active_armature(context):
    """The active object when it is an armature, else None."""
    obj = context.active_object
    return obj if obj is not None and obj.type == "ARMATURE" else None


def rest_heads(offsets, parents):
    """Rest positions (J, 3) of the joints: parents' heads plus offsets (root: its offset)."""
    offsets = np.asarray(offsets, dtype=np.float64)
    heads = np.empty_like(offsets)
    for j, p in enumerate(parents):
        heads[j] = offsets[j] if p < 0 else heads[p] + offsets[j]
    return heads


def bone_tails(heads, parents, end_sites):
    """Tail positions (J, 3) and a flag per bone telling whether its tail was made up.

    The tail points at the single child (joint or end site), or at the mean of several children.
    Bones with no child, or whose tail would sit on the head, get a made-up tail: along the
    parent bone's direction (root: up, +Z), half the parent's length (root: the mean bone
    length), but at least 1 % and at most 10 % of the skeleton's size.
    """
    heads = np.asarray(heads, dtype=np.float64)
    n = len(parents)
    targets = [[] for _ in range(n)]
    for j, p in enumerate(parents):
        if p >= 0:
            targets[p].append(heads[j])
    for j, off in end_sites:
        targets[j].append(heads[j] + np.asarray(off, dtype=np.float64))
    points = [heads] + [np.asarray(t) for t in targets if t]
    pts = np.concatenate([np.reshape(p, (-1, 3)) for p in points])
    size = float(np.max(np.ptp(pts, axis=0))) if len(pts) > 1 else 0.0
    if size <= 0.0:
        size = 1.0
    min_len = ZERO_LENGTH_FRACTION * size

    tails = heads.copy()
    made_up = np.zeros(n, dtype=bool)
    for j in range(n):
        if targets[j]:
            tails[j] = np.mean(targets[j], axis=0)
        length = np.linalg.norm(tails[j] - heads[j])
        made_up[j] = not targets[j] or length < min_len
    lengths = np.linalg.norm(tails - heads, axis=1)
    real = lengths[~made_up]
    mean_len = float(np.mean(real)) if len(real) else 0.1 * size
    for j, p in enumerate(parents):  # parents come first, so their tails are final
        if not made_up[j]:
            continue
        if p >= 0:
            d = tails[p] - heads[p]
            plen = float(np.linalg.norm(d))
            direction = d / plen if plen > 0 else np.array([0.0, 0.0, 1.0])
            length = 0.5 * plen
        else:
            direction = np.array([0.0, 0.0, 1.0])
            length = mean_len
        length = min(max(length, 0.01 * size), 0.1 * size)
        tails[j] = heads[j] + direction * length
    return tails, made_up


def _ensure_object_mode(context):
    obj = context.view_layer.objects.active
    if obj is not None and obj.mode != "OBJECT":
        bpy.ops.object.mode_set(mode="OBJECT")


def build_armature(context, name, joint_names, parents, offsets, end_sites, position_joints=()):
    """Make a new armature object named ``name`` linked to the active collection.

    Bone j's head is joint j's rest position, roll 0; bones connect to their parent when the
    parent's tail sits on their head and they have no position channels (``position_joints``).
    The new object becomes the only selected and the active object. Returns the object and the
    bone name of every joint (Blender may shorten or de-duplicate names).
    """
    heads = rest_heads(offsets, parents)
    tails, made_up = bone_tails(heads, parents, end_sites)
    position_joints = set(position_joints)

    _ensure_object_mode(context)
    arm = bpy.data.armatures.new(name)
    obj = bpy.data.objects.new(name, arm)
    try:
        context.collection.objects.link(obj)
        for other in context.view_layer.objects:
            if other.select_get():
                other.select_set(False)
        obj.select_set(True)
        context.view_layer.objects.active = obj

        bpy.ops.object.mode_set(mode="EDIT")
        try:
            ebs = arm.edit_bones
            made = []
            for j, joint in enumerate(joint_names):
                eb = ebs.new(joint)
                eb.head = heads[j]
                eb.tail = tails[j]
                eb.roll = 0.0
                p = parents[j]
                if p >= 0:
                    eb.parent = made[p]
                    if (
                        j not in position_joints
                        and not made_up[p]
                        and np.linalg.norm(tails[p] - heads[j])
                        <= 1e-9 * (1.0 + np.abs(heads[j]).max())
                    ):
                        eb.use_connect = True
                made.append(eb)
            bone_names = [eb.name for eb in made]
        finally:
            bpy.ops.object.mode_set(mode="OBJECT")
    except BaseException:
        remove_armature_object(obj)
        raise
    return obj, bone_names


def remove_armature_object(obj):
    """Delete an armature object made by :func:`build_armature` and its armature data."""
    arm = obj.data
    bpy.data.objects.remove(obj, do_unlink=True)
    if arm is not None and arm.users == 0:
        bpy.data.armatures.remove(arm)
