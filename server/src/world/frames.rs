//! 3-D frames as V-REP reports them: positions and Euler angles α, β, γ with
//! R = Rx(α)·Ry(β)·Rz(γ).

use parry2d_f64::na::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion};

/// A rigid 3-D transform.
pub type Frame = Isometry3<f64>;

/// The frame at `(x, y, z)` with V-REP Euler angles `(alpha, beta, gamma)`, radians.
pub fn frame_from_euler(position: [f64; 3], euler: [f64; 3]) -> Frame {
    // Built from libm's sines and cosines rather than nalgebra's axis-angle
    // constructors, which use the platform's libm.
    let (sa, ca) = libm::sincos(euler[0]);
    let (sb, cb) = libm::sincos(euler[1]);
    let (sc, cc) = libm::sincos(euler[2]);
    let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, ca, -sa, 0.0, sa, ca);
    let ry = Matrix3::new(cb, 0.0, sb, 0.0, 1.0, 0.0, -sb, 0.0, cb);
    let rz = Matrix3::new(cc, -sc, 0.0, sc, cc, 0.0, 0.0, 0.0, 1.0);
    let r = Rotation3::from_matrix_unchecked(rx * ry * rz);
    Isometry3::from_parts(
        Translation3::new(position[0], position[1], position[2]),
        UnitQuaternion::from_rotation_matrix(&r),
    )
}

/// The planar pose `(x, y, yaw)` lifted to height `z`.
pub fn planar_frame(x: f64, y: f64, z: f64, yaw: f64) -> Frame {
    frame_from_euler([x, y, z], [0.0, 0.0, yaw])
}

/// V-REP Euler angles `(alpha, beta, gamma)` of a rotation, radians.
pub fn euler_of(frame: &Frame) -> [f64; 3] {
    let m: Matrix3<f64> = *frame.rotation.to_rotation_matrix().matrix();
    // R = Rx(a)Ry(b)Rz(c): R[0][2] = sin b, R[1][2] = -sin a cos b, R[2][2] = cos a cos b,
    // R[0][1] = -cos b sin c, R[0][0] = cos b cos c.
    let sb = m[(0, 2)].clamp(-1.0, 1.0);
    let b = libm::asin(sb);
    if sb.abs() < 1.0 - 1e-12 {
        let a = libm::atan2(-m[(1, 2)], m[(2, 2)]);
        let c = libm::atan2(-m[(0, 1)], m[(0, 0)]);
        [a, b, c]
    } else {
        // Gimbal lock: put everything into alpha.
        let a = libm::atan2(m[(2, 1)], m[(1, 1)]);
        [a, b, 0.0]
    }
}

/// Position of a frame, metres.
pub fn position_of(frame: &Frame) -> [f64; 3] {
    let t = frame.translation.vector;
    [t.x, t.y, t.z]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn euler_round_trip() {
        for e in [
            [0.0, 0.0, 1.0],
            [std::f64::consts::FRAC_PI_2, -1.0, 0.0],
            [0.3, -0.2, 2.5],
        ] {
            let f = frame_from_euler([1.0, 2.0, 3.0], e);
            let back = euler_of(&f);
            for k in 0..3 {
                assert!((back[k] - e[k]).abs() < 1e-9, "{e:?} -> {back:?}");
            }
        }
    }
}
