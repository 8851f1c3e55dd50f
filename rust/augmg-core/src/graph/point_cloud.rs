//! Joint point clouds for frame distances: world positions, joint weights, window sums.

use crate::motion::Motion;

/// Default joint weight from a joint's name: hips and spine count most, hands least.
pub fn default_joint_weight(name: &str) -> f64 {
    let n = name.to_ascii_lowercase();
    let has = |words: &[&str]| words.iter().any(|w| n.contains(w));
    if has(&[
        "finger", "thumb", "index", "middle", "ring", "pinky", "hand", "wrist", "twist", "nub",
    ]) {
        0.1
    } else if has(&["head", "eye", "jaw", "nose", "tongue", "teeth"]) {
        0.4
    } else if has(&["toe", "foot", "ankle"]) {
        0.5
    } else if has(&["forearm", "elbow", "lowerarm"]) {
        0.3
    } else if has(&["shoulder", "clavicle", "collar", "arm"]) {
        0.5
    } else if has(&["knee", "leg", "shin", "calf", "thigh", "upleg"]) {
        0.7
    } else if has(&[
        "spine", "chest", "neck", "back", "torso", "abdomen", "waist",
    ]) {
        0.8
    } else {
        // Roots, hips, pelvis and anything unnamed.
        1.0
    }
}

/// Per-joint default weights for a motion's skeleton.
pub fn default_weights(motion: &Motion) -> Vec<f64> {
    motion
        .skeleton()
        .joints()
        .iter()
        .map(|j| default_joint_weight(&j.name))
        .collect()
}

/// Frames whose world positions [`PointCloud::new`] computes at a time.
const POSITION_CHUNK: usize = 4096;

/// Weighted points of a clip, stored point-major (`x[p * frames + f]`), so that the
/// inner loops of the distance run over contiguous frames. Joints that always sit on
/// their parent (zero offset, no position channels) share one point whose weight is the
/// sum of theirs; joints of weight zero are left out.
#[derive(Clone, Debug)]
pub struct PointCloud {
    pub frames: usize,
    pub joints: usize,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub z: Vec<f64>,
    /// Weight of each point.
    pub weights: Vec<f64>,
    /// The floor point (x, z) subtracted from the clip's world positions.
    pub centre: [f64; 2],
}

impl PointCloud {
    /// World positions of `motion` (Y up) with per-joint `weights`. The clip is moved so
    /// its mean floor position is the origin: the distance does not change under a floor
    /// translation and the sums keep more precision.
    pub fn new(motion: &Motion, weights: &[f64]) -> PointCloud {
        let frames = motion.frame_count();
        let n = motion.joint_count();
        let joints = motion.skeleton().joints();
        // Representative joint of each joint: itself, or its parent's when it never moves
        // away from the parent.
        let mut rep: Vec<usize> = (0..n).collect();
        for (j, joint) in joints.iter().enumerate() {
            if let Some(p) = joint.parent {
                if joint.offset == glam::DVec3::ZERO && !joint.has_position_channels() {
                    rep[j] = rep[p];
                }
            }
        }
        let mut merged = vec![0.0; n];
        for j in 0..n {
            merged[rep[j]] += weights[j];
        }
        let keep: Vec<usize> = (0..n).filter(|&j| merged[j] > 0.0).collect();
        let mut cloud = PointCloud {
            frames,
            joints: keep.len(),
            x: vec![0.0; keep.len() * frames],
            y: vec![0.0; keep.len() * frames],
            z: vec![0.0; keep.len() * frames],
            weights: keep.iter().map(|&j| merged[j]).collect(),
            centre: [0.0; 2],
        };
        // Frames in chunks: a long clip's world positions are never all held at once.
        let (mut mx, mut mz) = (0.0, 0.0);
        for start in (0..frames).step_by(POSITION_CHUNK) {
            let end = (start + POSITION_CHUNK).min(frames);
            let world = motion.world_positions_of(start..end);
            for p in &world {
                mx += p.x;
                mz += p.z;
            }
            for (k, &j) in keep.iter().enumerate() {
                for f in start..end {
                    let p = world[(f - start) * n + j];
                    cloud.x[k * frames + f] = p.x;
                    cloud.y[k * frames + f] = p.y;
                    cloud.z[k * frames + f] = p.z;
                }
            }
        }
        // The mean over every joint of every frame, as the clip's floor point.
        let count = (frames * n).max(1) as f64;
        let (cx, cz) = (mx / count, mz / count);
        cloud.x.iter_mut().for_each(|v| *v -= cx);
        cloud.z.iter_mut().for_each(|v| *v -= cz);
        cloud.centre = [cx, cz];
        cloud
    }
}

/// Prefix sums over frames of the single-frame terms of the distance.
#[derive(Clone, Debug)]
pub struct FrameSums {
    /// sum_j w x, sum_j w z, sum_j w (x^2 + z^2), sum_j w y^2; prefix-summed (len frames + 1).
    sx: Vec<f64>,
    sz: Vec<f64>,
    exz: Vec<f64>,
    ey: Vec<f64>,
}

/// Window sums of the single-frame terms.
#[derive(Clone, Copy, Debug)]
pub struct WindowSums {
    pub sx: f64,
    pub sz: f64,
    pub exz: f64,
    pub ey: f64,
}

impl FrameSums {
    /// Prefix sums of `cloud`'s weighted single-frame terms.
    pub fn new(cloud: &PointCloud) -> FrameSums {
        let f = cloud.frames;
        let (mut sx, mut sz, mut exz, mut ey) =
            (vec![0.0; f], vec![0.0; f], vec![0.0; f], vec![0.0; f]);
        for (j, &w) in cloud.weights.iter().enumerate() {
            let r = j * f..(j + 1) * f;
            let points = cloud.x[r.clone()]
                .iter()
                .zip(&cloud.y[r.clone()])
                .zip(&cloud.z[r]);
            for (t, ((&x, &y), &z)) in points.enumerate() {
                sx[t] += w * x;
                sz[t] += w * z;
                exz[t] += w * (x * x + z * z);
                ey[t] += w * y * y;
            }
        }
        let prefix = |v: &Vec<f64>| {
            let mut out = Vec::with_capacity(v.len() + 1);
            out.push(0.0);
            let mut acc = 0.0;
            for &x in v {
                acc += x;
                out.push(acc);
            }
            out
        };
        FrameSums {
            sx: prefix(&sx),
            sz: prefix(&sz),
            exz: prefix(&exz),
            ey: prefix(&ey),
        }
    }

    /// Sums over frames `start..start + len`.
    pub fn window(&self, start: usize, len: usize) -> WindowSums {
        let e = start + len;
        WindowSums {
            sx: self.sx[e] - self.sx[start],
            sz: self.sz[e] - self.sz[start],
            exz: self.exz[e] - self.exz[start],
            ey: self.ey[e] - self.ey[start],
        }
    }
}
