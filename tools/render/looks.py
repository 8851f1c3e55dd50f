"""Seeded visual variation for the renderer: body, clothes, stage, camera, post effects (numpy).

Every variation is a small dataclass drawn from a numpy ``Generator`` and serialisable with
``.json()``: :class:`Look` (body shape, clothing colours and pattern, face), :class:`Stage`
(floor, background, clutter, a second moving thing, the light), :class:`CameraDraw` (camera
mode, angles, lens, how tall the performer appears) and :class:`Effects` (sensor noise, blur,
H.264 bit rate). :func:`draw_variation` draws all of them from one seed.
:func:`shape_performance` applies a look's body shape to a performance's joints and capsules;
:func:`apply_effects` degrades finished frames. bpy code lives in ``stage`` and ``render``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from .performance import Performance

__all__ = [
    "SHAPES",
    "CameraDraw",
    "Effects",
    "Look",
    "Stage",
    "Variation",
    "apply_effects",
    "cloth_pixels",
    "draw_camera",
    "draw_effects",
    "draw_look",
    "draw_stage",
    "draw_variation",
    "floor_pixels",
    "gradient_pixels",
    "part_of_segments",
    "shape_performance",
]

Colour = tuple[float, float, float]

#: Body shapes: height range (m) and length / width factors relative to the mocap skeleton.
SHAPES: dict[str, dict[str, Any]] = {
    "average": {"height": (1.65, 1.85), "leg": 1.0, "arm": 1.0, "torso": 1.0, "head": 1.0,
                "torso_width": 1.0, "limb_width": 1.0},
    "slim": {"height": (1.65, 1.9), "leg": 1.03, "arm": 1.02, "torso": 1.0, "head": 0.95,
             "torso_width": 0.75, "limb_width": 0.75},
    "broad": {"height": (1.75, 1.95), "leg": 1.0, "arm": 1.05, "torso": 1.05, "head": 1.0,
              "torso_width": 1.35, "limb_width": 1.25},
    "heavy": {"height": (1.6, 1.85), "leg": 0.93, "arm": 0.97, "torso": 1.02, "head": 1.05,
              "torso_width": 1.7, "limb_width": 1.5},
    "child": {"height": (1.5, 1.6), "leg": 0.86, "arm": 0.9, "torso": 0.95, "head": 1.3,
              "torso_width": 0.9, "limb_width": 0.85},
    "long_legs": {"height": (1.7, 1.95), "leg": 1.15, "arm": 1.05, "torso": 0.93, "head": 0.95,
                  "torso_width": 0.9, "limb_width": 0.9},
    "stocky": {"height": (1.5, 1.7), "leg": 0.88, "arm": 0.92, "torso": 1.05, "head": 1.05,
               "torso_width": 1.3, "limb_width": 1.3},
}  # fmt: skip

_SHIRTS: list[Colour] = [
    (0.7, 0.1, 0.1), (0.1, 0.3, 0.7), (0.1, 0.5, 0.2), (0.8, 0.7, 0.1), (0.6, 0.2, 0.7),
    (0.9, 0.9, 0.9), (0.1, 0.1, 0.1), (0.9, 0.4, 0.1), (0.3, 0.6, 0.8), (0.5, 0.5, 0.5),
]  # fmt: skip
_TROUSERS: list[Colour] = [
    (0.1, 0.1, 0.15), (0.15, 0.2, 0.4), (0.35, 0.3, 0.2), (0.3, 0.3, 0.3), (0.55, 0.5, 0.4),
    (0.05, 0.05, 0.05), (0.2, 0.3, 0.2),
]  # fmt: skip
_SKINS: list[Colour] = [
    (0.95, 0.8, 0.7), (0.85, 0.65, 0.5), (0.65, 0.45, 0.3), (0.45, 0.3, 0.2), (0.3, 0.2, 0.13),
]  # fmt: skip
_HAIR: list[Colour] = [(0.1, 0.07, 0.05), (0.35, 0.2, 0.1), (0.85, 0.7, 0.4), (0.5, 0.5, 0.5)]


def _jitter(rng: np.random.Generator, colour: Colour, amount: float = 0.06) -> Colour:
    c = np.clip(np.asarray(colour) + rng.uniform(-amount, amount, 3), 0.0, 1.0)
    return (float(c[0]), float(c[1]), float(c[2]))


def _pick(rng: np.random.Generator, colours: list[Colour]) -> Colour:
    return _jitter(rng, colours[int(rng.integers(len(colours)))])


def _grey(rng: np.random.Generator, lo: float, hi: float, tint: float = 0.05) -> Colour:
    v = rng.uniform(lo, hi)
    return _jitter(rng, (v, v, v), tint)


def _rounded(value: Any) -> Any:
    if isinstance(value, float):
        return round(value, 4)
    if isinstance(value, (list, tuple)):
        return [_rounded(v) for v in value]
    if isinstance(value, dict):
        return {k: _rounded(v) for k, v in value.items()}
    return value


class _Json:
    def json(self) -> dict[str, Any]:
        """The fields as a JSON-ready dict (floats rounded to 4 places)."""
        return _rounded(dataclasses.asdict(self))  # type: ignore[call-overload]


@dataclass(frozen=True)
class Look(_Json):
    """A performer's body shape, clothes and head."""

    shape: str
    height_m: float
    leg: float
    arm: float
    torso: float
    head: float
    torso_width: float
    limb_width: float
    top: Colour
    trousers: Colour
    skin: Colour
    shoes: Colour
    hair: Colour | None
    sleeves: str  # "long" | "short"
    legwear: str  # "trousers" | "shorts"
    pattern: str | None  # None | "stripes" | "checks" | "noise" (on the top)
    pattern_colour: Colour
    pattern_scale: float  # stripes / checks per metre
    face: bool
    texture_seed: int

    @staticmethod
    def sample(seed: int) -> Look:
        """The look drawn from ``default_rng(seed)``."""
        return draw_look(np.random.default_rng(seed))


def draw_look(rng: np.random.Generator) -> Look:
    """A random :class:`Look` (shape factors jittered by a few per cent)."""
    name = list(SHAPES)[int(rng.integers(len(SHAPES)))]
    s = SHAPES[name]

    def f(key: str) -> float:
        return float(s[key] * rng.uniform(0.96, 1.04))

    pattern = [None, None, "stripes", "checks", "noise"][int(rng.integers(5))]
    return Look(
        shape=name,
        height_m=float(rng.uniform(*s["height"])),
        leg=f("leg"),
        arm=f("arm"),
        torso=f("torso"),
        head=f("head"),
        torso_width=f("torso_width"),
        limb_width=f("limb_width"),
        top=_pick(rng, _SHIRTS),
        trousers=_pick(rng, _TROUSERS),
        skin=_pick(rng, _SKINS),
        shoes=_grey(rng, 0.05, 0.9),
        hair=None if rng.random() < 0.2 else _pick(rng, _HAIR),
        sleeves="short" if rng.random() < 0.35 else "long",
        legwear="shorts" if rng.random() < 0.2 else "trousers",
        pattern=pattern,
        pattern_colour=_pick(rng, _SHIRTS),
        pattern_scale=float(rng.uniform(6.0, 14.0)),
        face=bool(rng.random() < 0.6),
        texture_seed=int(rng.integers(2**31)),
    )


@dataclass(frozen=True)
class Stage(_Json):
    """Floor, background, clutter, a second moving thing and the light."""

    floor: str  # "plain" | "checker" | "tiles" | "noise"
    floor_colours: tuple[Colour, Colour]
    floor_tile_m: float
    background: str  # "plain" | "gradient" | "cluttered"
    world: Colour
    wall_colours: tuple[Colour, Colour]  # bottom, top of the gradient
    #: ``{"shape": "box"|"cylinder", "angle_deg", "distance_m", "size_m": [x, y, z],
    #: "colour"}``: the distance is from the edge of the performance's floor area.
    clutter: list[dict[str, Any]] = field(default_factory=list)
    #: None or ``{"kind": "ball"|"person", "offset_m", "speed_mps", "heading_deg",
    #: "colour", "radius_m", "delay_s"}``
    extra: dict[str, Any] | None = None
    light_direction: tuple[float, float, float] = (0.5, 0.5, 0.7)
    shadows: bool = True
    shadow_intensity: float = 0.5
    exposure: float = 0.0
    texture_seed: int = 0


def _unit(v: np.ndarray) -> tuple[float, float, float]:
    v = v / np.linalg.norm(v)
    return (float(v[0]), float(v[1]), float(v[2]))


def draw_stage(rng: np.random.Generator) -> Stage:
    """A random :class:`Stage`."""
    floor = ["plain", "checker", "tiles", "noise"][int(rng.integers(4))]
    base = _grey(rng, 0.35, 0.8, 0.12)
    second = _jitter(rng, tuple(float(c) * rng.uniform(0.55, 0.85) for c in base), 0.04)
    background = ["plain", "gradient", "cluttered"][int(rng.integers(3))]
    clutter = []
    if background == "cluttered":
        for _ in range(int(rng.integers(4, 10))):
            clutter.append(
                {
                    "shape": "box" if rng.random() < 0.6 else "cylinder",
                    "angle_deg": float(rng.uniform(0, 360)),
                    "distance_m": float(rng.uniform(1.5, 6.0)),
                    "size_m": [float(rng.uniform(0.3, 1.5)) for _ in range(2)]
                    + [float(rng.uniform(0.3, 2.2))],
                    "colour": _pick(rng, _SHIRTS + _TROUSERS),
                }
            )
    extra = None
    if rng.random() < 0.35:
        kind = "ball" if rng.random() < 0.5 else "person"
        extra = {
            "kind": kind,
            "offset_m": float(rng.uniform(1.5, 4.0)) * (1 if rng.random() < 0.5 else -1),
            "speed_mps": float(rng.uniform(0.8, 3.0) if kind == "ball" else rng.uniform(0.6, 1.4)),
            "heading_deg": float(rng.uniform(0, 360)),
            "colour": _pick(rng, _SHIRTS),
            "radius_m": float(rng.uniform(0.1, 0.3)),
            "delay_s": float(rng.uniform(0.0, 2.0)),
        }
    elevation = rng.uniform(math.radians(25), math.radians(80))
    azimuth = rng.uniform(0, 2 * math.pi)
    light = np.array(
        [math.cos(azimuth) * math.cos(elevation), math.sin(azimuth) * math.cos(elevation),
         math.sin(elevation)]
    )  # fmt: skip
    return Stage(
        floor=floor,
        floor_colours=(base, second),
        floor_tile_m=float(rng.uniform(0.3, 1.2)),
        background=background,
        world=_grey(rng, 0.3, 0.9, 0.15),
        wall_colours=(_grey(rng, 0.3, 0.7, 0.1), _grey(rng, 0.6, 0.95, 0.1)),
        clutter=clutter,
        extra=extra,
        light_direction=_unit(light),
        shadows=bool(rng.random() < 0.85),
        shadow_intensity=float(rng.uniform(0.3, 0.8)),
        exposure=float(rng.uniform(-0.5, 0.4)),
        texture_seed=int(rng.integers(2**31)),
    )


#: Camera modes of :class:`CameraDraw` (``camera.place_varied_camera``).
CAMERA_MODES = ("still", "pan", "handheld")


@dataclass(frozen=True)
class CameraDraw(_Json):
    """How one view is filmed: mode, angles, lens and the performer's share of the height."""

    mode: str  # "still" | "pan" | "handheld"
    azimuth_offset_deg: float
    elevation_deg: float
    lens_mm: float
    height_fraction: float
    pan_seconds: float  # smoothing of the target a pan / hand-held camera follows
    shake_deg: float  # hand-held: rotation noise amplitude
    shake_hz: float
    noise_seed: int


def draw_camera(rng: np.random.Generator) -> CameraDraw:
    """A random :class:`CameraDraw`: elevation 0-30 deg, lens 24-85 mm, 20-90% height."""
    mode = CAMERA_MODES[int(rng.integers(len(CAMERA_MODES)))]
    return CameraDraw(
        mode=mode,
        azimuth_offset_deg=float(rng.uniform(-15, 15)),
        elevation_deg=float(rng.uniform(0, 30)),
        lens_mm=float(np.exp(rng.uniform(math.log(24), math.log(85)))),
        height_fraction=float(rng.uniform(0.2, 0.9)),
        pan_seconds=float(rng.uniform(1.0, 3.0)),
        shake_deg=float(rng.uniform(0.3, 1.5)) if mode == "handheld" else 0.0,
        shake_hz=float(rng.uniform(0.3, 1.5)),
        noise_seed=int(rng.integers(2**31)),
    )


@dataclass(frozen=True)
class Effects(_Json):
    """Degradations of the finished frames: gain, blur, sensor noise, H.264 bit rate."""

    gain: float
    blur: str  # "none" | "gaussian" | "motion"
    blur_sigma_px: float
    motion_px: float
    motion_angle_deg: float
    noise_sigma: float  # grey levels (0-255)
    bitrate_kbps: int
    noise_seed: int


def draw_effects(rng: np.random.Generator) -> Effects:
    """Random :class:`Effects` (phone-like: noise sigma 1-8, 150-600 kbit/s)."""
    return Effects(
        gain=float(rng.uniform(0.85, 1.15)),
        blur=["none", "gaussian", "motion"][int(rng.integers(3))],
        blur_sigma_px=float(rng.uniform(0.4, 1.0)),
        motion_px=float(rng.uniform(1.0, 3.0)),
        motion_angle_deg=float(rng.uniform(0, 180)),
        noise_sigma=float(rng.uniform(1.0, 8.0)),
        bitrate_kbps=int(rng.integers(150, 601)),
        noise_seed=int(rng.integers(2**31)),
    )


@dataclass(frozen=True)
class Variation:
    """Everything drawn from one seed: the look, the stage, one camera per view, effects."""

    seed: int
    look: Look
    stage: Stage
    cameras: list[CameraDraw]
    effects: Effects

    def json(self) -> dict[str, Any]:
        return {
            "seed": self.seed,
            "look": self.look.json(),
            "stage": self.stage.json(),
            "cameras": [c.json() for c in self.cameras],
            "effects": self.effects.json(),
        }


def draw_variation(seed: int, views: int) -> Variation:
    """Look, stage, ``views`` cameras and effects from ``default_rng(seed)``, in that order."""
    rng = np.random.default_rng(seed)
    look = draw_look(rng)
    stage = draw_stage(rng)
    cameras = [draw_camera(rng) for _ in range(views)]
    return Variation(int(seed), look, stage, cameras, draw_effects(rng))


def _kinds(perf: Performance) -> list[str]:
    """The limb kind of every point: that of the segment ending there, else its parent's."""
    ending = {s.b: s.kind for s in perf.segments}
    kinds: list[str] = []
    for p, q in enumerate(perf.parents):
        kinds.append(ending.get(p, kinds[q] if 0 <= q < p else "torso"))
    return kinds


def shape_performance(perf: Performance, look: Look) -> Performance:
    """``perf`` with the look's body: every bone (point minus parent) scaled by its limb's
    length factor, the whole body then scaled about the origin so that frame 0 is
    ``look.height_m / perf.height`` times as tall as before, each frame lifted so its
    lowest point stays where it was, and the capsule radii scaled by the width factors."""
    if len(perf.parents) != perf.positions.shape[1]:
        raise ValueError("the performance has no parents per point (build it with this version)")
    factor = {
        "torso": look.torso, "neck": look.torso, "head": look.head, "arm": look.arm,
        "leg": look.leg,
    }  # fmt: skip
    kinds = _kinds(perf)
    pos = perf.positions
    out = np.empty_like(pos)
    for p, q in enumerate(perf.parents):
        if q < 0:
            out[:, p] = pos[:, p]
        else:
            out[:, p] = out[:, q] + factor[kinds[p]] * (pos[:, p] - pos[:, q])
    lowest = pos[..., 2].min(axis=1)
    out[..., 2] += (lowest - out[..., 2].min(axis=1))[:, None]
    extent = np.ptp(pos[0, :, 2]) / max(float(np.ptp(out[0, :, 2])), 1e-9)
    scale = look.height_m / perf.height * extent
    out *= scale
    width = {
        "torso": look.torso_width, "neck": look.limb_width, "head": look.head,
        "arm": look.limb_width, "leg": look.limb_width,
    }  # fmt: skip
    segments = [
        dataclasses.replace(s, radius=s.radius * scale * width[s.kind]) for s in perf.segments
    ]
    return dataclasses.replace(perf, positions=out, segments=segments, height=look.height_m)


def part_of_segments(perf: Performance, look: Look) -> list[str]:
    """What each segment wears: ``top``, ``trousers``, ``skin``, ``shoes`` or ``head``, from
    its limb and how far down the limb it ends (frame 0 bone lengths, shares of the height)."""
    kinds = _kinds(perf)
    pos = perf.positions[0]
    along = np.zeros(len(kinds))  # distance from the start of the point's limb chain
    for p, q in enumerate(perf.parents):
        if q >= 0 and kinds[p] in ("arm", "leg"):
            hop = float(np.linalg.norm(pos[p] - pos[q]))
            along[p] = hop + (along[q] if kinds[q] == kinds[p] else 0.0)
    h = perf.height
    parts = []
    for s in perf.segments:
        end = along[s.b] / h
        if s.kind == "head":
            parts.append("head")
        elif s.kind == "neck":
            parts.append("skin")
        elif s.kind == "arm":
            sleeve = 0.24 if look.sleeves == "long" else 0.14
            parts.append("top" if along[s.a] / h < sleeve and end < sleeve + 0.12 else "skin")
        elif s.kind == "leg":
            if end > 0.5:
                parts.append("shoes")
            else:
                parts.append("trousers" if look.legwear == "trousers" or end < 0.3 else "skin")
        else:
            parts.append("top")
    return parts


def _gauss_kernel(sigma: float) -> np.ndarray:
    r = max(1, int(math.ceil(3 * sigma)))
    x = np.arange(-r, r + 1, dtype=np.float64)
    k = np.exp(-0.5 * (x / sigma) ** 2)
    return k / k.sum()


def _convolve_axis(frames: np.ndarray, kernel: np.ndarray, axis: int) -> np.ndarray:
    r = len(kernel) // 2
    pad = [(0, 0)] * frames.ndim
    pad[axis] = (r, r)
    padded = np.pad(frames, pad, mode="edge")
    out = np.zeros_like(frames)
    n = frames.shape[axis]
    for i, w in enumerate(kernel):
        out += w * np.take(padded, np.arange(i, i + n), axis=axis)
    return out


def _motion_blur(frames: np.ndarray, length: float, angle_deg: float) -> np.ndarray:
    steps = max(2, int(math.ceil(length)) + 1)
    a = math.radians(angle_deg)
    out = np.zeros_like(frames)
    h, w = frames.shape[1:3]
    ys, xs = np.mgrid[0:h, 0:w]
    for t in np.linspace(-length / 2, length / 2, steps):
        dy, dx = int(round(t * math.sin(a))), int(round(t * math.cos(a)))
        out += frames[:, np.clip(ys + dy, 0, h - 1), np.clip(xs + dx, 0, w - 1)]
    return out / steps


def apply_effects(frames: np.ndarray, effects: Effects) -> np.ndarray:
    """Gain, blur and Gaussian sensor noise on uint8 frames (F, H, W, C); uint8 back (the
    H.264 compression is the encoder's job)."""
    x = frames.astype(np.float64) * effects.gain
    if effects.blur == "gaussian":
        k = _gauss_kernel(effects.blur_sigma_px)
        x = _convolve_axis(_convolve_axis(x, k, 1), k, 2)
    elif effects.blur == "motion":
        x = _motion_blur(x, effects.motion_px, effects.motion_angle_deg)
    rng = np.random.default_rng(effects.noise_seed)
    x += rng.normal(0.0, effects.noise_sigma, x.shape)
    return np.clip(np.rint(x), 0, 255).astype(np.uint8)


def _value_noise(rng: np.random.Generator, size: int, cells: int) -> np.ndarray:
    """Smooth tileable noise in [0, 1], (size, size): bilinear random lattice values."""
    lattice = rng.random((cells, cells))
    t = np.arange(size) * cells / size
    i0 = t.astype(int)
    w = t - i0
    i1 = (i0 + 1) % cells
    rows = lattice[i0] * (1 - w)[:, None] + lattice[i1] * w[:, None]
    return rows[:, i0] * (1 - w)[None] + rows[:, i1] * w[None]


def floor_pixels(stage: Stage, size: int = 64) -> np.ndarray | None:
    """The floor texture tile (size, size, 3) in [0, 1], covering 2 x 2 tiles (``checker``,
    ``tiles``) or 4 x 4 tiles' worth of noise (``noise``); None for a plain floor."""
    a, b = (np.asarray(c) for c in stage.floor_colours)
    idx = np.arange(size) * 2 // size
    if stage.floor == "plain":
        return None
    if stage.floor == "checker":
        mix = ((idx[:, None] + idx[None]) % 2).astype(np.float64)
    elif stage.floor == "tiles":
        edge = np.arange(size) % (size // 2)
        line = (edge < 2)[:, None] | (edge < 2)[None]
        mix = line.astype(np.float64)
    else:
        rng = np.random.default_rng(stage.texture_seed)
        mix = 0.6 * _value_noise(rng, size, 8) + 0.4 * rng.random((size, size))
    return a * (1 - mix[..., None]) + b * mix[..., None]


def gradient_pixels(stage: Stage, size: int = 64) -> np.ndarray:
    """The wall gradient (size, 1, 3), bottom row first, bottom colour to top colour."""
    t = np.linspace(0.0, 1.0, size)[:, None, None] ** 0.7
    lo, hi = (np.asarray(c) for c in stage.wall_colours)
    return lo * (1 - t) + hi * t


def cloth_pixels(look: Look, colour: Colour, size: int = 32) -> np.ndarray:
    """One period of the look's pattern (size, size, 3) over ``colour`` (plain if none)."""
    base = np.asarray(colour)
    other = np.asarray(look.pattern_colour)
    half = (np.arange(size) < size // 2).astype(np.float64)
    if look.pattern == "stripes":
        mix = np.repeat(half[:, None], size, 1)
    elif look.pattern == "checks":
        mix = np.abs(half[:, None] - half[None])
    elif look.pattern == "noise":
        mix = _value_noise(np.random.default_rng(look.texture_seed), size, 4) > 0.55
    else:
        mix = np.zeros((size, size))
    mix = np.asarray(mix, dtype=np.float64)[..., None]
    return base * (1 - mix) + other * mix
