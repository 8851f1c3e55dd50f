//! The pose recogniser's mocap training views: tempo and body-shape variants of a real clip.

mod common;

use augmg_core::motion::read_bvh;
use augmg_core::recognition::{PoseParams, PoseRecognizer};

#[test]
fn every_clip_is_seen_at_each_tempo_on_each_body_from_each_view() {
    let walk =
        read_bvh(&common::data_dir().join("mocap/deepmimic/bvh/humanoid3d_walk.bvh")).unwrap();
    let labels = vec![vec![Some("walk".to_string()); walk.frame_count()]];
    let params = PoseParams {
        noise: 0.0,
        tempo_range: 0.25,
        bodies: 1,
        ..PoseParams::default()
    };
    let views = params.views().len();
    let (tracks, track_labels) = PoseRecognizer::mocap_tracks(&[&walk], &labels, &params).unwrap();
    assert_eq!(tracks.len(), 3 * 2 * views);
    assert_eq!(track_labels.len(), tracks.len());
    // Variant order: tempo 1, 1 / 1.25, 1.25, each on the clip's body then one other.
    let frames = |v: usize| tracks[v * views].len();
    let own = frames(0);
    let expected = own as f64;
    assert!(
        (frames(2) as f64 - 1.25 * expected).abs() <= 2.0,
        "{} {own}",
        frames(2)
    );
    assert!(
        (frames(4) as f64 - 0.8 * expected).abs() <= 2.0,
        "{} {own}",
        frames(4)
    );
    for (t, l) in tracks.iter().zip(&track_labels) {
        assert_eq!(t.len(), l.len());
    }
    // The slower walk passes through the same poses: its frame 5k is frame 4k of the own.
    let (a, b) = (&tracks[0], &tracks[2 * views]);
    let span = |t: &augmg_core::recognition::JointTrack, f: usize| {
        let p = t.frame(f);
        let (mut lo, mut hi) = (f64::MAX, f64::MIN);
        for q in p {
            lo = lo.min(q[1]);
            hi = hi.max(q[1]);
        }
        hi - lo
    };
    for k in 1..6 {
        assert!((span(a, 4 * k) - span(b, 5 * k)).abs() < 0.02 * span(a, 4 * k));
    }
    // Another body: the same clip and view, other proportions.
    let (own_body, other) = (&tracks[0], &tracks[views]);
    assert_eq!(own_body.len(), other.len());
    let ratio = span(other, 0) / span(own_body, 0);
    assert!(
        (ratio - 1.0).abs() > 0.005 && (0.6..1.6).contains(&ratio),
        "{ratio}"
    );
    // No variants: the views of the clip alone.
    let plain = PoseParams {
        tempo_range: 0.0,
        ..params.clone()
    };
    let plain = PoseParams { bodies: 0, ..plain };
    assert_eq!(
        PoseRecognizer::mocap_tracks(&[&walk], &labels, &plain)
            .unwrap()
            .0
            .len(),
        views
    );
}
