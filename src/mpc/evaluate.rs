//! Independent evaluation of a plan (spec §4): objective and largest violation, computed from
//! `x_0` and the controls alone by rolling out the dynamics. Written straight from the spec's
//! table, sharing no code with the solver rows in `problem.rs`, so it also checks them.

use crate::lip::{Lip, Stance, NU, NX};
use crate::mpc::problem::unwrap_near;
use crate::obstacle::Obstacle;
use crate::params::{MpcParams, RobotParams};
use std::f64::consts::PI;

/// States `x_0 .. x_N` obtained from `x_0` and `u_0 .. u_{N-1}` through `x+ = A x + B u`.
pub fn rollout(robot: &RobotParams, x0: &[f64; NX], controls: &[[f64; NU]]) -> Vec<[f64; NX]> {
    let mut xs = Vec::with_capacity(controls.len() + 1);
    rollout_into(robot, x0, controls, &mut xs);
    xs
}

/// As [`rollout`], into `xs` (cleared; no allocation when it has the capacity).
pub fn rollout_into(robot: &RobotParams, x0: &[f64; NX], controls: &[[f64; NU]], xs: &mut Vec<[f64; NX]>) {
    let lip = Lip::new(robot);
    xs.clear();
    xs.push(*x0);
    for u in controls {
        let next = lip.step(xs.last().expect("non-empty"), u);
        xs.push(next);
    }
}

/// Objective and violations of one plan.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Evaluation {
    /// `J` of spec §2.
    pub objective: f64,
    /// Largest violation of any row (0 when all hold); dynamics hold by construction.
    pub max_violation: f64,
}

/// Evaluates `controls` (N rows) from `x0` for the problem `(robot, mpc, stance, goal, obstacles)`.
/// Each row's violation is measured in the units of the spec's expression (for reach, the
/// squared distance minus `L_max^2`; for a DCBF, `-(h(x_{k+1}) + (gamma - 1) h(x_k))`).
/// With `in_step_samples > 0` (beyond the spec) the in-step rows `-h(p(t_i))` (margin plus
/// [`Lip::in_step_allowance`]) count too; with
/// the default 0 this is exactly spec §4's `max_violation`.
pub fn evaluate(
    robot: &RobotParams,
    mpc: &MpcParams,
    x0: &[f64; NX],
    stance: Stance,
    goal: [f64; 2],
    obstacles: &[Obstacle],
    controls: &[[f64; NU]],
) -> Evaluation {
    evaluate_into(robot, mpc, x0, stance, goal, obstacles, controls, &mut Vec::new())
}

/// As [`evaluate`], rolling out into `xs` (no allocation when it has the capacity).
#[allow(clippy::too_many_arguments)]
pub fn evaluate_into(
    robot: &RobotParams,
    mpc: &MpcParams,
    x0: &[f64; NX],
    stance: Stance,
    goal: [f64; 2],
    obstacles: &[Obstacle],
    controls: &[[f64; NU]],
    xs: &mut Vec<[f64; NX]>,
) -> Evaluation {
    rollout_into(robot, x0, controls, xs);
    let xs = &xs[..];
    let lip = Lip::new(robot);
    let n = controls.len();
    let bearing = |x: &[f64; NX]| (goal[1] - x[2]).atan2(goal[0] - x[0]);
    let b0 = bearing(x0);
    let m = ((x0[4] - b0) / (2.0 * PI)).round();
    let r = if mpc.heading_cost { mpc.r } else { 0.0 };
    let mut objective = 0.0;
    for x in &xs[1..] {
        let b = bearing(x);
        let b = if mpc.continuous_bearing { unwrap_near(b, b0) } else { b };
        let e = x[4] - b - 2.0 * PI * m;
        objective += mpc.q * ((x[0] - goal[0]).powi(2) + (x[2] - goal[1]).powi(2)) + r * e * e;
    }
    let lon = |x: &[f64; NX]| x[4].cos() * x[1] + x[4].sin() * x[3];
    let lat = |x: &[f64; NX]| -x[4].sin() * x[1] + x[4].cos() * x[3];
    let in_step_margin = mpc.safety_margin + lip.in_step_allowance(mpc.in_step_samples, mpc.leg_reach);
    let mut worst: f64 = 0.0;
    let mut viol = |v: f64| {
        // NaN must never hide as "no violation".
        worst = if v.is_nan() { f64::NAN } else { worst.max(v) };
    };
    for k in 1..=n {
        let x = &xs[k];
        let (lo, hi) = (mpc.vx[0] - lon(x), lon(x) - mpc.vx_max_planned());
        viol(lo);
        viol(hi);
        let l = lat(x);
        let (lat_lo, lat_hi) = match stance.at_step(k - 1) {
            Stance::Right => (mpc.vy[0], mpc.vy[1]),
            Stance::Left => (-mpc.vy[1], -mpc.vy[0]),
        };
        viol(lat_lo - l);
        viol(l - lat_hi);
    }
    for k in 0..n {
        let (x, u, next) = (&xs[k], &controls[k], &xs[k + 1]);
        viol((x[0] - u[0]).powi(2) + (x[2] - u[1]).powi(2) - mpc.leg_reach.powi(2));
        viol(u[2].abs() - mpc.turn_rate_max);
        if mpc.maneuverability {
            // on the given x_0 the spec's limit; on planned states less `speed_margin`
            let vx_max = if k == 0 { mpc.vx[1] } else { mpc.vx_max_planned() };
            viol(mpc.alpha / PI * u[2].abs() + lon(x) - vx_max);
        }
        for b in obstacles.iter().map(|o| o.barrier(mpc.safety_margin)) {
            viol(-(b.value([next[0], next[2]]) + (mpc.gamma - 1.0) * b.value([x[0], x[2]])));
        }
        // beyond the spec: the CoM inside step k, on the continuous LIP about the stance foot
        let samples = mpc.in_step_samples;
        for i in 1..=samples {
            let t = robot.step_duration * i as f64 / (samples + 1) as f64;
            let p = lip.predict_in_step(x, [u[0], u[1]], t);
            for b in obstacles.iter().map(|o| o.barrier(in_step_margin)) {
                viol(-b.value([p[0], p[2]]));
            }
        }
    }
    Evaluation { objective, max_violation: worst }
}
