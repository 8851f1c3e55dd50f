//! AugMG core: motion data, motion graphs and video features. Pure Rust; no Python here.

pub mod augment;
pub mod behaviour;
pub mod container;
pub mod features;
pub mod files;
pub mod graph;
pub mod learn;
pub mod motion;
pub mod png;
pub mod pose;
pub mod progress;
pub mod recognition;
pub mod retarget;
pub mod rng;
pub mod video;

pub use video::{WORKING_FPS, WORKING_SIZE};
