"""The end-to-end demo (issue 5): rendered video from a known chain -> recognised labels ->
behaviour model -> 30 s of new motion on an armature, with the README's 150-action reference
take. ``AUGMG_DEMO_REPORT`` names the ``report.json`` of a demo run that just finished
(scripts/test.sh points it at the main job's, so CI runs the demo once and these tests check
what it made); otherwise the demo runs here, in ``AUGMG_DEMO_OUT`` (the rendered takes found
there are reused) or a temporary folder."""

from __future__ import annotations

import json
import os
from pathlib import Path

import bpy
import numpy as np
import pytest

from tools import demo


@pytest.fixture(scope="module")
def report(tmp_path_factory: pytest.TempPathFactory) -> dict:
    finished = os.environ.get("AUGMG_DEMO_REPORT")
    if finished:
        return json.loads(Path(finished).read_text())
    given = os.environ.get("AUGMG_DEMO_OUT")
    out = Path(given) if given else tmp_path_factory.mktemp("demo")
    return demo.run(demo.parse_args(["--out", str(out)]))


def test_demo_report_and_outputs(report: dict) -> None:
    b = report["behaviour"]
    labels = b["labels"]
    assert labels == ["jump", "kick", "punch", "run", "spinkick", "walk"]
    for key in ("chain", "performance", "learned", "counted_from_recognised"):
        m = np.array(b[key])
        assert m.shape == (6, 6) and np.allclose(np.diag(m), 0)
    learned = np.array(b["learned"])
    assert np.allclose(learned.sum(axis=1), 1)
    # The performance holds exactly the sampled chain's transitions.
    assert b["transitions_in_performance"] == 149
    # Acceptance 4: learned from the recognised video, the behaviour is within TV 0.1 per
    # row of the transitions the performance really contains, and far closer than counting
    # the recognised segments.
    learned_tv = np.array(b["tv_learned_vs_performance"])
    counted_tv = np.array(b["tv_counted_vs_performance"])
    print(f"\nTV per row, learned vs performance: {np.round(learned_tv, 3)}")
    print(f"TV per row, counting: {np.round(counted_tv, 3)}")
    print(f"TV per row, frame confusion: {np.round(b['tv_frame_confusion_vs_performance'], 3)}")
    assert learned_tv.max() <= 0.1
    assert np.all(learned_tv < counted_tv)
    # A long generated sequence reproduces the learned matrix (acceptance 4, second half).
    assert max(b["tv_long_sample_vs_learned"]) <= 0.1
    assert report["heldout"]["smoothed_accuracy"] >= 0.6
    blend = Path(report["blend"]["blend"])
    assert blend.is_file() and len(report["blend"]["check_frames"]) == 4
    assert all(Path(p).is_file() for p in report["blend"]["check_frames"])
    saved = json.loads((blend.parent / "report.json").read_text())
    assert saved["behaviour"]["learned"] == b["learned"]


def test_demo_blend_holds_the_generated_action(report: dict) -> None:
    g = report["generated"]
    bpy.ops.wm.open_mainfile(filepath=report["blend"]["blend"])
    try:
        action = bpy.data.actions[report["blend"]["action"]]
        arm = bpy.data.objects[report["blend"]["armature"]]
        assert arm.animation_data.action == action
        names = [m.name for m in sorted(bpy.context.scene.timeline_markers, key=lambda m: m.frame)]
        assert names == [a for a, _, _ in g["walk_segments"]]
        assert len(names) == report["blend"]["markers"]
        start, end = action.frame_range
        assert end - start + 1 >= g["frames"] - 1
    finally:
        bpy.ops.wm.read_factory_settings(use_empty=True)


def _warm(img: np.ndarray) -> np.ndarray:
    """Pixels of the figure: warm colours (the floor is grey, the sky blue)."""
    rgb = img.astype(int)
    return (rgb[..., 0] - rgb[..., 2] > 35) & (rgb[..., 0] > 60)


def _occupies(img: np.ndarray, what: str) -> None:
    """The figure is in the picture: at least 1% of its pixels, spanning a third of its
    height."""
    mask = _warm(img)
    rows = np.flatnonzero(mask.any(axis=1))
    assert mask.mean() > 0.01 and rows.size, (what, mask.mean())
    assert rows[-1] - rows[0] > img.shape[0] / 3, (what, rows[0], rows[-1])


def test_demo_pictures(report: dict) -> None:
    """Acceptance (issue 16): the contact sheet, the MP4 preview, the graph picture and the
    matrix heat maps exist at their sizes and frame counts, and the figure fills its frames."""
    from augmg.images import read_png

    p = report["pictures"]
    g = report["generated"]
    # Check frames: 320x240, captioned, the figure in each.
    for path in report["blend"]["check_frames"]:
        img = read_png(path)
        assert img.shape == (240, 320, 3)
        _occupies(img, path)
    # Contact sheet: 12 tiles of 240x180 in 4 columns over the timeline.
    sheet = p["contact_sheet"]
    img = read_png(sheet["path"])
    assert img.shape == (8 + 14 + 8 + 3 * (180 + 15 + 8) + 14 + 18 + 8 + 7 + 8, 4 * 240 + 5 * 8, 3)
    frames = sheet["frames"]
    assert len(frames) == 12 and frames == sorted(frames) and frames[-1] < g["frames"]
    for k in range(12):
        r, c = divmod(k, 4)
        x, y = 8 + c * 248, 30 + r * 203
        _occupies(img[y : y + 180, x : x + 240], f"tile {k}")
    # The timeline carries every action of the walk, in the palette's colours.
    from augmg.pictures import label_colors

    strip = img[img.shape[0] - 41 : img.shape[0] - 23]
    for label, colour in label_colors([s[0] for s in g["walk_segments"]]).items():
        assert (strip == colour).all(axis=-1).any(), label
    # The MP4 preview: every second frame of the walk at half its rate, 320x240.
    import augmg

    preview = p["preview"]
    video = augmg.load_video(preview["path"], size=None, fps=None, gray=False)
    assert video.frame_count == preview["frames"] == len(range(0, g["frames"], 2))
    assert (video.width, video.height) == (320, 240)
    assert video.source.fps == pytest.approx(g["fps"] / 2, rel=1e-3)
    for k in (0, video.frame_count // 2, video.frame_count - 1):
        _occupies(video.frames[k], f"preview frame {k}")
    # The graph: a row per clip, the walk's jumps in red.
    graph = read_png(p["graph"])
    clips = report["generated"]["graph"]["clips"]
    assert graph.shape == (8 + 14 + 8 + 24 + 36 * clips + 8 + 7 + 8, 1000, 3)
    assert (graph == (200, 30, 30)).all(axis=-1).sum() > 200
    assert (graph == (200, 200, 200)).all(axis=-1).sum() > 200
    # The heat maps: three 6x6 panels, each with dark cells.
    heat = read_png(p["transitions"])
    assert heat.shape[1] > 3 * 6 * 40
    assert (heat.astype(int).sum(axis=-1) < 200).mean() > 0.01
