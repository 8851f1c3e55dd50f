"""Viewpoints and camera placement (numpy only).

Azimuth is measured from the performer's front (the first clip starts facing -Y), turning
counterclockwise seen from above: ``front`` 0, ``left`` 90 (the camera stands at the
performer's left and sees their left side), ``back`` 180, ``right`` 270. It is fixed to the
start of the performance: a performer who turns later is seen from other sides.

``fit``: one still camera that sees every frame; it looks level (elevation 0 by default) at
the centre of the bounding box of the whole performance from the nearest distance at which
every joint, inflated by the thickest capsule, stays inside the frame with a margin.
``track``: the camera keeps that kind of distance for the body alone and follows the root
on the floor (a moving average of half a second), so the performer stays centred and large.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import augmg
import numpy as np

__all__ = ["CameraPath", "VIEWS", "parse_view", "place_camera"]

VIEWS = {"front": 0.0, "left": 90.0, "back": 180.0, "right": 270.0}

#: Sensor width of the camera, millimetres (Blender's default, full frame).
SENSOR_MM = 36.0
#: Share of the half-width and half-height of the picture kept free around the performer.
MARGIN = 0.08


def parse_view(view: str | float) -> tuple[str, float]:
    """(name, azimuth in degrees) from ``front``/``left``/``back``/``right``, a number, or
    ``az<number>``; numeric views are named ``az<degrees>``."""
    if isinstance(view, (int, float)):
        deg = float(view)
    else:
        key = str(view).strip().lower()
        if key in VIEWS:
            return key, VIEWS[key]
        try:
            deg = float(key[2:] if key.startswith("az") else key)
        except ValueError:
            raise ValueError(
                f"unknown view {view!r}: use front, left, right, back or an azimuth in degrees"
            ) from None
    deg %= 360.0
    return f"az{deg:g}", deg


@dataclass
class CameraPath:
    """Camera world matrices per frame (F, 4, 4) and the facts behind them."""

    matrices: np.ndarray
    lens_mm: float
    sensor_mm: float
    distance: float
    azimuth_deg: float
    elevation_deg: float
    mode: str

    def json(self) -> dict:
        return {
            "mode": self.mode,
            "lens_mm": self.lens_mm,
            "sensor_width_mm": self.sensor_mm,
            "distance_m": round(self.distance, 4),
            "azimuth_deg": self.azimuth_deg,
            "elevation_deg": self.elevation_deg,
            "first_location": [round(float(v), 4) for v in self.matrices[0, :3, 3]],
        }


def _smooth(track: np.ndarray, window: int) -> np.ndarray:
    if window <= 1 or len(track) < 2:
        return track
    pad = window // 2
    padded = np.concatenate([np.repeat(track[:1], pad, 0), track, np.repeat(track[-1:], pad, 0)])
    kernel = np.ones(window) / window
    return np.stack(
        [np.convolve(padded[:, k], kernel, mode="valid")[: len(track)] for k in range(3)], 1
    )


def place_camera(
    positions: np.ndarray,
    azimuth_deg: float,
    size: tuple[int, int],
    *,
    mode: str = "fit",
    lens_mm: float = 35.0,
    elevation_deg: float = 0.0,
    inflate: float = 0.1,
    fps: float = augmg.WORKING_FPS,
) -> CameraPath:
    """Camera matrices that keep ``positions`` (F, P, 3) in view (see the module doc)."""
    if mode not in ("fit", "track"):
        raise ValueError(f"camera mode must be 'fit' or 'track', got {mode!r}")
    a, e = math.radians(azimuth_deg), math.radians(elevation_deg)
    back = np.array([math.sin(a) * math.cos(e), -math.cos(a) * math.cos(e), math.sin(e)])
    fwd = -back
    right = np.cross(fwd, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, fwd)
    tan_h = (SENSOR_MM / 2) / lens_mm * (1 - MARGIN)
    tan_v = tan_h * size[1] / size[0]
    lo, hi = positions.reshape(-1, 3).min(0), positions.reshape(-1, 3).max(0)
    centre = (lo + hi) / 2
    if mode == "fit":
        centres = np.repeat(centre[None], len(positions), 0)
    else:
        root = positions[:, 0, :].copy()
        root[:, 2] = centre[2]
        centres = _smooth(root, max(1, int(round(fps / 2)) | 1))
    rel = positions - centres[:, None, :]
    x = np.abs(rel @ right) + inflate
    y = np.abs(rel @ up) + inflate
    z = rel @ back
    need = np.maximum(z + x / tan_h, z + y / tan_v)
    distance = float(max(need.max(), (z + inflate).max() + 0.1))
    m = np.zeros((len(positions), 4, 4))
    m[:, :3, 0] = right
    m[:, :3, 1] = up
    m[:, :3, 2] = back  # a Blender camera looks down its local -Z
    m[:, :3, 3] = centres + distance * back
    m[:, 3, 3] = 1.0
    return CameraPath(m, lens_mm, SENSOR_MM, distance, azimuth_deg, elevation_deg, mode)
