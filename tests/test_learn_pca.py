"""PCA against numpy's SVD (and scikit-learn's component-count rule)."""

import numpy as np
import pytest
from augmg import _native
from sklearn.decomposition import PCA


def correlated(n: int, d: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    basis = rng.normal(size=(d, d)) * np.linspace(3, 0.1, d)[:, None]
    return (rng.normal(size=(n, d)) @ basis + rng.normal(size=d) * 5).astype(np.float32)


@pytest.mark.parametrize(("n", "d"), [(500, 20), (40, 120)])
def test_components_and_variance_match_svd(n: int, d: int) -> None:
    x = correlated(n, d)
    m = 10
    pca = _native.Pca.fit(x, n_components=m)
    xc = x.astype(np.float64) - x.astype(np.float64).mean(0)
    _, s, vt = np.linalg.svd(xc, full_matrices=False)
    var = s**2 / (n - 1)
    np.testing.assert_allclose(pca.explained_variance, var[:m], rtol=1e-6)
    np.testing.assert_allclose(pca.explained_variance_ratio, var[:m] / var.sum(), rtol=1e-6)
    dots = np.abs(np.sum(pca.components * vt[:m], axis=1))
    np.testing.assert_allclose(dots, 1.0, atol=1e-6)
    np.testing.assert_allclose(pca.mean, x.astype(np.float64).mean(0), rtol=1e-9, atol=1e-9)
    # Projections agree up to each axis's sign.
    ours = pca.transform(x)
    ref = xc @ vt[:m].T
    signs = np.sign(np.sum(ours * ref, axis=0))
    np.testing.assert_allclose(ours, ref * signs, rtol=1e-4, atol=1e-3)


def test_variance_fraction_picks_sklearns_count() -> None:
    x = correlated(400, 30, seed=2)
    for f in (0.5, 0.9, 0.99):
        assert (
            _native.Pca.fit(x, variance=f).components.shape[0]
            == PCA(n_components=f).fit(x).n_components_
        )


def test_round_trip_and_errors() -> None:
    x = correlated(100, 8)
    p = _native.Pca.fit(x, n_components=3)
    q = _native.Pca.from_bytes(p.to_bytes())
    np.testing.assert_array_equal(q.transform(x), p.transform(x))
    with pytest.raises(ValueError, match="components"):
        _native.Pca.fit(x, n_components=20)
    with pytest.raises(ValueError):
        p.transform(np.zeros((2, 5), np.float32))
