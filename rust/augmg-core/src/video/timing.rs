//! Frame-rate conversion by nearest timestamp.
//!
//! Source frame k shows at time s_k (seconds from the first frame, from its presentation
//! timestamp) and lasts until s_{k+1}; the last lasts one nominal frame, so the source covers
//! [0, D) with D = s_last + 1 / fps_source. Output frame i shows at t_i = i / fps and is the
//! source frame nearest to t_i (a tie goes to the earlier frame). The output holds every t_i
//! in [0, D): ceil(D * fps) frames, so 100 frames at 60 fps give 34 at 20 fps, and the same
//! rate gives every frame back.

/// Ties closer than this (seconds) go to the earlier frame.
const TIE_EPS: f64 = 1e-6;

/// Streaming selector: feed source frame times in increasing order, emit output frames.
#[derive(Clone, Debug)]
pub struct NearestSelector {
    fps: f64,
    next: usize,
}

impl NearestSelector {
    /// A selector for output rate `fps`.
    pub fn new(fps: f64) -> Self {
        NearestSelector { fps, next: 0 }
    }

    fn target(&self) -> f64 {
        self.next as f64 / self.fps
    }

    /// Number of output frames that show the frame at `held`, given that the next source
    /// frame is at `following` (>= `held`).
    pub fn emit_before(&mut self, held: f64, following: f64) -> usize {
        let mid = 0.5 * (held + following);
        let mut n = 0;
        while self.target() <= mid + TIE_EPS {
            self.next += 1;
            n += 1;
        }
        n
    }

    /// Number of output frames that show the last source frame, which ends at `end`.
    pub fn emit_last(&mut self, end: f64) -> usize {
        let mut n = 0;
        while self.target() < end - TIE_EPS {
            self.next += 1;
            n += 1;
        }
        n
    }

    /// Output frames emitted so far.
    pub fn emitted(&self) -> usize {
        self.next
    }
}

/// Source index shown by each output frame, for increasing source `times` (seconds from the
/// first frame) whose last frame lasts `last_duration`.
pub fn nearest_indices(times: &[f64], last_duration: f64, fps: f64) -> Vec<usize> {
    let mut sel = NearestSelector::new(fps);
    let mut out = Vec::new();
    for k in 0..times.len() {
        let n = if k + 1 < times.len() {
            sel.emit_before(times[k], times[k + 1])
        } else {
            sel.emit_last(times[k] + last_duration)
        };
        out.extend(std::iter::repeat_n(k, n));
    }
    out
}

/// Output frame count for `frames` source frames at a constant `source_fps` resampled to `fps`.
pub fn resampled_count(frames: usize, source_fps: f64, fps: f64) -> usize {
    if frames == 0 {
        return 0;
    }
    let d = frames as f64 / source_fps;
    ((d * fps) - TIE_EPS * fps).ceil().max(1.0) as usize
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfr(n: usize, fps: f64) -> Vec<f64> {
        (0..n).map(|k| k as f64 / fps).collect()
    }

    #[test]
    fn same_rate_keeps_every_frame() {
        let t = cfr(100, 60.0);
        assert_eq!(
            nearest_indices(&t, 1.0 / 60.0, 60.0),
            (0..100).collect::<Vec<_>>()
        );
    }

    #[test]
    fn sixty_to_twenty_takes_every_third_frame() {
        let t = cfr(100, 60.0);
        let idx = nearest_indices(&t, 1.0 / 60.0, 20.0);
        assert_eq!(idx.len(), 34);
        assert_eq!(idx, (0..34).map(|i| 3 * i).collect::<Vec<_>>());
        assert_eq!(resampled_count(100, 60.0, 20.0), 34);
    }

    #[test]
    fn thirty_to_twenty_ties_go_to_the_earlier_frame() {
        let t = cfr(230, 30.0);
        let idx = nearest_indices(&t, 1.0 / 30.0, 20.0);
        assert_eq!(idx.len(), resampled_count(230, 30.0, 20.0));
        assert_eq!(idx.len(), 154);
        assert_eq!(&idx[..6], &[0, 1, 3, 4, 6, 7]);
    }

    #[test]
    fn upsampling_repeats_frames() {
        let t = cfr(10, 10.0);
        let idx = nearest_indices(&t, 0.1, 20.0);
        assert_eq!(idx.len(), 20);
        assert_eq!(&idx[..5], &[0, 0, 1, 1, 2]);
        assert_eq!(resampled_count(10, 10.0, 20.0), 20);
    }

    #[test]
    fn duplicate_times_terminate() {
        let idx = nearest_indices(&[0.0, 0.0, 0.0, 0.1], 0.1, 10.0);
        assert_eq!(idx, vec![0, 3]);
    }

    #[test]
    fn counts_match_the_selector_for_many_rates() {
        for &(n, sf) in &[
            (100usize, 60.0),
            (230, 30.0),
            (29, 16.0),
            (164, 60.0),
            (107, 24.0),
        ] {
            for &f in &[5.0, 12.5, 20.0, 25.0, 29.97, 60.0] {
                let idx = nearest_indices(&cfr(n, sf), 1.0 / sf, f);
                assert_eq!(idx.len(), resampled_count(n, sf, f), "{n}@{sf}->{f}");
                assert!(idx.windows(2).all(|w| w[0] <= w[1]));
            }
        }
    }
}
