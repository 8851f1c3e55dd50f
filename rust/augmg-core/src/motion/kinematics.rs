//! Forward kinematics: world joint positions and rotations per frame.

use glam::{DQuat, DVec3};
use rayon::prelude::*;

use super::clip::Motion;

impl Motion {
    /// World rotations and positions of every joint, frame-major.
    pub fn world_transforms(&self) -> (Vec<DQuat>, Vec<DVec3>) {
        let n = self.joint_count();
        let mut rot = vec![DQuat::IDENTITY; self.frame_count() * n];
        let mut pos = vec![DVec3::ZERO; self.frame_count() * n];
        rot.par_chunks_mut(n)
            .zip(pos.par_chunks_mut(n))
            .enumerate()
            .for_each(|(f, (r, p))| self.pose_frame(f, r, p));
        (rot, pos)
    }

    /// World joint positions, frame-major (frame * joints + joint).
    pub fn world_positions(&self) -> Vec<DVec3> {
        self.world_positions_of(0..self.frame_count())
    }

    /// World joint positions of `frames` only, frame-major ((frame - frames.start) * joints
    /// + joint), the same values as [`Motion::world_positions`]'s.
    pub fn world_positions_of(&self, frames: std::ops::Range<usize>) -> Vec<DVec3> {
        let n = self.joint_count();
        let mut pos = vec![DVec3::ZERO; frames.len() * n];
        pos.par_chunks_mut(n).enumerate().for_each_init(
            || vec![DQuat::IDENTITY; n],
            |r, (i, p)| self.pose_frame(frames.start + i, r, p),
        );
        pos
    }

    /// World rotations `r` and positions `p` of every joint in frame `f`.
    fn pose_frame(&self, f: usize, r: &mut [DQuat], p: &mut [DVec3]) {
        let lt = self.frame_translations(f);
        let lr = self.frame_rotations(f);
        for (j, joint) in self.skeleton().joints().iter().enumerate() {
            match joint.parent {
                Some(parent) => {
                    p[j] = p[parent] + r[parent] * lt[j];
                    r[j] = r[parent] * lr[j];
                }
                None => {
                    p[j] = lt[j];
                    r[j] = lr[j];
                }
            }
        }
    }
}
