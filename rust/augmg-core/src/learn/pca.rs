//! Principal component analysis by eigendecomposition of the covariance (or, with fewer samples
//! than features, of the Gram matrix), with components kept by count or by explained variance.

use super::error::rows;
use super::{persist, LearnError};
use nalgebra::{DMatrix, SymmetricEigen};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Format version of saved PCA models.
pub const PCA_VERSION: u32 = 1;

/// How many principal components to keep.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Components {
    /// Exactly this many (at most the data's rank bound min(n, dim)).
    Count(usize),
    /// The fewest whose explained-variance fraction exceeds this (0 < f <= 1), as scikit-learn.
    Variance(f64),
}

impl Default for Components {
    /// Keep 95% of the variance (the thesis gives no value).
    fn default() -> Self {
        Components::Variance(0.95)
    }
}

/// A fitted PCA: `transform(x) = (x - mean) . components^T`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Pca {
    /// Input dimension.
    pub dim: usize,
    /// Per-feature mean of the training data.
    pub mean: Vec<f64>,
    /// Principal axes, `m x dim` row-major, by decreasing variance; the largest-magnitude entry
    /// of each is positive (a fixed sign convention).
    pub components: Vec<f64>,
    /// Variance along each axis (eigenvalue / (n - 1)).
    pub explained_variance: Vec<f64>,
    /// Fraction of the total variance along each axis.
    pub explained_variance_ratio: Vec<f64>,
}

impl Pca {
    /// Fits the rows of `data` (`n x dim`).
    pub fn fit(data: &[f32], dim: usize, keep: Components) -> Result<Self, LearnError> {
        let n = rows(data.len(), dim, "pca")?;
        if n < 2 {
            return Err(LearnError::Invalid("pca: needs at least 2 samples".into()));
        }
        if data.iter().any(|v| !v.is_finite()) {
            return Err(LearnError::Invalid(
                "pca: data holds NaN or infinity".into(),
            ));
        }
        let mut mean = vec![0f64; dim];
        for r in data.chunks_exact(dim) {
            for (m, &v) in mean.iter_mut().zip(r) {
                *m += v as f64;
            }
        }
        mean.iter_mut().for_each(|m| *m /= n as f64);
        let centred = DMatrix::from_fn(n, dim, |i, j| data[i * dim + j] as f64 - mean[j]);
        let (values, vectors) = if n >= dim {
            let cov = centred.tr_mul(&centred);
            let eig = SymmetricEigen::new(cov);
            (eig.eigenvalues, eig.eigenvectors)
        } else {
            // Gram trick: eigenvectors u of X X^T give axes X^T u / |X^T u|.
            let gram = &centred * centred.transpose();
            let eig = SymmetricEigen::new(gram);
            let mut axes = centred.tr_mul(&eig.eigenvectors);
            for mut c in axes.column_iter_mut() {
                let norm = c.norm();
                if norm > 0.0 {
                    c /= norm;
                }
            }
            (eig.eigenvalues, axes)
        };
        let mut order: Vec<usize> = (0..values.len()).collect();
        order.sort_by(|&a, &b| values[b].total_cmp(&values[a]).then(a.cmp(&b)));
        let denom = (n - 1) as f64;
        let variance: Vec<f64> = order.iter().map(|&i| values[i].max(0.0) / denom).collect();
        let total: f64 = centred.iter().map(|v| v * v).sum::<f64>() / denom;
        let ratio: Vec<f64> = variance
            .iter()
            .map(|v| if total > 0.0 { v / total } else { 0.0 })
            .collect();
        let limit = n.min(dim);
        let m = match keep {
            Components::Count(c) => {
                if c == 0 || c > limit {
                    return Err(LearnError::Invalid(format!(
                        "pca: {c} components requested, 1..={limit} possible"
                    )));
                }
                c
            }
            Components::Variance(f) => {
                if !(f > 0.0 && f <= 1.0) {
                    return Err(LearnError::Invalid(format!(
                        "pca: variance fraction {f} is not in (0, 1]"
                    )));
                }
                let mut acc = 0.0;
                let mut below = 0;
                for r in &ratio[..limit] {
                    acc += r;
                    if acc <= f {
                        below += 1;
                    }
                }
                (below + 1).min(limit)
            }
        };
        let mut components = Vec::with_capacity(m * dim);
        for &i in &order[..m] {
            let col = vectors.column(i);
            let mut big = 0;
            for j in 1..dim {
                if col[j].abs() > col[big].abs() {
                    big = j;
                }
            }
            let sign = if col[big] < 0.0 { -1.0 } else { 1.0 };
            components.extend(col.iter().map(|v| v * sign));
        }
        Ok(Self {
            dim,
            mean,
            explained_variance: variance[..m].to_vec(),
            explained_variance_ratio: ratio[..m].to_vec(),
            components,
        })
    }

    /// Number of kept components.
    pub fn n_components(&self) -> usize {
        self.explained_variance.len()
    }

    /// Projects the rows of `data` (`n x dim`) onto the components (`n x m`).
    pub fn transform(&self, data: &[f32]) -> Result<Vec<f32>, LearnError> {
        let dim = self.dim;
        rows(data.len(), dim, "pca transform")?;
        let m = self.n_components();
        let mut out = vec![0f32; data.len() / dim * m];
        out.par_chunks_mut(m.max(1))
            .zip(data.par_chunks(dim))
            .for_each(|(o, x)| {
                let centred: Vec<f64> = x
                    .iter()
                    .zip(&self.mean)
                    .map(|(&v, m)| v as f64 - m)
                    .collect();
                for (c, ov) in o.iter_mut().enumerate() {
                    let axis = &self.components[c * dim..(c + 1) * dim];
                    *ov = axis.iter().zip(&centred).map(|(a, b)| a * b).sum::<f64>() as f32;
                }
            });
        Ok(out)
    }
}

impl persist::Saved for Pca {
    const KIND: &'static str = "pca";
    const VERSION: u32 = PCA_VERSION;

    fn validate(&self) -> Result<(), String> {
        let m = self.n_components();
        if self.dim == 0
            || self.mean.len() != self.dim
            || self.components.len() != m * self.dim
            || self.explained_variance_ratio.len() != m
        {
            return Err(format!(
                "pca: {} means and {} axis values do not fit {m} components of dimension {}",
                self.mean.len(),
                self.components.len(),
                self.dim
            ));
        }
        Ok(())
    }
}
