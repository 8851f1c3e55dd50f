//! Kovar's windowed point-cloud frame distance with the closed-form floor alignment.
//!
//! D(i, j) compares frames i-k+1..=i of clip A with frames j..=j+k-1 of clip B (the window
//! joins the two clips): the minimum over a rotation theta about the vertical axis and a
//! floor translation (x0, z0) of sum w |p - T p'|^2. Only window sums enter the closed
//! form, so the distance is computed band by band: cross terms of each frame pair once,
//! then sums slid along diagonals. Nothing of size Na x Nb is ever held.

use std::borrow::Cow;

use rayon::prelude::*;

use super::point_cloud::{FrameSums, PointCloud, WindowSums};
use crate::graph::GraphError;

/// Rows of D computed together.
pub const BAND: usize = 128;

/// Columns of D computed together inside a band: a chunk's cross terms, (BAND + k) x
/// (CHUNK + k) x 3 floats, stay in cache.
const CHUNK: usize = 256;

/// The 2D rigid transform that aligns a window of B to a window of A in the clips' world
/// coordinates: rotate about +Y by `theta` (x' = x cos + z sin, z' = -x sin + z cos), then
/// translate by (x0, z0).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Alignment {
    pub theta: f64,
    pub x0: f64,
    pub z0: f64,
}

/// A clip's cloud with what every distance against it needs: its window sums.
pub struct PreparedCloud {
    pub cloud: PointCloud,
    sums: FrameSums,
}

impl PreparedCloud {
    /// Prepares `cloud` once for distances against many clips.
    pub fn new(cloud: PointCloud) -> PreparedCloud {
        PreparedCloud {
            sums: FrameSums::new(&cloud),
            cloud,
        }
    }
}

/// Everything the distance of two clips needs, prepared once.
pub struct DistanceInputs<'a> {
    a: &'a PointCloud,
    a_sums: Cow<'a, FrameSums>,
    b: &'a PointCloud,
    b_sums: Cow<'a, FrameSums>,
    window: usize,
    total_weight: f64,
}

/// Cross terms of one frame pair: sum w (xa xb + za zb), sum w (xa zb - xb za), sum w ya yb.
#[derive(Clone, Copy, Default)]
struct Cross {
    xx: f64,
    xz: f64,
    yy: f64,
}

impl std::ops::AddAssign for Cross {
    fn add_assign(&mut self, o: Cross) {
        self.xx += o.xx;
        self.xz += o.xz;
        self.yy += o.yy;
    }
}

/// One band of distance rows: `values[r * cols + j]` is D(first_row + r, j); +inf where
/// the window does not fit.
pub struct Band {
    pub first_row: usize,
    pub rows: usize,
    pub cols: usize,
    pub values: Vec<f64>,
}

impl Band {
    /// D(i, j) for a row inside the band.
    pub fn at(&self, i: usize, j: usize) -> f64 {
        self.values[(i - self.first_row) * self.cols + j]
    }

    /// Row i of D (every column), for a row inside the band.
    pub fn row(&self, i: usize) -> &[f64] {
        let at = (i - self.first_row) * self.cols;
        &self.values[at..at + self.cols]
    }
}

/// D over a rectangle of entries: `values[(i - rows.start) * width + (j - cols.start)]`;
/// +inf where the window does not fit.
pub struct Block {
    pub rows: std::ops::Range<usize>,
    pub cols: std::ops::Range<usize>,
    pub values: Vec<f64>,
}

impl Block {
    /// D(i, j), or `None` outside the block.
    pub fn at(&self, i: usize, j: usize) -> Option<f64> {
        (self.rows.contains(&i) && self.cols.contains(&j))
            .then(|| self.values[(i - self.rows.start) * self.cols.len() + (j - self.cols.start)])
    }
}

/// Points of consecutive frames gathered frame-major: `[(x, y, z) of every point]` per frame.
fn gather(cloud: &PointCloud, frames: std::ops::Range<usize>) -> Vec<[f64; 3]> {
    let n = cloud.frames;
    let mut out = Vec::with_capacity(frames.len() * cloud.joints);
    for f in frames {
        out.extend((0..cloud.joints).map(|j| {
            let at = j * n + f;
            [cloud.x[at], cloud.y[at], cloud.z[at]]
        }));
    }
    out
}

/// Weighted points of consecutive A frames, row-major as a band's matrix products read
/// them: per frame `xz` = [w x | w z] and `zx` = [-w z | w x] (2P each), `y` = w y (P).
struct WeightedRows {
    xz: Vec<f64>,
    zx: Vec<f64>,
    y: Vec<f64>,
}

impl WeightedRows {
    fn gather(cloud: &PointCloud, frames: std::ops::Range<usize>) -> WeightedRows {
        let (n, p, m) = (cloud.frames, cloud.joints, frames.len());
        let mut out = WeightedRows {
            xz: vec![0.0; m * 2 * p],
            zx: vec![0.0; m * 2 * p],
            y: vec![0.0; m * p],
        };
        for (j, &w) in cloud.weights.iter().enumerate() {
            for (r, f) in frames.clone().enumerate() {
                let (x, z) = (w * cloud.x[j * n + f], w * cloud.z[j * n + f]);
                out.xz[r * 2 * p + j] = x;
                out.xz[r * 2 * p + p + j] = z;
                out.zx[r * 2 * p + j] = -z;
                out.zx[r * 2 * p + p + j] = x;
                out.y[r * p + j] = w * cloud.y[j * n + f];
            }
        }
        out
    }
}

/// The closed form's terms of each B window start j, one array each: sum w x, sum w z and
/// the spread plus the height term, sum w (x^2 + z^2) - (sx^2 + sz^2) / W + sum w y^2.
struct ColumnTerms {
    sx: Vec<f64>,
    sz: Vec<f64>,
    constant: Vec<f64>,
}

impl ColumnTerms {
    fn new(sums: &FrameSums, k: usize, total_weight: f64, cols: usize) -> ColumnTerms {
        let mut out = ColumnTerms {
            sx: Vec::with_capacity(cols),
            sz: Vec::with_capacity(cols),
            constant: Vec::with_capacity(cols),
        };
        for j in 0..cols {
            let s = sums.window(j, k);
            out.sx.push(s.sx);
            out.sz.push(s.sz);
            out.constant
                .push(s.exz - (s.sx * s.sx + s.sz * s.sz) / total_weight + s.ey);
        }
        out
    }
}

/// One band's scratch for a chunk of columns: B's points of the chunk, the cross terms of
/// every (A frame, B frame) pair in it (XX, XZ, YY planes, `rows x width`), and the window
/// sums of the current and the previous row.
struct ChunkBuffers {
    rows: usize,
    points: usize,
    width: usize,
    b_xz: Vec<f64>,
    b_y: Vec<f64>,
    cross: [Vec<f64>; 3],
    sums: [Vec<f64>; 3],
    prev: [Vec<f64>; 3],
}

impl ChunkBuffers {
    fn new(rows: usize, max_width: usize, points: usize) -> ChunkBuffers {
        let planes = || std::array::from_fn(|_| vec![0.0; rows * max_width]);
        let sums = || std::array::from_fn(|_| vec![0.0; max_width]);
        ChunkBuffers {
            rows,
            points,
            width: 0,
            b_xz: vec![0.0; 2 * points * max_width],
            b_y: vec![0.0; points * max_width],
            cross: planes(),
            sums: sums(),
            prev: sums(),
        }
    }

    /// The cross terms of the band's A rows against B's `frames`: three matrix products,
    /// XX = [wxa | wza] [xb ; zb], XZ = [-wza | wxa] [xb ; zb], YY = wya yb.
    fn cross(&mut self, a: &WeightedRows, b: &PointCloud, frames: std::ops::Range<usize>) {
        let (n, p, wb) = (b.frames, self.points, frames.len());
        self.width = wb;
        for j in 0..p {
            let src = j * n + frames.start..j * n + frames.end;
            self.b_xz[j * wb..(j + 1) * wb].copy_from_slice(&b.x[src.clone()]);
            self.b_xz[(p + j) * wb..(p + j + 1) * wb].copy_from_slice(&b.z[src.clone()]);
            self.b_y[j * wb..(j + 1) * wb].copy_from_slice(&b.y[src]);
        }
        let [xx, xz, yy] = &mut self.cross;
        gemm(self.rows, 2 * p, wb, &a.xz, &self.b_xz, xx);
        gemm(self.rows, 2 * p, wb, &a.zx, &self.b_xz, xz);
        gemm(self.rows, p, wb, &a.y, &self.b_y, yy);
    }

    /// `sums` become the window sums of cross-block row `r` over chunk columns `0..wc`:
    /// directly on the band's first row, else slid from the previous row's.
    fn slide(&mut self, r: usize, k: usize, wc: usize, first: bool) {
        let wb = self.width;
        if !first {
            std::mem::swap(&mut self.prev, &mut self.sums);
        }
        for p in 0..3 {
            let plane = &self.cross[p];
            let s = &mut self.sums[p][..wc];
            if first {
                s.fill(0.0);
                for w in 0..k {
                    let row = &plane[w * wb + w..w * wb + w + wc];
                    s.iter_mut().zip(row).for_each(|(v, x)| *v += x);
                }
            } else {
                let enter = &plane[r * wb + k..r * wb + k - 1 + wc];
                let leave = &plane[(r - k) * wb..(r - k) * wb + wc - 1];
                s[1..]
                    .iter_mut()
                    .zip(&self.prev[p][..wc - 1])
                    .zip(enter.iter().zip(leave))
                    .for_each(|((v, old), (e, l))| *v = old + e - l);
                s[0] = (0..k).map(|w| plane[(r + 1 - k + w) * wb + w]).sum();
            }
        }
    }
}

/// C (m x n) = A (m x kdim) B (kdim x n), all row-major and contiguous.
fn gemm(m: usize, kdim: usize, n: usize, a: &[f64], b: &[f64], c: &mut [f64]) {
    assert!(a.len() >= m * kdim && b.len() >= kdim * n && c.len() >= m * n);
    // SAFETY: the assert keeps A (m x kdim, row stride kdim), B (kdim x n, row stride n) and
    // C (m x n, row stride n) inside their slices; C aliases neither. With beta = 0, C is
    // only written.
    unsafe {
        matrixmultiply::dgemm(
            m,
            kdim,
            n,
            1.0,
            a.as_ptr(),
            kdim as isize,
            1,
            b.as_ptr(),
            n as isize,
            1,
            0.0,
            c.as_mut_ptr(),
            n as isize,
            1,
        );
    }
}

impl<'a> DistanceInputs<'a> {
    /// Prepares clips A and B, which need the same points and weights (clouds of one
    /// skeleton made with the same joint weights).
    pub fn new(a: &'a PointCloud, b: &'a PointCloud, window: usize) -> Result<Self, GraphError> {
        Self::check(a, b, window)?;
        Ok(DistanceInputs {
            a,
            a_sums: Cow::Owned(FrameSums::new(a)),
            b,
            b_sums: Cow::Owned(FrameSums::new(b)),
            window,
            total_weight: window as f64 * a.weights.iter().sum::<f64>(),
        })
    }

    /// [`DistanceInputs::new`] of prepared clouds: nothing is copied.
    pub fn prepared(
        a: &'a PreparedCloud,
        b: &'a PreparedCloud,
        window: usize,
    ) -> Result<Self, GraphError> {
        Self::check(&a.cloud, &b.cloud, window)?;
        Ok(DistanceInputs {
            a: &a.cloud,
            a_sums: Cow::Borrowed(&a.sums),
            b: &b.cloud,
            b_sums: Cow::Borrowed(&b.sums),
            window,
            total_weight: window as f64 * a.cloud.weights.iter().sum::<f64>(),
        })
    }

    fn check(a: &PointCloud, b: &PointCloud, window: usize) -> Result<(), GraphError> {
        if a.joints != b.joints || a.weights != b.weights {
            return Err(GraphError::Invalid(
                "the two clips need the same skeleton and joint weights for a distance".into(),
            ));
        }
        if window == 0 {
            return Err(GraphError::Invalid(
                "window must be at least one frame".into(),
            ));
        }
        Ok(())
    }

    /// Window length k.
    pub fn window(&self) -> usize {
        self.window
    }

    /// Rows (frames of A) and columns (frames of B) of the distance matrix.
    pub fn shape(&self) -> (usize, usize) {
        (self.a.frames, self.b.frames)
    }

    /// True when D(i, j) is defined: both windows fit inside their clips.
    pub fn fits(&self, i: usize, j: usize) -> bool {
        i + 1 >= self.window && i < self.a.frames && j + self.window <= self.b.frames
    }

    /// Closed-form minimum from window sums (no alignment: the hot path).
    fn value(&self, wa: WindowSums, wb: WindowSums, c: Cross) -> f64 {
        let w = self.total_weight;
        let a = c.xx - (wa.sx * wb.sx + wa.sz * wb.sz) / w;
        let b = c.xz - (wa.sx * wb.sz - wb.sx * wa.sz) / w;
        let spread_a = wa.exz - (wa.sx * wa.sx + wa.sz * wa.sz) / w;
        let spread_b = wb.exz - (wb.sx * wb.sx + wb.sz * wb.sz) / w;
        let d = spread_a + spread_b + wa.ey + wb.ey - 2.0 * c.yy - 2.0 * (a * a + b * b).sqrt();
        d.max(0.0)
    }

    /// Closed-form minimum and its alignment from window sums.
    fn solve(&self, wa: WindowSums, wb: WindowSums, c: Cross) -> (f64, Alignment) {
        let w = self.total_weight;
        let a = c.xx - (wa.sx * wb.sx + wa.sz * wb.sz) / w;
        let b = c.xz - (wa.sx * wb.sz - wb.sx * wa.sz) / w;
        let theta = b.atan2(a);
        let spread_a = wa.exz - (wa.sx * wa.sx + wa.sz * wa.sz) / w;
        let spread_b = wb.exz - (wb.sx * wb.sx + wb.sz * wb.sz) / w;
        let d = spread_a + spread_b + wa.ey + wb.ey - 2.0 * c.yy - 2.0 * a.hypot(b);
        let (s, co) = theta.sin_cos();
        // The translation between the centred clouds, then back to the clips' own world
        // coordinates: raw_a = R raw_b + t + centre_a - R centre_b.
        let [ax, az] = self.a.centre;
        let [bx, bz] = self.b.centre;
        let align = Alignment {
            theta,
            x0: (wa.sx - wb.sx * co - wb.sz * s) / w + ax - (bx * co + bz * s),
            z0: (wa.sz + wb.sx * s - wb.sz * co) / w + az - (-bx * s + bz * co),
        };
        (d.max(0.0), align)
    }

    /// D(i, j) and its alignment, computed directly (O(k J)); for single entries.
    pub fn entry(&self, i: usize, j: usize) -> Option<(f64, Alignment)> {
        if !self.fits(i, j) {
            return None;
        }
        let k = self.window;
        let start = i + 1 - k;
        let (a, b) = (self.a, self.b);
        let (na, nb) = (a.frames, b.frames);
        // Point by point, so each point's k frames are read from contiguous memory.
        let mut c = Cross::default();
        for (p, &w) in a.weights.iter().enumerate() {
            let (fa, fb) = (
                p * na + start..p * na + start + k,
                p * nb + j..p * nb + j + k,
            );
            let (xa, ya, za) = (&a.x[fa.clone()], &a.y[fa.clone()], &a.z[fa]);
            let (xb, yb, zb) = (&b.x[fb.clone()], &b.y[fb.clone()], &b.z[fb]);
            let mut t = Cross::default();
            for f in 0..k {
                t.xx += xa[f] * xb[f] + za[f] * zb[f];
                t.xz += xa[f] * zb[f] - xb[f] * za[f];
                t.yy += ya[f] * yb[f];
            }
            c.xx += w * t.xx;
            c.xz += w * t.xz;
            c.yy += w * t.yy;
        }
        Some(self.solve(self.a_sums.window(start, k), self.b_sums.window(j, k), c))
    }

    /// D(i, j) for i in `rows`, j in `cols` (clamped to the matrix), from the cross terms of
    /// only the frame pairs they need: for scattered neighbourhoods, where a band over every
    /// column would waste its work.
    pub fn block(&self, rows: std::ops::Range<usize>, cols: std::ops::Range<usize>) -> Block {
        let (na, nb, k, points) = (self.a.frames, self.b.frames, self.window, self.a.joints);
        let rows = rows.start.min(na)..rows.end.min(na);
        let cols = cols.start.min(nb)..cols.end.min(nb);
        let mut values = vec![f64::INFINITY; rows.len() * cols.len()];
        let lo = rows.start.max(k - 1);
        let hi_col = cols.end.min((nb + 1).saturating_sub(k));
        if lo < rows.end && cols.start < hi_col {
            let fa = lo + 1 - k..rows.end;
            let fb = cols.start..hi_col + k - 1;
            let mut pa = gather(self.a, fa.clone());
            for (i, p) in pa.iter_mut().enumerate() {
                let w = self.a.weights[i % points];
                p.iter_mut().for_each(|v| *v *= w);
            }
            let pb = gather(self.b, fb.clone());
            let width = fb.len();
            let mut cross = vec![Cross::default(); fa.len() * width];
            for (r, a) in pa.chunks_exact(points).enumerate() {
                for (c, b) in pb.chunks_exact(points).enumerate() {
                    let mut t = Cross::default();
                    for (p, q) in a.iter().zip(b) {
                        t.xx += p[0] * q[0] + p[2] * q[2];
                        t.xz += p[0] * q[2] - q[0] * p[2];
                        t.yy += p[1] * q[1];
                    }
                    cross[r * width + c] = t;
                }
            }
            for i in lo..rows.end {
                let start = i + 1 - k;
                let wa = self.a_sums.window(start, k);
                for j in cols.start..hi_col {
                    let mut c = Cross::default();
                    for w in 0..k {
                        c += cross[(start + w - fa.start) * width + (j + w - fb.start)];
                    }
                    let at = (i - rows.start) * cols.len() + (j - cols.start);
                    values[at] = self.value(wa, self.b_sums.window(j, k), c);
                }
            }
        }
        Block { rows, cols, values }
    }

    /// Distance rows `first_row..first_row + rows` (clamped to A's frames), computed in
    /// chunks of [`CHUNK`] columns whose cross terms stay in cache. Window sums of the cross
    /// terms go row by row: S(i, j) = S(i-1, j-1) + C(i, j+k-1) - C(i-k, j-1), so every
    /// inner loop runs over contiguous memory.
    pub fn band(&self, first_row: usize, rows: usize) -> Band {
        let (na, nb) = (self.a.frames, self.b.frames);
        let k = self.window;
        let rows = rows.min(na.saturating_sub(first_row));
        let mut values = vec![f64::INFINITY; rows * nb];
        // Rows whose window fits: i >= k - 1. Columns: j <= nb - k.
        let lo = first_row.max(k - 1);
        let hi = first_row + rows;
        if lo < hi && nb >= k {
            let fa = lo + 1 - k..hi;
            let a = WeightedRows::gather(self.a, fa.clone());
            let cols = nb - k + 1;
            let b_terms = ColumnTerms::new(&self.b_sums, k, self.total_weight, cols);
            let mut chunk = ChunkBuffers::new(fa.len(), CHUNK + k - 1, self.a.joints);
            for c0 in (0..cols).step_by(CHUNK) {
                let c1 = (c0 + CHUNK).min(cols);
                chunk.cross(&a, self.b, c0..c1 + k - 1);
                let wc = c1 - c0;
                for i in lo..hi {
                    let r = i - fa.start; // row of frame i in the cross block
                    chunk.slide(r, k, wc, i == lo);
                    let wa = self.a_sums.window(i + 1 - k, k);
                    let w = self.total_weight;
                    let (ax, az) = (wa.sx / w, wa.sz / w);
                    let ca = wa.exz - (wa.sx * wa.sx + wa.sz * wa.sz) / w + wa.ey;
                    let at = (i - first_row) * nb + c0;
                    let [xx, xz, yy] = &chunk.sums;
                    let out = values[at..at + wc]
                        .iter_mut()
                        .zip(&b_terms.sx[c0..c1])
                        .zip(&b_terms.sz[c0..c1])
                        .zip(&b_terms.constant[c0..c1]);
                    for ((((d, &bx), &bz), &cb), ((&xx, &xz), &yy)) in
                        out.zip(xx.iter().zip(&xz[..wc]).zip(&yy[..wc]))
                    {
                        let p = xx - (ax * bx + az * bz);
                        let q = xz - (ax * bz - bx * az);
                        *d = (ca + cb - 2.0 * yy - 2.0 * (p * p + q * q).sqrt()).max(0.0);
                    }
                }
            }
        }
        Band {
            first_row,
            rows,
            cols: nb,
            values,
        }
    }

    /// Calls `visit` on every band of rows, bands computed in parallel, each with one
    /// halo row above and below (`Band` covers rows first_row-1..=last_row+1 where they exist).
    pub fn for_each_band<F>(&self, visit: F)
    where
        F: Fn(&Band, std::ops::Range<usize>) + Sync,
    {
        let na = self.a.frames;
        let starts: Vec<usize> = (0..na).step_by(BAND).collect();
        starts.par_iter().for_each(|&start| {
            let end = (start + BAND).min(na);
            let first = start.saturating_sub(1);
            let last = (end + 1).min(na);
            let band = self.band(first, last - first);
            visit(&band, start..end);
        });
    }

    /// The full matrix, row-major; only for small inputs.
    pub fn dense(&self) -> Vec<f64> {
        let (na, nb) = self.shape();
        let mut out = vec![f64::INFINITY; na * nb];
        out.par_chunks_mut(BAND * nb)
            .enumerate()
            .for_each(|(b, chunk)| {
                let band = self.band(b * BAND, BAND);
                chunk.copy_from_slice(&band.values);
            });
        out
    }
}
