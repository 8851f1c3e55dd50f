//! BVH channels and the Euler-angle conversions they imply.

use glam::{DQuat, DVec3, EulerRot};

/// One BVH channel: a position component or a rotation about an axis (degrees).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Channel {
    Xposition,
    Yposition,
    Zposition,
    Xrotation,
    Yrotation,
    Zrotation,
}

impl Channel {
    /// The usual joint layout: rotations about Z, Y, X (BVH's most common order).
    pub const ZYX_ROTATION: [Channel; 3] =
        [Channel::Zrotation, Channel::Yrotation, Channel::Xrotation];

    /// The usual root layout: position X, Y, Z, then [`Channel::ZYX_ROTATION`].
    pub const ROOT_LAYOUT: [Channel; 6] = [
        Channel::Xposition,
        Channel::Yposition,
        Channel::Zposition,
        Channel::Zrotation,
        Channel::Yrotation,
        Channel::Xrotation,
    ];

    /// Parses a channel name case-insensitively ("Xposition", "zrotation", ...).
    pub fn parse(name: &str) -> Option<Channel> {
        const ALL: [Channel; 6] = [
            Channel::Xposition,
            Channel::Yposition,
            Channel::Zposition,
            Channel::Xrotation,
            Channel::Yrotation,
            Channel::Zrotation,
        ];
        ALL.into_iter()
            .find(|c| c.name().eq_ignore_ascii_case(name))
    }

    /// The channel's canonical BVH name.
    pub fn name(self) -> &'static str {
        match self {
            Channel::Xposition => "Xposition",
            Channel::Yposition => "Yposition",
            Channel::Zposition => "Zposition",
            Channel::Xrotation => "Xrotation",
            Channel::Yrotation => "Yrotation",
            Channel::Zrotation => "Zrotation",
        }
    }

    /// Axis index 0..3 (x, y, z).
    pub fn axis(self) -> usize {
        match self {
            Channel::Xposition | Channel::Xrotation => 0,
            Channel::Yposition | Channel::Yrotation => 1,
            Channel::Zposition | Channel::Zrotation => 2,
        }
    }

    /// True for the three rotation channels.
    pub fn is_rotation(self) -> bool {
        matches!(
            self,
            Channel::Xrotation | Channel::Yrotation | Channel::Zrotation
        )
    }

    /// The unit vector of the channel's axis.
    pub fn axis_vector(self) -> DVec3 {
        let mut v = DVec3::ZERO;
        v[self.axis()] = 1.0;
        v
    }
}

/// Rotation from rotation channel values in degrees, composed in channel order:
/// channels `a b c` give R = Ra * Rb * Rc (applied to column vectors, c first).
pub fn rotation_from_channels(axes: &[Channel], degrees: &[f64]) -> DQuat {
    let mut q = DQuat::IDENTITY;
    for (c, &d) in axes.iter().zip(degrees) {
        q *= DQuat::from_axis_angle(c.axis_vector(), d.to_radians());
    }
    q
}

/// The glam Euler order for three distinct rotation axes in channel order, if any.
fn euler_order(axes: &[Channel]) -> Option<EulerRot> {
    let key: Vec<usize> = axes.iter().map(|c| c.axis()).collect();
    Some(match key.as_slice() {
        [0, 1, 2] => EulerRot::XYZ,
        [0, 2, 1] => EulerRot::XZY,
        [1, 0, 2] => EulerRot::YXZ,
        [1, 2, 0] => EulerRot::YZX,
        [2, 0, 1] => EulerRot::ZXY,
        [2, 1, 0] => EulerRot::ZYX,
        _ => return None,
    })
}

/// True when `rotation_to_channels` can represent any rotation with these axes.
pub fn can_represent_any(axes: &[Channel]) -> bool {
    axes.len() == 3 && euler_order(axes).is_some()
}

/// Angles in degrees, in channel order, that reproduce `q` through `rotation_from_channels`.
/// Three distinct axes represent any rotation; a single axis keeps the twist about it
/// (exact when `q` turns about that axis only). Other layouts return `None`.
pub fn rotation_to_channels(axes: &[Channel], q: DQuat) -> Option<Vec<f64>> {
    match axes.len() {
        0 => Some(Vec::new()),
        1 => {
            let axis = axes[0].axis_vector();
            let along = DVec3::new(q.x, q.y, q.z).dot(axis);
            Some(vec![(2.0 * along.atan2(q.w)).to_degrees()])
        }
        3 => {
            let order = euler_order(axes)?;
            let (a, b, c) = q.to_euler(order);
            Some(vec![a.to_degrees(), b.to_degrees(), c.to_degrees()])
        }
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use Channel::*;

    #[test]
    fn every_tait_bryan_order_round_trips() {
        let orders = [
            [Xrotation, Yrotation, Zrotation],
            [Xrotation, Zrotation, Yrotation],
            [Yrotation, Xrotation, Zrotation],
            [Yrotation, Zrotation, Xrotation],
            [Zrotation, Xrotation, Yrotation],
            [Zrotation, Yrotation, Xrotation],
        ];
        let angles = [31.0, -47.0, 122.0];
        for axes in orders {
            let q = rotation_from_channels(&axes, &angles);
            let back = rotation_to_channels(&axes, q).unwrap();
            let q2 = rotation_from_channels(&axes, &back);
            assert!(q.dot(q2).abs() > 1.0 - 1e-12, "{axes:?}");
        }
    }

    #[test]
    fn channel_order_means_first_axis_outermost() {
        // "Zrotation Xrotation": R = Rz(90) * Rx(90); applied to +Y gives Rz(Rx(+Y)) = Rz(+Z) = +Z.
        let q = rotation_from_channels(&[Zrotation, Xrotation], &[90.0, 90.0]);
        let v = q * DVec3::Y;
        assert!((v - DVec3::Z).length() < 1e-12, "{v}");
    }

    #[test]
    fn single_axis_extracts_the_angle() {
        let q = rotation_from_channels(&[Zrotation], &[-73.5]);
        let a = rotation_to_channels(&[Zrotation], q).unwrap();
        assert!((a[0] + 73.5).abs() < 1e-9);
    }
}
