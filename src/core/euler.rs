//! Euler angles of the plain-text log format: degrees, rotation = Ry(ry) · Rx(rx) · Rz(rz)
//! (intrinsic Y, then X, then Z). Only the log reader/writer should need this.

use glam::{DMat3, DQuat};

/// The rotation `Ry(ry) * Rx(rx) * Rz(rz)` for angles in degrees.
pub fn quat_from_euler_deg(rx: f64, ry: f64, rz: f64) -> DQuat {
    DQuat::from_rotation_y(ry.to_radians())
        * DQuat::from_rotation_x(rx.to_radians())
        * DQuat::from_rotation_z(rz.to_radians())
}

/// Angles `(rx, ry, rz)` in degrees with `Ry(ry) * Rx(rx) * Rz(rz) == q`;
/// `rx` in [-90, 90], the others in (-180, 180]. At gimbal lock (`rx = ±90`) `rz` is 0.
pub fn euler_deg_from_quat(q: DQuat) -> (f64, f64, f64) {
    let m = DMat3::from_quat(q.normalize());
    // Row r, column c of the matrix (glam stores columns).
    let at = |r: usize, c: usize| m.col(c)[r];
    let sx = (-at(1, 2)).clamp(-1.0, 1.0);
    let rx = sx.asin();
    let (ry, rz) = if sx.abs() < 1.0 - 1e-12 {
        (at(0, 2).atan2(at(2, 2)), at(1, 0).atan2(at(1, 1)))
    } else {
        ((-at(2, 0)).atan2(at(0, 0)), 0.0)
    };
    (rx.to_degrees(), ry.to_degrees(), rz.to_degrees())
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The rotation built from explicit axis matrices, independent of the quaternion path.
    fn naive(rx: f64, ry: f64, rz: f64) -> DMat3 {
        let (sx, cx) = rx.to_radians().sin_cos();
        let (sy, cy) = ry.to_radians().sin_cos();
        let (sz, cz) = rz.to_radians().sin_cos();
        let mx = DMat3::from_cols_array(&[1.0, 0.0, 0.0, 0.0, cx, sx, 0.0, -sx, cx]);
        let my = DMat3::from_cols_array(&[cy, 0.0, -sy, 0.0, 1.0, 0.0, sy, 0.0, cy]);
        let mz = DMat3::from_cols_array(&[cz, sz, 0.0, -sz, cz, 0.0, 0.0, 0.0, 1.0]);
        my * mx * mz
    }

    #[test]
    fn single_axis_angles_are_the_right_axes() {
        let q = quat_from_euler_deg(0.0, 90.0, 0.0);
        let v = q * glam::DVec3::Z;
        assert!(
            (v - glam::DVec3::X).length() < 1e-12,
            "Ry(90) takes +Z to +X, got {v}"
        );
    }

    proptest! {
        #[test]
        fn matches_the_matrix_product_and_round_trips(
            rx in -89.0f64..89.0, ry in -179.0f64..179.0, rz in -179.0f64..179.0
        ) {
            let q = quat_from_euler_deg(rx, ry, rz);
            let m = DMat3::from_quat(q);
            prop_assert!(m.abs_diff_eq(naive(rx, ry, rz), 1e-12));
            let (ax, ay, az) = euler_deg_from_quat(q);
            prop_assert!((ax - rx).abs() < 1e-7 && (ay - ry).abs() < 1e-7 && (az - rz).abs() < 1e-7,
                "{:?} vs {:?}", (ax, ay, az), (rx, ry, rz));
        }

        #[test]
        fn any_rotation_survives_angles_and_back(x in -1.0f64..1.0, y in -1.0f64..1.0, z in -1.0f64..1.0, w in -1.0f64..1.0) {
            let q = DQuat::from_xyzw(x, y, z, w);
            prop_assume!(q.length() > 0.1);
            let q = q.normalize();
            let (rx, ry, rz) = euler_deg_from_quat(q);
            let back = quat_from_euler_deg(rx, ry, rz);
            prop_assert!(back.angle_between(q) < 1e-6);
        }
    }
}
