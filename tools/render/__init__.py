"""Labelled reference-video renderer: mocap clips -> mannequin videos + per-frame labels.

Headless use (the bpy module or ``blender --background``)::

    from tools.render import render_reference
    render_reference([("walk.bvh", "walk"), ("punch.bvh", "punch", (0, 40))],
                     "out/", views=["front", "left", 45])

or ``python -m tools.render --clip walk.bvh:walk --clip punch.bvh:punch:0:40 --out out/``
(from the repository root). ``performance`` and ``camera`` need only numpy and augmg;
``render``, ``mannequin`` and ``transcode`` (decode a movie with Blender's own FFmpeg, for when
the ``ffmpeg`` program is missing) need bpy. No add-on module is imported.
"""

from __future__ import annotations

from .camera import VIEWS, parse_view, place_camera
from .performance import Clip, Performance, as_clip, build_performance

__all__ = [
    "VIEWS",
    "Clip",
    "Performance",
    "as_clip",
    "build_performance",
    "load_movie_with_blender",
    "movie_to_frames",
    "parse_view",
    "place_camera",
    "render_reference",
]


def render_reference(*args, **kwargs):  # noqa: ANN002, ANN003
    """See :func:`tools.render.render.render_reference` (imports bpy on first use)."""
    from .render import render_reference as _render

    return _render(*args, **kwargs)


def movie_to_frames(*args, **kwargs):  # noqa: ANN002, ANN003
    """See :func:`tools.render.transcode.movie_to_frames` (Blender's own FFmpeg)."""
    from .transcode import movie_to_frames as _decode

    return _decode(*args, **kwargs)


def load_movie_with_blender(*args, **kwargs):  # noqa: ANN002, ANN003
    """See :func:`tools.render.transcode.load_movie_with_blender`."""
    from .transcode import load_movie_with_blender as _load

    return _load(*args, **kwargs)
