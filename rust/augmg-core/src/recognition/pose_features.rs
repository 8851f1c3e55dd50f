//! Body-relative window features of a joint track: what the pose recogniser's SVMs see.

use super::joint_track::{distance, median, JointTrack, JOINTS, NECK, PELVIS};

/// The (left, right) joint pairs of [`super::TRACK_JOINTS`].
const PAIRS: [(usize, usize); 6] = [(2, 3), (4, 5), (6, 7), (8, 9), (10, 11), (12, 13)];

/// Feature columns for a window of `offsets`: the 14 joints relative to the pelvis at every
/// offset, then the pelvis step between consecutive offsets.
pub fn feature_dim(offsets: &[i32]) -> usize {
    offsets.len() * JOINTS * 2 + offsets.len().saturating_sub(1) * 2
}

/// `frames x feature_dim(offsets)` features of a complete track (no missing points; see
/// [`JointTrack::filled`]). Frame `t` reads frames `t + offset` (clamped to the track), with
/// every joint taken relative to the pelvis of its frame and everything divided by the median
/// neck-to-pelvis length over frames `t - scale_window ..= t + scale_window`: the features do
/// not change when the performer is moved or scaled in the picture.
///
/// `symmetric` replaces each left / right pair by its midpoint and the absolute difference
/// of the two, and the pelvis step's x by its size: the features then do not change when a
/// detector swaps the sides (its most common error on a small or side-on figure).
pub fn window_features(
    track: &JointTrack,
    offsets: &[i32],
    scale_window: usize,
    symmetric: bool,
) -> Vec<f32> {
    let n = track.len();
    let torso: Vec<f64> = (0..n)
        .map(|t| distance(track.frame(t)[NECK], track.frame(t)[PELVIS]))
        .collect();
    let dim = feature_dim(offsets);
    let mut out = Vec::with_capacity(n * dim);
    let mut window = Vec::with_capacity(2 * scale_window + 1);
    let at = |t: usize, d: i32| (t as i64 + d as i64).clamp(0, n as i64 - 1) as usize;
    for t in 0..n {
        window.clear();
        window.extend_from_slice(
            &torso[t.saturating_sub(scale_window)..(t + scale_window + 1).min(n)],
        );
        let scale = median(&mut window).unwrap_or(1.0).max(1e-9);
        for &d in offsets {
            let f = track.frame(at(t, d));
            let root = f[PELVIS];
            let rel = |j: usize| [(f[j][0] - root[0]) / scale, (f[j][1] - root[1]) / scale];
            if symmetric {
                out.extend([NECK, PELVIS].into_iter().flat_map(rel).map(|v| v as f32));
                for (l, r) in PAIRS {
                    let (a, b) = (rel(l), rel(r));
                    out.extend([(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0].map(|v| v as f32));
                    out.extend([(a[0] - b[0]).abs(), (a[1] - b[1]).abs()].map(|v| v as f32));
                }
            } else {
                out.extend((0..JOINTS).flat_map(rel).map(|v| v as f32));
            }
        }
        for w in offsets.windows(2) {
            let (a, b) = (
                track.frame(at(t, w[0]))[PELVIS],
                track.frame(at(t, w[1]))[PELVIS],
            );
            let dx = (b[0] - a[0]) / scale;
            out.push(if symmetric { dx.abs() } else { dx } as f32);
            out.push(((b[1] - a[1]) / scale) as f32);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn walking(frames: usize) -> JointTrack {
        let xy = (0..frames * JOINTS)
            .map(|i| {
                let (t, j) = ((i / JOINTS) as f64, (i % JOINTS) as f64);
                match i % JOINTS {
                    NECK => [2.0 * t, -10.0],
                    PELVIS => [2.0 * t, 0.0],
                    _ => [2.0 * t + (t * 0.3 + j).sin() * 4.0, j],
                }
            })
            .collect();
        JointTrack::new(xy).unwrap()
    }

    #[test]
    fn features_ignore_where_and_how_large_the_performer_is() {
        let t = walking(30);
        let offsets = [-4, -2, 0, 2, 4];
        let a = window_features(&t, &offsets, 10, false);
        assert_eq!(a.len(), 30 * feature_dim(&offsets));
        assert_eq!(window_features(&t, &offsets, 10, true).len(), a.len());
        assert_eq!(feature_dim(&offsets), 5 * 28 + 8);
        let moved: Vec<[f64; 2]> = t
            .points()
            .iter()
            .map(|p| [3.0 * p[0] + 40.0, 3.0 * p[1] - 7.0])
            .collect();
        let b = window_features(&JointTrack::new(moved).unwrap(), &offsets, 10, false);
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() < 1e-5, "{x} vs {y}");
        }
    }

    #[test]
    fn the_pelvis_step_is_the_travel_in_torso_lengths() {
        let t = walking(12);
        let f = window_features(&t, &[0, 1], 10, false);
        let dim = feature_dim(&[0, 1]);
        // Frame 5: the pelvis moves 2 units per frame, the torso is 10 units long.
        assert!((f[5 * dim + dim - 2] - 0.2).abs() < 1e-6);
        assert_eq!(f[5 * dim + dim - 1], 0.0);
        // At the last frame the window is clamped: no step.
        assert_eq!(f[11 * dim + dim - 2], 0.0);
    }

    #[test]
    fn symmetric_features_ignore_swapped_sides() {
        let t = walking(20);
        let offsets = [-4, 0, 4];
        let a = window_features(&t, &offsets, 10, true);
        let swapped: Vec<[f64; 2]> = (0..t.len())
            .flat_map(|f| {
                let fr = t.frame(f);
                (0..JOINTS).map(move |j| fr[if j < 2 { j } else { j ^ 1 }])
            })
            .collect();
        let b = window_features(&JointTrack::new(swapped).unwrap(), &offsets, 10, true);
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() < 1e-6, "{x} {y}");
        }
        // Without symmetry the swap shows.
        let plain = window_features(&t, &offsets, 10, false);
        assert!(plain != a);
    }
}
