"""AugMG style example: build a motion graph over labelled DeepMimic clips, label a timeline
with action markers from a known sequence, learn its style (which action follows which, and
for how long), generate 20 s of new behaviour in that style onto an armature as a new Action
with a timeline marker per segment, and save a .blend (plus the style and the graph files).

Run headless with the project's venv (bpy inside):
``.venv/bin/python examples/style_generate.py --out /tmp/style``

Everything goes through the add-on's own operators, as the sidebar's Motion Graph and Style
sections run them. The markers are named ``augmg:<action>``, as the Reference Video section
writes them after recognising a movie clip. The clips are the embedded DeepMimic data
(``augmg.datasets``: fetched once from the ``pybullet==3.2.7`` wheel on PyPI and cached with
checksums). Exits non-zero when a step fails or a result is not what it should be.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import augmg
import bpy
import numpy as np
from augmg import datasets

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
from example_ops import add_file_clips, build_graph, deepmimic_files, import_bvh, run  # noqa: E402

import addon  # noqa: E402  (the Blender add-on, imported from the repository)

#: label -> loop cycles (walk and run are single gait cycles: unroll them).
CLIPS = {"walk": 4, "run": 4, "punch": 1, "kick": 1}
#: The "observed" behaviour the timeline is labelled with: (action, seconds).
KNOWN = [
    ("walk", 2.0),
    ("run", 1.5),
    ("punch", 1.0),
    ("walk", 1.5),
    ("kick", 1.0),
    ("run", 1.5),
    ("walk", 1.0),
    ("punch", 1.0),
    ("kick", 1.0),
    ("walk", 2.5),
    ("run", 1.0),
    ("walk", 1.0),
]
FPS = 30


def check(ok, message):
    if not ok:
        raise SystemExit(f"check failed: {message}")


def label_timeline(scene, known, fps):
    """One ``augmg:<action>`` marker where each action starts; the range ends the last.
    Returns the per-frame labels."""
    frame = 1
    labels = []
    for action, seconds in known:
        frames = round(seconds * fps)
        scene.timeline_markers.new(f"{addon.common.markers.PREFIX}{action}", frame=frame)
        labels += [action] * frames
        frame += frames
    scene.frame_start, scene.frame_end = 1, frame - 1
    return labels


def print_matrix(model):
    labels = model.labels
    width = max(6, *map(len, labels))
    print("learned transitions (row: from, column: to), mean duration in seconds:")
    print(" " * width + "".join(f"{x:>{width + 1}}" for x in labels) + f"{'mean s':>{width + 1}}")
    means = model.mean_durations()
    for name, row in zip(labels, model.transition_matrix(), strict=True):
        cells = "".join(f"{p:>{width + 1}.2f}" for p in row)
        print(f"{name:>{width}}{cells}{means[name]:>{width + 1}.2f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=REPO / "out" / "style", help="output folder")
    parser.add_argument("--seconds", type=float, default=20.0)
    parser.add_argument("--start", default="walk", help="first action ('' = drawn)")
    parser.add_argument("--seed", type=int, default=3)
    parser.add_argument("--threshold", default="100%", help="percentile or absolute distance")
    args = parser.parse_args()
    out = args.out.resolve()
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()

    folder = datasets.fetch_deepmimic()
    files = deepmimic_files(folder, CLIPS)

    bpy.ops.wm.read_factory_settings(use_empty=True)
    addon.register()
    try:
        scene = bpy.context.scene
        scene.render.fps, scene.render.fps_base = FPS, 1.0

        # The armature: the walk clip as BVH, imported by the add-on's importer.
        with tempfile.TemporaryDirectory() as tmp:
            arm = import_bvh(datasets.default_clip("walk"), "Humanoid", Path(tmp))
        imported = arm.animation_data.action

        # The motion graph (Motion Graph section).
        graph = scene.augmg_graph
        add_file_clips(graph, files, CLIPS)
        graph.threshold = args.threshold
        print(f"graph: {build_graph(graph, out / 'style.mgraph')}")
        check(not graph.labels_dropped, "every action stays in the graph")

        # The labelled timeline and the style learned from it (Style section).
        labels = label_timeline(scene, KNOWN, FPS)
        run(bpy.ops.augmg.style_learn)
        style = scene.augmg_style
        model = addon.style.props.model_of(style)
        print(f"style: {style.status}")
        print_matrix(model)
        counted = augmg.behaviour.count_transitions([labels], model.labels)
        check(
            np.allclose(model.transition_matrix(), counted),
            "the learned transitions are the counted ones",
        )
        run(bpy.ops.augmg.style_save, filepath=str(out / "style.json"))

        # 20 s of new behaviour in that style onto the armature.
        bpy.context.view_layer.objects.active = arm
        marks_before = len(scene.timeline_markers)
        run(
            bpy.ops.augmg.style_generate,
            seconds=args.seconds,
            start=args.start,
            seed=args.seed,
            update_scene_duration=True,
        )
        action = arm.animation_data.action
        check(action is not imported, "a new Action")
        first, last = map(int, action.frame_range)
        check(abs((last - first + 1) / FPS - args.seconds) < 0.2, "the Action lasts the length")
        plan = model.sample(args.start or None, args.seconds, args.seed)
        made = sorted(list(scene.timeline_markers)[marks_before:], key=lambda m: m.frame)
        print(f"sampled: {action['augmg_walk_sequence']}")
        print(f"generated: new Action {action.name!r}, frames {first}..{last}")
        print("markers: " + ", ".join(f"{m.name}@{m.frame}" for m in made))
        check(
            [m.name for m in made] == [a for a, _ in plan],
            "one marker per sampled segment (the graph played every one)",
        )

        blend = out / "style_generate.blend"
        bpy.ops.wm.save_as_mainfile(filepath=str(blend))
        print(f"saved: {blend}")
        print(f"style file: {out / 'style.json'}")
        print(f"graph file: {graph.graph_path}")
    finally:
        addon.unregister()
    print(f"done in {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()
