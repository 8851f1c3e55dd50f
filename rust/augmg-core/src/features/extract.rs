//! The per-video feature pass (thesis §4.1, §6.1.1): for every frame, silhouette by frame
//! differencing, optical flow, the salient points on the silhouette and their 3D SIFT
//! descriptors. Frames are processed in parallel; the output is in frame order.

use super::flow::{optical_flow, FlowParams};
use super::salient::{salient_points, SalientParams, SalientPoint};
use super::sift3d::{Sift3d, Sift3dParams, Volume};
use super::silhouette::{silhouette, Difference, SilhouetteParams};
use super::{FeatureError, GrayVideo};
use rayon::prelude::*;

/// Settings of every stage of the feature pass.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct ExtractParams {
    /// Silhouette stage.
    pub silhouette: SilhouetteParams,
    /// Optical-flow stage.
    pub flow: FlowParams,
    /// Salient-point stage.
    pub salient: SalientParams,
    /// Descriptor stage.
    pub sift: Sift3dParams,
}

/// Salient points of a video and their descriptors.
#[derive(Debug, Clone, PartialEq)]
pub struct PointFeatures {
    /// The points, in frame order.
    pub points: Vec<SalientPoint>,
    /// Descriptors, `points.len() x dim` row-major.
    pub descriptors: Vec<f32>,
    /// Descriptor length.
    pub dim: usize,
}

impl PointFeatures {
    /// Frame index of each point.
    pub fn frames(&self) -> Vec<u32> {
        self.points.iter().map(|p| p.t).collect()
    }
}

/// Salient points of frame `t` (empty when it has no silhouette pair).
pub fn frame_points(video: &GrayVideo, t: usize, params: &ExtractParams) -> Vec<SalientPoint> {
    let (w, h) = (video.width(), video.height());
    let n = video.len();
    let (a, b) = match params.silhouette.difference {
        Difference::Previous if t >= 1 => (video.frame(t - 1), video.frame(t)),
        Difference::Central if t >= 1 && t + 1 < n => (video.frame(t - 1), video.frame(t + 1)),
        _ => return Vec::new(),
    };
    let mask = silhouette(a, b, w, h, &params.silhouette);
    if mask.iter().all(|&m| m == 0) {
        return Vec::new();
    }
    // Flow at frame t's pixels (towards the previous frame): how far each pixel moved. As the
    // thesis does, only where it matters: in the silhouette's bounding box plus a margin.
    let (x0, y0, x1, y1) = bounding_box(&mask, w, h, ROI_MARGIN);
    let (cw, ch) = (x1 - x0, y1 - y0);
    let crop = |f: &[u8]| -> Vec<u8> {
        let mut out = Vec::with_capacity(cw * ch);
        for y in y0..y1 {
            out.extend_from_slice(&f[y * w + x0..y * w + x1]);
        }
        out
    };
    let flow = optical_flow(
        &crop(video.frame(t)),
        &crop(video.frame(t - 1)),
        cw,
        ch,
        &params.flow,
    );
    let mut magnitude = vec![0f32; w * h];
    for (y, row) in flow.magnitude().chunks_exact(cw).enumerate() {
        magnitude[(y0 + y) * w + x0..(y0 + y) * w + x1].copy_from_slice(row);
    }
    salient_points(&magnitude, &mask, w, t, &params.salient)
}

/// Margin in pixels around the silhouette where flow is computed.
const ROI_MARGIN: usize = 16;

/// Bounding box `(x0, y0, x1, y1)` (exclusive ends) of the set pixels, grown by `margin`.
fn bounding_box(mask: &[u8], w: usize, h: usize, margin: usize) -> (usize, usize, usize, usize) {
    let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
    for (y, row) in mask.chunks_exact(w).enumerate() {
        if let Some(first) = row.iter().position(|&m| m != 0) {
            let last = row.iter().rposition(|&m| m != 0).unwrap();
            x0 = x0.min(first);
            x1 = x1.max(last + 1);
            y0 = y0.min(y);
            y1 = y + 1;
        }
    }
    (
        x0.saturating_sub(margin),
        y0.saturating_sub(margin),
        (x1 + margin).min(w),
        (y1 + margin).min(h),
    )
}

/// Runs the feature pass over a whole video.
pub fn extract(video: &GrayVideo, params: &ExtractParams) -> Result<PointFeatures, FeatureError> {
    let sift = Sift3d::new(params.sift.clone())?;
    let dim = sift.dim();
    if video.is_empty() {
        return Ok(PointFeatures {
            points: Vec::new(),
            descriptors: Vec::new(),
            dim,
        });
    }
    let vol = Volume::new(video.data(), video.width(), video.height(), video.len())?;
    let per_frame: Vec<(Vec<SalientPoint>, Vec<f32>)> = (0..video.len())
        .into_par_iter()
        .map(|t| {
            let pts = frame_points(video, t, params);
            let mut desc = vec![0f32; pts.len() * dim];
            for (p, out) in pts.iter().zip(desc.chunks_mut(dim)) {
                sift.describe_into(&vol, p.x as usize, p.y as usize, p.t as usize, out);
            }
            (pts, desc)
        })
        .collect();
    let total: usize = per_frame.iter().map(|f| f.0.len()).sum();
    let mut points = Vec::with_capacity(total);
    let mut descriptors = Vec::with_capacity(total * dim);
    for (p, d) in per_frame {
        points.extend(p);
        descriptors.extend(d);
    }
    Ok(PointFeatures {
        points,
        descriptors,
        dim,
    })
}
