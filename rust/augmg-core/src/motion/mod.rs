//! Skeletons, BVH reading and writing, forward kinematics and resampling.

mod bvh_read;
mod bvh_write;
mod channel;
mod clip;
mod deepmimic;
mod error;
mod kinematics;
mod looping;
mod resample;
mod skeleton;
mod urdf;

pub use bvh_read::{parse_bvh, read_bvh};
pub use bvh_write::{bvh_string, write_bvh};
pub use channel::Channel;
pub use clip::Motion;
pub use deepmimic::{parse_deepmimic, read_deepmimic, DEEPMIMIC_URDF_SCALE};
pub use error::MotionError;
pub use looping::heading;
pub use resample::{slerp_shortest, MAX_FPS, MAX_SAMPLES};
pub use skeleton::{Joint, Skeleton};
