//! Finding and following the performer, and the person-centred view the features are computed
//! on (beyond the thesis, whose videos frame the actor alike in every take).
//!
//! The background is the per-pixel median of frames sampled over the whole video, placed on
//! one canvas by the picture's global motion ([`super::camera_motion`]) when the camera turns;
//! the performer is what differs from it by more than the noise. Each frame's largest foreground
//! regions (each with the regions next to it) are candidates; one path through them, the
//! biggest regions that move least (Viterbi), is the performer, so a passer-by does not take
//! the track. Its box is smoothed with a running median of its size and a moving average of
//! its centre, and every frame is resampled
//! into a square view of the performer at one scale. Recognition then sees a performer of the
//! same height wherever they stand, however far the camera is and whatever it films around them.

use super::camera_motion::frame_offsets;
use super::silhouette::{dilate, erode};
use super::{FeatureError, GrayVideo};

/// What the person-centred view shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Appearance {
    /// The foreground mask: a white figure on black (clothes, faces and floors do not show).
    Silhouette,
    /// The gray picture inside the foreground mask, black elsewhere.
    Masked,
}

impl Appearance {
    /// `"silhouette"` or `"masked"`.
    pub fn parse(text: &str) -> Result<Self, String> {
        match text {
            "silhouette" => Ok(Self::Silhouette),
            "masked" => Ok(Self::Masked),
            other => Err(format!("person view {other:?}: 'silhouette' or 'masked'")),
        }
    }
}

/// Settings of the tracker and of the view.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PersonParams {
    /// Side of the square view, pixels.
    pub size: usize,
    /// The view's side as a multiple of the performer's (smoothed) box height.
    pub margin: f32,
    /// What the view shows.
    pub appearance: Appearance,
    /// A pixel is foreground when it differs from the background by more than this (0-255)
    /// and by more than four noise deviations.
    pub threshold: u8,
    /// The box size is the running median over +- this many frames.
    pub size_window: usize,
    /// The box centre is the moving average over +- this many frames.
    pub centre_window: usize,
}

impl Default for PersonParams {
    fn default() -> Self {
        Self {
            size: 112,
            margin: 1.25,
            appearance: Appearance::Silhouette,
            threshold: 20,
            size_window: 20,
            centre_window: 2,
        }
    }
}

/// The performer's box in one frame: centre and size in pixels of the input video.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PersonBox {
    /// Centre x.
    pub cx: f32,
    /// Centre y.
    pub cy: f32,
    /// Width.
    pub width: f32,
    /// Height.
    pub height: f32,
}

/// Frames sampled for the background median.
const BACKGROUND_SAMPLES: usize = 63;

/// The still scene behind the performer: the per-pixel median of up to [`BACKGROUND_SAMPLES`]
/// evenly spaced frames, each placed on one canvas at its [`frame_offsets`] (rounded), so a
/// panning or hand-held camera gets a background too.
pub struct Background {
    canvas: Vec<u8>,
    canvas_width: usize,
    /// Per frame, the canvas pixel its top-left pixel shows.
    corners: Vec<(usize, usize)>,
    width: usize,
    height: usize,
}

impl Background {
    /// The background of `video` (see the type's doc).
    pub fn of(video: &GrayVideo<'_>) -> Self {
        let (w, h, n) = (video.width(), video.height(), video.len());
        let rounded: Vec<(i64, i64)> = frame_offsets(video)
            .iter()
            .map(|&(x, y)| (x.round() as i64, y.round() as i64))
            .collect();
        let min_x = rounded.iter().map(|o| o.0).min().unwrap_or(0);
        let min_y = rounded.iter().map(|o| o.1).min().unwrap_or(0);
        let corners: Vec<(usize, usize)> = rounded
            .iter()
            .map(|&(x, y)| ((x - min_x) as usize, (y - min_y) as usize))
            .collect();
        let cw = w + corners.iter().map(|c| c.0).max().unwrap_or(0);
        let ch = h + corners.iter().map(|c| c.1).max().unwrap_or(0);
        let picks: Vec<usize> = if n <= BACKGROUND_SAMPLES {
            (0..n).collect()
        } else {
            (0..BACKGROUND_SAMPLES)
                .map(|i| i * n / BACKGROUND_SAMPLES)
                .collect()
        };
        let mut column = Vec::with_capacity(picks.len());
        let mut canvas = vec![0u8; cw * ch];
        for (p, value) in canvas.iter_mut().enumerate() {
            let (x, y) = (p % cw, p / cw);
            column.clear();
            column.extend(picks.iter().filter_map(|&t| {
                let (cx, cy) = corners[t];
                let inside = (cx..cx + w).contains(&x) && (cy..cy + h).contains(&y);
                inside.then(|| video.frame(t)[(y - cy) * w + x - cx])
            }));
            if !column.is_empty() {
                let mid = column.len() / 2;
                *value = *column.select_nth_unstable(mid).1;
            }
        }
        Self {
            canvas,
            canvas_width: cw,
            corners,
            width: w,
            height: h,
        }
    }

    /// The background as frame `t` sees it (`width x height`).
    pub fn seen_from(&self, t: usize) -> Vec<u8> {
        let (cx, cy) = self.corners[t];
        let mut out = Vec::with_capacity(self.width * self.height);
        for y in 0..self.height {
            let start = (cy + y) * self.canvas_width + cx;
            out.extend_from_slice(&self.canvas[start..start + self.width]);
        }
        out
    }
}

/// `values` (`w x h`) averaged over each pixel's 3x3 neighbourhood (clamped at the borders).
fn mean3(values: &[f32], w: usize, h: usize) -> Vec<f32> {
    let pass = |src: &[f32], step: usize, len: usize, along: fn(usize, usize) -> usize| {
        let mut out = vec![0.0f32; src.len()];
        for (p, o) in out.iter_mut().enumerate() {
            let i = along(p, w);
            let lo = if i > 0 { p - step } else { p };
            let hi = if i + 1 < len { p + step } else { p };
            *o = (src[lo] + src[p] + src[hi]) / 3.0;
        }
        out
    };
    let rows = pass(values, 1, w, |p, w| p % w);
    pass(&rows, w, h, |p, w| p / w)
}

/// The foreground mask (1 = performer) of `frame` against `background`: the absolute
/// difference averaged over 3x3 pixels (sensor noise and compression blocks average out, a
/// body does not) above a cut, `threshold` / 2 or the median plus four robust deviations of
/// that average if more (most pixels are background: they measure the noise), where the
/// pixel's own difference is above half the cut (the average spills over a body's outline).
fn foreground(frame: &[u8], background: &[u8], w: usize, h: usize, threshold: u8) -> Vec<u8> {
    let diff: Vec<f32> = frame
        .iter()
        .zip(background)
        .map(|(&a, &b)| f32::from(a.abs_diff(b)))
        .collect();
    let smooth = mean3(&diff, w, h);
    let mut sorted = smooth.clone();
    let mid = median(&mut sorted);
    let mut spread: Vec<f32> = smooth.iter().map(|d| (d - mid).abs()).collect();
    let deviation = 1.4826 * median(&mut spread);
    let cut = (f32::from(threshold) / 2.0).max(mid + 4.0 * deviation);
    let mask: Vec<u8> = smooth
        .iter()
        .zip(&diff)
        .map(|(&m, &d)| u8::from(m > cut && d > cut / 2.0))
        .collect();
    dilate(&erode(&mask, w, h, 1), w, h, 1)
}

/// Pixel box `(x0, y0, x1, y1)`, exclusive ends.
type Rect = (usize, usize, usize, usize);

/// The 4-connected regions of `mask`: (pixel count, box) each.
fn regions(mask: &[u8], w: usize, h: usize) -> Vec<(usize, Rect)> {
    let mut seen = vec![false; mask.len()];
    let mut out = Vec::new();
    let mut stack = Vec::new();
    for start in 0..mask.len() {
        if mask[start] == 0 || seen[start] {
            continue;
        }
        seen[start] = true;
        stack.push(start);
        let (mut count, mut r) = (0, (w, h, 0, 0));
        while let Some(p) = stack.pop() {
            let (x, y) = (p % w, p / w);
            count += 1;
            r = (r.0.min(x), r.1.min(y), r.2.max(x + 1), r.3.max(y + 1));
            let mut visit = |q: usize| {
                if mask[q] != 0 && !seen[q] {
                    seen[q] = true;
                    stack.push(q);
                }
            };
            if x > 0 {
                visit(p - 1);
            }
            if x + 1 < w {
                visit(p + 1);
            }
            if y > 0 {
                visit(p - w);
            }
            if y + 1 < h {
                visit(p + w);
            }
        }
        out.push((count, r));
    }
    out
}

/// Candidate performers in one frame: for each of the [`CANDIDATES`] largest regions, its box
/// joined with the regions within a quarter of its height, and the pixels they hold.
fn candidates(mask: &[u8], w: usize, h: usize) -> Vec<(usize, Rect)> {
    let mut found = regions(mask, w, h);
    found.sort_by_key(|&(count, _)| std::cmp::Reverse(count));
    let mut out: Vec<(usize, Rect)> = Vec::new();
    for &(_, main) in found.iter().take(CANDIDATES) {
        let reach = (main.3 - main.1).div_ceil(4);
        let near = |r: &Rect| {
            r.0 < main.2 + reach
                && main.0 < r.2 + reach
                && r.1 < main.3 + reach
                && main.1 < r.3 + reach
        };
        let (count, rect) =
            found
                .iter()
                .filter(|(_, r)| near(r))
                .fold((0, main), |(n, a), (c, r)| {
                    (
                        n + c,
                        (a.0.min(r.0), a.1.min(r.1), a.2.max(r.2), a.3.max(r.3)),
                    )
                });
        if !out.iter().any(|&(_, r)| r == rect) {
            out.push((count, rect));
        }
    }
    out
}

/// Regions per frame that may be the performer.
const CANDIDATES: usize = 6;

/// Cost of a move between frames of one (larger) box height: a jump to another region of the
/// picture costs more than many frames of a smaller one.
const MOVE_COST: f32 = 4.0;

/// The candidate taken in each frame (`None` where a frame has none): the path through the
/// frames' candidates that minimises the sum of `-ln(pixels / frame's most pixels)` and
/// [`MOVE_COST`] x (centre step / box height)^2 + |ln height ratio| between consecutive frames
/// that have candidates (Viterbi), so the track stays on one person when others appear.
fn follow(frames: &[Vec<(usize, Rect)>]) -> Vec<Option<Rect>> {
    let centre = |r: &Rect| ((r.0 + r.2) as f32 / 2.0, (r.1 + r.3) as f32 / 2.0);
    let step = |a: &Rect, b: &Rect| {
        let (ha, hb) = ((a.3 - a.1).max(1) as f32, (b.3 - b.1).max(1) as f32);
        let ((ax, ay), (bx, by)) = (centre(a), centre(b));
        let d = (ax - bx).hypot(ay - by) / ha.max(hb);
        MOVE_COST * d * d + (ha / hb).ln().abs()
    };
    let unary = |c: &[(usize, Rect)]| -> Vec<f32> {
        let most = c.iter().map(|x| x.0).max().unwrap_or(1).max(1) as f32;
        c.iter().map(|x| -(x.0.max(1) as f32 / most).ln()).collect()
    };
    // Forward pass over the frames that have candidates: cost so far and the back pointer.
    let mut back: Vec<Vec<usize>> = vec![Vec::new(); frames.len()];
    let mut prev: Option<(usize, Vec<f32>)> = None;
    for (t, c) in frames.iter().enumerate() {
        if c.is_empty() {
            continue;
        }
        let own = unary(c);
        let cost: Vec<f32> = match &prev {
            None => own,
            Some((p, pc)) => c
                .iter()
                .zip(&own)
                .enumerate()
                .map(|(j, ((_, r), u))| {
                    let (i, best) = frames[*p]
                        .iter()
                        .zip(pc)
                        .map(|((_, q), cq)| cq + step(q, r))
                        .enumerate()
                        .min_by(|a, b| a.1.total_cmp(&b.1))
                        .unwrap();
                    back[t].push(i);
                    debug_assert_eq!(back[t].len(), j + 1);
                    best + u
                })
                .collect(),
        };
        prev = Some((t, cost));
    }
    let mut out = vec![None; frames.len()];
    let Some((last, cost)) = prev else {
        return out;
    };
    let mut pick = (0..cost.len())
        .min_by(|&a, &b| cost[a].total_cmp(&cost[b]))
        .unwrap();
    for t in (0..=last).rev() {
        if frames[t].is_empty() {
            continue;
        }
        out[t] = Some(frames[t][pick].1);
        if !back[t].is_empty() {
            pick = back[t][pick];
        }
    }
    out
}

/// Median of `values` (not empty).
fn median(values: &mut [f32]) -> f32 {
    let mid = values.len() / 2;
    *values.select_nth_unstable_by(mid, f32::total_cmp).1
}

/// The performer's box in every frame, followed and smoothed (see the module doc). Frames where
/// nothing differs from the background take the nearest frame's box; a video where nothing
/// ever does gets the whole frame.
pub fn track_person(video: &GrayVideo<'_>, params: &PersonParams) -> Vec<PersonBox> {
    track_with(video, &Background::of(video), params)
}

/// [`track_person`] against a given background.
fn track_with(video: &GrayVideo<'_>, bg: &Background, params: &PersonParams) -> Vec<PersonBox> {
    let (w, h, n) = (video.width(), video.height(), video.len());
    if n == 0 {
        return Vec::new();
    }
    let found: Vec<Vec<(usize, Rect)>> = (0..n)
        .map(|t| {
            let mask = foreground(video.frame(t), &bg.seen_from(t), w, h, params.threshold);
            candidates(&mask, w, h)
        })
        .collect();
    let raw = follow(&found);
    let seen: Vec<usize> = (0..n).filter(|&t| raw[t].is_some()).collect();
    if seen.is_empty() {
        let whole = PersonBox {
            cx: w as f32 / 2.0,
            cy: h as f32 / 2.0,
            width: w as f32,
            height: h as f32,
        };
        return vec![whole; n];
    }
    // Fill the gaps from the nearest frame that has a box.
    let mut k = 0;
    let filled: Vec<Rect> = (0..n)
        .map(|t| {
            while k + 1 < seen.len() && seen[k + 1].abs_diff(t) <= seen[k].abs_diff(t) {
                k += 1;
            }
            raw[seen[k]].unwrap()
        })
        .collect();
    let span = |t: usize, r: usize| t.saturating_sub(r)..(t + r + 1).min(n);
    (0..n)
        .map(|t| {
            let mut heights: Vec<f32> = filled[span(t, params.size_window)]
                .iter()
                .map(|r| (r.3 - r.1) as f32)
                .collect();
            let mut widths: Vec<f32> = filled[span(t, params.size_window)]
                .iter()
                .map(|r| (r.2 - r.0) as f32)
                .collect();
            let near = &filled[span(t, params.centre_window)];
            let m = near.len() as f32;
            PersonBox {
                cx: near.iter().map(|r| (r.0 + r.2) as f32 / 2.0).sum::<f32>() / m,
                cy: near.iter().map(|r| (r.1 + r.3) as f32 / 2.0).sum::<f32>() / m,
                width: median(&mut widths),
                height: median(&mut heights),
            }
        })
        .collect()
}

/// Bilinear sample of a `w x h` image at (x, y); 0 outside.
fn sample(img: &[f32], w: usize, h: usize, x: f32, y: f32) -> f32 {
    let (x, y) = (x - 0.5, y - 0.5);
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let at = |xi: f32, yi: f32| -> f32 {
        if xi < 0.0 || yi < 0.0 || xi >= w as f32 || yi >= h as f32 {
            0.0
        } else {
            img[yi as usize * w + xi as usize]
        }
    };
    let top = at(x0, y0) * (1.0 - fx) + at(x0 + 1.0, y0) * fx;
    let bottom = at(x0, y0 + 1.0) * (1.0 - fx) + at(x0 + 1.0, y0 + 1.0) * fx;
    top * (1.0 - fy) + bottom * fy
}

/// The person-centred video: `params.size` square frames, and the boxes they were cut from.
pub fn person_view(
    video: &GrayVideo<'_>,
    params: &PersonParams,
) -> Result<(Vec<u8>, Vec<PersonBox>), FeatureError> {
    if params.size < 8 || params.margin.is_nan() || params.margin <= 0.0 {
        return Err(FeatureError::Invalid(format!(
            "person view: size {} must be >= 8 and margin {} > 0",
            params.size, params.margin
        )));
    }
    let (w, h) = (video.width(), video.height());
    let bg = Background::of(video);
    let boxes = track_with(video, &bg, params);
    let s = params.size;
    let mut out = Vec::with_capacity(s * s * video.len());
    for (t, b) in boxes.iter().enumerate() {
        let frame = video.frame(t);
        let mask = foreground(frame, &bg.seen_from(t), w, h, params.threshold);
        let picture: Vec<f32> = match params.appearance {
            Appearance::Silhouette => mask.iter().map(|&m| f32::from(m) * 255.0).collect(),
            Appearance::Masked => frame
                .iter()
                .zip(&mask)
                .map(|(&v, &m)| f32::from(v) * f32::from(m))
                .collect(),
        };
        let side = params.margin * b.height.max(b.width).max(4.0);
        let step = side / s as f32;
        let (left, top) = (b.cx - side / 2.0, b.cy - side / 2.0);
        for v in 0..s {
            let y = top + (v as f32 + 0.5) * step;
            for u in 0..s {
                let x = left + (u as f32 + 0.5) * step;
                out.push(sample(&picture, w, h, x, y).round().clamp(0.0, 255.0) as u8);
            }
        }
    }
    Ok((out, boxes))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A `w x h` video of `n` frames: a gray gradient background and a bright 6x20 figure whose
    /// left edge is at `x(t)`, top at row 30.
    fn walker(w: usize, h: usize, n: usize, x: impl Fn(usize) -> usize) -> Vec<u8> {
        let mut data = Vec::with_capacity(w * h * n);
        for t in 0..n {
            for y in 0..h {
                for xx in 0..w {
                    let inside = (x(t)..x(t) + 6).contains(&xx) && (30..50).contains(&y);
                    data.push(if inside { 230 } else { (40 + xx / 4) as u8 });
                }
            }
        }
        data
    }

    #[test]
    fn follows_a_figure_across_the_frame() {
        let (w, h, n) = (80, 60, 40);
        let data = walker(w, h, n, |t| 5 + t);
        let video = GrayVideo::new(&data, w, h).unwrap();
        let boxes = track_person(&video, &PersonParams::default());
        assert_eq!(boxes.len(), n);
        for (t, b) in boxes.iter().enumerate().skip(3).take(n - 6) {
            assert!(
                (b.cx - (5 + t) as f32 - 3.0).abs() < 0.01,
                "frame {t}: {b:?}"
            );
            assert!((b.cy - 40.0).abs() < 0.01, "frame {t}: {b:?}");
            assert_eq!((b.width, b.height), (6.0, 20.0), "frame {t}");
        }
    }

    #[test]
    fn the_view_centres_and_scales_the_figure() {
        let (w, h, n) = (80, 60, 30);
        let data = walker(w, h, n, |t| 10 + 2 * t);
        let video = GrayVideo::new(&data, w, h).unwrap();
        let params = PersonParams {
            size: 50,
            margin: 2.0,
            ..PersonParams::default()
        };
        let (view, _) = person_view(&video, &params).unwrap();
        assert_eq!(view.len(), 50 * 50 * n);
        // The figure is 20 px tall in a 40 px window: 25 of the 50 rows, centred, every frame;
        // the two edge rows sample it half (bilinear) and stay at the 128 cut: rows 13..=36.
        for t in [5usize, 15, 24] {
            let frame = &view[t * 2500..(t + 1) * 2500];
            let rows: Vec<usize> = (0..50).filter(|&y| frame[y * 50 + 25] > 128).collect();
            assert_eq!(rows.first().copied(), Some(13), "frame {t}");
            assert_eq!(rows.last().copied(), Some(36), "frame {t}");
            assert!(
                frame[..50].iter().all(|&v| v == 0),
                "background shows in frame {t}"
            );
        }
    }

    #[test]
    fn follows_a_figure_under_a_panning_camera() {
        // A textured scene the camera pans across at 1 px per frame (the picture moves left),
        // the figure walking 2 px per frame through the scene: 1 px right in the picture.
        let (w, h, n) = (96, 72, 60);
        let scene = |x: usize, y: usize| {
            let (x, y) = (x as f32, y as f32);
            (120.0 + 50.0 * (x * 0.23).sin() * (y * 0.19).cos() + 30.0 * (x * 0.07).cos()) as u8
        };
        let mut data = Vec::with_capacity(w * h * n);
        for t in 0..n {
            for y in 0..h {
                for x in 0..w {
                    let figure = (20 + t..26 + t).contains(&x) && (30..54).contains(&y);
                    data.push(if figure { 250 } else { scene(x + t, y) });
                }
            }
        }
        let video = GrayVideo::new(&data, w, h).unwrap();
        let boxes = track_person(&video, &PersonParams::default());
        for (t, b) in boxes.iter().enumerate().skip(3).take(n - 6) {
            assert!((b.cx - (23 + t) as f32).abs() < 1.01, "frame {t}: {b:?}");
            assert!((b.cy - 42.0).abs() < 1.01, "frame {t}: {b:?}");
            assert!((b.height - 24.0).abs() < 2.01, "frame {t}: {b:?}");
        }
    }

    #[test]
    fn a_passer_by_does_not_take_the_track() {
        // The performer walks right 1 px per frame; a bigger, brighter figure stands at the far
        // right in frames 15..25 only.
        let (w, h, n) = (100, 60, 40);
        let mut data = walker(w, h, n, |t| 5 + t);
        for t in 15..25 {
            for y in 20..48 {
                for x in 84..94 {
                    data[(t * h + y) * w + x] = 250;
                }
            }
        }
        let video = GrayVideo::new(&data, w, h).unwrap();
        let boxes = track_person(&video, &PersonParams::default());
        for (t, b) in boxes.iter().enumerate().skip(3).take(n - 6) {
            assert!(
                (b.cx - (5 + t) as f32 - 3.0).abs() < 0.01,
                "frame {t}: {b:?}"
            );
            assert_eq!((b.width, b.height), (6.0, 20.0), "frame {t}");
        }
    }

    #[test]
    fn an_empty_scene_gets_the_whole_frame() {
        let data = vec![77u8; 20 * 10 * 5];
        let video = GrayVideo::new(&data, 20, 10).unwrap();
        let boxes = track_person(&video, &PersonParams::default());
        assert!(boxes.iter().all(|b| b.width == 20.0 && b.height == 10.0));
    }
}
