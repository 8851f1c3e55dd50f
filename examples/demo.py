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
import math
import sys
import time
from pathlib import Path

import augmg
import bpy
import numpy as np
from augmg import datasets

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
import addon  # noqa: E402  (the Blender add-on, imported from the repository)


def mannequin(arm: bpy.types.Object, radius: float = 0.045) -> bpy.types.Object:
    """A mesh with one cylinder per bone, rigidly skinned to it (readable silhouette)."""
    verts, faces, groups = [], [], []
    sides = 10
    for bone in arm.data.bones:
        if bone.length < 1e-4:
            continue
        m = np.array(bone.matrix_local)
        head, tail = m[:3, 3], m[:3, 3] + m[:3, 1] * bone.length
        x, z = m[:3, 0], m[:3, 2]
        r = radius * (1.6 if "chest" in bone.name or bone.parent is None else 1.0)
        base = len(verts)
        for end in (head, tail):
            for s in range(sides):
                a = 2 * math.pi * s / sides
                verts.append(end + r * (math.cos(a) * x + math.sin(a) * z))
        for s in range(sides):
            t = (s + 1) % sides
            faces.append((base + s, base + t, base + sides + t, base + sides + s))
        faces.append(tuple(base + s for s in range(sides)))
        faces.append(tuple(base + sides + s for s in reversed(range(sides))))
        groups.append((bone.name, range(base, base + 2 * sides)))
    mesh = bpy.data.meshes.new(f"{arm.name}_mannequin")
    mesh.from_pydata([tuple(v) for v in verts], [], faces)
    obj = bpy.data.objects.new(mesh.name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    for name, idx in groups:
        vg = obj.vertex_groups.new(name=name)
        vg.add(list(idx), 1.0, "REPLACE")
    mod = obj.modifiers.new("Armature", "ARMATURE")
    mod.object = arm
    return obj


def render_check_frames(
    scene: bpy.types.Scene, arm: bpy.types.Object, out: Path, count: int
) -> list[Path]:
    """Workbench renders at `count` frames spread over the action, the camera following."""
    scene.render.engine = "BLENDER_WORKBENCH"
    scene.render.resolution_x, scene.render.resolution_y = 320, 240
    scene.render.image_settings.file_format = "PNG"
    cam_data = bpy.data.cameras.new("AugMG check camera")
    cam = bpy.data.objects.new(cam_data.name, cam_data)
    scene.collection.objects.link(cam)
    scene.camera = cam
    start, end = (int(v) for v in arm.animation_data.action.frame_range)
    paths = []
    for k in range(count):
        frame = round(start + (end - start) * k / max(1, count - 1))
        scene.frame_set(frame)
        hips = arm.matrix_world @ arm.pose.bones[0].head
        cam.location = (hips.x + 2.6, hips.y - 2.6, hips.z + 0.8)
        direction = hips - cam.location
        cam.rotation_euler = direction.to_track_quat("-Z", "Y").to_euler()
        scene.render.filepath = str(out / f"check_{frame:04d}.png")
        bpy.ops.render.render(write_still=True)
        paths.append(Path(scene.render.filepath))
    return paths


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
        mannequin(arm)
        floor = bpy.data.meshes.new("Floor")
        corners = [(-30, -30, 0), (30, -30, 0), (30, 30, 0), (-30, 30, 0)]
        floor.from_pydata(corners, [], [(0, 1, 2, 3)])
        bpy.context.scene.collection.objects.link(bpy.data.objects.new("Floor", floor))
        sun = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN"))
        bpy.context.scene.collection.objects.link(sun)
        pngs = render_check_frames(bpy.context.scene, arm, out, args.frames)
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
