//! Explicit-duration HSMM: likelihood, expected counts and Viterbi against brute-force
//! enumeration of segmentations; equivalence with an HMM when durations are geometric; EM
//! monotony; long and contradictory data without NaN.

#![allow(clippy::needless_range_loop)]

use augmg_core::behaviour::{Hmm, Hsmm, HsmmFitOptions};

fn model() -> Hsmm {
    Hsmm::new(
        vec![0.5, 0.3, 0.2],
        vec![0.0, 0.7, 0.3, 0.4, 0.0, 0.6, 0.5, 0.5, 0.0],
        vec![0.7, 0.2, 0.1, 0.1, 0.6, 0.3, 0.2, 0.2, 0.6],
        3,
        vec![
            vec![0.2, 0.5, 0.3],
            vec![0.6, 0.4],
            vec![0.1, 0.2, 0.3, 0.4],
        ],
    )
    .unwrap()
}

/// A segmentation: (state, length) pairs.
type Segs = Vec<(usize, usize)>;

/// Every segmentation of `len` frames (no state follows itself) with its joint probability;
/// the last segment is censored (probability of lasting at least its length).
fn segmentations(h: &Hsmm, obs: &[usize]) -> Vec<(Segs, f64)> {
    let mut out = Vec::new();
    let mut stack: Vec<(Segs, usize, f64)> = Vec::new();
    let (n, m) = (h.n_states(), h.n_symbols());
    for j in 0..n {
        stack.push((vec![], j, h.start()[j]));
    }
    // (segments so far, next state, probability so far)
    while let Some((segs, j, p)) = stack.pop() {
        let used: usize = segs.iter().map(|s| s.1).sum();
        let left = obs.len() - used;
        let pmf = &h.durations()[j];
        for d in 1..=left.min(pmf.len()) {
            let em: f64 = (used..used + d)
                .map(|t| h.emissions()[j * m + obs[t]])
                .product();
            let mut s = segs.clone();
            s.push((j, d));
            if d == left {
                let surv: f64 = pmf[d - 1..].iter().sum();
                out.push((s, p * surv * em));
            } else {
                for k in 0..n {
                    let a = h.transitions()[j * n + k];
                    if a > 0.0 {
                        stack.push((s.clone(), k, p * pmf[d - 1] * em * a));
                    }
                }
            }
        }
    }
    out
}

#[test]
fn likelihood_counts_and_viterbi_match_enumeration() {
    let h = model();
    let obs = [0, 0, 2, 1, 1, 2, 2, 0];
    let all = segmentations(&h, &obs);
    let total: f64 = all.iter().map(|x| x.1).sum();
    let ll = h.log_likelihood_of(&obs).unwrap();
    assert!((ll - total.ln()).abs() < 1e-12, "{ll} vs {}", total.ln());

    let c = h.expected_counts(&obs, 0).unwrap();
    assert!((c.log_likelihood - ll).abs() < 1e-12);
    let mut start = [0.0; 3];
    let mut trans = [0.0; 9];
    let mut dur: Vec<Vec<f64>> = h.durations().iter().map(|d| vec![0.0; d.len()]).collect();
    for (segs, p) in &all {
        let w = p / total;
        start[segs[0].0] += w;
        for k in 1..segs.len() {
            trans[segs[k - 1].0 * 3 + segs[k].0] += w;
        }
        for (k, &(j, d)) in segs.iter().enumerate() {
            if k + 1 < segs.len() {
                dur[j][d - 1] += w;
            } else {
                // Censored: spread over the lengths it may have.
                let pmf = &h.durations()[j];
                let surv: f64 = pmf[d - 1..].iter().sum();
                for (e, q) in pmf.iter().enumerate().skip(d - 1) {
                    dur[j][e] += w * q / surv;
                }
            }
        }
    }
    for j in 0..3 {
        assert!((c.start[j] - start[j]).abs() < 1e-12, "start {j}");
        for d in 0..dur[j].len() {
            assert!(
                (c.durations[j][d] - dur[j][d]).abs() < 1e-12,
                "duration {j} {d}"
            );
        }
    }
    for k in 0..9 {
        assert!((c.trans[k] - trans[k]).abs() < 1e-12, "transition {k}");
    }

    let (best, best_p) = all.iter().fold((vec![], 0.0), |acc, (s, p)| {
        if *p > acc.1 {
            (s.clone(), *p)
        } else {
            acc
        }
    });
    let expected: Vec<usize> = best.iter().flat_map(|&(j, d)| vec![j; d]).collect();
    let (score, path) = h.viterbi(&obs).unwrap();
    assert_eq!(path, expected);
    assert!((score - best_p.ln()).abs() < 1e-12);
}

/// An HSMM with geometric durations (self-transition `a_i`) against the HMM with
/// `A'_ii = a_i`, `A'_ij = (1 - a_i) A_ij`: same likelihood, same Viterbi path.
#[test]
fn geometric_durations_equal_an_hmm() {
    let n = 3;
    let stay = [0.9, 0.8, 0.95];
    let a = [0.0, 0.7, 0.3, 0.4, 0.0, 0.6, 0.5, 0.5, 0.0];
    let start = vec![0.5, 0.3, 0.2];
    let emit = vec![0.7, 0.2, 0.1, 0.1, 0.6, 0.3, 0.2, 0.2, 0.6];
    let mut hmm_a = vec![0.0; 9];
    for i in 0..n {
        for j in 0..n {
            hmm_a[i * n + j] = if i == j {
                stay[i]
            } else {
                (1.0 - stay[i]) * a[i * n + j]
            };
        }
    }
    let hmm = Hmm::new(start.clone(), hmm_a, emit.clone(), 3).unwrap();
    let (_, obs) = hmm.sample(400, 3).unwrap();
    let len = obs.len();
    // Geometric pmf truncated at the sequence length, the tail mass put on the last length.
    let durations: Vec<Vec<f64>> = stay
        .iter()
        .map(|&s| {
            let mut p: Vec<f64> = (1..len).map(|d| (1.0 - s) * s.powi(d as i32 - 1)).collect();
            p.push(s.powi(len as i32 - 1));
            p
        })
        .collect();
    let hsmm = Hsmm::new(start, a.to_vec(), emit, 3, durations).unwrap();
    let l1 = hmm.log_likelihood_of(&obs).unwrap();
    let l2 = hsmm.log_likelihood_of(&obs).unwrap();
    assert!(((l1 - l2) / l1).abs() < 1e-10, "{l1} vs {l2}");
    let (s1, p1) = hmm.viterbi(&obs).unwrap();
    let (s2, p2) = hsmm.viterbi(&obs).unwrap();
    assert_eq!(p1, p2);
    assert!(((s1 - s2) / s1).abs() < 1e-10);
}

#[test]
fn em_never_lowers_the_likelihood() {
    let h = model();
    let seqs: Vec<Vec<usize>> = (0..4)
        .map(|k| (0..200).map(|t| ((t / 3 + k) * 7 + t * t) % 3).collect())
        .collect();
    let fit = h
        .fit(
            &seqs,
            &HsmmFitOptions {
                max_iter: 40,
                tol: f64::NEG_INFINITY,
            },
        )
        .unwrap();
    assert_eq!(fit.history.len(), 40);
    for w in fit.history.windows(2) {
        assert!(w[1] >= w[0] - 1e-9 * w[0].abs(), "EM went down: {w:?}");
    }
    for (i, row) in fit.model.transitions().chunks(3).enumerate() {
        assert_eq!(row[i], 0.0);
        assert!((row.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    }
}

#[test]
fn long_and_contradictory_data_give_no_nan() {
    // State 2 can only start a sequence; the data says "2" for a long stretch in the middle.
    let h = Hsmm::new(
        vec![0.4, 0.3, 0.3],
        vec![0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.5, 0.5, 0.0],
        vec![0.98, 0.01, 0.01, 0.01, 0.98, 0.01, 0.01, 0.01, 0.98],
        3,
        vec![vec![1.0 / 300.0; 300]; 3],
    )
    .unwrap();
    let mut obs = Vec::new();
    for k in 0..40 {
        obs.extend(vec![k % 2; 150]);
    }
    obs.extend(vec![2; 280]);
    for k in 0..40 {
        obs.extend(vec![k % 2; 150]);
    }
    let c = h.expected_counts(&obs, 0).unwrap();
    assert!(c.log_likelihood.is_finite());
    assert!(c.trans.iter().chain(&c.start).all(|v| v.is_finite()));
    assert!(c.durations.iter().flatten().all(|v| v.is_finite()));
    assert!((c.start.iter().sum::<f64>() - 1.0).abs() < 1e-9);
    let (_, path) = h.viterbi(&obs).unwrap();
    assert_eq!(path.len(), obs.len());
    // Impossible data (a run longer than any duration with exact emissions): an error.
    let exact = Hsmm::new(
        vec![0.5, 0.5],
        vec![0.0, 1.0, 1.0, 0.0],
        vec![1.0, 0.0, 0.0, 1.0],
        2,
        vec![vec![0.5, 0.5], vec![0.5, 0.5]],
    )
    .unwrap();
    assert!(exact.expected_counts(&[0, 0, 0, 1], 0).is_err());
    assert_eq!(
        exact.log_likelihood_of(&[0, 0, 0, 1]).unwrap(),
        f64::NEG_INFINITY
    );
    assert!(exact.viterbi(&[0, 0, 0, 1]).is_err());
    // A censored last run may be longer than the allowed durations? No: it must fit too.
    assert!(exact.log_likelihood_of(&[0, 1, 1]).unwrap().is_finite());
}

#[test]
fn bad_parameters_are_refused() {
    let ok_d = vec![vec![1.0], vec![1.0]];
    // Non-zero diagonal.
    assert!(Hsmm::new(
        vec![0.5, 0.5],
        vec![0.5, 0.5, 1.0, 0.0],
        vec![1.0, 1.0],
        1,
        ok_d.clone()
    )
    .is_err());
    // Empty duration distribution.
    assert!(Hsmm::new(
        vec![0.5, 0.5],
        vec![0.0, 1.0, 1.0, 0.0],
        vec![1.0, 1.0],
        1,
        vec![vec![], vec![1.0]]
    )
    .is_err());
    // A never-left state (zero row) is allowed.
    assert!(Hsmm::new(
        vec![0.5, 0.5],
        vec![0.0, 1.0, 0.0, 0.0],
        vec![1.0, 1.0],
        1,
        ok_d
    )
    .is_ok());
}
