//! Confusion matrices of frame labels: counts of (true action, recognised action).

use serde::{Deserialize, Serialize};

/// `counts[t * n + p]` frames of true class `t` were recognised as `p`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ConfusionCounts {
    /// Number of classes.
    pub classes: usize,
    /// Row-major counts, `classes x classes`.
    pub counts: Vec<u64>,
}

impl ConfusionCounts {
    /// Counts pairs of true and predicted class indices (pairs with a `None` truth are skipped).
    pub fn tally(classes: usize, truth: &[Option<u32>], predicted: &[u32]) -> Self {
        let mut counts = vec![0u64; classes * classes];
        for (t, &p) in truth.iter().zip(predicted) {
            if let Some(t) = *t {
                if (t as usize) < classes && (p as usize) < classes {
                    counts[t as usize * classes + p as usize] += 1;
                }
            }
        }
        Self { classes, counts }
    }

    /// Adds another matrix of the same size.
    pub fn add(&mut self, other: &ConfusionCounts) {
        for (a, b) in self.counts.iter_mut().zip(&other.counts) {
            *a += b;
        }
    }

    /// Frames counted.
    pub fn total(&self) -> u64 {
        self.counts.iter().sum()
    }

    /// Fraction of frames on the diagonal (0 when empty).
    pub fn accuracy(&self) -> f64 {
        let n = self.classes;
        let right: u64 = (0..n).map(|i| self.counts[i * n + i]).sum();
        match self.total() {
            0 => 0.0,
            t => right as f64 / t as f64,
        }
    }

    /// Rows normalised to sum to 1 (a row without frames stays 0): P(recognised | true).
    pub fn row_normalised(&self) -> Vec<f64> {
        let n = self.classes;
        let mut out = vec![0.0; n * n];
        for t in 0..n {
            let row = &self.counts[t * n..(t + 1) * n];
            let sum: u64 = row.iter().sum();
            if sum > 0 {
                for (o, &c) in out[t * n..(t + 1) * n].iter_mut().zip(row) {
                    *o = c as f64 / sum as f64;
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tally_counts_pairs_and_skips_unlabelled() {
        let c = ConfusionCounts::tally(2, &[Some(0), Some(0), Some(1), None], &[0, 1, 1, 0]);
        assert_eq!(c.counts, vec![1, 1, 0, 1]);
        assert_eq!(c.total(), 3);
        assert!((c.accuracy() - 2.0 / 3.0).abs() < 1e-12);
        assert_eq!(c.row_normalised(), vec![0.5, 0.5, 0.0, 1.0]);
    }
}
