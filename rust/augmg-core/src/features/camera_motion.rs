//! The picture's global motion under a panning or hand-held camera, so that a background can be
//! built for footage whose camera turns (the person tracker's [`super::person`] input).
//!
//! A camera that turns about its own centre moves the whole picture by nearly one translation
//! per frame. Each frame is matched against a key frame by the shift that minimises the mean
//! truncated absolute difference over the overlap (truncated so a moving performer weighs
//! little), searched coarse to fine around the previous frame's shift and refined to a tenth
//! of a pixel by a parabola through the costs. Shifts against one key frame do not accumulate
//! rounding; the key frame moves on every [`REKEY`] frames or when the overlap shrinks.

use super::GrayVideo;

/// Frames matched against one key frame before the next key frame.
const REKEY: usize = 20;
/// A pixel difference counts at most this much (a performer is an outlier, not a shift).
const TRUNCATE: u16 = 40;
/// Coarse search radius, in half-resolution pixels, around the predicted shift.
const COARSE_RADIUS: i32 = 4;

/// Where every frame sits on one canvas: frame `t`'s pixel (x, y) shows the canvas point
/// (x + offsets[t].0, y + offsets[t].1). A still camera gives all-zero offsets.
pub fn frame_offsets(video: &GrayVideo<'_>) -> Vec<(f32, f32)> {
    let (w, h, n) = (video.width(), video.height(), video.len());
    let mut offsets = Vec::with_capacity(n);
    if n == 0 {
        return offsets;
    }
    offsets.push((0.0, 0.0));
    if w < 16 || h < 16 {
        offsets.resize(n, (0.0, 0.0));
        return offsets;
    }
    let halves: Vec<Vec<u8>> = (0..n).map(|t| half(video.frame(t), w, h)).collect();
    let (hw, hh) = (w / 2, h / 2);
    let mut key = 0;
    let mut predicted = (0i32, 0i32);
    for t in 1..n {
        let shift = loop {
            let coarse = best_shift(
                &halves[key],
                &halves[t],
                hw,
                hh,
                (predicted.0 / 2, predicted.1 / 2),
                COARSE_RADIUS,
            );
            let fine = best_shift(
                video.frame(key),
                video.frame(t),
                w,
                h,
                (coarse.0 * 2, coarse.1 * 2),
                1,
            );
            let sub = subpixel(video.frame(key), video.frame(t), w, h, fine);
            let far =
                fine.0.unsigned_abs() as usize > w / 4 || fine.1.unsigned_abs() as usize > h / 4;
            if key + 1 == t || !(far || t - key > REKEY) {
                break (fine, sub);
            }
            // Re-key on the previous frame and match again from there.
            key = t - 1;
            predicted = (0, 0);
        };
        let ((dx, dy), (sx, sy)) = shift;
        predicted = (dx, dy);
        // b(x + d) = a(x): frame t's pixel x + d shows what the key frame's x shows.
        let k = offsets[key];
        offsets.push((k.0 - sx, k.1 - sy));
    }
    offsets
}

/// The frame at half resolution (2x2 means).
fn half(frame: &[u8], w: usize, h: usize) -> Vec<u8> {
    let (hw, hh) = (w / 2, h / 2);
    let mut out = Vec::with_capacity(hw * hh);
    for y in 0..hh {
        for x in 0..hw {
            let at = |dx: usize, dy: usize| u16::from(frame[(2 * y + dy) * w + 2 * x + dx]);
            out.push(((at(0, 0) + at(1, 0) + at(0, 1) + at(1, 1) + 2) / 4) as u8);
        }
    }
    out
}

/// Mean truncated absolute difference between `a(x, y)` and `b(x + dx, y + dy)` over their
/// overlap (infinite when the overlap is under a quarter of the frame).
fn cost(a: &[u8], b: &[u8], w: usize, h: usize, (dx, dy): (i32, i32)) -> f32 {
    let (wi, hi) = (w as i32, h as i32);
    let (x0, x1) = (0.max(-dx), wi.min(wi - dx));
    let (y0, y1) = (0.max(-dy), hi.min(hi - dy));
    if (x1 - x0) * 2 < wi || (y1 - y0) * 2 < hi {
        return f32::INFINITY;
    }
    let mut sum = 0u64;
    for y in y0..y1 {
        let ra = &a[(y * wi + x0) as usize..(y * wi + x1) as usize];
        let start = ((y + dy) * wi + x0 + dx) as usize;
        let rb = &b[start..start + ra.len()];
        sum += ra
            .iter()
            .zip(rb)
            .map(|(&p, &q)| u64::from(u16::from(p.abs_diff(q)).min(TRUNCATE)))
            .sum::<u64>();
    }
    sum as f32 / ((x1 - x0) * (y1 - y0)) as f32
}

/// The integer shift within `radius` of `centre` of least [`cost`] (ties: nearest the centre).
fn best_shift(
    a: &[u8],
    b: &[u8],
    w: usize,
    h: usize,
    centre: (i32, i32),
    radius: i32,
) -> (i32, i32) {
    let mut best = (f32::INFINITY, 0, centre);
    for dy in -radius..=radius {
        for dx in -radius..=radius {
            let d = (centre.0 + dx, centre.1 + dy);
            let c = cost(a, b, w, h, d);
            let r = dx * dx + dy * dy;
            if c < best.0 || (c == best.0 && r < best.1) {
                best = (c, r, d);
            }
        }
    }
    best.2
}

/// `d` refined per axis by the vertex of the parabola through the costs at d-1, d, d+1.
fn subpixel(a: &[u8], b: &[u8], w: usize, h: usize, d: (i32, i32)) -> (f32, f32) {
    let c0 = cost(a, b, w, h, d);
    let vertex = |minus: f32, plus: f32| {
        let curve = minus + plus - 2.0 * c0;
        if curve > 0.0 && minus.is_finite() && plus.is_finite() {
            (0.5 * (minus - plus) / curve).clamp(-0.5, 0.5)
        } else {
            0.0
        }
    };
    let x = vertex(
        cost(a, b, w, h, (d.0 - 1, d.1)),
        cost(a, b, w, h, (d.0 + 1, d.1)),
    );
    let y = vertex(
        cost(a, b, w, h, (d.0, d.1 - 1)),
        cost(a, b, w, h, (d.0, d.1 + 1)),
    );
    (d.0 as f32 + x, d.1 as f32 + y)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A smooth textured scene sampled at integer pixel (x, y) of the canvas.
    fn scene(x: f32, y: f32) -> u8 {
        let v =
            128.0 + 60.0 * (x * 0.21).sin() * (y * 0.17).cos() + 40.0 * (x * 0.05 + y * 0.09).sin();
        v.clamp(0.0, 255.0) as u8
    }

    #[test]
    fn a_panning_camera_is_followed_without_drift() {
        let (w, h, n) = (96, 72, 90);
        // The camera pans 0.7 px right and 0.3 px down per frame (the picture moves left/up),
        // with a small figure walking through the middle.
        let pan = |t: usize| (0.7 * t as f32, 0.3 * t as f32);
        let mut data = Vec::with_capacity(w * h * n);
        for t in 0..n {
            let (ox, oy) = pan(t);
            for y in 0..h {
                for x in 0..w {
                    let figure = (40 + t / 3..46 + t / 3).contains(&x) && (20..44).contains(&y);
                    data.push(if figure {
                        250
                    } else {
                        scene(x as f32 + ox.round(), y as f32 + oy.round())
                    });
                }
            }
        }
        let video = GrayVideo::new(&data, w, h).unwrap();
        let offsets = frame_offsets(&video);
        assert_eq!(offsets.len(), n);
        for (t, &(x, y)) in offsets.iter().enumerate() {
            let (ex, ey) = pan(t);
            assert!(
                (x - ex.round()).abs() < 0.6 && (y - ey.round()).abs() < 0.6,
                "frame {t}: {x} {y}, expected {} {}",
                ex.round(),
                ey.round()
            );
        }
    }

    #[test]
    fn a_still_camera_gives_zero_offsets() {
        let (w, h, n) = (64, 48, 12);
        let mut data = Vec::new();
        for t in 0..n {
            for y in 0..h {
                for x in 0..w {
                    let figure = (10 + 2 * t..16 + 2 * t).contains(&x) && (10..30).contains(&y);
                    data.push(if figure {
                        240
                    } else {
                        scene(x as f32, y as f32)
                    });
                }
            }
        }
        let video = GrayVideo::new(&data, w, h).unwrap();
        assert!(frame_offsets(&video)
            .iter()
            .all(|&(x, y)| x.abs() < 0.25 && y.abs() < 0.25));
    }
}
