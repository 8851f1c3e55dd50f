"""Pictures of results, drawn on numpy with the built-in font and written as PNG:

- ``matrices_png``: row-share heat maps side by side, e.g. the learned action transitions
  beside the recogniser's confusion.
- ``graph_png``: a motion graph: each clip a row of frames coloured by label, transitions as
  grey arcs between rows, a walk's path drawn over them (the frames it plays, the jumps it
  takes in red).
- ``contact_sheet_png``: frames of a generated motion in a grid, each captioned, above the
  motion's action timeline with a tick where each frame lies.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import numpy.typing as npt

from augmg.images import (
    PAD,
    Image,
    PathLike,
    draw_text,
    matrix_image,
    text_width,
    write_png,
)

# Tableau 10: distinct, colour-blind-aware category colours (one per action label).
PALETTE = np.array(
    [[int(c[i : i + 2], 16) for i in (0, 2, 4)] for c in
     "4e79a7 f28e2b e15759 76b7b2 59a14f edc948 b07aa1 ff9da7 9c755f bab0ac".split()],
    np.uint8,
)  # fmt: skip
BLACK, WHITE, GREY, RED = (0, 0, 0), (255, 255, 255), (200, 200, 200), (200, 30, 30)


def label_colors(labels: Sequence[str]) -> dict[str, npt.NDArray[np.uint8]]:
    """A colour per distinct label, in sorted label order (the same action, the same colour
    in every picture)."""
    return {name: PALETTE[k % len(PALETTE)] for k, name in enumerate(sorted(set(labels)))}


def _legend(img: Image, x: int, y: int, colors: dict[str, npt.NDArray[np.uint8]]) -> None:
    for name, rgb in colors.items():
        img[y : y + 7, x : x + 7] = rgb
        draw_text(img, x + 10, y, name, BLACK)
        x += 10 + text_width(name) + 2 * PAD


def _legend_width(colors: dict[str, npt.NDArray[np.uint8]]) -> int:
    return sum(10 + text_width(n) + 2 * PAD for n in colors)


def matrices_png(
    path: PathLike,
    panels: Sequence[tuple[str, npt.ArrayLike, Sequence[str], str]],
    *,
    cell: int = 40,
) -> Path:
    """Heat maps side by side, each ``(title, matrix, labels, footer)``: rows normalised to
    shares (a row of zeros stays white), drawn as :func:`augmg.images.matrix_image`."""
    if not panels:
        raise ValueError("matrices_png needs at least one panel")
    images = []
    for title, matrix, labels, footer in panels:
        m = np.asarray(matrix, dtype=float)
        if m.ndim != 2 or m.shape[0] != m.shape[1] or m.shape[0] != len(labels) or m.size == 0:
            raise ValueError(f"{title}: a square matrix with one label per row, got {m.shape}")
        if not np.isfinite(m).all() or (m < 0).any():
            raise ValueError(f"{title}: entries must be finite and >= 0")
        totals = m.sum(axis=1, keepdims=True)
        share = np.divide(m, totals, out=np.zeros_like(m), where=totals > 0)
        images.append(matrix_image(share, labels, title, footer, cell=cell))
    height = max(i.shape[0] for i in images)
    width = sum(i.shape[1] for i in images) + PAD * (len(images) - 1)
    out = np.full((height, width, 3), 255, np.uint8)
    x = 0
    for i in images:
        out[: i.shape[0], x : x + i.shape[1]] = i
        x += i.shape[1] + PAD
    return write_png(path, out)


def _dots(
    img: Image, xs: npt.NDArray[np.float64], ys: npt.NDArray[np.float64], rgb, r: int
) -> None:
    """Square dots of half-size ``r`` at the points (clipped)."""
    h, w = img.shape[:2]
    for dx in range(-r, r + 1):
        for dy in range(-r, r + 1):
            x = np.rint(xs).astype(int) + dx
            y = np.rint(ys).astype(int) + dy
            keep = (x >= 0) & (x < w) & (y >= 0) & (y < h)
            img[y[keep], x[keep]] = rgb


def _arc(
    img: Image, a: tuple[float, float], b: tuple[float, float], rgb, r: int, lift: float
) -> None:
    """A quadratic curve from ``a`` to ``b`` bulging ``lift`` px upwards (and to the right
    when the ends lie on different rows)."""
    (xa, ya), (xb, yb) = a, b
    cx = (xa + xb) / 2 + 0.35 * abs(ya - yb)
    cy = min(ya, yb) - lift
    n = int(max(abs(xb - xa), abs(yb - ya), lift) * 1.5) + 8
    t = np.linspace(0.0, 1.0, n)
    xs = (1 - t) ** 2 * xa + 2 * (1 - t) * t * cx + t**2 * xb
    ys = (1 - t) ** 2 * ya + 2 * (1 - t) * t * cy + t**2 * yb
    _dots(img, xs, ys, rgb, r)


def graph_png(
    path: PathLike,
    clips: Sequence[tuple[str, Sequence[str]]],
    transitions: Sequence[tuple[int, int, int, int]],
    walk: Sequence[tuple[int, int]] = (),
    *,
    title: str | None = None,
    width: int = 1000,
) -> Path:
    """A motion graph: ``clips`` as ``(name, per-frame labels)`` rows, ``transitions`` as
    ``(clip_a, frame_a, clip_b, frame_b)`` arcs and the ``walk``'s ``(clip, frame)`` per
    output frame over them: the frames it plays outlined in black, its jumps (to another clip,
    or back or ahead within one) as red arcs."""
    if not clips:
        raise ValueError("graph_png needs at least one clip")
    frames = [len(labels) for _, labels in clips]
    if min(frames) == 0:
        raise ValueError("every clip needs at least one frame")
    for t in transitions:
        ca, fa, cb, fb = t
        if not (0 <= ca < len(clips) and 0 <= cb < len(clips)):
            raise ValueError(f"transition {t} names a clip that is not there")
        if not (0 <= fa < frames[ca] and 0 <= fb < frames[cb]):
            raise ValueError(f"transition {t} names a frame outside its clip")
    colors = label_colors([x for _, labels in clips for x in labels])
    names = [name[:24] for name, _ in clips]
    left = PAD + max(text_width(n) for n in names) + PAD
    per = (width - left - PAD) / max(frames)
    row, bar = 36, 10
    top = PAD + (14 + PAD if title else 0) + 24
    height = top + row * len(clips) + PAD + 7 + PAD
    width = max(width, _legend_width(colors) + 2 * PAD)
    img = np.full((height, width, 3), 255, np.uint8)
    if title:
        draw_text(img, PAD, PAD, title, BLACK, 2)

    def x_of(f: float) -> float:
        return left + (f + 0.5) * per

    def y_of(c: int) -> float:
        return top + c * row + row / 2

    for c, (_, labels) in enumerate(clips):
        y = int(y_of(c))
        draw_text(img, left - PAD - text_width(names[c]), y - 3, names[c], BLACK)
        for f, lab in enumerate(labels):
            x0, x1 = int(left + f * per), max(int(left + (f + 1) * per), int(left + f * per) + 1)
            img[y - bar // 2 : y + bar // 2, x0:x1] = colors[lab]
    for ca, fa, cb, fb in transitions:
        a, b = (x_of(fa), y_of(ca) - bar / 2), (x_of(fb), y_of(cb) - bar / 2)
        _arc(img, a, b, GREY, 0, lift=12 if ca != cb else min(20.0, 4 + abs(a[0] - b[0]) / 8))
    if walk:
        steps = [(int(c), int(f)) for c, f in walk]
        for c, f in steps:
            if not (0 <= c < len(clips) and 0 <= f < frames[c]):
                raise ValueError(f"walk frame ({c}, {f}) lies outside the clips")
        played = np.array(steps)
        y = np.array([y_of(c) for c in played[:, 0]])
        x = np.array([x_of(f) for f in played[:, 1]])
        _dots(img, x, y - bar / 2 - 2, BLACK, 1)
        _dots(img, x, y + bar / 2 + 1, BLACK, 1)
        for (c0, f0), (c1, f1) in zip(steps, steps[1:], strict=False):
            if c0 != c1 or not 0 <= f1 - f0 <= 2:
                a, b = (x_of(f0), y_of(c0) - bar / 2 - 2), (x_of(f1), y_of(c1) - bar / 2 - 2)
                _arc(img, a, b, RED, 1, lift=16)
    _legend(img, PAD, height - PAD - 7, colors)
    return write_png(path, img)


def contact_sheet_png(
    path: PathLike,
    tiles: Sequence[Image],
    tile_frames: Sequence[int],
    segments: Sequence[tuple[str, int, int]],
    fps: float,
    *,
    columns: int = 4,
    title: str | None = None,
) -> Path:
    """Frames of a motion in a grid of ``columns``, each captioned with its action, frame and
    time, above the motion's action timeline (``segments`` of ``(label, start, end)``, end
    exclusive) with a numbered tick at each tile's frame."""
    if not tiles or len(tiles) != len(tile_frames):
        raise ValueError(f"{len(tiles)} tiles for {len(tile_frames)} frames")
    h, w = tiles[0].shape[:2]
    if any(t.shape != (h, w, 3) or t.dtype != np.uint8 for t in tiles):
        raise ValueError("tiles must all be (H, W, 3) uint8 of one size")
    if not segments or not fps > 0:
        raise ValueError("a contact sheet needs the motion's segments and a positive fps")
    total = max(e for _, _, e in segments)
    colors = label_colors([s[0] for s in segments])

    def label_at(f: int) -> str:
        return next((lab for lab, s, e in segments if s <= f < e), segments[-1][0])

    columns = max(1, min(columns, len(tiles)))
    rows = -(-len(tiles) // columns)
    cap = 7 + 2 * 4
    head = PAD + (14 + PAD if title else 0)
    grid_w = columns * w + (columns + 1) * PAD
    timeline = 14 + 18 + PAD + 7 + PAD
    img = np.full((head + rows * (h + cap + PAD) + timeline, grid_w, 3), 255, np.uint8)
    if title:
        draw_text(img, PAD, PAD, title, BLACK, 2)
    for k, (tile, f) in enumerate(zip(tiles, tile_frames, strict=True)):
        r, c = divmod(k, columns)
        x, y = PAD + c * (w + PAD), head + r * (h + cap + PAD)
        img[y : y + h, x : x + w] = tile
        lab = label_at(f)
        img[y + h : y + h + cap, x : x + 6] = colors[lab]
        draw_text(img, x + 10, y + h + 4, f"{k + 1}  {lab}  frame {f}  {f / fps:.2f} s", BLACK)
    y0 = img.shape[0] - timeline + 14
    span = grid_w - 2 * PAD

    def x_of(f: float) -> int:
        return PAD + int(round(f / total * span))

    for lab, s, e in segments:
        x0, x1 = x_of(s), max(x_of(e), x_of(s) + 1)
        img[y0 : y0 + 18, x0:x1] = colors[lab]
        if text_width(lab) + 4 < x1 - x0:
            draw_text(img, x0 + 2, y0 + 6, lab, WHITE)
    for k, f in enumerate(tile_frames):
        x = x_of(f)
        img[y0 - 4 : y0 + 18, max(x - 1, 0) : x + 1] = BLACK
        draw_text(img, x - text_width(str(k + 1)) // 2, y0 - 13, str(k + 1), BLACK)
    _legend(img, PAD, img.shape[0] - PAD - 7, colors)
    draw_text(img, grid_w - PAD - text_width(f"{total / fps:.1f} s"), img.shape[0] - PAD - 7,
              f"{total / fps:.1f} s", BLACK)  # fmt: skip
    return write_png(path, img)
