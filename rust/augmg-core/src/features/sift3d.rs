//! 3D SIFT descriptors (Scovanner, Ali and Shah 2007; thesis §4.1.1-4.1.2; docs/DESIGN.md §4).
//!
//! Around a point (x, y, t) of a gray video volume, each voxel of a sphere of `radius` gives a
//! spatio-temporal gradient (Lx, Ly, Lt) by central differences, its magnitude
//! m = sqrt(Lx^2 + Ly^2 + Lt^2), azimuth theta = atan2(Ly, Lx) and elevation
//! phi = atan2(Lt, sqrt(Lx^2 + Ly^2)), weighted by exp(-|d|^2 / (2 sigma^2)) (all plus signs)
//! and by 1/omega, the solid angle of its orientation bin, omega = dtheta (sin phi2 - sin phi1).
//! The peak of that orientation histogram (refined to the mean gradient of its bin) is the
//! dominant orientation; offsets and gradients are rotated by the transpose of thesis eq. 7 so
//! it points to theta = phi = 0, then accumulated, with quintilinear interpolation (3 positions,
//! 2 angles), into `grid`^3 sub-histograms of `theta_bins x phi_bins`, concatenated and
//! L2-normalised.

use super::{FeatureError, SalientPoint};
use rayon::prelude::*;
use std::f32::consts::{FRAC_PI_2, PI};

/// A voxel type of a video volume.
pub trait Sample: Copy + Send + Sync {
    /// The value as a float.
    fn to_f32(self) -> f32;
}

impl Sample for u8 {
    #[inline]
    fn to_f32(self) -> f32 {
        self as f32
    }
}

impl Sample for f32 {
    #[inline]
    fn to_f32(self) -> f32 {
        self
    }
}

/// A borrowed video volume, `frames x height x width`, read with edge clamping.
#[derive(Debug, Clone, Copy)]
pub struct Volume<'a, T: Sample> {
    data: &'a [T],
    width: usize,
    height: usize,
    frames: usize,
}

impl<'a, T: Sample> Volume<'a, T> {
    /// Wraps `data`, whose length must be `width * height * frames` (all > 0).
    pub fn new(
        data: &'a [T],
        width: usize,
        height: usize,
        frames: usize,
    ) -> Result<Self, FeatureError> {
        if width == 0 || height == 0 || frames == 0 || data.len() != width * height * frames {
            return Err(FeatureError::Invalid(format!(
                "volume of {} voxels is not {width}x{height}x{frames}",
                data.len()
            )));
        }
        Ok(Self {
            data,
            width,
            height,
            frames,
        })
    }

    /// Width in voxels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in voxels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Number of frames.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// The voxel at (x, y, t), coordinates clamped into the volume.
    #[inline]
    pub fn at(&self, x: isize, y: isize, t: isize) -> f32 {
        let x = x.clamp(0, self.width as isize - 1) as usize;
        let y = y.clamp(0, self.height as isize - 1) as usize;
        let t = t.clamp(0, self.frames as isize - 1) as usize;
        self.data[(t * self.height + y) * self.width + x].to_f32()
    }

    /// Central-difference gradient (Lx, Ly, Lt) = (L(x+1) - L(x-1), ...) at (x, y, t).
    #[inline]
    pub fn gradient(&self, x: isize, y: isize, t: isize) -> [f32; 3] {
        [
            self.at(x + 1, y, t) - self.at(x - 1, y, t),
            self.at(x, y + 1, t) - self.at(x, y - 1, t),
            self.at(x, y, t + 1) - self.at(x, y, t - 1),
        ]
    }
}

/// 3D SIFT settings.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Sift3dParams {
    /// Radius in voxels of the spherical neighbourhood (isotropic in x, y and t).
    pub radius: usize,
    /// Width of the Gaussian weight; `None` = `radius` (half the window, as Lowe's SIFT).
    pub sigma: Option<f32>,
    /// Azimuth bins over 360 degrees (Scovanner: 8).
    pub theta_bins: usize,
    /// Elevation bins over 180 degrees (Scovanner: 4).
    pub phi_bins: usize,
    /// Sub-histograms per axis: 2 gives 2x2x2 (thesis Fig. 3), 4 gives 4x4x4.
    pub grid: usize,
    /// Rotate to the dominant orientation first (rotation invariance).
    pub reorient: bool,
    /// Clamp normalised entries at this value and normalise again (Lowe uses 0.2); `None` = no.
    pub clip: Option<f32>,
}

impl Default for Sift3dParams {
    fn default() -> Self {
        Self {
            radius: 8,
            sigma: None,
            theta_bins: 8,
            phi_bins: 4,
            grid: 2,
            reorient: true,
            clip: None,
        }
    }
}

impl Sift3dParams {
    /// Descriptor length: grid^3 x theta_bins x phi_bins (256 by default).
    pub fn dim(&self) -> usize {
        self.grid.pow(3) * self.theta_bins * self.phi_bins
    }
}

/// A 3D SIFT extractor with its neighbourhood precomputed.
#[derive(Debug, Clone)]
pub struct Sift3d {
    params: Sift3dParams,
    /// Offsets (dx, dy, dt) inside the sphere and their Gaussian weights.
    offsets: Vec<([i16; 3], f32)>,
    /// 1 / omega per elevation bin.
    inv_omega: Vec<f32>,
}

impl Sift3d {
    /// An extractor for `params` (radius and bins must be positive).
    pub fn new(params: Sift3dParams) -> Result<Self, FeatureError> {
        if params.radius == 0 || params.theta_bins == 0 || params.phi_bins == 0 || params.grid == 0
        {
            return Err(FeatureError::Invalid(format!(
                "3D SIFT parameters {params:?}"
            )));
        }
        let r = params.radius as i32;
        let sigma = params.sigma.unwrap_or(params.radius as f32);
        if sigma.is_nan() || sigma <= 0.0 {
            return Err(FeatureError::Invalid(format!("3D SIFT sigma {sigma}")));
        }
        let mut offsets = Vec::new();
        for dt in -r..=r {
            for dy in -r..=r {
                for dx in -r..=r {
                    let d2 = (dx * dx + dy * dy + dt * dt) as f32;
                    if d2 <= (r * r) as f32 {
                        let w = (-d2 / (2.0 * sigma * sigma)).exp();
                        offsets.push(([dx as i16, dy as i16, dt as i16], w));
                    }
                }
            }
        }
        let dtheta = 2.0 * PI / params.theta_bins as f32;
        let dphi = PI / params.phi_bins as f32;
        let inv_omega = (0..params.phi_bins)
            .map(|k| {
                let p1 = -FRAC_PI_2 + k as f32 * dphi;
                let p2 = p1 + dphi;
                1.0 / (dtheta * (p2.sin() - p1.sin()))
            })
            .collect();
        Ok(Self {
            params,
            offsets,
            inv_omega,
        })
    }

    /// The settings.
    pub fn params(&self) -> &Sift3dParams {
        &self.params
    }

    /// Descriptor length.
    pub fn dim(&self) -> usize {
        self.params.dim()
    }

    /// Hard azimuth bin (centres at -pi + k dtheta) and elevation bin of a gradient.
    #[inline]
    fn hard_bin(&self, g: [f32; 3]) -> (usize, usize) {
        let nt = self.params.theta_bins;
        let np = self.params.phi_bins;
        let theta = g[1].atan2(g[0]);
        let phi = g[2].atan2(g[0].hypot(g[1]));
        let bt = ((theta + PI) / (2.0 * PI / nt as f32)).round() as isize;
        let it = bt.rem_euclid(nt as isize) as usize;
        let ip = (((phi + FRAC_PI_2) / (PI / np as f32)) as usize).min(np - 1);
        (it, ip)
    }

    /// The gradient at each sampled offset around (x, y, t), with the offset, its Gaussian
    /// weight and the gradient's magnitude; offsets where the gradient vanishes are skipped.
    fn gradients<'a, T: Sample>(
        &'a self,
        vol: &'a Volume<T>,
        x: usize,
        y: usize,
        t: usize,
    ) -> impl Iterator<Item = ([i16; 3], f32, [f32; 3], f32)> + 'a {
        self.offsets.iter().filter_map(move |&(d, w)| {
            let g = vol.gradient(
                x as isize + d[0] as isize,
                y as isize + d[1] as isize,
                t as isize + d[2] as isize,
            );
            let m = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
            (m != 0.0).then_some((d, w, g, m))
        })
    }

    /// The dominant gradient direction around a point (a unit vector), or `None` when flat.
    pub fn dominant_orientation<T: Sample>(
        &self,
        vol: &Volume<T>,
        x: usize,
        y: usize,
        t: usize,
    ) -> Option<[f32; 3]> {
        let (nt, np) = (self.params.theta_bins, self.params.phi_bins);
        let mut hist = vec![0f32; nt * np];
        let mut grads = Vec::with_capacity(self.offsets.len());
        for (_, w, g, m) in self.gradients(vol, x, y, t) {
            let (it, ip) = self.hard_bin(g);
            hist[ip * nt + it] += m * w * self.inv_omega[ip];
            grads.push((g, w, ip * nt + it));
        }
        let mut peak = 0;
        for b in 1..hist.len() {
            if hist[b] > hist[peak] {
                peak = b;
            }
        }
        if hist[peak] <= 0.0 {
            return None;
        }
        let mut s = [0f64; 3];
        for (g, w, b) in grads {
            if b == peak {
                for k in 0..3 {
                    s[k] += (g[k] * w) as f64;
                }
            }
        }
        let n = (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt();
        (n > 0.0).then(|| [(s[0] / n) as f32, (s[1] / n) as f32, (s[2] / n) as f32])
    }

    /// Writes the descriptor of point (x, y, t) into `out` (length [`Sift3d::dim`]).
    pub fn describe_into<T: Sample>(
        &self,
        vol: &Volume<T>,
        x: usize,
        y: usize,
        t: usize,
        out: &mut [f32],
    ) {
        let p = &self.params;
        assert_eq!(out.len(), p.dim(), "descriptor buffer length");
        out.fill(0.0);
        let (nt, np, ng) = (p.theta_bins, p.phi_bins, p.grid);
        let r = p.radius as f32;
        // Rows of M^T (columns of thesis eq. 7): they take the dominant direction to (1, 0, 0).
        let rot = if p.reorient {
            self.dominant_orientation(vol, x, y, t).map(|u| {
                let theta = u[1].atan2(u[0]);
                let phi = u[2].atan2(u[0].hypot(u[1]));
                let (st, ct) = theta.sin_cos();
                let (sp, cp) = phi.sin_cos();
                [
                    [ct * cp, st * cp, sp],
                    [-st, ct, 0.0],
                    [-ct * sp, -st * sp, cp],
                ]
            })
        } else {
            None
        };
        let apply = |m: &[[f32; 3]; 3], v: [f32; 3]| -> [f32; 3] {
            [
                m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
                m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
                m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2],
            ]
        };
        let dtheta = 2.0 * PI / nt as f32;
        let dphi = PI / np as f32;
        let cell_scale = ng as f32 / (2.0 * r);
        let orient_len = nt * np;
        for (d, w, g, m) in self.gradients(vol, x, y, t) {
            let df = [d[0] as f32, d[1] as f32, d[2] as f32];
            let (pos, g) = match &rot {
                Some(mt) => (apply(mt, df), apply(mt, g)),
                None => (df, g),
            };
            let theta = g[1].atan2(g[0]);
            let phi = g[2].atan2(g[0].hypot(g[1]));
            // Azimuth: circular, bin centres at -pi + k dtheta.
            let bt = (theta + PI) / dtheta;
            let t0 = bt.floor();
            let ft = bt - t0;
            let t0 = (t0 as isize).rem_euclid(nt as isize) as usize;
            let t1 = (t0 + 1) % nt;
            // Elevation: bin centres at -pi/2 + (k + 1/2) dphi, clamped at the poles.
            let bp = ((phi + FRAC_PI_2) / dphi - 0.5).clamp(0.0, (np - 1) as f32);
            let p0 = (bp.floor() as usize).min(np - 1);
            let fp = bp - p0 as f32;
            let p1 = (p0 + 1).min(np - 1);
            let orient = [
                (p0 * nt + t0, (1.0 - fp) * (1.0 - ft) * self.inv_omega[p0]),
                (p0 * nt + t1, (1.0 - fp) * ft * self.inv_omega[p0]),
                (p1 * nt + t0, fp * (1.0 - ft) * self.inv_omega[p1]),
                (p1 * nt + t1, fp * ft * self.inv_omega[p1]),
            ];
            // Position: cell centres at (k + 1/2) of the 2r cube, trilinear between cells.
            let mut cells = [(0usize, 0f32); 8];
            let mut nc = 0;
            let c: [f32; 3] = [
                (pos[0] + r) * cell_scale - 0.5,
                (pos[1] + r) * cell_scale - 0.5,
                (pos[2] + r) * cell_scale - 0.5,
            ];
            let base: [isize; 3] = [
                c[0].floor() as isize,
                c[1].floor() as isize,
                c[2].floor() as isize,
            ];
            let frac = [
                c[0] - base[0] as f32,
                c[1] - base[1] as f32,
                c[2] - base[2] as f32,
            ];
            for corner in 0..8 {
                let mut idx = [0isize; 3];
                let mut wt = 1.0;
                for a in 0..3 {
                    let up = (corner >> a) & 1 == 1;
                    idx[a] = base[a] + up as isize;
                    wt *= if up { frac[a] } else { 1.0 - frac[a] };
                }
                if wt == 0.0 || idx.iter().any(|&i| i < 0 || i >= ng as isize) {
                    continue;
                }
                let cell = ((idx[2] as usize * ng) + idx[1] as usize) * ng + idx[0] as usize;
                cells[nc] = (cell, wt);
                nc += 1;
            }
            let value = m * w;
            for &(cell, cw) in &cells[..nc] {
                let h = &mut out[cell * orient_len..(cell + 1) * orient_len];
                for &(b, ow) in &orient {
                    h[b] += value * cw * ow;
                }
            }
        }
        normalise(out);
        if let Some(c) = p.clip {
            out.iter_mut().for_each(|v| *v = v.min(c));
            normalise(out);
        }
    }

    /// The descriptor of point (x, y, t).
    pub fn describe<T: Sample>(&self, vol: &Volume<T>, x: usize, y: usize, t: usize) -> Vec<f32> {
        let mut out = vec![0f32; self.dim()];
        self.describe_into(vol, x, y, t, &mut out);
        out
    }

    /// Descriptors of many points, `points.len() x dim`, computed in parallel.
    pub fn describe_points<T: Sample>(&self, vol: &Volume<T>, points: &[SalientPoint]) -> Vec<f32> {
        let dim = self.dim();
        let mut out = vec![0f32; points.len() * dim];
        out.par_chunks_mut(dim.max(1))
            .zip(points.par_iter())
            .for_each(|(o, p)| {
                self.describe_into(vol, p.x as usize, p.y as usize, p.t as usize, o);
            });
        out
    }
}

/// Scales `v` to unit L2 length (leaves a zero vector alone).
fn normalise(v: &mut [f32]) {
    let n = v
        .iter()
        .map(|x| (*x as f64) * (*x as f64))
        .sum::<f64>()
        .sqrt();
    if n > 0.0 {
        let inv = (1.0 / n) as f32;
        v.iter_mut().for_each(|x| *x *= inv);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solid_angles_cover_the_sphere() {
        let s = Sift3d::new(Sift3dParams::default()).unwrap();
        let total: f32 = s.inv_omega.iter().map(|w| 8.0 / w).sum();
        assert!((total - 4.0 * PI).abs() < 1e-4, "{total}");
    }

    #[test]
    fn flat_volume_gives_zero_descriptor() {
        let data = vec![7u8; 16 * 16 * 16];
        let vol = Volume::new(&data, 16, 16, 16).unwrap();
        let s = Sift3d::new(Sift3dParams::default()).unwrap();
        assert!(s.describe(&vol, 8, 8, 8).iter().all(|&v| v == 0.0));
    }
}
