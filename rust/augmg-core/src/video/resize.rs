//! Area (box-filter) resizing of 8-bit frames into a working size, letterboxed or stretched.
//!
//! Each output pixel is the mean of the source pixels it covers, weighted by the covered
//! fraction, so downscaling does not alias; upscaling blends the one or two source pixels
//! under each output pixel. Letterbox padding is black (0).

use super::frames::{Fit, Placement};

/// Source range and normalised weights of one output sample.
#[derive(Clone, Debug)]
struct Taps {
    start: usize,
    weights: Vec<f32>,
}

fn area_taps(src: usize, dst: usize) -> Vec<Taps> {
    let scale = src as f64 / dst as f64;
    (0..dst)
        .map(|o| {
            let a = o as f64 * scale;
            let b = ((o + 1) as f64 * scale).min(src as f64);
            let start = (a.floor() as usize).min(src - 1);
            let end = (b.ceil() as usize).clamp(start + 1, src);
            let mut weights: Vec<f32> = (start..end)
                .map(|i| ((b.min((i + 1) as f64) - a.max(i as f64)).max(0.0)) as f32)
                .collect();
            let sum: f32 = weights.iter().sum();
            if sum > 0.0 {
                weights.iter_mut().for_each(|w| *w /= sum);
            } else {
                weights.iter_mut().for_each(|w| *w = 0.0);
                weights[0] = 1.0;
            }
            Taps { start, weights }
        })
        .collect()
}

/// Where a `src_w x src_h` picture goes inside a `dst_w x dst_h` frame.
pub fn placement(src_w: u32, src_h: u32, dst_w: u32, dst_h: u32, fit: Fit) -> Placement {
    let (cw, ch) = match fit {
        Fit::Stretch => (dst_w, dst_h),
        Fit::Letterbox => {
            let s = (dst_w as f64 / src_w as f64).min(dst_h as f64 / src_h as f64);
            let cw = ((src_w as f64 * s).round() as u32).clamp(1, dst_w);
            let ch = ((src_h as f64 * s).round() as u32).clamp(1, dst_h);
            (cw, ch)
        }
    };
    Placement {
        scale_x: cw as f64 / src_w as f64,
        scale_y: ch as f64 / src_h as f64,
        offset_x: (dst_w - cw) / 2,
        offset_y: (dst_h - ch) / 2,
        content_width: cw,
        content_height: ch,
    }
}

/// A reusable resizer for one source size, working size, fit and channel count.
#[derive(Clone, Debug)]
pub struct Resizer {
    src_w: usize,
    src_h: usize,
    dst_w: usize,
    dst_h: usize,
    channels: usize,
    place: Placement,
    cols: Vec<Taps>,
    rows: Vec<Taps>,
    tmp: Vec<f32>,
}

impl Resizer {
    /// Prepares the filter taps.
    pub fn new(src: (u32, u32), dst: (u32, u32), fit: Fit, channels: usize) -> Self {
        let place = placement(src.0, src.1, dst.0, dst.1, fit);
        Resizer {
            src_w: src.0 as usize,
            src_h: src.1 as usize,
            dst_w: dst.0 as usize,
            dst_h: dst.1 as usize,
            channels,
            place,
            cols: area_taps(src.0 as usize, place.content_width as usize),
            rows: area_taps(src.1 as usize, place.content_height as usize),
            tmp: Vec::new(),
        }
    }

    /// Where the picture lies in the output.
    pub fn placement(&self) -> Placement {
        self.place
    }

    /// Source size this resizer was built for.
    pub fn source_size(&self) -> (u32, u32) {
        (self.src_w as u32, self.src_h as u32)
    }

    /// Bytes of one output frame.
    pub fn output_len(&self) -> usize {
        self.dst_w * self.dst_h * self.channels
    }

    /// Resizes `src` (rows of `stride` bytes) into `dst` (`output_len` bytes, overwritten).
    pub fn run(&mut self, src: &[u8], stride: usize, dst: &mut [u8]) {
        let c = self.channels;
        let (cw, ch) = (
            self.place.content_width as usize,
            self.place.content_height as usize,
        );
        let (ox, oy) = (self.place.offset_x as usize, self.place.offset_y as usize);
        debug_assert!(stride >= self.src_w * c);
        debug_assert!(src.len() >= stride * (self.src_h - 1) + self.src_w * c);
        debug_assert_eq!(dst.len(), self.output_len());
        let out_stride = self.dst_w * c;
        if cw != self.dst_w || ch != self.dst_h {
            dst.fill(0);
        }
        if cw == self.src_w && ch == self.src_h {
            for y in 0..ch {
                let row = &src[y * stride..y * stride + cw * c];
                let at = (oy + y) * out_stride + ox * c;
                dst[at..at + cw * c].copy_from_slice(row);
            }
            return;
        }
        // Horizontal pass into f32 rows of the content width.
        let row_len = cw * c;
        self.tmp.resize(self.src_h * row_len, 0.0);
        for y in 0..self.src_h {
            let row = &src[y * stride..y * stride + self.src_w * c];
            let out = &mut self.tmp[y * row_len..(y + 1) * row_len];
            for (x, taps) in self.cols.iter().enumerate() {
                for k in 0..c {
                    let mut acc = 0.0f32;
                    for (i, w) in taps.weights.iter().enumerate() {
                        acc += w * row[(taps.start + i) * c + k] as f32;
                    }
                    out[x * c + k] = acc;
                }
            }
        }
        // Vertical pass into the output.
        let mut acc = vec![0.0f32; row_len];
        for (y, taps) in self.rows.iter().enumerate() {
            acc.fill(0.0);
            for (i, w) in taps.weights.iter().enumerate() {
                let r = &self.tmp[(taps.start + i) * row_len..(taps.start + i + 1) * row_len];
                for (a, v) in acc.iter_mut().zip(r) {
                    *a += w * v;
                }
            }
            let at = (oy + y) * out_stride + ox * c;
            for (d, a) in dst[at..at + row_len].iter_mut().zip(&acc) {
                *d = (a + 0.5).clamp(0.0, 255.0) as u8;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn letterbox_portrait_into_landscape_is_centred() {
        let p = placement(1080, 1920, 160, 120, Fit::Letterbox);
        assert_eq!((p.content_width, p.content_height), (68, 120));
        assert_eq!((p.offset_x, p.offset_y), (46, 0));
        let s = placement(1080, 1920, 160, 120, Fit::Stretch);
        assert_eq!(
            (s.content_width, s.content_height, s.offset_x),
            (160, 120, 0)
        );
    }

    #[test]
    fn constant_image_stays_constant_and_padding_is_black() {
        let src = vec![200u8; 30 * 40];
        let mut r = Resizer::new((30, 40), (16, 12), Fit::Letterbox, 1);
        let mut dst = vec![7u8; r.output_len()];
        r.run(&src, 30, &mut dst);
        let p = r.placement();
        for y in 0..12 {
            for x in 0..16 {
                let inside = x >= p.offset_x as usize
                    && x < (p.offset_x + p.content_width) as usize
                    && y >= p.offset_y as usize
                    && y < (p.offset_y + p.content_height) as usize;
                assert_eq!(dst[y * 16 + x], if inside { 200 } else { 0 }, "({x}, {y})");
            }
        }
    }

    #[test]
    fn halving_averages_two_by_two_blocks() {
        let src: Vec<u8> = (0..16).map(|i| (i * 10) as u8).collect(); // 4x4
        let mut r = Resizer::new((4, 4), (2, 2), Fit::Stretch, 1);
        let mut dst = vec![0u8; 4];
        r.run(&src, 4, &mut dst);
        // block (0,0): 0,10,40,50 -> 25
        assert_eq!(dst, vec![25, 45, 105, 125]);
    }

    #[test]
    fn rgb_channels_do_not_mix() {
        let mut src = Vec::new();
        for _ in 0..(6 * 6) {
            src.extend_from_slice(&[255, 0, 10]);
        }
        let mut r = Resizer::new((6, 6), (4, 3), Fit::Stretch, 3);
        let mut dst = vec![0u8; r.output_len()];
        r.run(&src, 18, &mut dst);
        for px in dst.chunks(3) {
            assert_eq!(px, &[255, 0, 10]);
        }
    }
}
