"""Small image helpers on numpy: PNG files (the core's codec), a bitmap font, charts.

- ``write_png`` / ``read_png``: 8-bit RGB PNGs (reading also takes RGBA, dropping alpha);
  ``write_rgba_png`` keeps an alpha channel.
- ``draw_text`` / ``text_width``: a built-in 5x7 pixel font, clipped at the image borders.
- ``confusion_png``: a row-normalised confusion matrix with percentages, labels and accuracy;
  ``matrix_image`` draws any matrix of shares that way (``augmg.pictures`` puts several side
  by side).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import numpy.typing as npt

from augmg import _native

Image = npt.NDArray[np.uint8]
PathLike = str | os.PathLike[str]


def _write(path: PathLike, pixels: Image, channels: int, caller: str) -> Path:
    a = np.asarray(pixels)
    if a.dtype != np.uint8 or a.ndim != 3 or a.shape[2] != channels or 0 in a.shape:
        raise ValueError(
            f"{caller} needs a non-empty (H, W, {channels}) uint8 array, got {a.dtype} {a.shape}"
        )
    out = Path(path)
    _native.write_png(out, np.ascontiguousarray(a))
    return out


def write_png(path: PathLike, rgb: Image) -> Path:
    """Write an (H, W, 3) uint8 array as an 8-bit RGB PNG (filter type 0 on every row)."""
    return _write(path, rgb, 3, "write_png")


def write_rgba_png(path: PathLike, rgba: Image) -> Path:
    """Write an (H, W, 4) uint8 array as an 8-bit RGBA PNG (filter type 0 on every row)."""
    return _write(path, rgba, 4, "write_rgba_png")


def read_png(path: PathLike) -> Image:
    """Read a PNG as (H, W, 3) uint8 RGB (alpha dropped, gray expanded); ValueError if it is
    not a readable PNG."""
    return _native.read_png(Path(path))


# 5x7 glyphs: 7 characters per glyph, one per row, each a base-32 digit whose 5 bits are the
# row's pixels (most significant bit = leftmost column).
_B32 = "0123456789abcdefghijklmnopqrstuv"
_FONT_SOURCE = (
    ("abcdefghijklm", "00e1fhf ggmphhu 00egghe 11djhhf 00ehvge 698s888 00fhf1e ggmphhh 40c444e "
     "20622ic ggikoki c44444e 00qllhh"),
    ("nopqrstuvwxyz", "00mphhh 00ehhhe 00uhugg 00fhf11 00mpggg 00fge1u 88u8896 00hhhjd 00hhha4 "
     "00hhlla 00ha4ah 00hhf1e 00v248v"),
    ("ABCDEFGHIJKLM", "ehhvhhh uhhuhhu ehggghe uhhhhhu vgguggv vgguggg ehgnhhf hhhvhhh e44444e "
     "72222ic hikokih ggggggv hrllhhh"),
    ("NOPQRSTUVWXYZ", "hpljhhh ehhhhhe uhhuggg ehhhlid uhhukih fgge11u v444444 hhhhhhe hhhhha4 "
     "hhhllrh hha4ahh hha4444 v1248gv"),
    ("0123456789", "ehjlphe 4c4444e eh1248v v2421he 26aiv22 vgu11he 68guhhe v124888 ehhehhe "
     "ehhf12c"),
    (" _-.%:/(),+=", "0000000 000000v 000v000 00000cc op248j3 0cc0cc0 01248g0 2488842 8422248 "
     "0000c48 044v440 00v0v00"),
)  # fmt: skip


def _glyph(code: str) -> npt.NDArray[np.bool_]:
    return np.array([[(_B32.index(ch) >> (4 - k)) & 1 for k in range(5)] for ch in code], bool)


_FONT = {
    ch: _glyph(code)
    for chars, codes in _FONT_SOURCE
    for ch, code in zip(chars, codes.split(), strict=True)
}
_BOX = _glyph("vhhhhhv")  # drawn for characters the font lacks


def text_width(text: str, scale: int = 1) -> int:
    """Width in pixels of ``text`` drawn by ``draw_text``: 6 per character less the last gap."""
    return (6 * len(text) - 1) * scale if text else 0


def draw_text(img: Image, x: int, y: int, text: str, color: Sequence[int], scale: int = 1) -> None:
    """Draw ``text`` into ``img`` (H, W, 3) uint8 with its top-left corner at column ``x``, row
    ``y``; each font pixel becomes ``scale`` x ``scale`` pixels, 7 * ``scale`` high. Clipped."""
    if img.dtype != np.uint8 or img.ndim != 3 or img.shape[2] != 3:
        raise ValueError(f"draw_text needs an (H, W, 3) uint8 array, got {img.dtype} {img.shape}")
    ink = np.asarray(color)
    if ink.shape != (3,) or not ((ink >= 0) & (ink <= 255)).all():
        raise ValueError(f"color must be three values in 0..255, got {color!r}")
    if scale < 1:
        raise ValueError(f"scale must be >= 1, got {scale}")
    h, w = img.shape[:2]
    for i, ch in enumerate(text):
        gx = x + 6 * scale * i
        if gx >= w:
            break
        mask = _FONT.get(ch, _BOX).repeat(scale, 0).repeat(scale, 1)
        x0, y0 = max(gx, 0), max(y, 0)
        x1, y1 = min(gx + mask.shape[1], w), min(y + mask.shape[0], h)
        if x0 < x1 and y0 < y1:
            img[y0:y1, x0:x1][mask[y0 - y : y1 - y, x0 - gx : x1 - gx]] = ink.astype(np.uint8)


# ColorBrewer "Blues" (sequential, perceptually ordered), with pure white as the 0 end.
_BLUES = np.array(
    [[int(c[i : i + 2], 16) for i in (0, 2, 4)] for c in
     "ffffff deebf7 c6dbef 9ecae1 6baed6 4292c6 2171b5 08519c 08306b".split()],
    float,
)  # fmt: skip
PAD = 8  # padding around and between the parts of a confusion chart
LABEL_CHARS = 20  # labels are cut to this many characters


def _ramp(share: float) -> Image:
    t = min(max(share, 0.0), 1.0) * (len(_BLUES) - 1)
    i = min(int(t), len(_BLUES) - 2)
    return np.rint(_BLUES[i] + (t - i) * (_BLUES[i + 1] - _BLUES[i])).astype(np.uint8)


def confusion_png(
    matrix: npt.ArrayLike,
    labels: Sequence[str],
    path: PathLike,
    title: str | None = None,
    *,
    cell: int = 48,
) -> Path:
    """Draw an (A, A) count matrix (rows = true action, columns = recognised) as a PNG.

    Rows are normalised (a row without frames stays 0); each cell is ``cell`` px square, white
    (0) to dark blue (1), with its integer percentage. Row labels sit on the left, column labels
    on top reading upwards, below an optional title (scale 2); the footer reads "accuracy NN.N%
    of N frames" (trace / total). With L the widest label in pixels (``text_width``) and
    T = 14 + PAD with a title else 0, the grid's top-left corner is (PAD + L + PAD,
    PAD + T + L + PAD) and the footer, 7 px high, lies PAD below the grid and PAD above the
    bottom edge; the width is the larger of grid + PAD and the title or footer + 2 * PAD.
    """
    m = np.asarray(matrix, dtype=float)
    if m.ndim != 2 or m.shape[0] != m.shape[1] or m.shape[0] == 0:
        raise ValueError(f"matrix must be a non-empty square (A, A) array, got shape {m.shape}")
    if len(labels) != m.shape[0]:
        raise ValueError(f"{len(labels)} labels for a matrix of shape {m.shape}")
    if not np.isfinite(m).all() or (m < 0).any():
        raise ValueError("matrix counts must be finite and >= 0")
    if cell < 20:
        raise ValueError(f"cell must be at least 20 px, got {cell}")
    totals = m.sum(axis=1, keepdims=True)
    share = np.divide(m, totals, out=np.zeros_like(m), where=totals > 0)
    total = float(m.sum())
    accuracy = 100.0 * float(np.trace(m)) / total if total > 0 else 0.0
    footer = f"accuracy {accuracy:.1f}% of {round(total)} frames"
    img = matrix_image(share, labels, title, footer, cell=cell)
    return write_png(path, img)


def matrix_image(
    share: npt.NDArray[np.float64],
    labels: Sequence[str],
    title: str | None,
    footer: str,
    *,
    cell: int = 48,
) -> Image:
    """An (A, A) matrix of shares in 0..1 as a picture: cells white (0) to dark blue (1) with
    their integer percentages, row labels on the left, column labels on top reading upwards,
    an optional title above and ``footer`` below (the layout of :func:`confusion_png`)."""
    names = [str(label)[:LABEL_CHARS] for label in labels]
    n = share.shape[0]
    lab = max(text_width(s) for s in names)
    top = 14 + PAD if title else 0
    gx, gy = PAD + lab + PAD, PAD + top + lab + PAD
    width = max(gx + n * cell + PAD, text_width(title or "", 2) + 2 * PAD)
    width = max(width, text_width(footer) + 2 * PAD)
    img = np.full((gy + n * cell + PAD + 7 + PAD, width, 3), 255, np.uint8)
    black, white = (0, 0, 0), (255, 255, 255)
    if title:
        draw_text(img, PAD, PAD, title, black, 2)
    scale = 2 if cell >= 40 else 1
    for r in range(n):
        y0 = gy + r * cell
        draw_text(img, gx - PAD - text_width(names[r]), y0 + (cell - 7) // 2, names[r], black)
        for c in range(n):
            x0 = gx + c * cell
            rgb = _ramp(float(share[r, c]))
            img[y0 : y0 + cell, x0 : x0 + cell] = rgb
            pct = str(int(np.floor(100.0 * share[r, c] + 0.5)))
            ink = white if float(rgb @ np.array([0.299, 0.587, 0.114])) < 145 else black
            tx, ty = x0 + (cell - text_width(pct, scale)) // 2, y0 + (cell - 7 * scale) // 2
            draw_text(img, tx, ty, pct, ink, scale)
    for c, name in enumerate(names):  # column labels: drawn flat, turned to read upwards
        if name:
            flat = np.full((7, text_width(name), 3), 255, np.uint8)
            draw_text(flat, 0, 0, name, black)
            x0 = gx + c * cell + (cell - 7) // 2
            img[gy - PAD - flat.shape[1] : gy - PAD, x0 : x0 + 7] = np.rot90(flat)
    edge = n * cell
    for k in range(n + 1):  # light grey grid lines on the cell edges
        img[gy : gy + edge + 1, gx + k * cell] = 190
        img[gy + k * cell, gx : gx + edge + 1] = 190
    draw_text(img, PAD, img.shape[0] - PAD - 7, footer, black)
    return img
