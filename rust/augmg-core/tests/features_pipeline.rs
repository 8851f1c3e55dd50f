//! The feature pass on a synthetic video: a textured figure swinging an arm over a static
//! background. Points must lie on the moving parts, at most ten per frame, kept apart.

use augmg_core::features::{
    extract, frame_histograms, ExtractParams, GrayVideo, Vocabulary, VocabularyParams,
};

#[path = "common/arm_video.rs"]
mod arm_video;
use arm_video::{background, video, H, W};

#[test]
fn salient_points_follow_the_moving_arm() {
    let frames = 30;
    let data = video(frames);
    let v = GrayVideo::new(&data, W, H).unwrap();
    let params = ExtractParams::default();
    let k = extract(&v, &params).unwrap();
    assert_eq!(k.dim, 256);
    assert_eq!(k.descriptors.len(), k.points.len() * 256);
    let mut per_frame = vec![0; frames];
    for p in &k.points {
        per_frame[p.t as usize] += 1;
        // Near the arm's sweep: within 45 px of the shoulder, outside the static background.
        let d = (p.x as f32 - 80.0).hypot(p.y as f32 - 50.0);
        assert!(d < 45.0, "point {p:?} is far from the arm");
    }
    assert_eq!(per_frame[0], 0, "frame 0 has no previous frame");
    assert!(
        per_frame[1..].iter().all(|&n| (3..=10).contains(&n)),
        "{per_frame:?}"
    );
    for t in 0..frames as u32 {
        let pts: Vec<_> = k.points.iter().filter(|p| p.t == t).collect();
        for (i, a) in pts.iter().enumerate() {
            for b in &pts[i + 1..] {
                let d = (a.x as f32 - b.x as f32).hypot(a.y as f32 - b.y as f32);
                assert!(d >= params.salient.min_distance, "{a:?} {b:?}");
            }
        }
    }
    // Deterministic.
    assert_eq!(extract(&v, &params).unwrap(), k);
    // Through a small vocabulary to window histograms.
    let voc = Vocabulary::train(
        &k.descriptors,
        k.dim,
        &VocabularyParams {
            branching: 3,
            depth: 2,
            ..Default::default()
        },
    )
    .unwrap();
    let words = voc.words(&k.descriptors).unwrap();
    let hist = frame_histograms(&k.frames(), &words, frames, voc.len(), 2).unwrap();
    let total: f32 = hist[10 * voc.len()..11 * voc.len()].iter().sum();
    let expect: usize = per_frame[8..=12].iter().sum();
    assert_eq!(total as usize, expect);
}

#[test]
fn static_video_has_no_points() {
    let data: Vec<u8> = (0..W * H * 5)
        .map(|i| background(i % W, (i / W) % H))
        .collect();
    let v = GrayVideo::new(&data, W, H).unwrap();
    assert!(extract(&v, &ExtractParams::default())
        .unwrap()
        .points
        .is_empty());
    assert!(GrayVideo::new(&data[1..], W, H).is_err());
}
