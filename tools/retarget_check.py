"""Check frames of a retarget: a mocap clip played by its own skeleton (orange, left) and,
through the add-on's Retarget, by a character of ``blend_fixtures/`` (right), side by side.

Run: .venv/bin/python -m tools.retarget_check --out DIR [--fixture rigify_style.blend]
[--bvh FILE] [--frames 4]

The fixture is copied to ``DIR`` first (the repository's file is only read); the clip is
imported with Import Mocap, scaled to the character's height, and applied to the character
with Apply BVH's Retarget. Writes ``DIR/check_<frame>.png`` (Workbench, a still camera
seeing both) and prints their paths.
"""

from __future__ import annotations

import argparse
import os
import shutil
from pathlib import Path

import bpy
from mathutils import Vector

from blend_fixtures.make_fixtures import skin
from tools.demo_scene import addon_registered, captions, render_check_frames, stage

REPO = Path(__file__).resolve().parents[1]
DATA = Path(os.environ.get("AUGMG_DATA", REPO / ".." / "shared" / "data"))
RIGS = {"rigify_style.blend": "Rig", "character.blend": "Hero", "character_blender42.blend": "Hero"}


def _height(obj) -> float:
    zs = [z for b in obj.data.bones for z in (b.head_local[2], b.tail_local[2])]
    return max(zs) - min(zs)


def render(out: Path, fixture: str, bvh: Path, frames: int) -> list[Path]:
    """Renders the check frames; returns their paths."""
    out.mkdir(parents=True, exist_ok=True)
    copy = out / "fixtures"
    shutil.copytree(REPO / "blend_fixtures", copy, dirs_exist_ok=True)
    bpy.ops.wm.open_mainfile(filepath=str(copy / fixture), load_ui=False)
    with addon_registered():
        rig = bpy.data.objects[RIGS[fixture]]
        assert bpy.ops.augmg.import_mocap(filepath=str(bvh)) == {"FINISHED"}
        source = bpy.context.view_layer.objects.active
        scale = _height(rig) / _height(source)
        bpy.ops.object.delete()
        assert bpy.ops.augmg.import_mocap(filepath=str(bvh), global_scale=scale) == {"FINISHED"}
        source = bpy.context.view_layer.objects.active
        source.location.x = -1.0
        bones = [(b.name, None, b.head_local, b.tail_local, 0.0, True) for b in source.data.bones]
        skin(source, bones, (0.9, 0.42, 0.16, 1.0))
        for o in bpy.context.view_layer.objects:
            o.select_set(o == rig)
        bpy.context.view_layer.objects.active = rig
        applied = bpy.ops.augmg.apply_mocap(filepath=str(bvh), retarget=True, frame_start=1)
        assert applied == {"FINISHED"}, applied
        rig.location.x = 0.6
        scene = bpy.context.scene
        stage(scene, rig)
        scene.render.resolution_x, scene.render.resolution_y = 480, 300
        captions(scene)
        cam = bpy.data.objects.new("Check camera", bpy.data.cameras.new("Check camera"))
        scene.collection.objects.link(cam)
        scene.camera = cam
        centre = Vector((-0.2, -0.3, 0.85 * _height(rig) / 1.7))
        cam.location = centre + Vector((2.2, -5.4, 0.9))
        cam.rotation_euler = (centre - cam.location).to_track_quat("-Z", "Y").to_euler()
        return render_check_frames(scene, rig, out, frames)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--fixture", default="rigify_style.blend", choices=sorted(RIGS))
    parser.add_argument(
        "--bvh", type=Path, default=DATA / "mocap" / "deepmimic" / "bvh" / "humanoid3d_walk.bvh"
    )
    parser.add_argument("--frames", type=int, default=4)
    args = parser.parse_args()
    for path in render(args.out, args.fixture, args.bvh, args.frames):
        print(path)


if __name__ == "__main__":
    main()
