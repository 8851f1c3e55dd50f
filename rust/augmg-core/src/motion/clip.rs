//! `Motion`: a skeleton animated over frames at a fixed rate.

use std::sync::Arc;

use glam::{DMat3, DQuat, DVec3};

use super::error::MotionError;
use super::skeleton::Skeleton;

/// A skeleton with one local translation and rotation per joint per frame.
///
/// Translations are relative to the parent joint: the rest offset plus any position
/// channels (BVH convention, the root included). Rotations are unit quaternions local
/// to the parent. Storage is frame-major and contiguous.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "MotionFields")]
pub struct Motion {
    /// A display name, usually the source file's stem.
    pub name: String,
    /// Non-fatal problems found while reading (e.g. a frame count that differs from the rows).
    pub warnings: Vec<String>,
    skeleton: Skeleton,
    fps: f64,
    frames: usize,
    // Shared between clones: a clip handed to a graph or kept by Python is held once.
    translations: Arc<Vec<DVec3>>,
    rotations: Arc<Vec<DQuat>>,
}

/// A stored motion, checked like [`Motion::new`] when read (rotations must already be unit
/// quaternions: they are kept bit for bit).
#[derive(serde::Deserialize)]
struct MotionFields {
    name: String,
    warnings: Vec<String>,
    skeleton: Skeleton,
    fps: f64,
    frames: usize,
    translations: Vec<DVec3>,
    rotations: Vec<DQuat>,
}

impl TryFrom<MotionFields> for Motion {
    type Error = MotionError;

    fn try_from(f: MotionFields) -> Result<Self, MotionError> {
        let stored = f.rotations.clone();
        let mut m = Motion::new(f.name, f.skeleton, f.fps, f.translations, f.rotations)?;
        if m.frames != f.frames {
            return Err(MotionError::Invalid(format!(
                "{}: {} frames stored, the data holds {}",
                m.name, f.frames, m.frames
            )));
        }
        if let Some(i) = stored.iter().position(|q| (q.length() - 1.0).abs() > 1e-6) {
            return Err(MotionError::Invalid(format!(
                "{}: rotation at frame {}, joint {} is not a unit quaternion",
                m.name,
                i / m.skeleton.len(),
                i % m.skeleton.len()
            )));
        }
        m.rotations = Arc::new(stored);
        m.warnings = f.warnings;
        Ok(m)
    }
}

impl Motion {
    /// Builds a motion, checking shapes and values; quaternions are normalised.
    pub fn new(
        name: impl Into<String>,
        skeleton: Skeleton,
        fps: f64,
        translations: Vec<DVec3>,
        mut rotations: Vec<DQuat>,
    ) -> Result<Self, MotionError> {
        let joints = skeleton.len();
        if !(fps.is_finite() && fps > 0.0) {
            return Err(MotionError::Invalid(format!(
                "fps must be positive, got {fps}"
            )));
        }
        if translations.is_empty() || !translations.len().is_multiple_of(joints) {
            return Err(MotionError::Invalid(format!(
                "{} translations do not make whole frames of {joints} joints",
                translations.len()
            )));
        }
        if rotations.len() != translations.len() {
            return Err(MotionError::Invalid(format!(
                "{} rotations for {} translations",
                rotations.len(),
                translations.len()
            )));
        }
        if let Some(i) = translations.iter().position(|t| !t.is_finite()) {
            return Err(MotionError::Invalid(format!(
                "non-finite translation at frame {}, joint {}",
                i / joints,
                i % joints
            )));
        }
        for (i, q) in rotations.iter_mut().enumerate() {
            let n = q.length();
            if !(n.is_finite() && n > 1e-9) {
                return Err(MotionError::Invalid(format!(
                    "invalid rotation quaternion at frame {}, joint {}",
                    i / joints,
                    i % joints
                )));
            }
            *q /= n;
        }
        Ok(Motion {
            name: name.into(),
            warnings: Vec::new(),
            frames: translations.len() / joints,
            skeleton,
            fps,
            translations: Arc::new(translations),
            rotations: Arc::new(rotations),
        })
    }

    /// The skeleton.
    pub fn skeleton(&self) -> &Skeleton {
        &self.skeleton
    }

    /// Frames per second.
    pub fn fps(&self) -> f64 {
        self.fps
    }

    /// Number of frames (at least one).
    pub fn frame_count(&self) -> usize {
        self.frames
    }

    /// Number of joints.
    pub fn joint_count(&self) -> usize {
        self.skeleton.len()
    }

    /// All local translations, frame-major (frame * joints + joint).
    pub fn translations(&self) -> &[DVec3] {
        &self.translations
    }

    /// All local rotations, frame-major (frame * joints + joint).
    pub fn rotations(&self) -> &[DQuat] {
        &self.rotations
    }

    /// Local translations of one frame.
    pub fn frame_translations(&self, frame: usize) -> &[DVec3] {
        let j = self.joint_count();
        &self.translations[frame * j..(frame + 1) * j]
    }

    /// Local rotations of one frame.
    pub fn frame_rotations(&self, frame: usize) -> &[DQuat] {
        let j = self.joint_count();
        &self.rotations[frame * j..(frame + 1) * j]
    }

    /// Frames `start..end` as a new motion.
    pub fn slice(&self, start: usize, end: usize) -> Result<Motion, MotionError> {
        if start >= end || end > self.frames {
            return Err(MotionError::Invalid(format!(
                "frame range {start}..{end} is empty or outside 0..{}",
                self.frames
            )));
        }
        if start == 0 && end == self.frames {
            return Ok(self.clone());
        }
        let j = self.joint_count();
        Motion::new(
            self.name.clone(),
            self.skeleton.clone(),
            self.fps,
            self.translations[start * j..end * j].to_vec(),
            self.rotations[start * j..end * j].to_vec(),
        )
    }

    /// The same motion expressed in other axes and units: every position p becomes
    /// `scale * basis * p` and every rotation R becomes `basis * R * basis^T`.
    /// `basis` must be a proper rotation.
    pub fn converted(&self, basis: DMat3, scale: f64) -> Result<Motion, MotionError> {
        let orthonormal = (basis.transpose() * basis).abs_diff_eq(DMat3::IDENTITY, 1e-9);
        if !orthonormal || (basis.determinant() - 1.0).abs() > 1e-9 {
            return Err(MotionError::Invalid(
                "axis basis must be a rotation matrix (orthonormal, determinant +1)".into(),
            ));
        }
        if !(scale.is_finite() && scale > 0.0) {
            return Err(MotionError::Invalid(format!(
                "scale must be positive, got {scale}"
            )));
        }
        let qb = DQuat::from_mat3(&basis);
        let map = |p: DVec3| scale * (basis * p);
        let mut skeleton = self.skeleton.clone();
        for joint in skeleton.joints_mut() {
            joint.offset = map(joint.offset);
            for e in &mut joint.end_sites {
                *e = map(*e);
            }
        }
        let mut out = Motion::new(
            self.name.clone(),
            skeleton,
            self.fps,
            self.translations.iter().map(|&t| map(t)).collect(),
            self.rotations
                .iter()
                .map(|&q| qb * q * qb.conjugate())
                .collect(),
        )?;
        out.warnings = self.warnings.clone();
        Ok(out)
    }
}
