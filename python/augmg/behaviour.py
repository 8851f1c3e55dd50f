"""Behaviour model: which action follows which, and for how long (thesis §4.4, docs/DESIGN.md §4).

Hidden states are actions and observations are recognised frame labels. The model is an
explicit-duration hidden semi-Markov model: every action has its own distribution of segment
lengths (non-parametric, one probability per length in frames, learned by EM), segments follow
each other through an action-to-action transition matrix with a zero diagonal, and the
emissions are the recogniser's confusion matrix ``{true: {observed: p}}`` (fixed, so EM learns
only start, transition and duration probabilities and sees through frame errors). Without a
confusion matrix the labels are taken as the truth: the transitions are then the counted label
changes and the durations the run lengths.

A recogniser that smooths its labels misreads whole segments (a walk read as a punch from
start to end), which independent frame errors cannot explain. *Segment readings* model that:
each segment of action ``a`` is read as action ``r`` with ``segments[a][r]``, then its frames
are labelled with ``frames[r]``; :func:`readings_from` measures both on held-out labelled
video and ``BehaviourModel.fit(..., readings=...)`` learns through them.

``Hmm`` is a plain discrete HMM (Baum-Welch, Viterbi, sampling) kept for parity checks against
``hmmlearn``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from augmg import _native
from augmg._native import WORKING_FPS, Hmm
from augmg._saved import SavedNative
from augmg.labels import LabelSequences, count_transitions, expand, segments
from augmg.labels import checked_sequences as _sequences

__all__ = ["BehaviourModel", "Hmm", "count_transitions", "expand", "readings_from", "segments"]

Confusion = Mapping[str, Mapping[str, float]]


def _confusion(confusion: Confusion | None) -> dict[str, dict[str, float]] | None:
    if confusion is None:
        return None
    return {
        str(true): {str(seen): float(p) for seen, p in row.items()}
        for true, row in confusion.items()
    }


def _readings(readings: Mapping[str, Confusion]) -> tuple[dict, dict]:
    missing = {"segments", "frames"} - set(readings)
    if missing:
        raise ValueError(f"readings needs 'segments' and 'frames' (missing {sorted(missing)})")
    return _confusion(readings["segments"]), _confusion(readings["frames"])  # type: ignore[return-value]


def readings_from(
    truth: LabelSequences,
    recognised: LabelSequences,
    labels: Sequence[str] | None = None,
    prior: float = 1.0,
) -> dict[str, dict[str, dict[str, float]]]:
    """Segment readings measured on held-out labelled video: ``{"segments": {true: {read:
    p}}, "frames": {read: {observed: p}}}`` for ``BehaviourModel.fit(readings=...)``.

    Each true segment (a run of one action in ``truth``) is *read* as the action its
    recognised frames show most often (the true action on a tie). ``segments[a]`` counts the
    readings of ``a``'s segments plus ``prior`` pseudo-segments spread as ``a``'s frame
    confusion; ``frames[r]`` is how the frames of the segments read as ``r`` were labelled
    (``r``'s frame confusion if no segment was read as ``r``). ``labels``: the actions
    (default: the sorted names in ``truth``).
    """
    true_seqs = _sequences(truth, "truth")
    seen_seqs = _sequences(recognised, "recognised")
    if len(true_seqs) != len(seen_seqs):
        raise ValueError(f"{len(true_seqs)} true sequences but {len(seen_seqs)} recognised")
    actions = list(labels) if labels is not None else sorted({x for s in true_seqs for x in s})
    if prior < 0:
        raise ValueError(f"prior must be >= 0, not {prior}")
    observed = actions + sorted({x for s in seen_seqs for x in s} - set(actions))
    ai = {a: i for i, a in enumerate(actions)}
    oi = {o: i for i, o in enumerate(observed)}
    seg = np.zeros((len(actions), len(actions)))
    frame_conf = np.zeros((len(actions), len(observed)))
    read = np.zeros((len(actions), len(observed)))
    for k, (t, r) in enumerate(zip(true_seqs, seen_seqs, strict=True)):
        if len(t) != len(r):
            raise ValueError(f"sequence {k}: {len(t)} true labels but {len(r)} recognised")
        start = 0
        for a, n in segments(t):
            if a not in ai:
                raise ValueError(f"sequence {k}, frame {start}: {a!r} is not one of {actions}")
            counts = np.zeros(len(observed))
            for x in r[start : start + n]:
                counts[oi[x]] += 1
            frame_conf[ai[a]] += counts
            votes = counts[: len(actions)]
            best = ai[a] if votes[ai[a]] == votes.max() else int(np.argmax(votes))
            seg[ai[a], best] += 1
            read[best] += counts
            start += n
    out: dict[str, dict[str, dict[str, float]]] = {"segments": {}, "frames": {}}
    for i, a in enumerate(actions):
        fc = frame_conf[i, : len(actions)]
        spread = fc / fc.sum() if fc.sum() > 0 else np.eye(len(actions))[i]
        row = seg[i] + prior * spread
        if row.sum() <= 0:
            raise ValueError(f"no segment of action {a!r} in the held-out labels")
        out["segments"][a] = {b: float(v) for b, v in zip(actions, row / row.sum(), strict=True)}
        src = read[i] if read[i].sum() > 0 else frame_conf[i]
        if src.sum() <= 0:
            raise ValueError(f"no frame of action {a!r} in the held-out labels")
        out["frames"][a] = {o: float(v) for o, v in zip(observed, src / src.sum(), strict=True)}
    return out


class BehaviourModel(SavedNative):
    """Action-level behaviour learned from per-frame labels; see the module docstring."""

    _native_class = _native.BehaviourModel
    _native: _native.BehaviourModel

    @classmethod
    def fit(
        cls,
        label_sequences: LabelSequences,
        confusion: Confusion | None = None,
        fps: float = WORKING_FPS,
        *,
        labels: Sequence[str] | None = None,
        max_seconds: float = 10.0,
        min_seconds: float = 0.5,
        max_iter: int = 300,
        tol: float = 1e-6,
        readings: Mapping[str, Confusion] | None = None,
    ) -> BehaviourModel:
        """Learn from sequences of per-frame action names.

        ``confusion`` is ``{true action: {observed label: probability}}``, measured on held-out
        frames; each row is normalised to sum 1 (so raw counts work too) and every entry is
        raised to at least 1e-6 (a confusion never seen in the held-out frames is unlikely, not
        impossible). Its rows name the actions; its columns may add labels that are not
        actions. ``None`` takes the labels as the truth. ``labels`` fixes the actions and their
        order (default: sorted names). Durations are learned up to ``max_seconds`` (raised to
        the longest run of one label). With a confusion matrix no action lasts less than
        ``min_seconds``: shorter runs of a label are taken as recognition errors (the plain
        model ignores it). ``readings`` (``{"segments": ..., "frames": ...}``, see
        :func:`readings_from`) replaces ``confusion`` for errors that come in runs. Raises
        ``ValueError`` for no or empty sequences, unknown labels, fewer than two actions, a
        confusion row that is missing, negative or all zero, or both confusion and readings.
        """
        native = _native.BehaviourModel.fit(
            _sequences(label_sequences),
            _confusion(confusion),
            float(fps),
            float(max_seconds),
            int(max_iter),
            float(tol),
            None if labels is None else [str(x) for x in labels],
            float(min_seconds),
            None if readings is None else _readings(readings),
        )
        return cls(native)

    @property
    def labels(self) -> list[str]:
        """Action names in matrix order."""
        return self._native.labels

    @property
    def observed(self) -> list[str]:
        """Observation labels: the actions, then any extra confusion columns."""
        return self._native.observed

    @property
    def fps(self) -> float:
        """Frames per second of the labels."""
        return self._native.fps

    @property
    def plain(self) -> bool:
        """Whether the model was fitted without a confusion matrix."""
        return self._native.plain

    @property
    def iterations(self) -> int:
        """EM iterations run."""
        return self._native.iterations

    @property
    def converged(self) -> bool:
        """Whether EM met its tolerance."""
        return self._native.converged

    @property
    def history(self) -> list[float]:
        """Training log-likelihood before each M-step."""
        return self._native.history

    def transition_matrix(self) -> np.ndarray:
        """(A, A) action-to-action probabilities: zero diagonal, rows summing to 1.

        An action never followed by another in the data gets the start probabilities of the
        other actions (or a uniform row).
        """
        return self._native.transition_matrix()

    def start_probabilities(self) -> np.ndarray:
        """(A,) probability of each action starting a sequence."""
        return self._native.start_probabilities()

    def durations(self) -> np.ndarray:
        """(A, D) duration probabilities: column ``d - 1`` is P(a segment lasts d frames)."""
        return self._native.durations()

    def mean_durations(self) -> dict[str, float]:
        """Mean segment length of each action, in seconds."""
        return {
            a: float(f) / self.fps
            for a, f in zip(self.labels, self._native.mean_durations(), strict=True)
        }

    def emission_matrix(self) -> np.ndarray:
        """(A, M) emission probabilities; columns follow ``observed``."""
        return self._native.emission_matrix()

    def sample(
        self, start: str | None = None, seconds: float = 30.0, seed: int = 0
    ) -> list[tuple[str, int]]:
        """``seconds`` of new behaviour as ``[(action, frames), ...]``.

        The first action is ``start`` (or drawn from the start probabilities); each segment's
        length comes from its action's duration distribution and the next action from the
        transition matrix; the last segment is cut to fit. Same seed, same result.
        """
        return self._native.sample(start, float(seconds), int(seed))

    def sample_labels(
        self, start: str | None = None, seconds: float = 30.0, seed: int = 0
    ) -> list[str]:
        """Like :meth:`sample`, as one action name per frame."""
        return expand(self.sample(start, seconds, seed))

    def decode(self, labels: Sequence[str]) -> list[str]:
        """The most likely action of every frame (semi-Markov Viterbi) of recognised labels.

        Never fails on known labels: what the model holds impossible counts as probability
        1e-12, so it is used only when nothing else explains the labels.
        """
        return self._native.decode(_sequences([labels], "labels")[0])

    def log_likelihood(self, label_sequences: LabelSequences) -> float:
        """Total log-likelihood of label sequences (``-inf`` if one is impossible)."""
        return self._native.log_likelihood(_sequences(label_sequences))

    def to_json(self) -> str:
        """The model as versioned JSON text (``{"format": "augmg.behaviour", "version": 1}``)."""
        return self._native.to_json()

    @classmethod
    def from_json(cls, text: str) -> BehaviourModel:
        """A model from :meth:`to_json` text."""
        return cls(_native.BehaviourModel.from_json(text))

    def __eq__(self, other: object) -> bool:
        return isinstance(other, BehaviourModel) and self.to_json() == other.to_json()

    def __hash__(self) -> int:
        return hash(self.to_json())

    def __repr__(self) -> str:
        kind = "plain" if self.plain else "confusion"
        return f"BehaviourModel({len(self.labels)} actions {self.labels}, {kind}, fps={self.fps})"
