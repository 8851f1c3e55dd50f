//! Frame signatures (thesis §4.2, §6.1.2): word histograms over frames n-2..n+2, and the word
//! co-occurrence "grouping histogram" (Scovanner et al. 2007, §4).
//!
//! Our reading of the thesis: each training window histogram h (over the vocabulary) is one
//! context. The co-occurrence matrix is C = sum over contexts of h h^T with its diagonal set to 0
//! (a word's co-occurrence with itself says nothing about its context), so row i of C is word
//! i's contextual distribution over the other words. Two words are related when the Pearson
//! correlation of their rows exceeds a threshold. The grouping histogram adds, for every word,
//! the counts of its related words to its own: g_i = h_i + sum_{j related to i} h_j. It keeps the
//! vocabulary's length; PCA then reduces it. The thesis gives no threshold; 0.9 is our default
//! (on the rendered six-action set: 0.8 relates ~700 word pairs and costs 5 points of
//! accuracy, 0.9 relates ~40 and matches no grouping).

use super::FeatureError;
use crate::learn::persist;
use nalgebra::DMatrix;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The thesis's window: frames n-2..n+2 (2 on each side).
pub const DEFAULT_HISTOGRAM_WINDOW: usize = 2;

/// Format version of saved groupings.
pub const GROUPING_VERSION: u32 = 1;

/// Word counts over frames `n - window ..= n + window` for every frame n, `frames x vocab_size`
/// row-major; `frame_of[i]` is the frame of the i-th word `words[i]`.
pub fn frame_histograms(
    frame_of: &[u32],
    words: &[u32],
    frames: usize,
    vocab_size: usize,
    window: usize,
) -> Result<Vec<f32>, FeatureError> {
    if frame_of.len() != words.len() {
        return Err(FeatureError::Invalid(format!(
            "histograms: {} frame indices for {} words",
            frame_of.len(),
            words.len()
        )));
    }
    let mut per_frame: Vec<Vec<u32>> = vec![Vec::new(); frames];
    for (&f, &w) in frame_of.iter().zip(words) {
        if f as usize >= frames || w as usize >= vocab_size {
            return Err(FeatureError::Invalid(format!(
                "histograms: word {w} at frame {f} outside {vocab_size} words x {frames} frames"
            )));
        }
        per_frame[f as usize].push(w);
    }
    let mut out = vec![0f32; frames * vocab_size];
    out.par_chunks_mut(vocab_size.max(1))
        .enumerate()
        .for_each(|(n, h)| {
            let lo = n.saturating_sub(window);
            let hi = (n + window).min(frames.saturating_sub(1));
            for f in &per_frame[lo..=hi] {
                for &w in f {
                    h[w as usize] += 1.0;
                }
            }
        });
    Ok(out)
}

/// Grouping settings.
#[derive(Debug, Clone, PartialEq)]
pub struct GroupingParams {
    /// Words whose co-occurrence rows correlate above this are related (no thesis value).
    pub threshold: f32,
}

impl Default for GroupingParams {
    fn default() -> Self {
        Self { threshold: 0.9 }
    }
}

/// Related words learned from training histograms; turns a histogram into a grouping histogram.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WordGrouping {
    /// Vocabulary size.
    pub vocab_size: usize,
    /// Correlation threshold used.
    pub threshold: f32,
    /// For each word, the other words related to it (ascending).
    pub related: Vec<Vec<u32>>,
}

impl WordGrouping {
    /// Learns related words from window histograms (`n x vocab_size`, e.g. [`frame_histograms`]).
    pub fn fit(
        histograms: &[f32],
        vocab_size: usize,
        params: &GroupingParams,
    ) -> Result<Self, FeatureError> {
        if vocab_size == 0 || !histograms.len().is_multiple_of(vocab_size) {
            return Err(FeatureError::Invalid(format!(
                "grouping: {} values are not rows of {vocab_size}",
                histograms.len()
            )));
        }
        let k = vocab_size;
        let mut co = vec![0f64; k * k];
        let mut nz: Vec<(usize, f64)> = Vec::new();
        for h in histograms.chunks_exact(k) {
            nz.clear();
            nz.extend(
                h.iter()
                    .enumerate()
                    .filter(|(_, &v)| v != 0.0)
                    .map(|(i, &v)| (i, v as f64)),
            );
            for &(i, a) in &nz {
                let row = &mut co[i * k..(i + 1) * k];
                for &(j, b) in &nz {
                    if i != j {
                        row[j] += a * b;
                    }
                }
            }
        }
        // Centre and normalise each row; correlation = dot products of the normalised rows.
        let mut active = vec![false; k];
        let z = DMatrix::<f32>::from_fn(k, k, |i, j| {
            let row = &co[i * k..(i + 1) * k];
            let mean = row.iter().sum::<f64>() / k as f64;
            let norm = row
                .iter()
                .map(|v| (v - mean) * (v - mean))
                .sum::<f64>()
                .sqrt();
            if norm > 0.0 {
                ((row[j] - mean) / norm) as f32
            } else {
                0.0
            }
        });
        for (i, a) in active.iter_mut().enumerate() {
            *a = z.row(i).iter().any(|&v| v != 0.0);
        }
        let corr = &z * z.transpose();
        let related = (0..k)
            .map(|i| {
                if !active[i] {
                    return Vec::new();
                }
                (0..k)
                    .filter(|&j| j != i && active[j] && corr[(i, j)] > params.threshold)
                    .map(|j| j as u32)
                    .collect()
            })
            .collect();
        Ok(Self {
            vocab_size: k,
            threshold: params.threshold,
            related,
        })
    }

    /// A grouping that relates no words (grouping histogram = histogram).
    pub fn identity(vocab_size: usize) -> Self {
        Self {
            vocab_size,
            threshold: f32::INFINITY,
            related: vec![Vec::new(); vocab_size],
        }
    }

    /// Number of related (ordered) word pairs.
    pub fn pair_count(&self) -> usize {
        self.related.iter().map(Vec::len).sum()
    }

    /// Grouping histograms of the rows of `histograms` (`n x vocab_size`).
    pub fn transform(&self, histograms: &[f32]) -> Result<Vec<f32>, FeatureError> {
        let k = self.vocab_size;
        if !histograms.len().is_multiple_of(k) {
            return Err(FeatureError::Invalid(format!(
                "grouping: {} values are not rows of {k}",
                histograms.len()
            )));
        }
        let mut out = histograms.to_vec();
        out.par_chunks_mut(k)
            .zip(histograms.par_chunks(k))
            .for_each(|(g, h)| {
                for (i, rel) in self.related.iter().enumerate() {
                    for &j in rel {
                        g[i] += h[j as usize];
                    }
                }
            });
        Ok(out)
    }
}

impl persist::Saved for WordGrouping {
    const KIND: &'static str = "word-grouping";
    const VERSION: u32 = GROUPING_VERSION;

    fn validate(&self) -> Result<(), String> {
        let k = self.vocab_size;
        if self.related.len() != k || self.related.iter().flatten().any(|&j| j as usize >= k) {
            return Err(format!(
                "word grouping: related words outside its {k} words (a damaged or crafted file)"
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn window_counts_neighbours() {
        let frames = [0, 1, 2, 4];
        let words = [0, 1, 1, 2];
        let h = frame_histograms(&frames, &words, 5, 3, 1).unwrap();
        assert_eq!(&h[0..3], &[1.0, 1.0, 0.0]); // frames 0..=1
        assert_eq!(&h[3..6], &[1.0, 2.0, 0.0]); // frames 0..=2
        assert_eq!(&h[12..15], &[0.0, 0.0, 1.0]); // frames 3..=4
    }

    #[test]
    fn words_seen_together_are_grouped() {
        // Words 0 and 1 always appear with 2 and 3; words 4 and 5 with 6 and 7.
        let k = 8;
        let mut hs = Vec::new();
        for f in 0..40 {
            let mut h = vec![0f32; k];
            let base = if f % 2 == 0 { 0 } else { 4 };
            for w in 0..4 {
                h[base + w] = 1.0 + ((f + w) % 3) as f32;
            }
            hs.extend(h);
        }
        let g = WordGrouping::fit(&hs, k, &GroupingParams { threshold: 0.5 }).unwrap();
        assert!(
            g.related[0].contains(&1) && !g.related[0].contains(&4),
            "{:?}",
            g.related
        );
        let out = g.transform(&hs[..k]).unwrap();
        assert!(out[0] > hs[0]);
        assert_eq!(out[4], 0.0);
    }
}
