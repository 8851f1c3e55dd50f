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

/// Rows of D computed together; the cross terms of a band take (BAND + k) x Nb x 3 floats.
pub const BAND: usize = 128;

/// The 2D rigid transform that aligns a window of B to a window of A in the clips' world
/// coordinates: rotate about +Y by `theta` (x' = x cos + z sin, z' = -x sin + z cos), then
/// translate by (x0, z0).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Alignment {
    pub theta: f64,
    pub x0: f64,
    pub z0: f64,
}

/// A clip's cloud with what every distance against it needs: its weighted copy and sums.
pub struct PreparedCloud {
    pub cloud: PointCloud,
    weighted: PointCloud,
    sums: FrameSums,
}

impl PreparedCloud {
    /// Prepares `cloud` once for distances against many clips.
    pub fn new(cloud: PointCloud) -> PreparedCloud {
        PreparedCloud {
            weighted: cloud.weighted(),
            sums: FrameSums::new(&cloud),
            cloud,
        }
    }
}

/// Everything the distance of two clips needs, prepared once.
pub struct DistanceInputs<'a> {
    a: &'a PointCloud,
    a_weighted: Cow<'a, PointCloud>,
    a_sums: Cow<'a, FrameSums>,
    b: &'a PointCloud,
    b_sums: Cow<'a, FrameSums>,
    window: usize,
    total_weight: f64,
}

/// Cross terms of a block of A frames against every B frame, row-major (r * nb + fb).
struct CrossBlock {
    xx: Vec<f64>,
    xz: Vec<f64>,
    yy: Vec<f64>,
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

impl std::ops::SubAssign for Cross {
    fn sub_assign(&mut self, o: Cross) {
        self.xx -= o.xx;
        self.xz -= o.xz;
        self.yy -= o.yy;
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

impl<'a> DistanceInputs<'a> {
    /// Prepares clips A and B, which need the same points and weights (clouds of one
    /// skeleton made with the same joint weights).
    pub fn new(a: &'a PointCloud, b: &'a PointCloud, window: usize) -> Result<Self, GraphError> {
        Self::check(a, b, window)?;
        Ok(DistanceInputs {
            a,
            a_weighted: Cow::Owned(a.weighted()),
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
            a_weighted: Cow::Borrowed(&a.weighted),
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

    fn cross(&self, fa: usize, fb: usize) -> Cross {
        let (na, nb) = (self.a.frames, self.b.frames);
        let aw = &self.a_weighted;
        let mut c = Cross::default();
        for j in 0..self.a.joints {
            let (xa, ya, za) = (aw.x[j * na + fa], aw.y[j * na + fa], aw.z[j * na + fa]);
            let (xb, yb, zb) = (
                self.b.x[j * nb + fb],
                self.b.y[j * nb + fb],
                self.b.z[j * nb + fb],
            );
            c.xx += xa * xb + za * zb;
            c.xz += xa * zb - xb * za;
            c.yy += ya * yb;
        }
        c
    }

    /// Cross terms of frames `fa_start..fa_start + rows` of A against every frame of B,
    /// as five matrix products over the points (XX = wxa xb + wza zb, XZ = wxa zb - wza xb,
    /// YY = wya yb).
    fn cross_rows(&self, fa_start: usize, rows: usize) -> CrossBlock {
        let (na, nb, points) = (self.a.frames, self.b.frames, self.a.joints);
        let aw = &self.a_weighted;
        let mut out = CrossBlock {
            xx: vec![0.0; rows * nb],
            xz: vec![0.0; rows * nb],
            yy: vec![0.0; rows * nb],
        };
        let products: [(&[f64], &[f64], f64, usize); 5] = [
            (&aw.x, &self.b.x, 1.0, 0),
            (&aw.z, &self.b.z, 1.0, 0),
            (&aw.x, &self.b.z, 1.0, 1),
            (&aw.z, &self.b.x, -1.0, 1),
            (&aw.y, &self.b.y, 1.0, 2),
        ];
        for (a, b, alpha, target) in products {
            let c = match target {
                0 => &mut out.xx,
                1 => &mut out.xz,
                _ => &mut out.yy,
            };
            assert!(a.len() >= points * na && b.len() >= points * nb && c.len() >= rows * nb);
            assert!(fa_start + rows <= na);
            // SAFETY: A is rows x points at a[fa_start + r + j * na] (r < rows, j < points),
            // B is points x nb at b[j * nb + f], C is rows x nb at c[r * nb + f]; the asserts
            // above keep every index inside its slice, and C does not alias A or B.
            unsafe {
                matrixmultiply::dgemm(
                    rows,
                    points,
                    nb,
                    alpha,
                    a.as_ptr().add(fa_start),
                    1,
                    na as isize,
                    b.as_ptr(),
                    nb as isize,
                    1,
                    1.0,
                    c.as_mut_ptr(),
                    nb as isize,
                    1,
                );
            }
        }
        out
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
        let mut c = Cross::default();
        for w in 0..k {
            c += self.cross(start + w, j + w);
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
            let (pa, pb) = (
                gather(&self.a_weighted, fa.clone()),
                gather(self.b, fb.clone()),
            );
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

    /// Distance rows `first_row..first_row + rows` (clamped to A's frames). Window sums of
    /// the cross terms go row by row: S(i, j) = S(i-1, j-1) + C(i, j+k-1) - C(i-k, j-1),
    /// so every inner loop runs over contiguous memory.
    pub fn band(&self, first_row: usize, rows: usize) -> Band {
        let (na, nb) = (self.a.frames, self.b.frames);
        let k = self.window;
        let rows = rows.min(na.saturating_sub(first_row));
        let mut values = vec![f64::INFINITY; rows * nb];
        // Rows whose window fits: i >= k - 1. Columns: j <= nb - k.
        let lo = first_row.max(k - 1);
        let hi = first_row + rows;
        if lo < hi && nb >= k {
            let fa_start = lo + 1 - k;
            let c = self.cross_rows(fa_start, hi - fa_start);
            let cols = nb - k + 1;
            let bw: Vec<WindowSums> = (0..cols).map(|j| self.b_sums.window(j, k)).collect();
            let mut prev = [vec![0.0; cols], vec![0.0; cols], vec![0.0; cols]];
            let mut cur = [vec![0.0; cols], vec![0.0; cols], vec![0.0; cols]];
            let planes = [&c.xx, &c.xz, &c.yy];
            for i in lo..hi {
                let r = i - fa_start; // row of frame i in the cross block
                for (p, plane) in planes.iter().enumerate() {
                    let s = &mut cur[p];
                    if i == lo {
                        s.iter_mut().for_each(|v| *v = 0.0);
                        for w in 0..k {
                            let row = &plane[w * nb + w..w * nb + w + cols];
                            s.iter_mut().zip(row).for_each(|(v, x)| *v += x);
                        }
                    } else {
                        let enter = &plane[r * nb + k..r * nb + k - 1 + cols];
                        let leave = &plane[(r - k) * nb..(r - k) * nb + cols - 1];
                        s[1..]
                            .iter_mut()
                            .zip(&prev[p][..cols - 1])
                            .zip(enter.iter().zip(leave))
                            .for_each(|((v, old), (e, l))| *v = old + e - l);
                        s[0] = (0..k).map(|w| plane[(r + 1 - k + w) * nb + w]).sum();
                    }
                }
                let wa = self.a_sums.window(i + 1 - k, k);
                let out = &mut values[(i - first_row) * nb..(i - first_row) * nb + cols];
                for (j, d) in out.iter_mut().enumerate() {
                    let cross = Cross {
                        xx: cur[0][j],
                        xz: cur[1][j],
                        yy: cur[2][j],
                    };
                    *d = self.value(wa, bw[j], cross);
                }
                std::mem::swap(&mut prev, &mut cur);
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
