//! Window smoothing of per-frame labels (thesis §4.3, §6.1.3): each frame takes the majority label
//! of the frames in a window around it, so short, abrupt label changes count as errors.

use std::collections::HashMap;

/// The thesis's window length: 6 frames (its actions last 6-10 frames at 20 fps).
pub const DEFAULT_SMOOTHING_WINDOW: usize = 6;

/// Majority vote over a window of `window` frames around each frame: frames
/// `n - window/2 ..= n + (window-1)/2` (for 6: n-3..=n+2), clipped to the sequence.
///
/// Ties keep the frame's own label when it is among the most frequent, else take the tied label
/// nearest in time (earlier first). `window <= 1` returns the labels unchanged.
pub fn smooth_labels(labels: &[u32], window: usize) -> Vec<u32> {
    if window <= 1 || labels.len() < 2 {
        return labels.to_vec();
    }
    let before = window / 2;
    let after = (window - 1) / 2;
    let n = labels.len();
    let mut counts: HashMap<u32, usize> = HashMap::new();
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let lo = i.saturating_sub(before);
        let hi = (i + after).min(n - 1);
        counts.clear();
        for &l in &labels[lo..=hi] {
            *counts.entry(l).or_insert(0) += 1;
        }
        let best = counts.values().copied().max().unwrap_or(0);
        let own = labels[i];
        if counts.get(&own) == Some(&best) {
            out.push(own);
            continue;
        }
        let mut pick = own;
        'search: for d in 1..=before.max(after) {
            for j in [i.checked_sub(d), Some(i + d)].into_iter().flatten() {
                if j >= lo && j <= hi && counts.get(&labels[j]) == Some(&best) {
                    pick = labels[j];
                    break 'search;
                }
            }
        }
        out.push(pick);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn removes_a_short_glitch() {
        let labels = [0, 0, 0, 0, 1, 0, 0, 0, 2, 2, 2, 2, 2, 2];
        let s = smooth_labels(&labels, 6);
        assert_eq!(s[4], 0);
        assert_eq!(&s[10..], &[2, 2, 2, 2]);
    }

    #[test]
    fn window_one_is_identity() {
        let labels = [3, 1, 2];
        assert_eq!(smooth_labels(&labels, 1), labels.to_vec());
        assert_eq!(smooth_labels(&[], 6), Vec::<u32>::new());
    }
}
