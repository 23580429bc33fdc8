//! The step-to-step LIP foot-placement law used by `lipmpc walk`: predict the CoM state at the
//! end of the current step and place the next foot so that, one step later, the CoM reaches the
//! periodic gait's boundary velocity (sagittal speed and lateral sway) in the new heading frame.
use super::estimator::EstimatedState;

/// Gait parameters of the LIP.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lip {
    /// CoM height H (m).
    pub height: f64,
    /// Step time T (s).
    pub step_time: f64,
    pub gravity: f64,
    /// Lateral foot spacing (m), ankle to ankle.
    pub width: f64,
}

impl Lip {
    pub fn omega(&self) -> f64 {
        (self.gravity / self.height).sqrt()
    }

    /// CoM state relative to the stance foot after time `t` of LIP motion.
    pub fn propagate(&self, x: f64, v: f64, t: f64) -> (f64, f64) {
        let w = self.omega();
        let (c, s) = ((w * t).cosh(), (w * t).sinh());
        (x * c + v / w * s, x * w * s + v * c)
    }

    /// Landing point for the swing foot of the current step so that the next step (on that foot)
    /// ends at the periodic gait of forward speed `speed` in the heading `heading_next`.
    pub fn landing(&self, est: &EstimatedState, speed: f64, heading_next: f64) -> [f64; 2] {
        let w = self.omega();
        let t_left = (self.step_time - est.time_in_step).max(0.0);
        let p = est.stance_foot_pos;
        let (x_end, vx_end) = self.propagate(est.com[0] - p[0], est.com_vel[0], t_left);
        let (y_end, vy_end) = self.propagate(est.com[1] - p[1], est.com_vel[1], t_left);
        let com_end = [p[0] + x_end, p[1] + y_end];
        // Velocity at the end of the step in the next heading frame.
        let (c, s) = (heading_next.cos(), heading_next.sin());
        let v_fwd = c * vx_end + s * vy_end;
        let v_lat = -s * vx_end + c * vy_end;
        let wt = w * self.step_time;
        let half = wt / 2.0;
        // Periodic boundary velocities of the next step.
        let stride = speed * self.step_time;
        let v_fwd_target = stride / 2.0 * w / half.tanh();
        let next_stance = est.stance.other();
        let b = self.width / 2.0;
        let v_lat_target = -next_stance.sign() * b * w * half.tanh();
        let rel = |v_target: f64, v: f64| (v_target - v * wt.cosh()) / (w * wt.sinh());
        let fwd = -rel(v_fwd_target, v_fwd);
        let mut lat = -rel(v_lat_target, v_lat);
        // Keep the feet from crossing: at least 0.05 m out from the CoM on the swing side.
        let sigma = next_stance.sign();
        if sigma * lat < 0.05 {
            lat = sigma * 0.05;
        }
        [com_end[0] + c * fwd - s * lat, com_end[1] + s * fwd + c * lat]
    }
}

/// A walking command of `lipmpc walk`: forward speed and turn rate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WalkCommand {
    pub speed: f64,
    /// Heading change per step (rad).
    pub turn_per_step: f64,
}

