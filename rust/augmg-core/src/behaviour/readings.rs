//! Segment readings: recognition errors that come in runs.
//!
//! A recogniser that smooths its frame labels tends to misread a *whole* segment (a walk read
//! as a punch from start to end) rather than scattered frames, which a frame confusion matrix
//! cannot express: it would charge such a segment `P(punch | walk)^length`. Here every segment
//! of true action `a` is first *read* as an action `r` with probability `segment[a][r]`, and
//! each of its frames is then labelled `o` with probability `frame[r][o]`. The HSMM behind it
//! runs on the pairs `(a, r)` (state `a * n + r`) with tied parameters: start
//! `pi[a] * segment[a][r]`, transitions `T[a][b] * segment[b][s]` (zero for `a == b`),
//! durations `p_a(d)` whatever the reading, emissions `frame[r]`. EM re-estimates `pi`, `T`
//! and `p_a` from the pair counts summed over readings; both reading matrices stay fixed.

use super::error::BehaviourError;
use super::hsmm::{duration_pmf, Hsmm, HsmmFit, HsmmFitOptions};
use super::prob::normalize;

/// The two reading matrices over `n` actions and `m` observed labels (row-major).
#[derive(Clone, Debug, PartialEq)]
pub struct Readings {
    n: usize,
    m: usize,
    segment: Vec<f64>,
    frame: Vec<f64>,
}

impl Readings {
    /// From `segment` (n x n, rows summing to 1) and `frame` (n x m, rows summing to 1).
    pub(crate) fn new(n: usize, m: usize, segment: Vec<f64>, frame: Vec<f64>) -> Self {
        debug_assert!(segment.len() == n * n && frame.len() == n * m);
        Readings {
            n,
            m,
            segment,
            frame,
        }
    }

    /// `P(a segment of action a is read as r)`, n x n row-major.
    pub fn segment(&self) -> &[f64] {
        &self.segment
    }

    /// `P(a frame of a segment read as r is labelled o)`, n x m row-major.
    pub fn frame(&self) -> &[f64] {
        &self.frame
    }

    /// The frame labels an action's segments show on average: `sum_r segment[a][r] frame[r]`.
    pub fn marginal(&self) -> Vec<f64> {
        let (n, m) = (self.n, self.m);
        let mut out = vec![0.0; n * m];
        for a in 0..n {
            for r in 0..n {
                let w = self.segment[a * n + r];
                for o in 0..m {
                    out[a * m + o] += w * self.frame[r * m + o];
                }
            }
        }
        out
    }

    /// The HSMM over (action, reading) pairs for an action-level model `base`.
    pub fn expand(&self, base: &Hsmm) -> Hsmm {
        let n = self.n;
        let nx = n * n;
        let (start, trans, dur) = (base.start(), base.transitions(), base.durations());
        let mut start_x = vec![0.0; nx];
        let mut trans_x = vec![0.0; nx * nx];
        let mut emit_x = Vec::with_capacity(nx * self.m);
        let mut dur_x = Vec::with_capacity(nx);
        for a in 0..n {
            for r in 0..n {
                let i = a * n + r;
                start_x[i] = start[a] * self.segment[a * n + r];
                for b in 0..n {
                    for s in 0..n {
                        trans_x[i * nx + b * n + s] = trans[a * n + b] * self.segment[b * n + s];
                    }
                }
                emit_x.extend_from_slice(&self.frame[r * self.m..(r + 1) * self.m]);
                dur_x.push(dur[a].clone());
            }
        }
        Hsmm::from_parts(start_x, trans_x, emit_x, self.m, dur_x)
    }

    /// EM with the pair parameters tied (see the module notes), from action-level `init`.
    pub fn fit(
        &self,
        init: &Hsmm,
        sequences: &[Vec<usize>],
        options: &HsmmFitOptions,
    ) -> Result<HsmmFit, BehaviourError> {
        super::hsmm::em(init.clone(), options, |model| {
            let counts = self.expand(model).counts(sequences)?;
            Ok((counts.log_likelihood, self.collapse(model, &counts)))
        })
    }

    /// The action-level M-step: pair counts summed over readings.
    fn collapse(&self, old: &Hsmm, counts: &super::hsmm::Counts) -> Hsmm {
        let n = self.n;
        let nx = n * n;
        let mut start = vec![0.0; n];
        let mut trans = vec![0.0; n * n];
        let mut dur_counts: Vec<Vec<f64>> = vec![Vec::new(); n];
        for i in 0..nx {
            let a = i / n;
            start[a] += counts.start[i];
            for j in 0..nx {
                let b = j / n;
                if a != b {
                    trans[a * n + b] += counts.trans[i * nx + j];
                }
            }
            let c = &counts.durations[i];
            let acc = &mut dur_counts[a];
            if acc.len() < c.len() {
                acc.resize(c.len(), 0.0);
            }
            acc.iter_mut().zip(c).for_each(|(x, y)| *x += y);
        }
        normalize(&mut start);
        trans.chunks_mut(n).for_each(|row| {
            normalize(row);
        });
        let dur = dur_counts
            .iter()
            .zip(old.durations())
            .map(|(c, o)| duration_pmf(c).unwrap_or_else(|| o.clone()))
            .collect();
        Hsmm::from_parts(start, trans, self.marginal(), old.n_symbols(), dur)
    }
}
