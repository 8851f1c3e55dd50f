//! Behaviour model: transitions recovered through 30% frame noise (symmetric and skewed
//! confusion) better than counting label changes; durations; seeded sampling; save/load; errors.

use std::collections::BTreeMap;
use std::time::Instant;

use augmg_core::behaviour::{BehaviourModel, ConfusionRates, FitOptions};
use augmg_core::rng::SplitMix64;

const NAMES: [&str; 5] = ["jab", "hook", "uppercut", "defend", "kick"];
const CHAIN: [[f64; 5]; 5] = [
    [0.0, 0.5, 0.2, 0.2, 0.1],
    [0.3, 0.0, 0.4, 0.2, 0.1],
    [0.1, 0.2, 0.0, 0.6, 0.1],
    [0.5, 0.1, 0.1, 0.0, 0.3],
    [0.25, 0.25, 0.25, 0.25, 0.0],
];
/// Per-action segment lengths (frames at 20 fps): uniform in [lo, hi].
const LENGTHS: [(usize, usize); 5] = [(20, 40), (30, 60), (20, 30), (40, 60), (25, 50)];

fn pick(w: &[f64], rng: &mut SplitMix64) -> usize {
    let u = rng.next_f64() * w.iter().sum::<f64>();
    let mut acc = 0.0;
    for (i, &x) in w.iter().enumerate() {
        acc += x;
        if u < acc {
            return i;
        }
    }
    w.len() - 1
}

/// True per-frame action indices of one performance of `frames` frames.
fn performance(frames: usize, rng: &mut SplitMix64) -> Vec<usize> {
    let mut out = Vec::with_capacity(frames);
    let mut a = rng.below(5);
    while out.len() < frames {
        let (lo, hi) = LENGTHS[a];
        let d = lo + rng.below(hi - lo + 1);
        out.extend(std::iter::repeat_n(a, d));
        a = pick(&CHAIN[a], rng);
    }
    out.truncate(frames);
    out
}

fn symmetric() -> Vec<Vec<f64>> {
    (0..5)
        .map(|i| (0..5).map(|j| if i == j { 0.7 } else { 0.075 }).collect())
        .collect()
}

/// Each action is read right 70% of the time; its errors mostly go to one other action.
fn skewed() -> Vec<Vec<f64>> {
    (0..5)
        .map(|i| {
            (0..5)
                .map(|j| {
                    if i == j {
                        0.7
                    } else if j == (i + 1) % 5 {
                        0.24
                    } else {
                        0.02
                    }
                })
                .collect()
        })
        .collect()
}

fn noisy(truth: &[usize], confusion: &[Vec<f64>], rng: &mut SplitMix64) -> Vec<String> {
    truth
        .iter()
        .map(|&a| NAMES[pick(&confusion[a], rng)].to_string())
        .collect()
}

fn as_map(confusion: &[Vec<f64>]) -> ConfusionRates {
    let mut out = BTreeMap::new();
    for (i, row) in confusion.iter().enumerate() {
        out.insert(
            NAMES[i].to_string(),
            row.iter()
                .enumerate()
                .map(|(j, &p)| (NAMES[j].to_string(), p))
                .collect(),
        );
    }
    out
}

/// Counted label changes, rows normalised, in the model's label order.
fn counted(seqs: &[Vec<String>], labels: &[String]) -> Vec<f64> {
    let n = labels.len();
    let idx = |s: &String| labels.iter().position(|l| l == s).unwrap();
    let mut c = vec![0.0; n * n];
    for s in seqs {
        for w in s.windows(2) {
            if w[0] != w[1] {
                c[idx(&w[0]) * n + idx(&w[1])] += 1.0;
            }
        }
    }
    for row in c.chunks_mut(n) {
        let t: f64 = row.iter().sum();
        row.iter_mut().for_each(|v| *v /= t);
    }
    c
}

/// Total variation of each row against the true chain (in the model's label order).
fn tv_rows(m: &[f64], labels: &[String]) -> Vec<f64> {
    let n = labels.len();
    let k = |l: &String| NAMES.iter().position(|x| x == l).unwrap();
    (0..n)
        .map(|i| {
            0.5 * (0..n)
                .map(|j| (m[i * n + j] - CHAIN[k(&labels[i])][k(&labels[j])]).abs())
                .sum::<f64>()
        })
        .collect()
}

fn max(v: &[f64]) -> f64 {
    v.iter().cloned().fold(0.0, f64::max)
}

fn recovery(confusion: Vec<Vec<f64>>, seed: u64) {
    let mut rng = SplitMix64::new(seed);
    let truth: Vec<Vec<usize>> = (0..20).map(|_| performance(2000, &mut rng)).collect();
    let seqs: Vec<Vec<String>> = truth
        .iter()
        .map(|t| noisy(t, &confusion, &mut rng))
        .collect();
    let t0 = Instant::now();
    let model =
        BehaviourModel::fit(&seqs, Some(&as_map(&confusion)), &FitOptions::default()).unwrap();
    let secs = t0.elapsed().as_secs_f64();
    let labels = model.labels().to_vec();
    let tv_model = tv_rows(&model.transition_matrix(), &labels);
    let tv_count = tv_rows(&counted(&seqs, &labels), &labels);
    let s = model.summary();
    eprintln!(
        "fit {secs:.2}s, {} iterations (converged {}); TV model {tv_model:.3?}, counting {tv_count:.3?}; mean durations {:.1?}",
        s.iterations,
        s.converged,
        model.mean_durations()
    );
    assert!(max(&tv_model) < 0.1, "model TV {tv_model:?}");
    assert!(max(&tv_model) < max(&tv_count));
    assert!(tv_model.iter().zip(&tv_count).all(|(a, b)| a < b));
    // Decoding sees through the noise.
    let decoded = model.decode(&seqs[0]).unwrap();
    let right = decoded
        .iter()
        .zip(&truth[0])
        .filter(|(d, t)| **d == NAMES[**t])
        .count();
    let raw = seqs[0]
        .iter()
        .zip(&truth[0])
        .filter(|(d, t)| **d == NAMES[**t])
        .count();
    eprintln!(
        "frame accuracy: labels {:.3}, decoded {:.3}",
        raw as f64 / 2000.0,
        right as f64 / 2000.0
    );
    assert!(right as f64 / 2000.0 > 0.95);
}

#[test]
fn recovers_the_chain_through_symmetric_noise() {
    recovery(symmetric(), 1);
}

#[test]
fn recovers_the_chain_through_skewed_noise() {
    recovery(skewed(), 2);
}

#[test]
fn plain_model_counts_runs() {
    let seqs = vec![
        vec!["a", "a", "b", "b", "b", "a", "c", "c"],
        vec!["b", "b", "c", "a", "a"],
    ];
    let m = BehaviourModel::fit(&seqs, None, &FitOptions::default()).unwrap();
    assert_eq!(m.labels(), ["a", "b", "c"]);
    assert!(m.is_plain());
    // Changes: a->b, b->a, a->c, b->c, c->a.
    let t = m.transition_matrix();
    let want = [0.0, 0.5, 0.5, 0.5, 0.0, 0.5, 1.0, 0.0, 0.0];
    for k in 0..9 {
        assert!((t[k] - want[k]).abs() < 1e-9, "{t:?}");
    }
    assert!((m.start_probabilities()[1] - 0.5).abs() < 1e-9);
    let decoded = m.decode(&seqs[0]).unwrap();
    assert_eq!(decoded, seqs[0]);
}

#[test]
fn sampling_is_seeded_and_round_trips() {
    let mut rng = SplitMix64::new(5);
    let seqs: Vec<Vec<String>> = (0..4)
        .map(|_| {
            performance(1500, &mut rng)
                .iter()
                .map(|&a| NAMES[a].to_string())
                .collect()
        })
        .collect();
    let m = BehaviourModel::fit(&seqs, None, &FitOptions::default()).unwrap();
    let a = m.sample(Some("kick"), 30.0, 9).unwrap();
    assert_eq!(a, m.sample(Some("kick"), 30.0, 9).unwrap());
    assert_ne!(a, m.sample(Some("kick"), 30.0, 10).unwrap());
    assert_eq!(a[0].0, "kick");
    assert_eq!(a.iter().map(|s| s.1).sum::<usize>(), 600);
    for w in a.windows(2) {
        assert_ne!(w[0].0, w[1].0);
    }
    let back = BehaviourModel::from_json(&m.to_json()).unwrap();
    assert_eq!(back, m);
    assert_eq!(
        back.sample(None, 12.5, 3).unwrap(),
        m.sample(None, 12.5, 3).unwrap()
    );
    assert!(m.sample(Some("nope"), 1.0, 0).is_err());
    assert!(m.sample(None, -1.0, 0).is_err());
    assert!(m.sample(None, 0.0, 0).unwrap().is_empty());
}

#[test]
fn bad_input_is_refused() {
    let o = FitOptions::default();
    let none: Vec<Vec<&str>> = vec![];
    assert!(BehaviourModel::fit(&none, None, &o).is_err());
    assert!(BehaviourModel::fit(&[vec!["a", "b"], vec![]], None, &o).is_err());
    assert!(BehaviourModel::fit(&[vec!["a", "a"]], None, &o).is_err());
    let mut c = as_map(&symmetric());
    let err = BehaviourModel::fit(&[vec!["jab", "punch"]], Some(&c), &o).unwrap_err();
    assert!(err.to_string().contains("punch"), "{err}");
    c.get_mut("jab").unwrap().insert("hook".into(), -0.1);
    assert!(BehaviourModel::fit(&[vec!["jab", "hook"]], Some(&c), &o).is_err());
    let zero: ConfusionRates = [("a", 0.0), ("b", 0.0)]
        .iter()
        .map(|&(k, _)| {
            (
                k.to_string(),
                [("a".to_string(), 0.0)].into_iter().collect(),
            )
        })
        .collect();
    assert!(BehaviourModel::fit(&[vec!["a", "b"]], Some(&zero), &o).is_err());
    let bad_fps = FitOptions {
        fps: 0.0,
        ..FitOptions::default()
    };
    assert!(BehaviourModel::fit(&[vec!["a", "b"]], None, &bad_fps).is_err());
    assert!(BehaviourModel::from_json("{}").is_err());
    assert!(BehaviourModel::from_json(r#"{"format": "augmg.behaviour", "version": 99}"#).is_err());
}

#[test]
fn confusion_counts_are_normalised() {
    let mut rng = SplitMix64::new(11);
    let conf = symmetric();
    let seqs: Vec<Vec<String>> = (0..3)
        .map(|_| noisy(&performance(800, &mut rng), &conf, &mut rng))
        .collect();
    let probs = BehaviourModel::fit(&seqs, Some(&as_map(&conf)), &FitOptions::default()).unwrap();
    let counts: Vec<Vec<f64>> = conf
        .iter()
        .map(|r| r.iter().map(|p| p * 400.0).collect())
        .collect();
    let from_counts =
        BehaviourModel::fit(&seqs, Some(&as_map(&counts)), &FitOptions::default()).unwrap();
    let (a, b) = (probs.transition_matrix(), from_counts.transition_matrix());
    assert!(a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-9));
}

/// EM profile (run with `--ignored --nocapture`): per-iteration log-likelihood, worst row TV,
/// longest duration support and time.
#[test]
#[ignore]
fn em_profile() {
    use augmg_core::behaviour::{Hsmm, HsmmFitOptions};
    for (name, confusion, seed) in [("symmetric", symmetric(), 1), ("skewed", skewed(), 2)] {
        let mut rng = SplitMix64::new(seed);
        let truth: Vec<Vec<usize>> = (0..20).map(|_| performance(2000, &mut rng)).collect();
        let seqs: Vec<Vec<String>> = truth
            .iter()
            .map(|t| noisy(t, &confusion, &mut rng))
            .collect();
        let labels: Vec<String> = {
            let mut l: Vec<String> = NAMES.iter().map(|s| s.to_string()).collect();
            l.sort();
            l
        };
        let data: Vec<Vec<usize>> = seqs
            .iter()
            .map(|s| {
                s.iter()
                    .map(|x| labels.iter().position(|l| l == x).unwrap())
                    .collect()
            })
            .collect();
        let k = |l: &String| NAMES.iter().position(|x| x == l).unwrap();
        let mut emit = vec![0.0; 25];
        for i in 0..5 {
            for j in 0..5 {
                emit[i * 5 + j] = confusion[k(&labels[i])][k(&labels[j])];
            }
        }
        let mut trans = vec![0.25; 25];
        (0..5).for_each(|i| trans[i * 5 + i] = 0.0);
        let mut model = Hsmm::new(
            vec![0.2; 5],
            trans,
            emit,
            5,
            vec![vec![1.0 / 200.0; 200]; 5],
        )
        .unwrap();
        let t0 = Instant::now();
        let mut prev = f64::NEG_INFINITY;
        for it in 0..300 {
            let t1 = Instant::now();
            let c = model.counts(&data).unwrap();
            let ll = c.log_likelihood;
            model = model.m_step(c);
            let tv = tv_rows(model.transitions(), &labels);
            let dmax = model.durations().iter().map(|d| d.len()).max().unwrap();
            if it < 10 || it % 10 == 0 {
                eprintln!(
                    "{name} it {it}: ll {ll:.3} gain {:.2e} maxTV {:.4} D {dmax} {:.3}s (total {:.2}s)",
                    (ll - prev) / ll.abs(),
                    max(&tv),
                    t1.elapsed().as_secs_f64(),
                    t0.elapsed().as_secs_f64()
                );
            }
            if (ll - prev) < 1e-8 * ll.abs() {
                eprintln!(
                    "{name}: converged at {it}, maxTV {:.4}, {:.2}s",
                    max(&tv),
                    t0.elapsed().as_secs_f64()
                );
                break;
            }
            prev = ll;
        }
        let _ = HsmmFitOptions::default();
    }
}

#[test]
fn no_segment_is_shorter_than_min_seconds() {
    let mut rng = SplitMix64::new(21);
    let conf = symmetric();
    let seqs: Vec<Vec<String>> = (0..4)
        .map(|_| noisy(&performance(1000, &mut rng), &conf, &mut rng))
        .collect();
    let options = FitOptions {
        min_seconds: 0.75,
        ..FitOptions::default()
    };
    let model = BehaviourModel::fit(&seqs, Some(&as_map(&conf)), &options).unwrap();
    for dist in model.durations() {
        assert!(dist[..14].iter().all(|&p| p == 0.0), "{:?}", &dist[..16]);
        assert!(dist[14..].iter().sum::<f64>() > 0.999);
    }
    let sampled = model.sample(None, 600.0, 5).unwrap();
    let complete = &sampled[..sampled.len() - 1];
    assert!(complete.iter().all(|(_, d)| *d >= 15), "{complete:?}");
    // The plain model takes every run as real, whatever min_seconds says.
    let truth: Vec<Vec<String>> = vec![["jab"; 3]
        .into_iter()
        .chain(["hook"; 40])
        .chain(["jab"; 30])
        .map(String::from)
        .collect()];
    let plain = BehaviourModel::fit(&truth, None, &options).unwrap();
    assert!(plain.durations()[plain.action_index("jab").unwrap()][2] > 0.0);
}

#[test]
fn segment_readings_round_trip_and_decode() {
    use augmg_core::behaviour::SegmentReadings;
    let mut rng = SplitMix64::new(31);
    let conf = symmetric();
    let truth = performance(1500, &mut rng);
    let seqs = vec![noisy(&truth, &conf, &mut rng)];
    let mut segments = as_map(&conf);
    for (a, row) in segments.iter_mut() {
        row.values_mut().for_each(|p| *p = 0.02);
        row.insert(a.clone(), 0.92);
    }
    let readings = SegmentReadings {
        segments,
        frames: as_map(&conf),
    };
    let model =
        BehaviourModel::fit_with_readings(&seqs, &readings, &FitOptions::default()).unwrap();
    let r = model.readings().expect("fitted with readings");
    assert_eq!(r.segment().len(), 25);
    let back = BehaviourModel::from_json(&model.to_json()).unwrap();
    assert_eq!(back, model);
    let decoded = back.decode(&seqs[0]).unwrap();
    let right = decoded
        .iter()
        .zip(&truth)
        .filter(|(d, &t)| d.as_str() == NAMES[t])
        .count() as f64
        / truth.len() as f64;
    assert!(right > 0.9, "decoded accuracy {right}");
    let ll = back.log_likelihood(&seqs).unwrap();
    assert!(ll.is_finite() && ll < 0.0);
    // A reading that is not an action is refused.
    let mut bad = readings.clone();
    bad.segments
        .get_mut("jab")
        .unwrap()
        .insert("nap".into(), 0.1);
    assert!(BehaviourModel::fit_with_readings(&seqs, &bad, &FitOptions::default()).is_err());
}
