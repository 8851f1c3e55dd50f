//! Settings of the pose recogniser ([`super::PoseRecognizer`]), by field and by name.

use super::params::{set_svm, Setting, Settings};
use super::{SettingError, SettingValue};
use crate::learn::{SvmParams, DEFAULT_SMOOTHING_WINDOW};

/// Settings of the pose recogniser's features, training views and classifier.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseParams {
    /// Frame rate tracks are read at (mocap is resampled to it).
    pub fps: f64,
    /// Window frames each side of a frame (its features read frames `t - window ..= t + window`
    /// every `window_step`).
    pub window: usize,
    /// Step between the window's frames.
    pub window_step: usize,
    /// The body scale is the median neck-to-pelvis length over `t +- scale_window` frames.
    pub scale_window: usize,
    /// Side-free features: left / right pairs as midpoint and absolute difference (see
    /// [`super::window_features`]).
    pub symmetric: bool,
    /// Mocap training views: virtual cameras every this many degrees of azimuth.
    pub azimuth_step: f64,
    /// ... at elevations 0, `elevation_step`, ... up to `elevation_max` degrees.
    pub elevation_max: f64,
    /// Step between the training elevations (degrees).
    pub elevation_step: f64,
    /// Train on the mirror image of every track too.
    pub mirror: bool,
    /// Gaussian jitter on the mocap views' joints, as a share of the torso length (what a
    /// keypoint detector's errors look like).
    pub noise: f64,
    /// Seed of the jitter and of the body shapes.
    pub seed: u64,
    /// Mocap training tempi: every clip is also played `1 + tempo_range` times faster and
    /// slower (0: its own tempo only). People perform an action at their own pace.
    pub tempo_range: f64,
    /// Mocap training body shapes beyond the clip's own: each scales every bone by
    /// `exp(N(0, body_spread))` (seeded), so the classifier meets other proportions.
    pub bodies: usize,
    /// Standard deviation of a body shape's log bone-length scale.
    pub body_spread: f64,
    /// The RBF SVMs.
    pub svm: SvmParams,
    /// At most this many labelled frames (an even subsample) train the SVMs.
    pub svm_sample: usize,
    /// Majority-vote window over the predicted labels.
    pub smoothing_window: usize,
}

/// The largest window, step or smoothing a setting may give, in frames (larger ones would only
/// exhaust memory).
pub const MAX_FRAMES: usize = 1000;

impl Default for PoseParams {
    fn default() -> Self {
        PoseParams {
            fps: crate::WORKING_FPS,
            window: 12,
            window_step: 6,
            scale_window: 10,
            symmetric: true,
            azimuth_step: 30.0,
            elevation_max: 20.0,
            elevation_step: 10.0,
            mirror: true,
            noise: 0.2,
            seed: 0,
            tempo_range: 0.25,
            bodies: 0,
            body_spread: 0.12,
            svm: SvmParams {
                c: 10.0,
                ..SvmParams::default()
            },
            svm_sample: 20_000,
            smoothing_window: DEFAULT_SMOOTHING_WINDOW,
        }
    }
}

impl PoseParams {
    /// Frame offsets of the feature window.
    pub fn offsets(&self) -> Vec<i32> {
        let (w, s) = (self.window as i32, self.window_step.max(1));
        (-w..=w).step_by(s).collect()
    }

    /// The (azimuth, elevation) pairs of the mocap training views, degrees.
    pub fn views(&self) -> Vec<(f64, f64)> {
        let az = (0..)
            .map(|k| k as f64 * self.azimuth_step)
            .take_while(|a| *a < 360.0 - 1e-9);
        let el: Vec<f64> = (0..)
            .map(|k| k as f64 * self.elevation_step)
            .take_while(|e| *e <= self.elevation_max + 1e-9)
            .collect();
        az.flat_map(|a| el.iter().map(move |&e| (a, e))).collect()
    }

    /// The play-rate factors of the mocap training clips: 1, then `1 / (1 + r)` and `1 + r`
    /// for `r = tempo_range > 0`.
    pub fn tempi(&self) -> Vec<f64> {
        if self.tempo_range > 0.0 {
            vec![1.0, 1.0 / (1.0 + self.tempo_range), 1.0 + self.tempo_range]
        } else {
            vec![1.0]
        }
    }
}

/// The largest `bodies` setting (each body multiplies the mocap training views).
pub const MAX_BODIES: usize = 64;

impl Settings for PoseParams {
    /// The settings `set` accepts by name.
    const SETTINGS: &'static [&'static str] = &[
        "fps",
        "window",
        "window_step",
        "scale_window",
        "symmetric",
        "azimuth_step",
        "elevation_max",
        "elevation_step",
        "mirror",
        "noise",
        "svm_c",
        "svm_gamma",
        "svm_strategy",
        "svm_sample",
        "smoothing_window",
        "seed",
        "tempo_range",
        "bodies",
        "body_spread",
    ];

    fn set(&mut self, name: &str, value: SettingValue) -> Result<(), SettingError> {
        let v = Setting { name, value };
        let within = |x: f64, lo: f64, hi: f64| {
            if (lo..=hi).contains(&x) {
                Ok(x)
            } else {
                Err(SettingError::Invalid(format!(
                    "{name} must be in {lo}..={hi}, got {x}"
                )))
            }
        };
        let frames = |n: usize| within(n as f64, 0.0, MAX_FRAMES as f64).map(|x| x as usize);
        match name {
            "fps" => self.fps = v.rate()?,
            "window" => self.window = frames(v.count()?)?,
            "window_step" => self.window_step = frames(v.count()?)?.max(1),
            "scale_window" => self.scale_window = frames(v.count()?)?,
            "symmetric" => self.symmetric = v.int_in::<u8>()? != 0,
            "azimuth_step" => self.azimuth_step = within(v.float()?, 1.0, 360.0)?,
            "elevation_max" => self.elevation_max = within(v.float()?, 0.0, 90.0)?,
            "elevation_step" => self.elevation_step = within(v.float()?, 1.0, 90.0)?,
            "mirror" => self.mirror = v.int_in::<u8>()? != 0,
            "noise" => {
                let x = v.float()?;
                if !(x >= 0.0 && x.is_finite()) {
                    return Err(SettingError::Invalid(format!(
                        "noise must be 0 or more, got {x}"
                    )));
                }
                self.noise = x
            }
            "seed" => self.seed = v.int_in::<u64>()?,
            "tempo_range" => self.tempo_range = within(v.float()?, 0.0, 3.0)?,
            "bodies" => self.bodies = within(v.count()? as f64, 0.0, MAX_BODIES as f64)? as usize,
            "body_spread" => self.body_spread = within(v.float()?, 0.0, 1.0)?,
            "svm_c" | "svm_gamma" | "svm_strategy" => set_svm(&mut self.svm, &v)?,
            "svm_sample" => self.svm_sample = v.count()?,
            "smoothing_window" => self.smoothing_window = frames(v.count()?)?,
            _ => {
                return Err(SettingError::Unknown {
                    name: name.to_string(),
                    known: Self::SETTINGS,
                })
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_give_the_documented_window_and_views() {
        let p = PoseParams::default();
        assert_eq!(p.offsets(), vec![-12, -6, 0, 6, 12]);
        let v = p.views();
        assert_eq!(v.len(), 12 * 3);
        assert_eq!(v[0], (0.0, 0.0));
        assert_eq!(v[v.len() - 1], (330.0, 20.0));
    }

    #[test]
    fn settings_by_name_are_checked() {
        let mut p = PoseParams::default();
        p.set_all([
            ("noise".to_string(), SettingValue::Float(0.1)),
            ("mirror".to_string(), SettingValue::Int(0)),
            ("svm_c".to_string(), SettingValue::Int(3)),
        ])
        .unwrap();
        assert_eq!((p.noise, p.mirror, p.svm.c), (0.1, false, 3.0));
        let e = p
            .set("nosie", SettingValue::Int(1))
            .unwrap_err()
            .to_string();
        assert!(e.contains("\"nosie\"") && e.contains("noise"), "{e}");
        assert!(p.set("fps", SettingValue::Float(0.0)).is_err());
        assert!(p.set("noise", SettingValue::Float(f64::NAN)).is_err());
        // Sizes that would only exhaust memory are refused, not tried.
        for (name, value) in [
            ("window", SettingValue::Int(1 << 40)),
            ("scale_window", SettingValue::Int(1 << 40)),
            ("smoothing_window", SettingValue::Int(1 << 40)),
            ("azimuth_step", SettingValue::Float(1e-9)),
            ("elevation_step", SettingValue::Float(1e-9)),
            ("fps", SettingValue::Float(1e12)),
        ] {
            let e = p.set(name, value).unwrap_err().to_string();
            assert!(e.contains(name), "{e}");
        }
    }
}
