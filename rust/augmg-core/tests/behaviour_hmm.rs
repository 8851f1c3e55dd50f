//! Discrete HMM: forward, Viterbi and posteriors against brute-force enumeration, EM monotony,
//! zero probabilities without NaN, seeded sampling.

#![allow(clippy::needless_range_loop)]

use augmg_core::behaviour::{Hmm, HmmFitOptions, Learn};

fn model() -> Hmm {
    Hmm::new(
        vec![0.5, 0.3, 0.2],
        vec![0.6, 0.3, 0.1, 0.2, 0.5, 0.3, 0.3, 0.3, 0.4],
        vec![0.7, 0.2, 0.1, 0.1, 0.6, 0.3, 0.2, 0.2, 0.6],
        3,
    )
    .unwrap()
}

/// Every state path with its joint probability.
fn paths(h: &Hmm, obs: &[usize]) -> Vec<(Vec<usize>, f64)> {
    let (n, m) = (h.n_states(), h.n_symbols());
    let total = n.pow(obs.len() as u32);
    (0..total)
        .map(|code| {
            let mut c = code;
            let path: Vec<usize> = (0..obs.len())
                .map(|_| {
                    let s = c % n;
                    c /= n;
                    s
                })
                .collect();
            let mut p = h.start()[path[0]] * h.emissions()[path[0] * m + obs[0]];
            for t in 1..obs.len() {
                p *= h.transitions()[path[t - 1] * n + path[t]]
                    * h.emissions()[path[t] * m + obs[t]];
            }
            (path, p)
        })
        .collect()
}

#[test]
fn forward_viterbi_and_posteriors_match_enumeration() {
    let h = model();
    let obs = [0, 2, 1, 1, 0, 2, 2];
    let all = paths(&h, &obs);
    let total: f64 = all.iter().map(|(_, p)| p).sum();
    let ll = h.log_likelihood_of(&obs).unwrap();
    assert!((ll - total.ln()).abs() < 1e-12, "{ll} vs {}", total.ln());
    let (best_path, best_p) = all.iter().fold((vec![], 0.0), |acc, (path, p)| {
        if *p > acc.1 {
            (path.clone(), *p)
        } else {
            acc
        }
    });
    let (score, path) = h.viterbi(&obs).unwrap();
    assert_eq!(path, best_path);
    assert!((score - best_p.ln()).abs() < 1e-12);
    let post = h.posteriors(&obs).unwrap();
    for t in 0..obs.len() {
        for s in 0..3 {
            let p: f64 = all
                .iter()
                .filter(|(q, _)| q[t] == s)
                .map(|(_, p)| p)
                .sum::<f64>()
                / total;
            assert!((post[t * 3 + s] - p).abs() < 1e-12);
        }
    }
}

#[test]
fn baum_welch_increases_likelihood_over_several_sequences() {
    let truth = model();
    let seqs: Vec<Vec<usize>> = (0..5)
        .map(|k| truth.sample(300, 10 + k).unwrap().1)
        .collect();
    let start = Hmm::new(
        vec![1.0 / 3.0; 3],
        vec![0.4, 0.3, 0.3, 0.3, 0.4, 0.3, 0.3, 0.3, 0.4],
        vec![0.5, 0.3, 0.2, 0.2, 0.5, 0.3, 0.3, 0.2, 0.5],
        3,
    )
    .unwrap();
    let fit = start
        .fit(
            &seqs,
            &HmmFitOptions {
                max_iter: 50,
                tol: f64::NEG_INFINITY,
                learn: Learn::default(),
            },
        )
        .unwrap();
    assert_eq!(fit.history.len(), 50);
    for w in fit.history.windows(2) {
        assert!(w[1] >= w[0] - 1e-9, "EM went down: {w:?}");
    }
    let after = fit.model.log_likelihood(&seqs).unwrap();
    assert!(after >= *fit.history.last().unwrap() - 1e-9);
    for row in fit.model.transitions().chunks(3) {
        assert!((row.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    }
}

#[test]
fn zero_probabilities_give_no_nan() {
    // A left-to-right model with zeros everywhere; a long sequence.
    let h = Hmm::new(
        vec![1.0, 0.0, 0.0],
        vec![0.9, 0.1, 0.0, 0.0, 0.9, 0.1, 0.0, 0.0, 1.0],
        vec![1.0, 0.0, 0.0, 0.0, 0.5, 0.5, 0.0, 0.0, 1.0],
        3,
    )
    .unwrap();
    let mut obs = vec![0; 3000];
    obs.extend(vec![1; 4000]);
    obs.extend(vec![2; 3000]);
    let ll = h.log_likelihood_of(&obs).unwrap();
    assert!(ll.is_finite());
    let post = h.posteriors(&obs).unwrap();
    assert!(post.iter().all(|v| v.is_finite()));
    let fit = h
        .fit(
            &[obs.clone()],
            &HmmFitOptions {
                max_iter: 5,
                tol: 0.0,
                learn: Learn::default(),
            },
        )
        .unwrap();
    assert!(fit.model.transitions().iter().all(|v| v.is_finite()));
    assert!(fit.model.emissions().iter().all(|v| v.is_finite()));
    // Impossible data: -inf likelihood, an error from fit and Viterbi, no panic.
    let bad = vec![2, 0];
    assert_eq!(h.log_likelihood_of(&bad).unwrap(), f64::NEG_INFINITY);
    assert!(h
        .fit(std::slice::from_ref(&bad), &HmmFitOptions::default())
        .is_err());
    assert!(h.viterbi(&bad).is_err());
}

#[test]
fn bad_input_is_refused() {
    assert!(Hmm::new(vec![0.5, 0.4], vec![0.5, 0.5, 0.5, 0.5], vec![1.0, 1.0], 1).is_err());
    assert!(Hmm::new(
        vec![0.5, 0.5],
        vec![0.5, 0.5, f64::NAN, 0.5],
        vec![1.0, 1.0],
        1
    )
    .is_err());
    let h = model();
    assert!(h.log_likelihood_of(&[]).is_err());
    assert!(h.log_likelihood_of(&[0, 3]).is_err());
    assert!(h.fit(&[], &HmmFitOptions::default()).is_err());
}

#[test]
fn sampling_is_seeded() {
    let h = model();
    assert_eq!(h.sample(500, 7).unwrap(), h.sample(500, 7).unwrap());
    assert_ne!(h.sample(500, 7).unwrap(), h.sample(500, 8).unwrap());
    // Long-run state frequencies follow the chain's stationary distribution.
    let (states, _) = h.sample(200_000, 1).unwrap();
    let mut pi = [1.0 / 3.0; 3];
    for _ in 0..200 {
        let mut next = [0.0; 3];
        for i in 0..3 {
            for j in 0..3 {
                next[j] += pi[i] * h.transitions()[i * 3 + j];
            }
        }
        pi = next;
    }
    for s in 0..3 {
        let f = states.iter().filter(|&&x| x == s).count() as f64 / states.len() as f64;
        assert!((f - pi[s]).abs() < 0.01, "state {s}: {f} vs {}", pi[s]);
    }
}
