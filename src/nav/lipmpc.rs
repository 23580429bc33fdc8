//! The LIP-MPC (modified or original) as a navigation planner: a thin adapter over
//! [`crate::mpc::planner::Planner`], which warm-starts across cycles.

use super::planner::{NavPlanner, PlanContext, PlanError, SolveStats, StepCommand};
use crate::mpc::planner::{Plan, Planner, PlannerOptions, FEASIBILITY_TOL};
use crate::mpc::request::PlanRequest;
use crate::params::{MpcParams, RobotParams};

/// The LIP-MPC as a [`NavPlanner`], under the name it was built with.
pub struct LipMpcPlanner {
    name: String,
    planner: Planner,
    /// Iteration budget of the next cycle only (a starved-solver fault).
    starve: Option<usize>,
}

impl LipMpcPlanner {
    /// A planner named `name` with [`PlannerOptions::realtime`]; errors on invalid parameters.
    pub fn new(name: &str, robot: &RobotParams, mpc: &MpcParams) -> Result<LipMpcPlanner, String> {
        let mut planner = Planner::new(*robot, *mpc).map_err(|e| e.to_string())?;
        // a 20 Hz loop: the first optimal start wins, and a cycle has a bounded budget
        planner.set_options(PlannerOptions::realtime());
        Ok(LipMpcPlanner { name: name.to_string(), planner, starve: None })
    }

    /// Changes the planner's options (from [`PlannerOptions::realtime`]).
    pub fn set_options(&mut self, options: PlannerOptions) {
        self.planner.set_options(options);
    }

    /// The planner's options ([`PlannerOptions::realtime`] unless changed).
    pub fn options(&self) -> &PlannerOptions {
        self.planner.options()
    }
}

impl NavPlanner for LipMpcPlanner {
    fn name(&self) -> &str {
        &self.name
    }

    fn plan(&mut self, ctx: &PlanContext) -> Result<StepCommand, PlanError> {
        let req = PlanRequest { state: ctx.state, stance: ctx.stance, goal: ctx.goal, obstacles: ctx.obstacles.to_vec() };
        let plan = match self.starve.take() {
            Some(budget) => {
                let normal = *self.planner.options();
                self.planner.set_options(PlannerOptions { iteration_budget: budget.min(normal.iteration_budget), ..normal });
                let plan = self.planner.plan(&req);
                self.planner.set_options(normal);
                plan
            }
            None => self.planner.plan(&req),
        };
        let plan = plan.map_err(|e| PlanError(e.to_string()))?;
        step_command(&plan, "LIP-MPC")
    }

    fn starve_next_cycle(&mut self, iterations: usize) -> bool {
        self.starve = Some(iterations);
        true
    }
}

/// The loop's command from a LIP-MPC plan (`solver` names who made it, for the error): `u_0`,
/// with the plan's statistics and its predicted path; an error when `u_0` is not finite.
pub(crate) fn step_command(plan: &Plan, solver: &str) -> Result<StepCommand, PlanError> {
    let u0 = plan.controls.first().ok_or_else(|| PlanError("empty plan".into()))?;
    if !u0.iter().all(|v| v.is_finite()) {
        return Err(PlanError(format!("{solver} returned non-finite controls (status {})", plan.status_str())));
    }
    Ok(StepCommand {
        landing: [u0[0], u0[1]],
        heading_change: u0[2],
        stats: SolveStats {
            status: plan.status_str().to_string(),
            // the returned point meets every row (recomputed from the controls), optimal or not
            feasible: plan.max_violation <= FEASIBILITY_TOL,
            iterations: plan.iterations,
            solve_time_s: plan.solve_time_s,
            max_violation: plan.max_violation,
            fallback: plan.fallback,
        },
        predicted: plan.states.iter().map(|x| [x[0], x[2]]).collect(),
        footsteps: plan.controls.clone(),
    })
}
