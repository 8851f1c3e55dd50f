"""``python -m tools.demo``: the whole AugMG pipeline on the embedded default data.

Run from the repository root (``scripts/demo.sh`` does).

1. Render labelled reference performances of six DeepMimic actions with the mannequin
   renderer (``tools.render``): a training take and a held-out take (4 views each, other action
   orders and camera jitter) and the *reference performance*: actions drawn from a known
   Markov chain, filmed by one camera while the actions turn the performer every way. Every
   take shows all of an action's performances (the walk has two styles), as footage of one
   performer would.
2. Train the action recogniser on the training take; on the held-out take measure its frame
   confusion and its segment readings (how often a whole segment is read as another action,
   and how the frames of a segment read as r are labelled).
3. Recognise the reference performance, learn the behaviour (explicit-duration HMM through
   the segment readings, no action shorter than ``--min-seconds``) from the recognised
   labels, and compare its transition matrix with the chain, with the transitions the
   performance really contains, with counting and with the frame-confusion model.
4. Sample 30 s of new behaviour, realise it with a motion graph over the same clips, and
   write it onto an armature as a new Action with one timeline marker per action; save a
   .blend and captioned Workbench check frames; draw the pictures (``pictures/``: the graph
   with the walk's path, the learned transitions beside the performed ones and the
   recognition confusion, a contact sheet over the action timeline, an MP4 preview through
   Blender's FFmpeg); print and save the report (``report.json``).

The rendering and .blend steps run in Blender's Python (the ``bpy`` module); the .blend step
imports the motion through the add-on of the same checkout (``addon/``). Everything else is the
``augmg`` package.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import augmg
import numpy as np
from augmg.behaviour import BehaviourModel, count_transitions, readings_from
from augmg.pictures import matrices_png
from augmg.recognition import Evaluation

from tools import demo_scene
from tools.render import dataset

REPO = Path(__file__).resolve().parents[1]

#: The known chain the reference performance is drawn from (zero diagonal, rows sum to 1).
DEFAULT_CHAIN: dict[str, dict[str, float]] = {
    "walk": {"run": 0.5, "jump": 0.2, "punch": 0.2, "kick": 0.1},
    "run": {"walk": 0.4, "jump": 0.4, "spinkick": 0.2},
    "jump": {"walk": 0.5, "run": 0.3, "kick": 0.2},
    "punch": {"kick": 0.5, "walk": 0.3, "spinkick": 0.2},
    "kick": {"punch": 0.5, "walk": 0.3, "run": 0.2},
    "spinkick": {"walk": 0.6, "punch": 0.4},
}


def chain_matrix(chain: Mapping[str, Mapping[str, float]], labels: Sequence[str]) -> np.ndarray:
    """The chain as an (A, A) matrix in ``labels`` order, rows normalised."""
    m = np.array([[float(chain.get(a, {}).get(b, 0.0)) for b in labels] for a in labels])
    rows = m.sum(axis=1, keepdims=True)
    return np.divide(m, rows, out=np.zeros_like(m), where=rows > 0)


def tv_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Total variation distance between matching rows."""
    return 0.5 * np.abs(np.asarray(a) - np.asarray(b)).sum(axis=1)


def _matrix_text(m: np.ndarray, labels: Sequence[str]) -> str:
    w = max(9, *(len(x) + 1 for x in labels))
    lines = [" " * w + "".join(f"{x:>{w}}" for x in labels)]
    lines += [
        f"{a:<{w}}" + "".join(f"{v:>{w}.2f}" for v in row) for a, row in zip(labels, m, strict=True)
    ]
    return "\n".join(lines)


def _step(report: dict[str, Any], name: str, t0: float) -> None:
    report.setdefault("seconds", {})[name] = round(time.perf_counter() - t0, 1)
    print(f"[{time.strftime('%H:%M:%S')}] {name}: {report['seconds'][name]} s", flush=True)


def demo_takes(args: argparse.Namespace) -> dict[str, dict[str, Any]]:
    """The demo's takes by name: render options of ``dataset.render_performance``."""
    views = ("front", "left", "right", "back")
    return {
        "train": dict(count=48, seed=1, variant=None, views=views),
        "heldout": dict(count=12, seed=2, variant=None, views=views),
        "reference": dict(
            count=args.actions,
            seed=args.seed + 3,
            variant=None,
            views=("front",),
            chain=DEFAULT_CHAIN,
        ),
    }


def render_takes(out: Path, jobs: Sequence[tuple[str, dict[str, Any]]]) -> dict[str, Any]:
    """Renders each ``(name, options)`` take into ``out/video/<name>`` (its videos, labels and
    ``manifest.json``); returns the manifests by name."""
    library = dataset.load_library()
    made = {}
    for name, options in jobs:
        folder = out / "video" / name
        opts = dict(options)
        count = int(opts.pop("count"))
        made[name] = dataset.render_performance(
            folder, library, count, check_frames=1, quiet=True, **opts
        )
        (folder / "manifest.json").write_text(json.dumps(made[name]))
    return made


def run(args: argparse.Namespace) -> dict[str, Any]:
    """Runs the demo; returns the report (also written to ``out/report.json``)."""
    out: Path = args.out.resolve()
    out.mkdir(parents=True, exist_ok=True)
    report: dict[str, Any] = {"seed": args.seed}
    start = time.perf_counter()

    t = time.perf_counter()
    library = dataset.load_library()
    takes = demo_takes(args)
    manifests = {}
    todo = []
    for name, options in takes.items():
        manifest_path = out / "video" / name / "manifest.json"
        if manifest_path.is_file() and not args.rerender:
            manifests[name] = json.loads(manifest_path.read_text())
        else:
            todo.append((name, options))
    # Two Blender processes: the training take in a second one (``--render-take``), the
    # others here (about the same number of frames each). Each take is rendered from its own
    # seed, so the videos are the same as when rendered one after the other.
    second = None
    if len(todo) > 1 and "train" in dict(todo):
        todo.remove(("train", takes["train"]))
        command = [sys.executable, "-m", "tools.demo", "--render-take", "train"]
        command += ["--out", str(out), "--actions", str(args.actions), "--seed", str(args.seed)]
        second = subprocess.Popen(command, cwd=REPO)
    try:
        manifests.update(render_takes(out, todo))
    finally:
        if second is not None and second.wait() != 0:
            raise RuntimeError(f"rendering the training take failed (exit {second.returncode})")
    if second is not None:
        manifests["train"] = json.loads((out / "video" / "train" / "manifest.json").read_text())
    _step(report, "render reference videos", t)

    def pairs(name: str) -> tuple[list[Path], list[Path]]:
        folder = out / "video" / name
        names = takes[name]["views"]
        return [folder / f"{v}.mp4" for v in names], [folder / f"{v}.json" for v in names]

    t = time.perf_counter()
    model = augmg.ActionRecognizer.train(*pairs("train"))
    model.save(out / "recognizer.augmg")
    held_videos, held_labels = pairs("heldout")
    held_rec = [model.predict(v) for v in held_videos]
    held_truth = [json.loads(p.read_text())["labels"] for p in held_labels]
    heldout = Evaluation.of(model.labels, held_truth, held_rec)
    confusion = heldout.confusion(smoothed=True)
    readings = readings_from(held_truth, [r.labels for r in held_rec], model.labels)
    heldout.save_png(out / "confusion_heldout.png")
    report["recognizer"] = model.summary()
    report["heldout"] = heldout.to_dict()
    _step(report, "train recogniser + held-out confusion", t)

    t = time.perf_counter()
    (ref_video,), (ref_labels,) = pairs("reference")
    truth = json.loads(ref_labels.read_text())["labels"]
    rec = model.predict(ref_video)
    reference_eval = model.evaluate([ref_video], [ref_labels])
    report["reference"] = reference_eval.to_dict()
    _step(report, "recognise the reference performance", t)

    t = time.perf_counter()
    # The recognised labels run at the recogniser's working rate.
    behaviour = BehaviourModel.fit(
        [rec.labels], fps=model.fps, min_seconds=args.min_seconds, readings=readings
    )
    by_frames = BehaviourModel.fit(
        [rec.labels], confusion, fps=model.fps, min_seconds=args.min_seconds
    )
    behaviour.save(out / "behaviour.json")
    labels = behaviour.labels
    learned = behaviour.transition_matrix()
    actions = manifests["reference"]["actions"]
    empirical = count_transitions([actions], labels)
    true_chain = chain_matrix(DEFAULT_CHAIN, labels)
    counted = count_transitions([[s["label"] for s in rec.segments()]], labels)
    report["behaviour"] = {
        "labels": labels,
        "transitions_in_performance": len(actions) - 1,
        "chain": true_chain.tolist(),
        "performance": empirical.tolist(),
        "learned": learned.tolist(),
        "counted_from_recognised": counted.tolist(),
        "tv_learned_vs_performance": tv_rows(learned, empirical).tolist(),
        "tv_learned_vs_chain": tv_rows(learned, true_chain).tolist(),
        "tv_counted_vs_performance": tv_rows(counted, empirical).tolist(),
        "tv_frame_confusion_vs_performance": tv_rows(
            by_frames.transition_matrix(), empirical
        ).tolist(),
        "min_seconds": args.min_seconds,
        "frame_accuracy_decoded": float(
            np.mean([a == b for a, b in zip(behaviour.decode(rec.labels), truth, strict=True)])
        ),
    }
    _step(report, "learn the behaviour", t)

    t = time.perf_counter()
    first = rec.labels[0]
    segments = behaviour.sample(first, args.seconds, seed=args.seed)
    long_run = behaviour.sample(first, 20000.0, seed=args.seed + 1)
    report["behaviour"]["tv_long_sample_vs_learned"] = tv_rows(
        count_transitions([[a for a, _ in long_run]], labels), learned
    ).tolist()
    clips = [dataset.performance_clips([a], library)[0].source for a in library]
    clip_labels = [[a] * m.frame_count for a, m in zip(library, clips, strict=True)]
    graph = augmg.MotionGraph.build(clips, clip_labels, threshold="75%")
    durations_s = [f / behaviour.fps for _, f in segments]
    walk = graph.walk_detailed([a for a, _ in segments], durations_s, seed=0)
    bvh = out / "generated.bvh"
    walk.motion.to_bvh(bvh)
    report["generated"] = {
        "sampled": [[a, int(f)] for a, f in segments],
        "walk_segments": [[a, int(s), int(e)] for a, s, e in walk.segments],
        "frames": walk.motion.frame_count,
        "fps": walk.motion.fps,
        "graph": graph.summary(),
    }
    _step(report, "generate 30 s of new motion", t)

    t = time.perf_counter()
    pictures = out / "pictures"
    pictures.mkdir(exist_ok=True)
    graph.save_png(pictures / "graph.png", walk)
    accuracy = 100 * report["heldout"]["smoothed_accuracy"]
    matrices_png(
        pictures / "transitions.png",
        [
            ("learned transitions", learned, labels, "from the recognised video, row: from"),
            ("performed", empirical, labels, f"the take, {len(actions) - 1} transitions"),
            ("recognition", heldout.smoothed, heldout.labels, f"held-out: {accuracy:.1f}% right"),
        ],
    )
    report["pictures"] = {"graph": str(pictures / "graph.png")}
    report["pictures"]["transitions"] = str(pictures / "transitions.png")
    _step(report, "graph and matrix pictures", t)

    t = time.perf_counter()
    written = demo_scene.write_demo_scene(
        bvh,
        walk.segments,
        out / "demo.blend",
        out / "check",
        frames=args.check_frames,
        pictures=pictures,
    )
    report["pictures"]["contact_sheet"] = written.pop("contact_sheet")
    report["pictures"]["preview"] = written.pop("preview")
    report["blend"] = written
    _step(report, "write .blend, check frames, contact sheet and MP4 preview", t)

    report["seconds"]["total"] = round(time.perf_counter() - start, 1)
    (out / "report.json").write_text(json.dumps(report, indent=1))
    _print_report(report)
    return report


def _print_report(r: dict[str, Any]) -> None:
    b = r["behaviour"]
    labels = b["labels"]
    print("\n==== AugMG demo report ====")
    print(
        f"recogniser: {r['recognizer']['vocabulary_size']} words, "
        f"{r['recognizer']['feature_dim']} PCA dims; held-out accuracy raw "
        f"{100 * r['heldout']['raw_accuracy']:.1f}%, smoothed "
        f"{100 * r['heldout']['smoothed_accuracy']:.1f}%; reference performance smoothed "
        f"{100 * r['reference']['smoothed_accuracy']:.1f}%"
    )
    print(f"reference performance: {b['transitions_in_performance']} transitions")
    print("true chain:\n" + _matrix_text(np.array(b["chain"]), labels))
    print(
        "transitions the performance contains:\n" + _matrix_text(np.array(b["performance"]), labels)
    )
    print("learned from the recognised video:\n" + _matrix_text(np.array(b["learned"]), labels))
    fmt = lambda v: " ".join(f"{x:.3f}" for x in v)  # noqa: E731
    print(f"TV per row, learned vs performance: {fmt(b['tv_learned_vs_performance'])}")
    print(f"TV per row, learned vs chain:       {fmt(b['tv_learned_vs_chain'])}")
    print(
        f"TV per row, counting recognised segments vs performance: "
        f"{fmt(b['tv_counted_vs_performance'])}"
    )
    print(
        f"TV per row, frame-confusion model vs performance: "
        f"{fmt(b['tv_frame_confusion_vs_performance'])}"
    )
    print(f"TV per row, long generated sequence vs learned: {fmt(b['tv_long_sample_vs_learned'])}")
    g = r["generated"]
    print(f"generated: {len(g['sampled'])} actions, {g['frames']} frames at {g['fps']:g} fps")
    print(
        f"blend: {r['blend']['blend']} (Action {r['blend']['action']!r}, "
        f"{r['blend']['markers']} markers); check frames: {len(r['blend']['check_frames'])}"
    )
    print("seconds: " + ", ".join(f"{k} {v}" for k, v in r["seconds"].items()))


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """The demo's command-line options."""
    p = argparse.ArgumentParser(prog="python -m tools.demo", description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, default=Path("out") / "demo", help="output folder")
    p.add_argument("--actions", type=int, default=150, help="actions in the reference take")
    p.add_argument("--seconds", type=float, default=30.0, help="length of the new motion")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--min-seconds",
        type=float,
        default=1.5,
        help="shortest action the behaviour model allows (each demo action lasts >= 2 s)",
    )
    p.add_argument("--check-frames", type=int, default=4)
    p.add_argument("--rerender", action="store_true", help="render again even if cached")
    takes = ("train", "heldout", "reference")
    p.add_argument("--render-take", choices=takes, help=argparse.SUPPRESS)
    return p.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    """Runs the demo with command-line options ``argv`` (default ``sys.argv``); with
    ``--render-take NAME`` only renders that take (the demo's second rendering process)."""
    args = parse_args(argv)
    if args.render_take:
        name = args.render_take
        render_takes(args.out.resolve(), [(name, demo_takes(args)[name])])
        return 0
    run(args)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
