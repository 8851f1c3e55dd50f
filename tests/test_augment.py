"""AugMG acceptance 4: a walk -> jump transition that passes through a crouch seen in a
"video frame", where the plain graph's walk -> jump blend does not.

Clips (one skeleton, DeepMimic humanoid): walk and run cycles, and the standing jump split
into crouch (source frames 0..40 at 60 fps) / jump (40..80) / land (80..107). The crouch
frames carry their own label, so no plain walk -> jump transition plays them. The
"video frame" is the deepest crouch (graph frame 16 of the jump clip): first its mocap joints
projected by a known camera (``augmg.pose.project``), then (Blender test) a Workbench render
of the mannequin read by the BlazePose network, with the viewpoint estimated from that pose.
"""

from __future__ import annotations

import os
from pathlib import Path

import augmg
import numpy as np
import pytest
from augmg.images import write_png
from augmg.pose import Keypoints, body_positions, draw_keypoints, look_at, project

DATA = Path(os.environ.get("AUGMG_DATA", Path(__file__).resolve().parents[2] / "shared" / "data"))
DM = DATA / "mocap" / "deepmimic" / "bvh"
CROUCH = 16  # graph frame (30 fps) of the jump clip with the lowest pelvis before take-off
JUMP_CLIP = 2
CORE = 15  # body-model core joints compared by the pose error


@pytest.fixture(scope="module")
def graph() -> augmg.MotionGraph:
    walk = augmg.load_bvh(DM / "humanoid3d_walk.bvh").looped(3, True)
    run = augmg.load_bvh(DM / "humanoid3d_run.bvh").looped(3, True)
    jump = augmg.load_bvh(DM / "humanoid3d_jump.bvh")
    labels = ["walk", "run", [(0, 40, "crouch"), (40, 80, "jump"), (80, 107, "land")]]
    return augmg.MotionGraph.build(
        [walk, run, jump],
        labels,
        window=10,
        threshold="50%",
        pair_thresholds={("walk", "jump"): "100%", ("land", "walk"): "100%"},
    )


def _pose_error(a: np.ndarray, b: np.ndarray) -> float:
    """Mean core-joint distance after centring both on the pelvis and turning b about Y."""
    pelvis = 2
    p, q = a[:CORE] - a[pelvis], b[:CORE] - b[pelvis]
    t = np.arctan2(
        (q[:, 2] * p[:, 0] - q[:, 0] * p[:, 2]).sum(), (q[:, 0] * p[:, 0] + q[:, 2] * p[:, 2]).sum()
    )
    c, s = np.cos(t), np.sin(t)
    r = np.stack([q[:, 0] * c + q[:, 2] * s, q[:, 1], -q[:, 0] * s + q[:, 2] * c], axis=1)
    return float(np.linalg.norm(p - r, axis=1).mean())


def _closest(motion: augmg.Motion, target: np.ndarray) -> tuple[float, int]:
    _, pos = body_positions(motion)
    errors = [_pose_error(target, pos[f]) for f in range(pos.shape[0])]
    f = int(np.argmin(errors))
    return errors[f], f


def _stick(
    camera: np.ndarray, points: np.ndarray, names: list[str], color: tuple[int, int, int]
) -> np.ndarray:
    uv = project(camera, points)
    kp = Keypoints.from_dict({n: tuple(uv[i]) for i, n in enumerate(names)})
    return draw_keypoints(np.full((240, 200, 3), 255, np.uint8), kp, color=color, box_color=None)


def test_augmented_walk_to_jump_passes_the_seen_crouch(
    graph: augmg.MotionGraph, tmp_path: Path
) -> None:
    names, pos = body_positions(graph.clip(JUMP_CLIP))
    target = pos[CROUCH]
    height = float(pos[0, :, 1].max() - pos[0, :, 1].min())
    threshold = 0.05 * height
    assert graph.clip_labels(JUMP_CLIP)[CROUCH] == "crouch"

    # The "video frame": the crouch seen from the front-left, 3 m away, 200x240 pixels.
    pelvis = target[2]
    camera = look_at(pelvis + np.array([2.1, 0.3, 2.1]), pelvis, focal=260.0, size=(200, 240))
    uv = project(camera, target)
    kp = Keypoints.from_dict({n: tuple(uv[i]) for i, n in enumerate(names)})

    # The default match_weight (2) ranks down walk frames whose projection looks like the
    # crouch (2D false positives), which would otherwise win with D = 0 into themselves.
    candidates = graph.augment_candidates(
        kp, "walk", "jump", camera=camera, candidates=10, max_offset_s=0.5
    )
    assert candidates, "no augmented candidate"
    totals = [c.total for c in candidates]
    assert totals == sorted(totals)
    best = candidates[0]
    aug_motion, _ = graph.candidate_clip(best, lead=0)
    assert aug_motion.frame_count == best.frames
    aug_err, aug_frame = _closest(aug_motion, target)

    plain = graph.cheapest_transition("walk", "jump")
    assert plain is not None, "the plain graph has no walk -> jump transition"
    plain_motion, _ = graph.transition_clip(plain, lead=0)
    assert plain_motion.frame_count == graph.window
    plain_err, plain_frame = _closest(plain_motion, target)

    aug_q = graph.candidate_quality(best)
    plain_q = graph.transition_quality()[plain]
    print(f"\nbody height {height:.3f} m, pose error threshold {threshold:.3f} m")
    print(f"augmented: {best!r}, costs {best.costs}")
    print(f"  min pose error {aug_err:.4f} m at frame {aug_frame}/{best.frames}; quality {aug_q}")
    print(f"plain transition {graph.transitions()[plain]}")
    print(
        f"  min pose error {plain_err:.4f} m at frame {plain_frame}/{graph.window};",
        f"quality {plain_q}",
    )

    # Side-by-side check frames: the seen pose, the augmented and the plain closest frames.
    _, aug_pos = body_positions(aug_motion)
    _, plain_pos = body_positions(plain_motion)
    panels = [_stick(camera, target, names, (200, 30, 30))]
    for p, color in ((aug_pos[aug_frame], (30, 140, 30)), (plain_pos[plain_frame], (30, 30, 200))):
        placed = p - p[2] + pelvis  # pelvis on the seen pose's, for the same camera
        panels.append(_stick(camera, placed, names, color))
    out = write_png(tmp_path / "augment_check.png", np.concatenate(panels, axis=1))
    print(f"check frames: {out}")

    assert aug_err <= threshold, f"augmented transition misses the crouch by {aug_err:.3f} m"
    assert plain_err > threshold, f"plain transition already passes the crouch ({plain_err:.3f} m)"


def test_walks_take_the_augmented_transition_and_it_persists(
    graph: augmg.MotionGraph, tmp_path: Path
) -> None:
    plain_transitions = graph.transitions()
    plain_summary = graph.summary()
    assert plain_summary["augmented"] == 0
    names, pos = body_positions(graph.clip(JUMP_CLIP))
    target = pos[CROUCH]
    candidate = graph.enhanced_candidates([(JUMP_CLIP, CROUCH, 0.0)], "walk", "jump")[0]
    assert candidate.reference == (JUMP_CLIP, CROUCH)
    gid = graph.add_augmented(candidate)
    try:
        # The counts are the walks' graph: one more edge (and its departure and arrival
        # nodes when they were not nodes yet); the plain transitions stay as they were.
        summary = graph.summary()
        assert summary["augmented"] == 1
        assert summary["edges"] > plain_summary["edges"]
        assert summary["nodes"] >= plain_summary["nodes"]
        assert summary["transitions"] == plain_summary["transitions"]
        listed = graph.augmented()
        assert [a.id for a in listed] == [gid] and listed[0].reference == candidate.reference
        walk = graph.walk_detailed(["walk", "jump"], [2.0, 1.0], augmented="force")
        err, _ = _closest(walk.motion, target)
        height = float(pos[0, :, 1].max() - pos[0, :, 1].min())
        print(f"\nforced walk: segments {walk.segments}, min pose error to the crouch {err:.4f} m")
        assert err <= 0.05 * height
        assert [s[0] for s in walk.segments][:2] == ["walk", "jump"]

        path = tmp_path / "g.augmg"
        graph.save(path)
        loaded = augmg.MotionGraph.load(path)
        assert [(a.id, a.reference, a.total) for a in loaded.augmented()] == [
            (gid, candidate.reference, candidate.total)
        ]
        clip, start = loaded.augmented_clip(gid, lead=5)
        assert start == 5 and clip.frame_count == candidate.frames + 10
    finally:
        graph.discard_augmented(gid)
    assert graph.augmented() == []
    assert graph.transitions() == plain_transitions
    assert graph.summary() == plain_summary
    with pytest.raises(ValueError):
        graph.discard_augmented(gid)


@pytest.mark.blender
def test_rendered_crouch_frame_through_blazepose(graph: augmg.MotionGraph, tmp_path: Path) -> None:
    """The same demonstration from a real video frame: the crouch part of the jump clip
    rendered with tools/render's mannequin (Workbench, 320x240, seen from 30 degrees left of
    its front), BlazePose on the frame, the viewpoint estimated from that pose."""
    pytest.importorskip("bpy")
    from augmg.images import read_png

    from tools.render.render import render_reference

    out = tmp_path / "render"
    render_reference(
        [(DM / "humanoid3d_jump.bvh", "crouch", (0, 40))],
        out,
        views=[30],
        size=(320, 240),
        fps=30.0,
        video_format="png",
        camera="fit",
        check_frames=0,
    )
    frame = read_png(out / "az30" / f"{CROUCH:04d}.png")
    kp = augmg.estimate_pose(frame[..., :3])
    view = augmg.estimate_viewpoint(kp)
    names, pos = body_positions(graph.clip(JUMP_CLIP))
    target = pos[CROUCH]
    height = float(pos[0, :, 1].max() - pos[0, :, 1].min())
    candidates = graph.augment_candidates(
        kp, "walk", "jump", viewpoint=view, candidates=10, max_offset_s=0.5
    )
    assert candidates, "no augmented candidate from the rendered frame"
    aug_motion, _ = graph.candidate_clip(candidates[0], lead=0)
    aug_err, _ = _closest(aug_motion, target)
    plain = graph.cheapest_transition("walk", "jump")
    plain_motion, _ = graph.transition_clip(plain, lead=0)
    plain_err, _ = _closest(plain_motion, target)
    print(
        f"\nrendered frame: viewpoint {view}, best {candidates[0]!r}; min pose error to the "
        f"crouch: augmented {aug_err:.4f} m, plain {plain_err:.4f} m (threshold "
        f"{0.05 * height:.3f} m)"
    )
    write_png(tmp_path / "rendered_keypoints.png", draw_keypoints(frame[..., :3].copy(), kp))
    assert aug_err <= 0.05 * height
    assert plain_err > 0.05 * height


@pytest.mark.blender
@pytest.mark.parametrize("shape,azimuth", [("slim", 30.0)])
def test_rendered_crouch_of_another_body(
    graph: augmg.MotionGraph, tmp_path: Path, shape: str, azimuth: float
) -> None:
    """The demonstration from a picture of a body and look the graph's clips were never
    rendered with: the crouch performed by a drawn ``shape`` body (tools/render looks:
    proportions, clothes, head) on a drawn stage, 480x360, seen from ``azimuth``; BlazePose
    in the performer's box (the picture against the empty stage, as a tracker's background
    gives it), matched with no camera and no viewpoint (the camera search) and the poses of
    the frames either side as context."""
    pytest.importorskip("bpy")
    from augmg.images import read_png
    from augmg.pose import motion_box

    from tools.render.looks import Look, Stage
    from tools.render.render import render_reference

    seed = next(s for s in range(1000) if Look.sample(s).shape == shape)
    look = Look.sample(seed)
    out = tmp_path / "render"
    made = render_reference(
        [(DM / "humanoid3d_jump.bvh", "crouch", (0, 40))],
        out,
        views=[azimuth],
        size=(480, 360),
        fps=30.0,
        video_format="png",
        camera="fit",
        check_frames=0,
        look=look,
        stage=Stage(
            floor="checker",
            floor_colours=((0.55, 0.55, 0.5), (0.35, 0.35, 0.33)),
            floor_tile_m=0.6,
            background="gradient",
            world=(0.6, 0.65, 0.7),
            wall_colours=((0.45, 0.45, 0.5), (0.8, 0.82, 0.85)),
        ),
        plate_frame=CROUCH,
    )
    view = made["views"][0]["viewpoint"]

    def gray(rgb: np.ndarray) -> np.ndarray:
        return (rgb[..., :3] @ np.array([0.299, 0.587, 0.114])).astype(np.uint8)

    plate = gray(read_png(out / f"{view}_plate.png"))

    def pose(f: int) -> Keypoints:
        rgb = np.ascontiguousarray(read_png(out / view / f"{f:04d}.png")[..., :3])
        return augmg.estimate_pose(rgb, motion_box(plate, gray(rgb), plate, threshold=25))

    kp = pose(CROUCH)
    context = [((f - CROUCH) / 30.0, pose(f)) for f in range(CROUCH - 3, CROUCH + 4) if f != CROUCH]
    names, pos = body_positions(graph.clip(JUMP_CLIP))
    target = pos[CROUCH]
    height = float(pos[0, :, 1].max() - pos[0, :, 1].min())
    candidates = graph.augment_candidates(
        kp, "walk", "jump", candidates=10, max_offset_s=0.5, context=context
    )
    assert candidates, "no augmented candidate from the rendered frame"
    aug_motion, _ = graph.candidate_clip(candidates[0], lead=0)
    aug_err, _ = _closest(aug_motion, target)
    plain = graph.cheapest_transition("walk", "jump")
    plain_err, _ = _closest(graph.transition_clip(plain, lead=0)[0], target)
    frame = read_png(out / view / f"{CROUCH:04d}.png")[..., :3].copy()
    write_png(tmp_path / "rendered_keypoints.png", draw_keypoints(frame, kp))
    print(
        f"\n{shape} body (look seed {seed}): best {candidates[0]!r}; min pose error to the "
        f"crouch: augmented {aug_err:.4f} m, plain {plain_err:.4f} m (threshold "
        f"{0.05 * height:.3f} m)"
    )
    assert aug_err <= 0.05 * height
    assert plain_err > 0.05 * height
