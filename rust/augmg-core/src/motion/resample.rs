//! Changing a motion's frame rate: translations lerped, rotations slerped.

use glam::{DQuat, DVec3};

use super::clip::Motion;
use super::error::MotionError;

/// Highest frame rate a motion is resampled to.
pub const MAX_FPS: f64 = 1000.0;
/// Most joint samples (frames x joints) a resampled motion holds (~2 GB of poses).
pub const MAX_SAMPLES: usize = 40_000_000;

impl Motion {
    /// The motion sampled at `fps` over the same duration (frames at t = i / fps while
    /// t does not pass the last source frame).
    pub fn resample(&self, fps: f64) -> Result<Motion, MotionError> {
        if !(fps.is_finite() && fps > 0.0 && fps <= MAX_FPS) {
            return Err(MotionError::Invalid(format!(
                "fps must be more than 0 and at most {MAX_FPS}, got {fps}"
            )));
        }
        if fps == self.fps() {
            return Ok(self.clone());
        }
        let last = (self.frame_count() - 1) as f64;
        let ratio = self.fps() / fps;
        // Tolerate rounding so that e.g. 120 -> 30 fps keeps the final frame.
        let wanted = (last / ratio + 1e-9).floor() + 1.0;
        let n = self.joint_count();
        if wanted * n as f64 > MAX_SAMPLES as f64 {
            return Err(MotionError::Invalid(format!(
                "'{}' at {fps} fps would be {wanted} frames of {n} joints; a motion holds at \
                 most {MAX_SAMPLES} joint samples",
                self.name
            )));
        }
        let count = wanted as usize;
        let mut translations = Vec::with_capacity(count * n);
        let mut rotations = Vec::with_capacity(count * n);
        for i in 0..count {
            let s = (i as f64 * ratio).min(last);
            let a = s.floor() as usize;
            let b = (a + 1).min(self.frame_count() - 1);
            let w = s - a as f64;
            let (ta, tb) = (self.frame_translations(a), self.frame_translations(b));
            let (ra, rb) = (self.frame_rotations(a), self.frame_rotations(b));
            for j in 0..n {
                translations.push(lerp(ta[j], tb[j], w));
                rotations.push(slerp_shortest(ra[j], rb[j], w));
            }
        }
        let mut out = Motion::new(
            self.name.clone(),
            self.skeleton().clone(),
            fps,
            translations,
            rotations,
        )?;
        out.warnings = self.warnings.clone();
        Ok(out)
    }
}

fn lerp(a: DVec3, b: DVec3, w: f64) -> DVec3 {
    a + (b - a) * w
}

/// Slerp from `a` (w = 0) to `b` (w = 1) along the shorter arc.
pub fn slerp_shortest(a: DQuat, b: DQuat, w: f64) -> DQuat {
    let b = if a.dot(b) < 0.0 { -b } else { b };
    if w == 0.0 {
        a
    } else if w == 1.0 {
        b
    } else {
        a.slerp(b, w)
    }
}
