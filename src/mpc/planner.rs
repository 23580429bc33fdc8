//! The embedding API: build a [`Planner`] once from parameters, then call [`Planner::plan`]
//! every cycle. The planner keeps one [`stageipm::Solver`] (its workspace is sized once per
//! obstacle count) and warm-starts from its last solution: unchanged when the stance foot is
//! the same as last cycle (same step, `x_0` refined), shifted by one step when it changed.
//!
//! Every obstacle is kept in the problem: none is skipped for being far away. (A DCBF row
//! bounds the *decrease* of `h` per step, `h(x_{k+1}) >= (1 - gamma) h(x_k)`, so it can be
//! active however far the obstacle is; skipping would change the answer.)

use crate::input::FieldError;
use crate::lip::{Lip, Stance, NU, NX};
use crate::mpc::evaluate::{evaluate_into, rollout_into};
use crate::mpc::guess::walking_first;
use crate::mpc::problem::MpcProblem;
use crate::mpc::request::PlanRequest;
use crate::params::{MpcParams, RobotParams};
use stageipm::{Iterate, MuStrategy, Settings, Solver, Status};

pub use crate::mpc::guess::{cold_guess, cold_guesses, velocity_guess, walking_guess, WALKING_FIRST_MAX_HORIZON};

/// Largest row violation accepted at a plan reported `optimal` (spec §2).
pub const FEASIBILITY_TOL: f64 = 1e-6;

/// One planning cycle's answer (spec §4).
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// How the cycle ended, judged on the rolled-out plan: `Optimal` only when it meets every
    /// row to [`FEASIBILITY_TOL`]. The controls track the solver's states ([`Lip::track`]), so the
    /// rollout stays on the trajectory the solver optimised; the open-loop rollout of the solver's
    /// own controls multiplies their round-off by about 3.5 per step and missed rows by 1e-6 to
    /// 4e-5 at N = 20. `NumericalError` with a small `max_violation` is a converged solve whose
    /// rolled-out plan still misses a row.
    pub status: Status,
    /// `J` at the returned controls (recomputed from `controls` and `x_0`).
    pub objective: f64,
    /// `u_0 .. u_{N-1}`: `[fx, fy, omega]`.
    pub controls: Vec<[f64; NU]>,
    /// `x_0 .. x_N`, rolled out from `x_0` through the dynamics with `controls`.
    pub states: Vec<[f64; NX]>,
    /// Interior-point iterations, over every attempt of this cycle.
    pub iterations: usize,
    /// Solver wall time of this cycle, seconds.
    pub solve_time_s: f64,
    /// Largest violation of any row of spec §2 (recomputed from `controls` and `x_0`).
    pub max_violation: f64,
    /// The solve stopped early (time limit or iteration budget) and `controls` are the last
    /// feasible plan shifted by the steps taken since it was made (see [`Planner::plan`]).
    pub fallback: bool,
}

impl Plan {
    /// Planned footsteps `(fx_k, fy_k)`, `k = 0..N-1` (`u_0` is the next landing position).
    pub fn footsteps(&self) -> impl Iterator<Item = [f64; 2]> + '_ {
        self.controls.iter().map(|u| [u[0], u[1]])
    }

    /// Planned heading changes `omega_k` per step.
    pub fn turn_rates(&self) -> impl Iterator<Item = f64> + '_ {
        self.controls.iter().map(|u| u[2])
    }

    /// Spec §4's status name. `time_limit` (only with a finite `Settings::time_limit`),
    /// `stalled` and `acceptable` (only when the rolled-out plan does not confirm it) are not in
    /// the spec's list and are reported as `max_iterations`: all mean "stopped early".
    pub fn status_str(&self) -> &'static str {
        match self.status {
            Status::TimeLimit | Status::Stalled | Status::Acceptable => Status::MaxIterations.as_str(),
            s => s.as_str(),
        }
    }
}

/// Per-cycle buffers, sized at the first cycle and reused, so that a cycle does not allocate.
#[derive(Clone, Debug, Default)]
struct Buffers {
    /// Controls of the best attempt so far.
    best: Vec<[f64; NU]>,
    /// Controls of the current attempt (or of the shifted plan).
    cand: Vec<[f64; NU]>,
    /// A start point (the warm start, or an attempt's controls kept aside).
    start: Vec<[f64; NU]>,
    /// States rolled out for an evaluation.
    states: Vec<[f64; NX]>,
    /// The last cycle's controls (the warm start).
    previous: Vec<[f64; NU]>,
    /// The last cycle's states (`previous` rolled out from its `x_0`): what a warm start
    /// re-tracks ([`PlannerOptions::retrack`]).
    previous_states: Vec<[f64; NX]>,
    /// The last plan that met every row (the fallback of a cycle that stops early).
    kept: Vec<[f64; NU]>,
}

/// The receding-horizon LIP-MPC planner.
pub struct Planner {
    robot: RobotParams,
    mpc: MpcParams,
    problem: MpcProblem,
    settings: Settings,
    solver: Option<Solver>,
    /// Stance of the warm start in `buf.previous`, if there is one.
    previous: Option<Stance>,
    /// The previous plan is a least-violation point (status infeasible): this cycle's warm
    /// start goes straight to the elastic problem ([`stageipm::Settings::elastic_start`]).
    previous_infeasible: bool,
    /// The previous cycle stopped early (no optimum): without cold retries, this cycle's warm
    /// start gets the short iteration limit [`ITER_AFTER_STOP`].
    previous_stopped: bool,
    guesses: Vec<Vec<[f64; NU]>>,
    options: PlannerOptions,
    /// Steps begun since `buf.kept` was planned (stance changes between cycles), if there is one.
    kept_age: Option<usize>,
    /// Stance of the last cycle (a change means a step began).
    last_stance: Option<Stance>,
    buf: Buffers,
    /// The best attempt's primal-dual point, once a later attempt is about to overwrite it:
    /// the next cycle's warm start begins at the returned plan's multipliers and slacks, not
    /// at those of the last attempt (after a failed rescue, a diverged cold start's).
    best_iterate: Iterate,
    /// The best attempt so far ran last: its point is the solver's (saved only when another
    /// attempt is about to run, so that a one-attempt cycle copies nothing).
    best_live: bool,
    /// `best_iterate` holds the best attempt's point: restored at the end of the cycle unless
    /// the best attempt ran last.
    best_saved: bool,
}

/// How hard one planning cycle tries, with the defaults of a one-off `solve` (best answer).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlannerOptions {
    /// Try every structured cold start with each barrier rule and keep the best local optimum
    /// (the cost is nonconvex near the goal). Default true. When false, stop at the first
    /// optimal one: what a 20 Hz loop wants.
    pub multistart: bool,
    /// Wall-time budget of one cycle in seconds: no new attempt starts after it, and each
    /// solve gets the time that is left as its limit. Default: none.
    pub time_budget: f64,
    /// Interior-point iterations over all attempts of one cycle: no new attempt starts after
    /// it, and each solve gets what is left as its iteration limit. Unlike a time budget it
    /// keeps runs deterministic. Default: none (`usize::MAX`).
    pub iteration_budget: usize,
    /// When the warm start ends without an optimum, try the cold starts. Default true. When
    /// false, the cycle ends with the warm start when it stops early with a plan meeting every
    /// row (the last feasible plan, shifted, when it still holds, else its own point), or when
    /// it is infeasible for the second cycle in a row or violates no more than `x_0` alone
    /// forces ([`MpcProblem::x0_violation`]; its least-violation point); after a cycle that
    /// stopped early, the warm start's iteration limit is [`ITER_AFTER_STOP`]. These are
    /// the cycles that cost the most time, where more starts rarely help: near the goal the cost
    /// has no regular minimum, and a run of infeasible cycles is a robot in a tight spot. The
    /// first infeasible cycle still tries the cold starts once as a rescue, for a plan that
    /// meets every row (hard rows only, [`RESCUE_ITER`] iterations each, one barrier rule, in
    /// [`RESCUE_ORDER`], until the cycle has spent [`RESCUE_BUDGET`]): a few of them find one.
    /// (Not when `x_0` alone forces the violation: then no plan meets every row, and the first
    /// start's plan, breaking only that row, settles the cycle.)
    pub cold_retry: bool,
    /// Pad a warm start shifted by one step (the stance changed) with [`pace`], walking on,
    /// rather than with the last control repeated. Default false (a one-off solve has no warm
    /// start); [`PlannerOptions::realtime`] turns it on. The repeated control keeps the lateral
    /// sway of the other foot, which the stance-alternating speed rows forbid, and its roll-out
    /// through the pendulum lands the last state far off (a lateral speed of 2 m/s), so that
    /// start violates rows and costs more iterations (paper20, lip-mpc: 15 per shifted cycle
    /// against 3 for the others); the paced one is feasible (about half as many). Per cycle
    /// both starts reach the same optimum in 98 % of the shifted cycles, the rest split evenly
    /// (cluttered20: 3613 same, 23 better from the repeated start, 19 from the paced one), so
    /// the runs in clutter go elsewhere, not worse. Collisions of lip-mpc / lip-mpc-original on
    /// cluttered20, session 16's realtime start (repeated control, stored slacks) against
    /// session 17's (paced, stale slacks set from the rows, `warm_slack_ratio`): 27 / 21 against
    /// 28 / 17 over eight disturbed seeds (160 runs each; paced alone 26 / 18), 4 / 5 against
    /// 6 / 5 undisturbed, 5 / 6 against 4 / 5 on MuJoCo; 11-35 % fewer iterations (docs/results-history.md, session 17).
    pub pace_shift: bool,
    /// Start a warm start from the last plan's steps re-tracked from the new `x_0` ([`Lip::track`]
    /// onto the last plan's states), rather than from those steps rolled out unchanged. Default
    /// true. A measured `x_0` that strayed from the one the last plan started at (estimator
    /// noise, a push, a robot that does not walk the pendulum exactly) moves an open-loop
    /// rollout's states by about 3.5 times as much per step (the pendulum's divergent
    /// component), so its start breaks rows the plan held and the solve takes many iterations to
    /// come back; the tracked start stays on the plan's states. Only a start on the hard problem
    /// is re-tracked: after a least-violation cycle ([`Status::Infeasible`], the warm start goes
    /// to the elastic problem) the plan is a robot pushing through rows, and keeping to it took
    /// the paper's planners into nearly twice as many collisions on cluttered20 under
    /// `--disturb` (six seeds: 36 / 25 against 18 / 15). An `x_0` equal to the last one leaves
    /// the start as it was, bit for bit. Iterations per cycle (each suite's table, lip-mpc / lip-mpc-original /
    /// lip-mpc-safe), rolled out against re-tracked: with `--disturb` (four seeds) 18.1-21.1 /
    /// 13.4-16.4 / 20.9-21.5 against 8.7-11.6 / 6.7-9.7 / 6.1-6.9; on the MuJoCo humanoid
    /// 6.5-7.4 / 6.7-8.6 / 8.4-8.8 against 4.5-5.0 / 4.3-5.6 / 3.6-3.8; on the exact plant the
    /// same counts and 542,036 against 542,151 iterations (docs/results-history.md, Table I on
    /// the exact LIP plant, session 26).
    pub retrack: bool,
}

impl Default for PlannerOptions {
    fn default() -> Self {
        PlannerOptions { multistart: true, time_budget: f64::INFINITY, iteration_budget: usize::MAX, cold_retry: true, pace_shift: false, retrack: true }
    }
}

impl PlannerOptions {
    /// Closed-loop use: the first optimal start wins, no cold retries where they rarely pay
    /// (`cold_retry: false`), a new step's warm start walking on (`pace_shift`), at most 600
    /// iterations per cycle (a few milliseconds at worst; deterministic, whatever the machine's
    /// load). A smaller
    /// budget shortens the tail of the cycle times but, with the plant disturbed, leaves more
    /// cycles unsolved (150: a fall on paper20 env-02 with `--disturb --seed 1`, 600: none).
    pub fn realtime() -> Self {
        PlannerOptions { multistart: false, time_budget: f64::INFINITY, iteration_budget: 600, cold_retry: false, pace_shift: true, retrack: true }
    }
}

impl Planner {
    /// Validates the parameters; the solver uses [`Planner::default_settings`].
    pub fn new(robot: RobotParams, mpc: MpcParams) -> Result<Planner, FieldError> {
        Planner::with_settings(robot, mpc, Planner::default_settings())
    }

    /// The solver's defaults with the KKT tolerance tightened to `1e-9`: the barrier leaves
    /// an objective excess of about `rows * mu`, which at `tol = 1e-6` is ~1e-6 absolute,
    /// large against objectives of order 0.1 near the goal.
    pub fn default_settings() -> Settings {
        // Mehrotra's predictor-corrector: about half the iterations of the monotone rule on
        // LIP-MPC problems (examples/solve_profile.rs); the planner also tries the monotone
        // and adaptive rules (always with multistart, else when no start reaches an optimum).
        // The exact-L1 merit line search: on the IPOPT reference set (tests/ipopt_reference.rs)
        // the best of the rules reaches IPOPT's local optimum on every problem, with the filter
        // it missed one (session 9's set); the LIP-MPC's cost is well scaled, where the merit
        // function's scale sensitivity does not bite. No polishing step: at this tolerance the
        // barrier parameter ends at its floor (1e-10) and the step changes the objective by
        // about 1e-12 relative, for 8 % of a cold and 15 % of a warm solve's instructions (N =
        // 3, 8 obstacles). The row weights
        // see slacks of at least 1e-10 (`slack_floor`): the speed rows are active on every
        // step of a straight walk, and without the floor N = 20 without obstacles ends in a
        // numerical error after 82 iterations (the recursion's control Hessians reach 1e14 and
        // lose their positive definiteness to rounding); with it (and the merit penalty's
        // relaxation after short steps), 36 iterations to the optimum (IPOPT: 25; a floor of
        // 1e-8: 33, 1e-12: 134, stalled), and the bench's warm N = 3 solve takes 3 iterations
        // instead of 4. The barrier stays at least a tenth of the primal infeasibility
        // (`mu_primal_floor`): on that walk, half of the starts moved by 1e-12 otherwise jammed
        // with `mu ~ 1e-9` against a residual of 1e-5 and went through the elastic problem
        // (61-68 iterations; with the floor 35-39, tests/planner.rs). Applied in the
        // predictor-corrector's every step it would keep warm starts' barrier high (the
        // bench's warm N = 3 solve: 3 -> 5 iterations), so it bounds only the monotone rule's
        // decrease and its start after short steps.
        // At the acceptable level two full steps that do not halve the KKT error end the solve
        // (`acceptable_stall_iter`): at N = 50 the dual residual's round-off floor (1e-8) sits
        // above `tol`, and a warm solve took 16 iterations instead of 10 waiting for
        // `acceptable_iter` (tests/planner.rs). That floor is the heading term's at the last
        // stage, which reaches the goal there: its curvature grows as `1 / d^2` (4e7 at 1.4 mm),
        // and one rounding of the position moves the gradient by 1e-7. Where the dual residual
        // is within 10 times such a floor and the rest meets `tol`, the solve ends at once
        // (`dual_floor_factor`): the bench's warm N = 50 solve in 7 iterations instead of 9,
        // cold 72 instead of 77, the same optima (tests/planner.rs). Newton steps are refined
        // once `mu <= 1e-4` (`refine_mu_max`): the same iterations, 4.6 % fewer instructions at
        // N = 3 (cold).
        // The second-order correction is tried only for steps the boundary left at least half of
        // (`soc_min_step`): at N = 50 from the straight guess (every obstacle's rows) 41 of 42
        // corrections of shorter steps failed; 14 % fewer instructions there, 75 instead of 77
        // iterations. At the barrier's floor after a full step, the plain Newton step
        // (`newton_at_floor`): one back-substitution instead of two, 4 % of a warm N = 3 solve's
        // instructions, 1.2-3.3 % of a closed-loop cycle's; on the README's N = 30 straight walks
        // it costs two of eleven warm starts a stall.
        Settings {
            tol: 1e-9,
            line_search: stageipm::LineSearch::Merit,
            mu_strategy: MuStrategy::PredictorCorrector,
            stall_iter: 30,
            polish: false,
            slack_floor: 1e-10,
            mu_primal_floor: 0.1,
            acceptable_stall_iter: 2,
            dual_floor_factor: 10.0,
            refine_mu_max: 1e-4,
            soc_min_step: 0.5,
            newton_at_floor: true,
            ..Settings::default()
        }
    }

    /// As [`Planner::new`] with explicit solver settings.
    pub fn with_settings(robot: RobotParams, mpc: MpcParams, settings: Settings) -> Result<Planner, FieldError> {
        let problem = MpcProblem::new(&robot, &mpc)?;
        Ok(Planner {
            robot,
            mpc,
            problem,
            settings,
            solver: None,
            previous: None,
            previous_infeasible: false,
            previous_stopped: false,
            guesses: Vec::new(),
            options: PlannerOptions::default(),
            kept_age: None,
            last_stance: None,
            buf: Buffers::default(),
            best_iterate: Iterate::default(),
            best_live: false,
            best_saved: false,
        })
    }

    /// Sets how hard each cycle tries (see [`PlannerOptions`]).
    pub fn set_options(&mut self, options: PlannerOptions) {
        self.options = options;
    }

    /// How hard each cycle tries (see [`PlannerOptions`]).
    pub fn options(&self) -> &PlannerOptions {
        &self.options
    }

    /// Turns the solver's iteration log (stderr, [`stageipm::Settings::verbose`]) on or off
    /// from the next cycle on: to look into one cycle of a run without the others' logs.
    pub fn set_verbose(&mut self, on: bool) {
        self.settings.verbose = on;
        if let Some(solver) = self.solver.as_mut() {
            solver.settings_mut().verbose = on;
        }
    }

    /// The robot parameters the planner was built with.
    pub fn robot(&self) -> &RobotParams {
        &self.robot
    }

    /// The MPC parameters the planner was built with.
    pub fn mpc(&self) -> &MpcParams {
        &self.mpc
    }

    /// The problem of the last cycle (e.g. to hand to a reference solver).
    pub fn problem(&self) -> &MpcProblem {
        &self.problem
    }

    /// Forgets the last solution: the next cycle starts cold.
    pub fn reset(&mut self) {
        self.previous = None;
        self.previous_infeasible = false;
        self.previous_stopped = false;
        self.kept_age = None;
        self.last_stance = None;
    }

    /// Plans one cycle. With a previous solution it first warm-starts from it; when that is
    /// not optimal (or there is none) it solves cold from each of the [`cold_guesses`] and keeps
    /// the best: optimal with the lowest objective, else the least violation.
    ///
    /// Fallback: when the cycle stops early (the time limit or the iteration budget, status
    /// `max_iterations`/`time_limit`) the planner returns the last plan that met every row,
    /// shifted by the steps begun since (a cycle per step at least is assumed): its step `k` is
    /// the stored step `k + age`, then [`pace`] steps. It is taken when its stored steps still
    /// meet every row from the new `x_0` (whatever the unconverged point), and marked
    /// [`Plan::fallback`]; its violation is reported over the whole horizon, padding included.
    /// A plan older than the horizon is not used.
    pub fn plan(&mut self, req: &PlanRequest) -> Result<Plan, FieldError> {
        let mut out = Plan {
            status: Status::NumericalError,
            objective: f64::NAN,
            controls: Vec::new(),
            states: Vec::new(),
            iterations: 0,
            solve_time_s: 0.0,
            max_violation: f64::NAN,
            fallback: false,
        };
        self.plan_into(req, &mut out)?;
        Ok(out)
    }

    /// As [`Planner::plan`], into `out`, whose vectors are reused: after the first cycle (and
    /// while the obstacle count does not grow) a cycle allocates nothing.
    pub fn plan_into(&mut self, req: &PlanRequest, out: &mut Plan) -> Result<(), FieldError> {
        req.validate()?;
        if self.last_stance.is_some_and(|s| s != req.stance) {
            if let Some(age) = self.kept_age.as_mut() {
                *age += 1;
            }
        }
        self.last_stance = Some(req.stance);
        self.problem.set(&req.state, req.stance, req.goal, &req.obstacles);
        let fits = self.solver.as_ref().is_some_and(|s| s.fits(&self.problem));
        if !fits {
            let solver = Solver::new(&self.problem, self.settings.clone())
                .map_err(|e| FieldError::new("obstacles", format!("solver cannot be sized: {e:?}")))?;
            self.best_iterate = solver.new_iterate();
            self.solver = Some(solver);
            self.previous = None;
            // every buffer at its full size now, so that no later path allocates
            let (n, b) = (self.mpc.horizon, &mut self.buf);
            for v in [&mut b.best, &mut b.cand, &mut b.start, &mut b.previous, &mut b.kept] {
                v.reserve(n);
            }
            b.states.reserve(n + 1);
            b.previous_states.reserve(n + 1);
            cold_guesses(self.problem.lip(), &req.state, req.stance, req.goal, &self.mpc, &mut self.guesses);
        }
        let n = self.mpc.horizon;
        let mut iterations = 0;
        let mut solve_time = 0.0;
        let mut best: Option<Attempt> = None;
        (self.best_live, self.best_saved) = (false, false);
        let started = std::time::Instant::now();
        let budget = self.options.time_budget;
        let left = |started: std::time::Instant| budget - started.elapsed().as_secs_f64();
        let iter_budget = self.options.iteration_budget;
        let max_iter = self.settings.max_iter;
        if let Some(solver) = self.solver.as_mut() {
            solver.settings_mut().time_limit = budget.min(self.settings.time_limit);
            solver.settings_mut().max_iter = max_iter.min(iter_budget);
        }

        // the last plan was a least-violation point: the warm start goes straight to the elastic problem
        let elastic_start = self.previous.is_some() && self.previous_infeasible;
        // what x_0 alone breaks, whatever the controls (a plan breaking no more settles a cycle)
        let forced = self.problem.x0_violation();
        // the last cycle stopped early (near the goal: no regular minimum): a short progress test
        let short = !self.options.cold_retry && self.previous.is_some() && self.previous_stopped;
        if let Some(stance) = self.previous.take() {
            // Same step: the previous solution as is. Next step: shifted, last control kept
            // (or paced, `pace_shift`).
            let shifted = stance != req.stance;
            let solver = self.solver.as_mut().expect("sized above");
            if shifted {
                solver.shift();
            }
            let prev = &self.buf.previous;
            self.buf.start.clear();
            self.buf.start.extend((0..n).map(|k| prev[if shifted { (k + 1).min(n - 1) } else { k }]));
            // the stored steps from the new x_0, each moved (`retrack`) to put the roll-out back
            // on the stored states; a shifted start's last step has no stored state to follow:
            // it stays the repeated control or walks on from where the others lead (`pace_shift`)
            let (lip, sh) = (*self.problem.lip(), shifted as usize);
            let retrack = self.options.retrack && !elastic_start;
            let pad = shifted && self.options.pace_shift;
            if retrack || pad {
                let mut x = req.state;
                for (u, x_ref) in self.buf.start[..n - sh].iter_mut().zip(&self.buf.previous_states[sh..]) {
                    if retrack {
                        *u = lip.track(&x, x_ref, u);
                    }
                    x = lip.step(&x, u);
                }
                if pad {
                    self.buf.start[n - 1] = pace(&lip, &x);
                }
            }
            set_primal(solver, self.problem.lip(), &req.state, &self.buf.start);
            solver.settings_mut().elastic_start = elastic_start;
            if short {
                let m = solver.settings().max_iter;
                solver.settings_mut().max_iter = m.min(ITER_AFTER_STOP);
            }
            let a = self.attempt(req, true, &mut iterations, &mut solve_time);
            self.keep(&mut best, a);
        }
        // without cold retries: an early stop with a plan that meets every row settles the
        // cycle, and so does a least-violation plan that cold starts are unlikely to beat
        // (the fallback plan, in `buf.cand`, is built once: no cold start follows a settled warm one)
        let mut settled_fallback = None;
        let settled = match best.as_ref() {
            Some(a) if !self.options.cold_retry => match a.status {
                // a second infeasible cycle in a row, or a plan whose only violation is what
                // x_0 forces (no control can do better)
                Status::Infeasible => elastic_start || only_x0_forced(a.max_violation, forced),
                Status::MaxIterations | Status::Stalled | Status::TimeLimit => {
                    settled_fallback = self.fallback_plan(req);
                    a.max_violation <= FEASIBILITY_TOL || settled_fallback.is_some_and(|ev| ev.max_violation <= FEASIBILITY_TOL)
                }
                _ => false,
            },
            _ => false,
        };
        // Without cold retries, once a least-violation plan is in hand (the warm start's, or the
        // first cold start's in a cycle without one) the remaining cold starts are a rescue: only
        // for a plan meeting every row (hard rows, no elastic phase), RESCUE_ITER iterations
        // each, one barrier rule, RESCUE_BUDGET in the cycle. (A warm start that stopped early at
        // a violating point, without a fallback, still gets the full cold starts: they are what
        // finds a plan there, on the MuJoCo robot for one.)
        let cold_retry = self.options.cold_retry;
        let in_rescue = |best: &Option<Attempt>| !cold_retry && best.as_ref().is_some_and(|a| a.status == Status::Infeasible);
        // and the first cold start that stops early with a plan meeting every row settles the
        // cycle, as a warm start's would (near the goal every start stalls; on a robot whose
        // measured state strays from the plan the warm start's point may not hold), and so does
        // a plan breaking no more than x_0 forces (no rescue can find a plan meeting every row)
        let settles = |best: &Option<Attempt>| {
            !cold_retry
                && best.as_ref().is_some_and(|a| {
                    (a.max_violation <= FEASIBILITY_TOL && stopped_early(a.status))
                        || (forced > FEASIBILITY_TOL && a.status == Status::Infeasible && only_x0_forced(a.max_violation, forced))
                })
        };
        if !settled && best.as_ref().is_none_or(|a| a.status != Status::Optimal) {
            cold_guesses(self.problem.lip(), &req.state, req.stance, req.goal, &self.mpc, &mut self.guesses);
            // First with the given settings, then with the monotone barrier rule (the most
            // robust), then with the adaptive rule, which copes better with the heading term
            // near the goal. With multistart every rule runs, since they reach different local
            // optima of the nonconvex problem (0.4 m from the goal on paper20/env-06 only the
            // adaptive rule, from one of the ten starts, reaches IPOPT's 271.0; the others end
            // at 654.5 or 1253.6, tests/ipopt_reference.rs); without, the next rule runs only
            // while no start has reached an optimum.
            for (round, strategy) in [None, Some(MuStrategy::Monotone), Some(MuStrategy::Adaptive)].into_iter().enumerate() {
                let spent = best.is_some() && (left(started) <= 0.0 || iterations >= iter_budget);
                let optimal = best.as_ref().is_some_and(|a| a.status == Status::Optimal);
                if (optimal && !self.options.multistart) || spent || (in_rescue(&best) && round > 0) || settles(&best) {
                    break;
                }
                let solver = self.solver.as_mut().expect("sized above");
                let given = self.settings.mu_strategy;
                if strategy == Some(given) {
                    continue;
                }
                solver.settings_mut().mu_strategy = strategy.unwrap_or(given);
                // the guesses tried in this round (a rescue takes them in its own order)
                let mut tried = 0u64;
                for _ in 0..self.guesses.len() {
                    let g = next_guess(tried, self.guesses.len(), in_rescue(&best), rescue_order(&self.mpc));
                    tried |= 1 << g;
                    let done = (best.as_ref().is_some_and(|a| a.status == Status::Optimal) && !self.options.multistart) || settles(&best);
                    let spent = best.is_some() && (left(started) <= 0.0 || iterations >= iter_budget);
                    if done || spent {
                        break;
                    }
                    let solver = self.solver.as_mut().expect("sized above");
                    solver.settings_mut().time_limit = left(started).max(1e-4).min(self.settings.time_limit);
                    solver.settings_mut().max_iter = max_iter.min(iter_budget.saturating_sub(iterations).max(1));
                    if in_rescue(&best) {
                        if iterations >= RESCUE_BUDGET {
                            break;
                        }
                        let m = solver.settings().max_iter;
                        solver.settings_mut().max_iter = m.min(RESCUE_ITER).min(RESCUE_BUDGET - iterations);
                        solver.settings_mut().elastic_fallback = false;
                    }
                    for (k, u) in self.guesses[g].iter().enumerate() {
                        solver.set_u(k, u);
                    }
                    self.stash_best();
                    let a = self.attempt(req, false, &mut iterations, &mut solve_time);
                    self.solver.as_mut().expect("sized").settings_mut().elastic_fallback = self.settings.elastic_fallback;
                    self.keep(&mut best, a);
                }
                self.solver.as_mut().expect("sized above").settings_mut().mu_strategy = given;
            }
        }
        if self.best_saved && !self.best_live {
            let solver = self.solver.as_mut().expect("sized above");
            solver.restore_iterate(&self.best_iterate).expect("made by this solver");
        }
        let mut best = best.expect("at least one attempt");
        if !(best.objective.is_finite() && best.max_violation.is_finite()) {
            // Every attempt diverged: report the (finite) first cold guess rather than NaN,
            // which JSON cannot carry.
            cold_guess(self.problem.lip(), &req.state, req.stance, req.goal, &self.mpc, &mut self.buf.best);
            let ev = self.evaluate(req, false);
            if !(ev.objective.is_finite() && ev.max_violation.is_finite()) {
                // not even a plain walk toward the goal has a finite cost and violation: the
                // numbers overflow double precision, and no plan can be reported honestly
                // (found by the `solve_json` fuzz target: `q` = 1.01e308)
                return Err(FieldError::new(
                    "mpc",
                    format!(
                        "the problem is not finite at any point tried (at the first cold guess: objective {:.3e}, largest violation {:.3e}): a weight, distance or bound too large for double precision",
                        ev.objective, ev.max_violation
                    ),
                ));
            }
            best = Attempt { status: Status::NumericalError, objective: ev.objective, max_violation: ev.max_violation, converged: false };
        }
        let fallback = if settled {
            self.take_fallback(&mut best, settled_fallback)
        } else {
            self.fallback(req, &mut best)
        };
        let x0_forced = only_x0_forced(best.max_violation, forced);
        let buf = &mut self.buf;
        if !fallback && best.status != Status::NumericalError && best.max_violation <= FEASIBILITY_TOL {
            buf.kept.clear();
            buf.kept.extend_from_slice(&buf.best);
            self.kept_age = Some(0);
        }
        if best.status != Status::NumericalError {
            buf.previous.clear();
            buf.previous.extend_from_slice(&buf.best);
            self.previous = Some(req.stance);
            // an infeasibility that x_0 alone forces leaves the hard problem feasible (the
            // stage-0 turn pinned, `MpcProblem::omega_bound`): the next cycle starts there
            self.previous_infeasible = best.status == Status::Infeasible && !x0_forced;
            self.previous_stopped = stopped_early(best.status);
        }
        out.controls.clear();
        out.controls.extend_from_slice(&buf.best);
        rollout_into(&self.robot, &req.state, &out.controls, &mut out.states);
        if best.status != Status::NumericalError {
            self.buf.previous_states.clear();
            self.buf.previous_states.extend_from_slice(&out.states);
        }
        out.status = best.status;
        out.objective = best.objective;
        out.iterations = iterations;
        out.solve_time_s = solve_time;
        out.max_violation = best.max_violation;
        out.fallback = fallback;
        Ok(())
    }

    /// Makes attempt `a` (its controls in `buf.cand`) the best when it beats `best`.
    fn keep(&mut self, best: &mut Option<Attempt>, a: Attempt) {
        let better = best.as_ref().is_none_or(|b| a.better_than(b));
        self.best_live = better;
        if better {
            std::mem::swap(&mut self.buf.best, &mut self.buf.cand);
            *best = Some(a);
        }
    }

    /// Before an attempt that overwrites the solver's point: saves it when it is the best
    /// attempt's (see [`Planner::best_iterate`]), once per best attempt.
    fn stash_best(&mut self) {
        if self.best_live {
            let solver = self.solver.as_ref().expect("sized");
            solver.save_iterate(&mut self.best_iterate).expect("made by this solver");
            (self.best_live, self.best_saved) = (false, true);
        }
    }

    /// Evaluates `buf.cand` (or `buf.best`) for this cycle's request.
    fn evaluate(&mut self, req: &PlanRequest, cand: bool) -> crate::mpc::evaluate::Evaluation {
        let b = &mut self.buf;
        let controls = if cand { &b.cand } else { &b.best };
        evaluate_into(&self.robot, &self.mpc, &req.state, req.stance, req.goal, &req.obstacles, controls, &mut b.states)
    }

    /// Replaces an early-stopped `best` by the kept plan, shifted, when its stored steps still
    /// meet every row (see [`Planner::plan`]), unless `best` meets every row and the fallback's
    /// padding does not. Returns whether it did.
    fn fallback(&mut self, req: &PlanRequest, best: &mut Attempt) -> bool {
        if !stopped_early(best.status) {
            return false;
        }
        let ev = self.fallback_plan(req);
        self.take_fallback(best, ev)
    }

    /// The second half of [`Planner::fallback`]: takes the fallback plan already in `buf.cand`
    /// (its evaluation `ev`, `None` when it does not hold) for the early-stopped `best`.
    fn take_fallback(&mut self, best: &mut Attempt, ev: Option<crate::mpc::evaluate::Evaluation>) -> bool {
        let Some(ev) = ev else { return false };
        if !stopped_early(best.status) {
            return false;
        }
        if best.max_violation <= FEASIBILITY_TOL && !(ev.max_violation <= FEASIBILITY_TOL) {
            return false;
        }
        std::mem::swap(&mut self.buf.best, &mut self.buf.cand);
        *best = Attempt { status: best.status, objective: ev.objective, max_violation: ev.max_violation, converged: false };
        true
    }

    /// The kept plan shifted by its age and padded with [`pace`] steps, into `buf.cand`, with its
    /// evaluation over the whole horizon; `None` when there is no kept plan or its stored steps
    /// no longer meet every row from the new `x_0`.
    fn fallback_plan(&mut self, req: &PlanRequest) -> Option<crate::mpc::evaluate::Evaluation> {
        let n = self.mpc.horizon;
        let age = self.kept_age.filter(|&a| a < n)?;
        let lip = *self.problem.lip();
        let b = &mut self.buf;
        let mut x = req.state;
        b.cand.clear();
        for k in 0..n {
            let u = if k + age < n { b.kept[k + age] } else { pace(&lip, &x) };
            x = lip.step(&x, &u);
            b.cand.push(u);
        }
        // the stored steps must still meet every row from the new x_0 (they do unless the
        // robot strayed from the plan or the world changed); the padding is judged, not required
        let (robot, mpc) = (&self.robot, &self.mpc);
        let stored = evaluate_into(robot, mpc, &req.state, req.stance, req.goal, &req.obstacles, &b.cand[..n - age], &mut b.states);
        if stored.max_violation.is_nan() || stored.max_violation > FEASIBILITY_TOL {
            return None;
        }
        Some(self.evaluate(req, true))
    }

    /// One solve from the solver's stored point (cold: controls kept, states rolled out; warm:
    /// the whole primal-dual iterate), judged on the rolled-out controls.
    fn attempt(&mut self, req: &PlanRequest, warm: bool, iterations: &mut usize, time: &mut f64) -> Attempt {
        let info = self.guarded_solve(warm);
        let settings = self.solver.as_mut().expect("sized").settings_mut();
        settings.elastic_start = false;
        settings.stall_iter = self.settings.stall_iter;
        *iterations += info.iterations;
        *time += info.solve_time;
        let mut a = self.judge(req, &info);
        if a.status == Status::Infeasible && a.max_violation <= FEASIBILITY_TOL {
            // The elastic fallback found a point that meets every row: the problem is feasible
            // after all. Solve the hard problem again from there.
            let solver = self.solver.as_mut().expect("sized");
            // a's controls aside in `start` while the re-solve is judged in `cand`
            std::mem::swap(&mut self.buf.start, &mut self.buf.cand);
            set_primal(solver, self.problem.lip(), &req.state, &self.buf.start);
            let info = self.guarded_solve(true);
            *iterations += info.iterations;
            *time += info.solve_time;
            let b = self.judge(req, &info);
            if b.better_than(&a) {
                a = b;
            } else {
                std::mem::swap(&mut self.buf.start, &mut self.buf.cand);
            }
        }
        if a.status == Status::Infeasible && a.max_violation <= FEASIBILITY_TOL {
            // A point meeting every row disproves infeasibility: the solve did not converge.
            a.status = Status::MaxIterations;
        }
        a
    }

    /// Runs the solver, containing a panic inside it (a solver bug must not take down the
    /// embedding robot or the command line): the attempt then counts as a numerical error
    /// and the solver is rebuilt, since its iterate may be inconsistent.
    fn guarded_solve(&mut self, warm: bool) -> stageipm::Info {
        let problem = &self.problem;
        let solver = self.solver.as_mut().expect("sized");
        let run = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            if warm {
                solver.solve_warm(problem)
            } else {
                solver.solve(problem)
            }
        }));
        match run {
            Ok(info) => info,
            Err(_) => {
                let (settings, controls) = (solver.settings().clone(), read_controls(solver, self.mpc.horizon));
                let mut fresh = Solver::new(problem, settings).expect("same shape as before");
                for (k, u) in controls.iter().enumerate() {
                    if u.iter().all(|v| v.is_finite()) {
                        fresh.set_u(k, u);
                    }
                }
                self.solver = Some(fresh);
                stageipm::Info { status: Status::NumericalError, ..stageipm::Info::default() }
            }
        }
    }

    /// Reads the solver's point and status into an [`Attempt`], with the violation and objective
    /// recomputed from the controls. A solve that stopped short of the (tight) tolerance but
    /// whose returned point meets the acceptable level counts as optimal (as IPOPT's
    /// "solved to acceptable level"); an "optimal" whose rollout violates a row does not.
    /// The attempt's controls are left in `buf.cand`.
    fn judge(&mut self, req: &PlanRequest, info: &stageipm::Info) -> Attempt {
        let solver = self.solver.as_ref().expect("sized");
        let n = self.mpc.horizon;
        read_plan(solver, self.problem.lip(), &req.state, n, &mut self.buf.cand);
        let ev = self.evaluate(req, true);
        let feasible = ev.max_violation <= FEASIBILITY_TOL;
        let acceptable = feasible
            && info.dual_infeasibility <= ACCEPTABLE_TOL
            && info.complementarity <= ACCEPTABLE_TOL
            && ev.objective.is_finite();
        let status = match info.status {
            // x_0 alone violates a row: no control can help, the plan is the least-violating one.
            _ if self.problem.x0_violation() > FEASIBILITY_TOL => Status::Infeasible,
            // elastic obstacle rows: the optimum of the penalised problem violates a row, so the
            // hard problem has no solution near it; the plan is the least-violating (safest) one
            Status::Optimal | Status::Acceptable if !feasible && self.mpc.soft_dcbf > 0.0 => Status::Infeasible,
            Status::Optimal if !feasible => Status::NumericalError,
            Status::Acceptable | Status::NumericalError | Status::MaxIterations | Status::Stalled if acceptable => Status::Optimal,
            // the line search found no acceptable point from a plan that meets every row (near
            // the goal, where the heading term has no regular minimum): a stop without progress
            // at a feasible point, whose plan is as good as any early stop's
            Status::NumericalError if feasible && ev.objective.is_finite() => Status::Stalled,
            s => s,
        };
        let converged = info.status == Status::Optimal && status == Status::NumericalError;
        Attempt { status, objective: ev.objective, max_violation: ev.max_violation, converged }
    }
}

/// Iteration limit of a realtime warm start after a cycle that stopped early: that cycle had no
/// optimum to converge to, the next one rarely has (near the goal, where the heading term has no
/// regular minimum), and its fallback is ready. A problem that does have an optimum gets there
/// over a few cycles, each going on from the last one's point (real-time iterations). Measured on
/// paper20 (`lipmpc navigate`): p99 33 -> 24 iterations per cycle, against the progress test
/// alone (`stall_iter` 10), with the same runs.
pub const ITER_AFTER_STOP: usize = 10;

/// Iteration limit of each cold start of a realtime rescue (the first infeasible cycle, see
/// [`PlannerOptions::cold_retry`]; also a cycle without a warm start once a cold start ended
/// infeasible). The cold starts that reach an optimum there do so in 14-22
/// iterations on paper20 and cluttered20; a failing one ran 40-160 (hard phase and elastic
/// phase), and three barrier rules in turn made such a cycle spend its whole 600-iteration budget.
pub const RESCUE_ITER: usize = 25;

/// Iterations of a realtime rescue cycle, its warm start (or first cold start) included, after
/// which no further cold start is tried. The rescue rarely finds a plan, and mostly from the
/// first starts of [`RESCUE_ORDER`]: lip-mpc and lip-mpc-original on paper20 and cluttered20,
/// `--disturb --seed 0..=3`, found one in 74 of 2367 rescue cycles at a budget of 200 (the
/// other 2293 spent all of it), 54 from the first start and 12 from the stopping one; with
/// the stopping start second, a budget of 120 keeps 67 of them (in the old order 56, and 150
/// kept 60) for 39 % fewer rescue iterations. On the undisturbed suites the longest cycles are
/// such rescues (after a warm start's two phases, every start failing): 0.7-1.5 ms on the
/// development host, where 200 iterations took 1.3-2.4 ms.
pub const RESCUE_BUDGET: usize = 120;

/// The order in which a rescue tries the [`cold_guesses`] at horizons beyond
/// [`WALKING_FIRST_MAX_HORIZON`]: the velocity-kept one turning towards the goal (the first),
/// then the stopping one (`kappa = c`, the fifth: a robot in a tight spot stops), then the others
/// in their order. Up to it the walking guess comes first and these two are the second and the
/// sixth ([`rescue_order`]): session 18's order, measured before the walking guess (session 23).
pub const RESCUE_ORDER: [usize; 2] = [0, 4];

/// [`RESCUE_ORDER`] for the horizon of `mpc`: the same guesses wherever the walking one stands.
pub fn rescue_order(mpc: &MpcParams) -> [usize; 2] {
    if walking_first(mpc) {
        RESCUE_ORDER.map(|g| g + 1)
    } else {
        RESCUE_ORDER
    }
}

/// The next of `n` cold guesses not yet `tried` (a bit per guess): the first one in a rescue's
/// `order` ([`rescue_order`]), else in their order.
fn next_guess(tried: u64, n: usize, rescue: bool, order: [usize; 2]) -> usize {
    debug_assert!(n <= 64, "a bit per guess");
    let untried = |g: &usize| *g < n && tried & (1 << g) == 0;
    let first = if rescue { order.iter().copied().find(untried) } else { None };
    first.or_else(|| (0..n).find(untried)).unwrap_or(0)
}

/// Acceptable KKT level (scaled dual infeasibility and complementarity) for a solve that ran
/// into round-off before reaching the tight target tolerance.
pub const ACCEPTABLE_TOL: f64 = 1e-6;

/// One solve's outcome (its controls live in the planner's buffers).
#[derive(Clone, Copy, Debug)]
struct Attempt {
    status: Status,
    objective: f64,
    max_violation: f64,
    /// The solver reached its optimum and only the plan rolled out from its controls misses a
    /// row: at long horizons the pendulum amplifies the rollout's round-off by `e^(beta T)`
    /// (about 3.5) per step, 1e-5 after 20 steps. Reported `numerical_error`, but ranked with
    /// the least-violation points, by its violation: it is the safest plan such a cycle has.
    converged: bool,
}

impl Attempt {
    /// Optimal beats everything (lower objective first); then a plan that meets every row
    /// (the safest, even if not converged), by lower objective; then the status rank, the
    /// smaller violation and, at equal violation (e.g. `x_0` alone violates a row, whatever
    /// the controls), the lower objective.
    fn better_than(&self, other: &Attempt) -> bool {
        let key = |a: &Attempt| (a.status != Status::Optimal, !(a.max_violation <= FEASIBILITY_TOL), a.rank());
        let (ka, kb) = (key(self), key(other));
        if ka != kb {
            return ka < kb;
        }
        if !ka.1 || (self.max_violation - other.max_violation).abs() <= 1e-8 {
            return self.objective < other.objective;
        }
        self.max_violation < other.max_violation
    }

    /// [`rank`] of the status; a converged solve's plan that misses a row ranks as a
    /// least-violation point.
    fn rank(&self) -> u8 {
        if self.converged { rank(Status::Infeasible) } else { rank(self.status) }
    }
}

/// Sets the solver's primal point to `controls` and the states rolled out from `x0`.
fn set_primal(solver: &mut Solver, lip: &Lip, x0: &[f64; NX], controls: &[[f64; NU]]) {
    let mut x = *x0;
    solver.set_x(0, &x);
    for (k, u) in controls.iter().enumerate() {
        solver.set_u(k, u);
        x = lip.step(&x, u);
        solver.set_x(k + 1, &x);
    }
}

/// The step that goes on walking straight: the forward speed kept and the lateral sway mirrored
/// (what the alternating stance asks for), in the heading frame, no turn. Per axis the foot goes
/// at `p + g v` with `g = (c - 1)/(beta s)` (keeps `v`) or `(c + 1)/(beta s)` (flips it). It pads
/// a shifted plan past the stored horizon.
pub fn pace(lip: &Lip, x: &[f64; NX]) -> [f64; NU] {
    let (sin, cos) = x[4].sin_cos();
    let (lon, lat) = (cos * x[1] + sin * x[3], -sin * x[1] + cos * x[3]);
    let (keep, flip) = ((lip.c - 1.0) / (lip.beta * lip.s), (lip.c + 1.0) / (lip.beta * lip.s));
    let (d0, d1) = (keep * lon, flip * lat);
    [x[0] + cos * d0 - sin * d1, x[2] + sin * d0 + cos * d1, 0.0]
}

/// Whether a plan violating rows by `max_violation` breaks no more than `x_0` alone forces
/// (`forced`, [`MpcProblem::x0_violation`]): no control does better.
fn only_x0_forced(max_violation: f64, forced: f64) -> bool {
    max_violation <= forced + 1e-8
}

/// The solve stopped before an answer (iteration or time limit, no progress): its point is the
/// last accepted iterate, and the fallback plan may stand in for it.
fn stopped_early(s: Status) -> bool {
    matches!(s, Status::MaxIterations | Status::Stalled | Status::TimeLimit)
}

/// After [`Solver::shift`] of a LIP-MPC iterate: the repeated last control replaced by
/// [`pace`]'s walking-on step from `x_{N-1}`, and `x_N` by its successor; the other shifted
/// states stay (no roll-out through the unstable pendulum). What [`PlannerOptions::pace_shift`]
/// asks of the planner, for a caller holding the solver itself (the benchmark).
pub fn pace_shifted(solver: &mut Solver, lip: &Lip) {
    let n = solver.horizon();
    let xl: [f64; NX] = solver.x(n - 1).try_into().expect("LIP-MPC state");
    let u = pace(lip, &xl);
    solver.set_u(n - 1, &u);
    solver.set_x(n, &lip.step(&xl, &u));
}

/// Preference between attempts: optimal, then acceptable (converged to the looser level, which
/// [`Planner::judge`] turns into optimal when the rolled-out plan confirms it), then infeasible
/// (a least-violation point), then the rest.
fn rank(s: Status) -> u8 {
    match s {
        Status::Optimal => 0,
        Status::Acceptable => 1,
        Status::Infeasible => 1,
        Status::MaxIterations | Status::Stalled | Status::TimeLimit => 2,
        Status::NumericalError => 3,
    }
}

/// The solver's plan as controls into `out`: each step [`Lip::track`]s the solver's own states
/// from the state the controls before it reach, so that the plan's rollout (which judges it)
/// follows the trajectory the solver optimised. Its first step is the solver's (`x_0` is
/// given). A step whose correction is not finite (a failed solve's states) is the solver's.
fn read_plan(solver: &Solver, lip: &Lip, x0: &[f64; NX], n: usize, out: &mut Vec<[f64; NU]>) {
    let reference = |k: usize| {
        let u_ref: [f64; NU] = solver.u(k).try_into().expect("nu = 3");
        let x_ref: [f64; NX] = solver.x(k).try_into().expect("nx = 5");
        (u_ref, x_ref)
    };
    track_plan(lip, x0, n, reference, out);
}

/// Controls into `out` whose rollout from `x0` follows a solver's trajectory, `reference(k)`
/// giving its `(u_k, x_k)`: each step [`Lip::track`]s it from where the steps before lead; a
/// step whose correction is not finite is the solver's own.
pub(crate) fn track_plan(
    lip: &Lip,
    x0: &[f64; NX],
    n: usize,
    reference: impl Fn(usize) -> ([f64; NU], [f64; NX]),
    out: &mut Vec<[f64; NU]>,
) {
    out.clear();
    let mut x = *x0;
    for k in 0..n {
        let (u_ref, x_ref) = reference(k);
        let tracked = lip.track(&x, &x_ref, &u_ref);
        let u = if tracked.iter().all(|v| v.is_finite()) { tracked } else { u_ref };
        x = lip.step(&x, &u);
        out.push(u);
    }
}

fn read_controls(solver: &Solver, n: usize) -> Vec<[f64; NU]> {
    (0..n).map(|k| solver.u(k).try_into().expect("nu = 3")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A rescue takes the velocity-kept guess, then the stopping one, then the rest in order, each once;
    /// other cold starts take them in order.
    #[test]
    fn a_rescue_tries_the_stopping_start_second_and_every_start_once() {
        let n = 11;
        let order = |rescue: bool, horizon: usize| {
            let o = rescue_order(&MpcParams { horizon, ..MpcParams::default() });
            let mut tried = 0u64;
            (0..n)
                .map(|_| {
                    let g = next_guess(tried, n, rescue, o);
                    tried |= 1 << g;
                    g
                })
                .collect::<Vec<_>>()
        };
        // the walking guess first (N <= WALKING_FIRST_MAX_HORIZON): the rescue's two are one on
        assert_eq!(order(true, 3), [1, 5, 0, 2, 3, 4, 6, 7, 8, 9, 10]);
        assert_eq!(order(true, 10), [0, 4, 1, 2, 3, 5, 6, 7, 8, 9, 10]);
        assert_eq!(order(false, 3), (0..n).collect::<Vec<_>>());
        let o = rescue_order(&MpcParams::default());
        // a cycle that turns into a rescue after its first cold start (the walking guess) goes on
        // with the velocity-kept one, then the stopping one
        assert_eq!(next_guess(1, n, true, o), 1);
        assert_eq!(next_guess(0b11, n, true, o), 5);
        // fewer guesses than the order names: the order's missing ones are skipped
        assert_eq!(next_guess(0b11, 3, true, o), 2);
    }

    /// The guesses are the same set at every horizon, the walking one first up to
    /// `WALKING_FIRST_MAX_HORIZON` and last beyond, and `cold_guess` is the first.
    #[test]
    fn the_walking_guess_is_first_up_to_its_horizon_and_last_beyond() {
        let lip = Lip::new(&crate::params::RobotParams::default());
        let x0 = [0.0, 0.5, 0.0, 0.2, 0.6];
        let goal = [8.0, 6.0];
        for (horizon, walking_at) in [(3, 0), (WALKING_FIRST_MAX_HORIZON, 0), (WALKING_FIRST_MAX_HORIZON + 1, 10), (20, 10)] {
            let mpc = MpcParams { horizon, ..MpcParams::default() };
            let mut all = Vec::new();
            cold_guesses(&lip, &x0, Stance::Right, goal, &mpc, &mut all);
            assert_eq!(all.len(), 11);
            let (mut walking, mut kept, mut first) = (Vec::new(), Vec::new(), Vec::new());
            walking_guess(&lip, &x0, Stance::Right, goal, &mpc, &mut walking);
            velocity_guess(&lip, &x0, goal, &mpc, &mut kept);
            cold_guess(&lip, &x0, Stance::Right, goal, &mpc, &mut first);
            assert_eq!(all[walking_at], walking, "N = {horizon}");
            assert_eq!(all[if walking_at == 0 { 1 } else { 0 }], kept, "N = {horizon}");
            assert_eq!(all[0], first);
            assert_ne!(walking, kept);
            assert!(all.iter().all(|g| g.len() == horizon));
        }
    }
}
