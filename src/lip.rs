//! The 3D Linear Inverted Pendulum with heading (spec §1).
//!
//! State `x = [px, vx, py, vy, theta]`, control `u = [fx, fy, omega]`. Per axis the step map is
//! `[p; v]+ = [[c, s/beta], [beta s, c]] [p; v] + [1 - c; -beta s] f`, the exact solution of
//! `p'' = beta^2 (p - f)` over one step `T`, and `theta+ = theta + omega`.

use crate::params::RobotParams;
use serde::{Deserialize, Serialize};

/// State dimension.
pub const NX: usize = 5;
/// Control dimension.
pub const NU: usize = 3;

/// Which foot is the stance foot for a step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Stance {
    /// The left foot.
    Left,
    /// The right foot.
    Right,
}

impl Stance {
    /// The other foot.
    pub fn other(self) -> Stance {
        match self {
            Stance::Left => Stance::Right,
            Stance::Right => Stance::Left,
        }
    }

    /// Foot of `u_k` when `u_0` is `self` (feet alternate).
    pub fn at_step(self, k: usize) -> Stance {
        if k.is_multiple_of(2) {
            self
        } else {
            self.other()
        }
    }

    /// Side of the lateral speed `lat_{k+1}` after `u_k` lands this foot (spec §2): `+1` for
    /// the right foot (`vy_min <= lat <= vy_max`), `-1` for the left (`-vy_max <= lat <= -vy_min`).
    pub fn lateral_side(self) -> f64 {
        match self {
            Stance::Right => 1.0,
            Stance::Left => -1.0,
        }
    }

    /// Parses `"left"` / `"right"`.
    pub fn parse(s: &str) -> Option<Stance> {
        match s {
            "left" => Some(Stance::Left),
            "right" => Some(Stance::Right),
            _ => None,
        }
    }

    /// `"left"` / `"right"`, the inverse of [`Stance::parse`].
    pub fn as_str(self) -> &'static str {
        match self {
            Stance::Left => "left",
            Stance::Right => "right",
        }
    }
}

/// The pendulum's constants: `beta = sqrt(g/H)`, `c = cosh(beta T)`, `s = sinh(beta T)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lip {
    /// `beta = sqrt(g/H)` (1/s).
    pub beta: f64,
    /// Step duration `T` (s).
    pub step_duration: f64,
    /// `cosh(beta T)`.
    pub c: f64,
    /// `sinh(beta T)`.
    pub s: f64,
}

impl Lip {
    /// Assumes validated parameters (see [`RobotParams::validate`]).
    pub fn new(robot: &RobotParams) -> Lip {
        let beta = (robot.gravity / robot.com_height).sqrt();
        let bt = beta * robot.step_duration;
        Lip { beta, step_duration: robot.step_duration, c: bt.cosh(), s: bt.sinh() }
    }

    /// Per-axis state matrix `[[c, s/beta], [beta s, c]]`.
    pub fn a_axis(&self) -> [[f64; 2]; 2] {
        [[self.c, self.s / self.beta], [self.beta * self.s, self.c]]
    }

    /// Per-axis foot column `[1 - c, -beta s]`.
    pub fn b_axis(&self) -> [f64; 2] {
        [1.0 - self.c, -self.beta * self.s]
    }

    /// Full `A` (5x5, row-major).
    pub fn a_matrix(&self) -> [[f64; NX]; NX] {
        let a = self.a_axis();
        let mut m = [[0.0; NX]; NX];
        for (off, _) in [(0, ()), (2, ())] {
            for i in 0..2 {
                for j in 0..2 {
                    m[off + i][off + j] = a[i][j];
                }
            }
        }
        m[4][4] = 1.0;
        m
    }

    /// Full `B` (5x3, row-major).
    pub fn b_matrix(&self) -> [[f64; NU]; NX] {
        let b = self.b_axis();
        let mut m = [[0.0; NU]; NX];
        m[0][0] = b[0];
        m[1][0] = b[1];
        m[2][1] = b[0];
        m[3][1] = b[1];
        m[4][2] = 1.0;
        m
    }

    /// One step: `A x + B u`.
    pub fn step(&self, x: &[f64; NX], u: &[f64; NU]) -> [f64; NX] {
        let (a, b) = (self.a_axis(), self.b_axis());
        let axis = |p: f64, v: f64, f: f64| {
            [a[0][0] * p + a[0][1] * v + b[0] * f, a[1][0] * p + a[1][1] * v + b[1] * f]
        };
        let [px, vx] = axis(x[0], x[1], u[0]);
        let [py, vy] = axis(x[2], x[3], u[1]);
        [px, vx, py, vy, x[4] + u[2]]
    }

    /// The step `u_ref` with its feet moved to put a state `x` that strayed from `x_ref` back on
    /// the reference's divergent component of motion (`xi = p + v / beta`, which the step
    /// multiplies by `e^(beta T)`): per axis `f = f_ref + e^(beta T) / (e^(beta T) - 1) (xi -
    /// xi_ref)`, after which `xi` is `xi_ref`'s successor again. The convergent component
    /// decays by `e^(-beta T)` and the heading does not grow, so following a planned trajectory
    /// this way keeps a rollout within its round-off of the plan, where the open-loop rollout
    /// multiplies the round-off by about 3.5 per step (default pendulum). Why: a plan is its
    /// controls (spec section 4), rolled out from `x_0` in double precision.
    pub fn track(&self, x: &[f64; NX], x_ref: &[f64; NX], u_ref: &[f64; NU]) -> [f64; NU] {
        let e = self.c + self.s;
        let gain = e / (e - 1.0);
        let xi = |p: usize| (x[p] - x_ref[p]) + (x[p + 1] - x_ref[p + 1]) / self.beta;
        [u_ref[0] + gain * xi(0), u_ref[1] + gain * xi(2), u_ref[2]]
    }

    /// CoM position after one step, as a function of `x` and `u` (used by the DCBF rows).
    pub fn next_position(&self, x: &[f64], u: &[f64]) -> [f64; 2] {
        let (a, b) = (self.a_axis(), self.b_axis());
        [a[0][0] * x[0] + a[0][1] * x[1] + b[0] * u[0], a[0][0] * x[2] + a[0][1] * x[3] + b[0] * u[1]]
    }

    /// Extra inflation of the in-step rows with `samples` instants per step: the CoM path bends
    /// between two instants `dt = T / (samples + 1)` apart by at most `|p''| dt^2 / 8`, and
    /// `|p''| = beta^2 |p - f|`, taken at `|p - f| = leg_reach`. The distance to a convex region
    /// is convex along straight lines, so a path that keeps this much clearance at the instants
    /// stays out between them (exactly so for circles, to within the ellipse's offset otherwise).
    pub fn in_step_allowance(&self, samples: usize, leg_reach: f64) -> f64 {
        let dt = self.step_duration / (samples + 1) as f64;
        self.beta * self.beta * leg_reach * dt * dt / 8.0
    }

    /// The continuous LIP about the stance foot `foot` over `t >= 0` seconds: used to predict
    /// the end-of-step state from the current state and the time left in the step. The heading
    /// is passed through unchanged (the caller gives the heading the step ends with).
    pub fn predict_in_step(&self, state: &[f64; NX], foot: [f64; 2], t: f64) -> [f64; NX] {
        let (ch, sh) = ((self.beta * t).cosh(), (self.beta * t).sinh());
        let axis = |p: f64, v: f64, f: f64| {
            let e = p - f;
            [f + e * ch + v * sh / self.beta, e * self.beta * sh + v * ch]
        };
        let [px, vx] = axis(state[0], state[1], foot[0]);
        let [py, vy] = axis(state[2], state[3], foot[1]);
        [px, vx, py, vy, state[4]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn full_step_of_continuous_solution_is_the_discrete_map() {
        let lip = Lip::new(&RobotParams::default());
        let x = [0.3, 0.5, -0.2, 0.1, 0.7];
        let u = [0.4, -0.1, 0.05];
        let d = lip.step(&x, &u);
        let c = lip.predict_in_step(&x, [u[0], u[1]], lip.step_duration);
        for i in 0..4 {
            assert!((d[i] - c[i]).abs() < 1e-12);
        }
        assert_eq!(d[4], x[4] + u[2]);
        let p = lip.next_position(&x, &u);
        assert!((p[0] - d[0]).abs() < 1e-15 && (p[1] - d[2]).abs() < 1e-15);
        // A and B as matrices give the same step.
        let (a, b) = (lip.a_matrix(), lip.b_matrix());
        for i in 0..NX {
            let v: f64 = (0..NX).map(|j| a[i][j] * x[j]).sum::<f64>() + (0..NU).map(|j| b[i][j] * u[j]).sum::<f64>();
            assert!((v - d[i]).abs() < 1e-12);
        }
    }

    /// A reference trajectory whose first state is off by 1e-9 (as a solver's states are off
    /// by their round-off and tolerance): the open-loop rollout of its controls leaves it by
    /// about 3.5^k times that, the tracked one stays within the first deviation, and the
    /// tracking changes neither a step on the reference nor the heading's control.
    #[test]
    fn tracking_keeps_a_rollout_on_its_reference() {
        let lip = Lip::new(&RobotParams::default());
        let n = 30;
        let mut refs = vec![[0.3, 0.5, -0.2, 0.1, 0.7]];
        let mut us = Vec::new();
        for k in 0..n {
            let x = refs[k];
            // the foot placed to keep the velocity (c - 1)/(beta s) ahead of the CoM, turning
            let g = (lip.c - 1.0) / (lip.beta * lip.s);
            let u = [x[0] + g * x[1], x[2] + g * x[3], 0.01 * (k % 3) as f64];
            refs.push(lip.step(&x, &u));
            us.push(u);
        }
        let x0 = [refs[0][0] + 1e-9, refs[0][1] - 1e-9, refs[0][2], refs[0][3] + 1e-9, refs[0][4]];
        let (mut open, mut tracked) = (x0, x0);
        let (mut open_err, mut tracked_err) = (0.0_f64, 0.0_f64);
        for k in 0..n {
            let u = lip.track(&tracked, &refs[k], &us[k]);
            assert_eq!(u[2], us[k][2]);
            assert_eq!(lip.track(&refs[k], &refs[k], &us[k]), us[k]);
            tracked = lip.step(&tracked, &u);
            open = lip.step(&open, &us[k]);
            for i in 0..4 {
                open_err = open_err.max((open[i] - refs[k + 1][i]).abs());
                tracked_err = tracked_err.max((tracked[i] - refs[k + 1][i]).abs());
            }
        }
        assert!(open_err > 1e3, "open loop {open_err:.3e}");
        assert!(tracked_err < 3e-9, "tracked {tracked_err:.3e}");
    }

    #[test]
    fn continuous_solution_obeys_the_pendulum_ode() {
        let lip = Lip::new(&RobotParams::default());
        let x = [0.3, 0.5, -0.2, 0.1, 0.0];
        let f = [0.1, 0.05];
        let (t, h) = (0.17, 1e-4);
        let lo = lip.predict_in_step(&x, f, t - h);
        let mid = lip.predict_in_step(&x, f, t);
        let hi = lip.predict_in_step(&x, f, t + h);
        let acc = (hi[0] - 2.0 * mid[0] + lo[0]) / (h * h);
        assert!((acc - lip.beta * lip.beta * (mid[0] - f[0])).abs() < 1e-5);
        let vel = (hi[2] - lo[2]) / (2.0 * h);
        assert!((vel - mid[3]).abs() < 1e-7);
        assert_eq!(lip.predict_in_step(&x, f, 0.0), x);
    }

    #[test]
    fn stance_alternates() {
        assert_eq!(Stance::Right.at_step(0), Stance::Right);
        assert_eq!(Stance::Right.at_step(1), Stance::Left);
        assert_eq!(Stance::parse("left"), Some(Stance::Left));
        assert_eq!(Stance::parse("Left"), None);
        // the spec's lateral rows: after the right foot lands the sway is positive
        assert_eq!((Stance::Right.lateral_side(), Stance::Left.lateral_side()), (1.0, -1.0));
    }
}
