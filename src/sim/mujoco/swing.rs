//! Swing-foot and orientation references: a quintic that re-plans from the current reference
//! state whenever the landing point moves (so a 20 Hz planner can retarget mid-step smoothly),
//! minimum-jerk blends and the lift profile, and small rotation helpers.

/// Fifth-order polynomial from (p, v, a) now to (goal, 0, 0) after `tau`, evaluated `dt` ahead.
pub fn quintic_step(s: [f64; 3], goal: f64, tau: f64, dt: f64) -> [f64; 3] {
    if tau <= dt {
        return [goal, 0.0, 0.0];
    }
    let [p, v, a] = s;
    let (t2, t3) = (tau * tau, tau * tau * tau);
    let d = goal - p;
    let c3 = (10.0 * d - 6.0 * v * tau - 1.5 * a * t2) / t3;
    let c4 = (-15.0 * d + 8.0 * v * tau + 1.5 * a * t2) / (t3 * tau);
    let c5 = (6.0 * d - 3.0 * v * tau - 0.5 * a * t2) / (t3 * t2);
    let t = dt;
    [
        p + v * t + 0.5 * a * t * t + c3 * t.powi(3) + c4 * t.powi(4) + c5 * t.powi(5),
        v + a * t + 3.0 * c3 * t * t + 4.0 * c4 * t.powi(3) + 5.0 * c5 * t.powi(4),
        a + 6.0 * c3 * t + 12.0 * c4 * t * t + 20.0 * c5 * t.powi(3),
    ]
}

/// Minimum-jerk blend s -> [0, 1] with its first two derivatives in s.
pub fn min_jerk(s: f64) -> (f64, f64, f64) {
    let s = s.clamp(0.0, 1.0);
    (
        10.0 * s.powi(3) - 15.0 * s.powi(4) + 6.0 * s.powi(5),
        30.0 * s * s - 60.0 * s.powi(3) + 30.0 * s.powi(4),
        60.0 * s - 180.0 * s * s + 120.0 * s.powi(3),
    )
}

/// Lift profile 64 s^3 (1-s)^3 (peak 1 at mid-swing) and its derivatives in s.
pub fn lift(s: f64) -> (f64, f64, f64) {
    let s = s.clamp(0.0, 1.0);
    let u = 1.0 - s;
    (
        64.0 * s.powi(3) * u.powi(3),
        64.0 * (3.0 * s * s * u.powi(3) - 3.0 * s.powi(3) * u * u),
        64.0 * (6.0 * s * u.powi(3) - 18.0 * s * s * u * u + 6.0 * s.powi(3) * u),
    )
}

/// Row-major rotation matrix of a turn by `yaw` (rad) about the z axis.
pub fn rot_z(yaw: f64) -> [f64; 9] {
    let (c, s) = (yaw.cos(), yaw.sin());
    [c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0]
}

/// Orientation error (world frame) taking `r` to `rd`, both row-major: ½ Σ r_i × rd_i over columns.
pub fn rot_error(r: &[f64; 9], rd: &[f64; 9]) -> [f64; 3] {
    let mut e = [0.0; 3];
    for j in 0..3 {
        let a = [r[j], r[3 + j], r[6 + j]];
        let b = [rd[j], rd[3 + j], rd[6 + j]];
        e[0] += 0.5 * (a[1] * b[2] - a[2] * b[1]);
        e[1] += 0.5 * (a[2] * b[0] - a[0] * b[2]);
        e[2] += 0.5 * (a[0] * b[1] - a[1] * b[0]);
    }
    e
}

/// Angle `a` (rad) wrapped to [-π, π).
pub fn wrap(a: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    (a + std::f64::consts::PI).rem_euclid(tau) - std::f64::consts::PI
}


#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quintic_reaches_the_goal_at_rest_and_follows_a_moved_goal() {
        let dt = 0.001;
        let mut s = [0.0, 0.0, 0.0];
        let mut t = 0.0;
        while t < 0.4 - 1e-9 {
            let goal = if t < 0.15 { 0.2 } else { 0.3 };
            let next = quintic_step(s, goal, 0.4 - t, dt);
            assert!((next[0] - s[0]).abs() < 0.01, "jump at t = {t}");
            s = next;
            t += dt;
        }
        assert!((s[0] - 0.3).abs() < 1e-9 && s[1].abs() < 1e-6 && s[2].abs() < 1e-3, "{s:?}");
    }

    #[test]
    fn blends_start_and_end_at_rest() {
        assert_eq!(min_jerk(0.0), (0.0, 0.0, 0.0));
        let (p, v, a) = min_jerk(1.0);
        assert!((p - 1.0).abs() < 1e-12 && v.abs() < 1e-12 && a.abs() < 1e-9);
        assert!((lift(0.5).0 - 1.0).abs() < 1e-12);
        assert_eq!(lift(0.0).0, 0.0);
        assert!(lift(1.0).0.abs() < 1e-12 && lift(1.0).1.abs() < 1e-12);
    }

    #[test]
    fn rotation_error_is_the_axis_angle_for_small_turns() {
        let e = rot_error(&rot_z(0.0), &rot_z(0.01));
        assert!((e[2] - 0.01).abs() < 1e-5 && e[0].abs() < 1e-12 && e[1].abs() < 1e-12);
        assert!((wrap(2.0 * std::f64::consts::PI + 0.5) - 0.5).abs() < 1e-12);
        assert!((wrap(-0.5 - 4.0 * std::f64::consts::PI) + 0.5).abs() < 1e-12);
    }
}
