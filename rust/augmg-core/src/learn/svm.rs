//! RBF support vector machines (C-SVC) for frame classification, thesis §4.2: one-vs-all
//! machines, with one-vs-one machines that break ties when several one-vs-all machines say yes.
//!
//! The binary solver is SMO on the dual with second-order working-set selection (Fan, Chen and
//! Lin 2005, as LIBSVM), an LRU cache of kernel columns and parallel column computation; the
//! binary problems of a multi-class model are solved in parallel. Deterministic: no randomness.

use super::error::rows;
use super::kmeans::sq_dist;
use super::{persist, LearnError};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Format version of saved SVM models.
pub const SVM_VERSION: u32 = 1;

/// Smallest curvature used when the kernel gives a non-positive one (LIBSVM's TAU).
const TAU: f64 = 1e-12;

/// The RBF width `gamma` in `K(a, b) = exp(-gamma |a - b|^2)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Gamma {
    /// `1 / (dim * variance of all training values)` (scikit-learn's default "scale").
    Scale,
    /// `1 / dim` (scikit-learn's "auto").
    Auto,
    /// This value.
    Value(f64),
}

/// How classes are separated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Strategy {
    /// The thesis's scheme: one-vs-all machines decide; when several say yes, one-vs-one
    /// machines vote among those; when none says yes, the largest one-vs-all score wins.
    OneVsAllOneVsOne,
    /// One-vs-one voting only (LIBSVM / scikit-learn `SVC`).
    OneVsOne,
    /// One-vs-all only: the largest score wins.
    OneVsAll,
}

impl Strategy {
    /// Parses `"ova_ovo"` (thesis), `"ovo"` or `"ova"`; the error says what is accepted.
    pub fn parse(name: &str) -> Result<Strategy, String> {
        match name {
            "ova_ovo" => Ok(Strategy::OneVsAllOneVsOne),
            "ovo" => Ok(Strategy::OneVsOne),
            "ova" => Ok(Strategy::OneVsAll),
            _ => Err(format!(
                "unknown strategy {name:?}: use 'ova_ovo' (thesis), 'ovo' or 'ova'"
            )),
        }
    }

    /// The name `parse` reads.
    pub fn name(self) -> &'static str {
        match self {
            Strategy::OneVsAllOneVsOne => "ova_ovo",
            Strategy::OneVsOne => "ovo",
            Strategy::OneVsAll => "ova",
        }
    }
}

impl Gamma {
    /// Parses `"scale"` or `"auto"` (a number is [`Gamma::Value`]); the error says what is
    /// accepted.
    pub fn parse(name: &str) -> Result<Gamma, String> {
        match name {
            "scale" => Ok(Gamma::Scale),
            "auto" => Ok(Gamma::Auto),
            _ => Err(format!("gamma {name:?}: a float, 'scale' or 'auto'")),
        }
    }
}

/// SVM training settings.
#[derive(Debug, Clone, PartialEq)]
pub struct SvmParams {
    /// Box constraint C (the thesis gives none; 1 as Matlab's and scikit-learn's default).
    pub c: f64,
    /// RBF width.
    pub gamma: Gamma,
    /// Stopping tolerance on the KKT gap (LIBSVM's eps).
    pub tol: f64,
    /// Kernel-column cache per binary problem, in MiB.
    pub cache_mb: usize,
    /// Multi-class scheme.
    pub strategy: Strategy,
}

impl Default for SvmParams {
    fn default() -> Self {
        Self {
            c: 1.0,
            gamma: Gamma::Scale,
            tol: 1e-3,
            cache_mb: 200,
            strategy: Strategy::OneVsAllOneVsOne,
        }
    }
}

/// One binary machine: decision `sum coef_s K(sv_s, x) - rho`, positive for `pos`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Binary {
    /// Positive class index.
    pos: u32,
    /// Negative class index, or `u32::MAX` for "all other classes".
    neg: u32,
    /// Indices into the model's pooled support vectors.
    sv: Vec<u32>,
    /// alpha_s * y_s for each support vector.
    coef: Vec<f64>,
    /// Offset.
    rho: f64,
}

/// A trained multi-class RBF SVM.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Svm {
    /// Feature dimension.
    pub dim: usize,
    /// The RBF width used.
    pub gamma: f64,
    /// The box constraint used.
    pub c: f64,
    /// Class labels, ascending; class index i means label `classes[i]`.
    pub classes: Vec<u32>,
    /// Multi-class scheme.
    pub strategy: Strategy,
    /// Pooled support vectors, `n_sv x dim`.
    vectors: Vec<f32>,
    /// One-vs-all machines, one per class (empty for `OneVsOne`).
    ova: Vec<Binary>,
    /// One-vs-one machines for class pairs (a, b), a < b, in order (empty for `OneVsAll`).
    ovo: Vec<Binary>,
}

/// Labels and per-class scores for a batch of samples.
#[derive(Debug, Clone, PartialEq)]
pub struct Prediction {
    /// Predicted label of each sample.
    pub labels: Vec<u32>,
    /// `n x classes`: one-vs-all decision values, or one-vs-one votes for `OneVsOne`.
    pub scores: Vec<f64>,
}

/// Result of one binary SMO solve.
struct Solution {
    alpha: Vec<f64>,
    rho: f64,
}

/// Cache of kernel columns over a fixed training subset, evicting the least recently used.
struct KernelCache<'a> {
    x: &'a [f32],
    dim: usize,
    gamma: f32,
    slot_of: Vec<u32>,
    owner: Vec<u32>,
    stamp: Vec<u64>,
    data: Vec<f32>,
    capacity: usize,
    clock: u64,
}

impl<'a> KernelCache<'a> {
    fn new(x: &'a [f32], dim: usize, gamma: f64, cache_mb: usize) -> Self {
        let n = x.len() / dim;
        let per = n * std::mem::size_of::<f32>();
        let capacity = ((cache_mb.max(1) << 20) / per.max(1)).clamp(2, n.max(2));
        Self {
            x,
            dim,
            gamma: gamma as f32,
            slot_of: vec![u32::MAX; n],
            owner: Vec::with_capacity(capacity),
            stamp: Vec::with_capacity(capacity),
            data: Vec::new(),
            capacity,
            clock: 0,
        }
    }

    /// Ensures column `i` is cached; returns its slot.
    fn ensure(&mut self, i: usize) -> usize {
        self.clock += 1;
        let n = self.slot_of.len();
        let s = self.slot_of[i];
        if s != u32::MAX {
            self.stamp[s as usize] = self.clock;
            return s as usize;
        }
        let slot = if self.owner.len() < self.capacity {
            self.owner.push(i as u32);
            self.stamp.push(self.clock);
            self.data.resize(self.owner.len() * n, 0.0);
            self.owner.len() - 1
        } else {
            let mut lru = 0;
            for k in 1..self.stamp.len() {
                if self.stamp[k] < self.stamp[lru] {
                    lru = k;
                }
            }
            self.slot_of[self.owner[lru] as usize] = u32::MAX;
            self.owner[lru] = i as u32;
            self.stamp[lru] = self.clock;
            lru
        };
        self.slot_of[i] = slot as u32;
        let (x, dim, g) = (self.x, self.dim, self.gamma);
        let xi = &x[i * dim..(i + 1) * dim];
        let col = &mut self.data[slot * n..(slot + 1) * n];
        let work = |(c, xs): (&mut [f32], &[f32])| {
            for (v, xt) in c.iter_mut().zip(xs.chunks_exact(dim)) {
                *v = (-g * sq_dist(xi, xt)).exp();
            }
        };
        if n * dim >= 1 << 15 {
            col.par_chunks_mut(256)
                .zip(x.par_chunks(256 * dim))
                .for_each(work);
        } else {
            col.chunks_mut(256).zip(x.chunks(256 * dim)).for_each(work);
        }
        slot
    }

    fn column(&self, slot: usize) -> &[f32] {
        let n = self.slot_of.len();
        &self.data[slot * n..(slot + 1) * n]
    }
}

/// Solves the binary C-SVC dual for rows `x` with labels `y` (+1/-1).
fn solve(
    x: &[f32],
    dim: usize,
    y: &[f64],
    c: f64,
    gamma: f64,
    tol: f64,
    cache_mb: usize,
) -> Solution {
    let n = y.len();
    let mut alpha = vec![0f64; n];
    let mut grad = vec![-1f64; n];
    let mut cache = KernelCache::new(x, dim, gamma, cache_mb);
    let max_iter = (100 * n).max(10_000_000);
    let upper = |a: f64| a >= c;
    let lower = |a: f64| a <= 0.0;
    for _ in 0..max_iter {
        // Working-set selection (WSS2).
        let mut gmax = f64::NEG_INFINITY;
        let mut i = usize::MAX;
        for t in 0..n {
            let in_up = if y[t] > 0.0 {
                !upper(alpha[t])
            } else {
                !lower(alpha[t])
            };
            if in_up {
                let v = -y[t] * grad[t];
                if v >= gmax {
                    gmax = v;
                    i = t;
                }
            }
        }
        if i == usize::MAX {
            break;
        }
        let si = cache.ensure(i);
        let mut gmax2 = f64::NEG_INFINITY;
        let mut j = usize::MAX;
        let mut best = f64::INFINITY;
        {
            let ki = cache.column(si);
            for t in 0..n {
                let in_low = if y[t] > 0.0 {
                    !lower(alpha[t])
                } else {
                    !upper(alpha[t])
                };
                if !in_low {
                    continue;
                }
                let v = -y[t] * grad[t];
                if -v >= gmax2 {
                    gmax2 = -v;
                }
                let b = gmax - v;
                if b > 0.0 {
                    let mut a = 2.0 - 2.0 * ki[t] as f64;
                    if a <= 0.0 {
                        a = TAU;
                    }
                    let obj = -(b * b) / a;
                    if obj <= best {
                        best = obj;
                        j = t;
                    }
                }
            }
        }
        if gmax + gmax2 < tol || j == usize::MAX {
            break;
        }
        let sj = cache.ensure(j);
        let si = cache.ensure(i);
        let kij = cache.column(si)[j] as f64;
        let (old_i, old_j) = (alpha[i], alpha[j]);
        let (mut a_i, mut a_j) = (old_i, old_j);
        let (ai, aj) = (&mut a_i, &mut a_j);
        if y[i] != y[j] {
            let qij = y[i] * y[j] * kij;
            let mut quad = 2.0 + 2.0 * qij;
            if quad <= 0.0 {
                quad = TAU;
            }
            let delta = (-grad[i] - grad[j]) / quad;
            let diff = *ai - *aj;
            *ai += delta;
            *aj += delta;
            if diff > 0.0 {
                if *aj < 0.0 {
                    *aj = 0.0;
                    *ai = diff;
                }
            } else if *ai < 0.0 {
                *ai = 0.0;
                *aj = -diff;
            }
            if diff > 0.0 {
                if *ai > c {
                    *ai = c;
                    *aj = c - diff;
                }
            } else if *aj > c {
                *aj = c;
                *ai = c + diff;
            }
        } else {
            let qij = y[i] * y[j] * kij;
            let mut quad = 2.0 - 2.0 * qij;
            if quad <= 0.0 {
                quad = TAU;
            }
            let delta = (grad[i] - grad[j]) / quad;
            let sum = *ai + *aj;
            *ai -= delta;
            *aj += delta;
            if sum > c {
                if *ai > c {
                    *ai = c;
                    *aj = sum - c;
                }
            } else if *aj < 0.0 {
                *aj = 0.0;
                *ai = sum;
            }
            if sum > c {
                if *aj > c {
                    *aj = c;
                    *ai = sum - c;
                }
            } else if *ai < 0.0 {
                *ai = 0.0;
                *aj = sum;
            }
        }
        let (ai, aj) = (*ai, *aj);
        alpha[i] = ai;
        alpha[j] = aj;
        let di = (ai - old_i) * y[i];
        let dj = (aj - old_j) * y[j];
        let (ki, kj) = (cache.column(si), cache.column(sj));
        for t in 0..n {
            grad[t] += y[t] * (ki[t] as f64 * di + kj[t] as f64 * dj);
        }
    }
    // Offset (LIBSVM calculate_rho).
    let (mut ub, mut lb) = (f64::INFINITY, f64::NEG_INFINITY);
    let (mut sum_free, mut nr_free) = (0f64, 0usize);
    for t in 0..n {
        let yg = y[t] * grad[t];
        if upper(alpha[t]) {
            if y[t] < 0.0 {
                ub = ub.min(yg);
            } else {
                lb = lb.max(yg);
            }
        } else if lower(alpha[t]) {
            if y[t] > 0.0 {
                ub = ub.min(yg);
            } else {
                lb = lb.max(yg);
            }
        } else {
            nr_free += 1;
            sum_free += yg;
        }
    }
    let rho = if nr_free > 0 {
        sum_free / nr_free as f64
    } else {
        (ub + lb) / 2.0
    };
    Solution { alpha, rho }
}

/// A binary problem to solve: training rows `members`, positives where `positive`.
struct Task {
    pos: u32,
    neg: u32,
    members: Vec<usize>,
    positive: Vec<bool>,
}

impl Svm {
    /// Trains on the rows of `x` (`n x dim`) with class labels `y`.
    pub fn train(x: &[f32], dim: usize, y: &[u32], params: &SvmParams) -> Result<Self, LearnError> {
        let n = rows(x.len(), dim, "svm")?;
        if n != y.len() {
            return Err(LearnError::Invalid(format!(
                "svm: {n} samples but {} labels",
                y.len()
            )));
        }
        if x.iter().any(|v| !v.is_finite()) {
            return Err(LearnError::Invalid(
                "svm: features hold NaN or infinity".into(),
            ));
        }
        if params.c.is_nan() || params.c <= 0.0 {
            return Err(LearnError::Invalid(format!(
                "svm: C = {} must be > 0",
                params.c
            )));
        }
        let mut classes: Vec<u32> = y.to_vec();
        classes.sort_unstable();
        classes.dedup();
        if classes.len() < 2 {
            return Err(LearnError::Invalid(
                "svm: needs at least two classes".into(),
            ));
        }
        let index: Vec<u32> = y
            .iter()
            .map(|l| classes.binary_search(l).unwrap() as u32)
            .collect();
        let gamma = match params.gamma {
            Gamma::Value(g) if g > 0.0 => g,
            Gamma::Value(g) => {
                return Err(LearnError::Invalid(format!("svm: gamma = {g} must be > 0")))
            }
            Gamma::Auto => 1.0 / dim as f64,
            Gamma::Scale => {
                let m = x.iter().map(|&v| v as f64).sum::<f64>() / x.len() as f64;
                let var = x.iter().map(|&v| (v as f64 - m).powi(2)).sum::<f64>() / x.len() as f64;
                if var > 0.0 {
                    1.0 / (dim as f64 * var)
                } else {
                    1.0
                }
            }
        };
        let k = classes.len() as u32;
        let mut tasks = Vec::new();
        if params.strategy != Strategy::OneVsOne {
            for c in 0..k {
                tasks.push(Task {
                    pos: c,
                    neg: u32::MAX,
                    members: (0..n).collect(),
                    positive: index.iter().map(|&l| l == c).collect(),
                });
            }
        }
        if params.strategy != Strategy::OneVsAll {
            for a in 0..k {
                for b in a + 1..k {
                    let members: Vec<usize> =
                        (0..n).filter(|&i| index[i] == a || index[i] == b).collect();
                    let positive = members.iter().map(|&i| index[i] == a).collect();
                    tasks.push(Task {
                        pos: a,
                        neg: b,
                        members,
                        positive,
                    });
                }
            }
        }
        let solved: Vec<(Vec<usize>, Vec<f64>, f64)> = tasks
            .par_iter()
            .map(|t| {
                let mut sub = Vec::with_capacity(t.members.len() * dim);
                for &i in &t.members {
                    sub.extend_from_slice(&x[i * dim..(i + 1) * dim]);
                }
                let ys: Vec<f64> = t
                    .positive
                    .iter()
                    .map(|&p| if p { 1.0 } else { -1.0 })
                    .collect();
                let sol = solve(&sub, dim, &ys, params.c, gamma, params.tol, params.cache_mb);
                let mut svs = Vec::new();
                let mut coef = Vec::new();
                for (local, &a) in sol.alpha.iter().enumerate() {
                    if a > 0.0 {
                        svs.push(t.members[local]);
                        coef.push(a * ys[local]);
                    }
                }
                (svs, coef, sol.rho)
            })
            .collect();
        // Pool the support vectors of all machines.
        let mut pooled: Vec<usize> = solved.iter().flat_map(|s| s.0.iter().copied()).collect();
        pooled.sort_unstable();
        pooled.dedup();
        let mut vectors = Vec::with_capacity(pooled.len() * dim);
        for &i in &pooled {
            vectors.extend_from_slice(&x[i * dim..(i + 1) * dim]);
        }
        let mut ova = Vec::new();
        let mut ovo = Vec::new();
        for (t, (svs, coef, rho)) in tasks.iter().zip(solved) {
            let sv = svs
                .iter()
                .map(|i| pooled.binary_search(i).unwrap() as u32)
                .collect();
            let b = Binary {
                pos: t.pos,
                neg: t.neg,
                sv,
                coef,
                rho,
            };
            if t.neg == u32::MAX {
                ova.push(b);
            } else {
                ovo.push(b);
            }
        }
        Ok(Self {
            dim,
            gamma,
            c: params.c,
            classes,
            strategy: params.strategy,
            vectors,
            ova,
            ovo,
        })
    }

    /// Number of pooled support vectors.
    pub fn support_vector_count(&self) -> usize {
        self.vectors.len() / self.dim
    }

    /// Predicted labels of the rows of `x`.
    pub fn predict(&self, x: &[f32]) -> Result<Vec<u32>, LearnError> {
        Ok(self.predict_scores(x)?.labels)
    }

    /// Predicted labels and per-class scores of the rows of `x` (`n x dim`).
    pub fn predict_scores(&self, x: &[f32]) -> Result<Prediction, LearnError> {
        rows(x.len(), self.dim, "svm predict")?;
        let k = self.classes.len();
        let per: Vec<(u32, Vec<f64>)> = x.par_chunks(self.dim).map(|s| self.classify(s)).collect();
        let mut labels = Vec::with_capacity(per.len());
        let mut scores = Vec::with_capacity(per.len() * k);
        for (l, s) in per {
            labels.push(self.classes[l as usize]);
            scores.extend(s);
        }
        Ok(Prediction { labels, scores })
    }

    fn decision(b: &Binary, kernel: &[f64]) -> f64 {
        b.sv.iter()
            .zip(&b.coef)
            .map(|(&s, &c)| c * kernel[s as usize])
            .sum::<f64>()
            - b.rho
    }

    /// Class index and scores for one sample.
    fn classify(&self, s: &[f32]) -> (u32, Vec<f64>) {
        let g = self.gamma as f32;
        let kernel: Vec<f64> = self
            .vectors
            .chunks_exact(self.dim)
            .map(|v| (-g * sq_dist(v, s)).exp() as f64)
            .collect();
        let k = self.classes.len();
        let ovo_winner = |candidates: &[usize], tie: &[f64]| -> usize {
            let mut votes = vec![0usize; k];
            let mut p = 0;
            for a in 0..k {
                for b in a + 1..k {
                    if candidates.contains(&a) && candidates.contains(&b) {
                        let d = Self::decision(&self.ovo[p], &kernel);
                        votes[if d > 0.0 { a } else { b }] += 1;
                    }
                    p += 1;
                }
            }
            let mut best = candidates[0];
            for &c in candidates {
                if votes[c] > votes[best] || (votes[c] == votes[best] && tie[c] > tie[best]) {
                    best = c;
                }
            }
            best
        };
        match self.strategy {
            Strategy::OneVsOne => {
                let mut votes = vec![0f64; k];
                let mut p = 0;
                for a in 0..k {
                    for b in a + 1..k {
                        let d = Self::decision(&self.ovo[p], &kernel);
                        votes[if d > 0.0 { a } else { b }] += 1.0;
                        p += 1;
                    }
                }
                // LIBSVM: most votes, the first class on ties.
                let mut best = 0;
                for c in 1..k {
                    if votes[c] > votes[best] {
                        best = c;
                    }
                }
                (best as u32, votes)
            }
            Strategy::OneVsAll | Strategy::OneVsAllOneVsOne => {
                let scores: Vec<f64> = self
                    .ova
                    .iter()
                    .map(|b| Self::decision(b, &kernel))
                    .collect();
                let mut argmax = 0;
                for c in 1..k {
                    if scores[c] > scores[argmax] {
                        argmax = c;
                    }
                }
                let positive: Vec<usize> = (0..k).filter(|&c| scores[c] > 0.0).collect();
                let pick = if self.strategy == Strategy::OneVsAllOneVsOne && positive.len() >= 2 {
                    ovo_winner(&positive, &scores)
                } else {
                    argmax
                };
                (pick as u32, scores)
            }
        }
    }
}

impl persist::Saved for Svm {
    const KIND: &'static str = "svm";
    const VERSION: u32 = SVM_VERSION;

    fn validate(&self) -> Result<(), String> {
        let k = self.classes.len();
        if self.dim == 0 || !self.vectors.len().is_multiple_of(self.dim) {
            return Err(format!(
                "svm: {} support-vector values are not rows of {}",
                self.vectors.len(),
                self.dim
            ));
        }
        if k == 0 || !self.classes.windows(2).all(|w| w[0] < w[1]) {
            return Err("svm: the classes are not a non-empty ascending list".into());
        }
        if !(self.gamma.is_finite() && self.c.is_finite()) {
            return Err("svm: gamma or C is not a finite number".into());
        }
        let (want_ova, want_ovo) = match self.strategy {
            Strategy::OneVsOne => (0, k * (k - 1) / 2),
            Strategy::OneVsAll => (k, 0),
            Strategy::OneVsAllOneVsOne => (k, k * (k - 1) / 2),
        };
        if self.ova.len() != want_ova || self.ovo.len() != want_ovo {
            return Err(format!(
                "svm: {} one-vs-all and {} one-vs-one machines for {k} classes",
                self.ova.len(),
                self.ovo.len()
            ));
        }
        let n_sv = self.vectors.len() / self.dim;
        for b in self.ova.iter().chain(&self.ovo) {
            let sound = b.sv.len() == b.coef.len()
                && b.sv.iter().all(|&s| (s as usize) < n_sv)
                && (b.pos as usize) < k
                && (b.neg == u32::MAX || (b.neg as usize) < k)
                && b.rho.is_finite()
                && b.coef.iter().all(|c| c.is_finite());
            if !sound {
                return Err(format!(
                    "svm: a machine for class {} refers past the model's {n_sv} support \
                     vectors or {k} classes",
                    b.pos
                ));
            }
        }
        Ok(())
    }
}
