//! 2D pose of one person in an RGB frame: crop around a box (or the whole frame), run the
//! landmark network, refine the crop from the network's own alignment points as MediaPipe's
//! tracking does, and map the landmarks back to image pixels.

use super::crop::{sample_crop, BBox, CropRect, RgbImage};
use super::error::PoseError;
use super::keypoints::{KeypointFormat, Keypoints, MEDIAPIPE33};
use super::landmarks::{sigmoid, LandmarkModel, LandmarkOutput, BODY_LANDMARKS, INPUT_SIZE};

/// Settings of [`estimate_pose`].
#[derive(Debug, Clone, PartialEq)]
pub struct PoseOptions {
    /// The first crop is the box's longer side times this (context around the person).
    pub box_scale: f64,
    /// Refinement passes: each re-crops from the previous pass's alignment points.
    pub refine_passes: usize,
    /// MediaPipe's scale from the alignment circle to the crop side (1.25).
    pub alignment_scale: f64,
}

impl Default for PoseOptions {
    fn default() -> Self {
        PoseOptions {
            box_scale: 1.25,
            refine_passes: 2,
            alignment_scale: 1.25,
        }
    }
}

/// The landmarks of one pass and the crop they came from.
#[derive(Debug, Clone)]
pub struct PosePass {
    /// The crop the network saw.
    pub rect: CropRect,
    /// What it answered.
    pub output: LandmarkOutput,
}

impl PosePass {
    /// Landmark `i` in image pixels.
    pub fn image_point(&self, i: usize) -> (f64, f64) {
        let l = self.output.landmark(i);
        self.rect.to_image(l.x as f64, l.y as f64, INPUT_SIZE)
    }

    /// The 33 body landmarks as image keypoints (MediaPipe names and order).
    pub fn keypoints(&self, image_size: (u32, u32)) -> Keypoints {
        let mut xy = Vec::with_capacity(BODY_LANDMARKS);
        let mut scores = Vec::with_capacity(BODY_LANDMARKS);
        let mut z = Vec::with_capacity(BODY_LANDMARKS);
        let mut presence = Vec::with_capacity(BODY_LANDMARKS);
        let zscale = self.rect.side / INPUT_SIZE as f64;
        for i in 0..BODY_LANDMARKS {
            let l = self.output.landmark(i);
            let (x, y) = self.image_point(i);
            xy.push([x, y]);
            scores.push(sigmoid(l.visibility as f64));
            presence.push(sigmoid(l.presence as f64));
            z.push(l.z as f64 * zscale);
        }
        let names = MEDIAPIPE33.iter().map(|s| s.to_string()).collect();
        let mut kp = Keypoints::new(names, xy, scores, KeypointFormat::MediaPipe33);
        kp.image_size = Some(image_size);
        kp.z = Some(z);
        kp.presence = Some(presence);
        kp.person_score = Some(self.output.person as f64);
        kp
    }
}

/// The result of [`estimate_pose`]: keypoints and every pass, best last-chosen.
#[derive(Debug, Clone)]
pub struct PoseEstimate {
    /// The 33 landmarks in image pixels, from the pass with the highest person score.
    pub keypoints: Keypoints,
    /// All passes in order (the first from the box, then the refinements).
    pub passes: Vec<PosePass>,
    /// Index of the chosen pass.
    pub chosen: usize,
}

/// Refuses an image whose bytes are not `width x height x 3`.
fn check_image(image: &RgbImage<'_>) -> Result<(), PoseError> {
    if image.width == 0 || image.height == 0 || image.data.len() != image.width * image.height * 3 {
        return Err(PoseError::Invalid(format!(
            "image of {} bytes is not {}x{}x3",
            image.data.len(),
            image.height,
            image.width
        )));
    }
    Ok(())
}

/// Runs the landmark network on `image` around `bbox` (whole frame when `None`).
pub fn estimate_pose(
    model: &LandmarkModel,
    image: &RgbImage<'_>,
    bbox: Option<BBox>,
    opts: &PoseOptions,
) -> Result<PoseEstimate, PoseError> {
    check_image(image)?;
    let b = bbox.unwrap_or(BBox {
        x0: 0.0,
        y0: 0.0,
        x1: image.width as f64,
        y1: image.height as f64,
    });
    if !(b.x1 > b.x0 && b.y1 > b.y0 && [b.x0, b.x1, b.y0, b.y1].iter().all(|v| v.is_finite())) {
        return Err(PoseError::Invalid(format!("empty or non-finite box {b:?}")));
    }
    let scale = if bbox.is_some() { opts.box_scale } else { 1.0 };
    estimate_pose_from(model, image, CropRect::around(&b, scale), opts)
}

/// Runs the landmark network on `image` starting from the crop `rect` (for a video: the
/// previous frame's [`PoseEstimate::next_crop`]), then refines as [`estimate_pose`] does.
pub fn estimate_pose_from(
    model: &LandmarkModel,
    image: &RgbImage<'_>,
    rect: CropRect,
    opts: &PoseOptions,
) -> Result<PoseEstimate, PoseError> {
    check_image(image)?;
    if !(rect.side > 0.0
        && [rect.cx, rect.cy, rect.side, rect.angle]
            .iter()
            .all(|v| v.is_finite()))
    {
        return Err(PoseError::Invalid(format!(
            "empty or non-finite crop {rect:?}"
        )));
    }
    let mut rect = rect;
    let mut passes = Vec::new();
    for pass in 0..=opts.refine_passes {
        let input = sample_crop(image, &rect, INPUT_SIZE);
        let output = model.run(&input)?;
        let p = PosePass { rect, output };
        let next =
            CropRect::from_alignment(p.image_point(33), p.image_point(34), opts.alignment_scale);
        passes.push(p);
        // A refinement is kept only when its crop is plausible for this image.
        if pass == opts.refine_passes || !next.plausible(image.width, image.height) {
            break;
        }
        rect = next;
    }
    let chosen = passes
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.output.person.total_cmp(&b.1.output.person))
        .map(|(i, _)| i)
        .expect("at least one pass");
    let keypoints = passes[chosen].keypoints((image.width as u32, image.height as u32));
    Ok(PoseEstimate {
        keypoints,
        passes,
        chosen,
    })
}

impl PoseEstimate {
    /// The network's person probability in the chosen pass's crop.
    pub fn person_score(&self) -> f64 {
        self.passes[self.chosen].output.person as f64
    }

    /// The crop the chosen pass's alignment points give: where the person is, for the next
    /// frame of a video.
    pub fn next_crop(&self, opts: &PoseOptions) -> CropRect {
        let p = &self.passes[self.chosen];
        CropRect::from_alignment(p.image_point(33), p.image_point(34), opts.alignment_scale)
    }
}
