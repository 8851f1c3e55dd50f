"""Flat k-means and the vocabulary tree against scikit-learn's KMeans on the same data."""

import time

import numpy as np
import pytest
from augmg import _native
from sklearn.cluster import KMeans
from sklearn.datasets import make_blobs


def sift_descriptors(n_frames: int = 120, seed: int = 0) -> np.ndarray:
    """3D SIFT descriptors of a synthetic video: a bright bar swinging over a textured wall."""
    rng = np.random.default_rng(seed)
    h, w = 120, 160
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    wall = 60 + 20 * np.sin(xx * 0.3) * np.cos(yy * 0.2)
    frames = np.empty((n_frames, h, w), np.uint8)
    for t in range(n_frames):
        a = 0.12 * t + 0.3 * np.sin(0.05 * t)
        sx, sy = 80.0, 50.0
        ex, ey = sx + 35 * np.cos(a), sy + 35 * np.sin(a)
        dx, dy = ex - sx, ey - sy
        u = np.clip(((xx - sx) * dx + (yy - sy) * dy) / (dx * dx + dy * dy), 0, 1)
        d = np.hypot(xx - sx - u * dx, yy - sy - u * dy)
        img = wall.copy()
        img[(xx > 70) & (xx < 90) & (yy > 40) & (yy < 100)] = 150
        img[d < 4] = 200 + 30 * u[d < 4]
        frames[t] = np.clip(img + rng.normal(0, 2, img.shape), 0, 255).astype(np.uint8)
    _, desc, _ = _native.extract_features(frames)
    return desc


@pytest.fixture(scope="module")
def descriptors() -> np.ndarray:
    d = sift_descriptors()
    assert d.shape[0] > 500 and d.shape[1] == 256
    return d


def blobs(k: int) -> np.ndarray:
    x, _ = make_blobs(n_samples=4000, centers=k, n_features=16, cluster_std=2.0, random_state=k)
    return x.astype(np.float32)


def sklearn_inertia(x: np.ndarray, k: int) -> tuple[float, float]:
    t = time.perf_counter()
    km = KMeans(n_clusters=k, n_init=3, random_state=0).fit(x.astype(np.float64))
    return km.inertia_, time.perf_counter() - t


@pytest.mark.parametrize("k", [8, 20, 50])
def test_inertia_within_two_percent_of_sklearn_on_blobs(k: int) -> None:
    x = blobs(k)
    ref, ref_t = sklearn_inertia(x, k)
    t = time.perf_counter()
    _, labels, inertia, _ = _native.kmeans(x, k, seed=1, n_init=3)
    ours_t = time.perf_counter() - t
    print(f"blobs k={k}: ours {inertia:.1f} ({ours_t:.3f}s) sklearn {ref:.1f} ({ref_t:.3f}s)")
    assert inertia <= ref * 1.02
    assert labels.shape == (x.shape[0],) and labels.max() < k


@pytest.mark.parametrize("k", [8, 32])
def test_inertia_within_two_percent_of_sklearn_on_sift(descriptors: np.ndarray, k: int) -> None:
    # Mean over five seeds of single runs on each side: compares the algorithms, not one draw.
    x64 = descriptors.astype(np.float64)
    t = time.perf_counter()
    ref = np.mean(
        [KMeans(n_clusters=k, n_init=1, random_state=s).fit(x64).inertia_ for s in range(5)]
    )
    ref_t = time.perf_counter() - t
    t = time.perf_counter()
    runs = [_native.kmeans(descriptors, k, seed=s) for s in range(5)]
    ours_t = time.perf_counter() - t
    inertia = float(np.mean([r[2] for r in runs]))
    print(f"sift k={k}: ours {inertia:.3f} ({ours_t:.3f}s) sklearn {ref:.3f} ({ref_t:.3f}s)")
    assert inertia <= ref * 1.02
    centers = runs[0][0]
    inertia = runs[0][2]
    # The reported inertia is that of the returned centres.
    d2 = ((descriptors[:, None, :] - centers[None, :, :]) ** 2).sum(-1).min(1)
    assert inertia == pytest.approx(d2.sum(), rel=1e-3)


def test_same_seed_same_clustering() -> None:
    x = blobs(12)
    a = _native.kmeans(x, 12, seed=5)
    b = _native.kmeans(x, 12, seed=5)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
    c = _native.kmeans(x, 12, seed=6)
    assert not np.array_equal(a[0], c[0])


def test_bad_k_is_a_value_error() -> None:
    with pytest.raises(ValueError, match="k = 10"):
        _native.kmeans(np.zeros((5, 2), np.float32), 10)


def test_vocabulary_tree(descriptors: np.ndarray, tmp_path) -> None:
    voc = _native.Vocabulary.train(descriptors, branching=4, depth=3, seed=3)
    assert 50 <= len(voc) <= 64 and voc.dim == 256
    words = voc.words(descriptors)
    assert words.max() < len(voc)
    # Same seed, same vocabulary; saved and loaded, the same words.
    again = _native.Vocabulary.train(descriptors, branching=4, depth=3, seed=3)
    assert again == voc and again.to_bytes() == voc.to_bytes()
    path = tmp_path / "voc.bin"
    voc.save(path)
    np.testing.assert_array_equal(_native.Vocabulary.load(path).words(descriptors), words)
    # The tree is approximate but close to a flat k-means of the same size.
    flat = _native.kmeans(descriptors, len(voc), seed=0)[2]
    assert voc.inertia(descriptors) < flat * 1.5


def test_thousand_words_by_default() -> None:
    x, _ = make_blobs(n_samples=30000, centers=50, n_features=32, random_state=0)
    voc = _native.Vocabulary.train(x.astype(np.float32))
    assert len(voc) == 1000
    assert len(np.unique(voc.words(x.astype(np.float32)))) > 900
