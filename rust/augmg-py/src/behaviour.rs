//! Behaviour model bindings: the action-level HSMM (`BehaviourModel`) and a plain discrete
//! HMM (`Hmm`, for parity checks against `hmmlearn`).
//!
//! Work runs without the GIL; core errors become `ValueError` (`OSError` for files) and a panic a
//! `RuntimeError`.

use std::collections::BTreeMap;
use std::path::PathBuf;

use augmg_core::behaviour::{
    BehaviourModel, ConfusionRates, FitOptions, Hmm, HmmFitOptions, Learn, SegmentReadings,
};
use numpy::{PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::convert::{matrix, vector};
use crate::errors::guarded;
use crate::methods::class_methods;

fn symbols(seq: &[i64], k: usize) -> PyResult<Vec<usize>> {
    seq.iter()
        .enumerate()
        .map(|(t, &v)| {
            usize::try_from(v).map_err(|_| {
                PyValueError::new_err(format!("sequence {k}, frame {t}: symbol {v} is negative"))
            })
        })
        .collect()
}

fn flat(a: &PyReadonlyArray2<'_, f64>) -> Vec<f64> {
    a.as_array().iter().copied().collect()
}

/// A discrete HMM: scaled forward-backward, Baum-Welch, log-space Viterbi, sampling.
#[pyclass(name = "Hmm", module = "augmg._native", frozen)]
pub struct PyHmm {
    inner: Hmm,
    history: Vec<f64>,
    converged: bool,
}

#[pymethods]
impl PyHmm {
    /// A model from start (n,), transition (n, n) and emission (n, m) probabilities.
    #[new]
    fn new(
        startprob: PyReadonlyArray1<'_, f64>,
        transmat: PyReadonlyArray2<'_, f64>,
        emissionprob: PyReadonlyArray2<'_, f64>,
    ) -> PyResult<Self> {
        let n = startprob.len();
        let t = transmat.shape();
        let e = emissionprob.shape();
        if t != [n, n] || e[0] != n {
            return Err(PyValueError::new_err(format!(
                "shapes do not match: startprob ({n},), transmat {t:?}, emissionprob {e:?}"
            )));
        }
        let inner = Hmm::new(
            startprob.as_array().to_vec(),
            flat(&transmat),
            flat(&emissionprob),
            e[1],
        )
        .map_err(|err| PyValueError::new_err(err.to_string()))?;
        Ok(PyHmm {
            inner,
            history: Vec::new(),
            converged: false,
        })
    }

    /// Baum-Welch over several integer sequences from this model; returns the fitted model.
    /// `params` says what to learn ('s' start, 't' transitions, 'e' emissions), as hmmlearn;
    /// EM stops after `n_iter` iterations or when the log-likelihood gains less than `tol`.
    #[pyo3(signature = (sequences, n_iter=10, tol=1e-2, params="ste"))]
    fn fit(
        &self,
        py: Python<'_>,
        sequences: Vec<Vec<i64>>,
        n_iter: usize,
        tol: f64,
        params: &str,
    ) -> PyResult<Self> {
        let seqs = sequences
            .iter()
            .enumerate()
            .map(|(k, s)| symbols(s, k))
            .collect::<PyResult<Vec<_>>>()?;
        let options = HmmFitOptions {
            max_iter: n_iter,
            tol,
            learn: Learn {
                start: params.contains('s'),
                trans: params.contains('t'),
                emit: params.contains('e'),
            },
        };
        let model = &self.inner;
        let fit = guarded(py, || model.fit(&seqs, &options))?;
        Ok(PyHmm {
            inner: fit.model,
            history: fit.history,
            converged: fit.converged,
        })
    }

    /// Total log-likelihood of integer sequences (-inf if one is impossible).
    fn log_likelihood(&self, py: Python<'_>, sequences: Vec<Vec<i64>>) -> PyResult<f64> {
        let seqs = sequences
            .iter()
            .enumerate()
            .map(|(k, s)| symbols(s, k))
            .collect::<PyResult<Vec<_>>>()?;
        let model = &self.inner;
        guarded(py, || model.log_likelihood(&seqs))
    }

    /// Most likely state path: (joint log-probability, states (T,) int64).
    fn viterbi<'py>(
        &self,
        py: Python<'py>,
        sequence: Vec<i64>,
    ) -> PyResult<(f64, Bound<'py, PyArray1<i64>>)> {
        let obs = symbols(&sequence, 0)?;
        let model = &self.inner;
        let (score, path) = guarded(py, || model.viterbi(&obs))?;
        let path: Vec<i64> = path.into_iter().map(|s| s as i64).collect();
        Ok((score, vector(py, path)))
    }

    /// Posterior state probabilities (T, n).
    fn posteriors<'py>(
        &self,
        py: Python<'py>,
        sequence: Vec<i64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let obs = symbols(&sequence, 0)?;
        let model = &self.inner;
        let post = guarded(py, || model.posteriors(&obs))?;
        Ok(matrix(py, obs.len(), model.n_states(), post))
    }

    /// Samples `n` frames: (states (n,), symbols (n,)) int64.
    #[pyo3(signature = (n, seed=0))]
    #[allow(clippy::type_complexity)]
    fn sample<'py>(
        &self,
        py: Python<'py>,
        n: usize,
        seed: u64,
    ) -> PyResult<(Bound<'py, PyArray1<i64>>, Bound<'py, PyArray1<i64>>)> {
        let model = &self.inner;
        let (s, o) = guarded(py, || model.sample(n, seed))?;
        let conv = |v: Vec<usize>| vector(py, v.into_iter().map(|x| x as i64).collect::<Vec<_>>());
        Ok((conv(s), conv(o)))
    }

    /// Start probabilities (n,).
    #[getter]
    fn startprob<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, self.inner.start().to_vec())
    }

    /// Transition matrix (n, n).
    #[getter]
    fn transmat<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let n = self.inner.n_states();
        matrix(py, n, n, self.inner.transitions().to_vec())
    }

    /// Emission matrix (n, m).
    #[getter]
    fn emissionprob<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        matrix(
            py,
            self.inner.n_states(),
            self.inner.n_symbols(),
            self.inner.emissions().to_vec(),
        )
    }

    /// Log-likelihood before each M-step of the fit that made this model (empty if none).
    #[getter]
    fn history(&self) -> Vec<f64> {
        self.history.clone()
    }

    /// Whether that fit met its tolerance.
    #[getter]
    fn converged(&self) -> bool {
        self.converged
    }
}

/// Action-level behaviour: an explicit-duration HSMM over actions, emissions from a
/// recogniser's confusion matrix (or labels taken as the truth).
#[pyclass(name = "BehaviourModel", module = "augmg._native", frozen)]
pub struct PyBehaviourModel {
    inner: BehaviourModel,
}

class_methods! {
    impl PyBehaviourModel;
    getters(inner) {
        /// Action names in matrix order.
        labels: Vec<String> = inner.labels().to_vec();
        /// Observation labels: the actions, then any extra confusion columns.
        observed: Vec<String> = inner.observed().to_vec();
        /// Frames per second.
        fps: f64 = inner.fps();
        /// Whether the model was fitted without a confusion matrix.
        plain: bool = inner.is_plain();
        /// EM iterations run.
        iterations: usize = inner.summary().iterations;
        /// Whether EM met its tolerance.
        converged: bool = inner.summary().converged;
        /// Log-likelihood before each M-step.
        history: Vec<f64> = inner.summary().history.clone();
    }

    /// Learns from sequences of per-frame action names (see `augmg.BehaviourModel.fit`).
    #[staticmethod]
    #[pyo3(signature = (sequences, confusion=None, fps=augmg_core::WORKING_FPS, max_seconds=10.0, max_iter=300, tol=1e-6, labels=None, min_seconds=0.5, readings=None))]
    #[allow(clippy::too_many_arguments)]
    fn fit(
        py: Python<'_>,
        sequences: Vec<Vec<String>>,
        confusion: Option<BTreeMap<String, BTreeMap<String, f64>>>,
        fps: f64,
        max_seconds: f64,
        max_iter: usize,
        tol: f64,
        labels: Option<Vec<String>>,
        min_seconds: f64,
        readings: Option<(ConfusionRates, ConfusionRates)>,
    ) -> PyResult<Self> {
        let options = FitOptions {
            fps,
            max_seconds,
            min_seconds,
            max_iter,
            tol,
            labels,
        };
        if readings.is_some() && confusion.is_some() {
            return Err(PyValueError::new_err(
                "give a confusion matrix or segment readings, not both",
            ));
        }
        let readings = readings.map(|(segments, frames)| SegmentReadings { segments, frames });
        let inner = guarded(py, || match &readings {
            Some(r) => BehaviourModel::fit_with_readings(&sequences, r, &options),
            None => BehaviourModel::fit(&sequences, confusion.as_ref(), &options),
        })?;
        Ok(PyBehaviourModel { inner })
    }

    /// (A, A) action-to-action transition probabilities, zero diagonal, rows summing to 1.
    fn transition_matrix<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let n = self.inner.labels().len();
        matrix(py, n, n, self.inner.transition_matrix())
    }

    /// (A,) start probabilities.
    fn start_probabilities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, self.inner.start_probabilities().to_vec())
    }

    /// (A, D) duration probabilities: column d - 1 is P(a segment lasts d frames).
    fn durations<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let d = self.inner.durations();
        let n = d.len();
        let w = d.iter().map(|p| p.len()).max().unwrap_or(0);
        let mut out = vec![0.0; n * w];
        for (i, p) in d.iter().enumerate() {
            out[i * w..i * w + p.len()].copy_from_slice(p);
        }
        matrix(py, n, w, out)
    }

    /// (A,) mean segment length of each action in frames.
    fn mean_durations<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, self.inner.mean_durations())
    }

    /// (A, M) emission probabilities (rows: actions; columns: `observed`).
    fn emission_matrix<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let h = self.inner.hsmm();
        matrix(py, h.n_states(), h.n_symbols(), h.emissions().to_vec())
    }

    /// `seconds` of new behaviour as [(action, frames)], starting with `start` (or drawn).
    #[pyo3(signature = (start=None, seconds=30.0, seed=0))]
    fn sample(
        &self,
        py: Python<'_>,
        start: Option<String>,
        seconds: f64,
        seed: u64,
    ) -> PyResult<Vec<(String, usize)>> {
        let model = &self.inner;
        guarded(py, || model.sample(start.as_deref(), seconds, seed))
    }

    /// The most likely action of every frame (semi-Markov Viterbi).
    fn decode(&self, py: Python<'_>, labels: Vec<String>) -> PyResult<Vec<String>> {
        let model = &self.inner;
        guarded(py, || model.decode(&labels))
    }

    /// Total log-likelihood of label sequences (-inf if one is impossible).
    fn log_likelihood(&self, py: Python<'_>, sequences: Vec<Vec<String>>) -> PyResult<f64> {
        let model = &self.inner;
        guarded(py, || model.log_likelihood(&sequences))
    }

    /// The model as versioned JSON text.
    fn to_json(&self) -> String {
        self.inner.to_json()
    }

    /// A model from JSON text written by `to_json`.
    #[staticmethod]
    fn from_json(py: Python<'_>, text: String) -> PyResult<Self> {
        let inner = guarded(py, || BehaviourModel::from_json(&text))?;
        Ok(PyBehaviourModel { inner })
    }

    /// Writes the model as JSON.
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let model = &self.inner;
        guarded(py, || model.save(&path))
    }

    /// Reads a model saved with `save`.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let inner = guarded(py, || BehaviourModel::load(&path))?;
        Ok(PyBehaviourModel { inner })
    }
}

/// Adds the behaviour classes to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyHmm>()?;
    m.add_class::<PyBehaviourModel>()?;
    Ok(())
}
