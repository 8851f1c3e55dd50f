"""The demo's Blender scene: a generated motion on a new armature with a new Action, one
timeline marker per action segment, a capsule mannequin, floor and light, Workbench check
frames and a saved .blend (used by ``python -m tools.demo`` and ``examples/demo.py``).

The motion comes in through the add-on's own importer: ``addon`` is the add-on package of this
checkout, imported from the repository root."""

from __future__ import annotations

import contextlib
import math
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import bpy
import numpy as np

import addon
from addon.common import markers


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


def stage(scene: bpy.types.Scene) -> None:
    """A floor and a sun light."""
    floor = bpy.data.meshes.new("Floor")
    corners = [(-60, -60, 0), (60, -60, 0), (60, 60, 0), (-60, 60, 0)]
    floor.from_pydata(corners, [], [(0, 1, 2, 3)])
    scene.collection.objects.link(bpy.data.objects.new("Floor", floor))
    sun = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN"))
    scene.collection.objects.link(sun)


@contextlib.contextmanager
def _addon_registered() -> Iterator[None]:
    """The add-on registered for the block, unless a caller (a test session, Blender itself)
    already registered it; then it is left as it is."""
    owned = not hasattr(bpy.types, "AUGMG_OT_import_mocap")
    if owned:
        addon.register()
    try:
        yield
    finally:
        if owned:
            addon.unregister()


def write_demo_scene(
    bvh: Path,
    segments: list[tuple[str, int, int]],
    blend: Path,
    check_dir: Path,
    frames: int = 4,
) -> dict[str, Any]:
    """A fresh scene with ``bvh`` imported through the add-on's operator (new armature, new
    Action), a marker per ``(label, start, end)`` segment (motion frames), the mannequin and
    check frames; saves ``blend``. Returns what was written."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    with _addon_registered():
        imported = bpy.ops.augmg.import_mocap(
            filepath=str(bvh), update_scene_fps=True, update_scene_duration=True
        )
        if imported != {"FINISHED"}:
            raise RuntimeError(f"import of {bvh} failed: {imported}")
        scene = bpy.context.scene
        arm = bpy.context.view_layer.objects.active
        made = markers.add_markers(scene, markers.segment_frames(segments, scene.frame_start))
        mannequin(arm)
        stage(scene)
        check_dir.mkdir(parents=True, exist_ok=True)
        pngs = render_check_frames(scene, arm, check_dir, frames)
        blend.parent.mkdir(parents=True, exist_ok=True)
        bpy.ops.wm.save_as_mainfile(filepath=str(blend))
        return {
            "blend": str(blend),
            "armature": arm.name,
            "action": arm.animation_data.action.name,
            "markers": len(made),
            "check_frames": [str(p) for p in pngs],
        }
