"""Decode a movie with Blender's own FFmpeg (sequencer render) into a PNG sequence.

The wheel that ships inside the extension decodes containers with the ``ffmpeg`` program;
where that is missing (a Blender install without FFmpeg on ``PATH``) this route uses the
FFmpeg built into Blender instead: a throw-away scene with one movie strip renders every
frame, at the movie's own rate, to gray PNGs at the working size (letterboxed with
``fit="letterbox"``, Blender's "Fit"; or stretched), which ``augmg.load_video`` reads as an
image sequence and resamples by nearest timestamp like any video.

The other way round, :func:`encode_frames` writes a PNG sequence to H.264 at a set bit rate
through the sequencer (an image strip), and :func:`read_frames` / :func:`write_frames` move
RGB frames between PNG files and numpy, all without the ``ffmpeg`` program.
"""

from __future__ import annotations

import json
import os
from fractions import Fraction
from pathlib import Path
from typing import Any

import augmg
import bpy
import numpy as np

__all__ = ["encode_frames", "load_movie_with_blender", "movie_to_frames", "read_frames",
           "write_frames"]  # fmt: skip

_FITS = {"letterbox": "FIT", "stretch": "STRETCH"}


def movie_to_frames(
    movie: str | os.PathLike[str],
    out_dir: str | os.PathLike[str],
    size: tuple[int, int] = augmg.WORKING_SIZE,
    fit: str = "letterbox",
) -> dict[str, Any]:
    """Every frame of ``movie`` as ``out_dir/0000.png ...`` (gray, ``size``); returns and
    writes ``out_dir/frames.json``: ``{"fps", "frames", "source", "size", "fit"}``."""
    if fit not in _FITS:
        raise ValueError(f"fit must be 'letterbox' or 'stretch', got {fit!r}")
    src = Path(os.fspath(movie)).resolve()
    if not src.is_file():
        raise FileNotFoundError(f"{src}: no such movie")
    out = Path(os.fspath(out_dir)).resolve()
    out.mkdir(parents=True, exist_ok=True)
    for old in out.glob("*.png"):
        old.unlink()
    scene = bpy.data.scenes.new("AugMG movie decode")
    try:
        r = scene.render
        r.resolution_x, r.resolution_y = int(size[0]), int(size[1])
        r.resolution_percentage = 100
        # The strip is fitted to the render size it is created with: set that first.
        editor = scene.sequence_editor_create()
        strips = editor.strips if hasattr(editor, "strips") else editor.sequences
        strip = strips.new_movie("movie", str(src), 1, 0, fit_method=_FITS[fit])
        frames = int(strip.frame_final_duration)
        fps = float(strip.fps)
        if frames <= 0 or fps <= 0:
            raise ValueError(f"{src}: Blender cannot read this movie (frame 0)")
        frac = Fraction(fps).limit_denominator(1001)
        r.fps, r.fps_base = frac.numerator, frac.numerator / fps
        r.use_sequencer = True
        ims = r.image_settings
        if hasattr(ims, "media_type"):
            ims.media_type = "IMAGE"
        ims.file_format = "PNG"
        ims.color_mode = "BW"
        scene.view_settings.view_transform = "Standard"
        scene.frame_start, scene.frame_end = 0, frames - 1
        r.filepath = str(out / "####")
        bpy.ops.render.render(animation=True, scene=scene.name)
    finally:
        bpy.data.scenes.remove(scene)
    info = {
        "fps": fps,
        "frames": frames,
        "source": str(src),
        "size": [int(size[0]), int(size[1])],
        "fit": fit,
    }
    (out / "frames.json").write_text(json.dumps(info, indent=1))
    return info


def load_movie_with_blender(
    movie: str | os.PathLike[str],
    out_dir: str | os.PathLike[str],
    size: tuple[int, int] = augmg.WORKING_SIZE,
    fps: float | None = augmg.WORKING_FPS,
    fit: str = "letterbox",
) -> Any:
    """``augmg.load_video`` of a movie decoded by Blender (see :func:`movie_to_frames`)."""
    info = movie_to_frames(movie, out_dir, size, fit)
    return augmg.load_video(out_dir, size=size, fps=fps, sequence_fps=info["fps"])


def read_frames(paths: list[Path]) -> np.ndarray:
    """RGB PNG files -> uint8 (F, H, W, 3), row 0 at the top."""
    out = []
    for path in paths:
        img = bpy.data.images.load(str(path))
        try:
            w, h = img.size
            px = np.empty(w * h * 4, dtype=np.float32)
            img.pixels.foreach_get(px)
        finally:
            bpy.data.images.remove(img)
        out.append(np.rint(px.reshape(h, w, 4)[::-1, :, :3] * 255).astype(np.uint8))
    return np.stack(out)


def write_frames(frames: np.ndarray, paths: list[Path]) -> None:
    """uint8 (F, H, W, 3) frames to RGB PNG files, one per path."""
    if len(frames) != len(paths):
        raise ValueError(f"{len(frames)} frames for {len(paths)} files")
    if not paths:
        return
    h, w = frames.shape[1:3]
    img = bpy.data.images.new("AugMG frame", w, h)
    try:
        px = np.ones((h, w, 4), dtype=np.float32)
        for frame, path in zip(frames, paths, strict=True):
            px[..., :3] = frame[::-1] / 255.0
            img.pixels.foreach_set(px.ravel())
            img.filepath_raw = str(path)
            img.file_format = "PNG"
            img.save()
    finally:
        bpy.data.images.remove(img)


def encode_frames(
    frames_dir: str | os.PathLike[str],
    movie: str | os.PathLike[str],
    fps: float,
    bitrate_kbps: int,
) -> None:
    """``frames_dir/*.png`` (sorted, one size) -> ``movie``: MP4/H.264 at ``bitrate_kbps``
    (constant bit rate, no CRF), encoded by Blender's FFmpeg through the sequencer."""
    src = Path(os.fspath(frames_dir)).resolve()
    files = sorted(p.name for p in src.glob("*.png"))
    if not files:
        raise ValueError(f"{src}: no PNG frames to encode")
    dst = Path(os.fspath(movie)).resolve()
    first = bpy.data.images.load(str(src / files[0]))
    width, height = first.size
    bpy.data.images.remove(first)
    scene = bpy.data.scenes.new("AugMG encode")
    prefix = dst.parent / f".{dst.stem}_encode_"
    try:
        r = scene.render
        r.resolution_x, r.resolution_y = int(width), int(height)
        r.resolution_percentage = 100
        frac = Fraction(fps).limit_denominator(1001)
        r.fps, r.fps_base = frac.numerator, frac.numerator / fps
        editor = scene.sequence_editor_create()
        strips = editor.strips if hasattr(editor, "strips") else editor.sequences
        strip = strips.new_image("frames", str(src / files[0]), 1, 1, fit_method="STRETCH")
        for name in files[1:]:
            strip.elements.append(name)
        r.use_sequencer = True
        scene.view_settings.view_transform = "Standard"
        scene.frame_start, scene.frame_end = 1, len(files)
        ims = r.image_settings
        if hasattr(ims, "media_type"):
            ims.media_type = "VIDEO"
        ims.file_format = "FFMPEG"
        ims.color_mode = "RGB"
        ff = r.ffmpeg
        ff.format = "MPEG4"
        ff.codec = "H264"
        ff.constant_rate_factor = "NONE"
        ff.video_bitrate = int(bitrate_kbps)
        ff.minrate = 0
        ff.maxrate = int(bitrate_kbps) * 2
        ff.buffersize = int(bitrate_kbps) * 2
        ff.ffmpeg_preset = "GOOD"
        ff.gopsize = max(1, int(round(fps)) * 2)
        ff.audio_codec = "NONE"
        for old in dst.parent.glob(prefix.name + "*"):
            old.unlink()
        r.filepath = str(prefix)
        bpy.ops.render.render(animation=True, scene=scene.name)
    finally:
        bpy.data.scenes.remove(scene)
    produced = sorted(dst.parent.glob(prefix.name + "*"))
    if len(produced) != 1:
        raise RuntimeError(f"expected one movie from {src}, found {produced}")
    produced[0].replace(dst)
