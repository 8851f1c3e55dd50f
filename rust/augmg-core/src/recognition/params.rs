//! Every setting of the recogniser; defaults are the thesis's values where it gives one.

use crate::features::{
    Appearance, Difference, ExtractParams, GroupingParams, PersonParams, VocabularyParams,
    DEFAULT_HISTOGRAM_WINDOW,
};
use crate::learn::{Components, Gamma, Strategy, SvmParams, DEFAULT_SMOOTHING_WINDOW};

/// Settings of the whole pipeline.
#[derive(Debug, Clone, PartialEq)]
pub struct RecognizerParams {
    /// Frame rate the videos were decoded at (thesis: 20); kept so predictions decode alike.
    pub fps: f64,
    /// Features on the person-centred view of each video; `None`: on the whole frame (thesis).
    pub person: Option<PersonParams>,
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
            fps: crate::WORKING_FPS,
            person: None,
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

/// A setting's value given by name (a Python keyword, a config entry).
#[derive(Debug, Clone, PartialEq)]
pub enum SettingValue {
    /// An integer (also accepted where a float is expected).
    Int(i64),
    /// A float.
    Float(f64),
    /// A name such as `"central"` or `"scale"`.
    Text(String),
    /// No value (`None`): turns an optional stage off.
    Absent,
}

/// Why a setting by name was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SettingError {
    /// No setting has this name.
    #[error("unknown recogniser setting {name:?}; known: {}", known.join(", "))]
    Unknown {
        name: String,
        known: &'static [&'static str],
    },
    /// The value has the wrong kind (text for a number, a negative count, ...).
    #[error("setting {name:?}: expected {expected}")]
    WrongType {
        name: String,
        expected: &'static str,
    },
    /// The value has the right kind but is not one of the accepted ones.
    #[error("{0}")]
    Invalid(String),
}

/// Settings set by name from a table of names (the recognisers' parameters).
pub trait Settings {
    /// The names [`Settings::set`] accepts, in the order [`Settings::set_all`] applies them.
    const SETTINGS: &'static [&'static str];

    /// Sets one setting by its name in [`Settings::SETTINGS`].
    fn set(&mut self, name: &str, value: SettingValue) -> Result<(), SettingError>;

    /// Sets several settings by name, in the order of [`Settings::SETTINGS`] whatever order
    /// they come in.
    fn set_all(
        &mut self,
        settings: impl IntoIterator<Item = (String, SettingValue)>,
    ) -> Result<(), SettingError> {
        let rank = |name: &str| Self::SETTINGS.iter().position(|s| *s == name);
        let mut all: Vec<(String, SettingValue)> = settings.into_iter().collect();
        // Unknown names last, for `set` to refuse.
        all.sort_by_key(|(name, _)| rank(name).unwrap_or(usize::MAX));
        all.into_iter()
            .try_for_each(|(name, value)| self.set(&name, value))
    }
}

impl Settings for RecognizerParams {
    /// The settings `set` accepts by name, in the order `set_all` applies them: `person`
    /// before the `person_*` settings that refine it (see `python/augmg/recognition.py`
    /// for their meaning).
    const SETTINGS: &'static [&'static str] = &[
        "fps",
        "person",
        "person_size",
        "person_margin",
        "person_threshold",
        "points",
        "min_distance",
        "min_magnitude",
        "silhouette_threshold",
        "difference",
        "flow_levels",
        "flow_window",
        "sift_radius",
        "sift_grid",
        "branching",
        "depth",
        "kmeans_iter",
        "seed",
        "vocabulary_sample",
        "histogram_window",
        "grouping_threshold",
        "pca",
        "svm_c",
        "svm_gamma",
        "svm_strategy",
        "svm_sample",
        "smoothing_window",
    ];

    fn set(&mut self, name: &str, value: SettingValue) -> Result<(), SettingError> {
        let v = Setting { name, value };
        match name {
            "fps" => self.fps = v.rate()?,
            "person" => {
                self.person = match v.value {
                    SettingValue::Absent => None,
                    _ => Some(PersonParams {
                        appearance: Appearance::parse(v.text()?).map_err(SettingError::Invalid)?,
                        ..self.person.take().unwrap_or_default()
                    }),
                }
            }
            "person_size" => self.person_mut(name)?.size = v.count()?,
            "person_margin" => self.person_mut(name)?.margin = v.float()? as f32,
            "person_threshold" => self.person_mut(name)?.threshold = v.int_in::<u8>()?,
            "points" => self.extract.salient.count = v.count()?,
            "min_distance" => self.extract.salient.min_distance = v.float()? as f32,
            "min_magnitude" => self.extract.salient.min_magnitude = v.float()? as f32,
            "silhouette_threshold" => self.extract.silhouette.threshold = v.int_in::<u8>()?,
            "difference" => {
                self.extract.silhouette.difference = match v.text()? {
                    "previous" => Difference::Previous,
                    "central" => Difference::Central,
                    other => {
                        return Err(SettingError::Invalid(format!(
                            "difference {other:?}: 'previous' or 'central'"
                        )))
                    }
                }
            }
            "flow_levels" => self.extract.flow.levels = v.count()?,
            "flow_window" => self.extract.flow.window_radius = v.count()?,
            "sift_radius" => self.extract.sift.radius = v.count()?,
            "sift_grid" => self.extract.sift.grid = v.count()?,
            "branching" => self.vocabulary.branching = v.count()?,
            "depth" => self.vocabulary.depth = v.count()?,
            "kmeans_iter" => self.vocabulary.max_iter = v.count()?,
            "seed" => self.vocabulary.seed = v.int_in::<u64>()?,
            "vocabulary_sample" => self.vocabulary_sample = v.count()?,
            "histogram_window" => self.histogram_window = v.count()?,
            "grouping_threshold" => {
                self.grouping = match v.value {
                    SettingValue::Absent => None,
                    _ => Some(GroupingParams {
                        threshold: v.float()? as f32,
                    }),
                }
            }
            "pca" => {
                self.pca = match v.value {
                    SettingValue::Int(_) => Components::Count(v.count()?),
                    _ => Components::Variance(v.float()?),
                }
            }
            "svm_c" | "svm_gamma" | "svm_strategy" => set_svm(&mut self.svm, &v)?,
            "svm_sample" => self.svm_sample = v.count()?,
            "smoothing_window" => self.smoothing_window = v.count()?,
            _ => {
                return Err(SettingError::Unknown {
                    name: name.to_string(),
                    known: Self::SETTINGS,
                })
            }
        }
        Ok(())
    }
}

impl RecognizerParams {
    /// The person-view settings, for a setting that refines them (set `person` first).
    fn person_mut(&mut self, name: &str) -> Result<&mut PersonParams, SettingError> {
        self.person.as_mut().ok_or_else(|| {
            SettingError::Invalid(format!(
                "{name} refines the person-centred view: set person='silhouette' or 'masked' first"
            ))
        })
    }
}

/// Sets `svm_c`, `svm_gamma` or `svm_strategy` (the caller matched the name).
pub(super) fn set_svm(svm: &mut SvmParams, v: &Setting<'_>) -> Result<(), SettingError> {
    match v.name {
        "svm_c" => svm.c = v.float()?,
        "svm_gamma" => {
            svm.gamma = match &v.value {
                SettingValue::Text(s) => Gamma::parse(s).map_err(SettingError::Invalid)?,
                _ => Gamma::Value(v.float()?),
            }
        }
        _ => svm.strategy = Strategy::parse(v.text()?).map_err(SettingError::Invalid)?,
    }
    Ok(())
}

/// A named value being read as one kind.
pub(super) struct Setting<'a> {
    pub(super) name: &'a str,
    pub(super) value: SettingValue,
}

impl Setting<'_> {
    pub(super) fn wrong(&self, expected: &'static str) -> SettingError {
        SettingError::WrongType {
            name: self.name.to_string(),
            expected,
        }
    }

    pub(super) fn float(&self) -> Result<f64, SettingError> {
        match self.value {
            SettingValue::Float(f) => Ok(f),
            SettingValue::Int(i) => Ok(i as f64),
            _ => Err(self.wrong("a number")),
        }
    }

    /// A frame rate: more than 0 and at most [`crate::motion::MAX_FPS`] frames per second.
    pub(super) fn rate(&self) -> Result<f64, SettingError> {
        let fps = self.float()?;
        super::error::check_rate(fps).map_err(|e| SettingError::Invalid(e.to_string()))?;
        Ok(fps)
    }

    pub(super) fn int_in<T: TryFrom<i64>>(&self) -> Result<T, SettingError> {
        match self.value {
            SettingValue::Int(i) => T::try_from(i).map_err(|_| self.wrong("an integer in range")),
            _ => Err(self.wrong("an integer")),
        }
    }

    pub(super) fn count(&self) -> Result<usize, SettingError> {
        self.int_in::<usize>()
    }

    pub(super) fn text(&self) -> Result<&str, SettingError> {
        match &self.value {
            SettingValue::Text(s) => Ok(s),
            _ => Err(self.wrong("a name")),
        }
    }
}
