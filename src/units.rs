//! Unit conversions used at the edges of the library (config, command line).
//!
//! Inside the library every angle is in radians and every length in metres;
//! these helpers are the one place where degrees and millimetres appear.

/// Degrees to radians.
pub fn deg_to_rad(angle_deg: f64) -> f64 {
    angle_deg.to_radians()
}

/// Radians to degrees.
pub fn rad_to_deg(angle_rad: f64) -> f64 {
    angle_rad.to_degrees()
}

/// Metres to millimetres.
pub fn m_to_mm(length_m: f64) -> f64 {
    length_m * 1000.0
}

/// Millimetres to metres.
pub fn mm_to_m(length_mm: f64) -> f64 {
    length_mm / 1000.0
}

/// The rotation of URDF's and ROS's roll, pitch, yaw (radians): fixed axes
/// x, then y, then z, so R = Rz(yaw) · Ry(pitch) · Rx(roll).
pub fn rpy_rotation(roll_rad: f64, pitch_rad: f64, yaw_rad: f64) -> glam::DQuat {
    glam::DQuat::from_euler(glam::EulerRot::ZYX, yaw_rad, pitch_rad, roll_rad)
}

/// The roll, pitch, yaw (radians) of a rotation, as [`rpy_rotation`] takes
/// them; pitch within ±90°.
pub fn rotation_rpy(rotation: glam::DQuat) -> [f64; 3] {
    let (yaw, pitch, roll) = rotation.to_euler(glam::EulerRot::ZYX);
    [roll, pitch, yaw]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rpy_is_fixed_axes_x_then_y_then_z() {
        use glam::{DQuat, DVec3};
        let (r, p, y) = (0.3, -0.7, 2.1);
        let by_hand =
            DQuat::from_rotation_z(y) * DQuat::from_rotation_y(p) * DQuat::from_rotation_x(r);
        let q = rpy_rotation(r, p, y);
        assert!((q * DVec3::X - by_hand * DVec3::X).length() < 1e-12);
        assert!((q * DVec3::Y - by_hand * DVec3::Y).length() < 1e-12);
        let back = rotation_rpy(q);
        assert!((back[0] - r).abs() < 1e-12 && (back[1] - p).abs() < 1e-12);
        assert!((back[2] - y).abs() < 1e-12);
    }

    #[test]
    fn degrees_round_trip() {
        assert!((rad_to_deg(deg_to_rad(37.5)) - 37.5).abs() < 1e-12);
        assert!((deg_to_rad(180.0) - std::f64::consts::PI).abs() < 1e-15);
    }

    #[test]
    fn millimetres_round_trip() {
        assert_eq!(m_to_mm(0.25), 250.0);
        assert_eq!(mm_to_m(100.0), 0.1);
    }
}
