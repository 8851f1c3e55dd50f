"""The add-on on the artist's own files: ``blend_fixtures/`` (made by
``blend_fixtures/make_fixtures.py``) hold characters that are no mocap skeleton (a hand-made
A-posed game rig, a Rigify-style rig, the game rig saved by Blender 4.2) in scenes that already
hold Actions, NLA strips, markers and a movie clip. A generated walk is retargeted onto each:
it lands as a new Action whose limbs point where the source's do on every frame, with the feet
on the floor where the source's are planted, and every datablock that was there is unchanged.
"""

from __future__ import annotations

import math
import os
import shutil
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
FIXTURES = REPO / "blend_fixtures"
DATA = Path(os.environ.get("AUGMG_DATA", REPO / ".." / "shared" / "data"))
BVH = DATA / "mocap" / "deepmimic" / "bvh"

pytestmark = [pytest.mark.blender]

#: Fixture file -> (armature, Blender version that saved it, limb chains as
#: {(source joint, source joint): (target bone whose head starts the chain, bone whose tail
#: ends it)}, (left, right) ankle bones).
CHARACTERS = {
    "character.blend": (
        "Hero",
        (5, 0),
        {
            ("left_shoulder", "left_elbow"): ("upperarm_l", "upperarm_l"),
            ("right_shoulder", "right_elbow"): ("upperarm_r", "upperarm_r"),
            ("left_hip", "left_knee"): ("thigh_l", "thigh_l"),
            ("right_hip", "right_knee"): ("thigh_r", "thigh_r"),
            ("left_knee", "left_ankle"): ("calf_l", "calf_l"),
            ("right_knee", "right_ankle"): ("calf_r", "calf_r"),
        },
        ("foot_l", "foot_r"),
    ),
    "character_blender42.blend": None,  # as character.blend, saved by 4.2
    "rigify_style.blend": (
        "Rig",
        (5, 0),
        {
            ("left_shoulder", "left_elbow"): ("DEF-upper_arm.L", "DEF-upper_arm.L.001"),
            ("right_shoulder", "right_elbow"): ("DEF-upper_arm.R", "DEF-upper_arm.R.001"),
            ("left_hip", "left_knee"): ("DEF-thigh.L", "DEF-thigh.L.001"),
            ("right_hip", "right_knee"): ("DEF-thigh.R", "DEF-thigh.R.001"),
            ("left_knee", "left_ankle"): ("DEF-shin.L", "DEF-shin.L.001"),
            ("right_knee", "right_ankle"): ("DEF-shin.R", "DEF-shin.R.001"),
        },
        ("DEF-foot.L", "DEF-foot.R"),
    ),
}
CHARACTERS["character_blender42.blend"] = ("Hero", (4, 2), *CHARACTERS["character.blend"][2:])


def open_copy(bpy, tmp_path, name):
    """Opens a copy of fixture ``name`` (the repository's files are never written)."""
    folder = tmp_path / "fixtures"
    shutil.copytree(FIXTURES, folder, ignore=shutil.ignore_patterns("*.py", "__pycache__"))
    assert bpy.ops.wm.open_mainfile(filepath=str(folder / name), load_ui=False) == {"FINISHED"}
    return folder


def _keys(action):
    """Every key of an Action, legacy (Blender 4.2 files, versioned on load) or slotted."""
    out = {}
    for layer in action.layers:
        for strip in layer.strips:
            for bag in strip.channelbags:
                for fc in bag.fcurves:
                    co = np.empty(2 * len(fc.keyframe_points), dtype=np.float32)
                    fc.keyframe_points.foreach_get("co", co)
                    out[(bag.slot.identifier, fc.data_path, fc.array_index)] = co.tobytes()
    return out


def datablocks(bpy):
    """What the artist made: every Action's keys, NLA tracks and strips, markers, movie
    clips, objects (transforms, parents, custom properties), bones' rest, meshes, the scene's
    rate and range."""
    scene = bpy.context.scene
    objects = {}
    for o in bpy.data.objects:
        adt = o.animation_data
        objects[o.name] = {
            "matrix": tuple(tuple(r) for r in o.matrix_world),
            "parent": o.parent.name if o.parent else None,
            "props": {k: str(o[k]) for k in o.keys()},
            "action": adt.action.name if adt and adt.action else None,
            "nla": [
                (t.name, t.mute, [(s.name, s.action.name, s.frame_start, s.frame_end,
                                   s.blend_type) for s in t.strips])
                for t in (adt.nla_tracks if adt else [])
            ],
        }  # fmt: skip
    return {
        "actions": {a.name: (a.use_fake_user, _keys(a)) for a in bpy.data.actions},
        "objects": objects,
        "bones": {
            arm.name: [(b.name, tuple(b.head_local), tuple(b.tail_local)) for b in arm.bones]
            for arm in bpy.data.armatures
        },
        "meshes": {m.name: len(m.vertices) for m in bpy.data.meshes},
        "markers": [(m.name, m.frame) for m in scene.timeline_markers],
        "clips": [(c.name, c.filepath, c.frame_start) for c in bpy.data.movieclips],
        "scene": (scene.render.fps, scene.frame_start, scene.frame_end),
    }


def build_walk_graph(bpy):
    settings = bpy.context.scene.augmg_graph
    for label in ("walk", "run"):
        path = BVH / f"humanoid3d_{label}.bvh"
        assert bpy.ops.augmg.graph_clip_add_files(filepath=str(path)) == {"FINISHED"}
        settings.clips[-1].label = label
        settings.clips[-1].loop_cycles = 4
    assert bpy.ops.augmg.graph_build() == {"FINISHED"}


def select(bpy, obj):
    for o in bpy.context.view_layer.objects:
        o.select_set(o == obj)
    bpy.context.view_layer.objects.active = obj


def source_positions(motion):
    """The walk's joint positions in Blender's axes (BVH's x, -z, y)."""
    p = motion.world_positions()
    return np.stack([p[..., 0], -p[..., 2], p[..., 1]], axis=-1)


def planted(height_of_ankle, fps, height):
    """Frames an ankle is planted on: within 3% of the figure's height of its lowest and
    slower than 15% of the height per second (independent of the add-on's foot lock)."""
    z = np.asarray(height_of_ankle)
    speed = np.abs(np.gradient(z)) * fps
    return (z - z.min() < 0.03 * height) & (speed < 0.15 * height)


@pytest.mark.parametrize("name", sorted(CHARACTERS))
def test_a_walk_lands_on_the_artists_character_and_nothing_else_changes(
    blank, addon, tmp_path, name
):
    bpy = blank
    rig_name, version, chains, feet = CHARACTERS[name]
    open_copy(bpy, tmp_path, name)
    assert bpy.data.version[:2] == version
    rig = bpy.data.objects[rig_name]
    before = datablocks(bpy)
    assert before["actions"] and before["clips"] and before["markers"]  # the artist's work
    build_walk_graph(bpy)
    select(bpy, rig)
    # By name it cannot land: no bone is called like a DeepMimic joint.
    with pytest.raises(RuntimeError, match="has no bones named"):
        bpy.ops.augmg.graph_walk(sequence="walk:4", seed=1)
    assert datablocks(bpy) == before
    assert bpy.ops.augmg.graph_walk(sequence="walk:4", seed=1, retarget=True) == {"FINISHED"}

    after = datablocks(bpy)
    made = set(after["actions"]) - set(before["actions"])
    assert len(made) == 1 and rig.animation_data.action.name in made
    # Everything that was there is as it was, but for which Action the rig plays; the Action
    # it played before keeps a fake user, so saving the file does not drop it.
    for old, (fake, keys) in before["actions"].items():
        assert after["actions"][old] == (fake or old == before["objects"][rig_name]["action"], keys)
    for old, value in before["objects"].items():
        if old == rig_name:
            value = {**value, "action": rig.animation_data.action.name}
        assert after["objects"][old] == value, old
    for key in ("bones", "meshes", "clips", "scene"):
        assert after[key] == before[key], key
    assert after["markers"] == [*before["markers"], ("walk", 1)]  # the walk's label added

    graph = addon.common.store.graphs.in_memory(bpy.context.scene)
    walk = graph.walk_detailed(["walk"], [4], seed=1).motion
    src = source_positions(walk)
    joint = {n: i for i, n in enumerate(walk.joint_names)}
    bones = rig.pose.bones
    rest = rig.data.bones
    frames = range(walk.frame_count)
    worst = 0.0
    ankle_z = {f: [] for f in feet}
    start = bpy.context.scene.augmg_graph.frame_start
    for f in frames:
        bpy.context.scene.frame_set(start + f)
        for (a, b), (first, last) in chains.items():
            want = src[f, joint[b]] - src[f, joint[a]]
            got = np.array(bones[last].tail) - np.array(bones[first].head)
            cos = want @ got / np.linalg.norm(want) / np.linalg.norm(got)
            worst = max(worst, math.degrees(math.acos(min(1.0, max(-1.0, cos)))))
        for foot in feet:
            ankle_z[foot].append(bones[foot].head[2])
    assert worst <= 5.0, f"a limb points {worst:.1f} deg off the source's"

    height = max(b.head_local[2] for b in rest) - min(b.head_local[2] for b in rest)
    src_height = float(walk.rest_height())
    for foot, side in zip(feet, ("left_ankle", "right_ankle"), strict=True):
        on = planted(src[:, joint[side], 2], walk.fps, src_height)
        assert on.sum() >= 5, "the source walk plants each foot"
        z = np.array(ankle_z[foot])
        # The floor is z = 0; at rest the ankle stands at its rest height above it. (Measured
        # 1.2-1.5% of the height; the source's planted ankles themselves vary up to 3%.)
        off = np.abs(z[on] - rest[foot].head_local[2]) / height
        assert off.max() < 0.02, f"{foot} {off.max():.3f} x height off the floor when planted"
