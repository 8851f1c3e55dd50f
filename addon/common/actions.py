"""Motion <-> Blender Action on an armature whose bone names match the joint names.

Maths (everything in Blender's armature space; see docs/DESIGN.md): for bone b with rest rotation
R_b (``bone.matrix_local``) and joint j with local rotation L_j, translation t_j (relative to its
parent) and rest offset o_j, the pose basis is

    rotation  R_b^T L_j R_b
    location  R_b^T (t_j - o_j)        (root: R_b^T (t_root - rest head))

which puts every bone head where forward kinematics puts the joint, whatever the bones' rolls.
:func:`writing` writes Motions (walks, previews) as new Actions with timeline markers, all
undone together when anything fails. Actions are slotted (Blender 4.4+): a new Action gets
one OBJECT slot, a layer, a keyframe strip and a channelbag; keys are written with
``foreach_set`` (one F-curve per channel).
"""

from contextlib import contextmanager

import bpy
import numpy as np

from . import markers, maths, native
from .bone_map import bone_map as scene_bone_map
from .scene import (
    check_frames,
    check_scene_fps,
    extend_frame_end,
    same_fps,
    scene_fps,
    set_scene_fps,
)
from .space import DEFAULT_AXIS_FORWARD, DEFAULT_AXIS_UP, conversion_matrix

#: Custom properties AugMG stores on the armature data and bones it makes, and on its Actions.
PROP_AXIS_FORWARD = "augmg_axis_forward"
PROP_AXIS_UP = "augmg_axis_up"
PROP_SCALE = "augmg_global_scale"
PROP_CHANNELS = "augmg_channels"
PROP_END_SITE = "augmg_end_site"
PROP_OFFSET = "augmg_offset"
PROP_FPS = "augmg_fps"

ROTATION_MODES = ("QUATERNION", "XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX")
_POSITION_CHANNELS = ["Xposition", "Yposition", "Zposition"]
_DEFAULT_ROTATION_CHANNELS = ["Zrotation", "Yrotation", "Xrotation"]
_INTERP_LINEAR = 1  # BEZT_IPO_LIN; uint8 matches BezTriple.ipo, so foreach_set is a raw copy


# --------------------------------------------------------------------------------------------
# Slotted Action plumbing (Blender 4.4+; 5.0 removed Action.fcurves)


def bone_data_path(bone_name, prop):
    """F-curve data path of a pose bone property, e.g. ``pose.bones["Hips"].location``."""
    return f'pose.bones["{bpy.utils.escape_identifier(bone_name)}"].{prop}'


def channelbag_for_slot(action, slot, ensure=False):
    """The channelbag of ``slot`` in the action's first keyframe strip (made if ``ensure``)."""
    if not action.layers:
        if not ensure:
            return None
        action.layers.new("Layer")
    layer = action.layers[0]
    if not layer.strips:
        if not ensure:
            return None
        layer.strips.new(type="KEYFRAME")
    strip = layer.strips[0]
    if ensure:
        return strip.channelbag(slot, ensure=True)
    return strip.channelbag(slot)


def _ensure_pose(obj):
    # Assigning an action slot to an armature object whose pose was never built crashes
    # Blender (measured on 4.5 and 5.0), so build it first.
    if obj.pose is None:
        bpy.context.view_layer.update()
    if obj.pose is None:
        raise ValueError(f"armature object {obj.name!r} has no pose (is it in the view layer?)")


def new_action(obj, name):
    """A new Action with one OBJECT slot named after ``obj``, assigned to ``obj``."""
    _ensure_pose(obj)
    action = bpy.data.actions.new(name)
    slot = action.slots.new("OBJECT", obj.name)
    channelbag = channelbag_for_slot(action, slot, ensure=True)
    adt = obj.animation_data or obj.animation_data_create()
    adt.action = action
    adt.action_slot = slot
    return action, slot, channelbag


def _action_slot(obj, action):
    adt = obj.animation_data
    if adt is not None and adt.action == action and adt.action_slot is not None:
        return adt.action_slot
    slots = [s for s in action.slots if s.target_id_type in {"OBJECT", "UNSPECIFIED"}]
    for s in slots:
        if s.identifier == "OB" + obj.name:
            return s
    if len(slots) == 1:
        return slots[0]
    raise ValueError(f"cannot tell which slot of action {action.name!r} animates {obj.name!r}")


def write_fcurves(channelbag, curves, values, frames):
    """Make one F-curve per entry of ``curves`` ((data path, index, group) triples) keyed at
    ``frames`` (F,) with the rows of ``values`` (C, F).

    Keys are LINEAR and go in frame order. Like Blender's own BVH importer, this skips
    ``FCurve.update()`` (sorting, which in-order keys do not need, and recomputing Bezier
    handles, which LINEAR keys never use; any edit in Blender recomputes them). That is
    measured to be the single largest cost of the import, so leaving it out matters for speed.
    A curve whose values are all equal (in float32, as F-curves store them) gets two keys, on
    the first and the last frame, which evaluate to the same value on every frame.
    """
    values = np.asarray(values, dtype=np.float64)
    frames = np.asarray(frames, dtype=np.float64)
    fcurves = channelbag.fcurves
    if values.shape[1] > 2:
        v32 = values.astype(np.float32)
        const = np.all(v32 == v32[:, :1], axis=1)
        if const.any():
            flat = [c for c, k in zip(curves, const, strict=True) if k]
            _write_keys(fcurves, flat, values[const][:, :2], frames[[0, -1]])
            curves = [c for c, k in zip(curves, const, strict=True) if not k]
            values = values[~const]
    if len(curves):
        _write_keys(fcurves, curves, values, frames)


def _write_keys(fcurves, curves, values, frames):
    n_curves, n = values.shape
    co = np.empty((n_curves, n, 2), dtype=np.float32)
    co[:, :, 0] = frames
    co[:, :, 1] = values
    interp = np.full(n, _INTERP_LINEAR, dtype=np.uint8)
    for c, (data_path, index, group) in enumerate(curves):
        fc = fcurves.new(data_path, index=index)
        fc.group = group
        kps = fc.keyframe_points
        kps.add(n)
        kps.foreach_set("co", co[c].ravel())
        kps.foreach_set("interpolation", interp)


# --------------------------------------------------------------------------------------------
# Armature rest data


def rest_data(arm, bone_names):
    """Rest rotations (J, 3, 3) and heads (J, 3) of the named bones, armature space, float64."""
    bones = arm.bones
    flat = np.empty(len(bones) * 16, dtype=np.float32)
    bones.foreach_get("matrix_local", flat)  # column-major 4x4 per bone
    mats = flat.reshape(-1, 4, 4).transpose(0, 2, 1).astype(np.float64)
    index = [bones.find(name) for name in bone_names]
    mats = mats[index]
    rot = maths.quat_to_matrix(maths.matrix_to_quat(mats[:, :3, :3]))  # exactly orthonormal
    return rot, mats[:, :3, 3].copy()


def _stored_conversion(obj, axis_forward, axis_up, global_scale):
    data = obj.data
    if axis_forward is None:
        axis_forward = str(data.get(PROP_AXIS_FORWARD, DEFAULT_AXIS_FORWARD))
    if axis_up is None:
        axis_up = str(data.get(PROP_AXIS_UP, DEFAULT_AXIS_UP))
    if global_scale is None:
        global_scale = float(data.get(PROP_SCALE, 1.0))
    if not global_scale > 0.0:
        raise ValueError(f"global scale must be positive, got {global_scale}")
    return conversion_matrix(axis_forward, axis_up), float(global_scale)


def store_conversion(obj, axis_forward, axis_up, global_scale):
    """Remember on the armature data which axes and scale its Motion was converted with."""
    obj.data[PROP_AXIS_FORWARD] = axis_forward
    obj.data[PROP_AXIS_UP] = axis_up
    obj.data[PROP_SCALE] = float(global_scale)


def _blender_name(name):
    return name.encode("utf-8")[:63].decode("utf-8", "ignore")  # Blender's 63-byte name limit


def match_bones(obj, joint_names, parents):
    """Bone name of every joint; raises ValueError when a joint has no bone or the bone
    hierarchy differs from the joint hierarchy.

    Names are matched as Blender stores them: at most 63 bytes, and a repeated joint name
    (BVH files may repeat names) matches the ``.001``, ``.002``... bone Blender made for it.
    """
    bones = obj.data.bones
    names = []
    taken = set()
    missing = []
    for joint in joint_names:
        base = _blender_name(joint)
        candidate = base
        k = 0
        while candidate in taken:
            k += 1
            suffix = f".{k:03d}"
            candidate = _blender_name(base[: 63 - len(suffix)] + suffix) if k < 1000 else None
            if candidate is None:
                break
        if candidate is not None and candidate in bones:
            names.append(candidate)
            taken.add(candidate)
        else:
            missing.append(joint)
    if missing:
        more = f" and {len(missing) - 5} more" if len(missing) > 5 else ""
        raise ValueError(
            f"armature {obj.name!r} has no bones named {', '.join(map(repr, missing[:5]))}{more}"
        )
    for j, p in enumerate(parents):
        bone_parent = bones[names[j]].parent
        want = names[p] if p >= 0 else None
        got = bone_parent.name if bone_parent is not None else None
        if p >= 0 and got != want:
            raise ValueError(
                f"bone {names[j]!r} has parent {got!r} but joint {joint_names[j]!r} has {want!r}"
            )
    return names


# --------------------------------------------------------------------------------------------
# Motion -> Action


def pose_channels(motion_bl, rest_rot, rest_heads):
    """Pose-basis quaternions (J, F, 4) and locations (J, F, 3), joint-major, and which joints
    need location and rotation curves, for a Motion already converted to Blender space.

    For a unit quaternion (w, v), R_b^T (w, v) R_b is (w, R_b^T v): only the vector part turns.
    Joints need location (rotation) curves when they have position (rotation) channels or
    their translation differs from the offset (their rotation from the identity).
    """
    parents = np.asarray(motion_bl.parents)
    offsets = np.asarray(motion_bl.offsets(), dtype=np.float64)
    rot = np.asarray(motion_bl.local_rotations(), dtype=np.float64).transpose(1, 0, 2)
    t = np.asarray(motion_bl.local_translations(), dtype=np.float64).transpose(1, 0, 2)
    chans = motion_bl.channels()
    n_frames = rot.shape[1]

    basis_q = np.empty(rot.shape)
    basis_q[..., 0] = rot[..., 0]
    basis_q[..., 1:] = np.matmul(rot[..., 1:], rest_rot)  # row vectors: v @ R = (R^T v)^T
    basis_q = maths.make_continuous(basis_q, axis=1)
    ref = offsets.copy()
    roots = parents < 0
    ref[roots] = rest_heads[roots]  # root: relative to the bone's rest head
    delta = t - ref[:, None, :]
    basis_loc = np.matmul(delta, rest_rot)

    size = max(float(motion_bl.rest_height()), float(np.abs(offsets).max(initial=0.0)), 1e-12)
    has_loc = np.array([any(c.endswith("position") for c in ch) for ch in chans], dtype=bool)
    has_rot = np.array([any(c.endswith("rotation") for c in ch) for ch in chans], dtype=bool)
    if not has_loc.all():
        has_loc |= np.einsum("jfk,jfk->j", delta, delta) > n_frames * (1e-9 * size) ** 2
    if not has_rot.all():
        v = rot[..., 1:]
        has_rot |= np.einsum("jfk,jfk->j", v, v) > n_frames * 1e-24
    return basis_q, basis_loc, has_loc, has_rot


def apply_motion_blender_space(
    obj, motion_bl, bone_names, frame_start=1, name=None, rotation_mode="QUATERNION"
):
    """Write ``motion_bl`` (already in Blender axes and units) to a new Action on ``obj``."""
    if rotation_mode not in ROTATION_MODES:
        raise ValueError(f"rotation mode must be one of {ROTATION_MODES}, got {rotation_mode!r}")
    n_frames = int(motion_bl.frame_count)
    if n_frames < 1:
        raise ValueError("the motion has no frames")
    rest_rot, rest_heads = rest_data(obj.data, bone_names)
    basis_q, basis_loc, has_loc, has_rot = pose_channels(motion_bl, rest_rot, rest_heads)

    action, _slot, channelbag = new_action(obj, name or motion_bl.name or obj.name)
    try:
        action[PROP_FPS] = float(motion_bl.fps)
        frames = frame_start + np.arange(n_frames, dtype=np.float64)
        if rotation_mode == "QUATERNION":
            rot_values = basis_q
            rot_prop = "rotation_quaternion"
        else:
            rot_values = np.zeros(basis_q.shape[:-1] + (3,))
            if has_rot.any():
                euler = maths.quat_to_euler_continuous(
                    basis_q[has_rot].transpose(1, 0, 2), rotation_mode
                )
                rot_values[has_rot] = euler.transpose(1, 0, 2)
            rot_prop = "rotation_euler"
        curves = []
        columns = []
        for j, bone in enumerate(bone_names):
            obj.pose.bones[bone].rotation_mode = rotation_mode
            if not (has_loc[j] or has_rot[j]):
                continue
            group = channelbag.groups.new(bone)
            if has_loc[j]:
                path = bone_data_path(bone, "location")
                curves.extend((path, i, group) for i in range(3))
                columns.append(basis_loc[j].T)
            if has_rot[j]:
                path = bone_data_path(bone, rot_prop)
                curves.extend((path, i, group) for i in range(rot_values.shape[-1]))
                columns.append(rot_values[j].T)
        if curves:
            write_fcurves(channelbag, curves, np.concatenate(columns), frames)
    except BaseException:
        obj.animation_data.action = None
        bpy.data.actions.remove(action)
        raise
    return action


def apply_motion(
    obj,
    motion,
    frame_start=1,
    name=None,
    *,
    axis_forward=None,
    axis_up=None,
    global_scale=None,
    rotation_mode="QUATERNION",
):
    """Apply ``motion`` (file axes and units) to armature ``obj`` as a new Action; returns it.

    Joints are matched to bones by name (every joint needs a bone, with the same parent);
    bones without a joint are left alone. Motion frame i is keyed at ``frame_start + i``.
    Axes and scale default to those the armature was imported with (else ``-Z``, ``Y``, 1).
    Sets the matched pose bones' rotation mode to ``rotation_mode``. Existing Actions are not
    changed; the new one replaces the object's active Action.
    """
    if obj is None or obj.type != "ARMATURE":
        raise ValueError("apply_motion needs an armature object")
    basis, scale = _stored_conversion(obj, axis_forward, axis_up, global_scale)
    bone_names = match_bones(obj, list(motion.joint_names), list(motion.parents))
    motion_bl = motion.converted(basis, scale)
    return apply_motion_blender_space(
        obj, motion_bl, bone_names, frame_start, name, rotation_mode=rotation_mode
    )


def rest_motion(obj):
    """Armature ``obj``'s rest pose as a one-frame Motion in armature space (its bones as
    joints, parents first; a bone without children ends at its tail): what a retarget
    aims at. Returns (motion, bone names in joint order)."""
    names, parents = _bones_parent_first(obj.data)
    bones = obj.data.bones
    heads = np.array([bones[n].head_local for n in names], dtype=np.float64).reshape(-1, 3)
    tails = np.array([bones[n].tail_local for n in names], dtype=np.float64).reshape(-1, 3)
    parent = np.asarray(parents)
    offsets = heads.copy()
    offsets[parent >= 0] -= heads[parent[parent >= 0]]
    leaves = set(range(len(names))) - set(parents)
    end_sites = [(j, tuple(float(x) for x in tails[j] - heads[j])) for j in sorted(leaves)]
    rotations = np.zeros((1, len(names), 4))
    rotations[..., 0] = 1.0
    motion = native.augmg().Motion.from_arrays(
        names, parents, offsets, offsets[None], rotations, 30.0, name=obj.name, end_sites=end_sites
    )
    return motion, names


def retarget_motion(obj, motion, bone_map=None, foot_lock=True):
    """``motion`` (BVH axes) played by armature ``obj``'s own bones (other names, rest pose
    and proportions: ``augmg.retarget``), in Blender space; returns (motion, bone names)."""
    target, names = rest_motion(obj)
    out = native.augmg().Retarget(motion, target, bone_map).apply(motion, foot_lock)
    return out, names


# --------------------------------------------------------------------------------------------
# Action -> Motion


def _bones_parent_first(arm):
    """Bone names and parent indices, parents before children (Blender's own order, which
    is depth-first, else a depth-first walk from the roots)."""
    bones = list(arm.bones)
    if any(b.parent is not None and arm.bones.find(b.parent.name) > i for i, b in enumerate(bones)):
        bones = []
        stack = [b for b in reversed(arm.bones) if b.parent is None]
        while stack:
            b = stack.pop()
            bones.append(b)
            stack.extend(reversed(b.children))
    names = [b.name for b in bones]
    index = {n: i for i, n in enumerate(names)}
    parents = [index[b.parent.name] if b.parent is not None else -1 for b in bones]
    return names, parents


def _curve_frames(fcurves):
    first, last = np.inf, -np.inf
    for fc in fcurves:
        n = len(fc.keyframe_points)
        if n:
            co = np.empty(2 * n, dtype=np.float32)
            fc.keyframe_points.foreach_get("co", co)
            first = min(first, float(co[0::2].min()))
            last = max(last, float(co[0::2].max()))
    return first, last


def _sample(fc, frames, integer_frames):
    """Values of F-curve ``fc`` at ``frames`` (float64): a copy of the keys when they sit
    exactly on every frame, the value of a constant curve, else ``fc.evaluate`` per frame."""
    n = len(fc.keyframe_points)
    co = np.empty(2 * n, dtype=np.float32)
    fc.keyframe_points.foreach_get("co", co)
    plain = not fc.modifiers  # F-curve modifiers change values between and on keys
    if plain and integer_frames and n == len(frames) and np.array_equal(co[0::2], frames):
        return co[1::2].astype(np.float64)
    if plain and n and np.all(co[1::2] == co[1]):
        return np.full(len(frames), float(co[1]))  # constant (AugMG writes these as 2 keys)
    return np.fromiter((fc.evaluate(f) for f in frames), dtype=np.float64, count=len(frames))


def _pose_curves(obj, action, names):
    """Per bone of ``names``: {property: its F-curves of ``action`` on ``obj`` (None where
    one is missing)}; and every curve found. Raises when there is none."""
    _ensure_pose(obj)
    channelbag = channelbag_for_slot(action, _action_slot(obj, action))
    curves = {}
    if channelbag is not None:
        curves = {(fc.data_path, fc.array_index): fc for fc in channelbag.fcurves}
    per_bone = []
    for bname in names:
        found = {}
        for prop, n in (
            ("location", 3),
            ("rotation_quaternion", 4),
            ("rotation_euler", 3),
            ("rotation_axis_angle", 4),
        ):
            fcs = [curves.get((bone_data_path(bname, prop), i)) for i in range(n)]
            if any(fc is not None for fc in fcs):
                found[prop] = fcs
        per_bone.append(found)
    used = [fc for found in per_bone for fcs in found.values() for fc in fcs if fc is not None]
    if not used:
        raise ValueError(f"action {action.name!r} has no pose bone curves for {obj.name!r}")
    return per_bone, used


def key_range(obj, action):
    """(first, last) Blender frame of the keys :func:`action_to_motion` samples: Motion frame
    ``i`` (at the Action's own frame rate) is Blender frame ``first + i``."""
    _, used = _pose_curves(obj, action, _bones_parent_first(obj.data)[0])
    first, last = _curve_frames(used)
    return round(first, 4), round(last, 4)


def action_to_motion(
    obj, action=None, fps=None, *, axis_forward=None, axis_up=None, global_scale=None
):
    """Read ``action`` (default: the object's active Action) on armature ``obj`` back into an
    ``augmg.Motion`` in file axes and units (the inverse of :func:`apply_motion`).

    Every bone becomes a joint (Blender's bone order, parents first). The Action is sampled on
    its key range: ``fps=None`` keeps one Motion frame per Blender frame at the frame rate the
    Action was made for (AugMG stores it; else the scene's); another ``fps`` resamples in time.
    Quaternion, Euler and axis-angle curves are read (as the pose bone's rotation mode says).
    """
    if obj is None or obj.type != "ARMATURE":
        raise ValueError("action_to_motion needs an armature object")
    if action is None:
        action = obj.animation_data.action if obj.animation_data else None
    if action is None:
        raise ValueError(f"armature {obj.name!r} has no action")
    arm = obj.data
    names, parents = _bones_parent_first(arm)
    rest_rot, heads = rest_data(arm, names)
    per_bone, used = _pose_curves(obj, action, names)

    frame_fps = float(action.get(PROP_FPS, scene_fps(bpy.context.scene)))
    first, last = _curve_frames(used)
    first, last = round(first, 4), round(last, 4)
    if fps is None or abs(float(fps) - frame_fps) <= 1e-9 * frame_fps:
        fps = frame_fps
        step = 1.0
    else:
        fps = float(fps)
        step = frame_fps / fps
    count = int(np.floor((last - first) / step + 1e-6)) + 1
    frames = first + step * np.arange(count, dtype=np.float64)
    integer_frames = step == 1.0 and float(first).is_integer()

    n_joints = len(names)
    loc = np.zeros((count, n_joints, 3))
    quat = np.zeros((count, n_joints, 4))
    quat[..., 0] = 1.0
    has_loc = np.zeros(n_joints, dtype=bool)
    has_rot = np.zeros(n_joints, dtype=bool)
    for j, found in enumerate(per_bone):
        for prop, fcs in found.items():
            default = {"rotation_quaternion": (1, 0, 0, 0), "rotation_axis_angle": (0, 0, 1, 0)}
            base = default.get(prop, (0, 0, 0, 0))
            vals = np.stack(
                [
                    _sample(fc, frames, integer_frames) if fc is not None else np.full(count, b)
                    for fc, b in zip(fcs, base, strict=False)
                ],
                axis=-1,
            )
            found[prop] = vals
        if "location" in found:
            loc[:, j] = found["location"]
            has_loc[j] = True
        mode = obj.pose.bones[names[j]].rotation_mode
        order = {
            "QUATERNION": ("rotation_quaternion", "rotation_euler", "rotation_axis_angle"),
            "AXIS_ANGLE": ("rotation_axis_angle", "rotation_quaternion", "rotation_euler"),
        }.get(mode, ("rotation_euler", "rotation_quaternion", "rotation_axis_angle"))
        for prop in order:
            if prop not in found:
                continue
            vals = found[prop]
            has_rot[j] = True
            if prop == "rotation_quaternion":
                quat[:, j] = maths.qnormalize(vals)
            elif prop == "rotation_euler":
                euler_order = mode if mode in ROTATION_MODES[1:] else "XYZ"
                quat[:, j] = maths.euler_to_quat(vals, euler_order)
            else:
                axis = vals[:, 1:]
                norm = np.linalg.norm(axis, axis=-1, keepdims=True)
                axis = np.divide(axis, norm, out=np.zeros_like(axis), where=norm > 0)
                half = 0.5 * vals[:, :1]
                quat[:, j] = np.concatenate((np.cos(half), np.sin(half) * axis), axis=-1)
            break

    # Blender space: L = R_b B R_b^T, t = o + R_b loc (root: rest head + R_b loc).
    offsets = heads.copy()
    for j, p in enumerate(parents):
        if p >= 0:
            offsets[j] = heads[j] - heads[p]
    # Bone heads are float32; use the float64 offsets stored at import unless the rest pose
    # has been edited since.
    size = max(float(np.ptp(heads, axis=0).max()), 1e-12)
    for j, bname in enumerate(names):
        stored = arm.bones[bname].get(PROP_OFFSET)
        if stored is not None and len(stored) == 3:
            stored = np.asarray(list(stored), dtype=np.float64)
            if np.abs(stored - offsets[j]).max() <= 1e-5 * size:
                offsets[j] = stored
    local_rot = np.empty_like(quat)
    local_rot[..., 0] = quat[..., 0]
    local_rot[..., 1:] = maths.rotate(rest_rot, quat[..., 1:])
    local_t = offsets[None] + maths.rotate(rest_rot, loc)

    channels = []
    end_sites = []
    for j, bname in enumerate(names):
        bone = arm.bones[bname]
        stored = bone.get(PROP_CHANNELS)  # what the file had, when AugMG imported it
        stored = str(stored).split() if stored is not None else None
        rot_ch = [c for c in stored or () if c.endswith("rotation")]
        if not rot_ch and (stored is None or has_rot[j]):
            rot_ch = list(_DEFAULT_ROTATION_CHANNELS)
        pos = has_loc[j] or any(c.endswith("position") for c in stored or ())
        channels.append((_POSITION_CHANNELS if pos else []) + rot_ch)
        end = bone.get(PROP_END_SITE)
        if end is not None:
            end = np.asarray(list(end), dtype=np.float64).reshape(-1, 3)
            end_sites.extend((j, tuple(map(float, e))) for e in end)
        elif not bone.children:
            end_sites.append((j, tuple(map(float, bone.tail_local - bone.head_local))))

    motion_bl = native.augmg().Motion.from_arrays(
        names,
        parents,
        offsets,
        local_t,
        local_rot,
        fps,
        name=action.name,
        channels=channels,
        end_sites=end_sites,
    )
    basis, scale = _stored_conversion(obj, axis_forward, axis_up, global_scale)
    return motion_bl.converted(basis.T, 1.0 / scale)


# --------------------------------------------------------------------------------------------
# Writing motions onto an armature, undone together on failure


class MotionWriter:
    """Writes Motions (BVH axes, as the graph makes them) onto armature ``obj`` as new
    Actions starting at ``frame_start``, with timeline markers; made by :func:`writing`.

    ``use_fps_scale`` resamples each motion to the scene's frame rate, ``update_scene_fps``
    sets the scene's rate to the motion's instead, ``update_scene_duration`` extends the
    scene's end frame to the last frame written; ``retarget`` plays each motion on the
    armature's own bones (:func:`retarget_motion`, with the scene's :mod:`.bone_map`)."""

    def __init__(
        self,
        scene,
        obj,
        frame_start=1,
        use_fps_scale=False,
        update_scene_fps=False,
        update_scene_duration=False,
        retarget=False,
    ):
        self.scene, self.obj, self.frame_start = scene, obj, frame_start
        self.retarget = retarget
        self.use_fps_scale, self.update_scene_fps = use_fps_scale, update_scene_fps
        self.update_scene_duration = update_scene_duration
        adt = obj.animation_data
        self._had_animation_data = adt is not None
        self._old_action = adt.action if adt is not None else None
        self._old_slot = adt.action_slot if adt is not None else None
        self.actions = []  # written, oldest first
        self.markers = []  # added
        self._new_fps = None
        self._last_frame = None

    def time_scale(self, motion_fps):
        """Scene frames per frame of a motion at ``motion_fps`` as it is written."""
        fps = scene_fps(self.scene)
        if self.update_scene_fps or not self.use_fps_scale or same_fps(motion_fps, fps):
            return 1.0
        return fps / motion_fps

    def write(self, motion, name, segments=()):
        """Write ``motion`` as a new Action named ``name`` (it becomes the active one), with a
        timeline marker at the start of every (label, first frame, end) segment of it.
        Returns (Action, the motion written: resampled when Scale FPS is on)."""
        fps = float(motion.fps)
        time_scale = self.time_scale(fps)
        if self.update_scene_fps:
            check_scene_fps(fps, f"'{name}'")
            self._new_fps = fps
        elif time_scale != 1.0:
            motion = motion.resample(scene_fps(self.scene))
        check_frames(self.frame_start, int(motion.frame_count), f"'{name}'")
        if self.retarget:
            played, bones = retarget_motion(self.obj, motion, scene_bone_map(self.scene, self.obj))
            action = apply_motion_blender_space(
                self.obj, played, bones, frame_start=self.frame_start, name=name
            )
        else:
            action = apply_motion(
                self.obj,
                motion,
                frame_start=self.frame_start,
                name=name,
                axis_forward=DEFAULT_AXIS_FORWARD,
                axis_up=DEFAULT_AXIS_UP,
            )
        self.actions.append(action)
        self.add_markers(markers.segment_frames(segments, self.frame_start, time_scale))
        last = self.frame_start + int(motion.frame_count) - 1
        self._last_frame = last if self._last_frame is None else max(last, self._last_frame)
        return action, motion

    def add_markers(self, named_frames):
        """Add a timeline marker per (name, frame); returns the markers made."""
        made = markers.add_markers(self.scene, named_frames)
        self.markers.extend(made)
        return made

    def _commit(self):
        adt = self.obj.animation_data
        active = adt.action if adt is not None else None
        for action in (self._old_action, *self.actions):
            if action is None or action == active:
                continue
            if action.users == 0 and not action.use_fake_user:
                action.use_fake_user = True  # keep the replaced Actions in the file
        if self._new_fps is not None:
            set_scene_fps(self.scene, self._new_fps)
        if self.update_scene_duration and self._last_frame is not None:
            extend_frame_end(self.scene, self._last_frame)

    def _rollback(self):
        markers.remove_markers(self.scene, self.markers)
        if not self._had_animation_data:
            self.obj.animation_data_clear()
        elif self.obj.animation_data is not None:
            adt = self.obj.animation_data
            adt.action = self._old_action
            if self._old_action is not None and self._old_slot is not None:
                adt.action_slot = self._old_slot
        for action in reversed(self.actions):
            bpy.data.actions.remove(action)


@contextmanager
def writing(scene, obj, **options):
    """A :class:`MotionWriter` for armature ``obj`` (``options``: its keyword arguments).

    When the block raises, every Action and marker it wrote is removed and the armature's
    Action is as before; when it ends, replaced Actions keep a fake user (so they stay in the
    file) and the scene's frame rate and end frame are updated as the options say."""
    writer = MotionWriter(scene, obj, **options)
    try:
        yield writer
    except BaseException:
        writer._rollback()
        raise
    writer._commit()
