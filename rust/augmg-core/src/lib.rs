//! AugMG core: motion data, motion graphs and video features. Pure Rust; no Python here.

pub mod augment;
pub mod behaviour;
pub mod features;
pub mod graph;
pub mod learn;
pub mod motion;
pub mod pose;
pub mod progress;
pub mod recognition;
pub mod rng;
pub mod video;
