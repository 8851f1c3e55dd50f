//! A graph build split into independent parts that can run anywhere (other processes,
//! other machines): a [`BuildPlan`] holds what every part shares (the clip database, the
//! search options, the histogram's bin edges), each part finds the candidates of one source
//! clip, and [`BuildPlan::finish`] merges them into the graph `MotionGraph::build` makes.
//! Plans and parts travel as checksummed bytes.

use super::database::ClipDatabase;
use super::motion_graph::{BuildOptions, MotionGraph};
use super::transitions::{
    candidate_edges, clip_candidates, merge_candidates, SearchOptions, SourceCandidates,
};
use crate::container;
use crate::graph::GraphError;
use crate::progress::Progress;

const PLAN_KIND: &str = "graph-build-plan";
const PART_KIND: &str = "graph-build-part";
const VERSION: u32 = 1;

/// What every part of a split build shares.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct BuildPlan {
    db: ClipDatabase,
    search: SearchOptions,
    edges: Vec<f64>,
}

fn encode<T: serde::Serialize>(kind: &str, value: &T) -> Result<Vec<u8>, GraphError> {
    let body = postcard::to_stdvec(value)
        .map_err(|e| GraphError::Invalid(format!("cannot encode a {kind}: {e}")))?;
    Ok(container::seal(kind, VERSION, &body))
}

fn decode<T: serde::de::DeserializeOwned>(kind: &str, bytes: &[u8]) -> Result<T, GraphError> {
    let sealed = container::open(kind, VERSION, bytes)
        .map_err(|r| GraphError::Invalid(format!("not a {kind}: {r}")))?;
    postcard::from_bytes(sealed.payload)
        .map_err(|e| GraphError::Invalid(format!("corrupt {kind}: {e}")))
}

impl BuildPlan {
    /// The plan of building `db` with `options` (checked as `MotionGraph::build` checks them).
    pub fn new(db: ClipDatabase, options: &BuildOptions) -> Result<BuildPlan, GraphError> {
        let search = MotionGraph::search_options(&db, options)?;
        let edges = candidate_edges(&db, &search)?;
        Ok(BuildPlan { db, search, edges })
    }

    /// Number of parts: one per clip.
    pub fn parts(&self) -> usize {
        self.db.clips().len()
    }

    /// Part `clip`: the candidates whose source is that clip.
    pub fn part(&self, clip: usize, progress: &Progress) -> Result<SourceCandidates, GraphError> {
        clip_candidates(&self.db, &self.search, &self.edges, clip, progress)
    }

    /// The graph from every part (each clip's exactly once, any order); `options` must be
    /// those of [`BuildPlan::new`] (the threshold and its overrides apply here).
    pub fn finish(
        self,
        options: &BuildOptions,
        parts: Vec<SourceCandidates>,
    ) -> Result<MotionGraph, GraphError> {
        let mut seen = vec![false; self.parts()];
        for p in &parts {
            match seen.get_mut(p.clip) {
                Some(s) if !*s => *s = true,
                _ => {
                    return Err(GraphError::Invalid(format!(
                        "part {} is repeated or not a clip of this plan ({} clips)",
                        p.clip,
                        self.parts()
                    )))
                }
            }
            if p.minima.iter().any(|t| t.from_clip != p.clip) {
                return Err(GraphError::Invalid(format!(
                    "part {} holds candidates of another clip",
                    p.clip
                )));
            }
        }
        if let Some(missing) = seen.iter().position(|s| !s) {
            return Err(GraphError::Invalid(format!("part {missing} is missing")));
        }
        if MotionGraph::search_options(&self.db, options)?.window != self.search.window {
            return Err(GraphError::Invalid(
                "the options' window differs from the plan's".into(),
            ));
        }
        let candidates = merge_candidates(self.edges, parts);
        MotionGraph::from_candidates(self.db, options, candidates)
    }

    /// The plan as checksummed bytes.
    pub fn to_bytes(&self) -> Result<Vec<u8>, GraphError> {
        encode(PLAN_KIND, self)
    }

    /// A plan from [`BuildPlan::to_bytes`].
    pub fn from_bytes(bytes: &[u8]) -> Result<BuildPlan, GraphError> {
        decode(PLAN_KIND, bytes)
    }
}

impl SourceCandidates {
    /// The part as checksummed bytes.
    pub fn to_bytes(&self) -> Result<Vec<u8>, GraphError> {
        encode(PART_KIND, self)
    }

    /// A part from [`SourceCandidates::to_bytes`].
    pub fn from_bytes(bytes: &[u8]) -> Result<SourceCandidates, GraphError> {
        decode(PART_KIND, bytes)
    }
}
