"""Parity of the native discrete HMM with hmmlearn's CategoricalHMM from the same start."""

from __future__ import annotations

import numpy as np
import pytest
from augmg.behaviour import Hmm
from hmmlearn import hmm


def _random_rows(rng: np.random.Generator, rows: int, cols: int, zeros: float = 0.0) -> np.ndarray:
    m = rng.dirichlet(np.ones(cols), size=rows)
    if zeros:
        mask = rng.random((rows, cols)) < zeros
        mask[np.arange(rows), rng.integers(0, cols, rows)] = False
        m[mask] = 0.0
        m /= m.sum(axis=1, keepdims=True)
    return m


def _data(seed: int, n: int, m: int, lengths: list[int]) -> list[np.ndarray]:
    """Sequences sampled from a random 'true' HMM (numpy, not the code under test)."""
    rng = np.random.default_rng(seed)
    sp = rng.dirichlet(np.ones(n))
    tm = _random_rows(rng, n, n)
    ep = _random_rows(rng, n, m)
    out = []
    for length in lengths:
        s = rng.choice(n, p=sp)
        obs = np.empty(length, dtype=np.int64)
        for t in range(length):
            obs[t] = rng.choice(m, p=ep[s])
            s = rng.choice(n, p=tm[s])
        out.append(obs)
    return out


def _path_log_prob(path, seq, log_start, log_trans, log_emit) -> float:
    """Joint log-probability of a state path and its observations (numpy)."""
    path = np.asarray(path)
    return float(
        log_start[path[0]]
        + log_trans[path[:-1], path[1:]].sum()
        + log_emit[path, np.asarray(seq)].sum()
    )


def _reference(sp, tm, ep, n_iter: int, params: str = "ste") -> hmm.CategoricalHMM:
    ref = hmm.CategoricalHMM(
        n_components=len(sp),
        n_features=ep.shape[1],
        n_iter=n_iter,
        tol=-np.inf,
        init_params="",
        params=params,
        implementation="log",
    )
    ref.startprob_ = sp.copy()
    ref.transmat_ = tm.copy()
    ref.emissionprob_ = ep.copy()
    return ref


@pytest.mark.parametrize(
    ("seed", "n", "m", "zeros", "params"),
    [(0, 3, 4, 0.0, "ste"), (1, 4, 6, 0.0, "ste"), (2, 5, 5, 0.3, "ste"), (3, 4, 6, 0.0, "te")],
)
def test_baum_welch_matches_hmmlearn(seed: int, n: int, m: int, zeros: float, params: str) -> None:
    rng = np.random.default_rng(100 + seed)
    lengths = [int(x) for x in rng.integers(150, 400, size=6)]
    seqs = _data(seed, n, m, lengths)
    sp = rng.dirichlet(np.ones(n))
    tm = _random_rows(rng, n, n, zeros)
    ep = _random_rows(rng, n, m)
    n_iter = 30

    ref = _reference(sp, tm, ep, n_iter, params)
    x = np.concatenate(seqs).reshape(-1, 1)
    ref.fit(x, lengths)
    ref_ll = ref.score(x, lengths)

    ours = Hmm(sp, tm, ep).fit(seqs, n_iter=n_iter, tol=-np.inf, params=params)
    ll = ours.log_likelihood(seqs)
    print(f"seed {seed}: hmmlearn {ref_ll:.10f}, ours {ll:.10f}, rel {abs(ll / ref_ll - 1):.2e}")
    assert len(ours.history) == n_iter
    assert abs(ll - ref_ll) <= 1e-6 * abs(ref_ll)
    # The last two monitored values (older hmmlearn keeps only two).
    assert np.allclose(ours.history[-2:], list(ref.monitor_.history)[-2:], rtol=1e-9, atol=0)
    np.testing.assert_allclose(ours.startprob, ref.startprob_, atol=1e-7)
    np.testing.assert_allclose(ours.transmat, ref.transmat_, atol=1e-7)
    np.testing.assert_allclose(ours.emissionprob, ref.emissionprob_, atol=1e-7)
    if "s" not in params:
        np.testing.assert_array_equal(ours.startprob, sp)
    # Zeros stay zeros, as in hmmlearn.
    assert np.all(ours.transmat[tm == 0] == 0)

    # Decoding is compared on the same parameters. EM can produce exactly tied paths (the same
    # factors in another order); numpy's and Rust's log differ in the last bit, so a tie may
    # break either way. Where the paths differ, both must score the same (an exact tie).
    same = _reference(ours.startprob, ours.transmat, ours.emissionprob, 0, params)
    with np.errstate(divide="ignore"):  # log 0 = -inf for the zeroed transitions
        logs = [np.log(a) for a in (ours.startprob, ours.transmat, ours.emissionprob)]
    for seq in seqs:
        score, path = ours.viterbi(seq)
        ref_score, ref_path = same.decode(seq.reshape(-1, 1), algorithm="viterbi")
        if not np.array_equal(path, ref_path):
            a, b = _path_log_prob(path, seq, *logs), _path_log_prob(ref_path, seq, *logs)
            assert abs(a - b) <= 1e-12 * abs(b), (a, b)
        assert abs(score - ref_score) <= 1e-9 * abs(ref_score)
        np.testing.assert_allclose(
            ours.posteriors(seq), same.predict_proba(seq.reshape(-1, 1)), atol=1e-8
        )


def test_likelihood_of_a_fixed_model_matches_hmmlearn() -> None:
    seqs = _data(7, 3, 3, [500, 20, 1, 250])
    sp = np.array([0.2, 0.5, 0.3])
    tm = np.array([[0.8, 0.2, 0.0], [0.1, 0.8, 0.1], [0.0, 0.3, 0.7]])
    ep = np.array([[0.9, 0.1, 0.0], [0.1, 0.8, 0.1], [0.0, 0.2, 0.8]])
    ref = _reference(sp, tm, ep, 1)
    ours = Hmm(sp, tm, ep)
    for seq in seqs:
        ref_ll = ref.score(seq.reshape(-1, 1))
        ll = ours.log_likelihood([seq])
        if np.isinf(ref_ll):
            assert ll == -np.inf
        else:
            assert abs(ll - ref_ll) <= 1e-10 * abs(ref_ll)


def test_sampling_is_seeded_and_inputs_are_checked() -> None:
    sp = np.array([0.5, 0.5])
    tm = np.array([[0.9, 0.1], [0.2, 0.8]])
    ep = np.array([[0.7, 0.3], [0.1, 0.9]])
    h = Hmm(sp, tm, ep)
    a, b = h.sample(300, seed=4)
    c, d = h.sample(300, seed=4)
    np.testing.assert_array_equal(a, c)
    np.testing.assert_array_equal(b, d)
    assert a.shape == (300,) and set(np.unique(b)) <= {0, 1}
    with pytest.raises(ValueError):
        Hmm(sp, np.array([[0.9, 0.2], [0.2, 0.8]]), ep)
    with pytest.raises(ValueError):
        Hmm(sp, tm, ep[:1])
    with pytest.raises(ValueError):
        h.log_likelihood([[0, 2]])
    with pytest.raises(ValueError):
        h.log_likelihood([[]])
    with pytest.raises(ValueError):
        h.viterbi([0, -1])
