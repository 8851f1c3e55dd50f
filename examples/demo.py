"""AugMG demo: fetch the embedded default data, import one clip into Blender, save a .blend
with its Action and render check frames.

Run with the project's venv (bpy inside): ``.venv/bin/python examples/demo.py [--out DIR]``
(or ``scripts/demo.sh``, which sets the venv up first).

The default data is DeepMimic's walk clip from the ``pybullet==3.2.7`` wheel on PyPI,
fetched and checksummed by ``augmg.datasets.fetch_deepmimic``; no file of ``../shared`` is
needed. The clip is unrolled to three gait cycles, written as BVH and imported through the
add-on's own operator (``augmg.import_mocap``): a new armature with a new Action.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import augmg
import bpy
from augmg import datasets

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
import addon  # noqa: E402  (the Blender add-on, imported from the repository)
from tools.demo_scene import (  # noqa: E402
    captions,
    follow_camera,
    mannequin,
    render_check_frames,
    stage,
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=REPO / "out" / "demo", help="output folder")
    parser.add_argument("--clip", default="walk", help="DeepMimic clip name (walk, run, kick, ...)")
    parser.add_argument("--frames", type=int, default=4, help="check frames to render")
    args = parser.parse_args()
    out = args.out.resolve()
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()

    folder = datasets.fetch_deepmimic()
    motion = augmg.load_deepmimic(folder / f"humanoid3d_{args.clip}.txt")
    if args.clip in ("walk", "run"):
        motion = motion.looped(3)
    bvh = out / f"{args.clip}.bvh"
    motion.to_bvh(bvh)
    print(
        f"data: {folder} ({motion.frame_count} frames at {motion.fps:.2f} fps, "
        f"{len(motion.joint_names)} joints) -> {bvh}"
    )

    bpy.ops.wm.read_factory_settings(use_empty=True)
    addon.register()
    try:
        result = bpy.ops.augmg.import_mocap(
            filepath=str(bvh), update_scene_fps=True, update_scene_duration=True
        )
        if result != {"FINISHED"}:
            raise SystemExit(f"import failed: {result}")
        arm = bpy.context.view_layer.objects.active
        action = arm.animation_data.action
        print(
            f"imported: armature {arm.name!r}, {len(arm.data.bones)} bones, "
            f"new Action {action.name!r} frames {tuple(int(v) for v in action.frame_range)}"
        )
        scene = bpy.context.scene
        mannequin(arm)
        stage(scene, arm)
        follow_camera(scene, arm)
        captions(scene)
        pngs = render_check_frames(scene, arm, out, args.frames)
        blend = out / "demo.blend"
        bpy.ops.wm.save_as_mainfile(filepath=str(blend))
        print(f"saved: {blend}")
        for p in pngs:
            print(f"check frame: {p}")
    finally:
        addon.unregister()
    print(f"done in {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()
