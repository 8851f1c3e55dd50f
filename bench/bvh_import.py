"""Time AugMG's BVH import operator against Blender's own ``bpy.ops.import_anim.bvh``.

Run from the repository root: ``.venv/bin/python bench/bvh_import.py [--repeats N]`` (default 5).
Both operators run with their defaults (same axes and scale) on a fresh factory-settings scene
each time, timing only the operator call; runs alternate between the two and the best of N
counts. Files: the largest shared
CMU clip (cmu_cgspeed/01_03.bvh, 4511 frames x 31 joints) and the largest 100-joint iClone clip
(cmu_iclone/002_10.bvh, 1323 frames). The last line is ``speedup: <x>``, x = the smaller of the
two ratios (Blender's time / AugMG's time).
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
DATA = Path(os.environ.get("AUGMG_DATA", REPO / ".." / "shared" / "data"))
FILES = ["cmu_cgspeed/01_03.bvh", "cmu_iclone/002_10.bvh"]
sys.path.insert(0, str(REPO))  # the development tools
from tools.quiet import quiet  # noqa: E402


def load_addon():
    spec = importlib.util.spec_from_file_location(
        "augmg_addon",
        REPO / "addon" / "__init__.py",
        submodule_search_locations=[str(REPO / "addon")],
    )
    module = importlib.util.module_from_spec(spec)
    sys.modules["augmg_addon"] = module
    spec.loader.exec_module(module)
    return module


def run_once(bpy, op, path):
    """Seconds one operator call takes on a fresh factory-settings scene."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    with quiet((1,)):
        t0 = time.perf_counter()
        result = op(filepath=str(path))
        elapsed = time.perf_counter() - t0
    if result != {"FINISHED"}:
        raise RuntimeError(f"{op} failed on {path}: {result}")
    return elapsed


def best_times(bpy, ops, path, repeats):
    """Best time of each operator; runs alternate so both see the same machine load."""
    best = [float("inf")] * len(ops)
    for _ in range(repeats):
        for i, op in enumerate(ops):
            best[i] = min(best[i], run_once(bpy, op, path))
    return best


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="runs per importer and file")
    args = parser.parse_args()

    import augmg
    import bpy

    addon = load_addon()
    bpy.ops.wm.read_factory_settings(use_empty=True)
    addon.register()
    try:
        rows = []
        for name in FILES:
            path = DATA / "mocap" / name
            motion = augmg.load_bvh(path)
            t_blender, t_augmg = best_times(
                bpy, [bpy.ops.import_anim.bvh, bpy.ops.augmg.import_mocap], path, args.repeats
            )
            rows.append((name, motion.frame_count, len(motion.joint_names), t_blender, t_augmg))
    finally:
        addon.unregister()

    print(f"bpy {bpy.app.version_string}, augmg {augmg.__version__}, best of {args.repeats}")
    header = (
        f"{'file':24s} {'frames':>6s} {'joints':>6s} {'blender s':>10s} {'augmg s':>9s} {'x':>6s}"
    )
    print(header)
    print("-" * len(header))
    for name, frames, joints, tb, ta in rows:
        print(f"{name:24s} {frames:6d} {joints:6d} {tb:10.3f} {ta:9.3f} {tb / ta:6.1f}")
    print(f"speedup: {min(tb / ta for *_, tb, ta in rows):.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
