//! The behaviour model: which action follows which, and for how long, learned from per-frame
//! action labels (thesis §4.4), seeing through a recogniser's frame errors.
//!
//! Hidden states are actions; observations are recognised frame labels. The model is an
//! explicit-duration HSMM ([`Hsmm`]): each action has its own non-parametric distribution of
//! segment lengths (frames), learned by EM with the start probabilities and the action-to-action
//! transitions (zero diagonal: what follows a segment). Emissions are fixed: with a confusion
//! matrix `{true: {observed: p}}` (measured on held-out frames) they are its rows, floored at
//! [`EMISSION_FLOOR`] so that a confusion never seen in the held-out frames is unlikely rather
//! than impossible; without one (the plain model) every label is taken as the truth, so the
//! model is the counted label changes and the run lengths.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::error::{invalid, BehaviourError};
use super::hsmm::{survival, viterbi, Hsmm, HsmmFitOptions, LogParams};
use super::persist::{exact, plain, quote_numbers, Count, Exact, Textual};
use super::prob::{categorical, normalize};
use super::readings::Readings;
use crate::rng::SplitMix64;

/// The `format` field of a saved model.
pub const FORMAT: &str = "augmg.behaviour";
/// The version of the saved format this code writes and reads.
pub const FORMAT_VERSION: u32 = 1;
/// Smallest emission probability: confusion entries are raised to it (rows renormalised).
pub const EMISSION_FLOOR: f64 = 1e-6;
/// Probability given, when decoding, to what the model holds impossible (transitions never
/// seen, lengths beyond the learned ones), so that every label sequence has a decoding.
pub const DECODE_FLOOR: f64 = 1e-12;

/// A confusion matrix: `{true action: {observed label: probability (or count)}}`.
pub type ConfusionRates = BTreeMap<String, BTreeMap<String, f64>>;

/// How a recogniser reads whole segments (see [`Readings`]): `segments` is `{true action:
/// {action read: p}}`, `frames` is `{action read: {observed label: p}}` (rows normalised and
/// floored like a confusion matrix).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SegmentReadings {
    pub segments: ConfusionRates,
    pub frames: ConfusionRates,
}

/// What the observed labels say about the actions.
#[derive(Clone, Copy)]
enum Evidence<'a> {
    /// Every label is the truth.
    Truth,
    /// Independent frame errors.
    Frames(&'a ConfusionRates),
    /// Whole-segment readings, then frame errors.
    Segments(&'a SegmentReadings),
}

impl<'a> Evidence<'a> {
    /// The matrix whose rows name the actions and whose columns are observed labels.
    fn rows(self) -> Option<&'a ConfusionRates> {
        match self {
            Evidence::Truth => None,
            Evidence::Frames(c) => Some(c),
            Evidence::Segments(r) => Some(&r.frames),
        }
    }
}

/// Default shortest action segment of [`FitOptions::min_seconds`], in seconds.
pub const DEFAULT_MIN_SECONDS: f64 = 0.5;

/// Settings of [`BehaviourModel::fit`].
#[derive(Clone, Debug, PartialEq)]
pub struct FitOptions {
    /// Frames per second of the labels (durations are kept in frames).
    pub fps: f64,
    /// Longest segment considered at the start of EM, in seconds (raised to the longest run of
    /// one label in the data, capped at the longest sequence).
    pub max_seconds: f64,
    /// Shortest segment an action may have, in seconds (at least one frame). Runs of a label
    /// shorter than this can only be recognition errors, so EM explains them by the emissions
    /// instead of learning them as short actions. Segments cut by the ends of a sequence may
    /// be shorter. Ignored by the plain model (without a confusion matrix every run is real).
    pub min_seconds: f64,
    /// EM iteration limit.
    pub max_iter: usize,
    /// EM stops when the log-likelihood gains less than `tol * |log-likelihood|`.
    pub tol: f64,
    /// The actions in matrix order; `None`: sorted names (of the data, or the confusion rows).
    pub labels: Option<Vec<String>>,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            fps: crate::WORKING_FPS,
            max_seconds: 10.0,
            min_seconds: DEFAULT_MIN_SECONDS,
            max_iter: 300,
            tol: 1e-6,
            labels: None,
        }
    }
}

/// How a fit went.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FitSummary {
    /// Number of training sequences.
    pub sequences: usize,
    /// Number of training frames.
    pub frames: usize,
    /// EM iterations run.
    pub iterations: usize,
    /// Whether EM met its tolerance.
    pub converged: bool,
    /// Log-likelihood before each M-step.
    pub history: Vec<f64>,
}

/// Action-level behaviour: start, transitions, durations and (fixed) emissions.
#[derive(Clone, Debug, PartialEq)]
pub struct BehaviourModel {
    labels: Vec<String>,
    observed: Vec<String>,
    fps: f64,
    plain: bool,
    hsmm: Hsmm,
    readings: Option<Readings>,
    summary: FitSummary,
}

#[derive(Serialize, Deserialize)]
struct SavedReadings {
    segments: Vec<Vec<Exact>>,
    frames: Vec<Vec<Exact>>,
}

#[derive(Serialize, Deserialize)]
struct Saved {
    format: String,
    version: Count,
    fps: Exact,
    plain: bool,
    labels: Vec<String>,
    observed: Vec<String>,
    start: Vec<Exact>,
    transitions: Vec<Vec<Exact>>,
    durations: Vec<Vec<Exact>>,
    emissions: Vec<Vec<Exact>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    readings: Option<SavedReadings>,
    fit: SavedFit,
}

#[derive(Serialize, Deserialize)]
struct SavedFit {
    sequences: Count,
    frames: Count,
    iterations: Count,
    converged: bool,
    history: Vec<Exact>,
}

/// The longest run of one value in a sequence.
fn longest_run<T: PartialEq>(seq: &[T]) -> usize {
    let (mut best, mut run) = (0, 0);
    for (i, x) in seq.iter().enumerate() {
        run = if i > 0 && seq[i - 1] == *x {
            run + 1
        } else {
            1
        };
        best = best.max(run);
    }
    best
}

/// Emission rows from a confusion matrix over `labels` (hidden) and `observed` (columns).
fn confusion_rows(
    confusion: &ConfusionRates,
    labels: &[String],
    observed: &[String],
) -> Result<Vec<f64>, BehaviourError> {
    let m = observed.len();
    let mut emit = vec![0.0; labels.len() * m];
    for (i, label) in labels.iter().enumerate() {
        let row = confusion
            .get(label)
            .ok_or_else(|| invalid(format!("confusion matrix has no row for action {label:?}")))?;
        let out = &mut emit[i * m..(i + 1) * m];
        for (name, &p) in row {
            if !p.is_finite() || p < 0.0 {
                return Err(invalid(format!(
                    "confusion matrix: entry {label:?} -> {name:?} is {p} (must be finite and >= 0)"
                )));
            }
            let k = observed
                .iter()
                .position(|o| o == name)
                .expect("observed holds every column");
            out[k] += p;
        }
        if normalize(out) <= 0.0 {
            return Err(invalid(format!(
                "confusion matrix: row {label:?} sums to 0"
            )));
        }
        out.iter_mut().for_each(|v| *v = v.max(EMISSION_FLOOR));
        normalize(out);
    }
    Ok(emit)
}

impl BehaviourModel {
    /// Learns the model from sequences of per-frame action labels.
    ///
    /// `confusion` (`{true: {observed: p}}`) gives the recogniser's emission probabilities;
    /// its rows are normalised (so counts are accepted) and floored at [`EMISSION_FLOOR`]. With
    /// `None` the labels are taken as the truth. Errors: no sequences, an empty sequence, a
    /// label that is not an action (or a confusion column), fewer than two actions, a confusion
    /// row that is missing, negative or sums to zero, a bad `fps`.
    pub fn fit<S: AsRef<str>>(
        sequences: &[Vec<S>],
        confusion: Option<&ConfusionRates>,
        options: &FitOptions,
    ) -> Result<Self, BehaviourError> {
        let evidence = confusion.map_or(Evidence::Truth, Evidence::Frames);
        Self::fit_evidence(sequences, evidence, options)
    }

    /// Learns the model from labels whose errors come in runs: each segment is read whole as
    /// some action first (`readings.segments`), then its frames are labelled
    /// (`readings.frames`); see [`Readings`]. Shortest durations as with a confusion matrix.
    /// Errors as [`Self::fit`], and a segment reading that is not an action.
    pub fn fit_with_readings<S: AsRef<str>>(
        sequences: &[Vec<S>],
        readings: &SegmentReadings,
        options: &FitOptions,
    ) -> Result<Self, BehaviourError> {
        Self::fit_evidence(sequences, Evidence::Segments(readings), options)
    }

    fn fit_evidence<S: AsRef<str>>(
        sequences: &[Vec<S>],
        evidence: Evidence<'_>,
        options: &FitOptions,
    ) -> Result<Self, BehaviourError> {
        let confusion = evidence.rows();
        if !(options.fps.is_finite() && options.fps > 0.0) {
            return Err(invalid(format!("fps must be > 0, not {}", options.fps)));
        }
        if !(options.max_seconds.is_finite() && options.max_seconds > 0.0) {
            return Err(invalid(format!(
                "max_seconds must be > 0, not {}",
                options.max_seconds
            )));
        }
        if !(options.min_seconds.is_finite() && options.min_seconds >= 0.0) {
            return Err(invalid(format!(
                "min_seconds must be >= 0, not {}",
                options.min_seconds
            )));
        }
        if options.min_seconds > options.max_seconds {
            return Err(invalid(format!(
                "min_seconds ({}) is above max_seconds ({})",
                options.min_seconds, options.max_seconds
            )));
        }
        if sequences.is_empty() {
            return Err(invalid("no label sequences"));
        }
        if let Some(k) = sequences.iter().position(|s| s.is_empty()) {
            return Err(invalid(format!("label sequence {k} is empty")));
        }
        let seen: BTreeSet<&str> = sequences.iter().flatten().map(|s| s.as_ref()).collect();
        let labels: Vec<String> = match (&options.labels, confusion) {
            (Some(given), _) => {
                let set: BTreeSet<&str> = given.iter().map(|s| s.as_str()).collect();
                if set.len() != given.len() {
                    return Err(invalid("labels: an action is named twice"));
                }
                if let Some(c) = confusion {
                    if let Some(extra) = c.keys().find(|k| !set.contains(k.as_str())) {
                        return Err(invalid(format!(
                            "confusion row {extra:?} is not one of the labels"
                        )));
                    }
                }
                given.clone()
            }
            (None, Some(c)) => c.keys().cloned().collect(),
            (None, None) => seen.iter().map(|s| s.to_string()).collect(),
        };
        if labels.len() < 2 {
            return Err(invalid(format!(
                "a behaviour model needs at least two actions, got {labels:?}"
            )));
        }
        let mut observed = labels.clone();
        if let Some(c) = confusion {
            let extra: BTreeSet<&String> = c
                .values()
                .flat_map(|r| r.keys())
                .filter(|k| !labels.contains(k))
                .collect();
            observed.extend(extra.into_iter().cloned());
        }
        let index: BTreeMap<&str, usize> = observed
            .iter()
            .enumerate()
            .map(|(i, s)| (s.as_str(), i))
            .collect();
        let mut data: Vec<Vec<usize>> = Vec::with_capacity(sequences.len());
        for (k, seq) in sequences.iter().enumerate() {
            let mut out = Vec::with_capacity(seq.len());
            for (t, s) in seq.iter().enumerate() {
                let s = s.as_ref();
                match index.get(s) {
                    Some(&i) => out.push(i),
                    None => {
                        let what = if confusion.is_some() {
                            "neither an action nor an observed label of the confusion matrix"
                        } else {
                            "not one of the labels"
                        };
                        return Err(invalid(format!(
                            "label sequence {k}, frame {t}: unknown label {s:?} ({what}: {observed:?})"
                        )));
                    }
                }
            }
            data.push(out);
        }
        let n = labels.len();
        let m = observed.len();
        let emit = match confusion {
            Some(c) => confusion_rows(c, &labels, &observed)?,
            None => {
                let mut e = vec![0.0; n * m];
                (0..n).for_each(|i| e[i * m + i] = 1.0);
                e
            }
        };
        let readings = match evidence {
            Evidence::Segments(r) => {
                if let Some((row, col)) = r
                    .segments
                    .iter()
                    .flat_map(|(a, row)| row.keys().map(move |c| (a, c)))
                    .find(|(_, c)| !labels.contains(c))
                {
                    return Err(invalid(format!(
                        "segment readings: {row:?} is read as {col:?}, which is not an action"
                    )));
                }
                let segment = confusion_rows(&r.segments, &labels, &labels)?;
                Some(Readings::new(n, m, segment, emit.clone()))
            }
            _ => None,
        };
        let emit = readings.as_ref().map_or(emit, Readings::marginal);
        let longest_seq = data.iter().map(|s| s.len()).max().unwrap_or(1);
        let longest = data.iter().map(|s| longest_run(s)).max().unwrap_or(1);
        let horizon = (options.max_seconds * options.fps).ceil() as usize;
        let dmax = horizon.max(longest).min(longest_seq).max(1);
        let dmin = match confusion {
            Some(_) => ((options.min_seconds * options.fps).round() as usize).clamp(1, dmax),
            None => 1,
        };
        let start = vec![1.0 / n as f64; n];
        let mut trans = vec![1.0 / (n - 1) as f64; n * n];
        (0..n).for_each(|i| trans[i * n + i] = 0.0);
        let flat = 1.0 / (dmax - dmin + 1) as f64;
        let durations = vec![
            (1..=dmax)
                .map(|d| if d < dmin { 0.0 } else { flat })
                .collect();
            n
        ];
        let init = Hsmm::new(start, trans, emit, m, durations)?;
        let em = HsmmFitOptions {
            max_iter: options.max_iter,
            tol: options.tol,
        };
        let fit = match &readings {
            Some(r) => r.fit(&init, &data, &em)?,
            None => init.fit(&data, &em)?,
        };
        let summary = FitSummary {
            sequences: data.len(),
            frames: data.iter().map(|s| s.len()).sum(),
            iterations: fit.history.len(),
            converged: fit.converged,
            history: fit.history,
        };
        Ok(BehaviourModel {
            labels,
            observed,
            fps: options.fps,
            plain: confusion.is_none(),
            hsmm: fit.model,
            readings,
            summary,
        })
    }

    /// Action names in matrix order.
    pub fn labels(&self) -> &[String] {
        &self.labels
    }

    /// Observation labels (the actions first, then any extra confusion columns).
    pub fn observed(&self) -> &[String] {
        &self.observed
    }

    /// Frames per second of the training labels.
    pub fn fps(&self) -> f64 {
        self.fps
    }

    /// Whether the model was fitted without a confusion matrix (labels taken as the truth).
    pub fn is_plain(&self) -> bool {
        self.plain
    }

    /// The underlying HSMM.
    pub fn hsmm(&self) -> &Hsmm {
        &self.hsmm
    }

    /// How the fit went.
    pub fn summary(&self) -> &FitSummary {
        &self.summary
    }

    /// Start probabilities of the actions.
    pub fn start_probabilities(&self) -> &[f64] {
        self.hsmm.start()
    }

    /// Per-action duration distributions: `[a][d - 1] = P(a segment of a lasts d frames)`.
    pub fn durations(&self) -> &[Vec<f64>] {
        self.hsmm.durations()
    }

    /// Mean segment length of each action, in frames.
    pub fn mean_durations(&self) -> Vec<f64> {
        self.durations()
            .iter()
            .map(|p| p.iter().enumerate().map(|(d, v)| (d + 1) as f64 * v).sum())
            .collect()
    }

    /// Action-to-action transition probabilities (A x A row-major, zero diagonal). An action
    /// never followed by another in the training data gets the start probabilities of the other
    /// actions (or, if those are zero, a uniform row), so every row sums to 1.
    pub fn transition_matrix(&self) -> Vec<f64> {
        let n = self.labels.len();
        let mut out = self.hsmm.transitions().to_vec();
        for i in 0..n {
            let row = &mut out[i * n..(i + 1) * n];
            if row.iter().sum::<f64>() > 0.0 {
                continue;
            }
            row.copy_from_slice(self.hsmm.start());
            row[i] = 0.0;
            if normalize(row) <= 0.0 {
                row.fill(1.0 / (n - 1) as f64);
                row[i] = 0.0;
            }
        }
        out
    }

    /// Index of an action name.
    pub fn action_index(&self, name: &str) -> Result<usize, BehaviourError> {
        self.labels.iter().position(|l| l == name).ok_or_else(|| {
            invalid(format!(
                "unknown action {name:?} (actions: {:?})",
                self.labels
            ))
        })
    }

    /// Samples `seconds` of behaviour as `(action, frames)` segments: the first action is
    /// `start` (or drawn from the start probabilities), each segment's length from its action's
    /// duration distribution, the next action from the transition matrix; the last segment is
    /// cut to fit. Same seed, same segments.
    pub fn sample(
        &self,
        start: Option<&str>,
        seconds: f64,
        seed: u64,
    ) -> Result<Vec<(String, usize)>, BehaviourError> {
        if !(seconds.is_finite() && seconds >= 0.0) {
            return Err(invalid(format!("seconds must be >= 0, not {seconds}")));
        }
        let total = (seconds * self.fps).round() as usize;
        let mut rng = SplitMix64::new(seed);
        let n = self.labels.len();
        let trans = self.transition_matrix();
        let mut state = match start {
            Some(name) => self.action_index(name)?,
            None => categorical(self.hsmm.start(), &mut rng).unwrap_or(0),
        };
        let mut out = Vec::new();
        let mut left = total;
        while left > 0 {
            let d = categorical(&self.durations()[state], &mut rng).unwrap_or(0) + 1;
            let d = d.min(left);
            out.push((self.labels[state].clone(), d));
            left -= d;
            if left == 0 {
                break;
            }
            state = categorical(&trans[state * n..(state + 1) * n], &mut rng).unwrap_or(state);
        }
        Ok(out)
    }

    fn encode<S: AsRef<str>>(
        &self,
        labels: &[S],
        index: usize,
    ) -> Result<Vec<usize>, BehaviourError> {
        labels
            .iter()
            .enumerate()
            .map(|(t, s)| {
                let s = s.as_ref();
                self.observed.iter().position(|o| o == s).ok_or_else(|| {
                    invalid(format!(
                        "label sequence {index}, frame {t}: unknown label {s:?} (known: {:?})",
                        self.observed
                    ))
                })
            })
            .collect()
    }

    /// The most likely action of every frame (semi-Markov Viterbi). Decoding never fails on
    /// known labels: zero probabilities count as [`DECODE_FLOOR`] and lengths up to the
    /// longest run of the input are allowed, so such paths are taken only when nothing the
    /// model allows explains the labels.
    pub fn decode<S: AsRef<str>>(&self, labels: &[S]) -> Result<Vec<String>, BehaviourError> {
        let obs = self.encode(labels, 0)?;
        if obs.is_empty() {
            return Ok(Vec::new());
        }
        let model = self.inference_model();
        let nx = model.n_states();
        // States per action: 1, or n readings (state a * n + r).
        let per = nx / self.labels.len();
        let floor = |v: f64| v.max(DECODE_FLOOR).ln();
        let dmax = model
            .durations()
            .iter()
            .map(|d| d.len())
            .max()
            .unwrap_or(1)
            .max(longest_run(&obs));
        let mut trans: Vec<f64> = model.transitions().iter().map(|&v| floor(v)).collect();
        for i in 0..nx {
            for j in (i / per) * per..(i / per + 1) * per {
                trans[i * nx + j] = f64::NEG_INFINITY; // an action never follows itself
            }
        }
        let mut dur = Vec::with_capacity(nx);
        let mut surv = Vec::with_capacity(nx);
        for p in model.durations() {
            let mut q = p.clone();
            q.resize(dmax, 0.0);
            let s = survival(&q);
            dur.push(q.iter().map(|&v| floor(v)).collect());
            surv.push(s.iter().map(|&v| floor(v)).collect());
        }
        let params = LogParams {
            start: model.start().iter().map(|&v| floor(v)).collect(),
            trans,
            emit: model.emissions().iter().map(|&v| floor(v)).collect(),
            dur,
            surv,
        };
        let (_, path) = viterbi(&params, nx, self.observed.len(), &obs)
            .ok_or_else(|| BehaviourError::Impossible("no decoding (internal error)".into()))?;
        Ok(path
            .into_iter()
            .map(|s| self.labels[s / per].clone())
            .collect())
    }

    /// The HSMM inference runs on: the action-level one, or its (action, reading) expansion.
    fn inference_model(&self) -> std::borrow::Cow<'_, Hsmm> {
        match &self.readings {
            Some(r) => std::borrow::Cow::Owned(r.expand(&self.hsmm)),
            None => std::borrow::Cow::Borrowed(&self.hsmm),
        }
    }

    /// The segment readings the model was fitted with (None: frame errors only, or none).
    pub fn readings(&self) -> Option<&Readings> {
        self.readings.as_ref()
    }

    /// Total log-likelihood of label sequences under the model (`-inf` if one is impossible).
    pub fn log_likelihood<S: AsRef<str>>(
        &self,
        sequences: &[Vec<S>],
    ) -> Result<f64, BehaviourError> {
        let data = sequences
            .iter()
            .enumerate()
            .map(|(k, s)| {
                if s.is_empty() {
                    Err(invalid(format!("label sequence {k} is empty")))
                } else {
                    self.encode(s, k)
                }
            })
            .collect::<Result<Vec<_>, _>>()?;
        self.inference_model().log_likelihood(&data)
    }

    /// The model as versioned JSON (numbers read back bit for bit by [`Self::from_json`]).
    pub fn to_json(&self) -> String {
        let n = self.labels.len();
        let m = self.observed.len();
        let rows = |v: &[f64], w: usize| v.chunks(w).map(exact).collect::<Vec<_>>();
        let s = &self.summary;
        let saved = Saved {
            format: FORMAT.into(),
            version: Textual(u64::from(FORMAT_VERSION)),
            fps: Textual(self.fps),
            plain: self.plain,
            labels: self.labels.clone(),
            observed: self.observed.clone(),
            start: exact(self.hsmm.start()),
            transitions: rows(self.hsmm.transitions(), n),
            durations: self.hsmm.durations().iter().map(|d| exact(d)).collect(),
            emissions: rows(self.hsmm.emissions(), m),
            readings: self.readings.as_ref().map(|r| SavedReadings {
                segments: rows(r.segment(), n),
                frames: rows(r.frame(), m),
            }),
            fit: SavedFit {
                sequences: Textual(s.sequences as u64),
                frames: Textual(s.frames as u64),
                iterations: Textual(s.iterations as u64),
                converged: s.converged,
                history: exact(&s.history),
            },
        };
        serde_json::to_string(&saved).expect("a behaviour model serialises")
    }

    /// Reads a model written by [`BehaviourModel::to_json`]; checks its format and version.
    pub fn from_json(text: &str) -> Result<Self, BehaviourError> {
        let value: serde_json::Value = serde_json::from_str(text)
            .map_err(|e| BehaviourError::Format(format!("not JSON: {e}")))?;
        let format = value.get("format").and_then(|v| v.as_str()).unwrap_or("");
        if format != FORMAT {
            return Err(BehaviourError::Format(format!(
                "format is {format:?}, not {FORMAT:?}"
            )));
        }
        let version = value.get("version").and_then(|v| v.as_u64()).unwrap_or(0);
        if version != u64::from(FORMAT_VERSION) {
            return Err(BehaviourError::Format(format!(
                "version {version} (this build reads version {FORMAT_VERSION})"
            )));
        }
        let s: Saved = serde_json::from_str(&quote_numbers(text))
            .map_err(|e| BehaviourError::Format(e.to_string()))?;
        let n = s.labels.len();
        let m = s.observed.len();
        if n < 2 || m < n || s.observed[..n] != s.labels[..] {
            return Err(BehaviourError::Format(
                "labels and observed labels do not match".into(),
            ));
        }
        let fps = s.fps.0;
        if !(fps.is_finite() && fps > 0.0) {
            return Err(BehaviourError::Format(format!("fps is {fps}")));
        }
        if s.transitions.iter().any(|r| r.len() != n) || s.emissions.iter().any(|r| r.len() != m) {
            return Err(BehaviourError::Format(
                "matrix rows of the wrong length".into(),
            ));
        }
        let flat = |rows: &[Vec<Exact>]| rows.iter().flat_map(|r| plain(r)).collect::<Vec<f64>>();
        let hsmm = Hsmm::new(
            plain(&s.start),
            flat(&s.transitions),
            flat(&s.emissions),
            m,
            s.durations.iter().map(|d| plain(d)).collect(),
        )
        .map_err(|e| BehaviourError::Format(e.to_string()))?;
        if hsmm.n_states() != n {
            return Err(BehaviourError::Format(
                "start probabilities of the wrong length".into(),
            ));
        }
        let readings = match &s.readings {
            None => None,
            Some(r) => {
                let shape_ok = r.segments.len() == n
                    && r.segments.iter().all(|row| row.len() == n)
                    && r.frames.len() == n
                    && r.frames.iter().all(|row| row.len() == m);
                if !shape_ok {
                    return Err(BehaviourError::Format(
                        "segment readings of the wrong shape".into(),
                    ));
                }
                Some(Readings::new(n, m, flat(&r.segments), flat(&r.frames)))
            }
        };
        let summary = FitSummary {
            sequences: s.fit.sequences.0 as usize,
            frames: s.fit.frames.0 as usize,
            iterations: s.fit.iterations.0 as usize,
            converged: s.fit.converged,
            history: plain(&s.fit.history),
        };
        Ok(BehaviourModel {
            labels: s.labels,
            observed: s.observed,
            fps,
            plain: s.plain,
            hsmm,
            readings,
            summary,
        })
    }

    /// Writes the model as JSON.
    pub fn save(&self, path: &Path) -> Result<(), BehaviourError> {
        std::fs::write(path, self.to_json()).map_err(|source| BehaviourError::Io {
            path: path.display().to_string(),
            source,
        })
    }

    /// Reads a model saved with [`BehaviourModel::save`].
    pub fn load(path: &Path) -> Result<Self, BehaviourError> {
        let text = crate::files::read_text(path, crate::files::BEHAVIOUR).map_err(|source| {
            BehaviourError::Io {
                path: path.display().to_string(),
                source,
            }
        })?;
        Self::from_json(&text)
    }
}
