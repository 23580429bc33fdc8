//! The planner interface of the navigation loop: every planner (the LIP-MPC variants, the
//! DD-MPC baseline, anything new) turns the predicted end-of-step state into the next footstep.

use super::geometry::Shape;
use super::plant::Foot;
use serde::{Deserialize, Serialize};

/// What a planner sees each cycle.
#[derive(Clone, Copy, Debug)]
pub struct PlanContext<'a> {
    /// Predicted state at the end of the current step, `[px, vx, py, vy, theta]` (the MPC's `x_0`).
    pub state: [f64; 5],
    /// The foot that lands at the end of the current step (the MPC's `stance` for `u_0`).
    pub stance: Foot,
    /// Goal position (m).
    pub goal: [f64; 2],
    /// True obstacle sizes (planners add their own safety margin).
    pub obstacles: &'a [Shape],
    /// Simulated time of this cycle.
    pub time: f64,
}

/// Statistics of one planner cycle.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SolveStats {
    /// Solver status (`optimal`, `infeasible`, ...).
    pub status: String,
    /// The returned point meets every constraint of the planner's problem (to 1e-6), whatever
    /// the status (a feasible point at the iteration limit counts as meeting them).
    pub feasible: bool,
    /// Solver iterations of the cycle, over all its solves.
    pub iterations: usize,
    /// Solver wall time of the cycle, over all its solves (s).
    pub solve_time_s: f64,
    /// Largest violation of the planner's constraints by the returned plan (recomputed from
    /// its controls).
    pub max_violation: f64,
    /// The solve stopped early and the plan is the last feasible one, shifted.
    #[serde(default)]
    pub fallback: bool,
}

/// The planner's decision for the step after the current one.
#[derive(Clone, Debug, PartialEq)]
pub struct StepCommand {
    /// Where the swing foot lands (the next stance foot position, `u_0[0..2]`).
    pub landing: [f64; 2],
    /// Heading change over the next step (`u_0[2]`).
    pub heading_change: f64,
    /// Statistics of the cycle's solve.
    pub stats: SolveStats,
    /// The planner's predicted CoM positions over its horizon (for pictures), starting at `x_0`.
    pub predicted: Vec<[f64; 2]>,
    /// The planned steps `[fx, fy, omega]` (`u_0 .. u_{N-1}`, the first is this command), for a
    /// loop that must go on without the planner for a while (a skipped cycle); empty for a
    /// planner that plans no footsteps.
    pub footsteps: Vec<[f64; 3]>,
}

/// A planner failure that leaves no usable command (bad data, non-finite numbers, ...).
#[derive(Clone, Debug, PartialEq)]
pub struct PlanError(pub String);

impl std::fmt::Display for PlanError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// A navigation planner. One instance serves one run (it may keep warm-start state).
pub trait NavPlanner: Send {
    /// Name used on the command line and in tables (`lip-mpc`, `dd-mpc`, ...).
    fn name(&self) -> &str;
    /// The command for the step after the current one, or an error when there is no usable one.
    fn plan(&mut self, ctx: &PlanContext) -> Result<StepCommand, PlanError>;
    /// Starves the next cycle's solver (a fault, [`crate::nav::faults`]): at most `iterations`
    /// solver iterations, as if it hit its time limit. Returns whether the planner has such a
    /// budget (planners without one ignore it).
    fn starve_next_cycle(&mut self, _iterations: usize) -> bool {
        false
    }
}
