"""Decode a movie with Blender's own FFmpeg (sequencer render) into a PNG sequence.

The wheel that ships inside the extension decodes containers with the ``ffmpeg`` program;
where that is missing (a Blender install without FFmpeg on ``PATH``) this route uses the
FFmpeg built into Blender instead: a throw-away scene with one movie strip renders every
frame, at the movie's own rate, to gray PNGs at the working size (letterboxed with
``fit="letterbox"``, Blender's "Fit"; or stretched), which ``augmg.load_video`` reads as an
image sequence and resamples by nearest timestamp like any video.
"""

from __future__ import annotations

import json
import os
from fractions import Fraction
from pathlib import Path
from typing import Any

import augmg
import bpy

__all__ = ["load_movie_with_blender", "movie_to_frames"]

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
