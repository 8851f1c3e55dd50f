//! Explicit-duration hidden semi-Markov model (HSMM; Ferguson 1980, Yu 2010).
//!
//! Each hidden state is occupied for a whole segment whose length `d` (frames) is drawn from the
//! state's own duration distribution `p_j(d)`, `d = 1..D_j` (non-parametric: one probability per
//! length); every frame of the segment emits a symbol from `B_j`; when the segment ends the next
//! state is drawn from the transition matrix, whose diagonal is zero (a state never follows
//! itself: what the matrix holds is what follows a segment). The first segment starts at frame 0
//! and is drawn from the start probabilities. The last segment of a sequence is right-censored:
//! it may go on after the data ends, so it counts with `P(D >= d)` (which also lets sequences be
//! cut anywhere).
//!
//! Inference costs `O(T * n * D)` per sequence. The forward pass is scaled by the predictive
//! probability of each frame, `c_t = P(o_t | o_0..o_{t-1})` (so the log-likelihood is
//! `sum ln c_t`), and carries, for each state and segment start still running, the start mass
//! times the scaled emissions since; the backward pass is masked (zero wherever the matching
//! forward value is zero), so no value overflows and no `0 * inf` appears. EM re-estimates the
//! start probabilities, the transitions and the duration distributions from expected counts;
//! the emissions stay fixed (the behaviour model takes them from a recogniser's confusion
//! matrix).

use rayon::prelude::*;

use super::error::{invalid, BehaviourError};
use super::prob::{
    check_rows, check_sequence, check_sequences, check_values, logs, normalize, FLUSH,
    ROW_TOLERANCE,
};

/// After each M-step, segment lengths whose expected count over all training data is below
/// this (in segments) get probability zero, and the distribution is renormalised and trimmed:
/// this drops the long tail left by the initial flat distribution (EM shrinks it only
/// geometrically) and keeps inference at `O(T * n * D)` with `D` the lengths in use. A
/// censored last segment spreads one whole segment over the lengths it may have, so what it
/// needs is never dropped (unless it may have more than a million lengths).
pub const DURATION_FLOOR: f64 = 1e-6;

/// An explicit-duration HSMM with `n` states and `m` symbols (row-major matrices).
#[derive(Clone, Debug, PartialEq)]
pub struct Hsmm {
    n: usize,
    m: usize,
    /// Duration distributions and their survivals, per state (see [`Hsmm::durations`]).
    dur: Vec<Vec<f64>>,
    surv: Vec<Vec<f64>>,
    start: Vec<f64>,
    trans: Vec<f64>,
    emit: Vec<f64>,
}

/// EM settings for [`Hsmm::fit`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HsmmFitOptions {
    /// Iteration limit.
    pub max_iter: usize,
    /// EM stops when the log-likelihood gains less than `tol * |log-likelihood|`.
    pub tol: f64,
}

impl Default for HsmmFitOptions {
    fn default() -> Self {
        HsmmFitOptions {
            max_iter: 300,
            tol: 1e-6,
        }
    }
}

/// EM's outer loop: `step(model)` returns the data's log-likelihood under `model` and the
/// next model; stops after `options.max_iter` steps or when the relative gain falls below
/// `options.tol`.
pub(crate) fn em(
    init: Hsmm,
    options: &HsmmFitOptions,
    mut step: impl FnMut(&Hsmm) -> Result<(f64, Hsmm), BehaviourError>,
) -> Result<HsmmFit, BehaviourError> {
    let mut model = init;
    let mut history: Vec<f64> = Vec::new();
    let mut converged = false;
    for _ in 0..options.max_iter {
        let (ll, next) = step(&model)?;
        history.push(ll);
        model = next;
        let h = history.len();
        if h >= 2 && history[h - 1] - history[h - 2] < options.tol * history[h - 1].abs().max(1.0) {
            converged = true;
            break;
        }
    }
    Ok(HsmmFit {
        model,
        history,
        converged,
    })
}

/// A fitted HSMM and how EM went.
#[derive(Clone, Debug)]
pub struct HsmmFit {
    /// The model after the last M-step.
    pub model: Hsmm,
    /// Total log-likelihood of the data before each M-step.
    pub history: Vec<f64>,
    /// Whether the relative gain fell below the tolerance before the iteration limit.
    pub converged: bool,
}

/// Expected counts of one or more sequences (the E-step).
#[derive(Clone, Debug, PartialEq)]
pub struct Counts {
    /// Expected number of sequences starting in each state.
    pub start: Vec<f64>,
    /// Expected number of segment-to-segment transitions (n x n).
    pub trans: Vec<f64>,
    /// Expected number of segments of each state and length (`durations[j][d - 1]`); a
    /// censored last segment is spread over the lengths it may have.
    pub durations: Vec<Vec<f64>>,
    /// Log-likelihood of the data.
    pub log_likelihood: f64,
}

impl Counts {
    fn zeros(model: &Hsmm) -> Self {
        Counts {
            start: vec![0.0; model.n],
            trans: vec![0.0; model.n * model.n],
            durations: model.dur.iter().map(|d| vec![0.0; d.len()]).collect(),
            log_likelihood: 0.0,
        }
    }

    fn add(&mut self, other: &Counts) {
        self.start
            .iter_mut()
            .zip(&other.start)
            .for_each(|(a, b)| *a += b);
        self.trans
            .iter_mut()
            .zip(&other.trans)
            .for_each(|(a, b)| *a += b);
        for (a, b) in self.durations.iter_mut().zip(&other.durations) {
            a.iter_mut().zip(b).for_each(|(x, y)| *x += y);
        }
        self.log_likelihood += other.log_likelihood;
    }
}

/// The forward pass of one sequence (t-major T x n arrays).
struct Forward {
    /// Scaled mass of a segment of each state starting at t.
    start: Vec<f64>,
    /// Scaled mass of a segment of each state ending at t.
    end: Vec<f64>,
    /// 1 / c_t.
    inv_scale: Vec<f64>,
    log_likelihood: f64,
}

/// Log-space parameters for Viterbi (may hold floors instead of zeros).
#[derive(Clone, Debug)]
pub(crate) struct LogParams {
    pub start: Vec<f64>,
    pub trans: Vec<f64>,
    pub emit: Vec<f64>,
    pub dur: Vec<Vec<f64>>,
    pub surv: Vec<Vec<f64>>,
}

/// `P(D >= d)` for `d = 1..len`, summed from the tail (no cancellation).
pub(crate) fn survival(pmf: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; pmf.len()];
    let mut acc = 0.0;
    for d in (0..pmf.len()).rev() {
        acc += pmf[d];
        out[d] = acc;
    }
    out
}

/// A duration distribution from expected counts: counts below [`DURATION_FLOOR`] dropped,
/// normalised, trailing zeros trimmed; `None` if nothing is left.
pub(crate) fn duration_pmf(counts: &[f64]) -> Option<Vec<f64>> {
    let mut p: Vec<f64> = counts
        .iter()
        .map(|&c| if c < DURATION_FLOOR { 0.0 } else { c })
        .collect();
    if normalize(&mut p) <= 0.0 {
        return None;
    }
    let keep = p.iter().rposition(|&v| v > 0.0).map_or(0, |i| i + 1);
    p.truncate(keep);
    Some(p)
}

impl Hsmm {
    /// A model from start (n), transition (n x n, zero diagonal), emission (n x m) and duration
    /// probabilities (one distribution per state over lengths 1, 2, ...). Rows must sum to 1
    /// (within 1e-6); a transition row may also be all zero (a state that is never left).
    pub fn new(
        start: Vec<f64>,
        trans: Vec<f64>,
        emit: Vec<f64>,
        n_symbols: usize,
        durations: Vec<Vec<f64>>,
    ) -> Result<Self, BehaviourError> {
        let n = start.len();
        if n == 0 || n_symbols == 0 {
            return Err(invalid("an HSMM needs at least one state and one symbol"));
        }
        check_rows(&start, 1, n, "start probabilities")?;
        if trans.len() != n * n {
            return Err(invalid(format!(
                "transition matrix: {} values for {n} x {n}",
                trans.len()
            )));
        }
        check_values(&trans, "transition matrix")?;
        for (i, row) in trans.chunks(n).enumerate() {
            if row[i] != 0.0 {
                return Err(invalid(format!(
                    "transition matrix: diagonal entry {i} is {} (a segment never follows one of \
                     its own state; durations say how long it lasts)",
                    row[i]
                )));
            }
            let sum: f64 = row.iter().sum();
            if sum != 0.0 && (sum - 1.0).abs() > ROW_TOLERANCE {
                return Err(invalid(format!(
                    "transition matrix: row {i} sums to {sum}, not 1 or 0"
                )));
            }
        }
        check_rows(&emit, n, n_symbols, "emission matrix")?;
        if durations.len() != n {
            return Err(invalid(format!(
                "{} duration distributions for {n} states",
                durations.len()
            )));
        }
        let mut dur = Vec::with_capacity(n);
        for (j, d) in durations.into_iter().enumerate() {
            let what = format!("duration distribution {j}");
            if d.is_empty() || check_rows(&d, 1, d.len(), &what).is_err() {
                return Err(invalid(format!(
                    "{what}: needs at least one length and probabilities >= 0 summing to 1"
                )));
            }
            let keep = d.iter().rposition(|&v| v > 0.0).map_or(0, |i| i + 1);
            dur.push(d[..keep].to_vec());
        }
        Ok(Self::from_parts(start, trans, emit, n_symbols, dur))
    }

    /// A model from parameters already checked; `n` is the length of `start`.
    pub(crate) fn from_parts(
        start: Vec<f64>,
        trans: Vec<f64>,
        emit: Vec<f64>,
        m: usize,
        dur: Vec<Vec<f64>>,
    ) -> Self {
        let surv = dur.iter().map(|d| survival(d)).collect();
        Hsmm {
            n: start.len(),
            m,
            start,
            trans,
            emit,
            dur,
            surv,
        }
    }

    chain_accessors!("Transition matrix (n x n, row-major, zero diagonal).");

    /// Duration distributions: `durations()[j][d - 1] = P(segment of j lasts d frames)`.
    pub fn durations(&self) -> &[Vec<f64>] {
        &self.dur
    }

    /// Survival of the duration distributions: `[j][d - 1] = P(segment of j lasts >= d)`.
    pub fn survivals(&self) -> &[Vec<f64>] {
        &self.surv
    }

    /// Scaled forward pass; `Err(t)` when frame `t` has probability zero.
    fn forward(&self, obs: &[usize]) -> Result<Forward, usize> {
        let (n, m, len) = (self.n, self.m, obs.len());
        let mut start = vec![0.0; len * n];
        let mut end = vec![0.0; len * n];
        let mut inv_scale = vec![0.0; len];
        let mut log_likelihood = 0.0;
        // running[j][k]: start mass of the segment of j that began k frames ago times its
        // emissions since, scaled up to the previous frame.
        let mut running: Vec<Vec<f64>> = self.dur.iter().map(|d| vec![0.0; d.len()]).collect();
        let mut spare: Vec<Vec<f64>> = running.clone();
        let mut ended = vec![0.0; n];
        for t in 0..len {
            let o = obs[t];
            if t == 0 {
                start[..n].copy_from_slice(&self.start);
            } else {
                let prev = &end[(t - 1) * n..t * n];
                let row = &mut start[t * n..(t + 1) * n];
                for (i, &f) in prev.iter().enumerate() {
                    if f > 0.0 {
                        let tr = &self.trans[i * n..(i + 1) * n];
                        row.iter_mut().zip(tr).for_each(|(r, a)| *r += f * a);
                    }
                }
                row.iter_mut().for_each(|v| {
                    if *v < FLUSH {
                        *v = 0.0
                    }
                });
            }
            let carry = if t == 0 { 0.0 } else { inv_scale[t - 1] };
            let mut c = 0.0;
            for j in 0..n {
                let b = self.emit[j * m + o];
                let dj = self.dur[j].len();
                let active = (t + 1).min(dj);
                let (old, new) = (&running[j], &mut spare[j]);
                let f = b * carry;
                for k in 1..active {
                    new[k] = old[k - 1] * f;
                }
                new[0] = start[t * n + j] * b;
                std::mem::swap(&mut running[j], &mut spare[j]);
                let g = &running[j][..active];
                ended[j] = g.iter().zip(&self.dur[j]).map(|(x, p)| x * p).sum();
                c += g.iter().zip(&self.surv[j]).map(|(x, s)| x * s).sum::<f64>();
            }
            if !(c > 0.0 && c.is_finite()) {
                return Err(t);
            }
            let inv = 1.0 / c;
            inv_scale[t] = inv;
            log_likelihood += c.ln();
            for j in 0..n {
                let v = ended[j] * inv;
                end[t * n + j] = if v < FLUSH { 0.0 } else { v };
            }
        }
        Ok(Forward {
            start,
            end,
            inv_scale,
            log_likelihood,
        })
    }

    /// Log-likelihood of one sequence (`-inf` when it is impossible under the model).
    pub fn log_likelihood_of(&self, obs: &[usize]) -> Result<f64, BehaviourError> {
        check_sequence(self.m, obs, 0)?;
        Ok(self
            .forward(obs)
            .map_or(f64::NEG_INFINITY, |f| f.log_likelihood))
    }

    /// Total log-likelihood of several sequences (`-inf` if one is impossible).
    pub fn log_likelihood(&self, sequences: &[Vec<usize>]) -> Result<f64, BehaviourError> {
        check_sequences(self.m, sequences)?;
        let parts: Vec<f64> = sequences
            .par_iter()
            .map(|s| {
                self.forward(s)
                    .map_or(f64::NEG_INFINITY, |f| f.log_likelihood)
            })
            .collect();
        Ok(parts.iter().sum())
    }

    /// The E-step of one sequence: expected start, transition and duration counts.
    pub fn expected_counts(&self, obs: &[usize], index: usize) -> Result<Counts, BehaviourError> {
        check_sequence(self.m, obs, index)?;
        let (n, m, len) = (self.n, self.m, obs.len());
        let fwd = self.forward(obs).map_err(|t| {
            BehaviourError::Impossible(format!(
                "sequence {index} has probability zero under the model (at frame {t}; a run \
                 longer than every allowed duration, or a label no state emits)"
            ))
        })?;
        let mut counts = Counts::zeros(self);
        counts.log_likelihood = fwd.log_likelihood;
        // Scaled emissions, state-major so a segment reads them contiguously.
        let mut bhat = vec![0.0; n * len];
        for j in 0..n {
            for t in 0..len {
                bhat[j * len + t] = self.emit[j * m + obs[t]] * fwd.inv_scale[t];
            }
        }
        // after_end[j * len + e]: scaled probability of the data after e given a segment of j
        // ended at e (zero where that segment cannot end there).
        let mut after_end = vec![0.0; n * len];
        let mut from_start_next = vec![0.0; n];
        let mut from_start = vec![0.0; n];
        for t in (0..len).rev() {
            if t + 1 < len {
                for i in 0..n {
                    let f = fwd.end[t * n + i];
                    if f == 0.0 {
                        continue;
                    }
                    let tr = &self.trans[i * n..(i + 1) * n];
                    let xi = &mut counts.trans[i * n..(i + 1) * n];
                    let mut b = 0.0;
                    for j in 0..n {
                        let v = tr[j] * from_start_next[j];
                        b += v;
                        xi[j] += f * v;
                    }
                    after_end[i * len + t] = b;
                }
            }
            for j in 0..n {
                let s = fwd.start[t * n + j];
                if s == 0.0 {
                    from_start[j] = 0.0;
                    continue;
                }
                let pmf = &self.dur[j];
                let surv = &self.surv[j];
                let dmax = pmf.len().min(len - t);
                let em = &bhat[j * len + t..j * len + t + dmax];
                let ae = &after_end[j * len + t..j * len + t + dmax];
                let dc = &mut counts.durations[j];
                // Segments ending before the last frame, then (if it fits) the censored one
                // reaching the last frame: it lasts `len - t` frames or more.
                let closed = dmax.min(len - t - 1);
                let mut prod = 1.0;
                let mut acc = 0.0;
                for d in 0..closed {
                    prod *= em[d];
                    if prod == 0.0 {
                        break;
                    }
                    let w = pmf[d] * prod * ae[d];
                    acc += w;
                    dc[d] += s * w;
                }
                if dmax == len - t && prod != 0.0 {
                    let d = dmax - 1;
                    prod *= em[d];
                    let w = surv[d] * prod;
                    if w > 0.0 {
                        acc += w;
                        let spread = s * w / surv[d];
                        for (c, p) in dc[d..].iter_mut().zip(&pmf[d..]) {
                            *c += spread * p;
                        }
                    }
                }
                from_start[j] = acc;
            }
            std::mem::swap(&mut from_start, &mut from_start_next);
        }
        for j in 0..n {
            counts.start[j] = self.start[j] * from_start_next[j];
        }
        Ok(counts)
    }

    /// Summed E-step over several sequences (in parallel, added in order).
    pub fn counts(&self, sequences: &[Vec<usize>]) -> Result<Counts, BehaviourError> {
        if sequences.is_empty() {
            return Err(invalid("no sequences"));
        }
        let parts: Vec<Result<Counts, BehaviourError>> = sequences
            .par_iter()
            .enumerate()
            .map(|(k, s)| self.expected_counts(s, k))
            .collect();
        let mut total = Counts::zeros(self);
        for p in parts {
            total.add(&p?);
        }
        Ok(total)
    }

    /// EM over several sequences from this model: re-estimates start, transitions and durations
    /// (emissions stay fixed). Zero probabilities stay zero, as in any EM; a state with no
    /// length of expected count [`DURATION_FLOOR`] or more keeps its duration distribution.
    pub fn fit(
        &self,
        sequences: &[Vec<usize>],
        options: &HsmmFitOptions,
    ) -> Result<HsmmFit, BehaviourError> {
        em(self.clone(), options, |model| {
            let counts = model.counts(sequences)?;
            Ok((counts.log_likelihood, model.m_step(counts)))
        })
    }

    /// The M-step: maximum-likelihood parameters from expected counts.
    pub fn m_step(&self, counts: Counts) -> Hsmm {
        let n = self.n;
        let mut start = counts.start;
        normalize(&mut start);
        let mut trans = counts.trans;
        for (i, row) in trans.chunks_mut(n).enumerate() {
            row[i] = 0.0;
            normalize(row);
        }
        let dur = counts
            .durations
            .iter()
            .zip(&self.dur)
            .map(|(c, old)| duration_pmf(c).unwrap_or_else(|| old.clone()))
            .collect();
        Self::from_parts(start, trans, self.emit.clone(), self.m, dur)
    }

    /// Exact log-space parameters (zeros become `-inf`).
    pub(crate) fn log_params(&self) -> LogParams {
        LogParams {
            start: logs(&self.start),
            trans: logs(&self.trans),
            emit: logs(&self.emit),
            dur: self.dur.iter().map(|d| logs(d)).collect(),
            surv: self.surv.iter().map(|s| logs(s)).collect(),
        }
    }

    /// Most likely segmentation (semi-Markov Viterbi, log space): the state of every frame and
    /// the joint log-probability; an error when every segmentation has probability zero.
    pub fn viterbi(&self, obs: &[usize]) -> Result<(f64, Vec<usize>), BehaviourError> {
        check_sequence(self.m, obs, 0)?;
        viterbi(&self.log_params(), self.n, self.m, obs).ok_or_else(|| {
            BehaviourError::Impossible("every segmentation has probability zero".into())
        })
    }
}

/// Semi-Markov Viterbi with log parameters; `None` when no segmentation has finite score.
pub(crate) fn viterbi(
    p: &LogParams,
    n: usize,
    m: usize,
    obs: &[usize],
) -> Option<(f64, Vec<usize>)> {
    let len = obs.len();
    let neg = f64::NEG_INFINITY;
    // Best score of the data up to t with a segment of j ending at t, and its length.
    let mut ends = vec![neg; len * n];
    let mut end_len = vec![0usize; len * n];
    // Best score of the data before t with a segment of j starting at t, and the state before.
    let mut starts = vec![neg; len * n];
    let mut start_from = vec![usize::MAX; len * n];
    let segment_best = |t_end: usize, j: usize, starts: &[f64], table: &[f64]| {
        let mut em = 0.0;
        let mut best = (neg, 0usize);
        let dmax = table.len().min(t_end + 1);
        for d in 1..=dmax {
            let tau = t_end + 1 - d;
            em += p.emit[j * m + obs[tau]];
            if em == neg {
                break;
            }
            let cand = starts[tau * n + j] + table[d - 1] + em;
            if cand > best.0 {
                best = (cand, d);
            }
        }
        best
    };
    for t in 0..len {
        for j in 0..n {
            if t == 0 {
                starts[j] = p.start[j];
            } else {
                let mut best = (neg, usize::MAX);
                for i in 0..n {
                    let cand = ends[(t - 1) * n + i] + p.trans[i * n + j];
                    if cand > best.0 {
                        best = (cand, i);
                    }
                }
                starts[t * n + j] = best.0;
                start_from[t * n + j] = best.1;
            }
        }
        if t + 1 < len {
            for j in 0..n {
                let (score, d) = segment_best(t, j, &starts, &p.dur[j]);
                ends[t * n + j] = score;
                end_len[t * n + j] = d;
            }
        }
    }
    // The last segment is censored: it lasts at least as long as seen.
    let mut best = (neg, 0usize, 0usize);
    for j in 0..n {
        let (score, d) = segment_best(len - 1, j, &starts, &p.surv[j]);
        if score > best.0 {
            best = (score, j, d);
        }
    }
    if best.0 == neg || best.0.is_nan() {
        return None;
    }
    let (score, mut j, mut d) = best;
    let mut path = vec![0usize; len];
    let mut end = len;
    loop {
        let begin = end - d;
        path[begin..end].fill(j);
        if begin == 0 {
            break;
        }
        let i = start_from[begin * n + j];
        end = begin;
        d = end_len[(end - 1) * n + i];
        j = i;
    }
    Some((score, path))
}
