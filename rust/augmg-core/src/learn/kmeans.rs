//! Flat k-means: greedy k-means++ initialisation and Lloyd iterations with the same stopping rule
//! and empty-cluster handling as scikit-learn's `KMeans`, parallel over points and deterministic
//! for a seed (partial results are merged in a fixed order).

use super::error::rows;
use super::rng::{derive_seed, Rng};
use super::LearnError;
use rayon::prelude::*;

/// Points per parallel task in the assignment step (fixed, so results do not depend on threads).
const CHUNK: usize = 512;

/// k-means settings; defaults are scikit-learn's.
#[derive(Debug, Clone, PartialEq)]
pub struct KMeansParams {
    /// Number of clusters.
    pub k: usize,
    /// Most Lloyd iterations per run.
    pub max_iter: usize,
    /// Stop when the summed squared centre shift is below `tol` x the mean feature variance.
    pub tol: f64,
    /// Independent runs (different seeds); the lowest inertia wins.
    pub n_init: usize,
    /// Seed of the run(s).
    pub seed: u64,
}

impl Default for KMeansParams {
    fn default() -> Self {
        Self {
            k: 8,
            max_iter: 300,
            tol: 1e-4,
            n_init: 1,
            seed: 0,
        }
    }
}

/// A fitted k-means model.
#[derive(Debug, Clone, PartialEq)]
pub struct KMeans {
    /// Dimension of the points.
    pub dim: usize,
    /// Cluster centres, `k x dim` row-major.
    pub centers: Vec<f32>,
    /// Cluster of each training point.
    pub labels: Vec<u32>,
    /// Sum of squared distances of the points to their centres.
    pub inertia: f64,
    /// Lloyd iterations of the winning run.
    pub iterations: usize,
}

impl KMeans {
    /// Number of clusters.
    pub fn k(&self) -> usize {
        self.centers.len() / self.dim
    }

    /// The nearest centre of each row of `data`.
    pub fn predict(&self, data: &[f32]) -> Vec<u32> {
        data.par_chunks(self.dim)
            .map(|x| nearest(x, &self.centers, self.dim).0 as u32)
            .collect()
    }
}

/// Squared Euclidean distance (8 lanes so the compiler vectorises it).
#[inline]
pub fn sq_dist(a: &[f32], b: &[f32]) -> f32 {
    let mut acc = [0f32; 8];
    let ca = a.chunks_exact(8);
    let cb = b.chunks_exact(8);
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for l in 0..8 {
            let d = x[l] - y[l];
            acc[l] += d * d;
        }
    }
    let mut s = ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7]));
    for (x, y) in ra.iter().zip(rb) {
        let d = x - y;
        s += d * d;
    }
    s
}

/// Index of and squared distance to the nearest of the `centers` (rows of `dim`).
#[inline]
pub fn nearest(x: &[f32], centers: &[f32], dim: usize) -> (usize, f32) {
    let mut best = (0, f32::INFINITY);
    for (j, c) in centers.chunks_exact(dim).enumerate() {
        let d = sq_dist(x, c);
        if d < best.1 {
            best = (j, d);
        }
    }
    best
}

/// Clusters the rows of `data` (`n x dim`) into `params.k` clusters.
pub fn kmeans(data: &[f32], dim: usize, params: &KMeansParams) -> Result<KMeans, LearnError> {
    let n = rows(data.len(), dim, "kmeans")?;
    if params.k == 0 || params.k > n {
        return Err(LearnError::Invalid(format!(
            "kmeans: k = {} needs 1..={n} (the number of points)",
            params.k
        )));
    }
    if data.iter().any(|v| !v.is_finite()) {
        return Err(LearnError::Invalid(
            "kmeans: data holds NaN or infinity".into(),
        ));
    }
    let tol = params.tol * mean_variance(data, dim);
    let mut best: Option<KMeans> = None;
    for run in 0..params.n_init.max(1) {
        let seed = if run == 0 {
            params.seed
        } else {
            derive_seed(params.seed, run as u64)
        };
        let mut rng = Rng::new(seed);
        let init = kmeans_plus_plus(data, dim, params.k, &mut rng);
        let fit = lloyd(data, dim, init, params.max_iter, tol);
        if best.as_ref().is_none_or(|b| fit.inertia < b.inertia) {
            best = Some(fit);
        }
    }
    Ok(best.expect("at least one run"))
}

/// Mean over features of the per-feature variance (scikit-learn's tolerance scale).
fn mean_variance(data: &[f32], dim: usize) -> f64 {
    let n = (data.len() / dim) as f64;
    let mut mean = vec![0f64; dim];
    for row in data.chunks_exact(dim) {
        for (m, &v) in mean.iter_mut().zip(row) {
            *m += v as f64;
        }
    }
    mean.iter_mut().for_each(|m| *m /= n);
    let mut var = 0f64;
    for row in data.chunks_exact(dim) {
        for (m, &v) in mean.iter().zip(row) {
            let d = v as f64 - m;
            var += d * d;
        }
    }
    var / n / dim as f64
}

/// Greedy k-means++ (Arthur and Vassilvitskii; 2 + ln k candidates per step, as scikit-learn).
pub fn kmeans_plus_plus(data: &[f32], dim: usize, k: usize, rng: &mut Rng) -> Vec<f32> {
    let n = data.len() / dim;
    let row = |i: usize| &data[i * dim..(i + 1) * dim];
    let trials = 2 + (k as f64).ln().floor() as usize;
    let mut centers = Vec::with_capacity(k * dim);
    let first = rng.below(n);
    centers.extend_from_slice(row(first));
    let mut closest: Vec<f32> = data
        .par_chunks(dim)
        .map(|x| sq_dist(x, row(first)))
        .collect();
    let mut cumulative = vec![0f64; n];
    for _ in 1..k {
        let mut acc = 0f64;
        for (c, &d) in cumulative.iter_mut().zip(&closest) {
            acc += d as f64;
            *c = acc;
        }
        let candidates: Vec<usize> = (0..trials)
            .map(|_| {
                let r = rng.next_f64() * acc;
                cumulative.partition_point(|&c| c <= r).min(n - 1)
            })
            .collect();
        // Potential of each candidate: sum over points of min(closest, d(point, candidate)).
        let pots: Vec<f64> = candidates
            .par_iter()
            .map(|&c| {
                let cr = row(c);
                data.chunks(dim * CHUNK)
                    .zip(closest.chunks(CHUNK))
                    .map(|(xs, ds)| {
                        xs.chunks_exact(dim)
                            .zip(ds)
                            .map(|(x, &d)| sq_dist(x, cr).min(d) as f64)
                            .sum::<f64>()
                    })
                    .sum()
            })
            .collect();
        let mut pick = 0;
        for t in 1..trials {
            if pots[t] < pots[pick] {
                pick = t;
            }
        }
        let chosen = row(candidates[pick]);
        centers.extend_from_slice(chosen);
        closest
            .par_chunks_mut(CHUNK)
            .zip(data.par_chunks(dim * CHUNK))
            .for_each(|(ds, xs)| {
                for (d, x) in ds.iter_mut().zip(xs.chunks_exact(dim)) {
                    *d = d.min(sq_dist(x, chosen));
                }
            });
    }
    centers
}

/// Assigns each point to its nearest centre; returns the squared distance of each.
fn assign(data: &[f32], dim: usize, centers: &[f32], labels: &mut [u32]) -> Vec<f32> {
    let mut dist = vec![0f32; labels.len()];
    labels
        .par_chunks_mut(CHUNK)
        .zip(dist.par_chunks_mut(CHUNK))
        .zip(data.par_chunks(dim * CHUNK))
        .for_each(|((ls, ds), xs)| {
            for ((l, d), x) in ls.iter_mut().zip(ds.iter_mut()).zip(xs.chunks_exact(dim)) {
                let (j, dd) = nearest(x, centers, dim);
                *l = j as u32;
                *d = dd;
            }
        });
    dist
}

/// Lloyd iterations from `centers` until labels stop changing, the centre shift falls below
/// `tol`, or `max_iter`; a final assignment makes labels and inertia match the centres.
fn lloyd(data: &[f32], dim: usize, mut centers: Vec<f32>, max_iter: usize, tol: f64) -> KMeans {
    let n = data.len() / dim;
    let k = centers.len() / dim;
    let mut labels = vec![u32::MAX; n];
    let mut old_labels = vec![u32::MAX; n];
    let mut iterations = 0;
    for it in 0..max_iter.max(1) {
        iterations = it + 1;
        let dist = assign(data, dim, &centers, &mut labels);
        let mut sums = vec![0f64; k * dim];
        let mut counts = vec![0usize; k];
        for (x, &l) in data.chunks_exact(dim).zip(&labels) {
            let s = &mut sums[l as usize * dim..(l as usize + 1) * dim];
            for (a, &v) in s.iter_mut().zip(x) {
                *a += v as f64;
            }
            counts[l as usize] += 1;
        }
        relocate_empty(data, dim, &labels, &dist, &mut sums, &mut counts);
        let mut shift = 0f64;
        for j in 0..k {
            let c = &mut centers[j * dim..(j + 1) * dim];
            if counts[j] == 0 {
                continue;
            }
            let inv = 1.0 / counts[j] as f64;
            for (cv, &s) in c.iter_mut().zip(&sums[j * dim..(j + 1) * dim]) {
                let nv = (s * inv) as f32;
                let d = (nv - *cv) as f64;
                shift += d * d;
                *cv = nv;
            }
        }
        if labels == old_labels || shift <= tol {
            break;
        }
        old_labels.copy_from_slice(&labels);
    }
    let dist = assign(data, dim, &centers, &mut labels);
    let inertia = dist.iter().map(|&d| d as f64).sum();
    KMeans {
        dim,
        centers,
        labels,
        inertia,
        iterations,
    }
}

/// Gives each empty cluster the point farthest from its centre (as scikit-learn does).
fn relocate_empty(
    data: &[f32],
    dim: usize,
    labels: &[u32],
    dist: &[f32],
    sums: &mut [f64],
    counts: &mut [usize],
) {
    let empty: Vec<usize> = (0..counts.len()).filter(|&j| counts[j] == 0).collect();
    if empty.is_empty() {
        return;
    }
    let mut order: Vec<usize> = (0..labels.len()).collect();
    order.sort_by(|&a, &b| dist[b].total_cmp(&dist[a]).then(a.cmp(&b)));
    let mut next = 0;
    for j in empty {
        while next < order.len() && counts[labels[order[next]] as usize] <= 1 {
            next += 1;
        }
        let Some(&i) = order.get(next) else { break };
        next += 1;
        let old = labels[i] as usize;
        let x = &data[i * dim..(i + 1) * dim];
        for (d, &v) in x.iter().enumerate() {
            sums[old * dim + d] -= v as f64;
            sums[j * dim + d] = v as f64;
        }
        counts[old] -= 1;
        counts[j] = 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn blobs(seed: u64, per: usize, centers: &[[f32; 2]]) -> Vec<f32> {
        let mut r = Rng::new(seed);
        let mut out = Vec::new();
        for c in centers {
            for _ in 0..per {
                out.push(c[0] + 0.3 * r.normal() as f32);
                out.push(c[1] + 0.3 * r.normal() as f32);
            }
        }
        out
    }

    #[test]
    fn finds_separated_blobs() {
        let data = blobs(1, 100, &[[0.0, 0.0], [5.0, 5.0], [-5.0, 5.0]]);
        let fit = kmeans(
            &data,
            2,
            &KMeansParams {
                k: 3,
                ..Default::default()
            },
        )
        .unwrap();
        let mut sizes = [0; 3];
        for &l in &fit.labels {
            sizes[l as usize] += 1;
        }
        assert_eq!(sizes, [100, 100, 100]);
        assert!(fit.inertia < 300.0 * 2.0 * 0.09 * 1.3);
    }

    #[test]
    fn same_seed_same_model() {
        let data = blobs(2, 200, &[[0.0, 0.0], [1.0, 1.0], [2.0, 0.0], [0.0, 2.0]]);
        let p = KMeansParams {
            k: 6,
            seed: 9,
            ..Default::default()
        };
        assert_eq!(kmeans(&data, 2, &p).unwrap(), kmeans(&data, 2, &p).unwrap());
    }

    #[test]
    fn rejects_bad_k() {
        assert!(kmeans(
            &[0.0, 1.0],
            1,
            &KMeansParams {
                k: 3,
                ..Default::default()
            }
        )
        .is_err());
    }
}
