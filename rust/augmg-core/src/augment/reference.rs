//! Candidate reference points: the graph's mocap frames that best match a 2D pose.

use std::collections::HashMap;

use super::enhanced::{enhanced_candidates, Reference};
use super::options::{AugmentOptions, Side};
use crate::graph::GraphError;
use crate::graph::{MotionGraph, Route};
use crate::pose::{match_pose_in_context, Keypoints, MatchClip, MatchView};

fn pose_error(e: crate::pose::PoseError) -> GraphError {
    GraphError::Invalid(e.to_string())
}

/// The `opts.candidates` frames of the graph's clips (any clip and label) whose projection
/// for `view` best matches `kp` (thesis §5.2.3.1), lowest match cost first; `context` holds
/// the poses of neighbouring video frames (see `match_pose_in_context`). `overrides` maps
/// body joints to skeleton joints as in `MatchClip::new`.
pub fn reference_points(
    graph: &MotionGraph,
    kp: &Keypoints,
    context: &[(f64, Keypoints)],
    view: MatchView,
    overrides: &HashMap<String, String>,
    opts: &AugmentOptions,
) -> Result<Vec<Reference>, GraphError> {
    opts.check()?;
    let clips = graph
        .database()
        .clips()
        .iter()
        .map(|c| MatchClip::new(&c.motion, overrides))
        .collect::<Result<Vec<_>, _>>()
        .map_err(pose_error)?;
    let found = match_pose_in_context(kp, context, &clips, view, opts.candidates, &opts.matching)
        .map_err(pose_error)?;
    Ok(found
        .into_iter()
        .map(|c| Reference {
            clip: c.clip,
            frame: c.frame,
            match_cost: c.cost,
        })
        .collect())
}

/// Reference points for an annotated transition pose, scored by the enhanced distance for
/// the change `from` -> `to`: cheapest total first.
pub fn augment_candidates(
    graph: &MotionGraph,
    kp: &Keypoints,
    context: &[(f64, Keypoints)],
    view: MatchView,
    overrides: &HashMap<String, String>,
    (from, to): (&Side, &Side),
    opts: &AugmentOptions,
) -> Result<Vec<Route>, GraphError> {
    let references = reference_points(graph, kp, context, view, overrides, opts)?;
    enhanced_candidates(graph, &references, from, to, opts)
}
