//! The LIP-MPC (modified or original) as a navigation planner: a thin adapter over
//! [`crate::mpc::planner::Planner`], which warm-starts across cycles.

use super::planner::{NavPlanner, PlanContext, PlanError, SolveStats, StepCommand};
use crate::mpc::planner::{Planner, FEASIBILITY_TOL};
use crate::mpc::request::PlanRequest;
use crate::params::{MpcParams, RobotParams};

pub struct LipMpcPlanner {
    name: String,
    planner: Planner,
}

impl LipMpcPlanner {
    pub fn new(name: &str, robot: &RobotParams, mpc: &MpcParams) -> Result<LipMpcPlanner, String> {
        let planner = Planner::new(*robot, *mpc).map_err(|e| e.to_string())?;
        Ok(LipMpcPlanner { name: name.to_string(), planner })
    }
}

impl NavPlanner for LipMpcPlanner {
    fn name(&self) -> &str {
        &self.name
    }

    fn plan(&mut self, ctx: &PlanContext) -> Result<StepCommand, PlanError> {
        let req = PlanRequest { state: ctx.state, stance: ctx.stance, goal: ctx.goal, obstacles: ctx.obstacles.to_vec() };
        let plan = self.planner.plan(&req).map_err(|e| PlanError(e.to_string()))?;
        let u0 = plan.controls.first().ok_or_else(|| PlanError("empty plan".into()))?;
        if !u0.iter().all(|v| v.is_finite()) {
            return Err(PlanError(format!("LIP-MPC returned non-finite controls (status {})", plan.status_str())));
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
            },
            predicted: plan.states.iter().map(|x| [x[0], x[2]]).collect(),
        })
    }
}
