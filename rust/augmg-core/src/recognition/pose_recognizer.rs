//! [`PoseRecognizer`] (beyond the thesis): per-frame actions from 2D joint tracks. Window
//! features relative to the body ([`window_features`]), standardised, RBF SVMs and window
//! smoothing; trained on labelled tracks (a detector's keypoints) and on labelled mocap seen
//! by virtual cameras, so no rendering is needed.

use super::error::{check_label_lists, check_rate};
use super::joint_track::{mocap_joints, project_orthographic, JointTrack};
use super::mocap_variants;
use super::pose_features::{feature_dim, window_features};
use super::pose_params::MAX_FRAMES;
use super::recognizer::{
    action_names, check_cancel, classify, even_subsample, known_classes, tally_all,
};
use super::{ConfusionCounts, PoseParams, Recognition, RecognitionError};
use crate::learn::Saved;
use crate::learn::{persist, Svm};
use crate::motion::Motion;
use crate::progress::Progress;
use crate::rng::splitmix64;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Format version of saved pose recognisers.
pub const POSE_RECOGNIZER_VERSION: u32 = 1;

/// The model kind in saved files.
const KIND: &str = "pose-recognizer";

/// A trained pose recogniser.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PoseRecognizer {
    /// Action names; class index i is `labels[i]` (sorted).
    pub labels: Vec<String>,
    /// Frame rate of the training tracks; tracks to recognise should be read at it too.
    pub fps: f64,
    offsets: Vec<i32>,
    scale_window: usize,
    symmetric: bool,
    smoothing_window: usize,
    /// Per feature column: the training mean and one over the standard deviation.
    mean: Vec<f32>,
    inv_sd: Vec<f32>,
    svm: Svm,
}

/// Labelled tracks: one label list per track, one entry per frame.
pub type LabelledTracks = (Vec<JointTrack>, Vec<Vec<Option<String>>>);

impl PoseRecognizer {
    /// Trains on `tracks` with per-frame action names (`None`: frame not used), and on their
    /// mirror images when `params.mirror`. Missing points are interpolated over time.
    /// `progress` gets one unit per track and one for the SVMs.
    pub fn train(
        tracks: &[JointTrack],
        labels: &[Vec<Option<String>>],
        params: &PoseParams,
        progress: &Progress,
    ) -> Result<Self, RecognitionError> {
        if tracks.is_empty() {
            return Err(RecognitionError::Invalid("no training tracks".into()));
        }
        check_rate(params.fps)?;
        check_label_lists("tracks", tracks.len(), labels.len())?;
        let names = action_names(labels)?;
        let offsets = params.offsets();
        let dim = feature_dim(&offsets);
        progress.add_total(tracks.len() as u64 + 1);
        let mut rows: Vec<f32> = Vec::new();
        let mut y: Vec<u32> = Vec::new();
        for (i, (t, l)) in tracks.iter().zip(labels).enumerate() {
            check_cancel(progress)?;
            if t.len() != l.len() {
                return Err(RecognitionError::Invalid(format!(
                    "track {i}: {} labels for {} frames",
                    l.len(),
                    t.len()
                )));
            }
            if t.is_empty() {
                continue;
            }
            let classes = known_classes(&names, l, i)?;
            let full = t
                .filled()
                .map_err(|e| RecognitionError::Invalid(format!("track {i}: {e}")))?;
            let mirrored = params.mirror.then(|| full.mirrored());
            for view in std::iter::once(&full).chain(mirrored.as_ref()) {
                let x = window_features(view, &offsets, params.scale_window, params.symmetric);
                for (row, c) in x.chunks_exact(dim).zip(&classes) {
                    if let Some(c) = c {
                        rows.extend_from_slice(row);
                        y.push(*c);
                    }
                }
            }
            progress.advance(1);
        }
        let picks = even_subsample(y.len(), params.svm_sample);
        let mut x = Vec::with_capacity(picks.len() * dim);
        for &i in &picks {
            x.extend_from_slice(&rows[i * dim..(i + 1) * dim]);
        }
        let y: Vec<u32> = picks.iter().map(|&i| y[i]).collect();
        drop(rows);
        let (mean, inv_sd) = standardisation(&x, dim);
        standardise(&mut x, &mean, &inv_sd);
        check_cancel(progress)?;
        let svm = Svm::train(&x, dim, &y, &params.svm)?;
        progress.advance(1);
        Ok(PoseRecognizer {
            labels: names,
            fps: params.fps,
            offsets,
            scale_window: params.scale_window,
            symmetric: params.symmetric,
            smoothing_window: params.smoothing_window,
            mean,
            inv_sd,
            svm,
        })
    }

    /// The training tracks of labelled mocap: every clip at each of `params.tempi()`, on its
    /// own body and on `params.bodies` others ([`mocap_variants`]), resampled to
    /// `params.fps`, seen by an orthographic camera from each of `params.views()` and
    /// jittered by `params.noise` (seeded by `params.seed`, the clip, the variant and the
    /// view). `labels[i]` has one entry per frame of `motions[i]`.
    pub fn mocap_tracks(
        motions: &[&Motion],
        labels: &[Vec<Option<String>>],
        params: &PoseParams,
    ) -> Result<LabelledTracks, RecognitionError> {
        check_label_lists("clips", motions.len(), labels.len())?;
        let views = params.views();
        let (mut tracks, mut out_labels) = (Vec::new(), Vec::new());
        for (i, (m, l)) in motions.iter().zip(labels).enumerate() {
            let invalid =
                |e: &dyn std::fmt::Display| RecognitionError::Invalid(format!("clip {i}: {e}"));
            let mut variant = 0u64;
            for tempo in params.tempi() {
                let timed = mocap_variants::at_tempo(m, tempo).map_err(|e| invalid(&e))?;
                for body in 0..=params.bodies {
                    let shaped = if body == 0 {
                        timed.clone()
                    } else {
                        let seed =
                            splitmix64(params.seed ^ 0xB0D7 ^ ((i as u64) << 24) ^ body as u64);
                        mocap_variants::with_body(&timed, params.body_spread, seed)
                            .map_err(|e| invalid(&e))?
                    };
                    let (points, frame_labels) =
                        mocap_joints(&shaped, l, params.fps).map_err(|e| invalid(&e))?;
                    for (k, &(azimuth, elevation)) in views.iter().enumerate() {
                        let view = project_orthographic(&points, azimuth, elevation);
                        let seed = splitmix64(
                            params.seed ^ ((i as u64) << 24) ^ (variant << 16) ^ k as u64,
                        );
                        tracks.push(if params.noise > 0.0 {
                            view.jittered(params.noise, seed)
                        } else {
                            view
                        });
                        out_labels.push(frame_labels.clone());
                    }
                    variant += 1;
                }
            }
        }
        Ok((tracks, out_labels))
    }

    /// Trains on labelled mocap alone ([`PoseRecognizer::mocap_tracks`], then
    /// [`PoseRecognizer::train`]).
    pub fn train_mocap(
        motions: &[&Motion],
        labels: &[Vec<Option<String>>],
        params: &PoseParams,
        progress: &Progress,
    ) -> Result<Self, RecognitionError> {
        let (tracks, labels) = Self::mocap_tracks(motions, labels, params)?;
        Self::train(&tracks, &labels, params, progress)
    }

    /// Length of a feature row.
    pub fn feature_dim(&self) -> usize {
        self.mean.len()
    }

    /// Support vectors over all machines.
    pub fn support_vector_count(&self) -> usize {
        self.svm.support_vector_count()
    }

    /// Frame offsets of the feature window.
    pub fn offsets(&self) -> &[i32] {
        &self.offsets
    }

    /// Standardised per-frame features of a track (`frames x feature_dim`).
    pub fn features(&self, track: &JointTrack) -> Result<Vec<f32>, RecognitionError> {
        let full = track.filled()?;
        let mut x = window_features(&full, &self.offsets, self.scale_window, self.symmetric);
        standardise(&mut x, &self.mean, &self.inv_sd);
        Ok(x)
    }

    /// Recognises every frame of `track`.
    pub fn predict(&self, track: &JointTrack) -> Result<Recognition, RecognitionError> {
        if track.is_empty() {
            return Ok(Recognition::default());
        }
        let x = self.features(track)?;
        classify(&self.svm, &x, self.labels.len(), self.smoothing_window)
    }

    /// Raw and smoothed confusion matrices over labelled tracks (`None` frames skipped); one
    /// unit of `progress` per track.
    pub fn evaluate(
        &self,
        tracks: &[JointTrack],
        labels: &[Vec<Option<String>>],
        progress: &Progress,
    ) -> Result<(ConfusionCounts, ConfusionCounts), RecognitionError> {
        let lengths: Vec<usize> = tracks.iter().map(|t| t.len()).collect();
        tally_all("tracks", &self.labels, &lengths, labels, progress, |i| {
            self.predict(&tracks[i])
                .map_err(|e| RecognitionError::Invalid(format!("track {i}: {e}")))
        })
    }

    /// The recogniser as versioned bytes.
    pub fn to_bytes(&self) -> Vec<u8> {
        persist::encode(KIND, POSE_RECOGNIZER_VERSION, self)
    }

    /// A recogniser from [`PoseRecognizer::to_bytes`] output.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, RecognitionError> {
        let model: Self = persist::decode(KIND, POSE_RECOGNIZER_VERSION, bytes)?;
        let dim = feature_dim(&model.offsets);
        let sound = !model.labels.is_empty()
            && !model.offsets.is_empty()
            && model
                .offsets
                .iter()
                .all(|o| o.unsigned_abs() as usize <= MAX_FRAMES)
            && model.scale_window <= MAX_FRAMES
            && model.smoothing_window <= MAX_FRAMES
            && model.mean.len() == dim
            && model.inv_sd.len() == dim
            && model.svm.dim == dim
            && model.svm.validate().is_ok()
            && model
                .svm
                .classes
                .iter()
                .all(|&c| (c as usize) < model.labels.len())
            && model.fps > 0.0
            && model.fps.is_finite();
        if !sound {
            return Err(RecognitionError::Invalid(format!(
                "{KIND}: the model's parts do not fit together (a damaged or crafted file)"
            )));
        }
        Ok(model)
    }

    /// Writes the recogniser to `path`.
    pub fn save(&self, path: &Path) -> Result<(), RecognitionError> {
        Ok(persist::save(path, &self.to_bytes())?)
    }

    /// Reads a recogniser written by [`PoseRecognizer::save`].
    pub fn load(path: &Path) -> Result<Self, RecognitionError> {
        Self::from_bytes(&persist::load(path)?).map_err(|e| e.in_file(path))
    }
}

/// Per column of `x` (`rows x dim`): the mean and one over the standard deviation (1 for a
/// constant column).
fn standardisation(x: &[f32], dim: usize) -> (Vec<f32>, Vec<f32>) {
    let n = (x.len() / dim).max(1) as f64;
    let mut sum = vec![0.0f64; dim];
    let mut sq = vec![0.0f64; dim];
    for row in x.chunks_exact(dim) {
        for (j, &v) in row.iter().enumerate() {
            sum[j] += v as f64;
            sq[j] += v as f64 * v as f64;
        }
    }
    let mean: Vec<f64> = sum.iter().map(|s| s / n).collect();
    let inv_sd = sq
        .iter()
        .zip(&mean)
        .map(|(s, m)| {
            let sd = (s / n - m * m).max(0.0).sqrt();
            if sd > 1e-6 {
                (1.0 / sd) as f32
            } else {
                1.0
            }
        })
        .collect();
    (mean.into_iter().map(|m| m as f32).collect(), inv_sd)
}

/// `x` (rows of `mean.len()`) standardised in place.
fn standardise(x: &mut [f32], mean: &[f32], inv_sd: &[f32]) {
    for row in x.chunks_exact_mut(mean.len()) {
        for ((v, m), s) in row.iter_mut().zip(mean).zip(inv_sd) {
            *v = (*v - m) * s;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recognition::joint_track::JOINTS;

    /// A stick figure that waves its right wrist up and down ("wave") or swings its ankles
    /// ("kick"), `n` frames, translated by `dx` per frame and scaled by `s`.
    fn figure(action: &str, n: usize, dx: f64, s: f64, phase: f64) -> JointTrack {
        let mut xy = Vec::with_capacity(n * JOINTS);
        for t in 0..n {
            let a = (t as f64 * 0.6 + phase).sin();
            let base: [[f64; 2]; JOINTS] = [
                [0.0, -10.0],
                [0.0, 0.0],
                [-3.0, -10.0],
                [3.0, -10.0],
                [-4.0, -5.0],
                [4.0, -5.0],
                [-4.0, 0.0],
                [4.0, 0.0],
                [-2.0, 0.0],
                [2.0, 0.0],
                [-2.0, 6.0],
                [2.0, 6.0],
                [-2.0, 12.0],
                [2.0, 12.0],
            ];
            for (j, p) in base.iter().enumerate() {
                let mut p = *p;
                match (action, j) {
                    ("wave", 7) => p[1] -= 12.0 * (a + 1.0),
                    ("kick", 12 | 13) => p[0] += 5.0 * a * if j == 12 { 1.0 } else { -1.0 },
                    _ => {}
                }
                xy.push([s * p[0] + dx * t as f64 + 50.0, s * p[1] + 40.0]);
            }
        }
        JointTrack::new(xy).unwrap()
    }

    fn labelled(action: &str, n: usize) -> Vec<Option<String>> {
        vec![Some(action.to_string()); n]
    }

    /// A model with default settings trained on `n` frames each of an upright wave and kick.
    fn trained_on_wave_and_kick(n: usize) -> PoseRecognizer {
        let tracks = [
            figure("wave", n, 0.0, 1.0, 0.0),
            figure("kick", n, 0.0, 1.0, 0.0),
        ];
        let labels = [labelled("wave", n), labelled("kick", n)];
        PoseRecognizer::train(&tracks, &labels, &PoseParams::default(), &Progress::new()).unwrap()
    }

    #[test]
    fn it_reads_actions_whatever_the_place_size_and_side() {
        let model = trained_on_wave_and_kick(60);
        assert_eq!(model.labels, vec!["kick", "wave"]);
        // Unseen: larger, travelling, another phase, and mirrored.
        let wave = figure("wave", 40, 1.5, 2.5, 1.0);
        let kick = figure("kick", 40, -1.0, 0.5, 2.0).mirrored();
        let r = model.predict(&wave).unwrap();
        assert!(r.smoothed.iter().all(|&c| c == 1), "{:?}", r.smoothed);
        let r = model.predict(&kick).unwrap();
        assert!(r.smoothed.iter().all(|&c| c == 0), "{:?}", r.smoothed);
        let (raw, smoothed) = model
            .evaluate(
                &[wave, kick],
                &[labelled("wave", 40), labelled("kick", 40)],
                &Progress::new(),
            )
            .unwrap();
        assert_eq!(smoothed.total(), 80);
        assert!(raw.accuracy() >= 0.95 && smoothed.accuracy() == 1.0);
    }

    #[test]
    fn missing_points_are_bridged_and_saved_models_predict_alike() {
        let model = trained_on_wave_and_kick(50);
        let back = PoseRecognizer::from_bytes(&model.to_bytes()).unwrap();
        assert_eq!(back, model);
        let mut pts = figure("wave", 30, 0.5, 1.2, 0.3).points().to_vec();
        for t in (0..30).step_by(3) {
            pts[t * JOINTS + 7] = [f64::NAN; 2];
        }
        let gappy = JointTrack::new(pts).unwrap();
        assert_eq!(
            back.predict(&gappy).unwrap(),
            model.predict(&gappy).unwrap()
        );
        assert!(model
            .predict(&gappy)
            .unwrap()
            .smoothed
            .iter()
            .all(|&c| c == 1));
        // A well-sealed file whose parts disagree (crafted) is refused, not used.
        let mut bad = model.clone();
        bad.mean.pop();
        let e = PoseRecognizer::from_bytes(&persist::encode(KIND, 1, &bad)).unwrap_err();
        assert!(e.to_string().contains("do not fit together"), "{e}");
        let mut bad = model.clone();
        bad.offsets = vec![i32::MAX];
        assert!(PoseRecognizer::from_bytes(&persist::encode(KIND, 1, &bad)).is_err());
        // An action recogniser's file is refused with a clear message.
        let e = PoseRecognizer::from_bytes(&persist::encode("action-recognizer", 2, &1u8))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("pose-recognizer") && e.contains("action-recognizer"),
            "{e}"
        );
    }

    #[test]
    fn bad_inputs_are_named() {
        let tracks = [
            figure("wave", 20, 0.0, 1.0, 0.0),
            figure("kick", 20, 0.0, 1.0, 0.0),
        ];
        let p = PoseParams::default();
        let labels = [labelled("wave", 20), labelled("kick", 19)];
        let e = PoseRecognizer::train(&tracks, &labels, &p, &Progress::new()).unwrap_err();
        assert!(
            e.to_string().contains("track 1: 19 labels for 20 frames"),
            "{e}"
        );
        let labels = [labelled("wave", 20), labelled("wave", 20)];
        let e = PoseRecognizer::train(&tracks, &labels, &p, &Progress::new()).unwrap_err();
        assert!(e.to_string().contains("at least 2 actions"), "{e}");
    }
}
