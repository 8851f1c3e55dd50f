//! Discrete (categorical) hidden Markov model (Rabiner 1989): scaled forward-backward,
//! Baum-Welch over several sequences, Viterbi in log space and sampling.
//!
//! The updates are the maximum-likelihood ones that `hmmlearn`'s `CategoricalHMM` makes (with
//! its default flat priors): start, transition and emission probabilities from posteriors summed
//! over all sequences; a row whose expected count is zero stays zero.

use rayon::prelude::*;

use super::error::{invalid, BehaviourError};
use super::prob::{
    argmax, categorical, check_rows, check_sequence, check_sequences, logs, normalize, FLUSH,
};
use crate::rng::SplitMix64;

/// A discrete HMM with `n` hidden states and `m` observation symbols (row-major matrices).
#[derive(Clone, Debug, PartialEq)]
pub struct Hmm {
    n: usize,
    m: usize,
    start: Vec<f64>,
    trans: Vec<f64>,
    emit: Vec<f64>,
}

/// Which parameters Baum-Welch re-estimates (the others stay as given).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Learn {
    /// Start probabilities.
    pub start: bool,
    /// Transition matrix.
    pub trans: bool,
    /// Emission matrix.
    pub emit: bool,
}

impl Default for Learn {
    fn default() -> Self {
        Learn {
            start: true,
            trans: true,
            emit: true,
        }
    }
}

/// Baum-Welch settings: at most `max_iter` iterations, stopping when the log-likelihood gains
/// less than `tol` (absolute, as `hmmlearn`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HmmFitOptions {
    /// Iteration limit.
    pub max_iter: usize,
    /// Absolute log-likelihood gain below which EM stops.
    pub tol: f64,
    /// Parameters to learn.
    pub learn: Learn,
}

impl Default for HmmFitOptions {
    fn default() -> Self {
        HmmFitOptions {
            max_iter: 100,
            tol: 1e-2,
            learn: Learn::default(),
        }
    }
}

/// A fitted HMM and how EM went.
#[derive(Clone, Debug)]
pub struct HmmFit {
    /// The model after the last M-step.
    pub model: Hmm,
    /// Total log-likelihood of the data before each M-step (as `hmmlearn`'s monitor).
    pub history: Vec<f64>,
    /// Whether the gain fell below the tolerance before the iteration limit.
    pub converged: bool,
}

/// Scaled forward pass: alpha (T x n, each row sums to 1) and log of the scale factors.
struct Forward {
    alpha: Vec<f64>,
    log_scale: Vec<f64>,
}

/// Expected counts of one or more sequences.
#[derive(Clone, Debug)]
struct Counts {
    start: Vec<f64>,
    trans: Vec<f64>,
    emit: Vec<f64>,
    log_likelihood: f64,
}

impl Counts {
    fn zeros(n: usize, m: usize) -> Self {
        Counts {
            start: vec![0.0; n],
            trans: vec![0.0; n * n],
            emit: vec![0.0; n * m],
            log_likelihood: 0.0,
        }
    }

    fn add(&mut self, other: &Counts) {
        let pairs = [
            (&mut self.start, &other.start),
            (&mut self.trans, &other.trans),
            (&mut self.emit, &other.emit),
        ];
        for (a, b) in pairs {
            a.iter_mut().zip(b).for_each(|(x, y)| *x += y);
        }
        self.log_likelihood += other.log_likelihood;
    }
}

impl Hmm {
    /// A model from start (n), transition (n x n) and emission (n x m) probabilities; every row
    /// must sum to 1 (within 1e-6).
    pub fn new(
        start: Vec<f64>,
        trans: Vec<f64>,
        emit: Vec<f64>,
        n_symbols: usize,
    ) -> Result<Self, BehaviourError> {
        let n = start.len();
        if n == 0 || n_symbols == 0 {
            return Err(invalid("an HMM needs at least one state and one symbol"));
        }
        check_rows(&start, 1, n, "start probabilities")?;
        check_rows(&trans, n, n, "transition matrix")?;
        check_rows(&emit, n, n_symbols, "emission matrix")?;
        Ok(Hmm {
            n,
            m: n_symbols,
            start,
            trans,
            emit,
        })
    }

    chain_accessors!("Transition matrix (n x n, row-major).");

    /// Scaled forward pass; `Err(t)` when the frame `t` has probability zero.
    fn forward(&self, obs: &[usize]) -> Result<Forward, usize> {
        let (n, m) = (self.n, self.m);
        let mut alpha = vec![0.0; obs.len() * n];
        let mut log_scale = vec![0.0; obs.len()];
        for (t, &o) in obs.iter().enumerate() {
            let (done, rest) = alpha.split_at_mut(t * n);
            let row = &mut rest[..n];
            if t == 0 {
                for j in 0..n {
                    row[j] = self.start[j] * self.emit[j * m + o];
                }
            } else {
                let prev = &done[(t - 1) * n..];
                row.fill(0.0);
                for (i, &a) in prev.iter().enumerate() {
                    if a > 0.0 {
                        let tr = &self.trans[i * n..(i + 1) * n];
                        row.iter_mut().zip(tr).for_each(|(r, p)| *r += a * p);
                    }
                }
                for j in 0..n {
                    row[j] *= self.emit[j * m + o];
                }
            }
            let c: f64 = row.iter().sum();
            if !(c > 0.0 && c.is_finite()) {
                return Err(t);
            }
            for v in row.iter_mut() {
                *v /= c;
                if *v < FLUSH {
                    *v = 0.0;
                }
            }
            log_scale[t] = c.ln();
        }
        Ok(Forward { alpha, log_scale })
    }

    /// Log-likelihood of one sequence (`-inf` when it is impossible under the model).
    pub fn log_likelihood_of(&self, obs: &[usize]) -> Result<f64, BehaviourError> {
        check_sequence(self.m, obs, 0)?;
        Ok(match self.forward(obs) {
            Ok(f) => f.log_scale.iter().sum(),
            Err(_) => f64::NEG_INFINITY,
        })
    }

    /// Total log-likelihood of several sequences.
    pub fn log_likelihood(&self, sequences: &[Vec<usize>]) -> Result<f64, BehaviourError> {
        check_sequences(self.m, sequences)?;
        let parts: Vec<f64> = sequences
            .par_iter()
            .map(|s| match self.forward(s) {
                Ok(f) => f.log_scale.iter().sum(),
                Err(_) => f64::NEG_INFINITY,
            })
            .collect();
        Ok(parts.iter().sum())
    }

    /// Backward pass with masking and the posteriors; `beta` is zero wherever `alpha` is (such
    /// entries never reach a posterior), which keeps every value finite.
    fn counts(
        &self,
        obs: &[usize],
        index: usize,
        want_emit: bool,
    ) -> Result<Counts, BehaviourError> {
        let (n, m, len) = (self.n, self.m, obs.len());
        let fwd = self.forward(obs).map_err(|t| {
            BehaviourError::Impossible(format!(
                "sequence {index} has probability zero under the model (at frame {t})"
            ))
        })?;
        let alpha = &fwd.alpha;
        let mut counts = Counts::zeros(n, m);
        counts.log_likelihood = fwd.log_scale.iter().sum();
        let mut beta = vec![0.0; n];
        for i in 0..n {
            beta[i] = if alpha[(len - 1) * n + i] > 0.0 {
                1.0
            } else {
                0.0
            };
        }
        let mut w = vec![0.0; n];
        let mut gamma = vec![0.0; n];
        for t in (0..len).rev() {
            let a_t = &alpha[t * n..(t + 1) * n];
            // Posterior of each state at t (renormalised against round-off).
            for i in 0..n {
                gamma[i] = a_t[i] * beta[i];
            }
            normalize(&mut gamma);
            if want_emit {
                for i in 0..n {
                    counts.emit[i * m + obs[t]] += gamma[i];
                }
            }
            if t == 0 {
                counts.start.copy_from_slice(&gamma);
                break;
            }
            // w_j = B_j(o_t) beta_t(j) / c_t; beta_{t-1}(i) = sum_j A_ij w_j;
            // xi_{t-1}(i, j) = alpha_{t-1}(i) A_ij w_j.
            let inv_c = (-fwd.log_scale[t]).exp();
            for j in 0..n {
                w[j] = self.emit[j * m + obs[t]] * beta[j] * inv_c;
            }
            let a_prev = &alpha[(t - 1) * n..t * n];
            for i in 0..n {
                if a_prev[i] == 0.0 {
                    beta[i] = 0.0;
                    continue;
                }
                let tr = &self.trans[i * n..(i + 1) * n];
                let mut b = 0.0;
                let xi = &mut counts.trans[i * n..(i + 1) * n];
                for j in 0..n {
                    let v = tr[j] * w[j];
                    b += v;
                    xi[j] += a_prev[i] * v;
                }
                beta[i] = b;
            }
        }
        Ok(counts)
    }

    /// Posterior state probabilities of one sequence (T x n).
    pub fn posteriors(&self, obs: &[usize]) -> Result<Vec<f64>, BehaviourError> {
        check_sequence(self.m, obs, 0)?;
        let n = self.n;
        let fwd = self.forward(obs).map_err(|t| {
            BehaviourError::Impossible(format!("probability zero under the model at frame {t}"))
        })?;
        let len = obs.len();
        let mut out = vec![0.0; len * n];
        let mut beta: Vec<f64> = (0..n)
            .map(|i| {
                if fwd.alpha[(len - 1) * n + i] > 0.0 {
                    1.0
                } else {
                    0.0
                }
            })
            .collect();
        let mut w = vec![0.0; n];
        for t in (0..len).rev() {
            let row = &mut out[t * n..(t + 1) * n];
            for i in 0..n {
                row[i] = fwd.alpha[t * n + i] * beta[i];
            }
            normalize(row);
            if t == 0 {
                break;
            }
            let inv_c = (-fwd.log_scale[t]).exp();
            for j in 0..n {
                w[j] = self.emit[j * self.m + obs[t]] * beta[j] * inv_c;
            }
            for i in 0..n {
                beta[i] = if fwd.alpha[(t - 1) * n + i] == 0.0 {
                    0.0
                } else {
                    (0..n).map(|j| self.trans[i * n + j] * w[j]).sum()
                };
            }
        }
        Ok(out)
    }

    /// Baum-Welch over several sequences, starting from this model.
    pub fn fit(
        &self,
        sequences: &[Vec<usize>],
        options: &HmmFitOptions,
    ) -> Result<HmmFit, BehaviourError> {
        check_sequences(self.m, sequences)?;
        let mut model = self.clone();
        let mut history = Vec::new();
        let mut converged = false;
        let learn = options.learn;
        for _ in 0..options.max_iter {
            let parts: Vec<Result<Counts, BehaviourError>> = sequences
                .par_iter()
                .enumerate()
                .map(|(k, s)| model.counts(s, k, learn.emit))
                .collect();
            let mut total = Counts::zeros(model.n, model.m);
            for p in parts {
                total.add(&p?);
            }
            history.push(total.log_likelihood);
            model.m_step(total, learn);
            let h = history.len();
            if h >= 2 && history[h - 1] - history[h - 2] < options.tol {
                converged = true;
                break;
            }
        }
        Ok(HmmFit {
            model,
            history,
            converged,
        })
    }

    fn m_step(&mut self, counts: Counts, learn: Learn) {
        let (n, m) = (self.n, self.m);
        if learn.start {
            self.start = counts.start;
            normalize(&mut self.start);
        }
        if learn.trans {
            self.trans = counts.trans;
            self.trans.chunks_mut(n).for_each(|r| {
                normalize(r);
            });
        }
        if learn.emit {
            self.emit = counts.emit;
            self.emit.chunks_mut(m).for_each(|r| {
                normalize(r);
            });
        }
    }

    /// Most likely state path (Viterbi, log space) and its joint log-probability; an error when
    /// every path has probability zero.
    pub fn viterbi(&self, obs: &[usize]) -> Result<(f64, Vec<usize>), BehaviourError> {
        check_sequence(self.m, obs, 0)?;
        let (n, m, len) = (self.n, self.m, obs.len());
        let log_start = logs(&self.start);
        let log_trans = logs(&self.trans);
        let log_emit = logs(&self.emit);
        let mut delta: Vec<f64> = (0..n)
            .map(|j| log_start[j] + log_emit[j * m + obs[0]])
            .collect();
        let mut back = vec![0usize; len * n];
        let mut next = vec![0.0; n];
        let mut cand = vec![0.0; n];
        for t in 1..len {
            for j in 0..n {
                for i in 0..n {
                    cand[i] = delta[i] + log_trans[i * n + j];
                }
                let best = argmax(&cand).unwrap_or(0);
                back[t * n + j] = best;
                next[j] = cand[best] + log_emit[j * m + obs[t]];
            }
            std::mem::swap(&mut delta, &mut next);
        }
        let last = argmax(&delta).unwrap_or(0);
        let score = delta[last];
        if score == f64::NEG_INFINITY {
            return Err(BehaviourError::Impossible(
                "every state path has probability zero".into(),
            ));
        }
        let mut path = vec![0usize; len];
        path[len - 1] = last;
        for t in (1..len).rev() {
            path[t - 1] = back[t * n + path[t]];
        }
        Ok((score, path))
    }

    /// Samples `frames` hidden states and symbols with a seeded generator.
    pub fn sample(
        &self,
        frames: usize,
        seed: u64,
    ) -> Result<(Vec<usize>, Vec<usize>), BehaviourError> {
        let (n, m) = (self.n, self.m);
        let mut rng = SplitMix64::new(seed);
        let mut states = Vec::with_capacity(frames);
        let mut symbols = Vec::with_capacity(frames);
        let mut s = categorical(&self.start, &mut rng)
            .ok_or_else(|| invalid("start probabilities are all zero"))?;
        for t in 0..frames {
            if t > 0 {
                s = categorical(&self.trans[s * n..(s + 1) * n], &mut rng).ok_or_else(|| {
                    BehaviourError::Impossible(format!("state {s} has no outgoing transitions"))
                })?;
            }
            let o = categorical(&self.emit[s * m..(s + 1) * m], &mut rng)
                .ok_or_else(|| BehaviourError::Impossible(format!("state {s} emits nothing")))?;
            states.push(s);
            symbols.push(o);
        }
        Ok((states, symbols))
    }
}
