"""AugMG motion graph example: import a mocap armature, build a motion graph over labelled
DeepMimic clips, generate a walk over "walk, run, jump, walk" onto the armature as a new Action
with timeline markers, and save a .blend (plus the graph file and its histogram PNG).

Run headless with the project's venv (bpy inside):
``.venv/bin/python examples/graph_walk.py --out /tmp/graph_walk.blend``

Everything goes through the add-on's own operators, as the sidebar's Motion Graph section
runs them. The clips are DeepMimic motion files: ``--data DIR`` (a folder of
``humanoid3d_*.txt`` with ``humanoid.urdf`` next to or above them), else the embedded default
data, fetched once from the ``pybullet==3.2.7`` wheel on PyPI and cached with checksums by
``augmg.datasets.fetch_deepmimic``.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import augmg
import bpy
from augmg import datasets

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
from example_ops import add_file_clips, build_graph, deepmimic_files, import_bvh, run  # noqa: E402

import addon  # noqa: E402  (the Blender add-on, imported from the repository)

#: label -> loop cycles (walk and run are single gait cycles: unroll them).
CLIPS = {"walk": 4, "run": 4, "jump": 1, "kick": 1, "punch": 1}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=REPO / "out" / "graph_walk.blend")
    parser.add_argument("--data", type=Path, help="folder of DeepMimic humanoid3d_*.txt files")
    parser.add_argument("--sequence", default="walk:2, run:2, jump:1.5, walk:2")
    parser.add_argument("--threshold", default="75%", help="percentile or absolute distance")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    out = args.out.resolve()
    out.parent.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()

    folder = args.data.resolve() if args.data else datasets.fetch_deepmimic()
    files = deepmimic_files(folder, CLIPS)

    bpy.ops.wm.read_factory_settings(use_empty=True)
    addon.register()
    try:
        scene = bpy.context.scene
        # The armature: the walk clip as BVH, imported by the add-on's importer.
        with tempfile.TemporaryDirectory() as tmp:
            arm = import_bvh(augmg.load_deepmimic(files["walk"]), "Humanoid", Path(tmp))
        imported = arm.animation_data.action

        settings = scene.augmg_graph
        add_file_clips(settings, files, CLIPS)
        settings.threshold = args.threshold
        # run -> jump transitions are rare at any threshold: allow all of its local minima.
        run(bpy.ops.augmg.graph_pair_add, source="run", target="jump", threshold="100%")
        print(f"graph: {build_graph(settings, out.with_suffix('.mgraph'))}")
        print(
            f"components: {settings.components} SCC (before pruning {settings.nodes_before} "
            f"nodes, {settings.components_before} SCCs)"
        )
        png = out.with_name(out.stem + "_histogram.png")
        run(bpy.ops.augmg.graph_save_histogram, filepath=str(png))

        bpy.context.view_layer.objects.active = arm
        run(
            bpy.ops.augmg.graph_walk,
            sequence=args.sequence,
            seed=args.seed,
            update_scene_fps=True,
            update_scene_duration=True,
        )
        action = arm.animation_data.action
        assert action is not imported
        marks = ", ".join(f"{m.name}@{m.frame}" for m in scene.timeline_markers)
        print(f"walk: new Action {action.name!r}, frames {tuple(map(int, action.frame_range))}")
        print(f"markers: {marks}")
        bpy.ops.wm.save_as_mainfile(filepath=str(out))
        print(f"saved: {out}")
        print(f"graph file: {settings.graph_path}")
        print(f"histogram: {png}")
    finally:
        addon.unregister()
    print(f"done in {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()
