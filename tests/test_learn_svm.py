"""RBF SVMs against scikit-learn's SVC on the same features, and model reproducibility."""

import time

import numpy as np
import pytest
from augmg import _native
from sklearn.datasets import load_digits, make_classification
from sklearn.model_selection import train_test_split
from sklearn.svm import SVC


def digits():
    d = load_digits()
    x = (d.data / 16.0).astype(np.float32)
    return train_test_split(x, d.target.astype(np.uint32), test_size=0.3, random_state=0)


def overlapping(n: int = 3000):
    x, y = make_classification(
        n_samples=n,
        n_features=30,
        n_informative=12,
        n_classes=6,
        n_clusters_per_class=2,
        class_sep=0.8,
        random_state=1,
    )
    return train_test_split(
        x.astype(np.float32), y.astype(np.uint32), test_size=0.3, random_state=0
    )


CASES = [
    ("digits", 1.0, 0.02),
    ("digits", 10.0, 0.05),
    ("overlap", 1.0, 1 / 30),
    ("overlap", 5.0, 0.02),
]


def data(name: str):
    return digits() if name == "digits" else overlapping()


@pytest.mark.parametrize(("name", "c", "gamma"), CASES)
def test_one_vs_one_matches_svc(name: str, c: float, gamma: float) -> None:
    xtr, xte, ytr, yte = data(name)
    t = time.perf_counter()
    ref = SVC(C=c, gamma=gamma).fit(xtr.astype(np.float64), ytr)
    ref_t = time.perf_counter() - t
    ref_acc = ref.score(xte.astype(np.float64), yte)
    t = time.perf_counter()
    m = _native.Svm.train(xtr, ytr, c=c, gamma=gamma, strategy="ovo")
    ours_t = time.perf_counter() - t
    acc = float((m.predict(xte) == yte).mean())
    print(
        f"{name} C={c} g={gamma:.3g}: ovo {acc:.4f} ({ours_t:.3f}s)"
        f" SVC {ref_acc:.4f} ({ref_t:.3f}s)"
    )
    assert abs(acc - ref_acc) <= 0.01
    assert m.support_vector_count == pytest.approx(ref.support_.size, rel=0.02)


@pytest.mark.parametrize(("name", "c", "gamma"), [CASES[1], CASES[2], CASES[3]])
def test_thesis_scheme_within_a_point_of_svc(name: str, c: float, gamma: float) -> None:
    xtr, xte, ytr, yte = data(name)
    ref_acc = SVC(C=c, gamma=gamma).fit(xtr, ytr).score(xte, yte)
    m = _native.Svm.train(xtr, ytr, c=c, gamma=gamma)
    assert m.strategy == "ova_ovo"
    labels, scores = m.predict_scores(xte)
    acc = float((labels == yte).mean())
    print(f"{name} C={c}: ova_ovo {acc:.4f} SVC {ref_acc:.4f}")
    assert acc >= ref_acc - 0.01
    assert scores.shape == (len(yte), len(m.classes))
    # Where exactly one one-vs-all machine says yes, that class wins.
    single = (scores > 0).sum(1) == 1
    np.testing.assert_array_equal(labels[single], np.asarray(m.classes)[scores[single].argmax(1)])


def test_gamma_scale_matches_sklearn_default() -> None:
    xtr, xte, ytr, yte = digits()
    ref = SVC().fit(xtr, ytr)
    m = _native.Svm.train(xtr, ytr, strategy="ovo")
    assert m.gamma == pytest.approx(1.0 / (xtr.shape[1] * xtr.var()), rel=1e-4)
    assert abs(float((m.predict(xte) == yte).mean()) - ref.score(xte, yte)) <= 0.01


def test_same_data_same_model_and_round_trip(tmp_path) -> None:
    xtr, xte, ytr, _ = overlapping(1200)
    a = _native.Svm.train(xtr, ytr, c=2.0, gamma=0.03)
    b = _native.Svm.train(xtr, ytr, c=2.0, gamma=0.03)
    assert a == b and a.to_bytes() == b.to_bytes()
    path = tmp_path / "svm.bin"
    a.save(path)
    c = _native.Svm.load(path)
    np.testing.assert_array_equal(c.predict(xte), a.predict(xte))
    assert _native.Svm.from_bytes(a.to_bytes()) == a
    with pytest.raises(ValueError, match="expected a svm model"):
        _native.Svm.from_bytes(_native.Pca.fit(xtr, n_components=2).to_bytes())


def test_labels_need_not_be_contiguous() -> None:
    rng = np.random.default_rng(0)
    x = np.r_[rng.normal(0, 1, (50, 2)), rng.normal(4, 1, (50, 2)), rng.normal((0, 5), 1, (50, 2))]
    y = np.repeat(np.array([7, 3, 11], np.uint32), 50)
    m = _native.Svm.train(x.astype(np.float32), y, gamma=0.5)
    assert m.classes == [3, 7, 11]
    assert (m.predict(x.astype(np.float32)) == y).mean() > 0.95
    with pytest.raises(ValueError, match="two classes"):
        _native.Svm.train(x.astype(np.float32), np.zeros(150, np.uint32))


def test_smooth_labels() -> None:
    labels = np.array([0, 0, 0, 0, 1, 0, 0, 0, 2, 2, 2, 2, 2, 2], np.uint32)
    out = _native.smooth_labels(labels)
    assert out[4] == 0 and (out[10:] == 2).all()
