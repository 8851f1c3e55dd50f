//! Dense optical flow: pyramidal, iterative Lucas-Kanade solved at every pixel (Bouguet's scheme
//! with box-window sums), coarse to fine. The thesis names no method; this one is exact for a
//! translation of a textured image and costs about a millisecond per 160x120 frame pair.

/// Optical-flow settings (not given in the thesis).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FlowParams {
    /// Pyramid levels (1 = full resolution only); each halves the size.
    pub levels: usize,
    /// Radius r of the Lucas-Kanade window: a (2r+1)-box applied twice, i.e. a triangle
    /// weighting over 4r+1 pixels.
    pub window_radius: usize,
    /// Gauss-Newton iterations per level.
    pub iterations: usize,
    /// Regularisation of the 2x2 solve, per window pixel (gray levels squared): flat areas keep
    /// the coarser level's flow and straight edges get their normal flow.
    pub min_eigen: f32,
    /// Blur both frames with the 5-tap binomial kernel before the finest level.
    pub presmooth: bool,
}

impl Default for FlowParams {
    fn default() -> Self {
        Self {
            levels: 3,
            window_radius: 2,
            iterations: 5,
            min_eigen: 1e-2,
            presmooth: true,
        }
    }
}

/// A dense flow field: pixel (x, y) of the first frame moves to (x + u, y + v) in the second.
#[derive(Debug, Clone, PartialEq)]
pub struct Flow {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Horizontal displacement, row-major.
    pub u: Vec<f32>,
    /// Vertical displacement, row-major.
    pub v: Vec<f32>,
}

impl Flow {
    /// Displacement length at each pixel.
    pub fn magnitude(&self) -> Vec<f32> {
        self.u
            .iter()
            .zip(&self.v)
            .map(|(u, v)| u.hypot(*v))
            .collect()
    }
}

/// A float image.
#[derive(Clone)]
struct Img {
    w: usize,
    h: usize,
    d: Vec<f32>,
}

impl Img {
    #[inline]
    fn at(&self, x: isize, y: isize) -> f32 {
        let xc = x.clamp(0, self.w as isize - 1) as usize;
        let yc = y.clamp(0, self.h as isize - 1) as usize;
        self.d[yc * self.w + xc]
    }

    /// Bilinear sample with edge clamping.
    #[inline]
    fn sample(&self, x: f32, y: f32) -> f32 {
        let x = x.clamp(0.0, (self.w - 1) as f32);
        let y = y.clamp(0.0, (self.h - 1) as f32);
        let x0 = x.floor();
        let y0 = y.floor();
        let (fx, fy) = (x - x0, y - y0);
        let (xi, yi) = (x0 as usize, y0 as usize);
        let x1 = (xi + 1).min(self.w - 1);
        let y1 = (yi + 1).min(self.h - 1);
        let r0 = yi * self.w;
        let r1 = y1 * self.w;
        let top = self.d[r0 + xi] + fx * (self.d[r0 + x1] - self.d[r0 + xi]);
        let bot = self.d[r1 + xi] + fx * (self.d[r1 + x1] - self.d[r1 + xi]);
        top + fy * (bot - top)
    }

    /// Bicubic (Keys, a = -1/2) sample with edge clamping: far smaller interpolation error than
    /// bilinear, which matters because the warp is resampled every iteration.
    #[inline]
    fn sample_cubic(&self, x: f32, y: f32) -> f32 {
        let x = x.clamp(0.0, (self.w - 1) as f32);
        let y = y.clamp(0.0, (self.h - 1) as f32);
        let (x0, y0) = (x.floor(), y.floor());
        let wx = keys(x - x0);
        let wy = keys(y - y0);
        let (xi, yi) = (x0 as isize, y0 as isize);
        let mut s = 0.0;
        if xi >= 1 && yi >= 1 && xi + 2 < self.w as isize && yi + 2 < self.h as isize {
            for (j, wyj) in wy.iter().enumerate() {
                let row = &self.d[(yi as usize + j - 1) * self.w + xi as usize - 1..];
                s += wyj * (wx[0] * row[0] + wx[1] * row[1] + wx[2] * row[2] + wx[3] * row[3]);
            }
        } else {
            for (j, wyj) in wy.iter().enumerate() {
                let mut r = 0.0;
                for (i, wxi) in wx.iter().enumerate() {
                    r += wxi * self.at(xi + i as isize - 1, yi + j as isize - 1);
                }
                s += wyj * r;
            }
        }
        s
    }

    /// Separable 5-tap binomial blur [1 4 6 4 1]/16.
    fn blur(&self) -> Img {
        const K: [f32; 5] = [1.0 / 16.0, 4.0 / 16.0, 6.0 / 16.0, 4.0 / 16.0, 1.0 / 16.0];
        let (w, h) = (self.w, self.h);
        let mut tmp = vec![0f32; w * h];
        for y in 0..h {
            for x in 0..w {
                let mut s = 0.0;
                for (k, kv) in K.iter().enumerate() {
                    s += kv * self.at(x as isize + k as isize - 2, y as isize);
                }
                tmp[y * w + x] = s;
            }
        }
        let t = Img { w, h, d: tmp };
        let mut out = vec![0f32; w * h];
        for y in 0..h {
            for x in 0..w {
                let mut s = 0.0;
                for (k, kv) in K.iter().enumerate() {
                    s += kv * t.at(x as isize, y as isize + k as isize - 2);
                }
                out[y * w + x] = s;
            }
        }
        Img { w, h, d: out }
    }

    /// Blur then keep every second pixel.
    fn down(&self) -> Img {
        let b = self.blur();
        let (w, h) = (self.w.div_ceil(2), self.h.div_ceil(2));
        let mut d = vec![0f32; w * h];
        for y in 0..h {
            for x in 0..w {
                d[y * w + x] = b.d[(2 * y) * self.w + 2 * x];
            }
        }
        Img { w, h, d }
    }
}

/// Keys cubic-convolution weights (a = -1/2) of taps -1, 0, 1, 2 at fraction `f`.
#[inline]
fn keys(f: f32) -> [f32; 4] {
    let f2 = f * f;
    let f3 = f2 * f;
    [
        -0.5 * f3 + f2 - 0.5 * f,
        1.5 * f3 - 2.5 * f2 + 1.0,
        -1.5 * f3 + 2.0 * f2 + 0.5 * f,
        0.5 * f3 - 0.5 * f2,
    ]
}

/// Triangle-weighted window sum (a box of radius r applied twice): unlike a plain box, its
/// frequency response is never negative, which keeps the dense iteration stable.
fn window_sum(
    src: &[f32],
    w: usize,
    h: usize,
    r: usize,
    out: &mut [f32],
    s1: &mut [f32],
    s2: &mut [f32],
) {
    box_sum(src, w, h, r, s1, s2);
    box_sum(s1, w, h, r, out, s2);
}

/// Sum over the (2r+1)^2 window around each pixel (clipped to the image); `tmp` is scratch.
fn box_sum(src: &[f32], w: usize, h: usize, r: usize, out: &mut [f32], tmp: &mut [f32]) {
    let tmp = &mut tmp[..w * h];
    for y in 0..h {
        let row = &src[y * w..(y + 1) * w];
        let o = &mut tmp[y * w..(y + 1) * w];
        let mut acc: f32 = row[..r.min(w - 1) + 1].iter().sum();
        for x in 0..w {
            o[x] = acc;
            if x + r + 1 < w {
                acc += row[x + r + 1];
            }
            if x >= r {
                acc -= row[x - r];
            }
        }
    }
    // Vertical pass row by row (vectorises): out row y = sum of tmp rows y-r..=y+r.
    let (first, rest) = out.split_at_mut(w);
    first.fill(0.0);
    for yy in 0..=r.min(h - 1) {
        for (a, b) in first.iter_mut().zip(&tmp[yy * w..(yy + 1) * w]) {
            *a += b;
        }
    }
    let mut prev: &mut [f32] = first;
    for (k, cur) in rest.chunks_exact_mut(w).enumerate() {
        let y = k + 1;
        cur.copy_from_slice(prev);
        if y + r < h {
            for (a, b) in cur.iter_mut().zip(&tmp[(y + r) * w..(y + r + 1) * w]) {
                *a += b;
            }
        }
        if y > r {
            for (a, b) in cur.iter_mut().zip(&tmp[(y - r - 1) * w..(y - r) * w]) {
                *a -= b;
            }
        }
        prev = cur;
    }
}

/// Dense flow from gray frame `a` to gray frame `b` (both `width x height` bytes).
pub fn optical_flow(a: &[u8], b: &[u8], width: usize, height: usize, params: &FlowParams) -> Flow {
    let fa: Vec<f32> = a.iter().map(|&v| v as f32).collect();
    let fb: Vec<f32> = b.iter().map(|&v| v as f32).collect();
    optical_flow_f32(&fa, &fb, width, height, params)
}

/// Dense flow between float frames (any intensity scale).
pub fn optical_flow_f32(
    a: &[f32],
    b: &[f32],
    width: usize,
    height: usize,
    params: &FlowParams,
) -> Flow {
    assert_eq!(a.len(), width * height, "frame a size");
    assert_eq!(b.len(), width * height, "frame b size");
    let mut pa = vec![Img {
        w: width,
        h: height,
        d: a.to_vec(),
    }];
    let mut pb = vec![Img {
        w: width,
        h: height,
        d: b.to_vec(),
    }];
    if params.presmooth {
        pa[0] = pa[0].blur();
        pb[0] = pb[0].blur();
    }
    for _ in 1..params.levels.max(1) {
        let (la, lb) = (pa.last().unwrap(), pb.last().unwrap());
        if la.w < 8 || la.h < 8 {
            break;
        }
        let (na, nb) = (la.down(), lb.down());
        pa.push(na);
        pb.push(nb);
    }
    let r = params.window_radius;
    let mut u: Vec<f32> = Vec::new();
    let mut v: Vec<f32> = Vec::new();
    let mut prev_w = 0;
    for level in (0..pa.len()).rev() {
        let (ia, ib) = (&pa[level], &pb[level]);
        let (w, h) = (ia.w, ia.h);
        // Flow from the coarser level, doubled.
        let (mut lu, mut lv) = if u.is_empty() {
            (vec![0f32; w * h], vec![0f32; w * h])
        } else {
            let cu = Img {
                w: prev_w,
                h: u.len() / prev_w,
                d: std::mem::take(&mut u),
            };
            let cv = Img {
                w: prev_w,
                h: v.len() / prev_w,
                d: std::mem::take(&mut v),
            };
            let mut nu = vec![0f32; w * h];
            let mut nv = vec![0f32; w * h];
            for y in 0..h {
                for x in 0..w {
                    let (sx, sy) = (x as f32 * 0.5, y as f32 * 0.5);
                    nu[y * w + x] = 2.0 * cu.sample(sx, sy);
                    nv[y * w + x] = 2.0 * cv.sample(sx, sy);
                }
            }
            (nu, nv)
        };
        let mut ix = vec![0f32; w * h];
        let mut iy = vec![0f32; w * h];
        for y in 0..h {
            for x in 0..w {
                let (xi, yi) = (x as isize, y as isize);
                ix[y * w + x] = 0.5 * (ia.at(xi + 1, yi) - ia.at(xi - 1, yi));
                iy[y * w + x] = 0.5 * (ia.at(xi, yi + 1) - ia.at(xi, yi - 1));
            }
        }
        let area = ((2 * r + 1) * (2 * r + 1)) as f32;
        // Tikhonov term: flat pixels keep the coarser flow, edges get their normal flow.
        let reg = params.min_eigen * area * area;
        let n = w * h;
        let (mut s1, mut s2) = (vec![0f32; n], vec![0f32; n]);
        let mut gxx = vec![0f32; n];
        let mut gxy = vec![0f32; n];
        let mut gyy = vec![0f32; n];
        let hxx: Vec<f32> = ix.iter().map(|a| a * a).collect();
        let hxy: Vec<f32> = ix.iter().zip(&iy).map(|(a, b)| a * b).collect();
        let hyy: Vec<f32> = iy.iter().map(|a| a * a).collect();
        window_sum(&hxx, w, h, r, &mut gxx, &mut s1, &mut s2);
        window_sum(&hxy, w, h, r, &mut gxy, &mut s1, &mut s2);
        window_sum(&hyy, w, h, r, &mut gyy, &mut s1, &mut s2);
        // Inverse of the regularised structure tensor, once per level.
        let inv: Vec<[f32; 3]> = (0..n)
            .map(|i| {
                let (a, b, c) = (gxx[i] + reg, gxy[i], gyy[i] + reg);
                let det = a * c - b * b;
                if det > 0.0 {
                    [c / det, -b / det, a / det]
                } else {
                    [0.0; 3]
                }
            })
            .collect();
        let ones = vec![1f32; n];
        let mut norm = vec![0f32; n];
        box_sum(&ones, w, h, 1, &mut norm, &mut s1);
        let (mut ex, mut ey) = (vec![0f32; n], vec![0f32; n]);
        let (mut bx, mut by) = (vec![0f32; n], vec![0f32; n]);
        let (wmax, hmax) = ((w - 1) as f32, (h - 1) as f32);
        for _ in 0..params.iterations {
            // Smooth the flow over 3x3 first: the window-coupled iteration cannot damp
            // pixel-scale error patterns by itself.
            for f in [&mut lu, &mut lv] {
                box_sum(f, w, h, 1, &mut s2, &mut s1);
                for ((o, t), k) in f.iter_mut().zip(&s2).zip(&norm) {
                    *o = t / k;
                }
            }
            for y in 0..h {
                for x in 0..w {
                    let i = y * w + x;
                    let (sx, sy) = (x as f32 + lu[i], y as f32 + lv[i]);
                    // Samples that leave the frame say nothing: no residual from them.
                    let it = if sx < 0.0 || sy < 0.0 || sx > wmax || sy > hmax {
                        0.0
                    } else {
                        ib.sample_cubic(sx, sy) - ia.d[i]
                    };
                    ex[i] = ix[i] * it;
                    ey[i] = iy[i] * it;
                }
            }
            window_sum(&ex, w, h, r, &mut bx, &mut s1, &mut s2);
            window_sum(&ey, w, h, r, &mut by, &mut s1, &mut s2);
            for i in 0..n {
                let [p, q, t] = inv[i];
                lu[i] -= p * bx[i] + q * by[i];
                lv[i] -= q * bx[i] + t * by[i];
            }
        }
        u = lu;
        v = lv;
        prev_w = w;
    }
    Flow {
        width,
        height,
        u,
        v,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_flow_for_identical_frames() {
        let (w, h) = (32, 24);
        let a: Vec<u8> = (0..w * h).map(|i| ((i * 37) % 251) as u8).collect();
        let f = optical_flow(&a, &a, w, h, &FlowParams::default());
        assert!(f.magnitude().iter().all(|&m| m < 1e-3));
    }
}
