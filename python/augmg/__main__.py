"""``python -m augmg``: command-line entry points.

- ``python -m augmg recognize train --video V --labels L [...] --model OUT [--set KEY=VALUE]``
  ``[--method sift3d|pose] [--mocap CLIP --mocap-label ACTION_OR_JSON ...]`` (mocap: pose)
- ``python -m augmg recognize predict --model M VIDEO [--json OUT]``
- ``python -m augmg recognize evaluate --model M --video V --labels L [...] [--png DIR]``
- ``python -m augmg graph build CLIP [...] --label ACTION_OR_JSON [...] --out GRAPH``
  ``[--threshold T] [--window K] [--fps F] [--retarget] [--png PICTURE] [--scheduler ADDRESS]``
  ``[--candidates all|nearest] [--per-window M]``

Training, evaluation and graph builds draw a progress bar on stderr (``--quiet``: none);
Ctrl-C cancels them.
"""

from __future__ import annotations

import argparse
import ast
import json
import sys
from pathlib import Path
from typing import Any

from augmg._progress import with_progress


def _setting(text: str) -> tuple[str, Any]:
    key, sep, value = text.partition("=")
    if not sep or not key:
        raise argparse.ArgumentTypeError(f"{text!r}: use KEY=VALUE, e.g. points=10")
    try:
        parsed: Any = ast.literal_eval(value)
    except (ValueError, SyntaxError):
        parsed = value
    return key.strip(), parsed


def _pairs(
    p: argparse.ArgumentParser, args: argparse.Namespace, optional: bool = False
) -> tuple[list[str], list[str]]:
    videos, labels = args.video or [], args.labels or []
    if (not videos and not optional) or len(videos) != len(labels):
        p.error("give --video and --labels once per video, in the same order")
    return videos, labels


def _mocap(p: argparse.ArgumentParser, args: argparse.Namespace) -> tuple[list[Any], list[Any]]:
    """The --mocap clips (BVH, or DeepMimic JSON) and their --mocap-label entries (an action
    name, or a labels JSON file when it ends in .json)."""
    import augmg

    clips, names = args.mocap or [], args.mocap_label or []
    if len(clips) != len(names):
        p.error("give --mocap and --mocap-label once per clip, in the same order")
    motions = [
        augmg.load_bvh(c) if c.lower().endswith(".bvh") else augmg.load_deepmimic(c) for c in clips
    ]
    labels = [Path(n) if n.lower().endswith(".json") else n for n in names]
    return motions, labels


def _recognize(argv: list[str]) -> int:
    from augmg.recognition import ActionRecognizer

    p = argparse.ArgumentParser(prog="python -m augmg recognize")
    sub = p.add_subparsers(dest="command", required=True)
    t = sub.add_parser("train", help="train a recogniser on labelled videos")
    t.add_argument("--video", action="append", help="video file or image sequence")
    t.add_argument("--labels", action="append", help="labels JSON (per-frame or segments)")
    t.add_argument("--model", required=True, type=Path, help="model file to write")
    t.add_argument("--set", action="append", default=[], type=_setting, metavar="KEY=VALUE")
    t.add_argument("--method", choices=("sift3d", "pose"), default="sift3d")
    t.add_argument("--mocap", action="append", help="labelled mocap clip (pose method)")
    t.add_argument("--mocap-label", action="append", help="its action, or a labels JSON")
    r = sub.add_parser("predict", help="recognise the actions of a video")
    r.add_argument("--model", required=True, type=Path)
    r.add_argument("video")
    r.add_argument("--json", type=Path, help="write per-frame labels and segments here")
    e = sub.add_parser("evaluate", help="confusion matrices on labelled videos")
    e.add_argument("--model", required=True, type=Path)
    e.add_argument("--video", action="append")
    e.add_argument("--labels", action="append")
    e.add_argument("--png", type=Path, help="directory for confusion_raw/smoothed.png")
    e.add_argument("--json", type=Path, help="write the matrices and accuracies here")
    for q in (t, r, e):
        q.add_argument("--quiet", action="store_true", help="no progress bar")
    args = p.parse_args(argv)

    if args.command == "train":
        videos, labels = _pairs(p, args, optional=bool(args.mocap))
        if args.mocap:
            if args.method != "pose":
                p.error("--mocap trains the pose method: add --method pose")
            motions, names = _mocap(p, args)
            model = with_progress(
                "train",
                lambda pr: ActionRecognizer.train_mocap(
                    motions,
                    names,
                    videos=videos,
                    video_labels=labels,
                    progress=pr,
                    **dict(args.set),
                ),
                quiet=args.quiet,
            )
        else:
            model = with_progress(
                "train",
                lambda pr: ActionRecognizer.train(
                    videos, labels, method=args.method, progress=pr, **dict(args.set)
                ),
                quiet=args.quiet,
            )
        model.save(args.model)
        print(json.dumps(model.summary(), indent=1))
    elif args.command == "predict":
        model = ActionRecognizer.load(args.model)
        rec = model.predict(args.video)
        result = {"labels": rec.labels, "raw": rec.raw, "segments": rec.segments()}
        if args.json:
            args.json.write_text(json.dumps(result))
        for s in rec.segments():
            print(f"{s['start']:6d} {s['end']:6d} {s['label']}")
    else:
        videos, labels = _pairs(p, args)
        model = ActionRecognizer.load(args.model)
        ev = with_progress(
            "evaluate", lambda pr: model.evaluate(videos, labels, progress=pr), quiet=args.quiet
        )
        print("raw\n" + ev.table(smoothed=False) + "\n\nsmoothed\n" + ev.table(smoothed=True))
        if args.png:
            args.png.mkdir(parents=True, exist_ok=True)
            ev.save_png(args.png / "confusion_raw.png", smoothed=False)
            ev.save_png(args.png / "confusion_smoothed.png", smoothed=True)
        if args.json:
            args.json.write_text(json.dumps(ev.to_dict()))
    return 0


def _threshold(text: str) -> float | str:
    """'25%' (percentile), '4%h' (percentage of the height) or a distance."""
    return text if text.endswith(("%", "%h")) else float(text)


def _graph(argv: list[str]) -> int:
    import augmg

    p = argparse.ArgumentParser(prog="python -m augmg graph")
    sub = p.add_subparsers(dest="command", required=True)
    b = sub.add_parser("build", help="build a motion graph over labelled clips")
    b.add_argument("clips", nargs="+", help="BVH or DeepMimic JSON clips")
    b.add_argument("--label", action="append", required=True,
                   help="per clip, in order: its action, or a labels JSON")  # fmt: skip
    b.add_argument("--out", required=True, type=Path, help="graph file to write")
    b.add_argument(
        "--threshold",
        type=_threshold,
        help="distance, a percentile such as 25%%, or a percentage of the height such as 4%%h",
    )
    b.add_argument(
        "--candidates",
        choices=["all", "nearest"],
        default="all",
        help="all frame pairs, or only near the pairs a nearest-neighbour search proposes",
    )
    b.add_argument(
        "--per-window",
        type=int,
        help="keep at most this many transitions leaving each window of source frames",
    )
    b.add_argument("--window", type=int, default=10)
    b.add_argument("--fps", type=float, default=30.0)
    b.add_argument(
        "--retarget", action="store_true", help="retarget clips onto the first one's skeleton"
    )
    b.add_argument("--png", type=Path, help="also draw the graph here")
    b.add_argument("--scheduler", help="a Dask scheduler's address: its workers build the parts")
    b.add_argument("--quiet", action="store_true", help="no progress bar")
    args = p.parse_args(argv)
    if len(args.clips) != len(args.label):
        p.error(f"{len(args.clips)} clips but {len(args.label)} --label: give one per clip")
    motions = [
        augmg.load_bvh(c) if c.lower().endswith(".bvh") else augmg.load_deepmimic(c)
        for c in args.clips
    ]
    from augmg.recognition import read_labels

    labels = [
        read_labels(Path(n), m.frame_count) if n.lower().endswith(".json") else n
        for n, m in zip(args.label, motions, strict=True)
    ]
    client = None
    if args.scheduler:
        try:
            from distributed import Client
        except ImportError:
            p.error("--scheduler needs Dask's distributed package (pip install distributed)")
        client = Client(args.scheduler)
    try:
        graph = with_progress(
            "graph build",
            lambda pr: augmg.MotionGraph.build(
                motions,
                labels,
                args.window,
                args.threshold,
                args.fps,
                progress=pr,
                retarget_to="first" if args.retarget else None,
                executor=None if client is None else client.get_executor(),
                candidates=args.candidates,
                per_window=args.per_window,
            ),
            quiet=args.quiet,
        )
    finally:
        if client is not None:
            client.close()
    if graph.summary()["nodes"] == 0:
        raise ValueError(
            f"no clip of {len(motions)} connects to any (window {args.window} frames, threshold "
            f"{args.threshold or 'default'}): the graph would be empty; {args.out} is not written"
        )
    graph.save(args.out)
    if args.png:
        graph.save_png(args.png)
    print(json.dumps(graph.summary(), indent=1))
    return 0


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    commands = {"recognize": _recognize, "graph": _graph}
    if not argv or argv[0] not in commands:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    try:
        return int(commands[argv[0]](argv[1:]) or 0)
    except (OSError, ValueError) as e:
        # Bad input (a missing, damaged or foreign file, a bad setting): one line, no traceback.
        print(f"python -m augmg {argv[0]}: error: {e}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    raise SystemExit(main())
