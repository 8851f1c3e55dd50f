//! Joint hierarchy: names, parents, rest offsets, channel layout and end sites.

use glam::DVec3;

use super::channel::Channel;
use super::error::MotionError;

/// One joint of a skeleton.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Joint {
    /// Joint name as written in the source (may contain spaces).
    pub name: String,
    /// Index of the parent joint; `None` for a root.
    pub parent: Option<usize>,
    /// Rest translation from the parent joint (the BVH OFFSET).
    pub offset: DVec3,
    /// Channel layout used when reading or writing BVH.
    pub channels: Vec<Channel>,
    /// End Site offsets of this joint (usually zero or one).
    pub end_sites: Vec<DVec3>,
}

impl Joint {
    /// The rotation channels, in order.
    pub fn rotation_channels(&self) -> Vec<Channel> {
        self.channels
            .iter()
            .copied()
            .filter(|c| c.is_rotation())
            .collect()
    }

    /// True if the joint has at least one position channel.
    pub fn has_position_channels(&self) -> bool {
        self.channels.iter().any(|c| !c.is_rotation())
    }
}

/// A joint hierarchy in which every parent precedes its children.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "SkeletonFields")]
pub struct Skeleton {
    joints: Vec<Joint>,
}

/// A stored skeleton, validated by [`Skeleton::new`] when read.
#[derive(serde::Deserialize)]
struct SkeletonFields {
    joints: Vec<Joint>,
}

impl TryFrom<SkeletonFields> for Skeleton {
    type Error = MotionError;

    fn try_from(f: SkeletonFields) -> Result<Self, MotionError> {
        Skeleton::new(f.joints)
    }
}

impl Skeleton {
    /// Validates the hierarchy: at least one joint, parents before children, finite offsets.
    pub fn new(joints: Vec<Joint>) -> Result<Self, MotionError> {
        if joints.is_empty() {
            return Err(MotionError::Invalid(
                "a skeleton needs at least one joint".into(),
            ));
        }
        for (i, j) in joints.iter().enumerate() {
            if let Some(p) = j.parent {
                if p >= i {
                    return Err(MotionError::Invalid(format!(
                        "joint {i} ({}) has parent {p}, which does not precede it",
                        j.name
                    )));
                }
            }
            if !j.offset.is_finite() || j.end_sites.iter().any(|e| !e.is_finite()) {
                return Err(MotionError::Invalid(format!(
                    "joint {i} ({}) has a non-finite offset",
                    j.name
                )));
            }
        }
        Ok(Skeleton { joints })
    }

    /// The joints in hierarchy order.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// Number of joints.
    pub fn len(&self) -> usize {
        self.joints.len()
    }

    /// Always false: a skeleton has at least one joint.
    pub fn is_empty(&self) -> bool {
        self.joints.is_empty()
    }

    /// Parent index per joint, -1 for roots.
    pub fn parent_indices(&self) -> Vec<i64> {
        self.joints
            .iter()
            .map(|j| j.parent.map_or(-1, |p| p as i64))
            .collect()
    }

    /// Index of the joint with this exact name.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// Rest-pose world positions of the joints (offsets accumulated).
    pub fn rest_positions(&self) -> Vec<DVec3> {
        let mut out: Vec<DVec3> = Vec::with_capacity(self.joints.len());
        for j in &self.joints {
            let base = j.parent.map_or(DVec3::ZERO, |p| out[p]);
            out.push(base + j.offset);
        }
        out
    }

    /// Extent of the rest pose (joints and end sites) along `axis` (0 x, 1 y, 2 z).
    pub fn rest_extent(&self, axis: usize) -> f64 {
        let rest = self.rest_positions();
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for (j, p) in self.joints.iter().zip(&rest) {
            for q in std::iter::once(*p).chain(j.end_sites.iter().map(|e| *p + *e)) {
                lo = lo.min(q[axis]);
                hi = hi.max(q[axis]);
            }
        }
        hi - lo
    }

    /// Mutable joints, for changes that keep the hierarchy (offsets, channels).
    pub(crate) fn joints_mut(&mut self) -> &mut [Joint] {
        &mut self.joints
    }
}
