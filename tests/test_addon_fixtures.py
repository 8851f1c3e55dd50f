"""The add-on on the artist's own files: ``blend_fixtures/`` (made by
``blend_fixtures/make_fixtures.py``) hold characters that are no mocap skeleton (a hand-made
A-posed game rig, a Rigify-style rig, the game rig saved by Blender 4.2) in scenes that already
hold Actions, NLA strips, markers and a movie clip. A generated walk is retargeted onto each:
it lands as a new Action whose limbs point where the source's do on every frame, with the feet
on the floor where the source's are planted, and every datablock that was there is unchanged.
"""

from __future__ import annotations

import json
import math
import os
import shutil
from pathlib import Path

import numpy as np
import pytest
from blend_state import action_keys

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
        "actions": {a.name: (a.use_fake_user, action_keys(a)) for a in bpy.data.actions},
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
    worst = limb_error(bpy, rig, walk, chains)
    assert worst <= 5.0, f"a limb points {worst:.1f} deg off the source's"

    src = source_positions(walk)
    joint = {n: i for i, n in enumerate(walk.joint_names)}
    rest = rig.data.bones
    ankle_z = {foot: [] for foot in feet}
    for f in range(walk.frame_count):
        bpy.context.scene.frame_set(1 + f)
        for foot in feet:
            ankle_z[foot].append(rig.pose.bones[foot].head[2])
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


def limb_error(bpy, rig, source, chains, frame_start=1):
    """Worst angle (degrees) over every frame between each source bone (joints ``a`` -> ``b``
    of ``source``, BVH axes) and the rig's chain (``first`` bone's head -> ``last``'s tail)."""
    src = source_positions(source)
    joint = {n: i for i, n in enumerate(source.joint_names)}
    worst = 0.0
    for f in range(source.frame_count):
        bpy.context.scene.frame_set(frame_start + f)
        for (a, b), (first, last) in chains.items():
            want = src[f, joint[b]] - src[f, joint[a]]
            bones = rig.pose.bones
            got = np.array(bones[last].tail) - np.array(bones[first].head)
            cos = want @ got / np.linalg.norm(want) / np.linalg.norm(got)
            worst = max(worst, math.degrees(math.acos(min(1.0, max(-1.0, cos)))))
    return worst


def test_find_bones_lists_the_roles_and_corrections_reach_the_retarget(blank, addon, tmp_path):
    bpy = blank
    open_copy(bpy, tmp_path, "character.blend")
    rig = bpy.data.objects["Hero"]
    select(bpy, rig)
    settings = bpy.context.scene.augmg_retarget
    assert bpy.ops.augmg.retarget_find_bones() == {"FINISHED"}
    roles = {item.role: item.bone for item in settings.roles}
    assert settings.armature == "Hero"
    assert roles["hips"] == "pelvis" and roles["chest"] == "spine_03"
    assert (roles["left_shoulder"], roles["left_elbow"], roles["left_wrist"]) == (
        "upperarm_l",
        "lowerarm_l",
        "hand_l",
    )
    assert (roles["right_knee"], roles["right_ankle"], roles["right_toe"]) == (
        "calf_r",
        "foot_r",
        "ball_r",
    )
    build_walk_graph(bpy)
    select(bpy, rig)
    # Corrections in the list: the left elbow is the wrist and the wrist the finger, so the
    # upper arm's chain runs from the shoulder to the hand and follows the source's upper arm.
    listed = {item.role: item for item in settings.roles}
    listed["left_elbow"].bone, listed["left_wrist"].bone = "hand_l", "index_01_l"
    assert bpy.ops.augmg.graph_walk(sequence="walk:2", seed=1, retarget=True) == {"FINISHED"}
    graph = addon.common.store.graphs.in_memory(bpy.context.scene)
    walk = graph.walk_detailed(["walk"], [2], seed=1).motion
    corrected = {("left_shoulder", "left_elbow"): ("upperarm_l", "lowerarm_l")}
    assert limb_error(bpy, rig, walk, corrected) <= 5.0
    # Saved as a bone map file, read back by a scene with an empty list.
    path = tmp_path / "hero.json"
    assert bpy.ops.augmg.retarget_save_map(filepath=str(path)) == {"FINISHED"}
    saved = json.loads(path.read_text())
    assert saved["target"]["left_elbow"] == "hand_l" and saved["target"]["hips"] == "pelvis"
    assert saved["target"]["left_wrist"] == "index_01_l"
    settings.roles.clear()
    settings.bone_map_file = str(path)
    assert addon.common.bone_map.bone_map(bpy.context.scene, rig) == saved
    # A bone that cannot play the role is refused, naming it, and nothing changes.
    bpy.context.scene.augmg_retarget.bone_map_file = ""
    assert bpy.ops.augmg.retarget_find_bones() == {"FINISHED"}
    next(item for item in settings.roles if item.role == "left_elbow").bone = "spine_02"
    before = datablocks(bpy)
    with pytest.raises(RuntimeError, match="hierarchy|spine_02"):
        bpy.ops.augmg.graph_walk(sequence="walk:2", seed=1, retarget=True)
    assert datablocks(bpy) == before
    next(item for item in settings.roles if item.role == "left_elbow").bone = "Elbow_Typo"
    with pytest.raises(RuntimeError, match="names bone 'Elbow_Typo' for left_elbow"):
        bpy.ops.augmg.graph_walk(sequence="walk:2", seed=1, retarget=True)
    settings.bone_map_file = str(tmp_path / "missing.json")
    with pytest.raises(RuntimeError, match="missing.json"):
        bpy.ops.augmg.retarget_find_bones()
    assert datablocks(bpy) == before


def test_roles_the_names_miss_are_listed_to_pick(blank, addon, tmp_path):
    bpy = blank
    open_copy(bpy, tmp_path, "character.blend")
    rig = bpy.data.objects["Hero"]
    rig.data.bones["calf_l"].name = "LegLowerA"  # a name no rule knows
    select(bpy, rig)
    settings = bpy.context.scene.augmg_retarget
    assert bpy.ops.augmg.retarget_find_bones() == {"FINISHED"}  # with a warning
    roles = {item.role: item for item in settings.roles}
    assert len(roles) == len(addon.common.native.augmg().RETARGET_ROLES)
    assert roles["left_knee"].bone == ""
    roles["left_knee"].bone = "LegLowerA"
    assert bpy.ops.augmg.retarget_find_bones() == {"FINISHED"}
    roles = {item.role: item for item in settings.roles}
    assert (roles["left_knee"].bone, roles["left_ankle"].bone) == ("LegLowerA", "foot_l")
    assert roles["hips"].bone == "pelvis"  # found again by the names


def test_apply_bvh_retargets_onto_the_rigify_style_rig(blank, addon, tmp_path):
    bpy = blank
    open_copy(bpy, tmp_path, "rigify_style.blend")
    rig = bpy.data.objects["Rig"]
    select(bpy, rig)
    before = datablocks(bpy)
    path = BVH / "humanoid3d_walk.bvh"
    with pytest.raises(RuntimeError, match="has no bones named"):
        bpy.ops.augmg.apply_mocap(filepath=str(path))
    assert datablocks(bpy) == before
    assert bpy.ops.augmg.apply_mocap(filepath=str(path), retarget=True, frame_start=5) == {
        "FINISHED"
    }
    assert rig.animation_data.action.name == "humanoid3d_walk"
    after = datablocks(bpy)
    assert set(after["actions"]) == set(before["actions"]) | {"humanoid3d_walk"}
    for old, (_fake, keys) in before["actions"].items():
        assert after["actions"][old][1] == keys
    source = addon.common.native.load_motion(str(path))
    chains = CHARACTERS["rigify_style.blend"][2]
    assert limb_error(bpy, rig, source, chains, frame_start=5) <= 5.0


def test_the_retarget_panel_lists_the_found_bones_to_pick(blank, addon, tmp_path):
    from ui_recorder import Recorder, draw, icons, labels_in, operators_in

    bpy = blank
    open_copy(bpy, tmp_path, "rigify_style.blend")
    rig = bpy.data.objects["Rig"]
    select(bpy, rig)
    panel = bpy.types.AUGMG_PT_retarget
    assert panel.bl_parent_id == "AUGMG_PT_armature_motion" and panel.poll(bpy.context)
    log = draw(bpy, panel, bpy.context)
    assert operators_in(log) == ["augmg.retarget_find_bones", "augmg.retarget_save_map"]
    assert not any(e[0] == "list" for e in log)  # nothing found yet
    assert not bpy.ops.augmg.retarget_save_map.poll()
    assert bpy.ops.augmg.retarget_find_bones() == {"FINISHED"}
    log = draw(bpy, panel, bpy.context)
    assert ("list", "AUGMG_UL_retarget_roles", "roles") in log
    settings = bpy.context.scene.augmg_retarget
    rows = []
    for item in settings.roles:
        row = Recorder(icons(bpy), rows)
        addon.mocap.panel.AUGMG_UL_retarget_roles.draw_row(bpy.context, row, item, "BONE_DATA", 0)
    assert rows.count(("prop_search", "bone", "bones")) == len(settings.roles)
    # Rigify's head bone is DEF-spine.006.
    assert "Head" in labels_in(rows) and settings.roles["head"].bone == "DEF-spine.006"
    # Another armature active: the list says whose bones it shows.
    bpy.ops.object.armature_add()
    log = draw(bpy, panel, bpy.context)
    assert any("Bones of Rig" in text for text in labels_in(log))
