//! Person crops: a rotated square of the frame resampled to the network's 256x256 input, the
//! map from crop pixels back to image pixels, and the motion bounding box that places the first
//! crop (frame differencing against the neighbouring frames).

/// An axis-aligned box in image pixels: x0 <= x < x1, y0 <= y < y1.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BBox {
    /// Left edge.
    pub x0: f64,
    /// Top edge.
    pub y0: f64,
    /// Right edge.
    pub x1: f64,
    /// Bottom edge.
    pub y1: f64,
}

impl BBox {
    /// Width.
    pub fn width(&self) -> f64 {
        self.x1 - self.x0
    }

    /// Height.
    pub fn height(&self) -> f64 {
        self.y1 - self.y0
    }

    /// True when (x, y) lies inside the box grown by `margin` times its size on every side.
    pub fn contains(&self, x: f64, y: f64, margin: f64) -> bool {
        let mx = margin * self.width();
        let my = margin * self.height();
        x >= self.x0 - mx && x <= self.x1 + mx && y >= self.y0 - my && y <= self.y1 + my
    }
}

/// A rotated square region of an image: centre, side and rotation.
///
/// Crop pixel (u, v) of an `n x n` crop (continuous coordinates, 0..n) maps to the image point
/// `centre + M * ((u/n - 0.5) * side, (v/n - 0.5) * side)` with `M = [[cos, -sin], [sin, cos]]`;
/// a positive angle turns the crop clockwise on screen (y down).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CropRect {
    /// Centre x, image pixels.
    pub cx: f64,
    /// Centre y, image pixels.
    pub cy: f64,
    /// Side, image pixels.
    pub side: f64,
    /// Rotation, radians.
    pub angle: f64,
}

impl CropRect {
    /// The square around `b` (its longer side times `scale`), unrotated.
    pub fn around(b: &BBox, scale: f64) -> Self {
        CropRect {
            cx: 0.5 * (b.x0 + b.x1),
            cy: 0.5 * (b.y0 + b.y1),
            side: b.width().max(b.height()).max(1.0) * scale,
            angle: 0.0,
        }
    }

    /// Whether the crop can hold a person in a `width x height` image: finite, more than 8
    /// pixels and less than 4 times the image's longer side.
    pub fn plausible(&self, width: usize, height: usize) -> bool {
        let longest = width.max(height) as f64;
        [self.cx, self.cy, self.angle].iter().all(|v| v.is_finite())
            && self.side > 8.0
            && self.side < 4.0 * longest
    }

    /// Image point of crop pixel (u, v) of an `n x n` crop.
    pub fn to_image(&self, u: f64, v: f64, n: usize) -> (f64, f64) {
        let dx = (u / n as f64 - 0.5) * self.side;
        let dy = (v / n as f64 - 0.5) * self.side;
        let (s, c) = self.angle.sin_cos();
        (self.cx + c * dx - s * dy, self.cy + s * dx + c * dy)
    }

    /// The square that MediaPipe derives from two alignment points: centred on `centre`,
    /// side `2 * |scale_point - centre| * scale`, turned so that `scale_point` is straight up.
    pub fn from_alignment(centre: (f64, f64), scale_point: (f64, f64), scale: f64) -> Self {
        let (vx, vy) = (scale_point.0 - centre.0, scale_point.1 - centre.1);
        let r = (vx * vx + vy * vy).sqrt();
        // M (0, -1) must be the unit vector (vx, vy) / r: sin = vx / r, cos = -vy / r.
        let angle = if r > 0.0 { vx.atan2(-vy) } else { 0.0 };
        CropRect {
            cx: centre.0,
            cy: centre.1,
            side: 2.0 * r * scale,
            angle,
        }
    }
}

/// An RGB image, 8 bits per channel, row-major (H, W, 3).
#[derive(Debug, Clone, Copy)]
pub struct RgbImage<'a> {
    /// Pixels, `height * width * 3` bytes.
    pub data: &'a [u8],
    /// Width, pixels.
    pub width: usize,
    /// Height, pixels.
    pub height: usize,
}

impl RgbImage<'_> {
    /// Bilinear sample of channel values (0..255) at continuous coordinates (pixel centres at
    /// +0.5); outside the image is black.
    fn sample(&self, x: f64, y: f64) -> [f64; 3] {
        let fx = x - 0.5;
        let fy = y - 0.5;
        let x0 = fx.floor();
        let y0 = fy.floor();
        let ax = fx - x0;
        let ay = fy - y0;
        let mut out = [0.0; 3];
        for (dy, wy) in [(0i64, 1.0 - ay), (1, ay)] {
            for (dx, wx) in [(0i64, 1.0 - ax), (1, ax)] {
                let w = wx * wy;
                if w == 0.0 {
                    continue;
                }
                let xi = x0 as i64 + dx;
                let yi = y0 as i64 + dy;
                if xi < 0 || yi < 0 || xi >= self.width as i64 || yi >= self.height as i64 {
                    continue;
                }
                let o = (yi as usize * self.width + xi as usize) * 3;
                for (c, v) in out.iter_mut().enumerate() {
                    *v += w * self.data[o + c] as f64;
                }
            }
        }
        out
    }
}

/// Resamples `rect` of `image` into an `n x n` RGB float crop (0..1, NHWC). Each crop pixel
/// averages a `k x k` grid of bilinear samples, `k = ceil(side / n)` (at most 8), which
/// approximates area filtering when the crop shrinks the image.
pub fn sample_crop(image: &RgbImage<'_>, rect: &CropRect, n: usize) -> Vec<f32> {
    let k = ((rect.side / n as f64).ceil() as usize).clamp(1, 8);
    let mut out = vec![0f32; n * n * 3];
    let inv = 1.0 / (k * k) as f64 / 255.0;
    for v in 0..n {
        for u in 0..n {
            let mut acc = [0.0; 3];
            for sy in 0..k {
                for sx in 0..k {
                    let cu = u as f64 + (sx as f64 + 0.5) / k as f64;
                    let cv = v as f64 + (sy as f64 + 0.5) / k as f64;
                    let (x, y) = rect.to_image(cu, cv, n);
                    let s = image.sample(x, y);
                    for c in 0..3 {
                        acc[c] += s[c];
                    }
                }
            }
            let o = (v * n + u) * 3;
            for c in 0..3 {
                out[o + c] = (acc[c] * inv) as f32;
            }
        }
    }
    out
}

/// Settings of the motion box.
#[derive(Debug, Clone, PartialEq)]
pub struct MotionBoxParams {
    /// A pixel moves when both its differences to the previous and next frame exceed this.
    pub threshold: u8,
    /// Radius (pixels) of the dilation that joins a moving body's pieces.
    pub dilate: usize,
    /// Components smaller than this fraction of the frame are ignored.
    pub min_fraction: f64,
}

impl Default for MotionBoxParams {
    fn default() -> Self {
        MotionBoxParams {
            threshold: 12,
            dilate: 3,
            min_fraction: 0.0005,
        }
    }
}

/// The bounding box of the largest moving region of gray frame `cur` (`width x height`):
/// pixels whose differences to both `prev` and `next` exceed the threshold (the double
/// difference suppresses the ghost that a single difference leaves where the body was), dilated,
/// then the largest 8-connected component. `None` when nothing moves.
pub fn motion_box(
    prev: &[u8],
    cur: &[u8],
    next: &[u8],
    width: usize,
    height: usize,
    params: &MotionBoxParams,
) -> Option<BBox> {
    let n = width * height;
    assert!(
        prev.len() == n && cur.len() == n && next.len() == n,
        "frame sizes"
    );
    let moving: Vec<u8> = (0..n)
        .map(|i| {
            u8::from(
                cur[i].abs_diff(prev[i]) > params.threshold
                    && cur[i].abs_diff(next[i]) > params.threshold,
            )
        })
        .collect();
    let mask = dilate(&moving, width, height, params.dilate);
    let mut label = vec![0u32; n];
    let mut best: Option<(usize, BBox)> = None;
    let mut next_label = 0u32;
    let mut stack = Vec::new();
    for start in 0..n {
        if mask[start] == 0 || label[start] != 0 {
            continue;
        }
        next_label += 1;
        label[start] = next_label;
        stack.push(start);
        // Count only the undilated moving pixels of the component, box them too.
        let mut count = 0usize;
        let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0usize, 0usize);
        while let Some(i) = stack.pop() {
            let (x, y) = (i % width, i / width);
            if moving[i] != 0 {
                count += 1;
                x0 = x0.min(x);
                y0 = y0.min(y);
                x1 = x1.max(x);
                y1 = y1.max(y);
            }
            for dy in -1i64..=1 {
                for dx in -1i64..=1 {
                    let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                    if nx < 0 || ny < 0 || nx >= width as i64 || ny >= height as i64 {
                        continue;
                    }
                    let j = ny as usize * width + nx as usize;
                    if mask[j] != 0 && label[j] == 0 {
                        label[j] = next_label;
                        stack.push(j);
                    }
                }
            }
        }
        if count == 0 || (count as f64) < params.min_fraction * n as f64 {
            continue;
        }
        if best.as_ref().is_none_or(|(c, _)| count > *c) {
            best = Some((
                count,
                BBox {
                    x0: x0 as f64,
                    y0: y0 as f64,
                    x1: (x1 + 1) as f64,
                    y1: (y1 + 1) as f64,
                },
            ));
        }
    }
    best.map(|(_, b)| b)
}

/// Binary dilation by a (2r+1)^2 square (separable: rows, then columns).
fn dilate(mask: &[u8], width: usize, height: usize, r: usize) -> Vec<u8> {
    if r == 0 {
        return mask.to_vec();
    }
    let mut rows = vec![0u8; mask.len()];
    for y in 0..height {
        let row = &mask[y * width..(y + 1) * width];
        let mut last_on: Option<usize> = None;
        // Forward pass: set if some pixel within r to the left (incl.) is on.
        for x in 0..width {
            if row[x] != 0 {
                last_on = Some(x);
            }
            if last_on.is_some_and(|l| x - l <= r) {
                rows[y * width + x] = 1;
            }
        }
        let mut last_on: Option<usize> = None;
        for x in (0..width).rev() {
            if row[x] != 0 {
                last_on = Some(x);
            }
            if last_on.is_some_and(|l| l - x <= r) {
                rows[y * width + x] = 1;
            }
        }
    }
    let mut out = vec![0u8; mask.len()];
    for x in 0..width {
        let mut last_on: Option<usize> = None;
        for y in 0..height {
            if rows[y * width + x] != 0 {
                last_on = Some(y);
            }
            if last_on.is_some_and(|l| y - l <= r) {
                out[y * width + x] = 1;
            }
        }
        let mut last_on: Option<usize> = None;
        for y in (0..height).rev() {
            if rows[y * width + x] != 0 {
                last_on = Some(y);
            }
            if last_on.is_some_and(|l| l - y <= r) {
                out[y * width + x] = 1;
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn alignment_rect_points_up() {
        let r = CropRect::from_alignment((100.0, 100.0), (100.0, 50.0), 1.25);
        assert!(r.angle.abs() < 1e-12);
        assert!((r.side - 125.0).abs() < 1e-9);
        // Crop top centre maps towards the scale point.
        let (x, y) = r.to_image(128.0, 0.0, 256);
        assert!((x - 100.0).abs() < 1e-9 && (y - 37.5).abs() < 1e-9);
        // Scale point to the right: the crop's up is the image's +x.
        let r = CropRect::from_alignment((0.0, 0.0), (10.0, 0.0), 1.0);
        let (x, y) = r.to_image(128.0, 0.0, 256);
        assert!((x - 10.0).abs() < 1e-9 && y.abs() < 1e-9, "{x} {y}");
    }

    #[test]
    fn identity_crop_reproduces_pixels() {
        let (w, h) = (8usize, 8usize);
        let data: Vec<u8> = (0..w * h * 3).map(|i| (i * 7 % 251) as u8).collect();
        let img = RgbImage {
            data: &data,
            width: w,
            height: h,
        };
        let rect = CropRect {
            cx: 4.0,
            cy: 4.0,
            side: 8.0,
            angle: 0.0,
        };
        let crop = sample_crop(&img, &rect, 8);
        for (a, b) in crop.iter().zip(&data) {
            assert!((a * 255.0 - *b as f32).abs() < 1e-3);
        }
    }

    #[test]
    fn motion_box_finds_the_moving_square() {
        let (w, h) = (64usize, 48usize);
        let frame = |x0: usize| {
            let mut f = vec![50u8; w * h];
            for y in 10..30 {
                for x in x0..x0 + 10 {
                    f[y * w + x] = 200;
                }
            }
            f
        };
        let (a, b, c) = (frame(10), frame(20), frame(30));
        let bx = motion_box(&a, &b, &c, w, h, &MotionBoxParams::default()).unwrap();
        assert_eq!((bx.x0, bx.y0, bx.x1, bx.y1), (20.0, 10.0, 30.0, 30.0));
        assert!(motion_box(&a, &a, &a, w, h, &MotionBoxParams::default()).is_none());
    }
}
