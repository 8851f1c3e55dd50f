"""The demo's Blender scene: a generated motion on a new armature with a new Action, one
timeline marker per action segment, a figure (head and face, hands, feet) on a checker floor
with cast shadows, a camera following it, captioned Workbench check frames, a contact sheet,
an MP4 preview and a saved .blend (used by ``python -m tools.demo`` and ``examples/demo.py``).

The motion comes in through the add-on's own importer: ``addon`` is the add-on package of this
checkout, imported from the repository root."""

from __future__ import annotations

import contextlib
import math
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import bpy
import numpy as np

import addon
from addon.common import markers

# Linear-light colours (Workbench's material colour): a warm figure, a dark face, blue hands
# and feet, a grey checker floor under a pale sky.
FIGURE_COLORS = {
    "body": (0.90, 0.42, 0.16, 1.0),
    "head": (0.95, 0.70, 0.50, 1.0),
    "face": (0.02, 0.02, 0.03, 1.0),
    "ends": (0.08, 0.16, 0.60, 1.0),
    "floor_a": (0.50, 0.52, 0.55, 1.0),
    "floor_b": (0.30, 0.32, 0.35, 1.0),
}
SKY = (0.55, 0.68, 0.85)


def _material(name: str) -> bpy.types.Material:
    mat = bpy.data.materials.new(f"AugMG {name}")
    mat.diffuse_color = FIGURE_COLORS[name]
    return mat


class _Parts:
    """Vertices, faces, per-face material slots and per-bone vertex groups of one mesh."""

    def __init__(self) -> None:
        self.verts: list[tuple[float, float, float]] = []
        self.faces: list[tuple[int, ...]] = []
        self.slots: list[int] = []
        self.groups: dict[str, list[int]] = {}

    def add(self, verts, faces, slot: int, bone: str) -> None:
        base = len(self.verts)
        self.verts += [tuple(map(float, v)) for v in verts]
        self.faces += [tuple(base + k for k in f) for f in faces]
        self.slots += [slot] * len(faces)
        self.groups.setdefault(bone, []).extend(range(base, base + len(verts)))


def _tube(head, tail, x, z, r: float, sides: int = 10):
    verts = []
    for end in (head, tail):
        for s in range(sides):
            a = 2 * math.pi * s / sides
            verts.append(end + r * (math.cos(a) * x + math.sin(a) * z))
    faces = [(s, (s + 1) % sides, sides + (s + 1) % sides, sides + s) for s in range(sides)]
    faces += [tuple(range(sides)), tuple(sides + s for s in reversed(range(sides)))]
    return verts, faces


def _sphere(centre, r: float, rings: int = 8, sides: int = 12):
    verts = [centre + np.array([0.0, 0.0, r])]
    for i in range(1, rings):
        t = math.pi * i / rings
        for s in range(sides):
            a = 2 * math.pi * s / sides
            verts.append(
                centre
                + r * np.array([math.sin(t) * math.cos(a), math.sin(t) * math.sin(a), math.cos(t)])
            )
    verts.append(centre - np.array([0.0, 0.0, r]))
    last = len(verts) - 1
    faces = [(0, 1 + (s + 1) % sides, 1 + s) for s in range(sides)]
    for i in range(rings - 2):
        a, b = 1 + i * sides, 1 + (i + 1) * sides
        faces += [(a + s, a + (s + 1) % sides, b + (s + 1) % sides, b + s) for s in range(sides)]
    a = 1 + (rings - 2) * sides
    faces += [(a + s, a + (s + 1) % sides, last) for s in range(sides)]
    return verts, faces


def _box(centre, axes, half):
    """A box about ``centre`` with half-extents ``half`` along the three ``axes``."""
    corners = [centre + sum(sx * h * a for sx, h, a in zip(signs, half, axes, strict=True))
               for signs in [(-1, -1, -1), (1, -1, -1), (1, 1, -1), (-1, 1, -1),
                             (-1, -1, 1), (1, -1, 1), (1, 1, 1), (-1, 1, 1)]]  # fmt: skip
    faces = [(0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7)]
    return corners, faces


def _side(name: str) -> int:
    n = name.lower()
    if n.startswith(("left", "l_")) or ".l" in n or "left" in n:
        return 1
    if n.startswith(("right", "r_")) or ".r" in n or "right" in n:
        return -1
    return 0


def mannequin(arm: bpy.types.Object, radius: float = 0.045) -> bpy.types.Object:
    """A figure rigidly skinned to the armature: a tube per bone, a head with a nose that
    shows where the face looks, and blocks for hands and feet (every part moves with its
    bone), in Workbench material colours."""
    bones = [b for b in arm.data.bones if b.length > 1e-4]
    heads = {b.name: np.array(b.head_local) for b in bones}
    tails = {b.name: np.array(b.tail_local) for b in bones}
    low = min(min(t[2], heads[n][2]) for n, t in tails.items())
    height = max(t[2] for t in tails.values()) - low
    left = [heads[b.name] for b in bones if _side(b.name) > 0]
    right = [heads[b.name] for b in bones if _side(b.name) < 0]
    lateral = (
        (np.mean(left, axis=0) - np.mean(right, axis=0))
        if left and right
        else np.array([1.0, 0, 0])
    )
    lateral[2] = 0.0
    lateral /= max(np.linalg.norm(lateral), 1e-9)
    up = np.array([0.0, 0.0, 1.0])
    forward = np.cross(lateral, up)
    leaves = [b for b in bones if not b.children]
    head = max(leaves, key=lambda b: tails[b.name][2])
    parts = _Parts()
    for bone in bones:
        m = np.array(bone.matrix_local)
        x, z = m[:3, 0], m[:3, 2]
        r = radius * (1.6 if "chest" in bone.name or bone.parent is None else 1.0)
        v, f = _tube(heads[bone.name], tails[bone.name], x, z, r)
        parts.add(v, f, 0, bone.name)
    # The head: a sphere over the top of the head bone, a nose towards the face.
    hr = float(np.clip(0.055 * height, 0.06, 0.16))
    centre = tails[head.name] - 0.35 * hr * up
    v, f = _sphere(centre, hr)
    parts.add(v, f, 1, head.name)
    v, f = _box(
        centre + forward * hr * 0.95, (forward, lateral, up), (0.35 * hr, 0.18 * hr, 0.18 * hr)
    )
    parts.add(v, f, 2, head.name)
    for eye in (-1, 1):
        spot = centre + forward * hr * 0.82 + lateral * eye * 0.38 * hr + up * 0.25 * hr
        v, f = _box(spot, (forward, lateral, up), (0.12 * hr, 0.1 * hr, 0.1 * hr))
        parts.add(v, f, 2, head.name)
    # Hands and feet: blocks at the ends of the other leaf bones.
    for bone in leaves:
        if bone is head:
            continue
        tail, base = tails[bone.name], heads[bone.name]
        along = (tail - base) / max(np.linalg.norm(tail - base), 1e-9)
        if tail[2] - low < 0.2 * height:  # a foot: flat on the ground, pointing forward
            toe = np.array([along[0], along[1], 0.0])
            toe = toe / np.linalg.norm(toe) if np.linalg.norm(toe) > 1e-6 else forward
            side = np.cross(up, toe)
            length = max(np.linalg.norm(tail - base), 0.08 * height)
            v, f = _box(base + toe * 0.45 * length - up * 0.02 * height, (toe, side, up),
                        (0.6 * length, 0.03 * height, 0.025 * height))  # fmt: skip
        else:  # a hand: a flat block past the end of the arm
            side = np.cross(along, up)
            side = side / np.linalg.norm(side) if np.linalg.norm(side) > 1e-6 else lateral
            v, f = _box(tail + along * 0.04 * height, (along, side, np.cross(along, side)),
                        (0.045 * height, 0.03 * height, 0.012 * height))  # fmt: skip
        parts.add(v, f, 3, bone.name)
    mesh = bpy.data.meshes.new(f"{arm.name}_figure")
    mesh.from_pydata(parts.verts, [], parts.faces)
    for name in ("body", "head", "face", "ends"):
        mesh.materials.append(_material(name))
    mesh.polygons.foreach_set("material_index", parts.slots)
    obj = bpy.data.objects.new(mesh.name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    for name, idx in parts.groups.items():
        obj.vertex_groups.new(name=name).add(idx, 1.0, "REPLACE")
    obj.modifiers.new("Armature", "ARMATURE").object = arm
    return obj


def _hips_path(scene: bpy.types.Scene, arm: bpy.types.Object, start: int, end: int):
    """World position of the root bone's head per frame ``start..=end``."""
    out = []
    for frame in range(start, end + 1):
        scene.frame_set(frame)
        out.append(np.array(arm.matrix_world @ arm.pose.bones[0].head))
    return np.array(out)


def follow_camera(
    scene: bpy.types.Scene, arm: bpy.types.Object, lens: float = 35.0
) -> bpy.types.Object:
    """A camera keyed on every frame of the Action: it looks at the hips (smoothed over
    +-0.5 s), from the side and a little above, far enough that the figure, arms and legs
    spread, fills about two thirds of the frame height."""
    start, end = (int(v) for v in arm.animation_data.action.frame_range)
    path = _hips_path(scene, arm, start, end)
    fps = scene.render.fps / scene.render.fps_base
    k = max(1, int(fps / 2))
    padded = np.concatenate([np.repeat(path[:1], k, 0), path, np.repeat(path[-1:], k, 0)])
    smooth = np.array([padded[i : i + 2 * k + 1].mean(axis=0) for i in range(len(path))])
    bones = [b for b in arm.data.bones]
    zs = [b.tail_local[2] for b in bones] + [b.head_local[2] for b in bones]
    height = (max(zs) - min(zs)) * max(arm.matrix_world.to_scale())
    cam_data = bpy.data.cameras.new("AugMG camera")
    cam_data.lens = lens
    cam = bpy.data.objects.new(cam_data.name, cam_data)
    scene.collection.objects.link(cam)
    scene.camera = cam
    aspect = scene.render.resolution_y / scene.render.resolution_x
    half_view = math.atan(cam_data.sensor_width * aspect / 2 / lens)
    distance = 1.5 * height / (2 * math.tan(half_view))
    offset = np.array([0.72, -0.62, 0.3])
    offset = offset / np.linalg.norm(offset) * distance
    from mathutils import Vector

    for i, target in enumerate(smooth):
        frame = start + i
        cam.location = Vector(target + offset)
        cam.rotation_euler = Vector(-offset).to_track_quat("-Z", "Y").to_euler()
        cam.keyframe_insert("location", frame=frame)
        cam.keyframe_insert("rotation_euler", frame=frame)
    return cam


def captions(scene: bpy.types.Scene) -> None:
    """Render stamps: the action (the timeline marker in force), the frame and the time."""
    r = scene.render
    for name in dir(r):
        if name.startswith("use_stamp_"):
            setattr(r, name, False)
    r.use_stamp = True
    r.use_stamp_marker = r.use_stamp_frame = r.use_stamp_time = True
    r.stamp_font_size = 14
    r.stamp_background = (0.0, 0.0, 0.0, 0.6)


def render_check_frames(
    scene: bpy.types.Scene, arm: bpy.types.Object, out: Path, count: int
) -> list[Path]:
    """Workbench stills at `count` frames spread over the action (the follow camera's view,
    captioned)."""
    start, end = (int(v) for v in arm.animation_data.action.frame_range)
    paths = []
    for k in range(count):
        frame = round(start + (end - start) * k / max(1, count - 1))
        scene.frame_set(frame)
        scene.render.filepath = str(out / f"check_{frame:04d}.png")
        bpy.ops.render.render(write_still=True)
        paths.append(Path(scene.render.filepath))
    return paths


def render_contact_sheet(
    scene: bpy.types.Scene,
    arm: bpy.types.Object,
    segments: list[tuple[str, int, int]],
    path: Path,
    count: int = 12,
) -> dict[str, Any]:
    """``count`` frames spread over the action, rendered small and laid out by
    :func:`augmg.pictures.contact_sheet_png` above the action timeline."""
    from augmg.images import read_png
    from augmg.pictures import contact_sheet_png

    start, end = (int(v) for v in arm.animation_data.action.frame_range)
    r = scene.render
    size, stamp = (r.resolution_x, r.resolution_y), r.use_stamp
    r.resolution_x, r.resolution_y, r.use_stamp = 240, 180, False
    tiles, frames = [], []
    try:
        with tempfile.TemporaryDirectory() as tmp:
            for k in range(count):
                frame = round(start + (end - start) * (k + 0.5) / count)
                scene.frame_set(frame)
                r.filepath = str(Path(tmp) / f"tile_{k}.png")
                bpy.ops.render.render(write_still=True)
                tiles.append(read_png(r.filepath))
                frames.append(frame - start)
    finally:
        (r.resolution_x, r.resolution_y), r.use_stamp = size, stamp
    fps = r.fps / r.fps_base
    contact_sheet_png(path, tiles, frames, segments, fps, title="generated motion")
    return {"path": str(path), "frames": frames, "tile_size": [240, 180]}


def render_preview(
    scene: bpy.types.Scene, arm: bpy.types.Object, path: Path, step: int = 2
) -> dict[str, Any]:
    """An H.264 MP4 of the action through Blender's own FFmpeg: every ``step``-th frame at
    ``fps / step``, so it plays at the motion's speed; 320x240, captioned."""
    r = scene.render
    start, end = (int(v) for v in arm.animation_data.action.frame_range)
    media = hasattr(r.image_settings, "media_type")  # Blender 5: image or video output
    saved = (scene.frame_start, scene.frame_end, scene.frame_step, r.fps, r.fps_base,
             r.filepath, r.image_settings.media_type if media else None,
             r.image_settings.file_format)  # fmt: skip
    fps = r.fps / r.fps_base
    try:
        scene.frame_start, scene.frame_end, scene.frame_step = start, end, step
        r.fps, r.fps_base = round(fps), step * round(fps) / fps
        if media:
            r.image_settings.media_type = "VIDEO"
        r.image_settings.file_format = "FFMPEG"
        r.ffmpeg.format, r.ffmpeg.codec = "MPEG4", "H264"
        r.ffmpeg.constant_rate_factor = "MEDIUM"
        r.filepath = str(path)
        r.use_file_extension = False
        bpy.ops.render.render(animation=True)
    finally:
        (scene.frame_start, scene.frame_end, scene.frame_step, r.fps, r.fps_base,
         r.filepath, kind, file_format) = saved  # fmt: skip
        if media:
            r.image_settings.media_type = kind
        r.image_settings.file_format = file_format
    frames = len(range(start, end + 1, step))
    return {
        "path": str(path),
        "frames": frames,
        "fps": fps / step,
        "size": [r.resolution_x, r.resolution_y],
    }


def stage(scene: bpy.types.Scene, arm: bpy.types.Object) -> None:
    """A checker floor (1 m squares) under the whole motion, a sun, and Workbench shading
    with material colours and cast shadows."""
    start, end = (int(v) for v in arm.animation_data.action.frame_range)
    path = _hips_path(scene, arm, start, end)
    lo, hi = path[:, :2].min(axis=0) - 6, path[:, :2].max(axis=0) + 6
    x0, y0 = np.floor(lo).astype(int)
    nx, ny = (np.ceil(hi).astype(int) - (x0, y0)).tolist()
    verts = [(x0 + i, y0 + j, 0.0) for j in range(ny + 1) for i in range(nx + 1)]
    row = nx + 1
    faces = [(j * row + i, j * row + i + 1, (j + 1) * row + i + 1, (j + 1) * row + i)
             for j in range(ny) for i in range(nx)]  # fmt: skip
    floor = bpy.data.meshes.new("Floor")
    floor.from_pydata(verts, [], faces)
    floor.materials.append(_material("floor_a"))
    floor.materials.append(_material("floor_b"))
    floor.polygons.foreach_set(
        "material_index", [(i + j) % 2 for j in range(ny) for i in range(nx)]
    )
    scene.collection.objects.link(bpy.data.objects.new("Floor", floor))
    sun = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN"))
    scene.collection.objects.link(sun)
    if scene.world is None:
        scene.world = bpy.data.worlds.new("AugMG sky")
    scene.world.color = SKY
    scene.render.engine = "BLENDER_WORKBENCH"
    scene.render.resolution_x, scene.render.resolution_y = 320, 240
    scene.render.image_settings.file_format = "PNG"
    shading = scene.display.shading
    shading.light = "STUDIO"
    shading.color_type = "MATERIAL"
    shading.show_shadows = True
    shading.shadow_intensity = 0.6
    scene.display.light_direction = (0.35, -0.35, 0.87)
    scene.display.shadow_focus = 0.2


@contextlib.contextmanager
def addon_registered() -> Iterator[None]:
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
    pictures: Path | None = None,
) -> dict[str, Any]:
    """A fresh scene with ``bvh`` imported through the add-on's operator (new armature, new
    Action), a marker per ``(label, start, end)`` segment (motion frames), the figure on a
    checker floor, a follow camera and captioned check frames; with ``pictures`` also a
    contact sheet (``contact_sheet.png``) and an MP4 preview (``preview.mp4``) there; saves
    ``blend``. Returns what was written."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    with addon_registered():
        imported = bpy.ops.augmg.import_mocap(
            filepath=str(bvh), update_scene_fps=True, update_scene_duration=True
        )
        if imported != {"FINISHED"}:
            raise RuntimeError(f"import of {bvh} failed: {imported}")
        scene = bpy.context.scene
        arm = bpy.context.view_layer.objects.active
        made = markers.add_markers(scene, markers.segment_frames(segments, scene.frame_start))
        mannequin(arm)
        stage(scene, arm)
        follow_camera(scene, arm)
        captions(scene)
        check_dir.mkdir(parents=True, exist_ok=True)
        pngs = render_check_frames(scene, arm, check_dir, frames)
        written: dict[str, Any] = {}
        if pictures is not None:
            pictures.mkdir(parents=True, exist_ok=True)
            written["contact_sheet"] = render_contact_sheet(
                scene, arm, segments, pictures / "contact_sheet.png"
            )
            written["preview"] = render_preview(scene, arm, pictures / "preview.mp4")
        scene.frame_set(scene.frame_start)
        blend.parent.mkdir(parents=True, exist_ok=True)
        bpy.ops.wm.save_as_mainfile(filepath=str(blend))
        return {
            "blend": str(blend),
            "armature": arm.name,
            "action": arm.animation_data.action.name,
            "markers": len(made),
            "check_frames": [str(p) for p in pngs],
            **written,
        }
