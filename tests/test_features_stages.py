"""Feature stages through the bindings: flow against a known translation, 3D SIFT brightness
invariance, salient points, histograms and the grouping histogram."""

import numpy as np
import pytest
from augmg import _native


def texture(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    waves = [(0.21, 0.07, 0.0), (-0.05, 0.26, 1.3), (0.13, -0.17, 2.1), (0.31, 0.19, 0.4)]
    return (128 + 22 * sum(np.sin(a * x + b * y + p) for a, b, p in waves)).astype(np.float32)


@pytest.mark.parametrize(("dx", "dy"), [(0.6, -0.4), (2.7, 1.9)])
def test_flow_recovers_a_translation(dx: float, dy: float) -> None:
    y, x = np.mgrid[0:120, 0:160].astype(np.float32)
    a, b = texture(x, y), texture(x - dx, y - dy)
    f = _native.optical_flow(a, b)
    assert f.shape == (120, 160, 2)
    inner = f[12:-12, 12:-12]
    err = np.hypot(inner[..., 0] - dx, inner[..., 1] - dy)
    assert err.mean() < 0.02 and err.max() < 0.1


def test_sift3d_brightness_and_shape() -> None:
    rng = np.random.default_rng(0)
    vol = rng.normal(size=(30, 40, 40)).astype(np.float32)
    vol = np.cumsum(np.cumsum(np.cumsum(vol, 0), 1), 2)  # smooth-ish structure
    pts = np.array([[15, 20, 20], [10, 12, 25]], np.int64)
    d = _native.sift3d(vol, pts)
    assert d.shape == (2, 256)
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0, rtol=1e-5)
    np.testing.assert_allclose(_native.sift3d(vol * 3.5, pts), d, atol=1e-5)
    assert _native.sift3d(vol, pts, grid=4).shape == (2, 2048)
    with pytest.raises(ValueError, match="outside"):
        _native.sift3d(vol, np.array([[30, 0, 0]], np.int64))


def test_silhouette_and_salient_points() -> None:
    a = np.full((60, 80), 50, np.uint8)
    b = a.copy()
    a[20:30, 20:30] = 200
    b[20:30, 24:34] = 200
    m = _native.silhouette(a, b)
    assert m[25, 21] == 1 and m[25, 32] == 1 and m[5, 5] == 0
    mag = np.zeros((60, 80), np.float32)
    mag[25, 21], mag[25, 22], mag[25, 32] = 3.0, 2.9, 2.0
    pts, mags = _native.salient_points(mag, m, t=4, count=2, min_distance=3.0)
    assert pts.tolist() == [[4, 25, 21], [4, 25, 32]] and mags.tolist() == [3.0, 2.0]


def test_histograms_and_grouping() -> None:
    frames = np.array([0, 1, 2, 4], np.uint32)
    words = np.array([0, 1, 1, 2], np.uint32)
    h = _native.word_histograms(frames, words, n_frames=5, vocab_size=3, window=1)
    assert h[1].tolist() == [1, 2, 0] and h[4].tolist() == [0, 0, 1]
    rng = np.random.default_rng(1)
    k = 12
    hs = np.zeros((200, k), np.float32)
    for i in range(200):
        group = (i % 3) * 4
        hs[i, group : group + 4] = rng.integers(1, 4, 4)
    g = _native.WordGrouping.fit(hs, threshold=0.5)
    assert 1 in g.related[0] and 4 not in g.related[0]
    out = g.transform(hs)
    expect = hs.copy()
    for i, rel in enumerate(g.related):
        expect[:, i] += hs[:, rel].sum(1)
    np.testing.assert_allclose(out, expect)
    assert _native.WordGrouping.from_bytes(g.to_bytes()).related == g.related
