//! The velocity-tracking gait planner of the hierarchical baseline: one-step LIP foot placement
//! that reaches a commanded forward speed and an alternating lateral speed at the end of the
//! next step, in the heading frame of that step, with the step clipped to the leg's reach.

/// Inputs of one foot placement.
#[derive(Clone, Copy, Debug)]
pub struct GaitTarget {
    /// Forward (longitudinal) speed wanted at the end of the next step.
    pub forward: f64,
    /// Lateral speed wanted at the end of the next step (signed: left of the heading is positive).
    pub lateral: f64,
    /// Heading at the end of the next step (the frame of the two speeds).
    pub heading: f64,
}

/// Foot position for the next step from the end-of-current-step state `x0 = [px, vx, py, vy, _]`.
/// Per axis `v_1 = beta s (p_0 - f) + c v_0`, solved for `f`, then `|p_0 - f| <= reach`.
pub fn place_foot(x0: &[f64; 5], target: &GaitTarget, beta: f64, step_duration: f64, reach: f64) -> [f64; 2] {
    let (c, s) = ((beta * step_duration).cosh(), (beta * step_duration).sinh());
    let (sn, cs) = target.heading.sin_cos();
    let vdes = [cs * target.forward - sn * target.lateral, sn * target.forward + cs * target.lateral];
    let mut off = [(vdes[0] - c * x0[1]) / (beta * s), (vdes[1] - c * x0[3]) / (beta * s)];
    let len = (off[0] * off[0] + off[1] * off[1]).sqrt();
    if len > reach {
        off = [off[0] * reach / len, off[1] * reach / len];
    }
    [x0[0] - off[0], x0[2] - off[1]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reaches_commanded_velocity_when_within_reach() {
        let beta = 9.81f64.sqrt();
        let x0 = [1.0, 0.5, 2.0, -0.2, 0.0];
        let t = GaitTarget { forward: 0.6, lateral: 0.25, heading: 0.7 };
        let f = place_foot(&x0, &t, beta, 0.4, 0.3);
        let (c, s) = ((beta * 0.4).cosh(), (beta * 0.4).sinh());
        let v1 = [beta * s * (x0[0] - f[0]) + c * x0[1], beta * s * (x0[2] - f[1]) + c * x0[3]];
        let (sn, cs) = 0.7f64.sin_cos();
        assert!((cs * v1[0] + sn * v1[1] - 0.6).abs() < 1e-12);
        assert!((-sn * v1[0] + cs * v1[1] - 0.25).abs() < 1e-12);
    }

    #[test]
    fn clipped_to_reach() {
        let beta = 9.81f64.sqrt();
        let x0 = [0.0, 3.0, 0.0, 0.0, 0.0];
        let f = place_foot(&x0, &GaitTarget { forward: 0.4, lateral: 0.2, heading: 0.0 }, beta, 0.4, 0.3);
        assert!(((f[0] * f[0] + f[1] * f[1]).sqrt() - 0.3).abs() < 1e-12);
    }
}
