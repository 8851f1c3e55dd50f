//! Motion graphs (Kovar, Gleicher and Pighin 2002): frame distances, transitions, blends,
//! pruning and walks.

mod database;
mod distance;
mod error;
mod foot_lock;
mod motion_graph;
mod nearest;
mod parts;
mod point_cloud;
mod quality;
mod route;
mod structure;
mod synthesis;
mod transitions;
mod walk;

pub use database::{Clip, ClipDatabase, FrameLabels};
pub use distance::{Alignment, Band, Block, DistanceInputs, PreparedCloud, BAND};
pub use error::GraphError;
pub use foot_lock::{lock_feet, lock_targets, two_bone_ik, LegChain, LockLimits, EASE};
pub use motion_graph::{
    BuildOptions, CandidateSearch, MotionGraph, Segment, Summary, Walk, WalkOptions,
    FORMAT_VERSION, MAX_WALK_SECONDS,
};
pub use nearest::{nearest_candidates, NearestOptions};
pub use parts::BuildPlan;
pub use point_cloud::{default_joint_weight, default_weights, FrameSums, PointCloud, WindowSums};
pub use quality::{assess, foot_joints, ContactRule, TransitionQuality};
pub use route::{AugmentedTransition, Route, RouteCost};
pub use structure::{Edge, EdgeKind, GraphStructure, Node};
pub use synthesis::{
    blend_weight, render_blend, render_path, render_route, FloorTransform, Frames, RouteFrames,
};
pub use transitions::{
    candidate_edges, clip_candidates, find_candidates, height_scale, label_pair, merge_candidates,
    select, threshold_value, Candidates, Histogram, SearchOptions, SourceCandidates, Threshold,
    Transition, DEFAULT_HEIGHT, DEFAULT_PERCENTILE,
};
pub use walk::{plan_walk, random_walk, RouteUse, WalkCosts, WalkPlan};
