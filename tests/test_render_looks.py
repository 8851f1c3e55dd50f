"""Seeded visual variation of the reference renderer (tools/render/looks.py, stage.py): draws
are reproducible, body shapes change proportions, and real Workbench renders of a short take
differ by seed, keep the performer inside the recorded boxes and at the drawn size."""

from __future__ import annotations

import dataclasses
import json
import os
from pathlib import Path

import augmg
import numpy as np
import pytest

from tools import render
from tools.render.camera import place_varied_camera, project_points
from tools.render.looks import (
    CameraDraw,
    Look,
    draw_stage,
    draw_variation,
    shape_performance,
)

REPO = Path(__file__).resolve().parents[1]
DATA = Path(os.environ.get("AUGMG_DATA", REPO / ".." / "shared" / "data"))
WALK = DATA / "mocap" / "deepmimic" / "bvh" / "humanoid3d_walk.bvh"
CLIPS = [(WALK, "walk"), (WALK, "walk")]  # 52 frames at 20 fps
SIZE = (160, 120)


def test_draws_are_seeded() -> None:
    assert Look.sample(7).json() == Look.sample(7).json()
    assert Look.sample(7).json() != Look.sample(8).json()
    assert json.dumps(draw_variation(7, 2).json()) == json.dumps(draw_variation(7, 2).json())
    # The variation's look is the seed's look: a view JSON can be checked against it.
    assert draw_variation(7, 2).look == Look.sample(7)
    shapes = {Look.sample(s).shape for s in range(60)}
    assert len(shapes) >= 6
    heights = [Look.sample(s).height_m for s in range(60)]
    assert 1.5 <= min(heights) and max(heights) <= 1.95


def _pixel_lengths(perf: render.Performance, kind: str) -> float:
    """Summed on-screen length of the frame-0 segments of one kind, seen from the left."""
    draw = CameraDraw("still", 0.0, 0.0, 50.0, 0.5, 1.0, 0.0, 1.0, 0)
    path = place_varied_camera(perf.positions[:1], 90.0, SIZE, draw, height=perf.height)
    u, v, _ = project_points(perf.positions[:1], path, SIZE)
    return sum(
        float(np.hypot(u[0, s.b] - u[0, s.a], v[0, s.b] - v[0, s.a]))
        for s in perf.segments
        if s.kind == kind
    )


def test_body_shapes_change_proportions() -> None:
    perf = render.build_performance(CLIPS, fps=20.0)
    base = Look.sample(0)
    long_legs = dataclasses.replace(base, shape="long_legs", leg=1.15, torso=0.93, height_m=1.8)
    child = dataclasses.replace(base, shape="child", leg=0.86, torso=0.95, height_m=1.5)
    ratios = {}
    for look in (long_legs, child):
        shaped = shape_performance(perf, look)
        top = shaped.positions[0, :, 2].max() - shaped.positions[0, :, 2].min()
        before = perf.positions[0, :, 2].max() - perf.positions[0, :, 2].min()
        assert top / before == pytest.approx(look.height_m / perf.height, rel=1e-6)
        # Feet stay on the floor: the lowest point of every frame keeps its height, up to
        # the one overall scale.
        lowest = shaped.positions[..., 2].min(1) / perf.positions[..., 2].min(1)
        assert np.allclose(lowest, lowest[0])
        ratios[look.shape] = _pixel_lengths(shaped, "leg") / _pixel_lengths(shaped, "torso")
    assert ratios["long_legs"] > 1.2 * ratios["child"], ratios


def _load_rgb(paths: list[Path]) -> np.ndarray:
    from tools.render.transcode import read_frames

    return read_frames(paths).astype(np.int16)


@pytest.mark.blender
def test_varied_renders(tmp_path: Path) -> None:
    pytest.importorskip("bpy")
    perf = render.build_performance(CLIPS, fps=20.0)
    videos = {}
    for seed in (1, 2):
        var = draw_variation(seed, 1)
        out = tmp_path / f"seed{seed}"
        manifest = render.render_reference(
            perf, out, views=["left"], camera=var.cameras, look=var.look, stage=var.stage,
            effects=var.effects, check_frames=1,
        )  # fmt: skip
        info = json.loads((out / "left.json").read_text())
        assert info["look"] == Look.sample(seed).json() == manifest["look"]
        assert info["stage"] == var.stage.json() and info["effects"] == var.effects.json()
        assert info["camera"]["draw"] == var.cameras[0].json()
        boxes = np.array(info["boxes"])
        assert boxes.shape == (perf.frame_count, 4)
        assert np.all(boxes[:, :2] >= 0) and np.all(boxes[:, 2] <= SIZE[0])
        assert np.all(boxes[:, 3] <= SIZE[1]) and np.all(boxes[:, 2:] > boxes[:, :2])
        v = augmg.load_video(out / info["video"], size=None, fps=None)
        assert v.frames.shape == (perf.frame_count, SIZE[1], SIZE[0])
        videos[seed] = v.frames.astype(np.int16)
    assert np.abs(videos[1] - videos[2]).mean() > 5.0

    # A controlled take: plain floor and wall, no shadows, vivid clothes, a panning camera
    # at half the picture height, no effects: every coloured pixel is the performer, and it
    # lies in the frame's box.
    look = dataclasses.replace(
        Look.sample(3), top=(0.9, 0.1, 0.1), trousers=(0.1, 0.1, 0.8), skin=(0.9, 0.7, 0.5),
        shoes=(0.9, 0.9, 0.1), hair=(0.1, 0.6, 0.1), pattern=None, shape="slim",
    )  # fmt: skip
    stage = dataclasses.replace(
        draw_stage(np.random.default_rng(3)), floor="plain", floor_colours=((0.4,) * 3,) * 2,
        background="plain", world=(0.75, 0.75, 0.75), clutter=[], extra=None, shadows=False,
        exposure=0.0,
    )  # fmt: skip
    draw = CameraDraw("pan", 0.0, 8.0, 50.0, 0.5, 1.0, 0.0, 1.0, 0)
    out = tmp_path / "plain"
    render.render_reference(
        perf, out, views=["left"], camera=draw, look=look, stage=stage, video_format="png",
        check_frames=0,
    )  # fmt: skip
    info = json.loads((out / "left.json").read_text())
    assert info["boxes_clipped"] == 0
    frames = _load_rgb(sorted((out / "left").glob("*.png")))
    heights = []
    for f in range(0, perf.frame_count, 5):
        img = frames[f]
        # The stage is gray (floor, wall, sky and the blends at their edges); the clothes,
        # skin and hair are not.
        chroma = img.max(axis=-1) - img.min(axis=-1)
        ys, xs = np.nonzero(chroma > 40)
        x0, y0, x1, y1 = info["boxes"][f]
        assert xs.min() >= x0 - 1 and xs.max() <= x1 + 1, (f, xs.min(), xs.max(), x0, x1)
        assert ys.min() >= y0 - 1 and ys.max() <= y1 + 1, (f, ys.min(), ys.max(), y0, y1)
        # The box is not much larger than what is drawn.
        assert (ys.max() - ys.min() + 1) > 0.8 * (y1 - y0)
        heights.append((ys.max() - ys.min() + 1) / SIZE[1])
    assert np.median(heights) == pytest.approx(draw.height_fraction, rel=0.25), heights


@pytest.mark.parametrize("mode", ["still", "pan", "handheld"])
def test_a_long_performance_keeps_the_drawn_height(mode: str) -> None:
    """Issue 13: over a performance that travels ~10 m, the performer keeps about the drawn
    share of the picture height (the cameras used to stand so far back that performers were
    17-28 px tall whatever was drawn)."""
    from tools.render.camera import project_boxes

    names = ["walk", "run", "jump", "punch", "kick", "spinkick"]
    bvh = DATA / "mocap" / "deepmimic" / "bvh"
    order = np.random.default_rng(5).integers(0, len(names), 18)
    perf = render.build_performance([(bvh / f"humanoid3d_{names[i]}.bvh", names[i]) for i in order])
    assert np.ptp(perf.positions[:, 0, :2], axis=0).max() > 8.0, "the take must travel"
    radii = np.full(perf.positions.shape[1], 0.06)
    for fraction in (0.25, 0.5, 0.8):
        draw = CameraDraw(mode, 0.0, 10.0, 35.0, fraction, 1.5, 0.8, 0.5, 3)
        path = place_varied_camera(perf.positions, 60.0, SIZE, draw, height=perf.height)
        boxes = project_boxes(perf.positions, radii, path, SIZE)
        share = np.median(boxes[:, 3] - boxes[:, 1]) / SIZE[1]
        assert share == pytest.approx(fraction, rel=0.3), (mode, fraction, share)
