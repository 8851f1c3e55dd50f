//! Video features for action recognition (thesis ch. 4, §6.1; Scovanner et al. 2007): silhouettes
//! by frame differencing, dense optical flow, salient points, 3D SIFT descriptors, the
//! hierarchical k-means vocabulary and word / grouping histograms; beyond the thesis, the
//! person-centred view ([`person`]) the pipeline can run on.
//!
//! Input is a gray video as contiguous `u8` frames of `width x height` (the decoder's output,
//! 160x120 at 20 fps by default).

pub mod camera_motion;
pub mod extract;
pub mod flow;
pub mod histogram;
pub mod person;
pub mod salient;
pub mod sift3d;
pub mod silhouette;
pub mod vocabulary;

mod error;
mod video;

pub use error::FeatureError;
pub use extract::{extract, ExtractParams, PointFeatures};
pub use flow::{optical_flow, optical_flow_f32, Flow, FlowParams};
pub use histogram::{frame_histograms, GroupingParams, WordGrouping, DEFAULT_HISTOGRAM_WINDOW};
pub use person::{person_view, track_person, Appearance, PersonBox, PersonParams};
pub use salient::{salient_points, SalientParams, SalientPoint};
pub use sift3d::{Sift3d, Sift3dParams, Volume};
pub use silhouette::{silhouette, Difference, SilhouetteParams};
pub use video::GrayVideo;
pub use vocabulary::{Vocabulary, VocabularyParams};
