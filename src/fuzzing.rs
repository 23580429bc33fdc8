//! The properties the fuzz targets (`fuzz/`) check, as plain functions, so that the committed
//! corpus runs under `cargo test` (`tests/fuzz_corpus.rs`) through exactly the same code.
//!
//! Each check takes arbitrary bytes and returns what the library did with them ([`Verdict`]:
//! refused with a message, or answered) or the property it broke ([`Violation`]). A panic
//! anywhere is a failure too: the fuzzer aborts on it, even inside the planners' own
//! `catch_unwind` (libFuzzer's panic hook), and the corpus test counts panics the same way.

mod stage_data;

use crate::lip::Lip;
use crate::mpc::planner::FEASIBILITY_TOL;
use crate::mpc::{Plan, Planner, PlannerOptions, ProblemFile};
use crate::nav::planner::{PlanContext, StepCommand};
use crate::nav::planners;
use crate::nav::plant::Plant;
use crate::nav::run::predict_end_of_step;
use crate::nav::suite::SuiteConfig;
use crate::params::{MpcParams, RobotParams};
use crate::scenario::Scenario;

pub use stage_data::solver_stage_data;

/// What the library did with an input that broke no property.
#[derive(Clone, Debug, PartialEq)]
pub enum Verdict {
    /// Refused with this message (bad input).
    Refused(String),
    /// Answered; the string says how (statuses).
    Answered(String),
}

/// A broken property: the fuzz target aborts on it, the corpus test fails on it.
#[derive(Clone, Debug, PartialEq)]
pub struct Violation(pub String);

impl std::fmt::Display for Violation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

fn violated<T>(msg: String) -> Result<T, Violation> {
    Err(Violation(msg))
}

/// `lipmpc solve`'s path: bytes as the problem file, parsed, planned with the command's
/// settings. A plan must be all finite, of the horizon's length, and `optimal` only when it
/// meets every row.
pub fn solve_json(data: &[u8]) -> Result<Verdict, Violation> {
    let Ok(text) = std::str::from_utf8(data) else {
        return Ok(Verdict::Refused("not UTF-8".into()));
    };
    let file = match ProblemFile::parse(text) {
        Ok(f) => f,
        Err(e) => return Ok(Verdict::Refused(e.to_string())),
    };
    let mut planner = match Planner::with_settings(file.robot, file.mpc, Planner::default_settings()) {
        Ok(p) => p,
        Err(e) => return Ok(Verdict::Refused(e.to_string())),
    };
    match planner.plan(&file.request) {
        Ok(plan) => {
            check_plan(&plan, file.mpc.horizon)?;
            Ok(Verdict::Answered(plan.status_str().to_string()))
        }
        Err(e) => Ok(Verdict::Refused(e.to_string())),
    }
}

/// A returned plan: every number finite, sizes right, an `optimal` one feasible.
pub fn check_plan(plan: &Plan, horizon: usize) -> Result<(), Violation> {
    let finite = plan.controls.iter().flatten().chain(plan.states.iter().flatten()).all(|v| v.is_finite())
        && plan.objective.is_finite()
        && plan.max_violation.is_finite()
        && plan.solve_time_s.is_finite();
    if !finite {
        return violated(format!("non-finite number in a plan with status {}: {plan:?}", plan.status_str()));
    }
    if plan.controls.len() != horizon || plan.states.len() != horizon + 1 {
        return violated(format!("plan of {} controls and {} states for horizon {horizon}", plan.controls.len(), plan.states.len()));
    }
    if plan.status == stageipm::Status::Optimal && plan.max_violation > FEASIBILITY_TOL {
        return violated(format!("`optimal` plan violates a row by {}", plan.max_violation));
    }
    Ok(())
}

/// The planners of [`scenario_cycle`].
pub const CYCLE_PLANNERS: [&str; 3] = ["lip-mpc", "dd-mpc", "lip-mpc-safe"];

/// Most interior-point iterations one closed-loop cycle may take: the LIP-MPC's real-time
/// budget ([`PlannerOptions::realtime`]), which the last attempt may overrun by its re-solve
/// after an elastic fallback (at most the solver's iteration limit).
pub fn cycle_iteration_bound() -> usize {
    PlannerOptions::realtime().iteration_budget + Planner::default_settings().max_iter
}

/// `lipmpc navigate`'s path for its first cycles: bytes as a scenario file, then for each of
/// [`CYCLE_PLANNERS`] (default parameters, the exact LIP world) the first cycle from the
/// scenario's start, a second one in the same step from an `x_0` that strayed by [`STRAY`] (a
/// warm start, re-tracked), and a third at the next step, from the first step taken and strayed
/// again (a shifted warm start). Each must return a finite footstep within
/// [`cycle_iteration_bound`] iterations, or an error.
pub fn scenario_cycle(data: &[u8]) -> Result<Verdict, Violation> {
    let Ok(text) = std::str::from_utf8(data) else {
        return Ok(Verdict::Refused("not UTF-8".into()));
    };
    let scenario = match Scenario::parse(text) {
        Ok(s) => s,
        Err(e) => return Ok(Verdict::Refused(e.to_string())),
    };
    let cfg = SuiteConfig::new(RobotParams::default(), MpcParams::default());
    let mut how = Vec::new();
    for name in CYCLE_PLANNERS {
        let mut planner = planners::make(name, &cfg.robot, &cfg.mpc, &cfg.safe).map_err(|e| Violation(format!("{name}: {e}")))?;
        let mut plant = cfg.lip_plant(&scenario);
        let m = plant.measure();
        let lip = Lip::new(&cfg.robot);
        let mut ctx = PlanContext {
            state: predict_end_of_step(&m, &cfg.loop_config()),
            stance: m.stance.other(),
            goal: scenario.goal,
            obstacles: &scenario.obstacles,
            time: 0.0,
        };
        let mut statuses = Vec::new();
        for cycle in 0..3 {
            match planner.plan(&ctx) {
                Ok(cmd) => {
                    check_command(name, &cmd)?;
                    statuses.push(cmd.stats.status.clone());
                    ctx.time = if cycle == 0 { 0.05 } else { cfg.robot.step_duration };
                    if cycle == 1 {
                        // the step taken: the next step's end state, its stance the other foot
                        ctx.state = lip.step(&ctx.state, &[cmd.landing[0], cmd.landing[1], cmd.heading_change]);
                        ctx.stance = ctx.stance.other();
                    }
                    (ctx.state[1], ctx.state[3]) = (ctx.state[1] + STRAY[0], ctx.state[3] + STRAY[1]);
                }
                Err(e) => {
                    statuses.push(format!("error: {e}"));
                    break;
                }
            }
        }
        how.push(format!("{name}: {}", statuses.join(" / ")));
    }
    Ok(Verdict::Answered(how.join(", ")))
}

/// How far the measured CoM velocity (m/s, per axis) strays between [`scenario_cycle`]'s cycles.
pub const STRAY: [f64; 2] = [0.02, -0.01];

fn check_command(name: &str, cmd: &StepCommand) -> Result<(), Violation> {
    let finite = cmd.landing.iter().chain(cmd.predicted.iter().flatten()).all(|v| v.is_finite())
        && cmd.heading_change.is_finite()
        && cmd.stats.max_violation.is_finite();
    if !finite {
        return violated(format!("{name}: non-finite footstep {cmd:?}"));
    }
    if cmd.stats.iterations > cycle_iteration_bound() {
        return violated(format!("{name}: {} iterations in one cycle (bound {})", cmd.stats.iterations, cycle_iteration_bound()));
    }
    if cmd.stats.feasible != (cmd.stats.max_violation <= FEASIBILITY_TOL) {
        return violated(format!("{name}: feasible = {} with violation {}", cmd.stats.feasible, cmd.stats.max_violation));
    }
    Ok(())
}
