"""Motion graphs over large libraries: the nearest-window build against all pairs.

Run: .venv/bin/python bench/graph_scale.py [--sizes 20000,100000] [--group cmu_iclone]
[--threshold 4%h] [--per-window 4]

Data: a scale library (``tools.scale_library``: time-warped, mirrored, turned, noisy variants)
made from the shared clips of one skeleton (``--group``: a folder of ``AUGMG_DATA/mocap``;
its most common skeleton). ``cmu_cgspeed`` (31 joints) is the development set the search's
settings were chosen on; ``cmu_iclone`` (100 joints, another performer and skeleton) is
held out. Each size runs in its own process, so its peak memory is its own.

At the smallest size both builds run with the same threshold: recall is the share of the
all-pairs build's transitions (before pruning) the nearest build finds, without and with the
per-window bound, and the walks' quality figures of both graphs are compared (a 60 s walk
over the library's labels: its cost, and the mean distance, foot skate and root velocity jump
of the graph's transitions). Larger sizes run the nearest build with the bound only. The
last line is ``scale: frames=<N> seconds=<s> peak_mb=<m> recall=<r>`` for the largest size
(recall from the smallest).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
import warnings
from collections import Counter
from pathlib import Path

import augmg
import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
DATA = Path(os.environ.get("AUGMG_DATA", REPO / ".." / "shared" / "data"))

from tools.scale_library import scale_library  # noqa: E402


def sources(group: str) -> list[augmg.Motion]:
    """The shared clips of `group` on its most common skeleton, at 30 fps."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        clips = [
            augmg.load_bvh(p).resample(30.0)
            for p in sorted((DATA / "mocap" / group).rglob("*.bvh"))
        ]
    if not clips:
        raise SystemExit(f"no BVH clips under {DATA / 'mocap' / group}")
    joints = Counter(len(c.joint_names) for c in clips).most_common(1)[0][0]
    return [c for c in clips if len(c.joint_names) == joints]


def library(group: str, frames: int) -> tuple[list[augmg.Motion], list[list[str]]]:
    """The scale library and its labels: each clip labelled by the source it varies."""
    clips = scale_library(sources(group), frames, seed=0)
    return clips, [[c.name.split("~")[0]] * c.frame_count for c in clips]


def peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def quality(graph: augmg.MotionGraph, labels: list[str]) -> dict[str, float]:
    """A seeded 60 s walk's cost and the graph's mean transition quality."""
    rng = np.random.default_rng(0)
    order = [labels[int(i)] for i in rng.integers(len(labels), size=6)]
    walk = graph.walk_detailed(order, [10.0] * len(order), seed=0)
    rows = graph.transition_quality()
    out = {"walk_cost": float(walk.cost)}
    for key in ("distance", "foot_skate", "root_velocity_jump"):
        out[key] = float(np.mean([r[key] for r in rows])) if rows else float("nan")
    return out


def compare(group: str, frames: int, threshold: str, per_window: int) -> dict[str, object]:
    clips, labels = library(group, frames)
    out: dict[str, object] = {
        "frames": sum(c.frame_count for c in clips),
        "joints": len(clips[0].joint_names),
    }
    for bound in (None, per_window):
        found = {}
        for mode in ("all", "nearest"):
            t0 = time.perf_counter()
            rows, _ = augmg.select_transitions(
                clips, labels, threshold=threshold, candidates=mode, per_window=bound
            )
            found[mode] = ({r[:4] for r in rows}, time.perf_counter() - t0)
        exact, near = found["all"][0], found["nearest"][0]
        out[f"bound={bound}"] = {
            "exact": len(exact),
            "nearest": len(near),
            "recall": len(exact & near) / max(1, len(exact)),
            "seconds_all": found["all"][1],
            "seconds_nearest": found["nearest"][1],
        }
    names = sorted({lab[0] for lab in labels})
    for mode in ("all", "nearest"):
        g = augmg.MotionGraph.build(
            clips, labels, threshold=threshold, candidates=mode, per_window=per_window
        )
        out[f"quality_{mode}"] = quality(g, [n for n in names if n in g.labels])
    out["peak_mb"] = peak_mb()
    return out


def scale(group: str, frames: int, threshold: str, per_window: int) -> dict[str, object]:
    clips, labels = library(group, frames)
    before = peak_mb()
    t0 = time.perf_counter()
    g = augmg.MotionGraph.build(
        clips, labels, threshold=threshold, candidates="nearest", per_window=per_window
    )
    seconds = time.perf_counter() - t0
    s = g.summary()
    return {
        "frames": s["frames"],
        "joints": len(clips[0].joint_names),
        "seconds": seconds,
        "peak_mb": peak_mb(),
        "library_mb": before,
        "transitions_selected": s["transitions_selected"],
        "transitions": s["transitions"],
    }


def child(args: argparse.Namespace) -> None:
    run = compare if args.child == "compare" else scale
    print(json.dumps(run(args.group, args.frames, args.threshold, args.per_window)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="20000,100000", help="library sizes, frames")
    parser.add_argument("--group", default="cmu_iclone", help="folder of AUGMG_DATA/mocap")
    parser.add_argument("--threshold", default="4%h")
    parser.add_argument("--per-window", type=int, default=4)
    parser.add_argument("--child", choices=["compare", "scale"], help=argparse.SUPPRESS)
    parser.add_argument("--frames", type=int, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child(args)
        return
    sizes = sorted(int(s) for s in args.sizes.split(","))
    print(
        f"group {args.group}, threshold {args.threshold}, per-window bound {args.per_window}, "
        f"{os.cpu_count()} cores"
    )

    def run(kind: str, frames: int) -> dict:
        cmd = [sys.executable, __file__, "--child", kind, "--frames", str(frames)]
        cmd += ["--group", args.group, "--threshold", args.threshold]
        cmd += ["--per-window", str(args.per_window)]
        done = subprocess.run(cmd, check=True, capture_output=True, text=True)
        return json.loads(done.stdout.strip().splitlines()[-1])

    first = run("compare", sizes[0])
    print(f"{first['frames']} frames x {first['joints']} joints, both builds:")
    for bound in (None, args.per_window):
        r = first[f"bound={bound}"]
        print(
            f"  per-window bound {bound}: all pairs {r['exact']} transitions in "
            f"{r['seconds_all']:.1f} s, nearest {r['nearest']} in {r['seconds_nearest']:.1f} s, "
            f"recall {r['recall']:.4f}"
        )
    qa, qn = first["quality_all"], first["quality_nearest"]
    for key in qa:
        ratio = qn[key] / qa[key] if qa[key] else float("nan")
        print(f"  {key}: all pairs {qa[key]:.4g}, nearest {qn[key]:.4g} (x{ratio:.3f})")
    recall = first[f"bound={None}"]["recall"]
    last = None
    for frames in sizes:
        last = run("scale", frames)
        print(
            f"nearest build, {last['frames']} frames x {last['joints']} joints: "
            f"{last['seconds']:.1f} s, peak {last['peak_mb']:.0f} MB (library alone "
            f"{last['library_mb']:.0f} MB), {last['transitions_selected']} transitions, "
            f"{last['transitions']} after pruning"
        )
    assert last is not None
    print(
        f"scale: frames={last['frames']} seconds={last['seconds']:.1f} "
        f"peak_mb={last['peak_mb']:.0f} recall={recall:.4f}"
    )


if __name__ == "__main__":
    main()
