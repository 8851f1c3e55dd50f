//! Behaviour model (thesis §4.4, docs/DESIGN.md §4): which action follows which and for how long.
//!
//! - [`Hmm`]: a plain discrete HMM (scaled forward-backward, Baum-Welch over several
//!   sequences, log-space Viterbi, sampling), checked against `hmmlearn`'s `CategoricalHMM`.
//! - [`Hsmm`]: an explicit-duration hidden semi-Markov model: per-state non-parametric
//!   duration distributions, zero-diagonal transitions, fixed emissions, EM and Viterbi.
//! - [`BehaviourModel`]: actions as hidden states, recognised frame labels as observations,
//!   emissions from the recogniser's confusion matrix (or [`Readings`]: whole segments read
//!   as another action, for errors that come in runs); fit, sample, decode, save and load.
//!
//! Numerical floors (all documented where defined): scaled forward values below
//! [`prob::FLUSH`] (1e-250) become zero; segment lengths whose expected count is below
//! [`DURATION_FLOOR`] (1e-6 segments) are dropped after each M-step; confusion entries are
//! raised to [`EMISSION_FLOOR`] (1e-6); decoding treats zero probabilities as
//! [`DECODE_FLOOR`] (1e-12).

#![allow(clippy::needless_range_loop)] // HMM recursions read as the maths: index loops over states.

/// The accessors [`Hmm`] and [`Hsmm`] share, over their fields `n`, `m`, `start`, `trans`
/// and `emit`; the argument documents the transition matrix.
macro_rules! chain_accessors {
    ($transitions:literal) => {
        /// Number of hidden states.
        pub fn n_states(&self) -> usize {
            self.n
        }

        /// Number of observation symbols.
        pub fn n_symbols(&self) -> usize {
            self.m
        }

        /// Start probabilities (n).
        pub fn start(&self) -> &[f64] {
            &self.start
        }

        #[doc = $transitions]
        pub fn transitions(&self) -> &[f64] {
            &self.trans
        }

        /// Emission matrix (n x m, row-major).
        pub fn emissions(&self) -> &[f64] {
            &self.emit
        }
    };
}

mod error;
mod hmm;
mod hsmm;
mod model;
mod persist;
pub mod prob;
mod readings;

pub use error::BehaviourError;
pub use hmm::{Hmm, HmmFit, HmmFitOptions, Learn};
pub use hsmm::{Counts, Hsmm, HsmmFit, HsmmFitOptions, DURATION_FLOOR};
pub use model::{
    BehaviourModel, ConfusionRates, FitOptions, FitSummary, SegmentReadings, DECODE_FLOOR,
    DEFAULT_MIN_SECONDS, EMISSION_FLOOR, FORMAT, FORMAT_VERSION,
};
pub use readings::Readings;
