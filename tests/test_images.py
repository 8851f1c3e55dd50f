"""augmg.images: PNG write/read round trips, hand-filtered PNGs, the font and confusion charts."""

from __future__ import annotations

import importlib.util
import struct
import zlib
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]


def _load_images() -> ModuleType:
    """augmg.images as installed, else straight from the source tree (pure Python + numpy)."""
    try:
        from augmg import images

        return images
    except ImportError:  # the installed package predates images.py
        spec = importlib.util.spec_from_file_location(
            "augmg_images_source", REPO / "python" / "augmg" / "images.py"
        )
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        return module


images = _load_images()
SIGNATURE = b"\x89PNG\r\n\x1a\n"


def chunk(kind: bytes, body: bytes) -> bytes:
    return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))


def chunks(data: bytes) -> list[tuple[bytes, bytes]]:
    """The (type, body) chunks of a PNG, checking the signature and every CRC."""
    assert data[:8] == SIGNATURE
    out, pos = [], 8
    while pos < len(data):
        (n,) = struct.unpack(">I", data[pos : pos + 4])
        kind, body = data[pos + 4 : pos + 8], data[pos + 8 : pos + 8 + n]
        assert struct.unpack(">I", data[pos + 8 + n : pos + 12 + n])[0] == zlib.crc32(kind + body)
        out.append((kind, body))
        pos += 12 + n
    return out


def paeth(a: int, b: int, c: int) -> int:
    p = a + b - c
    pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
    if pa <= pb and pa <= pc:
        return a
    return b if pb <= pc else c


def filter_row(ftype: int, row: bytes, prior: bytes, bpp: int) -> bytes:
    """PNG spec filtering of one scanline: Filt(x) = Orig(x) - predictor, modulo 256."""
    out = bytearray()
    for i, x in enumerate(row):
        a = row[i - bpp] if i >= bpp else 0
        b = prior[i]
        c = prior[i - bpp] if i >= bpp else 0
        pred = [0, a, b, (a + b) // 2, paeth(a, b, c)][ftype]
        out.append((x - pred) % 256)
    return bytes(out)


@pytest.mark.parametrize("shape", [(1, 1), (1, 7), (5, 3), (17, 31), (64, 65), (3, 200)])
def test_png_round_trip_is_exact(tmp_path: Path, shape: tuple[int, int]) -> None:
    rgb = np.random.default_rng(sum(shape)).integers(0, 256, (*shape, 3), dtype=np.uint8)
    path = images.write_png(tmp_path / "x.png", rgb)
    assert path == tmp_path / "x.png"
    back = images.read_png(path)
    assert back.dtype == np.uint8 and back.shape == rgb.shape
    np.testing.assert_array_equal(back, rgb)
    parsed = chunks(path.read_bytes())
    assert [k for k, _ in parsed] == [b"IHDR", b"IDAT", b"IEND"]
    assert struct.unpack(">IIBBBBB", parsed[0][1]) == (shape[1], shape[0], 8, 2, 0, 0, 0)
    raw = zlib.decompress(parsed[1][1])
    assert len(raw) == shape[0] * (1 + 3 * shape[1])
    assert all(raw[y * (1 + 3 * shape[1])] == 0 for y in range(shape[0]))  # filter type 0


@pytest.mark.parametrize("colour_type, bpp", [(2, 3), (6, 4)])
def test_read_png_undoes_every_filter_type(tmp_path: Path, colour_type: int, bpp: int) -> None:
    h, w = 11, 9
    pixels = np.random.default_rng(bpp).integers(0, 256, (h, w, bpp), dtype=np.uint8)
    pixels[3] = 250  # a constant row makes the predictors wrap around 256
    pixels[4] = np.where(np.arange(w) % 2, 3, 1)[:, None]  # rows 4-5 tie pb == pc in Paeth
    pixels[5] = 0  # (a, b, c) = (0, 3, 1): p = 2, pa = 2, pb = pc = 1, so b wins
    pixels[9:] %= 4  # small values: more ties in row 10 (Paeth)
    raw, prior = bytearray(), bytes(w * bpp)
    for y in range(h):
        ftype = [0, 1, 2, 3, 4, 4, 3, 2, 1, 3, 4][y]
        row = pixels[y].tobytes()
        raw += bytes([ftype]) + filter_row(ftype, row, prior, bpp)
        prior = row
    data = zlib.compress(bytes(raw))
    png = (
        SIGNATURE
        + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, colour_type, 0, 0, 0))
        + chunk(b"tEXt", b"Comment\x00hand-filtered")
        + chunk(b"IDAT", data[:20])  # split image data across two chunks
        + chunk(b"IDAT", data[20:])
        + chunk(b"IEND", b"")
    )
    path = tmp_path / "filtered.png"
    path.write_bytes(png)
    back = images.read_png(path)
    assert back.shape == (h, w, 3)
    np.testing.assert_array_equal(back, pixels[:, :, :3])


MATRIX = np.array([[8, 1, 1], [0, 0, 0], [2, 0, 18]])
LABELS = ["walk", "run_fast", "jump"]


def layout(labels: list[str], n: int, cell: int, title: str | None, footer: str) -> tuple:
    """Grid origin and image size as documented in confusion_png."""
    pad, lab = images.PAD, max(images.text_width(s) for s in labels)
    top = 14 + pad if title else 0
    gx, gy = pad + lab + pad, pad + top + lab + pad
    width = max(gx + n * cell + pad, images.text_width(title or "", 2) + 2 * pad)
    width = max(width, images.text_width(footer) + 2 * pad)
    return gx, gy, (gy + n * cell + pad + 7 + pad, width, 3)


def cell_of(img: np.ndarray, gx: int, gy: int, cell: int, r: int, c: int) -> np.ndarray:
    return img[gy + r * cell : gy + (r + 1) * cell, gx + c * cell : gx + (c + 1) * cell]


def luminance(rgb: np.ndarray) -> float:
    return float(np.asarray(rgb, float) @ [0.299, 0.587, 0.114])


@pytest.mark.parametrize("cell, title", [(48, "Confusion"), (30, None)])
def test_confusion_png_layout_and_colours(tmp_path: Path, cell: int, title: str | None) -> None:
    path = images.confusion_png(MATRIX, LABELS, tmp_path / "c.png", title, cell=cell)
    assert path == tmp_path / "c.png"
    img = images.read_png(path)
    footer = "accuracy 86.7% of 30 frames"  # (8 + 0 + 18) / 30
    gx, gy, shape = layout(LABELS, 3, cell, title, footer)
    assert img.shape == shape
    # Cell backgrounds, sampled inside the grid lines and clear of the centred percentage.
    diag, zero = cell_of(img, gx, gy, cell, 2, 2), cell_of(img, gx, gy, cell, 2, 1)
    assert luminance(diag[cell // 2, 3]) < 100  # 90 %: dark blue
    assert luminance(diag[cell // 2, 3]) < luminance(zero[cell // 2, 3])
    assert (zero[cell // 2, 3] >= 245).all()  # 0 %: white
    assert luminance(diag.reshape(-1, 3).mean(0)) < luminance(zero.reshape(-1, 3).mean(0))
    assert (diag.min(axis=2) > 240).any()  # white digits on the dark cell
    assert (zero.max(axis=2) < 30).any()  # black digits on the white cell
    # The footer is the documented text, drawn at (PAD, height - PAD - 7).
    expected = np.full_like(img, 255)
    images.draw_text(expected, images.PAD, img.shape[0] - images.PAD - 7, footer, (0, 0, 0))
    np.testing.assert_array_equal(img[-(images.PAD + 7) :], expected[-(images.PAD + 7) :])


def test_confusion_png_cell_size_only_scales_the_grid(tmp_path: Path) -> None:
    small = images.read_png(images.confusion_png(MATRIX, LABELS, tmp_path / "a.png", cell=40))
    large = images.read_png(images.confusion_png(MATRIX, LABELS, tmp_path / "b.png", cell=60))
    assert large.shape[0] - small.shape[0] == 3 * 20
    assert large.shape[1] - small.shape[1] == 3 * 20
    titled = images.confusion_png(MATRIX, LABELS, tmp_path / "t.png", "T", cell=40)
    assert images.read_png(titled).shape[0] - small.shape[0] == 14 + images.PAD


def test_confusion_png_row_without_frames_is_all_zero(tmp_path: Path) -> None:
    cell = 48
    img = images.read_png(images.confusion_png(MATRIX, LABELS, tmp_path / "c.png", cell=cell))
    gx, gy, _ = layout(LABELS, 3, cell, None, "accuracy 86.7% of 30 frames")
    zero = cell_of(img, gx, gy, cell, 2, 1)  # a genuine 0 % cell ("0" in black on white)
    for c in range(3):
        np.testing.assert_array_equal(cell_of(img, gx, gy, cell, 1, c), zero)
    empty = images.read_png(images.confusion_png(np.zeros((2, 2)), ["a", "b"], tmp_path / "e.png"))
    gx, gy, shape = layout(["a", "b"], 2, cell, None, "accuracy 0.0% of 0 frames")
    assert empty.shape == shape
    np.testing.assert_array_equal(cell_of(empty, gx, gy, cell, 1, 0), zero)


def test_draw_text_stays_in_its_box() -> None:
    for scale in (1, 2, 3):
        img = np.zeros((40, 80, 3), np.uint8)
        images.draw_text(img, 3, 4, "Ab1%", (255, 0, 0), scale)
        inked = img.any(axis=2)
        box = np.zeros_like(inked)
        box[4 : 4 + 7 * scale, 3 : 3 + images.text_width("Ab1%", scale)] = True
        assert inked[box].any() and not inked[~box].any()
        assert (img[inked] == [255, 0, 0]).all()
    assert images.text_width("Ab1%") == 23 and images.text_width("") == 0


def test_font_covers_its_characters_and_boxes_unknown_ones() -> None:
    chars = "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-.%:/(),+="
    box = np.zeros((7, 5, 3), np.uint8)
    images.draw_text(box, 0, 0, "#", (1, 1, 1))
    expected = np.ones((7, 5), bool)
    expected[1:-1, 1:-1] = False
    np.testing.assert_array_equal(box.any(axis=2), expected)
    for ch in chars:
        img = np.zeros((7, 5, 3), np.uint8)
        images.draw_text(img, 0, 0, ch, (1, 1, 1))
        assert img.any(), ch
        assert not np.array_equal(img, box), ch
    blank = np.zeros((7, 5, 3), np.uint8)
    images.draw_text(blank, 0, 0, " ", (1, 1, 1))
    assert not blank.any()


@pytest.mark.parametrize("x, y", [(-7, -3), (30, 10), (-100, 5), (500, 500), (0, -6)])
def test_draw_text_clips_at_the_borders(x: int, y: int) -> None:
    big = np.zeros((14 + 40, 60 + 200, 3), np.uint8)  # the small image sits at (100, 20)
    images.draw_text(big, x + 100, y + 20, "Clip 9%", (9, 99, 199), 2)
    small = np.zeros((14, 60, 3), np.uint8)
    images.draw_text(small, x, y, "Clip 9%", (9, 99, 199), 2)
    np.testing.assert_array_equal(small, big[20:34, 100:160])


def test_bad_arrays_name_the_shape(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=r"float64 \(4, 5, 3\)"):
        images.write_png(tmp_path / "f.png", np.zeros((4, 5, 3)))
    with pytest.raises(ValueError, match=r"\(4, 5\)"):
        images.write_png(tmp_path / "f.png", np.zeros((4, 5), np.uint8))
    with pytest.raises(ValueError, match=r"\(4, 5, 4\)"):
        images.write_png(tmp_path / "f.png", np.zeros((4, 5, 4), np.uint8))
    with pytest.raises(ValueError, match=r"\(0, 5, 3\)"):
        images.write_png(tmp_path / "f.png", np.zeros((0, 5, 3), np.uint8))
    with pytest.raises(ValueError, match=r"\(2, 3\)"):
        images.confusion_png(np.zeros((2, 3)), ["a", "b"], tmp_path / "c.png")
    with pytest.raises(ValueError, match="labels"):
        images.confusion_png(np.zeros((2, 2)), ["a"], tmp_path / "c.png")
    with pytest.raises(ValueError, match=r"\(4, 4\)"):
        images.draw_text(np.zeros((4, 4), np.uint8), 0, 0, "a", (0, 0, 0))
    assert not (tmp_path / "f.png").exists() and not (tmp_path / "c.png").exists()


def test_read_png_rejects_other_files_naming_them(tmp_path: Path) -> None:
    good = images.write_png(tmp_path / "good.png", np.zeros((2, 3, 3), np.uint8)).read_bytes()
    header16 = struct.pack(">IIBBBBB", 3, 2, 16, 2, 0, 0, 0)
    cases = {
        "text.png": b"not a png at all",
        "truncated.png": good[:-20],
        "crc.png": good[:-1] + bytes([good[-1] ^ 1]),
        "deep.png": SIGNATURE + chunk(b"IHDR", header16) + good[33:],
        "short.png": SIGNATURE + good[8:33] + chunk(b"IDAT", zlib.compress(b"\x00")) + good[-12:],
    }
    for name, data in cases.items():
        (tmp_path / name).write_bytes(data)
        with pytest.raises(ValueError, match=name):
            images.read_png(tmp_path / name)
