"""Behaviour model: a known chain recovered through 30% frame noise (symmetric and skewed
confusion) better than counting label changes; segment lengths as in training (KS); seeded
sampling; save/load; decoding; bad input."""

from __future__ import annotations

import json
import time
from dataclasses import dataclass

import augmg
import numpy as np
import pytest
from augmg.behaviour import BehaviourModel, count_transitions, expand, readings_from, segments
from scipy import stats  # noqa: E402

FPS = 20
ACTIONS = ["jab", "hook", "uppercut", "defend", "kick"]
CHAIN = np.array(
    [
        [0.0, 0.5, 0.2, 0.2, 0.1],
        [0.3, 0.0, 0.4, 0.2, 0.1],
        [0.1, 0.2, 0.0, 0.6, 0.1],
        [0.5, 0.1, 0.1, 0.0, 0.3],
        [0.25, 0.25, 0.25, 0.25, 0.0],
    ]
)
# Per-action segment lengths, 1-3 s at 20 fps: discretised gammas of different means/shapes.
MEAN_SECONDS = [1.2, 2.2, 1.5, 2.6, 1.8]
SHAPE = [8.0, 12.0, 5.0, 20.0, 10.0]


def symmetric(error: float = 0.3) -> np.ndarray:
    k = len(ACTIONS)
    c = np.full((k, k), error / (k - 1))
    np.fill_diagonal(c, 1 - error)
    return c


def skewed(error: float = 0.3) -> np.ndarray:
    """Each action is read right 70% of the time; 80% of its errors go to the next action
    (jab is read as hook, hook as uppercut, ...)."""
    k = len(ACTIONS)
    c = np.full((k, k), 0.2 * error / (k - 2))
    for i in range(k):
        c[i, i] = 1 - error
        c[i, (i + 1) % k] = 0.8 * error
    return c


def as_mapping(c: np.ndarray) -> dict[str, dict[str, float]]:
    return {a: {b: float(c[i, j]) for j, b in enumerate(ACTIONS)} for i, a in enumerate(ACTIONS)}


@dataclass
class Data:
    truth: list[list[str]]  # true per-frame actions
    labels: list[list[str]]  # recognised (noisy) per-frame labels
    lengths: dict[str, list[int]]  # complete true segment lengths per action


def simulate(seed: int, confusion: np.ndarray | None, sequences: int = 20, frames: int = 2000):
    rng = np.random.default_rng(seed)
    truth, labels = [], []
    lengths: dict[str, list[int]] = {a: [] for a in ACTIONS}
    for _ in range(sequences):
        states: list[int] = []
        a = int(rng.integers(len(ACTIONS)))
        while len(states) < frames:
            scale = MEAN_SECONDS[a] * FPS / SHAPE[a]
            d = max(1, int(round(rng.gamma(SHAPE[a], scale))))
            if len(states) + d <= frames:
                lengths[ACTIONS[a]].append(d)
            states.extend([a] * d)
            a = int(rng.choice(len(ACTIONS), p=CHAIN[a]))
        s = np.array(states[:frames])
        truth.append([ACTIONS[i] for i in s])
        if confusion is None:
            labels.append(truth[-1])
        else:
            cum = np.cumsum(confusion, axis=1)
            u = rng.random(frames)
            seen = np.minimum((u[:, None] >= cum[s]).sum(axis=1), len(ACTIONS) - 1)
            labels.append([ACTIONS[i] for i in seen])
    return Data(truth, labels, lengths)


def tv_rows(m: np.ndarray, labels: list[str], reference: np.ndarray = CHAIN) -> np.ndarray:
    order = [ACTIONS.index(a) for a in labels]
    ref = reference[np.ix_(order, order)]
    return 0.5 * np.abs(m - ref).sum(axis=1)


def empirical_chain(truth: list[list[str]]) -> np.ndarray:
    return count_transitions(truth, ACTIONS)


def majority(labels: list[str], window: int = 6) -> list[str]:
    """The thesis's clean-up: majority vote over a sliding window (a tie goes to the label
    seen first in the window, so the vote does not depend on Python's string hashing)."""
    out = []
    half = window // 2
    for t in range(len(labels)):
        w = labels[max(0, t - half) : t + half]
        out.append(max(dict.fromkeys(w), key=w.count))
    return out


FITS: dict[str, tuple[Data, BehaviourModel, float]] = {}


def fitted(kind: str) -> tuple[Data, BehaviourModel, float]:
    if kind not in FITS:
        confusion = {"symmetric": symmetric(), "skewed": skewed(), "clean": None}[kind]
        seed = {"symmetric": 1, "skewed": 2, "clean": 3}[kind]
        data = simulate(seed, confusion)
        t0 = time.perf_counter()
        model = BehaviourModel.fit(
            data.labels, None if confusion is None else as_mapping(confusion), fps=FPS
        )
        FITS[kind] = (data, model, time.perf_counter() - t0)
    return FITS[kind]


@pytest.mark.parametrize("kind", ["symmetric", "skewed"])
def test_recovers_the_chain_through_noise_and_beats_counting(kind: str) -> None:
    data, model, seconds = fitted(kind)
    assert model.labels == sorted(ACTIONS)
    a = model.transition_matrix()
    assert a.shape == (5, 5)
    np.testing.assert_array_equal(np.diag(a), 0.0)
    np.testing.assert_allclose(a.sum(axis=1), 1.0)
    tv = tv_rows(a, model.labels)
    tv_count = tv_rows(count_transitions(data.labels, model.labels), model.labels)
    smoothed = [majority(s) for s in data.labels]
    tv_smooth = tv_rows(count_transitions(smoothed, model.labels), model.labels)
    tv_emp = tv_rows(a, model.labels, empirical_chain(data.truth))
    print(
        f"\n{kind}: fit {seconds:.2f} s, {model.iterations} iterations\n"
        f"  TV vs chain, model:            {np.round(tv, 3)} (max {tv.max():.3f})\n"
        f"  TV vs chain, counting:         {np.round(tv_count, 3)} (max {tv_count.max():.3f})\n"
        f"  TV vs chain, window-6 counting: {np.round(tv_smooth, 3)} (max {tv_smooth.max():.3f})\n"
        f"  TV vs the data's own matrix:   {np.round(tv_emp, 3)}\n"
        f"  mean durations (s): {model.mean_durations()}"
    )
    assert tv.max() < 0.1
    assert tv_emp.max() < 0.1
    assert np.all(tv < tv_count)
    assert tv.max() < tv_smooth.max()
    # Decoding sees through the noise.
    right = np.mean(
        [
            np.mean(np.array(model.decode(s)) == np.array(t))
            for s, t in zip(data.labels[:3], data.truth[:3], strict=True)
        ]
    )
    raw = np.mean(
        [
            np.mean(np.array(s) == np.array(t))
            for s, t in zip(data.labels[:3], data.truth[:3], strict=True)
        ]
    )
    print(f"  frame accuracy: labels {raw:.3f}, decoded {right:.3f}")
    assert right > 0.95 > raw + 0.2


def _measured_confusion(truth: list[list[str]], labels: list[list[str]]) -> np.ndarray:
    c = np.zeros((len(ACTIONS), len(ACTIONS)))
    for t, seen in zip(truth, labels, strict=True):
        for a, b in zip(t, seen, strict=True):
            c[ACTIONS.index(a), ACTIONS.index(b)] += 1
    return c / c.sum(axis=1, keepdims=True)


def test_minimum_duration_sees_through_runs_of_errors() -> None:
    """A recogniser's smoothing turns frame errors into short wrong segments (as in video).
    Without a shortest duration EM learns them as short actions; with the default 0.5 s
    they are errors, and the model finds the data's own transitions."""
    held = simulate(7, symmetric(0.4), sequences=5)
    held_smoothed = [majority(s) for s in held.labels]
    confusion = as_mapping(_measured_confusion(held.truth, held_smoothed))
    data = simulate(8, symmetric(0.4))
    smoothed = [majority(s) for s in data.labels]
    truth = empirical_chain(data.truth)
    tv = {}
    for shortest in (0.0, 0.5):
        model = BehaviourModel.fit(smoothed, confusion, fps=FPS, min_seconds=shortest)
        tv[shortest] = tv_rows(model.transition_matrix(), model.labels, truth)
    counted = tv_rows(count_transitions(smoothed, model.labels), model.labels, truth)
    print(
        f"\nTV vs the data's own matrix: min 0 s {np.round(tv[0.0], 3)}, "
        f"min 0.5 s {np.round(tv[0.5], 3)}, counting {np.round(counted, 3)}"
    )
    assert tv[0.5].max() < 0.1
    assert tv[0.0].max() > 0.15
    assert np.all(tv[0.5] < counted)
    with pytest.raises(ValueError, match="min_seconds"):
        BehaviourModel.fit(smoothed, confusion, fps=FPS, min_seconds=-1.0)
    with pytest.raises(ValueError, match="min_seconds"):
        BehaviourModel.fit(smoothed, confusion, fps=FPS, min_seconds=20.0, max_seconds=10.0)


def _misread(data: Data, seed: int, p: float = 0.15) -> list[list[str]]:
    """Each true segment is read whole as another action with probability ``p``: its
    correctly labelled frames take that action's name (a recogniser's error run)."""
    rng = np.random.default_rng(seed)
    out = []
    for truth, labels in zip(data.truth, data.labels, strict=True):
        labels = list(labels)
        start = 0
        for a, n in segments(truth):
            if rng.random() < p:
                shift = 1 + int(rng.integers(len(ACTIONS) - 1))
                read = ACTIONS[(ACTIONS.index(a) + shift) % len(ACTIONS)]
                for f in range(start, start + n):
                    if labels[f] == a:
                        labels[f] = read
            start += n
        out.append(labels)
    return out


def test_segment_readings_see_through_whole_misread_segments() -> None:
    """15% of segments read whole as another action (plus 20% frame noise): the readings
    measured on held-out data recover the data's own transitions within TV 0.1, better than
    the frame confusion (which takes the runs for real actions) and than counting."""
    held = simulate(7, symmetric(0.2))
    held_labels = _misread(held, 1)
    data = simulate(8, symmetric(0.2))
    labels = _misread(data, 2)
    truth = empirical_chain(data.truth)
    readings = readings_from(held.truth, held_labels)
    assert set(readings) == {"segments", "frames"}
    for row in (*readings["segments"].values(), *readings["frames"].values()):
        assert abs(sum(row.values()) - 1.0) < 1e-9
    confusion = as_mapping(_measured_confusion(held.truth, held_labels))
    by_frames = BehaviourModel.fit(labels, confusion, fps=FPS)
    by_segments = BehaviourModel.fit(labels, fps=FPS, readings=readings)
    tv_frames = tv_rows(by_frames.transition_matrix(), by_frames.labels, truth)
    tv_segments = tv_rows(by_segments.transition_matrix(), by_segments.labels, truth)
    counted = tv_rows(count_transitions(labels, by_frames.labels), by_frames.labels, truth)
    print(
        f"\nTV vs the data's own matrix: readings {np.round(tv_segments, 3)}, "
        f"confusion {np.round(tv_frames, 3)}, counting {np.round(counted, 3)}"
    )
    assert tv_segments.max() < 0.1
    assert tv_segments.max() < tv_frames.max()
    assert np.all(tv_segments < counted)
    decoded = np.mean(
        [
            np.mean(np.array(by_segments.decode(s)) == np.array(t))
            for s, t in zip(labels[:3], data.truth[:3], strict=True)
        ]
    )
    seen = np.mean(
        [
            np.mean(np.array(s) == np.array(t))
            for s, t in zip(labels[:3], data.truth[:3], strict=True)
        ]
    )
    assert decoded > seen + 0.1
    with pytest.raises(ValueError, match="not both"):
        BehaviourModel.fit(labels, confusion, fps=FPS, readings=readings)
    with pytest.raises(ValueError, match="segments"):
        BehaviourModel.fit(labels, fps=FPS, readings={"frames": readings["frames"]})


def test_fit_takes_seconds() -> None:
    for kind in ("symmetric", "skewed", "clean"):
        data, model, seconds = fitted(kind)
        frames = sum(len(s) for s in data.labels)
        print(
            f"{kind}: {len(data.labels)} x {frames // len(data.labels)} frames, "
            f"{seconds:.2f} s, {model.iterations} EM iterations"
        )
        assert seconds < 20.0


def _sampled_lengths(model: BehaviourModel, count: int, seed: int) -> dict[str, list[int]]:
    out: dict[str, list[int]] = {a: [] for a in model.labels}
    segs = model.sample(None, seconds=count * 2.0, seed=seed)[:-1]  # the last one is cut
    for label, frames in segs:
        out[label].append(frames)
    return out


@pytest.mark.parametrize("kind", ["clean", "symmetric", "skewed"])
def test_sampled_segment_lengths_match_training(kind: str) -> None:
    data, model, _ = fitted(kind)
    train = data.lengths
    total = sum(len(v) for v in train.values())
    sampled = _sampled_lengths(model, total, seed=11)
    everything = stats.ks_2samp(
        [x for v in train.values() for x in v], [x for v in sampled.values() for x in v]
    )
    per_action = {a: stats.ks_2samp(train[a], sampled[a]).pvalue for a in ACTIONS}
    print(
        f"\n{kind}: KS all p={everything.pvalue:.3f}; per action "
        f"{ {a: round(p, 3) for a, p in per_action.items()} }"
    )
    assert everything.pvalue > 0.05
    # Five tests per model: Bonferroni-corrected level for each action.
    assert min(per_action.values()) > 0.05 / len(per_action)
    # Segments never repeat an action.
    segs = model.sample("kick", 120, seed=3)
    assert all(a != b for (a, _), (b, _) in zip(segs, segs[1:], strict=False))


def test_plain_model_is_counting_and_run_lengths() -> None:
    data, model, _ = fitted("clean")
    assert model.plain
    np.testing.assert_allclose(
        model.transition_matrix(), count_transitions(data.labels, model.labels), atol=1e-9
    )
    # On noisy labels the plain model is counting: far from the chain.
    noisy, _, _ = fitted("symmetric")
    plain = BehaviourModel.fit(noisy.labels[:5], fps=FPS)
    assert tv_rows(plain.transition_matrix(), plain.labels).max() > 0.2
    assert plain.decode(noisy.labels[0]) == noisy.labels[0]


def test_same_seed_same_sample_and_round_trip(tmp_path) -> None:
    _, model, _ = fitted("symmetric")
    a = model.sample("jab", 30, seed=5)
    assert a == model.sample("jab", 30, seed=5)
    assert a != model.sample("jab", 30, seed=6)
    assert a[0][0] == "jab"
    assert sum(f for _, f in a) == 30 * FPS
    assert model.sample_labels("jab", 30, seed=5) == expand(a)
    assert segments(expand(a)) == a
    assert model.sample(None, 0) == []
    path = tmp_path / "behaviour.json"
    model.save(path)
    saved = json.loads(path.read_text())
    assert saved["format"] == "augmg.behaviour" and saved["version"] == 1
    back = BehaviourModel.load(path)
    assert back == model
    assert back.labels == model.labels
    np.testing.assert_array_equal(back.transition_matrix(), model.transition_matrix())
    np.testing.assert_array_equal(back.durations(), model.durations())
    assert back.sample(None, 60, seed=1) == model.sample(None, 60, seed=1)
    assert back.decode(["jab"] * 30 + ["hook"] * 30) == model.decode(["jab"] * 30 + ["hook"] * 30)
    saved["version"] = 2
    path.write_text(json.dumps(saved))
    with pytest.raises(ValueError, match="version"):
        BehaviourModel.load(path)
    with pytest.raises(OSError):
        BehaviourModel.load(tmp_path / "missing.json")
    assert augmg.BehaviourModel is BehaviourModel


def test_bad_input() -> None:
    good = [["jab"] * 10 + ["kick"] * 10]
    with pytest.raises(ValueError, match="no label sequences"):
        BehaviourModel.fit([])
    with pytest.raises(ValueError, match="sequence 1 is empty"):
        BehaviourModel.fit(good + [[]])
    with pytest.raises(TypeError):
        BehaviourModel.fit(["jab", "kick"])
    with pytest.raises(TypeError):
        BehaviourModel.fit([[1, 2, 3]])
    with pytest.raises(ValueError, match="at least two actions"):
        BehaviourModel.fit([["jab"] * 5])
    with pytest.raises(ValueError, match="fps"):
        BehaviourModel.fit(good, fps=0)
    conf = as_mapping(symmetric())
    with pytest.raises(ValueError, match="punch"):
        BehaviourModel.fit([["jab", "punch"]], conf)
    with pytest.raises(ValueError, match="no row"):
        BehaviourModel.fit(good, conf, labels=[*ACTIONS, "punch"])
    bad = as_mapping(symmetric())
    bad["jab"]["hook"] = -0.1
    with pytest.raises(ValueError, match="finite and >= 0"):
        BehaviourModel.fit(good, bad)
    zero = as_mapping(symmetric())
    zero["jab"] = {a: 0.0 for a in ACTIONS}
    with pytest.raises(ValueError, match="sums to 0"):
        BehaviourModel.fit(good, zero)
    model = BehaviourModel.fit(good)
    with pytest.raises(ValueError, match="unknown action"):
        model.sample("punch", 5)
    with pytest.raises(ValueError, match="unknown label"):
        model.decode(["jab", "punch"])
    with pytest.raises(ValueError):
        model.sample(None, -1)
    assert model.decode([]) == []


def test_confusion_rows_are_normalised() -> None:
    """Rows not summing to 1 are normalised (so counts work): same model as probabilities."""
    data = simulate(9, symmetric(), sequences=4, frames=800)
    probs = BehaviourModel.fit(data.labels, as_mapping(symmetric()))
    counts = BehaviourModel.fit(data.labels, as_mapping(symmetric() * 417))
    np.testing.assert_allclose(probs.transition_matrix(), counts.transition_matrix(), atol=1e-9)
    np.testing.assert_allclose(probs.emission_matrix(), counts.emission_matrix(), atol=1e-12)
    np.testing.assert_allclose(probs.emission_matrix().sum(axis=1), 1.0)


def test_extra_observed_labels_and_floors() -> None:
    """A confusion column that is not an action ("none"), and zero entries floored."""
    conf = {
        "jab": {"jab": 0.8, "none": 0.2},
        "kick": {"kick": 0.9, "none": 0.1},
    }
    seq = ["jab"] * 20 + ["none"] * 3 + ["jab"] * 10 + ["kick"] * 30 + ["jab"] * 25
    model = BehaviourModel.fit([seq, seq[::-1]], conf)
    assert model.labels == ["jab", "kick"]
    assert model.observed == ["jab", "kick", "none"]
    e = model.emission_matrix()
    assert e.min() >= 1e-6 * 0.99
    decoded = model.decode(seq)
    assert "none" not in decoded and decoded[20:23] == ["jab"] * 3
    # A kick read as jab once is possible (floored), not an error.
    model.decode(["kick"] * 10 + ["jab"] + ["kick"] * 10)
