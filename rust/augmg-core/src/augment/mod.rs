//! AugMG (thesis §5.2.4-5.2.5): transitions that pass through a pose seen in video.
//!
//! The mocap frames whose projection matches an annotated 2D transition pose are candidate
//! reference points w_z (`reference`). Each is scored by the enhanced distance (`enhanced`):
//! the cheapest way to blend from action A into w's clip before z, play w through z, and
//! blend from w into action B, with a responsiveness cost for the frames spent in w. A
//! chosen candidate is a `graph::Route`; `MotionGraph::add_augmented` inserts it as one
//! edge (two Kovar blends with the w frames between), which walks can take for A -> B.

mod enhanced;
mod options;
mod reference;

pub use enhanced::{enhanced_candidates, Reference};
pub use options::{AugmentOptions, Side};
pub use reference::{augment_candidates, reference_points};

#[cfg(test)]
mod tests;
