//! Every setting of the recogniser; defaults are the thesis's values where it gives one.

use crate::features::{ExtractParams, GroupingParams, VocabularyParams, DEFAULT_HISTOGRAM_WINDOW};
use crate::learn::{Components, SvmParams, DEFAULT_SMOOTHING_WINDOW};

/// Settings of the whole pipeline.
#[derive(Debug, Clone, PartialEq)]
pub struct RecognizerParams {
    /// Frame rate the videos were decoded at (thesis: 20); kept so predictions decode alike.
    pub fps: f64,
    /// Silhouettes, flow, salient points (10 per frame) and 3D SIFT descriptors.
    pub extract: ExtractParams,
    /// The hierarchical k-means vocabulary (10 x 10 x 10 = 1000 words).
    pub vocabulary: VocabularyParams,
    /// At most this many descriptors (an even subsample of all of them) train the vocabulary.
    pub vocabulary_sample: usize,
    /// Word histograms count frames n - w ..= n + w (thesis: 2).
    pub histogram_window: usize,
    /// Word co-occurrence grouping; `None` skips the grouping histogram.
    pub grouping: Option<GroupingParams>,
    /// Principal components kept.
    pub pca: Components,
    /// The RBF SVMs (one-vs-all, one-vs-one tie-break by default).
    pub svm: SvmParams,
    /// At most this many labelled frames (an even subsample, all classes kept) train the SVMs.
    pub svm_sample: usize,
    /// Majority-vote window over the predicted labels (thesis: 6 frames).
    pub smoothing_window: usize,
}

impl Default for RecognizerParams {
    fn default() -> Self {
        Self {
            fps: 20.0,
            extract: ExtractParams::default(),
            vocabulary: VocabularyParams::default(),
            vocabulary_sample: 60_000,
            histogram_window: DEFAULT_HISTOGRAM_WINDOW,
            grouping: Some(GroupingParams::default()),
            pca: Components::default(),
            svm: SvmParams::default(),
            svm_sample: 20_000,
            smoothing_window: DEFAULT_SMOOTHING_WINDOW,
        }
    }
}
