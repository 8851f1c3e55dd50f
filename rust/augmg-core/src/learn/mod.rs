//! Learning: k-means, PCA, RBF SVMs and label smoothing for frame-wise action recognition
//! (thesis §4.2-4.3), plus a small seeded PRNG so every model is reproducible.

pub mod kmeans;
pub mod pca;
pub mod persist;
pub mod rng;
pub mod smoothing;
pub mod svm;

mod error;

pub use error::LearnError;
pub use kmeans::{kmeans, KMeans, KMeansParams};
pub use pca::{Components, Pca};
pub use persist::Saved;
pub use rng::Rng;
pub use smoothing::{smooth_labels, DEFAULT_SMOOTHING_WINDOW};
pub use svm::{Gamma, Strategy, Svm, SvmParams};
