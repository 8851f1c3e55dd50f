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

:func:`place_varied_camera` films like a person with a camera (``looks.CameraDraw``): ``still``
stands and looks at the middle of the performance (far enough to see all of it, and at least
as far as the drawn height share asks), ``pan`` turns after the performer
(a moving average of ``pan_seconds``) while the operator walks after them (a moving average
of ``WALK_SECONDS``, stepping back when they come nearer), ``handheld`` pans with smooth
rotation noise. A still camera films shots (cuts between them) of one to ``SHOT_SECONDS``
seconds, each ending before the performer would shrink below the drawn size by
``SHOT_SLACK``, so a long performance does not shrink them to a few pixels. The distance makes the
performer ``height_fraction`` of the picture height (where they come closest, for a still
shot). :func:`project_boxes` gives the performer's pixel box per frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import augmg
import numpy as np

__all__ = [
    "CameraPath",
    "VIEWS",
    "parse_view",
    "place_camera",
    "place_varied_camera",
    "project_boxes",
    "project_points",
]

VIEWS = {"front": 0.0, "left": 90.0, "back": 180.0, "right": 270.0}

#: Sensor width of the camera, millimetres (Blender's default, full frame).
SENSOR_MM = 36.0
#: Share of the half-width and half-height of the picture kept free around the performer.
MARGIN = 0.08
#: Longest shot of a still camera (a cut to a new stand follows).
SHOT_SECONDS = 8.0
#: A still shot ends before its stand would be this many times the drawn depth away.
SHOT_SLACK = 1.25
#: How long the operator of a pan or hand-held camera takes to walk after the performer.
WALK_SECONDS = 2.0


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
    extra: dict[str, Any] = field(default_factory=dict)  # facts of the varied modes

    def json(self) -> dict:
        return self.extra | {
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
        [
            np.convolve(padded[:, k], kernel, mode="valid")[: len(track)]
            for k in range(track.shape[1])
        ],
        1,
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
    right, up, back = _axes(azimuth_deg, elevation_deg)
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
    distance = _fit_distance(positions, centres, (right, up, back), tan_h, tan_v, inflate)
    m = np.zeros((len(positions), 4, 4))
    m[:, :3, 0] = right
    m[:, :3, 1] = up
    m[:, :3, 2] = back  # a Blender camera looks down its local -Z
    m[:, :3, 3] = centres + distance * back
    m[:, 3, 3] = 1.0
    return CameraPath(m, lens_mm, SENSOR_MM, distance, azimuth_deg, elevation_deg, mode)


def _axes(azimuth_deg: float, elevation_deg: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Camera right, up and back (away from the scene) for an azimuth and elevation."""
    a, e = math.radians(azimuth_deg), math.radians(elevation_deg)
    back = np.array([math.sin(a) * math.cos(e), -math.cos(a) * math.cos(e), math.sin(e)])
    fwd = -back
    right = np.cross(fwd, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, fwd)
    return right, up, back


def _fit_distance(
    positions: np.ndarray,
    centres: np.ndarray,
    axes: tuple[np.ndarray, np.ndarray, np.ndarray],
    tan_h: float,
    tan_v: float,
    inflate: float,
) -> float:
    """Nearest distance behind ``centres`` (along back) from which every point is in view."""
    right, up, back = axes
    rel = positions - centres[:, None, :]
    x = np.abs(rel @ right) + inflate
    y = np.abs(rel @ up) + inflate
    z = rel @ back
    need = np.maximum(z + x / tan_h, z + y / tan_v)
    return float(max(need.max(), (z + inflate).max() + 0.1))


def _look_at(location: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """(F, 3, 3) rotations (columns right, up, back) looking from ``location`` at targets."""
    fwd = targets - location
    fwd /= np.linalg.norm(fwd, axis=1, keepdims=True)
    right = np.cross(fwd, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right, axis=1, keepdims=True)
    up = np.cross(right, fwd)
    return np.stack([right, up, -fwd], axis=2)


def _shake(frames: int, fps: float, amplitude_deg: float, hz: float, seed: int) -> np.ndarray:
    """Smooth rotation noise (F, 3) in radians: three sines per axis around ``hz``."""
    rng = np.random.default_rng(seed)
    t = np.arange(frames) / fps
    freq = hz * rng.uniform(0.5, 1.6, (3, 3))
    phase = rng.uniform(0, 2 * math.pi, (3, 3))
    waves = np.sin(2 * math.pi * freq[None] * t[:, None, None] + phase[None]).sum(axis=2)
    return math.radians(amplitude_deg) * waves / math.sqrt(3 / 2)


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    x, y, z = axis
    c, s = math.cos(angle), math.sin(angle)
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.eye(3) + s * k + (1 - c) * (k @ k)


def place_varied_camera(
    positions: np.ndarray,
    azimuth_deg: float,
    size: tuple[int, int],
    draw: Any,
    *,
    height: float,
    inflate: float = 0.1,
    fps: float = augmg.WORKING_FPS,
) -> CameraPath:
    """Camera matrices for a ``looks.CameraDraw`` (``draw``; see the module doc) filming
    ``positions`` (F, P, 3) of a performer ``height`` metres tall from ``azimuth_deg`` (plus
    the drawn offset)."""
    if draw.mode not in ("still", "pan", "handheld"):
        raise ValueError(f"varied camera mode must be still, pan or handheld, got {draw.mode!r}")
    azimuth = float((azimuth_deg + draw.azimuth_offset_deg) % 360.0)
    right, up, back = _axes(azimuth, draw.elevation_deg)
    tan_h = (SENSOR_MM / 2) / draw.lens_mm
    tan_v = tan_h * size[1] / size[0]
    # Depth at which ``height`` spans the drawn share of the picture height.
    depth = height / (draw.height_fraction * 2 * tan_v)
    frames = len(positions)
    mid = positions[:, 0, :].copy()
    mid[:, 2] = (positions[..., 2].max(axis=1) + positions[..., 2].min(axis=1)) / 2
    if draw.mode == "still":
        # Shots from stands that see all of them: each lasts at least a second and grows
        # (to at most SHOT_SECONDS) while the performer stays near the drawn size.
        fit_tans = (tan_h * (1 - MARGIN), tan_v * (1 - MARGIN))

        def stand(a: int, b: int) -> tuple[np.ndarray, float]:
            part = positions[a:b]
            lo, hi = part.reshape(-1, 3).min(0), part.reshape(-1, 3).max(0)
            centre = (lo + hi) / 2
            aims = np.repeat(centre[None], b - a, 0)
            fit = _fit_distance(part, aims, (right, up, back), *fit_tans, inflate)
            return centre, max(depth, fit)

        longest = max(1, int(round(SHOT_SECONDS * fps)))
        shortest, step = max(1, int(round(fps))), max(1, int(round(fps / 4)))
        targets = np.empty((frames, 3))
        location = np.empty((frames, 3))
        distances = []
        a = 0
        while a < frames:
            b = min(frames, a + shortest)
            while (
                b < frames
                and b - a < longest
                and stand(a, min(frames, b + step))[1] <= (SHOT_SLACK * depth)
            ):
                b = min(frames, b + step)
            centre, away = stand(a, b)
            targets[a:b] = centre
            location[a:b] = centre + away * back
            distances.append(away)
            a = b
        distance = float(np.median(distances))
    else:
        targets = _smooth(mid, max(1, int(round(draw.pan_seconds * fps)) | 1))
        # The operator walks after the performer (a moving average of WALK_SECONDS) and
        # steps back when they come nearer than the drawn depth.
        stand = _smooth(targets, max(1, int(round(WALK_SECONDS * fps)) | 1))
        ahead = np.maximum(0.0, (targets - stand) @ back)
        steps = _smooth(ahead[:, None], max(1, int(round(fps)) | 1))[:, 0]
        away = depth + np.maximum(ahead, steps)
        location = stand + away[:, None] * back
        distance = float(np.median(away))
    rot = _look_at(location, targets)
    if draw.mode == "handheld":
        noise = _shake(frames, fps, draw.shake_deg, draw.shake_hz, draw.noise_seed)
        for f in range(frames):
            r = rot[f]
            for k in range(3):  # pitch about right, yaw about up, roll about back
                r = _rotation(r[:, k], noise[f, k]) @ r
            rot[f] = r
    m = np.zeros((frames, 4, 4))
    m[:, :3, :3] = rot
    m[:, :3, 3] = location
    m[:, 3, 3] = 1.0
    extra = {"height_fraction": round(draw.height_fraction, 4), "draw": draw.json()}
    return CameraPath(
        m, draw.lens_mm, SENSOR_MM, distance, azimuth, draw.elevation_deg, draw.mode, extra
    )


def project_points(
    positions: np.ndarray, path: CameraPath, size: tuple[int, int]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pixel coordinates ``u`` (right), ``v`` (down) and depth in metres, each (F, P), of
    points (F, P, 3) seen by ``path`` (horizontal sensor fit, pixel centres at +0.5)."""
    width, height = size
    f_px = path.lens_mm / path.sensor_mm * width
    rot = path.matrices[:, :3, :3]
    rel = positions - path.matrices[:, None, :3, 3]
    cam = np.einsum("fpk,fkj->fpj", rel, rot)  # camera coordinates (x right, y up, z back)
    depth = np.maximum(-cam[..., 2], 1e-6)
    u = width / 2 + f_px * cam[..., 0] / depth
    v = height / 2 - f_px * cam[..., 1] / depth
    return u, v, depth


def project_boxes(
    positions: np.ndarray,
    radii: np.ndarray,
    path: CameraPath,
    size: tuple[int, int],
) -> np.ndarray:
    """Pixel boxes ``[x0, y0, x1, y1]`` per frame (F, 4) of points (F, P, 3) inflated by
    their radii (P,), seen by ``path`` (not clipped)."""
    u, v, depth = project_points(positions, path, size)
    r = path.lens_mm / path.sensor_mm * size[0] * radii[None, :] / depth
    return np.stack([(u - r).min(1), (v - r).min(1), (u + r).max(1), (v + r).max(1)], axis=1)
