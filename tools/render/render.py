"""``render_reference``: labelled mocap -> reference videos + per-frame labels (bpy).

A throw-away scene holds the mannequin (capsules, see ``mannequin``) and a camera; a
``frame_change_pre`` handler poses both from precomputed world matrices (no armature, no
F-curves: nothing to evaluate per frame and no Action API that differs between Blender 4.2
and 5.0), and Workbench renders the animation (Mesa EGL works headless in the bpy module;
160x120 at about 100 frames/s without antialiasing, 50 with FXAA, measured here). Videos are
MP4/H.264 written by Blender's own FFmpeg, or PNG sequences; each view also gets
``<view>.json`` with the labels. The scene is removed afterwards, so it can run inside a
user's session too.

Variation (``looks``; all off by default, which renders exactly what it always did): a
``Look`` reshapes and dresses the mannequin, a ``Stage`` adds floor, backdrop, clutter, a
second mover and cast shadows (``stage``), ``looks.CameraDraw`` cameras film still, panning or
hand-held (``camera.place_varied_camera``), and ``Effects`` route the frames through PNGs,
numpy (gain, blur, noise) and an H.264 encode at a phone bit rate (``transcode``).
"""

from __future__ import annotations

import dataclasses
import json
import os
import time
from collections.abc import Iterable, Sequence
from fractions import Fraction
from pathlib import Path
from typing import Any

import augmg
import bpy
import numpy as np
from mathutils import Matrix

from .camera import CameraPath, parse_view, place_camera, place_varied_camera, project_boxes
from .looks import CameraDraw, Effects, Look, Stage, apply_effects, shape_performance
from .mannequin import build_mannequin
from .performance import Performance, build_performance
from .stage import build_dressed_mannequin, build_stage, configure_shading, hide_in_front
from .transcode import encode_frames, read_frames, write_frames

__all__ = ["render_reference"]

SCENE_NAME = "AugMG reference render"


def _set_media(settings: Any, video: bool) -> None:
    if hasattr(settings, "media_type"):  # Blender 5.0 split images from movies
        settings.media_type = "VIDEO" if video else "IMAGE"


def _configure(scene: bpy.types.Scene, size: tuple[int, int], fps: float, aa: str) -> None:
    r = scene.render
    r.engine = "BLENDER_WORKBENCH"
    r.resolution_x, r.resolution_y = int(size[0]), int(size[1])
    r.resolution_percentage = 100
    r.pixel_aspect_x = r.pixel_aspect_y = 1.0
    frac = Fraction(fps).limit_denominator(1001)
    r.fps, r.fps_base = frac.numerator, frac.numerator / fps
    r.film_transparent = False
    r.use_stamp = False
    r.use_file_extension = True
    scene.display.render_aa = aa
    shading = scene.display.shading
    shading.light = "STUDIO"
    shading.color_type = "SINGLE"
    shading.single_color = (0.8, 0.8, 0.8)
    shading.show_shadows = False
    shading.show_cavity = False
    shading.show_object_outline = False
    shading.show_specular_highlight = False
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    world = bpy.data.worlds.new(SCENE_NAME)
    world.color = (0.02, 0.02, 0.02)
    scene.world = world


def _movie_settings(scene: bpy.types.Scene, fps: float) -> None:
    ims = scene.render.image_settings
    _set_media(ims, True)
    ims.file_format = "FFMPEG"
    ims.color_mode = "RGB"
    ff = scene.render.ffmpeg
    ff.format = "MPEG4"
    ff.codec = "H264"
    ff.constant_rate_factor = "PERC_LOSSLESS"
    ff.ffmpeg_preset = "REALTIME"
    ff.gopsize = max(1, int(round(fps)))
    ff.audio_codec = "NONE"


def _png_settings(scene: bpy.types.Scene) -> None:
    ims = scene.render.image_settings
    _set_media(ims, False)
    ims.file_format = "PNG"
    ims.color_mode = "RGB"
    ims.color_depth = "8"
    ims.compression = 15


def _labels_json(perf: Performance) -> dict[str, Any]:
    return {
        "fps": perf.fps,
        "frames": perf.frame_count,
        "labels": list(perf.labels),
        "segments": [
            {"start": s["start"], "end": s["end"], "label": s["label"]} for s in perf.label_segments
        ],
        "segment_end": "exclusive",
        "clips": perf.clips,
    }


def render_reference(
    clips: Iterable[Any] | Performance,
    out_dir: str | os.PathLike[str],
    views: Sequence[str | float] = ("front", "left", "right"),
    size: tuple[int, int] = augmg.WORKING_SIZE,
    fps: float = augmg.WORKING_FPS,
    seed: int = 0,
    *,
    video_format: str = "mp4",
    camera: str | CameraDraw | Sequence[CameraDraw] = "fit",
    crossfade: int = 0,
    height: float | None = None,
    antialiasing: str = "FXAA",
    elevation_deg: float = 0.0,
    lens_mm: float = 35.0,
    azimuth_jitter_deg: float = 0.0,
    check_frames: int = 3,
    plate_frame: int | None = None,
    look: Look | None = None,
    stage: Stage | None = None,
    effects: Effects | None = None,
) -> dict[str, Any]:
    """Render labelled clips from ``views`` into ``out_dir``; returns the manifest.

    ``clips``: ``(source, label[, (start, end)])`` items (source a Motion, a BVH path or a
    DeepMimic clip), performed in order (see ``performance``), or a built Performance.
    ``views``: names (front, left, right, back) or azimuths in degrees. Writes, per view,
    ``<view>.mp4`` (``video_format="mp4"``) or ``<view>/0000.png...`` (``"png"``), and
    ``<view>.json`` with ``fps``, ``frames``, per-frame ``labels``, ``segments`` (end
    exclusive), ``viewpoint``, ``azimuth_deg`` and the camera; ``check/<view>_<frame>.png``
    holds ``check_frames`` stills per view, and ``manifest.json`` lists it all. ``seed``
    drives ``azimuth_jitter_deg`` (a uniform offset per view; 0 = exact azimuths). The view
    JSON's ``boxes`` hold the performer's pixel box ``[x0, y0, x1, y1]`` per frame (joints
    inflated by their capsules, clipped to the frame; ``boxes_clipped`` counts the frames
    where that cut something off). ``plate_frame``: also ``<view>_plate.png``, that frame
    without the performer (stage, movers and light as they are; no effects), the empty stage
    a still camera's background model converges to.

    Variation (see the module doc): ``look`` (body and clothes), ``stage``, ``camera`` as a
    ``looks.CameraDraw`` (or one per view) instead of ``"fit"``/``"track"``, and ``effects``
    (then the check stills are processed frames too). Each is recorded in the view JSON and
    the manifest.
    """
    if video_format not in ("mp4", "png"):
        raise ValueError(f"video_format must be 'mp4' or 'png', got {video_format!r}")
    if video_format == "mp4" and (int(size[0]) % 2 or int(size[1]) % 2):
        raise ValueError(f"H.264 needs an even frame size, got {size[0]}x{size[1]}")
    if antialiasing not in ("OFF", "FXAA", "5", "8", "11", "16", "32"):
        raise ValueError(f"antialiasing {antialiasing!r}: use OFF, FXAA, 5, 8, 11, 16 or 32")
    perf = (
        clips
        if isinstance(clips, Performance)
        else build_performance(clips, fps=fps, crossfade=crossfade, height=height)
    )
    if look is not None:
        perf = shape_performance(perf, look)
    draws = _camera_draws(camera, len(views))
    fps = perf.fps
    out = Path(os.fspath(out_dir)).resolve()
    out.mkdir(parents=True, exist_ok=True)
    (out / "check").mkdir(exist_ok=True)
    rng = np.random.default_rng(seed)
    parsed = [parse_view(v) for v in views]
    if not parsed:
        raise ValueError("no views to render")

    scene = bpy.data.scenes.new(SCENE_NAME)
    collection = bpy.data.collections.new(SCENE_NAME)
    scene.collection.children.link(collection)
    cam_data = bpy.data.cameras.new(SCENE_NAME)
    cam = bpy.data.objects.new(SCENE_NAME + " camera", cam_data)
    collection.objects.link(cam)
    scene.camera = cam
    handler = None
    made: dict[str, Any] = {"views": []}
    try:
        _configure(scene, size, fps, antialiasing)
        scene.frame_start, scene.frame_end = 0, perf.frame_count - 1
        if look is None:
            objects, matrices = build_mannequin(perf, collection)
        else:
            objects, matrices = build_dressed_mannequin(perf, look, collection)
        performer = len(objects)
        blockers: list[Any] = []
        if stage is not None:
            blockers, movers = build_stage(stage, perf, collection)
            for obs, mm in movers:
                objects += obs
                matrices = np.concatenate([matrices, mm], axis=1)
        if look is not None or stage is not None:
            configure_shading(scene, stage)
        inflate = max(s.radius for s in perf.segments)
        radii = _point_radii(perf)
        state: dict[str, Any] = {"camera": None}
        mats = [[Matrix(m.tolist()) for m in frame] for frame in matrices]

        def pose(frame: int) -> None:
            f = min(max(frame, 0), perf.frame_count - 1)
            for ob, m in zip(objects, mats[f], strict=True):
                ob.matrix_world = m
            cm = state["camera"]
            if cm is not None:
                cam.matrix_world = cm[f]

        def on_frame(sc: bpy.types.Scene, *_args: Any) -> None:
            if sc.name == scene.name:
                pose(sc.frame_current)

        handler = on_frame
        bpy.app.handlers.frame_change_pre.append(handler)
        base = _labels_json(perf)
        variation = {
            key: value.json()
            for key, value in (("look", look), ("stage", stage), ("effects", effects))
            if value is not None
        }
        for index, (name, azimuth) in enumerate(parsed):
            if azimuth_jitter_deg > 0:
                azimuth = float(azimuth + rng.uniform(-azimuth_jitter_deg, azimuth_jitter_deg))
            path: CameraPath
            if draws is None:
                path = place_camera(
                    perf.positions,
                    azimuth,
                    size,
                    mode=str(camera),
                    lens_mm=lens_mm,
                    elevation_deg=elevation_deg,
                    inflate=inflate,
                    fps=fps,
                )
            else:
                path = place_varied_camera(
                    perf.positions, azimuth, size, draws[index], height=perf.height,
                    inflate=inflate, fps=fps,
                )  # fmt: skip
                azimuth = path.azimuth_deg
            cam_data.lens = path.lens_mm
            cam_data.sensor_width = path.sensor_mm
            cam_data.sensor_fit = "HORIZONTAL"
            cam_data.clip_start = 0.05
            cam_data.clip_end = max(100.0, 4 * path.distance) if stage is None else 400.0
            state["camera"] = [Matrix(m.tolist()) for m in path.matrices]
            if blockers:
                hide_in_front(blockers, perf.positions[:, 0].mean(0), path.matrices[0, :3, 3])
            boxes = project_boxes(perf.positions, radii, path, size)
            clipped = np.clip(boxes, 0, [size[0], size[1], size[0], size[1]])
            clipped_frames = int((np.abs(clipped - boxes) > 0.5).any(axis=1).sum())

            checks = (
                sorted({int(round(x)) for x in np.linspace(0, perf.frame_count - 1, check_frames)})
                if check_frames > 0
                else []
            )
            plate = None
            if plate_frame is not None:
                plate = _render_plate(scene, out, name, objects[:performer], int(plate_frame))
            if effects is not None:
                view_effects = dataclasses.replace(effects, noise_seed=effects.noise_seed + index)
                video, check_files, seconds = _render_with_effects(
                    scene, out, name, video_format, view_effects, checks, fps
                )
            else:
                video, check_files, seconds = _render_plain(
                    scene, out, name, video_format, checks, fps, perf.frame_count
                )
            info = dict(base)
            info.update(
                {
                    "viewpoint": name,
                    "azimuth_deg": azimuth,
                    "elevation_deg": elevation_deg,
                    "video": video,
                    "format": video_format,
                    "size": [int(size[0]), int(size[1])],
                    "camera": path.json(),
                    "check_frames": check_files,
                    **({"plate": plate} if plate is not None else {}),
                    "seed": int(seed),
                    "engine": "BLENDER_WORKBENCH",
                    "antialiasing": antialiasing,
                    "blender": bpy.app.version_string,
                    "render_seconds": round(seconds, 3),
                    "render_frames_per_second": round(perf.frame_count / seconds, 2),
                    "mannequin": {
                        "height_m": round(perf.height, 4),
                        "segments": len(perf.segments),
                    },
                }
            )
            info["boxes"] = np.round(clipped, 2).tolist()
            info["boxes_clipped"] = clipped_frames
            info.update(variation)
            labels_file = out / f"{name}.json"
            labels_file.write_text(json.dumps(info, indent=1))
            made["views"].append(
                {
                    "viewpoint": name,
                    "azimuth_deg": azimuth,
                    "video": video,
                    "labels": labels_file.name,
                    "render_frames_per_second": info["render_frames_per_second"],
                    **({"camera": info["camera"]} if draws is not None else {}),
                }
            )
        made.update(
            {
                "frames": perf.frame_count,
                "fps": fps,
                "size": [int(size[0]), int(size[1])],
                "format": video_format,
                "seed": int(seed),
                "clips": perf.clips,
                "segments": base["segments"],
            }
        )
        made.update(variation)
        (out / "manifest.json").write_text(json.dumps(made, indent=1))
        return made
    finally:
        if handler is not None and handler in bpy.app.handlers.frame_change_pre:
            bpy.app.handlers.frame_change_pre.remove(handler)
        _remove(scene, collection, cam)


def _camera_draws(
    camera: str | CameraDraw | Sequence[CameraDraw], views: int
) -> list[CameraDraw] | None:
    """One CameraDraw per view, or None for the ``fit`` / ``track`` cameras."""
    if isinstance(camera, str):
        if camera not in ("fit", "track"):
            raise ValueError(f"camera mode must be 'fit' or 'track', got {camera!r}")
        return None
    if isinstance(camera, CameraDraw):
        return [camera] * views
    draws = list(camera)
    if len(draws) != views:
        raise ValueError(f"{len(draws)} camera draws for {views} views")
    return draws


def _point_radii(perf: Performance) -> np.ndarray:
    """Per point, the thickest capsule that ends there (0 for points without one)."""
    radii = np.zeros(perf.positions.shape[1])
    for s in perf.segments:
        radii[s.a] = max(radii[s.a], s.radius)
        radii[s.b] = max(radii[s.b], s.radius)
    return radii


def _render_plain(
    scene: bpy.types.Scene,
    out: Path,
    name: str,
    video_format: str,
    checks: list[int],
    fps: float,
    frames: int,
) -> tuple[str, list[str], float]:
    """Check stills, then the video straight from Workbench; (video, stills, seconds)."""
    # Stills go through one-frame animation renders: a still render re-runs the
    # frame handlers with a stale frame after a movie render (measured, bpy 5.0).
    _png_settings(scene)
    check_files = []
    for f in checks:
        scene.frame_start = scene.frame_end = f
        scene.render.filepath = str(out / "check" / f"{name}_####")
        bpy.ops.render.render(animation=True, scene=scene.name)
        check_files.append(f"check/{name}_{f:04d}.png")
    scene.frame_start, scene.frame_end = 0, frames - 1

    if video_format == "mp4":
        _movie_settings(scene, fps)
        prefix = out / f".{name}_render_"
        for old in out.glob(prefix.name + "*"):
            old.unlink()
        scene.render.filepath = str(prefix)
        video = f"{name}.mp4"
    else:
        frames_dir = out / name
        frames_dir.mkdir(exist_ok=True)
        for old in frames_dir.glob("*.png"):
            old.unlink()
        scene.render.filepath = str(frames_dir / "####")
        video = f"{name}/%04d.png"
    scene.frame_set(0)
    t0 = time.perf_counter()
    bpy.ops.render.render(animation=True, scene=scene.name)
    seconds = time.perf_counter() - t0
    if video_format == "mp4":
        produced = sorted(out.glob(prefix.name + "*"))
        if len(produced) != 1:
            raise RuntimeError(f"expected one movie for view {name}, found {produced}")
        produced[0].replace(out / video)
    return video, check_files, seconds


def _render_plate(
    scene: bpy.types.Scene, out: Path, name: str, objects: list[Any], frame: int
) -> str:
    """``<name>_plate.png``: frame ``frame`` with ``objects`` (the performer) hidden."""
    _png_settings(scene)
    hidden = [ob.hide_render for ob in objects]
    span = scene.frame_start, scene.frame_end
    try:
        for ob in objects:
            ob.hide_render = True
        scene.frame_start = scene.frame_end = frame
        scene.render.filepath = str(out / f".{name}_plate_####")
        bpy.ops.render.render(animation=True, scene=scene.name)
    finally:
        for ob, h in zip(objects, hidden, strict=True):
            ob.hide_render = h
        scene.frame_start, scene.frame_end = span
    made = out / f".{name}_plate_{frame:04d}.png"
    made.replace(out / f"{name}_plate.png")
    return f"{name}_plate.png"


def _render_with_effects(
    scene: bpy.types.Scene,
    out: Path,
    name: str,
    video_format: str,
    effects: Effects,
    checks: list[int],
    fps: float,
) -> tuple[str, list[str], float]:
    """Renders PNGs, applies ``effects`` in numpy, writes the video (H.264 at the effects'
    bit rate, or PNGs) and the check stills from the processed frames."""
    raw = out / f".{name}_raw"
    raw.mkdir(exist_ok=True)
    for old in raw.glob("*.png"):
        old.unlink()
    _png_settings(scene)
    scene.render.filepath = str(raw / "####")
    scene.frame_set(0)
    t0 = time.perf_counter()
    bpy.ops.render.render(animation=True, scene=scene.name)
    seconds = time.perf_counter() - t0
    paths = sorted(raw.glob("*.png"))
    frames = apply_effects(read_frames(paths), effects)
    for old in paths:
        old.unlink()
    check_files = [f"check/{name}_{f:04d}.png" for f in checks]
    write_frames(frames[checks], [out / c for c in check_files])
    if video_format == "mp4":
        write_frames(frames, [raw / f"{i:04d}.png" for i in range(len(frames))])
        video = f"{name}.mp4"
        encode_frames(raw, out / video, fps, effects.bitrate_kbps)
        for old in raw.glob("*.png"):
            old.unlink()
    else:
        frames_dir = out / name
        frames_dir.mkdir(exist_ok=True)
        for old in frames_dir.glob("*.png"):
            old.unlink()
        write_frames(frames, [frames_dir / f"{i:04d}.png" for i in range(len(frames))])
        video = f"{name}/%04d.png"
    raw.rmdir()
    return video, check_files, seconds


def _remove(scene: bpy.types.Scene, collection: bpy.types.Collection, cam: Any) -> None:
    meshes = [ob.data for ob in collection.objects if ob.type == "MESH"]
    materials = {m for mesh in meshes for m in mesh.materials if m is not None}
    images = {
        n.image
        for m in materials
        if m.node_tree is not None
        for n in m.node_tree.nodes
        if n.type == "TEX_IMAGE" and n.image is not None
    }
    cam_data = cam.data
    world = scene.world
    for ob in list(collection.objects):
        bpy.data.objects.remove(ob, do_unlink=True)
    for mesh in meshes:
        bpy.data.meshes.remove(mesh)
    for mat in materials:
        bpy.data.materials.remove(mat)
    for img in images:
        bpy.data.images.remove(img)
    bpy.data.cameras.remove(cam_data)
    bpy.data.collections.remove(collection)
    bpy.data.scenes.remove(scene)
    if world is not None:
        bpy.data.worlds.remove(world)
