//! The vocabulary tree: 1000 words by default, reproducible, lookup by descent.

use augmg_core::features::{Vocabulary, VocabularyParams};
use augmg_core::learn::{Rng, Saved};

fn data(n: usize, dim: usize, seed: u64) -> Vec<f32> {
    let mut r = Rng::new(seed);
    let centres: Vec<f32> = (0..40 * dim).map(|_| r.next_f64() as f32 * 10.0).collect();
    let mut out = Vec::with_capacity(n * dim);
    for i in 0..n {
        let c = i % 40;
        for j in 0..dim {
            out.push(centres[c * dim + j] + r.normal() as f32);
        }
    }
    out
}

#[test]
fn about_a_thousand_words_and_reproducible() {
    let dim = 16;
    let x = data(20_000, dim, 1);
    let p = VocabularyParams::default();
    let v = Vocabulary::train(&x, dim, &p).unwrap();
    // Up to 10^3 words: a node with no more points than the branching stays a leaf.
    let depths = v.word_depths();
    let shallow = depths.iter().filter(|&&d| d < 3).count();
    assert!(
        (950..=1000).contains(&v.len()),
        "{} words, {shallow} above depth 3",
        v.len()
    );
    assert_eq!(Vocabulary::train(&x, dim, &p).unwrap(), v);
    let other = Vocabulary::train(&x, dim, &VocabularyParams { seed: 1, ..p }).unwrap();
    assert_ne!(other, v);
    let words = v.words(&x).unwrap();
    assert!(words.iter().all(|&w| (w as usize) < 1000));
    let back = Vocabulary::from_bytes(&v.to_bytes()).unwrap();
    assert_eq!(back.words(&x).unwrap(), words);
}

#[test]
fn small_data_gives_fewer_words() {
    let x = data(30, 4, 2);
    let v = Vocabulary::train(&x, 4, &VocabularyParams::default()).unwrap();
    assert!(!v.is_empty() && v.len() < 30, "{}", v.len());
    assert!(Vocabulary::train(
        &x,
        4,
        &VocabularyParams {
            branching: 1,
            ..Default::default()
        }
    )
    .is_err());
    assert!(Vocabulary::train(&x[1..], 4, &VocabularyParams::default()).is_err());
}
