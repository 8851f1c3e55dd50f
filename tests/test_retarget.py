"""Retargeting through the Python API: bone directions against the source's own forward
kinematics (numpy), Rigify- and Mixamo-named rigs, bone maps and their files, and bad input."""

from __future__ import annotations

import json
from pathlib import Path

import augmg
import numpy as np
import pytest
from augmg.retarget import (
    ROLES,
    Retarget,
    find_roles,
    load_bone_map,
    retarget,
    save_bone_map,
)

SOURCES = {
    "cmu": "mocap/cmu_cgspeed/01_01.bvh",
    "deepmimic": "mocap/deepmimic/bvh/humanoid3d_walk.bvh",
}


def _load(data_dir: Path, key: str) -> augmg.Motion:
    m = augmg.load_bvh(data_dir / SOURCES[key])
    return m.slice(0, min(300, m.frame_count))


def _bone(m: augmg.Motion, parent: str, child: str) -> np.ndarray:
    """World direction of the bone parent -> child per frame (unit vectors)."""
    w = m.world_positions()
    i, j = m.joint_names.index(parent), m.joint_names.index(child)
    v = w[:, j] - w[:, i]
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def _angles(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.degrees(np.arccos(np.clip(np.sum(a * b, axis=1), -1.0, 1.0)))


def _rig(names: dict[str, str], source: augmg.Motion) -> augmg.Motion:
    """The source's skeleton renamed (an artist's rig with other bone names), one frame."""
    new = [names.get(n, f"extra_{i}") for i, n in enumerate(source.joint_names)]
    return augmg.Motion.from_arrays(
        new,
        source.parents,
        source.offsets() * 0.01,  # another unit and size
        source.local_translations()[:1] * 0.01,
        source.local_rotations()[:1],
        source.fps,
        end_sites=source.end_sites(),
    )


RIGIFY = {
    "Hips": "DEF-spine",
    "LowerBack": "DEF-spine.001",
    "Spine": "DEF-spine.002",
    "Spine1": "DEF-spine.003",
    "Neck": "DEF-spine.004",
    "Neck1": "DEF-spine.005",
    "Head": "DEF-spine.006",
    "LeftShoulder": "DEF-shoulder.L",
    "LeftArm": "DEF-upper_arm.L",
    "LeftForeArm": "DEF-forearm.L",
    "LeftHand": "DEF-hand.L",
    "RightShoulder": "DEF-shoulder.R",
    "RightArm": "DEF-upper_arm.R",
    "RightForeArm": "DEF-forearm.R",
    "RightHand": "DEF-hand.R",
    "LHipJoint": "DEF-pelvis.L",
    "LeftUpLeg": "DEF-thigh.L",
    "LeftLeg": "DEF-shin.L",
    "LeftFoot": "DEF-foot.L",
    "LeftToeBase": "DEF-toe.L",
    "RHipJoint": "DEF-pelvis.R",
    "RightUpLeg": "DEF-thigh.R",
    "RightLeg": "DEF-shin.R",
    "RightFoot": "DEF-foot.R",
    "RightToeBase": "DEF-toe.R",
}
MIXAMO = {k: "mixamorig:" + k for k in RIGIFY}


def test_limb_bones_of_a_deepmimic_walk_follow_onto_cmu_within_five_degrees(data_dir: Path) -> None:
    walk = _load(data_dir, "deepmimic")
    cmu = _load(data_dir, "cmu")
    out = retarget(walk, cmu, foot_lock=False)
    assert out.joint_names == cmu.joint_names and out.frame_count == walk.frame_count
    pairs = [
        (("left_shoulder", "left_elbow"), ("LeftArm", "LeftForeArm")),
        (("left_hip", "left_knee"), ("LeftUpLeg", "LeftLeg")),
        (("right_knee", "right_ankle"), ("RightLeg", "RightFoot")),
    ]
    for (sp, sc), (tp, tc) in pairs:
        err = _angles(_bone(walk, sp, sc), _bone(out, tp, tc))
        assert err.max() <= 5.0, f"{tp}: {err.max():.2f} deg"


@pytest.mark.parametrize("names", [RIGIFY, MIXAMO], ids=["rigify", "mixamo"])
def test_rigs_named_like_rigify_or_mixamo_are_found_without_a_bone_map(
    data_dir: Path, names: dict[str, str]
) -> None:
    cmu = _load(data_dir, "cmu")
    rig = _rig(names, cmu)
    bone_map = {"target": {"head": names["Head"]}} if names is RIGIFY else None
    r = Retarget(_load(data_dir, "deepmimic"), rig, bone_map)
    rules = dict(r.mapping())
    assert rules[names["LeftForeArm"]].startswith("forearm.L <- left_elbow")
    assert rules[names["RightUpLeg"]].startswith("thigh.R <- right_hip")
    assert rules[names["Hips"]] == "pelvis frame"
    out = r.apply(_load(data_dir, "deepmimic"), foot_lock=False)
    walk = _load(data_dir, "deepmimic")
    err = _angles(
        _bone(walk, "left_knee", "left_ankle"), _bone(out, names["LeftLeg"], names["LeftFoot"])
    )
    assert err.max() <= 5.0
    # The root's path is scaled by the legs: the rig is in metres x 0.01 of CMU units.
    assert 0.0 < r.scale < 1.0


def test_found_roles_name_the_joints_a_retarget_reads_and_take_corrections(
    data_dir: Path,
) -> None:
    walk = _load(data_dir, "deepmimic")
    roles = find_roles(walk)
    assert list(roles) == list(ROLES)
    assert roles["left_knee"] == "left_knee" and roles["right_ankle"] == "right_ankle"
    # DeepMimic has no wrist or toe joints: the elbow's and ankle's bones end at end sites.
    assert roles["left_wrist"] == "left_elbow (end)" and roles["left_toe"] == "left_ankle (end)"
    assert roles["hips"] == "root" and roles["chest"] == "chest"
    rig = _rig(RIGIFY, _load(data_dir, "cmu"))
    assert find_roles(rig)["head"] == "DEF-spine.006"
    fixed = find_roles(rig, {"head": "DEF-spine.005"})
    assert fixed["head"] == "DEF-spine.005"
    assert dict(Retarget(walk, rig, {"target": {"head": "DEF-spine.005"}}).mapping())[
        "DEF-spine.004"
    ].startswith("neck")
    with pytest.raises(ValueError, match="unknown role"):
        find_roles(rig, {"noggin": "DEF-spine.006"})
    with pytest.raises(ValueError, match="does not have"):
        find_roles(rig, {"head": "Noggin"})


def test_bone_maps_round_trip_through_json_and_name_bad_entries(
    tmp_path: Path, data_dir: Path
) -> None:
    cmu = _load(data_dir, "cmu")
    walk = _load(data_dir, "deepmimic")
    bone_map = {"source": {}, "target": {"head": "Head", "left_toe": "LeftToeBase"}}
    path = save_bone_map(tmp_path / "map.json", bone_map)
    assert load_bone_map(path) == bone_map
    assert "head" in ROLES and "hips" in ROLES
    with pytest.raises(ValueError, match="unknown role"):
        Retarget(walk, cmu, {"target": {"noggin": "Head"}})
    with pytest.raises(ValueError, match='names "Hed" for head'):
        Retarget(walk, cmu, {"target": {"head": "Hed"}})
    with pytest.raises(ValueError, match="unknown keys"):
        Retarget(walk, cmu, {"targets": {}})
    (tmp_path / "bad.json").write_text("{not json")
    with pytest.raises(ValueError, match="bad.json"):
        load_bone_map(tmp_path / "bad.json")
    (tmp_path / "list.json").write_text(json.dumps([1, 2]))
    with pytest.raises(ValueError, match="list.json"):
        load_bone_map(tmp_path / "list.json")
    # Special, huge, binary and missing files end in an error naming them, never a hang.
    with pytest.raises(ValueError, match="/dev/zero: not a bone map file"):
        load_bone_map("/dev/zero")
    with pytest.raises(ValueError, match="not a regular file"):
        load_bone_map(tmp_path)
    (tmp_path / "big.json").write_bytes(b" " * (2 << 20))
    with pytest.raises(ValueError, match="big.json: not a bone map: larger than"):
        load_bone_map(tmp_path / "big.json")
    (tmp_path / "bin.json").write_bytes(b"\xff\xfe\x00")
    with pytest.raises(ValueError, match="bin.json: not a bone map"):
        load_bone_map(tmp_path / "bin.json")
    with pytest.raises(ValueError, match="missing"):
        load_bone_map(tmp_path / "gone.json")


def test_a_motion_of_another_skeleton_or_a_body_without_legs_is_refused(data_dir: Path) -> None:
    cmu = _load(data_dir, "cmu")
    walk = _load(data_dir, "deepmimic")
    r = Retarget(walk, cmu)
    with pytest.raises(ValueError, match="not the retarget's source skeleton"):
        r.apply(cmu)
    arm = augmg.Motion.from_arrays(
        ["root", "LeftArm", "LeftForeArm"],
        [-1, 0, 1],
        np.array([[0.0, 0, 0], [1, 0, 0], [1, 0, 0]]),
        np.zeros((1, 3, 3)),
        np.tile([1.0, 0, 0, 0], (1, 3, 1)),
        30.0,
    )
    with pytest.raises(
        ValueError, match="target skeleton: no joint found for left_hip, left_knee, left_ankle"
    ):
        Retarget(walk, arm)


def _step(m: augmg.Motion) -> float:
    """Largest frame-to-frame move of any joint."""
    w = m.world_positions()
    return float(np.linalg.norm(np.diff(w, axis=0), axis=2).max())


def test_one_graph_over_all_five_sources_walks_across_them_without_jumps(data_dir: Path) -> None:
    mocap = data_dir / "mocap"
    dm = augmg.load_bvh(mocap / "deepmimic/bvh/humanoid3d_walk.bvh").looped(4)
    run = augmg.load_deepmimic(
        mocap / "deepmimic/json/humanoid3d_run.txt", mocap / "deepmimic/humanoid.urdf"
    ).looped(4)
    iclone = [augmg.load_bvh(mocap / f"cmu_iclone/{n}.bvh") for n in ("002_01", "007_02")]
    with pytest.warns(UserWarning, match="3070 rows"):
        boxing = augmg.load_bvh(mocap / "assimp/Boxing_Toes.bvh")
    cmu = augmg.load_bvh(mocap / "cmu_cgspeed/01_01.bvh")
    clips = [dm, run, *iclone, boxing.slice(0, 1200), cmu.slice(120, 1320)]
    labels = ["walk", "run", "walk", "walk", "box", "jump"]
    g = augmg.MotionGraph.build(clips, labels, threshold="60%", retarget_to="first")
    assert g.retargeted[0] == "as is" and all(r.startswith("retargeted") for r in g.retargeted[2:])
    kept = set(g.clip_names)
    assert {"humanoid3d_walk", "Boxing_Toes"} <= kept, kept
    w = g.walk_detailed(["walk", "box", "walk"], [3.0, 3.0, 3.0], seed=1)
    order = [label for label, start, end in w.segments if end - start >= 10]
    assert [x for n, x in enumerate(order) if n == 0 or order[n - 1] != x] == [
        "walk",
        "box",
        "walk",
    ]
    # Continuity: no frame of the walk moves a joint further than the graph's own clips do.
    largest = max(_step(g.clip(c)) for c in range(len(g.clip_names)))
    assert _step(w.motion) <= 1.5 * largest, (_step(w.motion), largest)
    for q in g.transition_quality():
        assert np.isfinite(q["root_velocity_jump"]) and np.isfinite(q["foot_skate"])
