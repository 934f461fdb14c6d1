//! Quaternions from CoppeliaSim's Euler angles.

/// The unit quaternion `[x, y, z, w]` of the rotation R = Rx(α)·Ry(β)·Rz(γ)
/// (CoppeliaSim's Euler angles: about its own x, then its new y, then its
/// new z; manual, positionOrientationTransformation.htm), i.e. the
/// product qx(α)·qy(β)·qz(γ).
pub fn quaternion_from_euler([a, b, c]: [f64; 3]) -> [f64; 4] {
    let (sa, ca) = libm::sincos(a / 2.0);
    let (sb, cb) = libm::sincos(b / 2.0);
    let (sc, cc) = libm::sincos(c / 2.0);
    [
        sa * cb * cc + ca * sb * sc,
        ca * sb * cc - sa * cb * sc,
        ca * cb * sc + sa * sb * cc,
        ca * cb * cc - sa * sb * sc,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    type M = [[f64; 3]; 3];

    fn mul(a: &M, b: &M) -> M {
        let mut m = [[0.0; 3]; 3];
        for (i, row) in m.iter_mut().enumerate() {
            for (j, cell) in row.iter_mut().enumerate() {
                *cell = (0..3).map(|k| a[i][k] * b[k][j]).sum();
            }
        }
        m
    }

    fn euler_matrix([a, b, c]: [f64; 3]) -> M {
        let (sa, ca) = libm::sincos(a);
        let (sb, cb) = libm::sincos(b);
        let (sc, cc) = libm::sincos(c);
        let rx = [[1.0, 0.0, 0.0], [0.0, ca, -sa], [0.0, sa, ca]];
        let ry = [[cb, 0.0, sb], [0.0, 1.0, 0.0], [-sb, 0.0, cb]];
        let rz = [[cc, -sc, 0.0], [sc, cc, 0.0], [0.0, 0.0, 1.0]];
        mul(&mul(&rx, &ry), &rz)
    }

    fn quaternion_matrix([x, y, z, w]: [f64; 4]) -> M {
        [
            [
                1.0 - 2.0 * (y * y + z * z),
                2.0 * (x * y - z * w),
                2.0 * (x * z + y * w),
            ],
            [
                2.0 * (x * y + z * w),
                1.0 - 2.0 * (x * x + z * z),
                2.0 * (y * z - x * w),
            ],
            [
                2.0 * (x * z - y * w),
                2.0 * (y * z + x * w),
                1.0 - 2.0 * (x * x + y * y),
            ],
        ]
    }

    #[test]
    fn the_quaternion_rotates_as_the_euler_matrix() {
        // A small deterministic sweep of angles, the Hokuyo's (π/2, ∓π/3, 0) among them.
        let third = std::f64::consts::FRAC_PI_3;
        let mut cases = vec![[std::f64::consts::FRAC_PI_2, -third, 0.0], [0.0, 0.0, 1.0]];
        for i in 0..50 {
            let t = f64::from(i);
            cases.push([
                libm::sin(t) * 3.0,
                libm::cos(1.7 * t) * 1.5,
                libm::sin(0.3 * t + 1.0) * 3.0,
            ]);
        }
        for e in cases {
            let q = quaternion_from_euler(e);
            let norm: f64 = q.iter().map(|v| v * v).sum();
            assert!((norm - 1.0).abs() < 1e-12);
            let (a, b) = (euler_matrix(e), quaternion_matrix(q));
            for i in 0..3 {
                for j in 0..3 {
                    assert!((a[i][j] - b[i][j]).abs() < 1e-12, "{e:?}");
                }
            }
        }
    }

    #[test]
    fn a_yaw_is_a_rotation_about_z() {
        let q = quaternion_from_euler([0.0, 0.0, std::f64::consts::PI]);
        assert!(q[0].abs() < 1e-15 && q[1].abs() < 1e-15);
        assert!((q[2] - 1.0).abs() < 1e-15 && q[3].abs() < 1e-15);
    }
}
