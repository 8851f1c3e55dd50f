//! The clip database: labelled motions on one skeleton at one frame rate.

use crate::graph::GraphError;
use crate::motion::Motion;

/// Action labels of a source clip, in its own frames.
#[derive(Clone, Debug)]
pub enum FrameLabels {
    /// One label for the whole clip.
    Whole(String),
    /// One label per source frame.
    PerFrame(Vec<String>),
    /// Labelled frame ranges `start..end` (end exclusive); frames outside get `fallback`.
    Segments {
        segments: Vec<(usize, usize, String)>,
        fallback: String,
    },
}

/// A clip resampled to the database rate with one label id per frame.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Clip {
    pub name: String,
    pub motion: Motion,
    pub labels: Vec<u32>,
}

/// Clips that share a skeleton (same joint names and parents), at a common rate.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct ClipDatabase {
    fps: f64,
    clips: Vec<Clip>,
    label_names: Vec<String>,
    /// Notes about what was changed while adding clips (dropped reference poses).
    pub notes: Vec<String>,
}

impl ClipDatabase {
    /// An empty database at `fps`.
    pub fn new(fps: f64) -> Result<Self, GraphError> {
        if !(fps.is_finite() && fps > 0.0) {
            return Err(GraphError::Invalid(format!(
                "fps must be positive, got {fps}"
            )));
        }
        Ok(ClipDatabase {
            fps,
            clips: Vec::new(),
            label_names: Vec::new(),
            notes: Vec::new(),
        })
    }

    /// Checks a database read from a file: a positive rate, clips on one skeleton, one
    /// known label per frame.
    pub(crate) fn check(&self) -> Result<(), String> {
        if !(self.fps.is_finite() && self.fps > 0.0 && self.fps <= 1000.0) {
            return Err(format!("frame rate {}", self.fps));
        }
        let parents = |c: &Clip| -> Vec<Option<usize>> {
            c.motion
                .skeleton()
                .joints()
                .iter()
                .map(|j| j.parent)
                .collect()
        };
        let first = self.clips.first().map(parents);
        for (i, c) in self.clips.iter().enumerate() {
            if Some(parents(c)) != first {
                return Err(format!("clip {i} ({}) has another skeleton", c.name));
            }
            if c.motion.fps() != self.fps {
                return Err(format!(
                    "clip {i} ({}) is not at the graph's frame rate",
                    c.name
                ));
            }
            if c.labels.len() != c.motion.frame_count() {
                return Err(format!(
                    "clip {i} ({}): {} labels for {} frames",
                    c.name,
                    c.labels.len(),
                    c.motion.frame_count()
                ));
            }
            if c.labels
                .iter()
                .any(|&l| l as usize >= self.label_names.len())
            {
                return Err(format!("clip {i} ({}) has a label without a name", c.name));
            }
        }
        Ok(())
    }

    /// The common frame rate.
    pub fn fps(&self) -> f64 {
        self.fps
    }

    /// The clips in the order they were added.
    pub fn clips(&self) -> &[Clip] {
        &self.clips
    }

    /// Label names; a clip's label ids index this list.
    pub fn label_names(&self) -> &[String] {
        &self.label_names
    }

    /// Id of a label name, if present.
    pub fn label_id(&self, name: &str) -> Option<u32> {
        self.label_names
            .iter()
            .position(|l| l == name)
            .map(|i| i as u32)
    }

    fn intern(&mut self, name: &str) -> u32 {
        match self.label_id(name) {
            Some(id) => id,
            None => {
                self.label_names.push(name.to_string());
                (self.label_names.len() - 1) as u32
            }
        }
    }

    /// Adds a motion with its labels: checks the skeleton against the first clip, drops a
    /// leading reference pose (a jump far larger than the clip's normal frame-to-frame
    /// motion, e.g. a T-pose frame 0), resamples to the database rate.
    pub fn add(&mut self, motion: &Motion, labels: FrameLabels) -> Result<(), GraphError> {
        let name = motion.name.clone();
        if let Some(first) = self.clips.first() {
            let (a, b) = (first.motion.skeleton(), motion.skeleton());
            let same = a.len() == b.len()
                && a.joints()
                    .iter()
                    .zip(b.joints())
                    .all(|(x, y)| x.name == y.name && x.parent == y.parent);
            if !same {
                return Err(GraphError::Invalid(format!(
                    "clip '{name}' has another skeleton than clip '{}' (joint names or hierarchy differ)",
                    first.name
                )));
            }
        }
        let source_labels = per_frame_labels(&labels, motion.frame_count(), &name)?;
        let skip = leading_reference_pose(motion);
        if skip > 0 {
            self.notes.push(format!(
                "clip '{name}': dropped frame 0 (a reference pose, not motion)"
            ));
        }
        let trimmed = motion.slice(skip, motion.frame_count())?;
        let resampled = trimmed.resample(self.fps)?;
        let ratio = motion.fps() / self.fps;
        let ids = (0..resampled.frame_count())
            .map(|i| {
                let src =
                    ((i as f64 * ratio).round() as usize + skip).min(motion.frame_count() - 1);
                self.intern(&source_labels[src])
            })
            .collect();
        self.clips.push(Clip {
            name,
            motion: resampled,
            labels: ids,
        });
        Ok(())
    }
}

fn per_frame_labels(
    labels: &FrameLabels,
    frames: usize,
    clip: &str,
) -> Result<Vec<String>, GraphError> {
    match labels {
        FrameLabels::Whole(l) => Ok(vec![l.clone(); frames]),
        FrameLabels::PerFrame(v) => {
            if v.len() != frames {
                return Err(GraphError::Invalid(format!(
                    "clip '{clip}': {} frame labels for {frames} frames",
                    v.len()
                )));
            }
            Ok(v.clone())
        }
        FrameLabels::Segments { segments, fallback } => {
            let mut out = vec![fallback.clone(); frames];
            for (start, end, label) in segments {
                if start >= end || *end > frames {
                    return Err(GraphError::Invalid(format!(
                        "clip '{clip}': segment {start}..{end} ('{label}') is empty or outside 0..{frames}"
                    )));
                }
                out[*start..*end]
                    .iter_mut()
                    .for_each(|l| *l = label.clone());
            }
            Ok(out)
        }
    }
}

/// 1 when frame 0 is a reference pose: its step to frame 1 is over 5% of the body height
/// and over ten times the clip's median frame-to-frame step; else 0.
fn leading_reference_pose(motion: &Motion) -> usize {
    let frames = motion.frame_count();
    if frames < 4 {
        return 0;
    }
    let n = motion.joint_count();
    let world = motion.world_positions();
    let step = |f: usize| -> f64 {
        (0..n)
            .map(|j| (world[(f + 1) * n + j] - world[f * n + j]).length())
            .sum::<f64>()
            / n as f64
    };
    let mut steps: Vec<f64> = (1..frames - 1).map(step).collect();
    steps.sort_by(f64::total_cmp);
    let median = steps[steps.len() / 2];
    let first = step(0);
    let height = motion.skeleton().rest_extent(1);
    usize::from(first > 0.05 * height && first > 10.0 * median)
}
