//! What an augmentation search looks for and how it weighs the terms.

use crate::graph::ClipDatabase;
use crate::graph::GraphError;
use crate::pose::MatchOptions;

/// One end of the change: every frame with a label, or a frame range of one clip.
#[derive(Clone, Debug, PartialEq)]
pub enum Side {
    /// Frames labelled with this name (the departure frame i, or the arrival frame j).
    Label(String),
    /// Frames `start..end` of graph clip `clip`.
    Frames {
        clip: usize,
        start: usize,
        end: usize,
    },
}

impl Side {
    /// Checks the side against a database; returns a predicate over (clip, frame).
    pub(crate) fn resolve<'a>(
        &'a self,
        db: &'a ClipDatabase,
    ) -> Result<impl Fn(usize, usize) -> bool + Sync + 'a, GraphError> {
        let label = match self {
            Side::Label(name) => Some(db.label_id(name).ok_or_else(|| {
                GraphError::Invalid(format!(
                    "unknown label '{name}'; the graph has {:?}",
                    db.label_names()
                ))
            })?),
            Side::Frames { clip, start, end } => {
                let n = db.clips().get(*clip).map(|c| c.motion.frame_count());
                if n.is_none_or(|n| start >= end || *end > n) {
                    return Err(GraphError::Invalid(format!(
                        "frames {start}..{end} of clip {clip} are empty or outside the graph's clips"
                    )));
                }
                None
            }
        };
        Ok(move |clip: usize, frame: usize| match (self, label) {
            (_, Some(l)) => db.clips()[clip].labels[frame] == l,
            (
                Side::Frames {
                    clip: c,
                    start,
                    end,
                },
                None,
            ) => clip == *c && (*start..*end).contains(&frame),
            _ => false,
        })
    }
}

/// Settings of the enhanced-distance search.
#[derive(Clone, Debug)]
pub struct AugmentOptions {
    /// Candidate reference points taken from the 2D match.
    pub candidates: usize,
    /// Largest x = z - z0: frames of w played before the reference pose.
    pub max_enter: usize,
    /// Largest y = z2 - z: frames of w played from the reference pose on.
    pub max_leave: usize,
    /// lambda: cost of one second spent in w, in units of the graph's transition threshold.
    pub responsiveness: f64,
    /// mu: weight of the 2D match cost, in units of the graph's transition threshold
    /// (0: the match cost ranks nothing and is only reported, so a frame that merely looks
    /// like the pose from this viewpoint can win on graph distance alone; default 2, the
    /// middle of the 1..5 range where the chosen transition passes the seen pose).
    pub match_weight: f64,
    /// Settings of the 2D match.
    pub matching: MatchOptions,
}

impl Default for AugmentOptions {
    fn default() -> Self {
        AugmentOptions {
            candidates: 10,
            max_enter: 15,
            max_leave: 15,
            responsiveness: 0.5,
            match_weight: 2.0,
            matching: MatchOptions::default(),
        }
    }
}

impl AugmentOptions {
    pub(crate) fn check(&self) -> Result<(), GraphError> {
        let ok = |v: f64| v.is_finite() && v >= 0.0;
        if self.candidates == 0 || !ok(self.responsiveness) || !ok(self.match_weight) {
            return Err(GraphError::Invalid(
                "augment: candidates must be positive, responsiveness and match_weight finite and non-negative".into(),
            ));
        }
        Ok(())
    }
}
