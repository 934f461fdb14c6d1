//! Planar poses and their composition with body-frame increments.

use simx_geometry::{wrap_to_pi, Frame};

/// A planar pose `[x, y, yaw]`: metres, metres, radians (counter-clockwise).
pub type Pose = [f64; 3];

/// A body-frame increment `[dx, dy, dyaw]`: the motion of one step expressed
/// in the frame the robot had at the start of the step.
pub type Increment = [f64; 3];

/// `pose` moved by `inc`, with the midpoint rule the server's world uses
/// (`simx_server::world::integrate`): the translation is rotated by the
/// heading halfway through the step. Yaw wrapped to [−π, π).
pub fn compose(pose: Pose, inc: Increment) -> Pose {
    let (s, c) = libm::sincos(pose[2] + 0.5 * inc[2]);
    [
        pose[0] + (c * inc[0] - s * inc[1]),
        pose[1] + (s * inc[0] + c * inc[1]),
        wrap_to_pi(pose[2] + inc[2]),
    ]
}

/// The Jacobians of [`compose`]: `(Fx, Fv)`, with respect to the pose and to
/// the increment (row-major 3×3). Corke's `Bicycle.Fx` / `Fv` for this model.
pub fn compose_jacobians(pose: Pose, inc: Increment) -> ([[f64; 3]; 3], [[f64; 3]; 3]) {
    let (s, c) = libm::sincos(pose[2] + 0.5 * inc[2]);
    let dxdt = -s * inc[0] - c * inc[1];
    let dydt = c * inc[0] - s * inc[1];
    let fx = [[1.0, 0.0, dxdt], [0.0, 1.0, dydt], [0.0, 0.0, 1.0]];
    let fv = [[c, -s, 0.5 * dxdt], [s, c, 0.5 * dydt], [0.0, 0.0, 1.0]];
    (fx, fv)
}

/// The body-frame increment that takes `from` to `to` under [`compose`]
/// (its inverse): `compose(from, between(from, to)) == to` up to rounding.
pub fn between(from: Pose, to: Pose) -> Increment {
    let dyaw = wrap_to_pi(to[2] - from[2]);
    let (s, c) = libm::sincos(from[2] + 0.5 * dyaw);
    let (wx, wy) = (to[0] - from[0], to[1] - from[1]);
    [c * wx + s * wy, -s * wx + c * wy, dyaw]
}

/// A point given in the frame of `pose`, in the world.
pub fn to_world(pose: Pose, p: [f64; 2]) -> [f64; 2] {
    frame(pose).to_world(p)
}

/// The frame of `pose`, its heading's sine and cosine worked out once: for
/// placing many points (a scan's) in the world, each as [`to_world`] does.
pub fn frame(pose: Pose) -> Frame {
    Frame::new([pose[0], pose[1]], pose[2])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_frame_places_points_as_to_world_does_bit_for_bit() {
        let pose = [1.5, -0.25, 2.7];
        let placed = frame(pose);
        for p in [[0.0, 0.0], [0.3, -4.9], [-1e-9, 2.0], [1234.5, 0.001]] {
            let (s, c) = libm::sincos(pose[2]);
            let direct = [pose[0] + c * p[0] - s * p[1], pose[1] + s * p[0] + c * p[1]];
            assert_eq!(placed.to_world(p), direct);
            assert_eq!(to_world(pose, p), direct);
        }
    }

    #[test]
    fn between_inverts_compose() {
        let a = [1.0, -2.0, 3.0];
        let inc = [0.03, -0.01, 0.4];
        let b = compose(a, inc);
        let back = between(a, b);
        for i in 0..3 {
            assert!((back[i] - inc[i]).abs() < 1e-12, "{back:?}");
        }
    }

    #[test]
    fn jacobians_match_finite_differences() {
        let pose = [0.3, 0.2, 2.5];
        let inc = [0.05, 0.02, -0.3];
        let (fx, fv) = compose_jacobians(pose, inc);
        let h = 1e-7;
        for j in 0..3 {
            let (mut p, mut q) = (pose, inc);
            p[j] += h;
            q[j] += h;
            let (a, b, base) = (compose(p, inc), compose(pose, q), compose(pose, inc));
            for i in 0..3 {
                let da = wrap_to_pi(a[i] - base[i]) / h;
                let db = wrap_to_pi(b[i] - base[i]) / h;
                assert!((da - fx[i][j]).abs() < 1e-5, "Fx[{i}][{j}]");
                assert!((db - fv[i][j]).abs() < 1e-5, "Fv[{i}][{j}]");
            }
        }
    }
}
