"""``python -m augmg graph build``: a graph file from labelled clips, with a progress bar on
stderr that ``--quiet`` silences, and bad input as one error line."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import augmg
from augmg.images import read_png


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "augmg", *args], capture_output=True, text=True, timeout=600
    )


def test_graph_build_writes_the_graph_with_progress(data_dir: Path, tmp_path: Path) -> None:
    bvh = data_dir / "mocap" / "deepmimic" / "bvh"
    clips = [str(bvh / f"humanoid3d_{a}.bvh") for a in ("walk", "run", "jump")]
    out, png = tmp_path / "g.augmg", tmp_path / "g.png"
    labels = ["--label", "walk", "--label", "run", "--label", "jump"]
    done = run("graph", "build", *clips, *labels, "--out", str(out), "--png", str(png))
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout)
    assert summary["clips"] == 3
    bars = [line for line in done.stderr.splitlines() if line.startswith("graph build [")]
    assert bars and bars[-1].split("]")[1].strip().startswith("100.0%"), done.stderr
    fractions = [float(b.split("]")[1].split("%")[0]) for b in bars]
    assert fractions == sorted(fractions)
    graph = augmg.MotionGraph.load(out)
    ref = augmg.MotionGraph.build([augmg.load_bvh(c) for c in clips], ["walk", "run", "jump"])
    assert graph.summary() == ref.summary() == summary
    assert graph.transitions() == ref.transitions()
    assert read_png(png).shape[1] == 1000
    quiet = run("graph", "build", *clips, *labels, "--out", str(tmp_path / "q.augmg"), "--quiet")
    assert quiet.returncode == 0 and quiet.stderr == "" and json.loads(quiet.stdout) == summary


def test_graph_build_bad_input_is_one_error_line(data_dir: Path, tmp_path: Path) -> None:
    bvh = data_dir / "mocap" / "deepmimic" / "bvh" / "humanoid3d_walk.bvh"
    bad = tmp_path / "bad.bvh"
    bad.write_text("HIERARCHY\nROOT x {\n")
    for args, words in [
        ((str(bvh), "--label", "walk", "--label", "run"), "1 clips but 2 --label"),
        ((str(bad), "--label", "walk"), str(bad)),
        ((str(bvh), "--label", "walk", "--window", "100000000000"), "would be empty"),
    ]:
        done = run("graph", "build", *args, "--out", str(tmp_path / "g.augmg"))
        assert done.returncode != 0 and words in done.stderr, done.stderr
        assert "Traceback" not in done.stderr
    assert not (tmp_path / "g.augmg").exists()


def test_graph_build_with_the_nearest_window_search(data_dir: Path, tmp_path: Path) -> None:
    cmu = data_dir / "mocap" / "cmu_cgspeed"
    clips = [str(cmu / "01_01.bvh"), str(cmu / "01_03.bvh")]
    labels = ["--label", "walk", "--label", "wander"]
    out = tmp_path / "g.augmg"
    args = ("--threshold", "5%h", "--candidates", "nearest", "--per-window", "3", "--quiet")
    done = run("graph", "build", *clips, *labels, "--out", str(out), *args)
    assert done.returncode == 0, done.stderr
    motions = [augmg.load_bvh(c) for c in clips]
    ref = augmg.MotionGraph.build(
        motions, ["walk", "wander"], threshold="5%h", candidates="nearest", per_window=3
    )
    assert augmg.MotionGraph.load(out).transitions() == ref.transitions()
    assert json.loads(done.stdout)["threshold_height"] == 0.05
    refused = run("graph", "build", *clips, *labels, "--out", str(tmp_path / "p.augmg"),
                  "--threshold", "25%", "--candidates", "nearest")  # fmt: skip
    assert refused.returncode != 0 and "percentile" in refused.stderr
    assert "Traceback" not in refused.stderr
