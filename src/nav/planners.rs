//! The planners of the comparison, behind [`NavPlanner`]: `lip-mpc` (the modified LIP-MPC,
//! default), `lip-mpc-original` (no heading cost, no maneuverability rows) and `dd-mpc` (the
//! hierarchical baseline: a unicycle MPC whose speed and turn commands go to a LIP
//! velocity-tracking gait planner), and with the `ipopt` feature `lip-mpc-ipopt` (the modified
//! LIP-MPC with IPOPT as its solver). [`make`] builds one by name.

use super::ddmpc::{DdMpcProblem, NU as DD_NU};
use super::gait::{place_foot, GaitTarget};
use super::planner::{NavPlanner, PlanContext, PlanError, SolveStats, StepCommand};
use super::plant::Foot;
use super::safe::SafeOptions;
use crate::lip::Lip;
use crate::mpc::problem::bearing;
use crate::params::{MpcParams, RobotParams};
use stageipm::{Settings, Solver, Status};

/// The comparison's planners, in table order: `--planner all`.
pub const PLANNERS: [&str; 4] = ["lip-mpc", "lip-mpc-original", "dd-mpc", "lip-mpc-safe"];

/// Planners [`make`] builds beyond [`PLANNERS`], asked for by name only (tabled after them):
/// `lip-mpc-ipopt`, the modified LIP-MPC with IPOPT as its solver, in a build with the `ipopt`
/// feature.
pub const EXTRA_PLANNERS: [&str; 1] = ["lip-mpc-ipopt"];

/// Position of `name` in tables: [`PLANNERS`], then [`EXTRA_PLANNERS`], then any other.
pub fn table_order(name: &str) -> usize {
    PLANNERS.iter().chain(EXTRA_PLANNERS.iter()).position(|p| *p == name).unwrap_or(usize::MAX)
}

/// Largest row violation accepted as "meets every constraint" (spec §2).
pub const FEASIBILITY_TOL: f64 = 1e-6;

/// Build a planner by name. `mpc` is the modified LIP-MPC's parameters; `lip-mpc-original`
/// turns off its heading cost and maneuverability rows; `dd-mpc` uses its cost, limits, DCBFs.
/// `safe` are the options of `lip-mpc-safe` (the others ignore them).
pub fn make(name: &str, robot: &RobotParams, mpc: &MpcParams, safe: &SafeOptions) -> Result<Box<dyn NavPlanner>, String> {
    match name {
        "lip-mpc" => Ok(Box::new(super::lipmpc::LipMpcPlanner::new(name, robot, mpc)?)),
        "lip-mpc-original" => {
            let m = MpcParams { heading_cost: false, maneuverability: false, ..*mpc };
            Ok(Box::new(super::lipmpc::LipMpcPlanner::new(name, robot, &m)?))
        }
        "dd-mpc" => Ok(Box::new(DdMpcPlanner::new(robot, mpc)?)),
        "lip-mpc-safe" => Ok(Box::new(super::safe::SafePlanner::new(robot, mpc, *safe)?)),
        #[cfg(feature = "ipopt")]
        "lip-mpc-ipopt" => Ok(Box::new(super::reference::IpoptLipMpcPlanner::new(robot, mpc)?)),
        #[cfg(not(feature = "ipopt"))]
        "lip-mpc-ipopt" => Err("lip-mpc-ipopt needs a build with `--features ipopt` (it links coinor-libipopt)".into()),
        other => Err(format!("unknown planner `{other}` (expected one of {}, or {})", PLANNERS.join(", "), EXTRA_PLANNERS.join(", "))),
    }
}

/// One solve (warm or cold) with a panic inside the solver contained: it counts as a numerical
/// error (the caller then keeps its guess) and the solver is re-sized from scratch, so one bad
/// cycle does not end the run. Returns status, iterations and solve time.
fn guarded(solver: &mut Solver, problem: &DdMpcProblem, warm: bool) -> (Status, usize, f64) {
    let start = std::time::Instant::now();
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let info = if warm { solver.solve_warm(problem) } else { solver.solve(problem) };
        (info.status, info.iterations, info.solve_time)
    }));
    match r {
        Ok(x) => x,
        Err(_) => {
            if let Ok(fresh) = Solver::new(problem, solver.settings().clone()) {
                *solver = fresh;
            }
            (Status::NumericalError, 0, start.elapsed().as_secs_f64())
        }
    }
}

/// The hierarchical baseline: DD-MPC path layer plus velocity-tracking gait layer.
pub struct DdMpcPlanner {
    problem: DdMpcProblem,
    lip: Lip,
    robot: RobotParams,
    mpc: MpcParams,
    settings: Settings,
    solver: Option<Solver>,
    /// Last controls and the foot they were planned for (warm start).
    previous: Option<(Foot, Vec<[f64; DD_NU]>)>,
}

impl DdMpcPlanner {
    /// The DD-MPC on the modified LIP-MPC's parameters (its cost, limits and DCBFs); errors on
    /// invalid parameters.
    pub fn new(robot: &RobotParams, mpc: &MpcParams) -> Result<DdMpcPlanner, String> {
        Ok(DdMpcPlanner {
            problem: DdMpcProblem::new(robot, mpc)?,
            lip: Lip::new(robot),
            robot: *robot,
            mpc: *mpc,
            settings: Settings::default(),
            solver: None,
            previous: None,
        })
    }

    /// Cold guess: full speed, turning towards the goal within the turn bound.
    fn cold_guess(&self, x0: [f64; 3], goal: [f64; 2]) -> Vec<[f64; DD_NU]> {
        let mut x = x0;
        let v = self.mpc.vx[1];
        (0..self.mpc.horizon)
            .map(|_| {
                let (phi, _, _) = bearing(goal, x[0], x[1]);
                let err = (phi - x[2] + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
                let u = [v, err.clamp(-self.mpc.turn_rate_max, self.mpc.turn_rate_max)];
                x = self.problem.step(&x, &u);
                u
            })
            .collect()
    }

    fn controls(solver: &Solver, n: usize) -> Vec<[f64; DD_NU]> {
        (0..n).map(|k| [solver.u(k)[0], solver.u(k)[1]]).collect()
    }

    fn rollout_guess(&self, solver: &mut Solver, x0: [f64; 3], us: &[[f64; DD_NU]]) {
        let mut x = x0;
        solver.set_x(0, &x);
        for (k, u) in us.iter().enumerate() {
            solver.set_u(k, u);
            x = self.problem.step(&x, u);
            solver.set_x(k + 1, &x);
        }
    }
}

impl NavPlanner for DdMpcPlanner {
    fn name(&self) -> &str {
        "dd-mpc"
    }

    fn plan(&mut self, ctx: &PlanContext) -> Result<StepCommand, PlanError> {
        let s = ctx.state;
        if !s.iter().chain(&ctx.goal).all(|v| v.is_finite()) {
            return Err(PlanError(format!("non-finite state {s:?} or goal {:?}", ctx.goal)));
        }
        let x0 = [s[0], s[2], s[4]];
        self.problem.set(x0, ctx.goal, ctx.obstacles);
        if !self.solver.as_ref().is_some_and(|sv| sv.fits(&self.problem)) {
            let sv = Solver::new(&self.problem, self.settings.clone())
                .map_err(|e| PlanError(format!("solver cannot be sized: {e:?}")))?;
            self.solver = Some(sv);
            self.previous = None;
        }
        let n = self.mpc.horizon;
        let mut solver = self.solver.take().expect("sized above");
        let (mut iterations, mut time) = (0, 0.0);
        let mut best: Option<(Status, Vec<[f64; DD_NU]>)> = None;
        if let Some((foot, prev)) = self.previous.take() {
            let shifted = foot != ctx.stance;
            let us: Vec<[f64; DD_NU]> = (0..n).map(|k| prev[if shifted { (k + 1).min(n - 1) } else { k }]).collect();
            if shifted {
                solver.shift();
            }
            self.rollout_guess(&mut solver, x0, &us);
            let (status, it, t) = guarded(&mut solver, &self.problem, true);
            iterations += it;
            time += t;
            best = Some((status, if status == Status::NumericalError { us } else { Self::controls(&solver, n) }));
        }
        if best.as_ref().is_none_or(|(st, _)| *st != Status::Optimal) {
            let guess = self.cold_guess(x0, ctx.goal);
            self.rollout_guess(&mut solver, x0, &guess);
            let (status, it, t) = guarded(&mut solver, &self.problem, false);
            iterations += it;
            time += t;
            let cold = (status, if status == Status::NumericalError { guess } else { Self::controls(&solver, n) });
            let rank = |st: Status| match st {
                Status::Optimal => 0,
                Status::Acceptable => 1,
                Status::Infeasible => 1,
                Status::MaxIterations | Status::Stalled | Status::TimeLimit => 2,
                Status::NumericalError => 3,
            };
            best = Some(match best {
                Some(w) if rank(w.0) < rank(cold.0) => w,
                _ => cold,
            });
        }
        self.solver = Some(solver);
        let (status, controls) = best.expect("one attempt");
        if !controls.iter().flatten().all(|v| v.is_finite()) {
            return Err(PlanError(format!("DD-MPC returned non-finite controls (status {})", status.as_str())));
        }
        let max_violation = self.problem.max_violation(&controls);
        // the returned point meets every row (recomputed from the controls), optimal or not
        let feasible = max_violation <= FEASIBILITY_TOL;
        if status != Status::NumericalError {
            self.previous = Some((ctx.stance, controls.clone()));
        }
        // Gait layer: reach the commanded speed, and the lateral speed whose sign the landing
        // foot dictates, at the end of the step on the new foot, in that step's heading frame.
        let [v, omega] = controls[0];
        let vy_mid = 0.5 * (self.mpc.vy[0] + self.mpc.vy[1]);
        let lateral = if ctx.stance == Foot::Right { vy_mid } else { -vy_mid };
        let heading = s[4] + omega;
        let target = GaitTarget { forward: v, lateral, heading };
        let landing = place_foot(&s, &target, self.lip.beta, self.robot.step_duration, self.mpc.leg_reach);
        let mut x = x0;
        let mut predicted = vec![[x[0], x[1]]];
        for u in &controls {
            x = self.problem.step(&x, u);
            predicted.push([x[0], x[1]]);
        }
        Ok(StepCommand {
            landing,
            heading_change: omega,
            stats: SolveStats {
                status: status.as_str().to_string(),
                feasible,
                iterations,
                solve_time_s: time,
                max_violation,
                fallback: false,
            },
            predicted,
            footsteps: Vec::new(),
        })
    }
}
