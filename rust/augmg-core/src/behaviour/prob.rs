//! Small probability helpers shared by the HMM, the HSMM and the behaviour model.

use super::error::{invalid, BehaviourError};
use crate::rng::SplitMix64;

/// Scaled forward values below this (the predictive total at each frame is 1) are set to zero,
/// so that the masked backward values, bounded by one over them, stay finite (at most 1e250).
/// The probability mass lost this way is below 1e-250 per frame.
pub const FLUSH: f64 = 1e-250;

/// How far a row given by the caller may sum from 1 before it is refused.
pub const ROW_TOLERANCE: f64 = 1e-6;

/// Checks that every value is finite and not negative.
/// Sequence `index` is not empty and its symbols are below `m`.
pub(crate) fn check_sequence(m: usize, obs: &[usize], index: usize) -> Result<(), BehaviourError> {
    if obs.is_empty() {
        return Err(invalid(format!("sequence {index} is empty")));
    }
    if let Some(t) = obs.iter().position(|&o| o >= m) {
        return Err(invalid(format!(
            "sequence {index}, frame {t}: symbol {} is not below {m}",
            obs[t]
        )));
    }
    Ok(())
}

/// At least one sequence, each as [`check_sequence`] wants.
pub(crate) fn check_sequences(m: usize, sequences: &[Vec<usize>]) -> Result<(), BehaviourError> {
    if sequences.is_empty() {
        return Err(invalid("no sequences"));
    }
    for (k, s) in sequences.iter().enumerate() {
        check_sequence(m, s, k)?;
    }
    Ok(())
}

pub(crate) fn check_values(values: &[f64], what: &str) -> Result<(), BehaviourError> {
    match values.iter().position(|v| !v.is_finite() || *v < 0.0) {
        Some(i) => Err(invalid(format!(
            "{what}: entry {i} is {} (probabilities must be finite and >= 0)",
            values[i]
        ))),
        None => Ok(()),
    }
}

/// Checks that `values` holds `rows` rows of `cols` probabilities, each summing to 1.
pub(crate) fn check_rows(
    values: &[f64],
    rows: usize,
    cols: usize,
    what: &str,
) -> Result<(), BehaviourError> {
    if values.len() != rows * cols {
        return Err(invalid(format!(
            "{what}: {} values for {rows} x {cols}",
            values.len()
        )));
    }
    check_values(values, what)?;
    for (r, row) in values.chunks(cols.max(1)).enumerate() {
        let sum: f64 = row.iter().sum();
        if (sum - 1.0).abs() > ROW_TOLERANCE {
            return Err(invalid(format!("{what}: row {r} sums to {sum}, not 1")));
        }
    }
    Ok(())
}

/// Divides `row` by its sum in place and returns the sum; a row summing to 0 stays zero.
pub(crate) fn normalize(row: &mut [f64]) -> f64 {
    let sum: f64 = row.iter().sum();
    if sum > 0.0 {
        row.iter_mut().for_each(|v| *v /= sum);
    }
    sum
}

/// Draws an index with probability proportional to `weights`; `None` if they sum to 0.
pub(crate) fn categorical(weights: &[f64], rng: &mut SplitMix64) -> Option<usize> {
    let total: f64 = weights.iter().sum();
    if total.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
        return None;
    }
    let u = rng.next_f64() * total;
    let mut acc = 0.0;
    let mut last = None;
    for (i, &w) in weights.iter().enumerate() {
        if w > 0.0 {
            acc += w;
            last = Some(i);
            if u < acc {
                return Some(i);
            }
        }
    }
    last
}

/// Natural logarithms of every value (`-inf` for zeros).
pub(crate) fn logs(values: &[f64]) -> Vec<f64> {
    values.iter().map(|v| v.ln()).collect()
}

/// Index of the first maximum (`None` for an empty slice).
pub(crate) fn argmax(values: &[f64]) -> Option<usize> {
    let mut best: Option<usize> = None;
    for (i, &v) in values.iter().enumerate() {
        match best {
            Some(b) if v <= values[b] => {}
            _ => best = Some(i),
        }
    }
    best
}
