//! [`ActionRecognizer`]: the trained pipeline from gray frames to per-frame action labels.

use super::error::{check_label_lists, check_rate};
use super::{ConfusionCounts, RecognitionError, RecognizerParams};
use crate::features::{
    extract, frame_histograms, person_view, ExtractParams, GrayVideo, PersonParams, Vocabulary,
    WordGrouping,
};
use crate::learn::Saved;
use crate::learn::{persist, smooth_labels, Pca, Svm};
use crate::progress::Progress;
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;
use std::path::Path;

/// Format version of saved recognisers (2: the person-view settings follow the model; files of
/// version 1 have none and load with the thesis's whole-frame features).
pub const RECOGNIZER_VERSION: u32 = 2;

/// The labels a recogniser gives one video.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Recognition {
    /// Class index (into [`ActionRecognizer::labels`]) of every frame, straight from the SVMs.
    pub raw: Vec<u32>,
    /// The same after window smoothing.
    pub smoothed: Vec<u32>,
    /// `frames x labels`: the one-vs-all decision values (one-vs-one votes for that scheme).
    pub scores: Vec<f64>,
}

/// A trained recogniser: vocabulary, grouping, PCA and SVMs with the settings that feed them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ActionRecognizer {
    /// Action names; class index i is `labels[i]` (sorted).
    pub labels: Vec<String>,
    /// Frame rate of the training videos; videos to recognise should be decoded at it too.
    pub fps: f64,
    /// Frame size (width, height) of the training videos; every input must have it.
    pub size: (usize, usize),
    extract: ExtractParams,
    histogram_window: usize,
    smoothing_window: usize,
    vocabulary: Vocabulary,
    grouping: WordGrouping,
    pca: Pca,
    svm: Svm,
    /// Saved after the rest (see [`RECOGNIZER_VERSION`]).
    #[serde(skip)]
    person: Option<PersonParams>,
}

/// The frames the features are computed on: the videos themselves, or (with `person`) their
/// person-centred views, which `store` keeps.
fn seen_videos<'a>(
    videos: &[GrayVideo<'a>],
    person: Option<&PersonParams>,
    store: &'a mut Vec<Vec<u8>>,
) -> Result<Vec<GrayVideo<'a>>, RecognitionError> {
    let Some(p) = person else {
        return Ok(videos.to_vec());
    };
    *store = videos
        .iter()
        .map(|v| Ok(person_view(v, p)?.0))
        .collect::<Result<_, RecognitionError>>()?;
    Ok(store
        .iter()
        .map(|d| GrayVideo::new(d, p.size, p.size))
        .collect::<Result<_, _>>()?)
}

/// The SVMs' labels and scores of feature rows `x` (scores laid out over all `labels`
/// classes) and their window smoothing.
pub(super) fn classify(
    svm: &Svm,
    x: &[f32],
    labels: usize,
    smoothing_window: usize,
) -> Result<Recognition, RecognitionError> {
    let p = svm.predict_scores(x)?;
    // The SVM's classes are the class indices seen in training, ascending.
    let m = svm.classes.len();
    let mut scores = vec![f64::NEG_INFINITY; p.labels.len() * labels];
    for (row, s) in scores
        .chunks_exact_mut(labels)
        .zip(p.scores.chunks_exact(m))
    {
        for (&c, &v) in svm.classes.iter().zip(s) {
            row[c as usize] = v;
        }
    }
    let smoothed = smooth_labels(&p.labels, smoothing_window);
    Ok(Recognition {
        raw: p.labels,
        smoothed,
        scores,
    })
}

/// Evenly spaced indices: `k` of `0..n` (all of them when `k >= n`).
pub(super) fn even_subsample(n: usize, k: usize) -> Vec<usize> {
    if k >= n {
        return (0..n).collect();
    }
    (0..k).map(|i| i * n / k).collect()
}

/// The sorted action names of per-frame training labels; at least two.
pub(super) fn action_names(
    labels: &[Vec<Option<String>>],
) -> Result<Vec<String>, RecognitionError> {
    let names: Vec<String> = labels
        .iter()
        .flatten()
        .flatten()
        .cloned()
        .collect::<BTreeSet<_>>()
        .into_iter()
        .collect();
    if names.len() < 2 {
        return Err(RecognitionError::Invalid(format!(
            "training needs at least 2 actions, found {names:?}"
        )));
    }
    Ok(names)
}

/// Class indices (into the sorted `names`) of the labels of video `i`; an action not in
/// `names` is an error naming it.
pub(super) fn known_classes(
    names: &[String],
    labels: &[Option<String>],
    i: usize,
) -> Result<Vec<Option<u32>>, RecognitionError> {
    labels
        .iter()
        .map(|n| {
            n.as_ref()
                .map(|n| match names.binary_search(n) {
                    Ok(c) => Ok(c as u32),
                    Err(_) => Err(RecognitionError::Invalid(format!(
                        "video {i}: action {n:?} is not one the recogniser knows ({names:?})"
                    ))),
                })
                .transpose()
        })
        .collect()
}

/// Raw and smoothed confusion counts of `predict(i)` against `labels[i]` for inputs of
/// `lengths[i]` frames (`None` labels skipped); one unit of `progress` per input.
pub(super) fn tally_all(
    what: &str,
    names: &[String],
    lengths: &[usize],
    labels: &[Vec<Option<String>>],
    progress: &Progress,
    predict: impl Fn(usize) -> Result<Recognition, RecognitionError>,
) -> Result<(ConfusionCounts, ConfusionCounts), RecognitionError> {
    check_label_lists(what, lengths.len(), labels.len())?;
    progress.add_total(lengths.len() as u64);
    let a = names.len();
    let (mut raw, mut smoothed) = (
        ConfusionCounts::tally(a, &[], &[]),
        ConfusionCounts::tally(a, &[], &[]),
    );
    for (i, (&n, l)) in lengths.iter().zip(labels).enumerate() {
        check_cancel(progress)?;
        if n != l.len() {
            return Err(RecognitionError::Invalid(format!(
                "video {i}: {} labels for {n} frames",
                l.len()
            )));
        }
        let truth = known_classes(names, l, i)?;
        let r = predict(i)?;
        raw.add(&ConfusionCounts::tally(a, &truth, &r.raw));
        smoothed.add(&ConfusionCounts::tally(a, &truth, &r.smoothed));
        progress.advance(1);
    }
    Ok((raw, smoothed))
}

pub(super) fn check_cancel(progress: &Progress) -> Result<(), RecognitionError> {
    if progress.is_cancelled() {
        Err(RecognitionError::Cancelled)
    } else {
        Ok(())
    }
}

impl ActionRecognizer {
    /// Trains on `videos` with per-frame action names (`None`: frame not used for the SVMs).
    ///
    /// `progress` gets one unit per video extracted, per video encoded and per model fitted;
    /// cancelling stops at the next unit with [`RecognitionError::Cancelled`].
    pub fn train(
        videos: &[GrayVideo<'_>],
        labels: &[Vec<Option<String>>],
        params: &RecognizerParams,
        progress: &Progress,
    ) -> Result<Self, RecognitionError> {
        if videos.is_empty() {
            return Err(RecognitionError::Invalid("no training videos".into()));
        }
        check_rate(params.fps)?;
        check_label_lists("videos", videos.len(), labels.len())?;
        for (i, (v, l)) in videos.iter().zip(labels).enumerate() {
            if v.len() != l.len() {
                return Err(RecognitionError::Invalid(format!(
                    "video {i}: {} labels for {} frames",
                    l.len(),
                    v.len()
                )));
            }
        }
        let size = (videos[0].width(), videos[0].height());
        if let Some(i) = videos.iter().position(|v| (v.width(), v.height()) != size) {
            return Err(RecognitionError::Invalid(format!(
                "video {i} is {}x{} but video 0 is {}x{}: decode all at one working size",
                videos[i].width(),
                videos[i].height(),
                size.0,
                size.1
            )));
        }
        let names = action_names(labels)?;
        progress.add_total(2 * videos.len() as u64 + 3);

        let mut views = Vec::new();
        let videos = &seen_videos(videos, params.person.as_ref(), &mut views)?;
        let mut keypoints = Vec::with_capacity(videos.len());
        for v in videos {
            check_cancel(progress)?;
            keypoints.push(extract(v, &params.extract)?);
            progress.advance(1);
        }
        let dim = keypoints[0].dim;
        let total: usize = keypoints.iter().map(|k| k.points.len()).sum();
        if total == 0 {
            return Err(RecognitionError::Invalid(
                "no salient points in the training videos (nothing moves)".into(),
            ));
        }
        let picks = even_subsample(total, params.vocabulary_sample);
        let mut sample = Vec::with_capacity(picks.len() * dim);
        let mut want = picks.iter().peekable();
        let rows = keypoints
            .iter()
            .flat_map(|k| k.descriptors.chunks_exact(dim));
        for (i, row) in rows.enumerate() {
            if want.peek() == Some(&&i) {
                sample.extend_from_slice(row);
                want.next();
            }
        }
        check_cancel(progress)?;
        let vocabulary = Vocabulary::train(&sample, dim, &params.vocabulary)?;
        progress.advance(1);

        let k = vocabulary.len();
        let mut histograms = Vec::new();
        for (v, kp) in videos.iter().zip(&keypoints) {
            check_cancel(progress)?;
            let words = vocabulary.words(&kp.descriptors)?;
            histograms.extend(frame_histograms(
                &kp.frames(),
                &words,
                v.len(),
                k,
                params.histogram_window,
            )?);
            progress.advance(1);
        }
        let grouping = match &params.grouping {
            Some(g) => WordGrouping::fit(&histograms, k, g)?,
            None => WordGrouping::identity(k),
        };
        let grouped = grouping.transform(&histograms)?;
        drop(histograms);

        let class_of = |name: &String| names.binary_search(name).unwrap() as u32;
        let labelled: Vec<(usize, u32)> = labels
            .iter()
            .flatten()
            .enumerate()
            .filter_map(|(row, l)| l.as_ref().map(|n| (row, class_of(n))))
            .collect();
        let chosen: Vec<(usize, u32)> = even_subsample(labelled.len(), params.svm_sample)
            .into_iter()
            .map(|i| labelled[i])
            .collect();
        let mut x = Vec::with_capacity(chosen.len() * k);
        for &(row, _) in &chosen {
            x.extend_from_slice(&grouped[row * k..(row + 1) * k]);
        }
        let y: Vec<u32> = chosen.iter().map(|&(_, c)| c).collect();
        check_cancel(progress)?;
        let pca = Pca::fit(&x, k, params.pca)?;
        let features = pca.transform(&x)?;
        progress.advance(1);
        check_cancel(progress)?;
        let svm = Svm::train(&features, pca.n_components(), &y, &params.svm)?;
        progress.advance(1);
        Ok(Self {
            labels: names,
            fps: params.fps,
            size,
            extract: params.extract.clone(),
            histogram_window: params.histogram_window,
            smoothing_window: params.smoothing_window,
            vocabulary,
            grouping,
            pca,
            svm,
            person: params.person.clone(),
        })
    }

    /// The person-centred view settings (`None`: features on the whole frame).
    pub fn person(&self) -> Option<&PersonParams> {
        self.person.as_ref()
    }

    /// Number of vocabulary words.
    pub fn vocabulary_size(&self) -> usize {
        self.vocabulary.len()
    }

    /// Principal components the SVMs see.
    pub fn feature_dim(&self) -> usize {
        self.pca.n_components()
    }

    /// Support vectors over all machines.
    pub fn support_vector_count(&self) -> usize {
        self.svm.support_vector_count()
    }

    /// Related word pairs of the grouping histogram.
    pub fn grouping_pairs(&self) -> usize {
        self.grouping.pair_count()
    }

    /// Per-frame PCA features of a video (`frames x feature_dim`).
    pub fn features(&self, video: &GrayVideo<'_>) -> Result<Vec<f32>, RecognitionError> {
        if (video.width(), video.height()) != self.size {
            return Err(RecognitionError::Invalid(format!(
                "video is {}x{} but the recogniser was trained at {}x{}",
                video.width(),
                video.height(),
                self.size.0,
                self.size.1
            )));
        }
        let mut views = Vec::new();
        let video = &seen_videos(&[*video], self.person.as_ref(), &mut views)?[0];
        let kp = extract(video, &self.extract)?;
        let words = self.vocabulary.words(&kp.descriptors)?;
        let h = frame_histograms(
            &kp.frames(),
            &words,
            video.len(),
            self.vocabulary.len(),
            self.histogram_window,
        )?;
        Ok(self.pca.transform(&self.grouping.transform(&h)?)?)
    }

    /// Recognises every frame of `video`.
    pub fn predict(&self, video: &GrayVideo<'_>) -> Result<Recognition, RecognitionError> {
        if video.is_empty() {
            return Ok(Recognition::default());
        }
        let x = self.features(video)?;
        classify(&self.svm, &x, self.labels.len(), self.smoothing_window)
    }

    /// Raw and smoothed confusion matrices over labelled videos (`None` frames are skipped);
    /// one unit of `progress` per video.
    pub fn evaluate(
        &self,
        videos: &[GrayVideo<'_>],
        labels: &[Vec<Option<String>>],
        progress: &Progress,
    ) -> Result<(ConfusionCounts, ConfusionCounts), RecognitionError> {
        let lengths: Vec<usize> = videos.iter().map(|v| v.len()).collect();
        tally_all("videos", &self.labels, &lengths, labels, progress, |i| {
            self.predict(&videos[i])
        })
    }

    /// The recogniser as versioned bytes.
    pub fn to_bytes(&self) -> Vec<u8> {
        persist::encode(
            "action-recognizer",
            RECOGNIZER_VERSION,
            &(self, &self.person),
        )
    }

    /// A recogniser from [`ActionRecognizer::to_bytes`] output.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, RecognitionError> {
        let (mut model, rest): (Self, &[u8]) =
            persist::decode_prefix("action-recognizer", RECOGNIZER_VERSION, bytes)?;
        if !rest.is_empty() {
            model.person = persist::decode_rest("action-recognizer", rest)?.0;
        }
        model.validate().map_err(RecognitionError::Invalid)?;
        Ok(model)
    }

    /// Checks that the loaded parts fit together: each part whole, the vocabulary, grouping,
    /// PCA and SVM dimensions chained, every class an action (the error says what is wrong).
    fn validate(&self) -> Result<(), String> {
        self.vocabulary.validate()?;
        self.grouping.validate()?;
        self.pca.validate()?;
        self.svm.validate()?;
        let chained = self.grouping.vocab_size == self.vocabulary.len()
            && self.pca.dim == self.vocabulary.len()
            && self.svm.dim == self.pca.n_components()
            && self
                .svm
                .classes
                .iter()
                .all(|&c| (c as usize) < self.labels.len())
            && self.fps.is_finite()
            && self.fps > 0.0;
        if !chained {
            return Err(format!(
                "action-recognizer: {} words, a grouping of {}, PCA {} -> {}, SVM of {} do not \
                 fit together (a damaged or crafted file)",
                self.vocabulary.len(),
                self.grouping.vocab_size,
                self.pca.dim,
                self.pca.n_components(),
                self.svm.dim
            ));
        }
        Ok(())
    }

    /// Writes the recogniser to `path`.
    pub fn save(&self, path: &Path) -> Result<(), RecognitionError> {
        Ok(persist::save(path, &self.to_bytes())?)
    }

    /// Reads a recogniser written by [`ActionRecognizer::save`].
    pub fn load(path: &Path) -> Result<Self, RecognitionError> {
        Self::from_bytes(&persist::load(path)?).map_err(|e| e.in_file(path))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::features::VocabularyParams;

    /// `n` frames of 64x48: a bright 6x16 figure on a gradient that slides right ("slide") or
    /// bobs up and down ("bob").
    fn figure(action: &str, n: usize) -> Vec<u8> {
        let (w, h) = (64, 48);
        let mut data = Vec::with_capacity(w * h * n);
        for t in 0..n {
            let (x0, y0) = match action {
                "slide" => (8 + t % 40, 16),
                _ => (28, 10 + (t % 8).abs_diff(4) * 3),
            };
            for y in 0..h {
                for x in 0..w {
                    let inside = (x0..x0 + 6).contains(&x) && (y0..y0 + 16).contains(&y);
                    data.push(if inside { 235 } else { (30 + x + y) as u8 });
                }
            }
        }
        data
    }

    /// Gray videos of `clips` (64 x 48) and their whole-clip labels (slide, then bob).
    fn labelled(clips: &[Vec<u8>]) -> (Vec<GrayVideo<'_>>, Vec<Vec<Option<String>>>) {
        let videos: Vec<GrayVideo<'_>> = clips
            .iter()
            .map(|d| GrayVideo::new(d, 64, 48).unwrap())
            .collect();
        let labels = ["slide", "bob"]
            .iter()
            .zip(&videos)
            .map(|(a, v)| vec![Some(a.to_string()); v.len()])
            .collect();
        (videos, labels)
    }

    /// A vocabulary of branching 3 and the given depth (quick to train).
    fn small_vocabulary(depth: usize) -> VocabularyParams {
        VocabularyParams {
            branching: 3,
            depth,
            ..VocabularyParams::default()
        }
    }

    #[test]
    fn person_settings_are_saved_and_version_1_files_load_without_them() {
        let clips = [figure("slide", 40), figure("bob", 40)];
        let (videos, labels) = labelled(&clips);
        let params = RecognizerParams {
            person: Some(PersonParams {
                size: 32,
                ..PersonParams::default()
            }),
            vocabulary: small_vocabulary(1),
            ..RecognizerParams::default()
        };
        let model = ActionRecognizer::train(&videos, &labels, &params, &Progress::new()).unwrap();
        assert_eq!(model.person(), params.person.as_ref());
        let back = ActionRecognizer::from_bytes(&model.to_bytes()).unwrap();
        assert_eq!(back, model);
        assert_eq!(
            back.predict(&videos[1]).unwrap(),
            model.predict(&videos[1]).unwrap()
        );
        // A version-1 file holds the model alone: it loads with the whole-frame features.
        let old = persist::encode("action-recognizer", 1, &model);
        let loaded = ActionRecognizer::from_bytes(&old).unwrap();
        assert_eq!(loaded.person(), None);
        assert_eq!(loaded.labels, model.labels);
    }

    /// Issue 18: a saved model with bytes changed and its checksum made right again either
    /// is refused or predicts without a panic.
    #[test]
    fn crafted_models_are_refused_or_predict_without_panicking() {
        let clips = [figure("slide", 30), figure("bob", 30)];
        let (videos, labels) = labelled(&clips);
        let params = RecognizerParams {
            vocabulary: small_vocabulary(2),
            ..RecognizerParams::default()
        };
        let model = ActionRecognizer::train(&videos, &labels, &params, &Progress::new()).unwrap();
        let bytes = model.to_bytes();
        let kind = "action-recognizer";
        let start = crate::container::MAGIC.len() + 1 + kind.len() + 8;
        let mut rng = crate::rng::SplitMix64::new(7);
        let (mut loaded, mut refused) = (0, 0);
        for _ in 0..300 {
            let mut payload = bytes[start..].to_vec();
            for _ in 0..1 + rng.below(3) {
                let at = rng.below(payload.len());
                payload[at] = rng.next_u64() as u8;
            }
            let crafted = crate::container::seal(kind, RECOGNIZER_VERSION, &payload);
            let Ok(m) = ActionRecognizer::from_bytes(&crafted) else {
                refused += 1;
                continue;
            };
            loaded += 1;
            let run = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                let _ = m.predict(&videos[0]);
            }));
            assert!(
                run.is_ok(),
                "a crafted model that loaded panicked in predict"
            );
        }
        assert!(
            loaded > 0 && refused > 0,
            "loaded {loaded}, refused {refused}"
        );
    }

    #[test]
    fn subsample_is_even_and_complete_when_small() {
        assert_eq!(even_subsample(3, 5), vec![0, 1, 2]);
        assert_eq!(even_subsample(10, 5), vec![0, 2, 4, 6, 8]);
    }
}
