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
