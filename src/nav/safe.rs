//! `lip-mpc-safe`: the modified LIP-MPC made to survive clutter where the paper's fails.
//!
//! Each idea is a named option of [`SafeOptions`] with a documented default, so that its
//! effect can be measured on its own (`lipmpc navigate --planner lip-mpc-safe`):
//! - a longer horizon (a solve costs microseconds, so more steps of look-ahead are cheap);
//! - a global guide ([`crate::guide`]): the MPC's goal is an intermediate goal on the
//!   shortest path around the inflated obstacles, so the local planner does not walk into
//!   dead ends and its heading term points along the path rather than through walls.
//! Infeasible cycles already return the least-violating plan (the solver's elastic mode).

use super::lipmpc::LipMpcPlanner;
use super::planner::{NavPlanner, PlanContext, PlanError, StepCommand};
use super::geometry::Shape;
use crate::guide::{Guide, GuideParams};
use crate::params::{MpcParams, RobotParams};

/// Options of the safe planner, each with its default.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SafeOptions {
    /// MPC horizon in steps. Default 5 (the paper's 3 is too short to turn around a wall).
    pub horizon: usize,
    /// Use the global guide's intermediate goal. Default true.
    pub guide: bool,
    /// Guide settings (clearance, look-ahead, grid). Defaults of [`GuideParams`].
    pub guide_params: GuideParams,
}

impl Default for SafeOptions {
    fn default() -> Self {
        SafeOptions { horizon: 5, guide: true, guide_params: GuideParams::default() }
    }
}

/// The planner: a modified LIP-MPC with the options above.
pub struct SafePlanner {
    inner: LipMpcPlanner,
    options: SafeOptions,
    margin: f64,
    guide: Option<Guide>,
    /// obstacles the guide was planned for (re-planned when they change)
    guide_obstacles: Vec<Shape>,
    guide_goal: [f64; 2],
}

impl SafePlanner {
    pub fn new(robot: &RobotParams, mpc: &MpcParams, options: SafeOptions) -> Result<SafePlanner, String> {
        if options.horizon == 0 {
            return Err("lip-mpc-safe: horizon must be at least 1".into());
        }
        let m = MpcParams { horizon: options.horizon, ..*mpc };
        Ok(SafePlanner {
            inner: LipMpcPlanner::new("lip-mpc-safe", robot, &m)?,
            options,
            margin: mpc.safety_margin,
            guide: None,
            guide_obstacles: Vec::new(),
            guide_goal: [f64::NAN; 2],
        })
    }

    /// The guide's path, if one was planned (for pictures).
    pub fn guide(&self) -> Option<&Guide> {
        self.guide.as_ref()
    }

    fn subgoal(&mut self, ctx: &PlanContext) -> [f64; 2] {
        if !self.options.guide {
            return ctx.goal;
        }
        let p = [ctx.state[0], ctx.state[2]];
        if self.guide.is_none() || self.guide_obstacles != ctx.obstacles || self.guide_goal != ctx.goal {
            self.guide = Some(Guide::plan(p, ctx.goal, ctx.obstacles, self.margin, &self.options.guide_params));
            self.guide_obstacles = ctx.obstacles.to_vec();
            self.guide_goal = ctx.goal;
        }
        self.guide.as_mut().map(|g| g.subgoal(p)).unwrap_or(ctx.goal)
    }
}

impl NavPlanner for SafePlanner {
    fn name(&self) -> &str {
        "lip-mpc-safe"
    }

    fn plan(&mut self, ctx: &PlanContext) -> Result<StepCommand, PlanError> {
        let goal = self.subgoal(ctx);
        let local = PlanContext { goal, ..*ctx };
        self.inner.plan(&local)
    }

    fn starve_next_cycle(&mut self, iterations: usize) -> bool {
        self.inner.starve_next_cycle(iterations)
    }
}
