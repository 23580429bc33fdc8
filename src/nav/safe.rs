//! `lip-mpc-safe`: the modified LIP-MPC made to survive clutter where the paper's fails.
//!
//! Each idea is a named option of [`SafeOptions`] with a documented default, so that its
//! effect can be measured on its own (`lipmpc navigate --planner lip-mpc-safe`):
//! - a longer horizon (a solve costs microseconds, so more steps of look-ahead are cheap;
//!   measured, it makes more cycles infeasible, so the default stays the paper's 3);
//! - a global guide ([`crate::guide`]): the MPC's goal is an intermediate goal on the
//!   shortest path around the inflated obstacles, so the local planner does not walk into
//!   dead ends and its heading term points along the path rather than through walls; near the
//!   goal that goal runs on past it ([`GuideParams::past_goal`]), so it never comes within the
//!   horizon, where the heading term has no regular minimum; where the path leaves behind the
//!   robot, it starts as a walk the robot can follow, forward on its turning circle
//!   ([`GuideParams::turning_start`]), so that the first turn towards it cannot carry the robot
//!   into a pocket;
//! - soft DCBF rows ([`MpcParams::soft_dcbf`]): the obstacle rows are elastic with an exact L1
//!   penalty, so a cycle whose hard problem is infeasible still returns the least-violating
//!   (safest) plan while every other row stays hard; on a feasible cycle nothing changes;
//! - in-step CoM rows ([`MpcParams::in_step_samples`]): the barrier is also imposed at instants
//!   inside each step, where the CoM swings between the constrained step ends;
//! - a feasible shifted warm start ([`SafeOptions::pace_shift`]): fewer iterations per cycle
//!   (since session 17 the paper's planners' realtime options walk on too);
//! - margins for a robot that tracks the LIP only approximately ([`SafeOptions::speed_margin`],
//!   [`SafeOptions::extra_margin`]): the planned states stay a little below the speed limit and
//!   a little further from the obstacles than the rows ask, so that the walking robot's
//!   overshoot of the planned speed does not leave the next cycle's `x_0` beyond the limit (a
//!   row no control can then meet) and its tracking error does not take its CoM inside the
//!   inflated region.
//!
//! - the heading term's bearing followed continuously from `x_0`'s
//!   ([`SafeOptions::continuous_bearing`]), so that walking towards `-x` is no different from
//!   walking towards `+x`.
//!
//! With `horizon: 3, guide: false, soft_dcbf: 0, in_step_samples: 0, speed_margin: 0,
//! extra_margin: 0, continuous_bearing: false` (and `pace_shift: true`,
//! as [`PlannerOptions::realtime`] has it) it is the paper's (modified) `lip-mpc` exactly, so
//! each idea can be measured alone against it.

use super::lipmpc::LipMpcPlanner;
use super::planner::{NavPlanner, PlanContext, PlanError, StepCommand};
use super::geometry::Shape;
use crate::guide::{Guide, GuideParams};
use crate::mpc::planner::PlannerOptions;
use crate::params::{MpcParams, RobotParams};

/// Options of the safe planner, each with its default (chosen from the measurements in the
/// README, not per map).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SafeOptions {
    /// MPC horizon in steps. Default 3, the paper's: with the guide supplying the detour a
    /// longer one adds nothing, and alone 5 steps doubled the cycles without a feasible plan
    /// (paper20 violate 10 -> 19) by chaining more DCBF rows the robot cannot stop for.
    pub horizon: usize,
    /// Use the global guide's intermediate goal. Default true.
    pub guide: bool,
    /// Guide settings (clearance, look-ahead, grid). Defaults of [`GuideParams`].
    pub guide_params: GuideParams,
    /// Exact L1 penalty of elastic DCBF and in-step rows; 0 keeps them hard. Default 0: measured
    /// on both suites beside the guide, the soft rows rescued no run and added violating cycles
    /// (and, without in-step rows, an entry) (README); [`SafeOptions::SOFT_DCBF`] is the weight
    /// to turn them on with.
    pub soft_dcbf: f64,
    /// In-step CoM rows per obstacle and step; 0 is off. Default [`SafeOptions::IN_STEP_SAMPLES`].
    pub in_step_samples: usize,
    /// Pad the shifted warm start of a new step with a walking-on step
    /// ([`crate::mpc::planner::PlannerOptions::pace_shift`]). Default true: the same runs on
    /// both suites, LIP and MuJoCo, with about a third fewer iterations per cycle (p99 30 -> 14
    /// per cycle on the LIP, 0.52 -> 0.23 ms on paper20; on MuJoCo p99 3.6 -> 1.9 ms).
    pub pace_shift: bool,
    /// Forward-speed margin of the planned states, m/s ([`MpcParams::speed_margin`]). Default
    /// [`SafeOptions::SPEED_MARGIN`].
    pub speed_margin: f64,
    /// Added to the safety margin `d` of the planner's DCBF and in-step rows, m (the guide and
    /// the run's judge keep `d`). Default [`SafeOptions::EXTRA_MARGIN`].
    pub extra_margin: f64,
    /// Follow the heading term's bearing continuously from `x_0`'s
    /// ([`MpcParams::continuous_bearing`]). Default true: with spec §2's `atan2` a robot walking
    /// towards `-x` past the goal's `py` meets a jump of the cost (README).
    pub continuous_bearing: bool,
}

impl SafeOptions {
    /// L1 penalty for the soft obstacle rows when on: large against a cycle's cost (of order
    /// 1..100), so exact whenever the hard problem is feasible with multipliers below it; the
    /// solver's own elastic weight.
    pub const SOFT_DCBF: f64 = 1e4;
    /// Default number of in-step samples.
    pub const IN_STEP_SAMPLES: usize = 2;
    /// Default [`SafeOptions::speed_margin`], m/s: on the MuJoCo robot the planner's `x_0`
    /// exceeded `vx_max` in most runs' violating cycles without it (README).
    pub const SPEED_MARGIN: f64 = 0.05;
    /// Default [`SafeOptions::extra_margin`], m: a few times the MuJoCo robot's CoM entries into
    /// the inflated region with the speed margin alone (1.6-7.3 mm, README).
    pub const EXTRA_MARGIN: f64 = 0.02;

    /// The paper's modified LIP-MPC (`lip-mpc`): every idea off but the walking-on warm start,
    /// which `lip-mpc`'s realtime options share.
    pub fn paper() -> SafeOptions {
        SafeOptions {
            horizon: 3,
            guide: false,
            soft_dcbf: 0.0,
            in_step_samples: 0,
            pace_shift: true,
            speed_margin: 0.0,
            extra_margin: 0.0,
            continuous_bearing: false,
            ..SafeOptions::default()
        }
    }

    /// The MPC parameters these options give, from the base ones.
    pub fn mpc(&self, base: &MpcParams) -> MpcParams {
        MpcParams {
            horizon: self.horizon,
            soft_dcbf: self.soft_dcbf,
            in_step_samples: self.in_step_samples,
            speed_margin: base.speed_margin + self.speed_margin,
            safety_margin: base.safety_margin + self.extra_margin,
            continuous_bearing: base.continuous_bearing || self.continuous_bearing,
            ..*base
        }
    }
}

impl Default for SafeOptions {
    fn default() -> Self {
        SafeOptions {
            horizon: 3,
            guide: true,
            guide_params: GuideParams::default(),
            soft_dcbf: 0.0,
            in_step_samples: SafeOptions::IN_STEP_SAMPLES,
            pace_shift: true,
            speed_margin: SafeOptions::SPEED_MARGIN,
            extra_margin: SafeOptions::EXTRA_MARGIN,
            continuous_bearing: true,
        }
    }
}

/// The guide's turn radius over the tightest turn of the LIP-MPC's plans: `vx_min T` of walk
/// per step and `Omega_max` of turn (the CoM's step-end points lie on a circle of radius
/// `vx_min T / Omega_max`, 0.82 m with the defaults); the plans' sway and the look-ahead point's
/// lead take a little more.
const TURN_RADIUS_FACTOR: f64 = 1.25;

/// The turn radius lip-mpc-safe gives its guide ([`Guide::plan_turning`]) for a robot planned
/// with `mpc`: `1.25 vx_min T / Omega_max`.
pub fn guide_turn_radius(robot: &RobotParams, mpc: &MpcParams) -> f64 {
    TURN_RADIUS_FACTOR * mpc.vx[0] * robot.step_duration / mpc.turn_rate_max
}

/// The planner: a modified LIP-MPC with the options above.
pub struct SafePlanner {
    inner: LipMpcPlanner,
    options: SafeOptions,
    margin: f64,
    /// the robot's tightest turn, for the guide's start ([`Guide::plan_turning`])
    turn_radius: f64,
    guide: Option<Guide>,
    /// obstacles the guide was planned for (re-planned when they change)
    guide_obstacles: Vec<Shape>,
    guide_goal: [f64; 2],
}

impl SafePlanner {
    /// `lip-mpc-safe` on the base parameters with `options` applied ([`SafeOptions::mpc`]); the
    /// guide keeps the base safety margin. Errors on a zero horizon or invalid parameters.
    pub fn new(robot: &RobotParams, mpc: &MpcParams, options: SafeOptions) -> Result<SafePlanner, String> {
        if options.horizon == 0 {
            return Err("lip-mpc-safe: horizon must be at least 1".into());
        }
        let m = options.mpc(mpc);
        m.validate().map_err(|e| format!("lip-mpc-safe: {e}"))?;
        let mut inner = LipMpcPlanner::new("lip-mpc-safe", robot, &m)?;
        inner.set_options(PlannerOptions { pace_shift: options.pace_shift, ..*inner.options() });
        Ok(SafePlanner {
            inner,
            options,
            margin: mpc.safety_margin,
            turn_radius: guide_turn_radius(robot, &m),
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
            let heading = ctx.state[4];
            self.guide = Some(Guide::plan_turning(p, heading, self.turn_radius, ctx.goal, ctx.obstacles, self.margin, &self.options.guide_params));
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_options_give_the_spec_problem_and_defaults_turn_the_ideas_on() {
        let base = MpcParams::default();
        assert_eq!(SafeOptions::paper().mpc(&base), base);
        let d = SafeOptions::default();
        let m = d.mpc(&base);
        assert_eq!((m.horizon, m.soft_dcbf, m.in_step_samples), (d.horizon, 0.0, SafeOptions::IN_STEP_SAMPLES));
        assert!(m.continuous_bearing && !base.continuous_bearing);
        assert!(d.guide && m.in_step_samples > 0);
        assert_eq!((m.speed_margin, m.safety_margin), (SafeOptions::SPEED_MARGIN, base.safety_margin + SafeOptions::EXTRA_MARGIN));
        // the guide and the judge keep the base margin
        let p = SafePlanner::new(&RobotParams::default(), &base, d).unwrap();
        assert_eq!(p.margin, base.safety_margin);
        let e = SafePlanner::new(&RobotParams::default(), &base, SafeOptions { speed_margin: 0.5, ..d }).err().unwrap();
        assert!(e.contains("mpc.speed_margin"), "{e}");
        assert!(SafePlanner::new(&RobotParams::default(), &base, SafeOptions { horizon: 0, ..d }).is_err());
        let e = SafePlanner::new(&RobotParams::default(), &base, SafeOptions { soft_dcbf: f64::NAN, ..d }).err().unwrap();
        assert!(e.contains("mpc.soft_dcbf"), "{e}");
    }
}
