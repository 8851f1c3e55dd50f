"""Makes the .blend files the add-on tests open: characters that are not any mocap skeleton,
in scenes that already hold the artist's own work.

Run with a Python that has ``bpy`` (the add-on is not needed):

    .venv/bin/python blend_fixtures/make_fixtures.py   # character.blend, rigify_style.blend
    python -m venv /tmp/bpy42 && /tmp/bpy42/bin/pip install bpy==4.2.23
    /tmp/bpy42/bin/python blend_fixtures/make_fixtures.py --legacy   # character_blender42

Files (every one is a mesh skinned to an armature, Z up, metres, facing -Y):

- ``character.blend``: "Hero", a hand-made rig with game-style bone names (``pelvis``,
  ``spine_01``, ``upperarm_l``, ``calf_r``, ``ball_l``...), a root bone on the floor, twist and
  finger bones off the limb chains, an A pose (arms 45 degrees down) and bone rolls of its own;
  its scene holds the artist's work a write must leave alone: an active Action, an NLA track
  with a strip of another Action, a fake-user Action, timeline markers, a movie clip
  (``plate.png``), a camera, a light, 24 fps and a frame range.
- ``rigify_style.blend``: "Rig", Rigify's deform bones (``DEF-spine`` .. ``DEF-spine.006``,
  ``DEF-upper_arm.L`` and its ``.001`` segment, ``DEF-shin.R.001``...) under a ``root`` with
  control bones beside them, in a T pose, shorter legs and a longer torso than Hero; its
  scene holds the same kind of work as Hero's.
- ``character_blender42.blend``: ``character.blend``'s content saved by Blender 4.2 (the Actions
  are pre-4.4 ones, without slots), so tests show a current Blender opens and writes onto it.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import bpy
from mathutils import Vector

HERE = Path(__file__).resolve().parent
PLATE = HERE / "plate.png"


def _mirror(bones):
    """Each ``_l`` / ``.L`` bone again on the right (x negated, roll negated)."""
    out = list(bones)
    for name, parent, head, tail, roll, deform in bones:
        left, right = ("_l", "_r") if "_l" in name else (".L", ".R")
        parent = parent.replace(left, right) if parent else parent
        flip = [(-p[0], p[1], p[2]) for p in (head, tail)]
        out.append((name.replace(left, right), parent, *flip, -roll, deform))
    return out


def _arm_down(shoulder, lengths, degrees, forward=0.0):
    """Joint points of an arm leaving ``shoulder`` sideways (+x), ``degrees`` below horizontal."""
    a = math.radians(degrees)
    d = Vector((math.cos(a), forward, -math.sin(a))).normalized()
    points = [Vector(shoulder)]
    for length in lengths:
        points.append(points[-1] + length * d)
    return [tuple(p) for p in points]


def hero_bones():
    """(name, parent, head, tail, roll in degrees, deform) of Hero, an A-posed game rig."""
    sh, el, wr, fi = _arm_down((0.17, 0.0, 1.47), (0.29, 0.26, 0.09), 45.0, forward=-0.04)
    left = [
        ("clavicle_l", "spine_03", (0.03, -0.03, 1.44), sh, 12.0, True),
        ("upperarm_l", "clavicle_l", sh, el, 90.0, True),
        ("upperarm_twist_01_l", "upperarm_l", sh, tuple((Vector(sh) + Vector(el)) / 2), 90.0, True),
        ("lowerarm_l", "upperarm_l", el, wr, 75.0, True),
        ("hand_l", "lowerarm_l", wr, fi, 45.0, True),
        ("index_01_l", "hand_l", fi, tuple(Vector(fi) + Vector((0.03, -0.01, -0.03))), 0.0, True),
        ("thigh_l", "pelvis", (0.10, 0.0, 0.97), (0.11, -0.02, 0.53), 20.0, True),
        ("calf_l", "thigh_l", (0.11, -0.02, 0.53), (0.11, 0.02, 0.10), 20.0, True),
        ("foot_l", "calf_l", (0.11, 0.02, 0.10), (0.11, -0.11, 0.03), -10.0, True),
        ("ball_l", "foot_l", (0.11, -0.11, 0.03), (0.11, -0.19, 0.03), 0.0, True),
        ("ik_foot_l", "root", (0.11, 0.02, 0.0), (0.11, 0.02, 0.12), 0.0, False),
    ]
    core = [
        ("root", None, (0.0, 0.0, 0.0), (0.0, 0.25, 0.0), 0.0, False),
        ("pelvis", "root", (0.0, 0.0, 0.98), (0.0, 0.0, 1.10), 0.0, True),
        ("spine_01", "pelvis", (0.0, 0.0, 1.10), (0.0, 0.01, 1.22), 0.0, True),
        ("spine_02", "spine_01", (0.0, 0.01, 1.22), (0.0, 0.01, 1.34), 0.0, True),
        ("spine_03", "spine_02", (0.0, 0.01, 1.34), (0.0, 0.0, 1.50), 0.0, True),
        ("neck_01", "spine_03", (0.0, 0.0, 1.50), (0.0, -0.02, 1.60), 0.0, True),
        ("head", "neck_01", (0.0, -0.02, 1.60), (0.0, -0.02, 1.80), 0.0, True),
    ]
    return core + _mirror(left)


def rigify_bones():
    """(name, parent, head, tail, roll, deform) of Rig: Rigify's deform bones in a T pose."""
    spine = [0.88, 0.98, 1.10, 1.22, 1.36, 1.44, 1.50, 1.70]  # DEF-spine .. .006 joints
    core = [("root", None, (0.0, 0.0, 0.0), (0.0, 0.4, 0.0), 0.0, False)]
    parent = "root"
    for i in range(7):
        name = "DEF-spine" if i == 0 else f"DEF-spine.{i:03d}"
        core.append((name, parent, (0, 0, spine[i]), (0, 0, spine[i + 1]), 0.0, True))
        parent = name
    core += [
        ("torso", "root", (0.0, 0.25, 0.98), (0.0, 0.45, 0.98), 0.0, False),
        ("head_ctrl", "torso", (0.0, 0.0, 1.50), (0.0, 0.0, 1.62), 0.0, False),
    ]
    sh, el, el2, wr, fi = (
        (0.20, 0, 1.40),
        (0.34, 0, 1.40),
        (0.48, 0.01, 1.40),
        (0.62, 0, 1.40),
        (
            0.70,
            0,
            1.40,
        ),
    )
    left = [
        ("DEF-shoulder.L", "DEF-spine.003", (0.02, -0.04, 1.36), sh, 0.0, True),
        ("DEF-upper_arm.L", "DEF-shoulder.L", sh, el, 0.0, True),
        ("DEF-upper_arm.L.001", "DEF-upper_arm.L", el, el2, 0.0, True),
        ("DEF-forearm.L", "DEF-upper_arm.L.001", el2, (0.55, 0, 1.40), 0.0, True),
        ("DEF-forearm.L.001", "DEF-forearm.L", (0.55, 0, 1.40), wr, 0.0, True),
        ("DEF-hand.L", "DEF-forearm.L.001", wr, fi, 0.0, True),
        ("DEF-pelvis.L", "DEF-spine", (0.0, 0.0, 0.90), (0.11, -0.05, 0.86), 0.0, True),
        ("DEF-thigh.L", "DEF-spine", (0.09, 0.0, 0.86), (0.09, -0.01, 0.66), 0.0, True),
        ("DEF-thigh.L.001", "DEF-thigh.L", (0.09, -0.01, 0.66), (0.09, -0.02, 0.47), 0.0, True),
        ("DEF-shin.L", "DEF-thigh.L.001", (0.09, -0.02, 0.47), (0.09, 0.0, 0.28), 0.0, True),
        ("DEF-shin.L.001", "DEF-shin.L", (0.09, 0.0, 0.28), (0.09, 0.02, 0.08), 0.0, True),
        ("DEF-foot.L", "DEF-shin.L.001", (0.09, 0.02, 0.08), (0.09, -0.10, 0.02), 0.0, True),
        ("DEF-toe.L", "DEF-foot.L", (0.09, -0.10, 0.02), (0.09, -0.17, 0.02), 0.0, True),
        ("hand_ik.L", "root", wr, (0.62, 0.1, 1.40), 0.0, False),
        ("foot_ik.L", "root", (0.09, 0.02, 0.0), (0.09, -0.12, 0.0), 0.0, False),
    ]
    return core + _mirror(left)


def _rig(name, bones, colour):
    """An armature object ``name`` with ``bones``, and a mesh skinned to its deform bones."""
    arm = bpy.data.armatures.new(name)
    obj = bpy.data.objects.new(name, arm)
    bpy.context.scene.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    bpy.ops.object.mode_set(mode="EDIT")
    for bname, parent, head, tail, roll, deform in bones:
        eb = arm.edit_bones.new(bname)
        eb.head, eb.tail, eb.roll, eb.use_deform = head, tail, math.radians(roll), deform
        if parent:
            eb.parent = arm.edit_bones[parent]
            eb.use_connect = (eb.parent.tail - eb.head).length < 1e-6
    bpy.ops.object.mode_set(mode="OBJECT")
    skin(obj, bones, colour)
    return obj


def skin(rig, bones, colour, sides=8):
    """One mesh of a tapered 8-sided tube around every deform bone, weighted to that bone."""
    verts, faces, groups = [], [], []
    for bname, _parent, head, tail, _roll, deform in bones:
        if not deform:
            continue
        h, t = Vector(head), Vector(tail)
        axis = (t - h).normalized()
        side = axis.orthogonal().normalized()
        up = axis.cross(side)
        radius = min(0.06, max(0.015, 0.22 * (t - h).length))
        first = len(verts)
        for end in (h, t):
            for k in range(sides):
                a = 2 * math.pi * k / sides
                verts.append(tuple(end + radius * (math.cos(a) * side + math.sin(a) * up)))
        faces += [
            (first + k, first + (k + 1) % sides, first + sides + (k + 1) % sides, first + sides + k)
            for k in range(sides)
        ]
        groups.append((bname, range(first, first + 2 * sides)))
    mesh = bpy.data.meshes.new(f"{rig.name}_Body")
    mesh.from_pydata(verts, [], faces)
    mat = bpy.data.materials.new(f"{rig.name}_Skin")
    mat.diffuse_color = colour
    mesh.materials.append(mat)
    body = bpy.data.objects.new(f"{rig.name}_Body", mesh)
    bpy.context.scene.collection.objects.link(body)
    for bname, index in groups:
        body.vertex_groups.new(name=bname).add(list(index), 1.0, "REPLACE")
    body.parent = rig
    body.modifiers.new("Armature", "ARMATURE").object = rig


def _key_action(rig, name, bone, frames, angle):
    """A new Action ``name`` turning ``bone`` about its X axis by +-``angle`` over ``frames``
    (keyed through ``keyframe_insert``, as an artist would, on any Blender version)."""
    adt = rig.animation_data or rig.animation_data_create()
    adt.action = None
    pb = rig.pose.bones[bone]
    pb.rotation_mode = "XYZ"
    for i, f in enumerate(frames):
        pb.rotation_euler = (math.radians(angle) * (-1) ** i, 0.0, 0.0)
        pb.keyframe_insert("rotation_euler", frame=f)
    pb.location = (0.0, 0.0, 0.0)
    pb.keyframe_insert("location", frame=frames[0])
    action = adt.action
    action.name = name
    pb.rotation_euler = (0.0, 0.0, 0.0)
    return action


def _plate():
    """``plate.png``: a small gradient picture the movie clip shows."""
    if not PLATE.exists():
        img = bpy.data.images.new("plate", 32, 24)
        img.pixels = [v for y in range(24) for x in range(32) for v in (x / 31, y / 23, 0.5, 1.0)]
        img.filepath_raw = str(PLATE)
        img.file_format = "PNG"
        img.save()
        bpy.data.images.remove(img)
    return bpy.data.movieclips.load(str(PLATE))


def _scene_with_work(rig, arm, head, spine):
    """The artist's own work in ``rig``'s scene, which AugMG must leave as it is: Actions
    keyed on its bones ``arm``, ``head`` and ``spine``, an NLA strip, markers, a movie clip."""
    scene = bpy.context.scene
    scene.render.fps, scene.frame_start, scene.frame_end = 24, 1, 48
    wave = _key_action(rig, f"{rig.name}_Wave", arm, (1, 12, 24), 30.0)
    track = rig.animation_data.nla_tracks.new()
    track.name = "Base"
    strip = track.strips.new("Wave", 10, wave)
    strip.blend_type = "ADD"
    unused = _key_action(rig, f"{rig.name}_Unused", head, (1, 20), 10.0)
    unused.use_fake_user = True
    _key_action(rig, f"{rig.name}_Idle", spine, (1, 24, 48), 5.0)  # stays the active Action
    scene.timeline_markers.new("start", frame=1)
    scene.timeline_markers.new("hit", frame=17)
    clip = _plate()
    clip.name, clip.frame_start, clip.use_fake_user = "Plate", 5, True
    scene.active_clip = clip
    cam = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    cam.location, cam.rotation_euler = (0.0, -6.0, 1.1), (math.radians(90), 0.0, 0.0)
    scene.collection.objects.link(cam)
    scene.camera = cam
    light = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN"))
    light.rotation_euler = (math.radians(40), 0.0, math.radians(30))
    scene.collection.objects.link(light)
    rig["artist_note"] = "keep me"


def _save(path):
    bpy.context.preferences.filepaths.save_version = 0  # no .blend1 backups
    bpy.ops.wm.save_as_mainfile(filepath=str(path), compress=True)
    print(f"wrote {path} ({path.stat().st_size} bytes, Blender {bpy.app.version_string})")


def make(legacy=False):
    """Writes the fixtures (``legacy``: only ``character_blender42.blend``)."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    hero = _rig("Hero", hero_bones(), (0.8, 0.45, 0.3, 1.0))
    _scene_with_work(hero, "upperarm_l", "head", "spine_02")
    if legacy:
        if bpy.app.version[:2] != (4, 2):
            sys.exit(f"--legacy needs Blender 4.2's bpy, this is {bpy.app.version_string}")
        _save(HERE / "character_blender42.blend")
        return
    _save(HERE / "character.blend")
    bpy.ops.wm.read_factory_settings(use_empty=True)
    rig = _rig("Rig", rigify_bones(), (0.3, 0.5, 0.8, 1.0))
    _scene_with_work(rig, "DEF-upper_arm.L", "DEF-spine.006", "DEF-spine.002")
    _save(HERE / "rigify_style.blend")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--legacy", action="store_true", help="character_blender42.blend only")
    make(parser.parse_args().legacy)
