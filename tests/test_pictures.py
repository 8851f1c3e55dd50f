"""augmg.pictures: the graph picture, the contact sheet and the heat maps, drawn from plain
data: where each part lands, its colours, and clear errors for inconsistent input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from augmg.images import read_png
from augmg.pictures import (
    GREY,
    PAD,
    RED,
    contact_sheet_png,
    graph_png,
    label_colors,
    matrices_png,
)


def test_graph_rows_arcs_and_walk(tmp_path: Path) -> None:
    clips = [("a", ["walk"] * 100), ("b", ["run"] * 50 + ["walk"] * 50)]
    arcs = [(0, 80, 1, 10), (1, 90, 0, 5)]
    walk = [(0, f) for f in range(60, 81)] + [(1, f) for f in range(10, 40)]
    img = read_png(graph_png(tmp_path / "g.png", clips, arcs, walk, title="t", width=600))
    assert img.shape == (PAD + 14 + PAD + 24 + 2 * 36 + PAD + 7 + PAD, 600, 3)
    colors = label_colors(["walk", "run"])
    top = PAD + 14 + PAD + 24
    row_b = img[top + 36 + 18]  # the middle of clip b's bar: run, then walk
    left = PAD + 7 * 6 + PAD  # no wider than the legend's start
    assert (row_b[left + 20] == colors["run"]).all() and (row_b[-20] == colors["walk"]).all()
    assert (img == GREY).all(axis=-1).sum() > 50  # the transitions
    assert (img == RED).all(axis=-1).sum() > 20  # the walk's one jump
    without = read_png(graph_png(tmp_path / "h.png", clips, arcs, [], width=600))
    assert not (without == RED).all(axis=-1).any()
    with pytest.raises(ValueError, match="outside its clip"):
        graph_png(tmp_path / "x.png", clips, [(0, 100, 1, 0)])
    with pytest.raises(ValueError, match="outside the clips"):
        graph_png(tmp_path / "x.png", clips, arcs, [(2, 0)])


def test_contact_sheet_tiles_captions_and_timeline(tmp_path: Path) -> None:
    tiles = [np.full((30, 40, 3), 10 * k, np.uint8) for k in range(5)]
    segments = [("walk", 0, 60), ("jump", 60, 100)]
    path = contact_sheet_png(
        tmp_path / "s.png", tiles, [0, 20, 40, 70, 90], segments, 30.0, columns=3
    )
    img = read_png(path)
    rows, cap = 2, 15
    assert img.shape == (PAD + rows * (30 + cap + PAD) + 55, 3 * 40 + 4 * PAD, 3)
    for k in range(5):
        r, c = divmod(k, 3)
        y, x = PAD + r * (30 + cap + PAD), PAD + c * (40 + PAD)
        assert (img[y : y + 30, x : x + 40] == 10 * k).all()
    strip = img[img.shape[0] - 41 : img.shape[0] - 23]
    colors = label_colors(["walk", "jump"])
    span = img.shape[1] - 2 * PAD
    assert (strip[2, PAD + int(0.3 * span)] == colors["walk"]).all()
    assert (strip[2, PAD + int(0.8 * span)] == colors["jump"]).all()
    with pytest.raises(ValueError, match="tiles"):
        contact_sheet_png(tmp_path / "x.png", tiles, [0, 1], segments, 30.0)


def test_matrices_side_by_side(tmp_path: Path) -> None:
    labels = ["a", "b"]
    one = read_png(matrices_png(tmp_path / "one.png", [("t", [[0, 2], [1, 1]], labels, "f")]))
    two = read_png(matrices_png(tmp_path / "two.png", [("t", [[0, 2], [1, 1]], labels, "f")] * 2))
    assert two.shape == (one.shape[0], 2 * one.shape[1] + PAD, 3)
    assert (two[:, : one.shape[1]] == one).all() and (two[:, -one.shape[1] :] == one).all()
    with pytest.raises(ValueError, match="square"):
        matrices_png(tmp_path / "x.png", [("bad", [[1, 2, 3]], labels, "f")])
    with pytest.raises(ValueError, match="finite"):
        matrices_png(tmp_path / "x.png", [("bad", [[1, -1], [0, 0]], labels, "f")])
