//! `lip-mpc-ipopt` (feature `ipopt`): the modified LIP-MPC solved by IPOPT every cycle, the
//! paper's solver, to set beside `lip-mpc` in closed loop. IPOPT starts from the last cycle's
//! plan while the step is the same one (the stance foot has not changed) and from the
//! planner's first cold guess at a new step; there is no multistart, rescue or fallback: each
//! cycle's plan is IPOPT's, read and judged as ours ([`crate::mpc::reference`]).

use super::planner::{NavPlanner, PlanContext, PlanError, StepCommand};
use crate::lip::{Stance, NU};
use crate::mpc::reference::{plan_with_ipopt_from, ReferenceSettings};
use crate::mpc::request::PlanRequest;
use crate::params::{MpcParams, RobotParams};

/// IPOPT's iteration limit per cycle: the realtime planner's budget (600).
const CYCLE_MAX_ITER: usize = 600;

/// The LIP-MPC with IPOPT as its solver, as a [`NavPlanner`].
pub struct IpoptLipMpcPlanner {
    robot: RobotParams,
    mpc: MpcParams,
    /// The last cycle's controls and the foot they were planned for.
    previous: Option<(Stance, Vec<[f64; NU]>)>,
}

impl IpoptLipMpcPlanner {
    /// The planner on `robot` and the modified LIP-MPC's `mpc`; errors on invalid parameters.
    pub fn new(robot: &RobotParams, mpc: &MpcParams) -> Result<IpoptLipMpcPlanner, String> {
        crate::mpc::MpcProblem::new(robot, mpc).map_err(|e| e.to_string())?;
        Ok(IpoptLipMpcPlanner { robot: *robot, mpc: *mpc, previous: None })
    }
}

impl NavPlanner for IpoptLipMpcPlanner {
    fn name(&self) -> &str {
        "lip-mpc-ipopt"
    }

    fn plan(&mut self, ctx: &PlanContext) -> Result<StepCommand, PlanError> {
        let req = PlanRequest { state: ctx.state, stance: ctx.stance, goal: ctx.goal, obstacles: ctx.obstacles.to_vec() };
        let start = self.previous.as_ref().filter(|(stance, _)| *stance == ctx.stance).map(|(_, u)| u.as_slice());
        let settings = ReferenceSettings { max_iter: CYCLE_MAX_ITER, ..ReferenceSettings::default() };
        let plan = plan_with_ipopt_from(self.robot, self.mpc, &req, settings, start).map_err(|e| PlanError(e.to_string()))?;
        // the next cycle of this step starts from this plan, when it is a usable start
        let command = super::lipmpc::step_command(&plan, "IPOPT");
        let finite = plan.controls.iter().flatten().all(|v| v.is_finite());
        self.previous = finite.then_some((ctx.stance, plan.controls));
        command
    }
}
