//! The same problem solved by IPOPT (feature `ipopt`): a reference for a user's own problems,
//! `lipmpc solve --solver ipopt`. IPOPT gets what the benches give it (exact Hessian from the
//! same analytic derivatives, MUMPS, `bound_relax_factor = 0`, the same `tol`), every obstacle's
//! rows, and the planner's first cold guess as its start; its plan is read and judged as ours
//! is (its controls track its states, [`Lip::track`], then [`super::evaluate()`] on every row of the
//! spec), so the two answers compare field for field.

use super::planner::{cold_guess, track_plan, Plan, FEASIBILITY_TOL};
use super::evaluate::evaluate_into;
use super::{MpcProblem, PlanRequest};
use crate::input::FieldError;
use crate::lip::{Lip, NU, NX};
use crate::params::{MpcParams, RobotParams};
use stageipm::Status;
use stageipm_ipopt::{IpoptOptions, IpoptResult, IpoptStatus};

/// IPOPT's settings for [`plan_with_ipopt`]: the scaled tolerance and the iteration limit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReferenceSettings {
    /// IPOPT `tol`. Default 1e-9, the planner's.
    pub tol: f64,
    /// IPOPT `max_iter`. Default 3000, IPOPT's.
    pub max_iter: usize,
}

impl Default for ReferenceSettings {
    fn default() -> Self {
        ReferenceSettings { tol: 1e-9, max_iter: 3000 }
    }
}

/// Why [`plan_with_ipopt`] returned no plan.
#[derive(Clone, Debug, PartialEq)]
pub enum ReferenceError {
    /// The parameters or the request were refused (as [`super::Planner`] refuses them).
    Input(FieldError),
    /// IPOPT could not be set up or run (its problem could not be built, or it failed).
    Ipopt(String),
}

impl std::fmt::Display for ReferenceError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ReferenceError::Input(e) => write!(f, "{e}"),
            ReferenceError::Ipopt(e) => write!(f, "IPOPT: {e}"),
        }
    }
}

impl std::error::Error for ReferenceError {}

impl From<FieldError> for ReferenceError {
    fn from(e: FieldError) -> Self {
        ReferenceError::Input(e)
    }
}

/// Solves `req` with IPOPT and returns its plan, judged as [`super::Planner::plan`]'s is:
/// `Optimal` when IPOPT converged (to `tol` or to its acceptable level) and the rolled-out plan
/// meets every row to [`FEASIBILITY_TOL`]; `Infeasible` when IPOPT detected infeasibility;
/// `MaxIterations` at its iteration limit; `NumericalError` otherwise. `iterations` and
/// `solve_time_s` are IPOPT's. Errors on invalid parameters or a request the planner refuses
/// ([`ReferenceError::Input`]), or when IPOPT cannot run ([`ReferenceError::Ipopt`]).
pub fn plan_with_ipopt(
    robot: RobotParams,
    mpc: MpcParams,
    req: &PlanRequest,
    settings: ReferenceSettings,
) -> Result<Plan, ReferenceError> {
    plan_with_ipopt_from(robot, mpc, req, settings, None)
}

/// As [`plan_with_ipopt`], with IPOPT started from `start` (N controls, e.g. the last cycle's
/// plan) instead of the planner's first cold guess when it is given and has N rows.
pub fn plan_with_ipopt_from(
    robot: RobotParams,
    mpc: MpcParams,
    req: &PlanRequest,
    settings: ReferenceSettings,
    start: Option<&[[f64; NU]]>,
) -> Result<Plan, ReferenceError> {
    req.validate()?;
    // every obstacle's rows: the reference does not lean on the planner's pruning proof
    let mpc = MpcParams { prune_far_obstacles: false, ..mpc };
    let mut problem = MpcProblem::new(&robot, &mpc)?;
    problem.set(&req.state, req.stance, req.goal, &req.obstacles);
    let mut guess = Vec::new();
    match start {
        Some(u) if u.len() == mpc.horizon => guess.extend_from_slice(u),
        _ => cold_guess(problem.lip(), &req.state, req.stance, req.goal, &mpc, &mut guess),
    }
    let guess: Vec<Vec<f64>> = guess.iter().map(|u| u.to_vec()).collect();
    let opts = IpoptOptions {
        tol: settings.tol,
        max_iter: i32::try_from(settings.max_iter).unwrap_or(i32::MAX),
        extra: vec![("bound_relax_factor".into(), 0.0.into())],
        ..IpoptOptions::default()
    };
    let run = stageipm_ipopt::solve(&problem, Some(&guess), None, &opts).map_err(ReferenceError::Ipopt)?;
    let controls = tracked_controls(problem.lip(), &req.state, &run);
    // one rollout: the states the evaluation judges are the plan's
    let mut states = Vec::with_capacity(controls.len() + 1);
    let eval = evaluate_into(&robot, &mpc, &req.state, req.stance, req.goal, &req.obstacles, &controls, &mut states);
    let status = match run.status {
        IpoptStatus::SolveSucceeded | IpoptStatus::SolvedToAcceptableLevel if eval.max_violation <= FEASIBILITY_TOL => {
            Status::Optimal
        }
        IpoptStatus::InfeasibleProblemDetected => Status::Infeasible,
        IpoptStatus::MaximumIterationsExceeded => Status::MaxIterations,
        _ => Status::NumericalError,
    };
    Ok(Plan {
        status,
        objective: eval.objective,
        states,
        controls,
        iterations: run.iterations,
        solve_time_s: run.solve_time,
        max_violation: eval.max_violation,
        fallback: false,
    })
}

/// IPOPT's controls, each step tracking IPOPT's states from where the steps before lead (as the
/// planner reads its own solver's plan).
fn tracked_controls(lip: &Lip, x0: &[f64; NX], run: &IpoptResult) -> Vec<[f64; NU]> {
    let reference = |k: usize| {
        let (u, x) = (&run.u[k], &run.x[k]);
        ([u[0], u[1], u[2]], [x[0], x[1], x[2], x[3], x[4]])
    };
    let mut out = Vec::with_capacity(run.u.len());
    track_plan(lip, x0, run.u.len(), reference, &mut out);
    out
}
