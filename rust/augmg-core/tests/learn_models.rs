//! SVM, PCA and k-means: behaviour on known data, reproducibility, saved-model round trips.

use augmg_core::learn::{
    kmeans, Components, Gamma, KMeansParams, Pca, Rng, Saved, Strategy, Svm, SvmParams,
};

/// Three Gaussian classes in 2-D with a little overlap.
fn classes(seed: u64, per: usize) -> (Vec<f32>, Vec<u32>) {
    let mut r = Rng::new(seed);
    let centres = [(0.0, 0.0), (3.0, 0.5), (1.0, 3.0)];
    let mut x = Vec::new();
    let mut y = Vec::new();
    for (c, (cx, cy)) in centres.iter().enumerate() {
        for _ in 0..per {
            x.push(cx + r.normal() as f32);
            x.push(cy + r.normal() as f32);
            y.push(c as u32 * 10);
        }
    }
    (x, y)
}

fn accuracy(m: &Svm, x: &[f32], y: &[u32]) -> f64 {
    let p = m.predict(x).unwrap();
    p.iter().zip(y).filter(|(a, b)| a == b).count() as f64 / y.len() as f64
}

#[test]
fn every_strategy_learns_three_classes() {
    let (x, y) = classes(1, 150);
    let (xt, yt) = classes(2, 150);
    for strategy in [
        Strategy::OneVsAllOneVsOne,
        Strategy::OneVsOne,
        Strategy::OneVsAll,
    ] {
        let p = SvmParams {
            strategy,
            gamma: Gamma::Value(0.5),
            ..Default::default()
        };
        let m = Svm::train(&x, 2, &y, &p).unwrap();
        assert_eq!(m.classes, vec![0, 10, 20]);
        let acc = accuracy(&m, &xt, &yt);
        assert!(acc > 0.85, "{strategy:?}: {acc}");
        let s = m.predict_scores(&xt).unwrap();
        assert_eq!(s.scores.len(), yt.len() * 3);
    }
}

#[test]
fn same_data_same_model_and_bytes_round_trip() {
    let (x, y) = classes(3, 100);
    let p = SvmParams::default();
    let a = Svm::train(&x, 2, &y, &p).unwrap();
    let b = Svm::train(&x, 2, &y, &p).unwrap();
    assert_eq!(a, b);
    assert_eq!(a.to_bytes(), b.to_bytes());
    assert_eq!(Svm::from_bytes(&a.to_bytes()).unwrap(), a);
    assert!(Svm::from_bytes(&a.to_bytes()[..20]).is_err());
    assert!(Svm::from_bytes(b"garbage").is_err());
}

#[test]
fn svm_rejects_bad_input() {
    let p = SvmParams::default();
    assert!(Svm::train(&[0.0, 1.0], 2, &[0], &p).is_err(), "one class");
    assert!(
        Svm::train(&[0.0, 1.0, 2.0], 2, &[0, 1], &p).is_err(),
        "ragged"
    );
    assert!(Svm::train(&[0.0, f32::NAN], 1, &[0, 1], &p).is_err(), "NaN");
}

#[test]
fn pca_with_all_components_reconstructs() {
    let mut r = Rng::new(4);
    let (n, d) = (200, 5);
    let x: Vec<f32> = (0..n * d)
        .map(|i| (r.normal() * (1 + i % d) as f64) as f32)
        .collect();
    let p = Pca::fit(&x, d, Components::Count(d)).unwrap();
    let z = p.transform(&x).unwrap();
    for i in 0..n {
        for j in 0..d {
            let back: f64 = p.mean[j]
                + (0..d)
                    .map(|c| z[i * d + c] as f64 * p.components[c * d + j])
                    .sum::<f64>();
            assert!((back - x[i * d + j] as f64).abs() < 1e-3);
        }
    }
    let total: f64 = p.explained_variance_ratio.iter().sum();
    assert!((total - 1.0).abs() < 1e-9);
    assert!(p.explained_variance.windows(2).all(|w| w[0] >= w[1]));
    assert_eq!(Pca::from_bytes(&p.to_bytes()).unwrap(), p);
}

#[test]
fn kmeans_seeds_and_runs() {
    let (x, _) = classes(5, 200);
    let p = KMeansParams {
        k: 3,
        n_init: 4,
        seed: 11,
        ..Default::default()
    };
    let a = kmeans(&x, 2, &p).unwrap();
    assert_eq!(a, kmeans(&x, 2, &p).unwrap());
    let one = kmeans(
        &x,
        2,
        &KMeansParams {
            n_init: 1,
            ..p.clone()
        },
    )
    .unwrap();
    assert!(a.inertia <= one.inertia + 1e-6);
}
