//! The embedding API: warm starts along a closed loop, re-sizing for a new obstacle count,
//! refusal of bad requests, and robustness near the goal.

use lipmpc::lip::{Lip, Stance};
use lipmpc::mpc::planner::{cold_guess, velocity_guess, walking_guess, PlannerOptions, FEASIBILITY_TOL, ITER_AFTER_STOP, RESCUE_BUDGET, RESCUE_ITER};
use lipmpc::mpc::{evaluate, MpcProblem, Plan, PlanRequest, Planner};
use lipmpc::obstacle::Obstacle;
use lipmpc::params::{MpcParams, RobotParams};
use lipmpc::scenario::Scenario;
use stageipm::{Settings, Solver, StageProblem, Status};
use std::path::Path;

/// The request as a problem file, to reproduce a failure with `lipmpc solve`.
fn problem_json(mpc: &MpcParams, req: &PlanRequest) -> String {
    serde_json::json!({"mpc": mpc, "state": req.state, "stance": req.stance, "goal": req.goal, "obstacles": req.obstacles})
        .to_string()
}

struct Lcg(u64);

impl Lcg {
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }
}

fn map(name: &str) -> Scenario {
    Scenario::load(&Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/scenarios/paper20")).join(name)).unwrap()
}

/// A 20 Hz loop on the LIP for `steps` steps from the map's start: 8 cycles per step, each
/// predicting the end-of-step state from the current one and the time left; the foot lands at
/// the last command. `each(step, cycle, request, plan)` sees every cycle. Returns the last state.
fn closed_loop(planner: &mut Planner, scen: &Scenario, steps: usize, each: impl FnMut(usize, usize, &PlanRequest, &Plan)) -> [f64; 5] {
    closed_loop_measured(planner, scen, steps, None, each)
}

/// [`closed_loop`] with the measured velocity off by up to `noise.1` per axis (uniform, drawn
/// from `noise.0`) before the prediction.
fn closed_loop_measured(
    planner: &mut Planner,
    scen: &Scenario,
    steps: usize,
    mut noise: Option<(Lcg, f64)>,
    mut each: impl FnMut(usize, usize, &PlanRequest, &Plan),
) -> [f64; 5] {
    let lip = Lip::new(planner.robot());
    let mut x = [scen.start.position[0], 0.0, scen.start.position[1], 0.0, scen.start.heading];
    let mut foot = [x[0], x[2]];
    let mut stance = Stance::Right;
    for step in 0..steps {
        let mut command = None;
        for cycle in 0..8 {
            let left = lip.step_duration * (8 - cycle) as f64 / 8.0;
            let elapsed = lip.step_duration - left;
            let mut now = lip.predict_in_step(&x, foot, elapsed);
            if let Some((lcg, v)) = noise.as_mut() {
                now[1] += lcg.range(-*v, *v);
                now[3] += lcg.range(-*v, *v);
            }
            let x0 = lip.predict_in_step(&now, foot, left);
            let req = PlanRequest { state: x0, stance: stance.other(), goal: scen.goal, obstacles: scen.obstacles.clone() };
            let plan = planner.plan(&req).unwrap();
            each(step, cycle, &req, &plan);
            command = Some(plan.controls[0]);
        }
        // End of step: the CoM follows the pendulum, the swing foot lands at the command.
        let u = command.unwrap();
        x = lip.predict_in_step(&x, foot, lip.step_duration);
        x[4] += u[2];
        foot = [u[0], u[1]];
        stance = stance.other();
    }
    x
}

/// Every warm-started plan of [`closed_loop`] must be optimal, feasible, and reported with the
/// independently recomputed figures. A new step's warm start padded with a walking-on step
/// (`pace_shift`) costs the modified LIP-MPC fewer iterations than one repeating the last control.
#[test]
fn closed_loop_warm_starts_stay_optimal() {
    let robot = RobotParams::default();
    let scen = map("env-03.json");
    for (modified, mpc) in [(true, MpcParams::default()), (false, MpcParams::original())] {
        let mut shifted_iterations = [0; 2];
        for pace_shift in [false, true] {
            let mut planner = Planner::new(robot, mpc).unwrap();
            planner.set_options(PlannerOptions { pace_shift, ..PlannerOptions::default() });
            let mut cycles = 0;
            let x = closed_loop(&mut planner, &scen, 40, |_, cycle, req, plan| {
                cycles += 1;
                if cycle == 0 && cycles > 1 {
                    shifted_iterations[pace_shift as usize] += plan.iterations;
                }
                assert_eq!(plan.status, Status::Optimal, "cycle {cycles}: {}", problem_json(&mpc, req));
                assert!(plan.max_violation <= 1e-6);
                let ev = evaluate(&robot, &mpc, &req.state, req.stance, req.goal, &req.obstacles, &plan.controls);
                assert_eq!((ev.objective, ev.max_violation), (plan.objective, plan.max_violation));
                assert_eq!(plan.states[0], req.state);
                assert_eq!(plan.states.len(), mpc.horizon + 1);
                assert_eq!(plan.footsteps().next(), Some([plan.controls[0][0], plan.controls[0][1]]));
                assert_eq!(plan.turn_rates().count(), mpc.horizon);
            });
            // The loop made progress towards the goal.
            let d0 = (scen.goal[0] - scen.start.position[0]).hypot(scen.goal[1] - scen.start.position[1]);
            assert!((scen.goal[0] - x[0]).hypot(scen.goal[1] - x[2]) < d0 - 3.0);
        }
        // (the original's cycles cost about the same either way, and one paced start needs the
        // cold starts: 1092 iterations against 20 for the rest)
        let [repeated, paced] = shifted_iterations;
        assert!(!modified || paced * 4 < repeated * 3, "iterations of the new steps' cycles: paced {paced}, repeated {repeated}");
    }
}

/// The solver's iteration log (`Planner::set_verbose`, what `examples/replay.rs` turns on for
/// the cycles it looks into) changes no plan: a verbose planner and a quiet one, switched on and
/// off between cycles, plan the same steps bit for bit.
#[test]
fn the_iteration_log_changes_no_plan() {
    let robot = RobotParams::default();
    let lip = Lip::new(&robot);
    let scen = map("env-05.json");
    let mut quiet = Planner::new(robot, MpcParams::default()).unwrap();
    let mut logged = Planner::new(robot, MpcParams::default()).unwrap();
    let mut x = [scen.start.position[0], 0.0, scen.start.position[1], 0.0, scen.start.heading];
    let mut stance = Stance::Right;
    for step in 0..6 {
        logged.set_verbose(step % 2 == 1);
        let req = PlanRequest { state: x, stance, goal: scen.goal, obstacles: scen.obstacles.clone() };
        let (a, b) = (quiet.plan(&req).unwrap(), logged.plan(&req).unwrap());
        assert_eq!((a.controls.clone(), a.iterations, a.status_str()), (b.controls.clone(), b.iterations, b.status_str()), "step {step}");
        x = lip.step(&x, &a.controls[0]);
        stance = stance.other();
    }
}

/// `MpcParams::speed_margin` (lip-mpc-safe's, beyond the spec) holds the planned states below
/// `vx_max - speed_margin` and leaves the stage-0 row, on the given `x_0`, at `vx_max`: walked
/// on env-03 every plan is optimal with every planned forward speed under the lower limit
/// (without the margin some exceed it), the independent evaluation judges the planned states
/// by the lower limit, and an `x_0` between the two limits is no violation.
#[test]
fn a_speed_margin_holds_the_planned_states_below_the_limit_but_not_x0() {
    let robot = RobotParams::default();
    let scen = map("env-03.json");
    let lon = |x: &[f64; 5]| x[4].cos() * x[1] + x[4].sin() * x[3];
    let margin = 0.05;
    let plain = MpcParams::default();
    let tight = MpcParams { speed_margin: margin, ..plain };
    let limit = tight.vx[1] - margin;
    let mut fastest = [0.0_f64; 2];
    for (i, mpc) in [plain, tight].into_iter().enumerate() {
        let mut planner = Planner::new(robot, mpc).unwrap();
        closed_loop(&mut planner, &scen, 30, |step, cycle, req, plan| {
            assert_eq!(plan.status, Status::Optimal, "step {step} cycle {cycle}: {}", problem_json(&mpc, req));
            let planned = plan.states[1..].iter().map(lon).fold(f64::NEG_INFINITY, f64::max);
            fastest[i] = fastest[i].max(planned);
            let ev = evaluate(&robot, &tight, &req.state, req.stance, req.goal, &req.obstacles, &plan.controls);
            if i == 1 {
                assert!(planned <= limit + 1e-6, "step {step} cycle {cycle}: {planned} > {limit}");
                assert!(ev.max_violation <= FEASIBILITY_TOL, "step {step} cycle {cycle}: {}", ev.max_violation);
            } else if planned > limit + 1e-3 {
                // judged by the tight rows, the plain plan breaks exactly the lowered speed limit
                assert!(ev.max_violation >= planned - limit - 1e-9, "{} < {}", ev.max_violation, planned - limit);
            }
        });
    }
    assert!(fastest[0] > limit + 0.01 && fastest[1] <= limit + 1e-6, "{fastest:?}");

    // x_0 faster than the planned limit but within vx_max: no row is broken by x_0
    let (th, speed) = (0.6_f64, 0.78);
    let x0 = [scen.start.position[0], speed * th.cos(), scen.start.position[1], speed * th.sin(), th];
    let req = PlanRequest { state: x0, stance: Stance::Left, goal: scen.goal, obstacles: scen.obstacles.clone() };
    let mut problem = MpcProblem::new(&robot, &tight).unwrap();
    problem.set(&req.state, req.stance, req.goal, &req.obstacles);
    assert_eq!(problem.x0_violation(), 0.0);
    assert!(problem.omega_bound(0) > 0.0);
    let plan = Planner::new(robot, tight).unwrap().plan(&req).unwrap();
    assert_eq!(plan.status, Status::Optimal, "{}", problem_json(&tight, &req));
    assert!(plan.states[1..].iter().all(|x| lon(x) <= limit + 1e-6));
    // and one beyond vx_max is x_0's own violation, with the margin or without
    let x0 = [x0[0], 0.85 * th.cos(), x0[2], 0.85 * th.sin(), th];
    problem.set(&x0, req.stance, req.goal, &req.obstacles);
    assert!((problem.x0_violation() - 0.05).abs() < 1e-12, "{}", problem.x0_violation());
}

#[test]
fn obstacle_count_may_change_between_cycles() {
    let mut planner = Planner::new(RobotParams::default(), MpcParams::default()).unwrap();
    let mut req = PlanRequest {
        state: [0.0, 0.5, 0.0, 0.3, 0.6],
        stance: Stance::Left,
        goal: [10.0, 10.0],
        obstacles: vec![Obstacle::Circle { center: [3.0, 2.5], radius: 0.5 }],
    };
    let a = planner.plan(&req).unwrap();
    req.obstacles.push(Obstacle::Ellipse { center: [1.0, 0.9], semi_axes: [0.3, 0.2], angle: 0.3 });
    let b = planner.plan(&req).unwrap();
    req.obstacles.clear();
    let c = planner.plan(&req).unwrap();
    for p in [&a, &b, &c] {
        assert_eq!(p.status, Status::Optimal);
    }
    // The nearby ellipse costs something; removing every obstacle cannot cost more.
    assert!(b.objective >= a.objective - 1e-9);
    assert!(c.objective <= a.objective + 1e-6 * a.objective);
}

#[test]
fn bad_requests_and_parameters_are_refused() {
    let mut planner = Planner::new(RobotParams::default(), MpcParams::default()).unwrap();
    let req = PlanRequest { state: [0.0, f64::NAN, 0.0, 0.0, 0.0], stance: Stance::Left, goal: [1.0, 1.0], obstacles: vec![] };
    assert_eq!(planner.plan(&req).unwrap_err().field, "state[1]");
    let req = PlanRequest {
        state: [0.0; 5],
        stance: Stance::Left,
        goal: [1.0, 1.0],
        obstacles: vec![Obstacle::Circle { center: [1.0, 0.0], radius: 0.0 }],
    };
    assert_eq!(planner.plan(&req).unwrap_err().field, "obstacles[0].circle.radius");
    let bad = MpcParams { vx: [0.9, 0.8], ..MpcParams::default() };
    let err = Planner::new(RobotParams::default(), bad).err().unwrap();
    assert_eq!(err.to_string(), "mpc.vx: lower bound 0.9 exceeds upper bound 0.8");
    let bad = RobotParams { gravity: -9.81, ..RobotParams::default() };
    assert_eq!(Planner::new(bad, MpcParams::default()).err().unwrap().field, "robot.gravity");
}

/// Near the goal the heading term's bearing is ill-conditioned; the planner must still return
/// an answer (never `numerical_error`) whenever the CoM is at least 0.05 m from the goal.
#[test]
fn no_numerical_error_near_the_goal() {
    let robot = RobotParams::default();
    let mut rng = Lcg(7);
    let goal = [10.0, 10.0];
    let mut counts = std::collections::BTreeMap::new();
    for i in 0..240 {
        let mpc = if i % 3 == 2 { MpcParams::original() } else { MpcParams::default() };
        let dist = rng.range(0.05, 1.0);
        let ang = rng.range(-3.2, 3.2);
        let heading = rng.range(-3.2, 3.2);
        let speed = rng.range(0.0, 0.8);
        let vdir = heading + rng.range(-0.6, 0.6);
        let state = [goal[0] + dist * ang.cos(), speed * vdir.cos(), goal[1] + dist * ang.sin(), speed * vdir.sin(), heading];
        let stance = if i % 2 == 0 { Stance::Left } else { Stance::Right };
        let mut planner = Planner::new(robot, mpc).unwrap();
        let plan = planner.plan(&PlanRequest { state, stance, goal, obstacles: vec![] }).unwrap();
        assert_ne!(plan.status, Status::NumericalError, "state {state:?} stance {stance:?} {mpc:?}");
        assert!(plan.objective.is_finite() && plan.max_violation.is_finite());
        *counts.entry(plan.status_str()).or_insert(0) += 1;
    }
    eprintln!("near-goal statuses: {counts:?}");
}

/// The benchmark's start: paper20/env-01's start walked 4 steps by the planner (as
/// `benches/solve.rs` and `examples/solve_profile.rs` do), as session 17's planner walked it.
/// Literal, because the tests on it pin the solver's behaviour at these bits, and the walk
/// moves in its last bits whenever the planner's warm starts change (session 18's by up to 4e-16:
/// then one start of `a_long_straight_walk_converges`, warm at N = 20, ends at the acceptable
/// level on its round-off floor, a scaled dual residual of 2e-9-8e-9 against `tol` 1e-9).
/// `the_walk_to_the_bench_start_stays_within_round_off` checks the walk against it.
fn bench_start() -> (Scenario, [f64; 5], Stance) {
    (map("env-01.json"), BENCH_START, Stance::Right)
}

/// [`bench_start`]'s state.
const BENCH_START: [f64; 5] = [0.6072589205369712, 0.6850353085844945, 0.8039725189259287, 0.43957550664385714, 0.7558541794202952];

/// The planner's walk still ends at [`bench_start`]'s state up to round-off (a change of the
/// planner that moves it further deserves a look at the tests on that state).
#[test]
fn the_walk_to_the_bench_start_stays_within_round_off() {
    let (_, x, stance) = walked("env-01.json", 4);
    assert_eq!(stance, Stance::Right);
    for (a, b) in x.iter().zip(BENCH_START) {
        assert!((a - b).abs() <= 1e-12 * b.abs().max(1.0), "{x:?} against {BENCH_START:?}");
    }
}

/// The state and stance after `steps` closed-loop steps of the default planner on the exact LIP
/// from the start of paper20's map `name`.
fn walked(name: &str, steps: usize) -> (Scenario, [f64; 5], Stance) {
    let robot = RobotParams::default();
    let lip = Lip::new(&robot);
    let m = map(name);
    let mut planner = Planner::new(robot, MpcParams::default()).unwrap();
    let mut x = [m.start.position[0], 0.0, m.start.position[1], 0.0, m.start.heading];
    let mut stance = Stance::Right;
    for _ in 0..steps {
        let plan = planner.plan(&PlanRequest { state: x, stance, goal: m.goal, obstacles: m.obstacles.clone() }).unwrap();
        x = lip.step(&x, &plan.controls[0]);
        stance = stance.other();
    }
    (m, x, stance)
}

/// The LIP-MPC of horizon `n` at the state [`walked`] reaches on map `name` after `steps`.
fn walked_problem(name: &str, steps: usize, n: usize) -> (MpcProblem, MpcParams, Scenario, [f64; 5], Stance) {
    let (m, x, stance) = walked(name, steps);
    let mpc = MpcParams { horizon: n, ..MpcParams::default() };
    let mut p = MpcProblem::new(&RobotParams::default(), &mpc).unwrap();
    p.set(&x, stance, m.goal, &m.obstacles);
    (p, mpc, m, x, stance)
}

/// The LIP-MPC of horizon `n` at [`bench_start`] (with the map's obstacles or none) and a solver
/// with the planner's settings, loaded with the velocity-kept guess ([`velocity_guess`], the
/// planner's first cold guess and the bench's cold start until session 23): the tests on it pin
/// the solver's behaviour from that start, which breaks the speed rows (the harder start).
fn bench_cold(n: usize, obstacles: bool) -> (MpcProblem, Solver, Scenario, [f64; 5], Stance) {
    let robot = RobotParams::default();
    let (m, x, stance) = bench_start();
    let mpc = MpcParams { horizon: n, ..MpcParams::default() };
    let mut p = MpcProblem::new(&robot, &mpc).unwrap();
    p.set(&x, stance, m.goal, if obstacles { &m.obstacles } else { &[] });
    let mut s = Solver::new(&p, Planner::default_settings()).unwrap();
    let mut guess = Vec::new();
    velocity_guess(&Lip::new(&robot), &x, m.goal, &mpc, &mut guess);
    for (k, u) in guess.iter().enumerate() {
        s.set_u(k, u);
    }
    (p, s, m, x, stance)
}

/// The planner's first cold guess up to N = 5 ([`walking_guess`], session 23) is a walk that
/// meets the speed rows: along closed-loop states of five paper20 maps, every planned state's forward speed lies
/// in `[vx_min, vx_max]` and its lateral speed in the band the stance foot asks for, at N = 3 and
/// 10 (the velocity-kept guess breaks them); also from rest with either foot landing first, and
/// when the state sways the wrong way for the landing foot (until session 24 the guess mirrored
/// the sway instead of reading the stance, and broke every lateral row there). From it the bench's N = 3 cold solve reaches the
/// same optimum as from the velocity-kept guess in fewer iterations (5 against 8).
#[test]
fn the_walking_guess_meets_the_speed_rows_and_shortens_the_cold_solve() {
    let robot = RobotParams::default();
    let lip = Lip::new(&robot);
    let mpc0 = MpcParams::default();
    let speed_rows_hold = |x0: &[f64; 5], stance: Stance, guess: &[[f64; 3]]| {
        let mut x = *x0;
        guess.iter().enumerate().all(|(k, u)| {
            x = lip.step(&x, u);
            let (sn, cs) = x[4].sin_cos();
            let (lon, lat) = (cs * x[1] + sn * x[3], -sn * x[1] + cs * x[3]);
            let side = stance.at_step(k).lateral_side();
            let tol = 1e-12;
            lon >= mpc0.vx[0] - tol && lon <= mpc0.vx[1] + tol && side * lat >= mpc0.vy[0] - tol && side * lat <= mpc0.vy[1] + tol
        })
    };
    let (mut walking, mut kept) = (0, 0);
    let mut states = 0;
    for name in ["env-01.json", "env-02.json", "env-03.json", "env-04.json", "env-05.json"] {
        for steps in [3, 6, 9] {
            let (m, x, stance) = walked(name, steps);
            // besides the walked state: the same place at rest (every run's first cycle), and the
            // other foot landing next (a sway the wrong way, as after a disturbance)
            let rest = [x[0], 0.0, x[2], 0.0, x[4]];
            for (x, stance) in [(x, stance), (rest, stance), (rest, stance.other()), (x, stance.other())] {
                for n in [3, 10] {
                    let mpc = MpcParams { horizon: n, ..MpcParams::default() };
                    let mut g = Vec::new();
                    walking_guess(&lip, &x, stance, m.goal, &mpc, &mut g);
                    assert_eq!(g.len(), n);
                    walking += speed_rows_hold(&x, stance, &g) as usize;
                    velocity_guess(&lip, &x, m.goal, &mpc, &mut g);
                    kept += speed_rows_hold(&x, stance, &g) as usize;
                    states += 1;
                }
            }
        }
    }
    assert_eq!(walking, states, "the walking guess broke a speed row on {} of {states} starts", states - walking);
    assert!(kept < states / 2, "the velocity-kept guess met the speed rows on {kept} of {states} starts");

    let (mut p, mut s, m, x, stance) = bench_cold(3, true);
    let from_kept = s.solve(&p);
    let mut g = Vec::new();
    cold_guess(p.lip(), &x, stance, m.goal, p.params(), &mut g);
    for (k, u) in g.iter().enumerate() {
        s.set_u(k, u);
    }
    p.set(&x, stance, m.goal, &m.obstacles);
    let from_walking = s.solve(&p);
    assert_eq!((from_kept.status, from_walking.status), (Status::Optimal, Status::Optimal));
    assert!((from_kept.objective - from_walking.objective).abs() <= 1e-9 * from_kept.objective, "{from_kept:?} {from_walking:?}");
    assert_eq!((from_kept.iterations, from_walking.iterations), (8, 5));
}

/// At long horizons the pendulum amplifies an open-loop rollout's round-off by about 3.5 per
/// step (`e^(beta T)`): the converged solver's controls, rolled out alone, miss a row by 1e-5 at
/// N = 20 (paper20/env-04 after 16 closed-loop steps). Before session 22 the plan was those
/// controls, reported `numerical_error` (and before session 16 ranked below attempts that had
/// not converged: `max_iterations`, objective 2.1e7, a violation of 6.5e3, where the optimum is
/// 1523). The planner now reads the plan by tracking the solver's states ([`Lip::track`]): it is
/// optimal, meets every row, and its rollout stays on the solver's trajectory.
#[test]
fn a_converged_long_plan_survives_its_rollout() {
    let (p, mpc, m, x, stance) = walked_problem("env-04.json", 16, 20);
    let robot = RobotParams::default();
    // the solver alone from the velocity-kept guess: the optimum
    let mut s = Solver::new(&p, Planner::default_settings()).unwrap();
    let mut guess = Vec::new();
    velocity_guess(p.lip(), &x, m.goal, &mpc, &mut guess);
    for (k, u) in guess.iter().enumerate() {
        s.set_u(k, u);
    }
    let info = s.solve(&p);
    assert_eq!(info.status, Status::Optimal, "{info:?}");
    // the premise: the solver's own controls, rolled out, miss a row
    let raw: Vec<[f64; 3]> = (0..20).map(|k| s.u(k).try_into().unwrap()).collect();
    let open = evaluate(&robot, &mpc, &x, stance, m.goal, &m.obstacles, &raw);
    assert!(open.max_violation > FEASIBILITY_TOL, "the open-loop rollout meets every row now ({:.3e}): pick another case", open.max_violation);
    let req = PlanRequest { state: x, stance, goal: m.goal, obstacles: m.obstacles.clone() };
    let plan = Planner::new(robot, mpc).unwrap().plan(&req).unwrap();
    assert_eq!(plan.status, Status::Optimal, "violation {:.3e}, objective {}", plan.max_violation, plan.objective);
    assert!(plan.max_violation <= FEASIBILITY_TOL, "violation {:.3e}", plan.max_violation);
    assert!(plan.objective <= info.objective * (1.0 + 1e-9), "{} against the optimum {}", plan.objective, info.objective);
    // the plan's rollout is the solver's trajectory (when the plan is this solve's optimum)
    if (plan.objective - info.objective).abs() <= 1e-9 * info.objective {
        for (k, xs) in plan.states.iter().enumerate() {
            for (a, b) in xs.iter().zip(s.x(k)) {
                assert!((a - b).abs() < 1e-8, "stage {k}: {xs:?} against {:?}", s.x(k));
            }
        }
    }
}

/// The bench's long-horizon cases without obstacles (paper20/env-01's start walked 4 steps, the
/// goal 7.5 m beyond the horizon's reach): a straight walk with the speed rows active on every
/// step. At N = 20: without the slack floor of the row weights (`Settings::slack_floor`) the
/// recursion's control Hessians lost their positive definiteness to rounding and the solve ended
/// in a numerical error after 82 iterations, and without the merit penalty's relaxation after
/// short steps it stalled at `|c|_1 ~ 1e-7` (IPOPT: 25 iterations to the optimum). Without the
/// barrier's floor at a tenth of the infeasibility (`Settings::mu_primal_floor`) half of the
/// starts moved by 1e-12 jammed at `mu ~ 1e-9` with `|c|_1 ~ 1e-5`, were taken for locally
/// infeasible and needed the elastic problem (61-68 iterations). At N = 10 the full steps near
/// the end lower the infeasibility but the merit refuses them for the rows' curvature; with the
/// second-order correction tried then too (not only when the infeasibility did not fall) the
/// solve takes 15 iterations instead of 29 (IPOPT: 21). When the round-off stop
/// (`Settings::acceptable_stall_iter`) also counted the step right after the barrier fell, the
/// start moved by 1e-12 in the heading at N = 20 was stopped at the acceptable level one
/// iteration before its optimum (with the Cholesky diagonal stored inverted). Every start must
/// reach the optimum directly, in no more iterations than the bounds below.
#[test]
fn a_long_straight_walk_converges() {
    for (n, cold_max, warm_max) in [(10, 21, 15), (20, 50, 40)] {
        let (_, _, m, x, stance) = bench_cold(n, false);
        for case in 0..11 {
            let mut xc = x;
            if case > 0 {
                xc[(case - 1) % 5] += if case > 5 { -1e-12 } else { 1e-12 };
            }
            let (mut p, mut s, ..) = bench_cold(n, false);
            p.set(&xc, stance, m.goal, &[]);
            let mut guess = Vec::new();
            velocity_guess(p.lip(), &xc, m.goal, p.params(), &mut guess);
            for (k, u) in guess.iter().enumerate() {
                s.set_u(k, u);
            }
            let cold = s.solve(&p);
            assert_eq!(cold.status, Status::Optimal, "N = {n}, start {case}, cold: {} iterations", cold.iterations);
            assert!(cold.iterations <= cold_max && !cold.elastic, "N = {n}, start {case}, cold: {cold:?}");
            // warm, from the solution, at a start moved by a centimetre
            p.set(&moved_by_a_centimetre(xc), stance, m.goal, &[]);
            let warm = s.solve_warm(&p);
            assert_eq!(warm.status, Status::Optimal, "N = {n}, start {case}, warm: {} iterations", warm.iterations);
            assert!(warm.iterations <= warm_max && !warm.elastic, "N = {n}, start {case}, warm: {warm:?}");
        }
    }
}

/// paper20/env-03, 0.63 m from the goal at full speed: the heading term's infimum lies at the
/// goal itself, where `atan2` is not differentiable, so there is no regular optimum and the
/// multipliers grow without bound (every start and barrier rule ran to its limit).
fn near_goal_degenerate() -> (MpcProblem, [f64; 5], Stance, [f64; 2]) {
    let m = Scenario::load(Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/scenarios/paper20/env-03.json"))).unwrap();
    let state = [9.543511847398486, 0.43380379466012287, 9.568869653418373, 0.7057991063001935, 0.7568375702850125];
    let mut p = MpcProblem::new(&RobotParams::default(), &MpcParams::default()).unwrap();
    p.set(&state, Stance::Left, m.goal, &m.obstacles);
    (p, state, Stance::Left, m.goal)
}

#[test]
fn a_solve_without_progress_stops_as_stalled_at_a_feasible_point() {
    let (p, state, _, goal) = near_goal_degenerate();
    let mut guess = Vec::new();
    velocity_guess(p.lip(), &state, goal, &MpcParams::default(), &mut guess);
    let run = |stall_iter: usize| {
        let settings = Settings { stall_iter, max_iter: 200, ..Planner::default_settings() };
        let mut s = Solver::new(&p, settings).unwrap();
        for (k, u) in guess.iter().enumerate() {
            s.set_u(k, u);
        }
        s.solve(&p)
    };
    let stalled = run(30);
    assert_eq!(stalled.status, Status::Stalled, "{stalled:?}");
    assert!(stalled.iterations < 200, "{stalled:?}");
    assert!(stalled.primal_infeasibility <= 1e-8, "{stalled:?}");
    let unlimited = run(0);
    assert_eq!(unlimited.status, Status::MaxIterations, "{unlimited:?}");
    assert_eq!(unlimited.iterations, 200);
}

#[test]
fn a_realtime_cycle_without_an_optimum_settles_on_a_plan_meeting_every_row() {
    let (_, state, stance, goal) = near_goal_degenerate();
    let m = map("env-03.json");
    let req = PlanRequest { state, stance, goal, obstacles: m.obstacles.clone() };
    let second_cycle = |options: PlannerOptions| {
        let mut planner = Planner::new(RobotParams::default(), MpcParams::default()).unwrap();
        planner.set_options(options);
        planner.plan(&req).unwrap();
        planner.plan(&req).unwrap()
    };
    let realtime = second_cycle(PlannerOptions::realtime());
    assert_eq!(realtime.status_str(), "max_iterations");
    assert!(realtime.max_violation <= 1e-6, "{realtime:?}");
    let retried = second_cycle(PlannerOptions { cold_retry: true, ..PlannerOptions::realtime() });
    // the warm start alone, with the short iteration limit since the first cycle stopped early
    // too, against the warm start and every cold start up to the budget
    assert!(realtime.iterations <= ITER_AFTER_STOP, "{} iterations", realtime.iterations);
    assert!(retried.iterations > 2 * realtime.iterations, "{} vs {}", retried.iterations, realtime.iterations);
}

/// Walking at 0.6 m/s straight at a circle 0.9 m ahead, which the turning rate and `vx_min`
/// cannot avoid in time: the DCBF rows admit no plan.
fn blocked() -> (MpcProblem, PlanRequest) {
    let state = [0.0, 0.6, 0.0, 0.2, 0.0];
    let req = PlanRequest { state, stance: Stance::Left, goal: [10.0, 0.0], obstacles: vec![Obstacle::Circle { center: [1.2, 0.0], radius: 0.3 }] };
    let mut p = MpcProblem::new(&RobotParams::default(), &MpcParams::default()).unwrap();
    p.set(&req.state, req.stance, req.goal, &req.obstacles);
    (p, req)
}

#[test]
fn an_elastic_start_reaches_the_least_violation_point_of_the_fallback() {
    let (p, req) = blocked();
    let mut guess = Vec::new();
    velocity_guess(p.lip(), &req.state, req.goal, &MpcParams::default(), &mut guess);
    let mut s = Solver::new(&p, Planner::default_settings()).unwrap();
    for (k, u) in guess.iter().enumerate() {
        s.set_u(k, u);
    }
    let fallback = s.solve(&p);
    assert_eq!(fallback.status, Status::Infeasible, "{fallback:?}");
    assert!(fallback.elastic && fallback.primal_infeasibility > 1e-3, "{fallback:?}");
    let point: Vec<f64> = (0..p.horizon()).flat_map(|k| s.u(k).to_vec()).collect();
    // the same problem again, warm and straight to the elastic problem
    s.settings_mut().elastic_start = true;
    let again = s.solve_warm(&p);
    assert_eq!(again.status, Status::Infeasible, "{again:?}");
    assert!(again.elastic);
    assert!(again.iterations < fallback.iterations, "{} vs {}", again.iterations, fallback.iterations);
    assert!((again.primal_infeasibility - fallback.primal_infeasibility).abs() <= 1e-6, "{again:?} vs {fallback:?}");
    let point2: Vec<f64> = (0..p.horizon()).flat_map(|k| s.u(k).to_vec()).collect();
    for (a, b) in point.iter().zip(&point2) {
        assert!((a - b).abs() <= 1e-4, "{point:?} vs {point2:?}");
    }
    // cold, straight to the elastic problem: the same verdict
    for (k, u) in guess.iter().enumerate() {
        s.set_u(k, u);
    }
    let cold = s.solve(&p);
    assert_eq!(cold.status, Status::Infeasible, "{cold:?}");
    assert!((cold.primal_infeasibility - fallback.primal_infeasibility).abs() <= 1e-6, "{cold:?} vs {fallback:?}");
}

#[test]
fn a_second_infeasible_cycle_in_a_row_starts_elastic_and_settles() {
    let (_, req) = blocked();
    let mut planner = Planner::new(RobotParams::default(), MpcParams::default()).unwrap();
    planner.set_options(PlannerOptions::realtime());
    let first = planner.plan(&req).unwrap();
    assert_eq!(first.status, Status::Infeasible, "{first:?}");
    let second = planner.plan(&req).unwrap();
    assert_eq!(second.status, Status::Infeasible, "{second:?}");
    assert!((second.max_violation - first.max_violation).abs() <= 1e-6, "{second:?} vs {first:?}");
    assert!(second.iterations * 4 < first.iterations, "{} vs {}", second.iterations, first.iterations);
}

/// A realtime cycle whose warm start turns infeasible (here: an obstacle appears ahead) tries
/// the cold starts once, hard rows only, [`RESCUE_ITER`] iterations each and [`RESCUE_BUDGET`]
/// in all, and returns the least-violating plan it has; with cold retries the same cycle runs
/// every start with both phases and three barrier rules.
#[test]
fn a_realtime_rescue_tries_each_cold_start_once_briefly() {
    let (_, blocked) = blocked();
    // the same obstacle, out of the way (the same count: the warm start is kept)
    let clear = PlanRequest { obstacles: vec![Obstacle::Circle { center: [1.2, -6.0], radius: 0.3 }], ..blocked.clone() };
    let robot = RobotParams::default();
    let second_cycle = |options: PlannerOptions| {
        let mut planner = Planner::new(robot, MpcParams::default()).unwrap();
        planner.set_options(options);
        let first = planner.plan(&clear).unwrap();
        assert_eq!(first.status, Status::Optimal, "{first:?}");
        planner.plan(&blocked).unwrap()
    };
    let rescue = second_cycle(PlannerOptions::realtime());
    assert_eq!(rescue.status, Status::Infeasible, "{rescue:?}");
    let retried = second_cycle(PlannerOptions { cold_retry: true, ..PlannerOptions::realtime() });
    assert_eq!(retried.status, Status::Infeasible, "{retried:?}");
    // (measured: 120 against 600, the whole budget; the warm start's two phases take about 30)
    assert!(rescue.iterations <= RESCUE_BUDGET, "{} iterations", rescue.iterations);
    assert!(rescue.iterations > RESCUE_BUDGET - RESCUE_ITER, "{} iterations: every cold start tried?", rescue.iterations);
    assert!(retried.iterations > 2 * rescue.iterations, "{} vs {}", retried.iterations, rescue.iterations);
    // the same least violation: the rescue keeps the warm start's elastic point unless it beats it
    assert!(rescue.max_violation <= retried.max_violation + 1e-6, "{} vs {}", rescue.max_violation, retried.max_violation);
}


/// After a rescue that finds nothing, the next cycle's warm start begins at the point of the
/// plan the cycle returned (the warm start's least violation), not at the last rescue start's:
/// the same blocked request again is then a warm start at its own answer. Measured: 2
/// iterations, against 20 from the last cold start's multipliers (a `dual` of 1e9 and more).
#[test]
fn after_a_failed_rescue_the_next_warm_start_begins_at_the_returned_plan() {
    let (_, blocked) = blocked();
    let clear = PlanRequest { obstacles: vec![Obstacle::Circle { center: [1.2, -6.0], radius: 0.3 }], ..blocked.clone() };
    let mut planner = Planner::new(RobotParams::default(), MpcParams::default()).unwrap();
    planner.set_options(PlannerOptions::realtime());
    assert_eq!(planner.plan(&clear).unwrap().status, Status::Optimal);
    let rescue = planner.plan(&blocked).unwrap();
    assert_eq!(rescue.status, Status::Infeasible, "{rescue:?}");
    assert!(rescue.iterations > RESCUE_BUDGET - RESCUE_ITER, "{} iterations: no rescue ran", rescue.iterations);
    let again = planner.plan(&blocked).unwrap();
    assert_eq!(again.status, Status::Infeasible, "{again:?}");
    assert!((again.max_violation - rescue.max_violation).abs() <= 1e-6, "{again:?} vs {rescue:?}");
    eprintln!("again: {} iterations", again.iterations);
    assert!(again.iterations <= 5, "{} iterations from the returned plan's own point", again.iterations);
}

/// Without cold retries the first cold start that stops early at a plan meeting every row
/// settles the cycle: near the goal every start stalls, so trying the next ones only spends the
/// budget. Here the first cycle (no warm start) and a later one whose state strayed from the plan
/// while its warm start is rolled out unchanged (`retrack: false`: the capped warm start ends at a
/// violating point, no fallback holds; re-tracked, the warm start itself meets every row).
#[test]
fn a_realtime_cold_start_stopping_at_a_feasible_plan_settles_the_cycle() {
    let (_, state, stance, goal) = near_goal_degenerate();
    let m = map("env-03.json");
    let req = PlanRequest { state, stance, goal, obstacles: m.obstacles.clone() };
    let mut planner = Planner::new(RobotParams::default(), MpcParams::default()).unwrap();
    planner.set_options(PlannerOptions::realtime());
    let max_iter = Planner::default_settings().max_iter;
    let first = planner.plan(&req).unwrap();
    assert_eq!(first.status_str(), "max_iterations");
    assert!(first.max_violation <= 1e-6 && first.iterations <= max_iter, "{first:?}");
    let second = planner.plan(&req).unwrap();
    assert!(second.max_violation <= 1e-6 && second.iterations <= ITER_AFTER_STOP, "{second:?}");
    // the lateral speed 10 cm/s lower than planned (5 cm/s: the warm start now settles it), the
    // warm start rolled out unchanged (re-tracked, it stops at a plan meeting every row itself)
    planner.set_options(PlannerOptions { retrack: false, ..PlannerOptions::realtime() });
    let strayed = PlanRequest { state: [state[0], state[1], state[2], state[3] - 0.10, state[4]], ..req.clone() };
    let third = planner.plan(&strayed).unwrap();
    assert_eq!(third.status_str(), "max_iterations");
    assert!(third.max_violation <= 1e-6, "{third:?}");
    assert!(third.iterations > ITER_AFTER_STOP && third.iterations <= ITER_AFTER_STOP + max_iter, "{third:?}");
    // re-tracked, the same cycle ends at its warm start
    let mut retracked = Planner::new(RobotParams::default(), MpcParams::default()).unwrap();
    retracked.set_options(PlannerOptions::realtime());
    retracked.plan(&req).unwrap();
    retracked.plan(&req).unwrap();
    let third = retracked.plan(&strayed).unwrap();
    assert!(third.max_violation <= 1e-6 && third.iterations <= ITER_AFTER_STOP, "{third:?}");
    // (measured: 50 and 52 iterations in session 17, 62 and 59 earlier, 119 and 108 before the
    // slack floor; trying every cold start, 600 and 600: the budget)
}

/// The benchmark's shifted start at N = 10 (env-01 walked 4 steps): with the new last step a
/// walking-on step (`pace_shifted`) the next step's problem takes fewer iterations than with the
/// last control repeated (measured 11 against 25), and both reach an optimum.
#[test]
fn a_paced_shifted_start_needs_fewer_iterations() {
    let lip = Lip::new(&RobotParams::default());
    let (p, mut s, m, x, stance) = bench_cold(10, true);
    assert_eq!(s.solve(&p).status, Status::Optimal);
    let u0: [f64; 3] = s.u(0).try_into().unwrap();
    let mut next = p.clone();
    next.set(&lip.step(&x, &u0), stance.other(), m.goal, &m.obstacles);
    s.shift();
    let repeated = s.clone().solve_warm(&next);
    lipmpc::mpc::planner::pace_shifted(&mut s, &lip);
    let paced = s.solve_warm(&next);
    assert_eq!((repeated.status, paced.status), (Status::Optimal, Status::Optimal));
    assert!(paced.iterations < repeated.iterations, "paced {paced:?}, repeated {repeated:?}");
}

/// [`bench_cold`] with two solvers at the same guess: one with `settings`, one with the
/// planner's.
fn bench_cold_with(n: usize, obstacles: bool, settings: Settings) -> (MpcProblem, Solver, Solver, Scenario, [f64; 5], Stance) {
    let (p, planners, m, x, stance) = bench_cold(n, obstacles);
    let mut s = Solver::new(&p, settings).unwrap();
    for k in 0..n {
        s.set_u(k, planners.u(k));
    }
    (p, s, planners, m, x, stance)
}

/// `x` moved by about a centimetre (the bench's warm-start partner of a start).
fn moved_by_a_centimetre(x: [f64; 5]) -> [f64; 5] {
    let mut xq = x;
    for (v, d) in xq.iter_mut().zip([0.01, 0.005, -0.01, 0.005, 0.01]) {
        *v += d;
    }
    xq
}

/// The bench's cold solve at horizon `n` with the map's obstacles, then the warm one at the start
/// [`moved_by_a_centimetre`], each with `settings` and with the planner's: `[cold, warm]`, each
/// `(with settings, with the planner's)`.
fn bench_cold_then_warm(n: usize, settings: Settings) -> [(stageipm::Info, stageipm::Info); 2] {
    bench_cold_then_warm_pair(n, settings, Planner::default_settings())
}

/// [`bench_cold_then_warm`] with `first` and `second` in place of `settings` and the planner's.
fn bench_cold_then_warm_pair(n: usize, first: Settings, second: Settings) -> [(stageipm::Info, stageipm::Info); 2] {
    let (mut p, mut a, planners, m, x, stance) = bench_cold_with(n, true, first);
    let mut b = Solver::new(&p, second).unwrap();
    for k in 0..n {
        b.set_u(k, planners.u(k));
    }
    let cold = (a.solve(&p), b.solve(&p));
    p.set(&moved_by_a_centimetre(x), stance, m.goal, &m.obstacles);
    [cold, (a.solve_warm(&p), b.solve_warm(&p))]
}

/// Mehrotra's second-order correction can cut a long affine step short far from the central
/// path (the bench's straight walk at N = 5, third iteration: affine step 0.84, corrected 0.04).
/// The safeguard (`Settings::corrector_safeguard`) then takes the centred step without the
/// correction. Measured cold without obstacles: N = 5 13 -> 7 iterations, N = 20 36 -> 17; the
/// same optimum either way.
#[test]
fn the_corrector_safeguard_keeps_cold_steps_long() {
    for n in [5, 20] {
        let off = Settings { corrector_safeguard: 0.0, ..Planner::default_settings() };
        let (p, mut without, mut with, ..) = bench_cold_with(n, false, off);
        let (a, b) = (without.solve(&p), with.solve(&p));
        // (without the safeguard the N = 20 solve ends at the acceptable level)
        assert!(matches!(a.status, Status::Optimal | Status::Acceptable) && b.status == Status::Optimal, "N = {n}: {a:?} {b:?}");
        assert!((a.objective - b.objective).abs() <= 1e-9 * a.objective.abs(), "N = {n}: {a:?} {b:?}");
        eprintln!("N = {n}: {} -> {} iterations", a.iterations, b.iterations);
        assert!(b.iterations < a.iterations, "N = {n}: without {a:?}, with {b:?}");
    }
}

/// At N = 50 with the map's obstacles the dual residual of the last stage stops at about 1e-8,
/// above the planner's `tol` (1e-9): the iterations after that repeat it until
/// `acceptable_iter` (10) runs out. With `acceptable_stall_iter` (the planner's 2) the solve
/// stops after two full steps at an unchanged barrier parameter that did not halve the error, at
/// the same point as far as the acceptable level tells; a solve that converges (N = 3) is not cut.
/// (The precision-floor stop, which ends these solves sooner, is off in both: the stall rule
/// is what remains for a floor that test does not see.)
#[test]
fn a_round_off_floor_ends_the_solve_at_the_acceptable_level() {
    let stalling = Settings { dual_floor_factor: 0.0, ..Planner::default_settings() };
    let patient = Settings { acceptable_stall_iter: 0, ..stalling.clone() };
    for (n, cut) in [(3, false), (50, true)] {
        let runs = bench_cold_then_warm_pair(n, patient.clone(), stalling.clone());
        for (&(a, b), warm) in runs.iter().zip([false, true]) {
            eprintln!("N = {n}, warm {warm}: {} ({:?}) -> {} ({:?}) iterations", a.iterations, a.status, b.iterations, b.status);
            assert!(matches!(b.status, Status::Optimal | Status::Acceptable), "N = {n}, warm {warm}: {b:?}");
            assert!(b.dual_infeasibility <= 1e-6 && b.complementarity <= 1e-6 && b.primal_infeasibility <= 1e-8, "{b:?}");
            assert!((a.objective - b.objective).abs() <= 1e-8 * a.objective.abs(), "N = {n}, warm {warm}: {a:?} {b:?}");
        }
        for (a, b) in &runs {
            if cut {
                assert_eq!(b.status, Status::Acceptable);
                assert!(b.iterations < a.iterations, "N = {n}: {a:?} {b:?}");
            } else {
                assert_eq!((a.status, b.status, a.iterations), (Status::Optimal, Status::Optimal, b.iterations), "N = {n}");
            }
        }
    }
}

/// The round-off stop also ends a barrier problem whose parameter never reaches the floor: at
/// N = 50 with every obstacle's rows on every stage the monotone rule holds `mu` at 7.4e-10,
/// which the dual residual's round-off floor (1e-8) keeps from being solved. A stop that counted
/// only steps at the barrier's floor waited there for `acceptable_iter` (88 iterations, as
/// without the stop); counting full steps at an unchanged `mu` it ends after 81. The case needs
/// the bench's start to the bit as session 16's planner walked it: session 17's walk (its warm
/// starts set stale slacks from their rows) ends 1e-15 away, where `mu` reaches the floor.
/// (The precision-floor stop is off in both, as in the test above: with it, both end after 79.)
#[test]
fn the_round_off_stop_ends_a_barrier_problem_above_the_floor() {
    let robot = RobotParams::default();
    let (m, stance) = (map("env-01.json"), Stance::Right);
    let x = [0.6072589205369712, 0.685035308584494, 0.8039725189259288, 0.43957550664385714, 0.7558541794202952];
    let mpc = MpcParams { horizon: 50, prune_far_obstacles: false, ..MpcParams::default() };
    let mut p = MpcProblem::new(&robot, &mpc).unwrap();
    p.set(&x, stance, m.goal, &m.obstacles);
    let mut guess = Vec::new();
    velocity_guess(p.lip(), &x, m.goal, &mpc, &mut guess);
    let stalling = Settings { dual_floor_factor: 0.0, ..Planner::default_settings() };
    let patient = Settings { acceptable_stall_iter: 0, ..stalling.clone() };
    let [a, b] = [patient, stalling].map(|settings| {
        let mut s = Solver::new(&p, settings).unwrap();
        for (k, u) in guess.iter().enumerate() {
            s.set_u(k, u);
        }
        s.solve(&p)
    });
    assert_eq!((a.status, b.status), (Status::Acceptable, Status::Acceptable), "{a:?} {b:?}");
    assert!(b.iterations < a.iterations, "without the stop {a:?}, with it {b:?}");
    assert!(b.mu > 1e-10 && b.primal_infeasibility <= 1e-8, "{b:?}");
    assert!((a.objective - b.objective).abs() <= 1e-9 * a.objective.abs(), "{a:?} {b:?}");
}

/// The bench's solves with the planner's precision-floor stop (`Settings::dual_floor_factor`):
/// at N = 50 the last stage ends 1.4 mm from the goal, where the heading term's curvature
/// (4e7) times a rounding of the position (1.8e-15) is above `tol`, and the solve ends as soon
/// as the dual residual is within ten times that floor: warm 9 -> 7 iterations, cold 77 -> 72,
/// the same optima. Solves that reach `tol` (N = 3 to 20) keep their iterations and status.
#[test]
fn the_precision_floor_ends_the_bench_solves_sooner() {
    let without = Settings { dual_floor_factor: 0.0, ..Planner::default_settings() };
    for n in [3, 5, 10, 20, 50] {
        for ((a, b), warm) in bench_cold_then_warm(n, without.clone()).into_iter().zip([false, true]) {
            eprintln!("N = {n}, warm {warm}: {} ({:?}) -> {} ({:?}) iterations", a.iterations, a.status, b.iterations, b.status);
            assert!(b.dual_infeasibility <= 1e-6 && b.complementarity <= 1e-6 && b.primal_infeasibility <= 1e-8, "{b:?}");
            assert!((a.objective - b.objective).abs() <= 1e-9 * a.objective.abs(), "N = {n}, warm {warm}: {a:?} {b:?}");
            if n == 50 {
                assert_eq!(b.status, Status::Acceptable, "N = {n}, warm {warm}: {b:?}");
                assert!(b.iterations + 2 <= a.iterations, "N = {n}, warm {warm}: {a:?} {b:?}");
            } else {
                assert_eq!((a.status, a.iterations), (b.status, b.iterations), "N = {n}, warm {warm}: {a:?} {b:?}");
            }
        }
    }
}

/// The planner refines Newton steps only once `mu <= 1e-4` (`Settings::refine_mu_max`): on the
/// bench's solves that changes no status and no optimum, and costs at most one iteration (the
/// cold N = 10 solve: 17 iterations refined throughout, 18 refined late; with the Cholesky
/// factor's diagonal divided instead of multiplied both took 18). It saves the residual test of
/// the early steps, 4.6 % of a cold N = 3 solve's instructions.
#[test]
fn refining_only_late_steps_keeps_the_bench_solves() {
    let always = Settings { refine_mu_max: f64::INFINITY, ..Planner::default_settings() };
    for n in [3, 10, 50] {
        for ((a, b), warm) in bench_cold_then_warm(n, always.clone()).into_iter().zip([false, true]) {
            assert_eq!(a.status, b.status, "N = {n}, warm {warm}: {a:?} {b:?}");
            assert!(b.iterations <= a.iterations + 1, "N = {n}, warm {warm}: {a:?} {b:?}");
            assert!((a.objective - b.objective).abs() <= 1e-9 * a.objective.abs(), "N = {n}, warm {warm}: {a:?} {b:?}");
        }
    }
}

/// The planner tries the second-order correction only of steps the boundary left at least half
/// of (`Settings::soc_min_step`). On the bench's cold N = 50 solve from the straight guess, most
/// corrections were of steps cut to 0.01-0.4, and nearly all of them failed: 52 corrections and
/// 211 trial points before, 13 and 167 with the threshold, 77 -> 75 iterations. Every bench solve
/// keeps its optimum and takes no more iterations.
#[test]
fn correcting_only_long_steps_keeps_the_bench_solves() {
    let every = Settings { soc_min_step: 0.0, ..Planner::default_settings() };
    for n in [3, 5, 10, 20, 50] {
        for ((a, b), warm) in bench_cold_then_warm(n, every.clone()).into_iter().zip([false, true]) {
            assert_eq!(a.status, b.status, "N = {n}, warm {warm}: {a:?} {b:?}");
            assert!((a.objective - b.objective).abs() <= 1e-9 * a.objective.abs(), "N = {n}, warm {warm}: {a:?} {b:?}");
            assert!(b.iterations <= a.iterations, "N = {n}, warm {warm}: {a:?} {b:?}");
            assert!(b.work.second_order_corrections <= a.work.second_order_corrections, "N = {n}, warm {warm}: {a:?} {b:?}");
            if n == 50 && !warm {
                assert!(2 * b.work.second_order_corrections < a.work.second_order_corrections, "{a:?} {b:?}");
                assert!(b.work.trial_points < a.work.trial_points, "{a:?} {b:?}");
            }
        }
    }
}

/// At the barrier's floor after a full step the planner takes the plain Newton step
/// (`Settings::newton_at_floor`): one back-substitution there instead of the predictor's and the
/// corrector's. The bench's warm N = 3 solve: 6 -> 5 back-substitutions in the same 3
/// iterations; every bench solve keeps its optimum, and its iterations up to one (N = 50 warm:
/// 9 iterations to the optimum with 19 back-substitutions, 10 to the acceptable level with 16).
#[test]
fn the_newton_step_at_the_floor_saves_back_substitutions() {
    let predicting = Settings { newton_at_floor: false, ..Planner::default_settings() };
    for n in [3, 5, 10, 20, 50] {
        for ((a, b), warm) in bench_cold_then_warm(n, predicting.clone()).into_iter().zip([false, true]) {
            assert!(matches!(b.status, Status::Optimal | Status::Acceptable), "N = {n}, warm {warm}: {b:?}");
            assert!((a.objective - b.objective).abs() <= 1e-9 * a.objective.abs(), "N = {n}, warm {warm}: {a:?} {b:?}");
            assert!(b.iterations <= a.iterations + 1, "N = {n}, warm {warm}: {a:?} {b:?}");
            // (the cold N = 50 solve reaches the floor on the monotone rule, where nothing changes)
            assert!(b.work.back_substitutions <= a.work.back_substitutions, "N = {n}, warm {warm}: {a:?} {b:?}");
            if warm || n < 50 {
                assert!(b.work.back_substitutions < a.work.back_substitutions, "N = {n}, warm {warm}: {a:?} {b:?}");
            }
        }
    }
}

/// The LIP-MPC with its fused evaluations (`StageProblem::constraints_jacobian_by_rows`,
/// `constraints_and_jacobian_by_rows`, `cost_and_gradient`) and its constant dynamics Jacobian
/// (`dynamics_jacobian_constant`), or without them (`fused: false`: what a problem that writes
/// only the column-major Jacobian, and its cost and gradient apart, gives the solver), counting
/// the solver's calls for derivatives apart from values and for the dynamics' Jacobian.
struct Forwarded<'a> {
    p: &'a MpcProblem,
    fused: bool,
    /// calls of `cost_gradient`, `constraints_jacobian` and `constraints_jacobian_by_rows`
    derivative_calls: std::cell::Cell<usize>,
    /// calls of `dynamics_jacobian`
    dynamics_jacobians: std::cell::Cell<usize>,
}

impl<'a> Forwarded<'a> {
    fn new(p: &'a MpcProblem, fused: bool) -> Forwarded<'a> {
        Forwarded { p, fused, derivative_calls: Default::default(), dynamics_jacobians: Default::default() }
    }

    fn count(&self) {
        self.derivative_calls.set(self.derivative_calls.get() + 1);
    }
}

impl StageProblem for Forwarded<'_> {
    fn horizon(&self) -> usize {
        self.p.horizon()
    }
    fn dims(&self, k: usize) -> stageipm::StageDims {
        self.p.dims(k)
    }
    fn max_dims(&self, k: usize) -> stageipm::StageDims {
        self.p.max_dims(k)
    }
    fn row_id(&self, k: usize, i: usize) -> u64 {
        self.p.row_id(k, i)
    }
    fn initial_state(&self, x0: &mut [f64]) {
        self.p.initial_state(x0)
    }
    fn cost(&self, k: usize, x: &[f64], u: &[f64]) -> f64 {
        self.p.cost(k, x, u)
    }
    fn cost_gradient(&self, k: usize, x: &[f64], u: &[f64], grad: &mut [f64]) {
        self.count();
        self.p.cost_gradient(k, x, u, grad)
    }
    fn cost_and_gradient(&self, k: usize, x: &[f64], u: &[f64], grad: &mut [f64]) -> Option<f64> {
        if self.fused { self.p.cost_and_gradient(k, x, u, grad) } else { None }
    }
    fn dynamics(&self, k: usize, x: &[f64], u: &[f64], next: &mut [f64]) {
        self.p.dynamics(k, x, u, next)
    }
    fn dynamics_jacobian(&self, k: usize, x: &[f64], u: &[f64], jac: &mut [f64]) {
        self.dynamics_jacobians.set(self.dynamics_jacobians.get() + 1);
        self.p.dynamics_jacobian(k, x, u, jac)
    }
    fn dynamics_jacobian_constant(&self) -> bool {
        self.fused && self.p.dynamics_jacobian_constant()
    }
    fn constraints(&self, k: usize, x: &[f64], u: &[f64], g: &mut [f64]) {
        self.p.constraints(k, x, u, g)
    }
    fn constraints_jacobian(&self, k: usize, x: &[f64], u: &[f64], jac: &mut [f64]) {
        self.count();
        self.p.constraints_jacobian(k, x, u, jac)
    }
    fn constraints_jacobian_by_rows(&self, k: usize, x: &[f64], u: &[f64], rows: &mut [f64]) -> bool {
        self.count();
        self.fused && self.p.constraints_jacobian_by_rows(k, x, u, rows)
    }
    fn constraints_and_jacobian_by_rows(&self, k: usize, x: &[f64], u: &[f64], g: &mut [f64], rows: &mut [f64]) -> bool {
        self.fused && self.p.constraints_and_jacobian_by_rows(k, x, u, g, rows)
    }
    #[allow(clippy::too_many_arguments)]
    fn lagrangian_hessian(&self, k: usize, x: &[f64], u: &[f64], sigma: f64, pi_next: &[f64], lambda: &[f64], hess: &mut [f64]) {
        self.p.lagrangian_hessian(k, x, u, sigma, pi_next, lambda, hess)
    }
    fn bounds(&self, k: usize, xlb: &mut [f64], xub: &mut [f64], ulb: &mut [f64], uub: &mut [f64]) {
        self.p.bounds(k, xlb, xub, ulb, uub)
    }
    fn row_kind(&self, k: usize, i: usize) -> stageipm::RowKind {
        self.p.row_kind(k, i)
    }
}

/// With the fused evaluations the solver asks for no derivative apart from its values at a point
/// whose values it has: the starting point's rows and cost come with their Jacobian and gradient,
/// and so do the line search's first points. The bench's warm N = 3 solve, whose every step takes
/// its first trial point, then calls none of the plain derivative evaluations; without the fused
/// ones it calls them at every accepted point and at the start. The LIP's constant `[A B]` is
/// asked for once per stage and solve, else at every point.
#[test]
fn a_point_with_fused_values_is_not_differentiated_again() {
    let (mut p, mut s, _, m, x, stance) = bench_cold_with(3, true, Planner::default_settings());
    let fused = Forwarded::new(&p, true);
    let cold = s.solve(&fused);
    assert_eq!(cold.status, Status::Optimal);
    p.set(&moved_by_a_centimetre(x), stance, m.goal, &m.obstacles);
    for with in [true, false] {
        let mut w = s.clone();
        let f = Forwarded::new(&p, with);
        let warm = w.solve_warm(&f);
        assert_eq!((warm.status, warm.work.trial_points), (Status::Optimal, warm.iterations), "{warm:?}");
        let stages = p.horizon() + 1;
        let points = warm.iterations + 1;
        let want = if with { 0 } else { 3 * stages * points };
        assert_eq!(f.derivative_calls.get(), want, "fused {with}: {warm:?}");
        let want = if with { stages - 1 } else { (stages - 1) * points };
        assert_eq!(f.dynamics_jacobians.get(), want, "fused {with}: {warm:?}");
    }
}

/// The solver's paths for a problem with the fused evaluations (its rows' Jacobian by rows, with
/// the rows at the line search's first point or alone; its cost with the gradient there) and for
/// one with the plain ones only are the same computation: the bench's solves, cold and warm,
/// give bitwise the same iterates, and the same iterations and work counts.
#[test]
fn fused_or_plain_evaluations_give_the_same_solves() {
    for n in [3, 10, 50] {
        let (mut p, mut fast, mut slow, m, x, stance) = bench_cold_with(n, true, Planner::default_settings());
        let mut starts = vec![x];
        starts.push(moved_by_a_centimetre(x));
        for (i, xs) in starts.into_iter().enumerate() {
            p.set(&xs, stance, m.goal, &m.obstacles);
            let (a, b) = if i == 0 { (fast.solve(&p), slow.solve(&Forwarded::new(&p, false))) } else { (fast.solve_warm(&p), slow.solve_warm(&Forwarded::new(&p, false))) };
            assert_eq!((a.status, a.iterations, a.work), (b.status, b.iterations, b.work), "N = {n}, start {i}");
            assert_eq!(a.objective.to_bits(), b.objective.to_bits(), "N = {n}, start {i}");
            for k in 0..=n {
                assert!(fast.x(k).iter().zip(slow.x(k)).all(|(u, v)| u.to_bits() == v.to_bits()), "N = {n}, start {i}, x_{k}");
                if k < n {
                    assert!(fast.u(k).iter().zip(slow.u(k)).all(|(u, v)| u.to_bits() == v.to_bits()), "N = {n}, start {i}, u_{k}");
                }
            }
        }
    }
}

/// At N = 50 the cold guesses that put the feet under the CoM diverge over the horizon (the
/// speed grows by `cosh(beta T)` per step, to states of 5e13), and from there the hard phase soon
/// looks infeasible and the elastic phase's line search fails, at a barrier parameter of 1e21
/// (a tenth of the infeasibility). Until session 22 such a solve ended `infeasible`, which the
/// planner takes for a least-violation point and ranks above stalled plans: at N = 50 the plan
/// of `lipmpc solve` could break a row by 3e13 where another start's broke one by 0.01
/// (cold_sweep, paper20/env-01 step 16). The elastic problem is feasible by construction, so a
/// failed line search there is a numerical error.
#[test]
fn a_failed_elastic_phase_is_not_an_infeasibility_verdict() {
    let (p, mpc, m, x, stance) = walked_problem("env-01.json", 4, 50);
    let mut guesses = Vec::new();
    lipmpc::mpc::planner::cold_guesses(p.lip(), &x, stance, m.goal, &mpc, &mut guesses);
    let mut diverged = 0;
    for (g, guess) in guesses.iter().enumerate() {
        let mut s = Solver::new(&p, Planner::default_settings()).unwrap();
        for (k, u) in guess.iter().enumerate() {
            s.set_u(k, u);
        }
        let info = s.solve(&p);
        // a 50-step walk to a goal 10 m away never leaves a few tens of metres
        let far = (0..=50).flat_map(|k| s.x(k).to_vec()).fold(0.0_f64, |a, v| a.max(v.abs()));
        if far > 1e6 {
            diverged += 1;
            assert_ne!(info.status, Status::Infeasible, "guess {g}: {info:?}, states up to {far:.3e}");
        }
    }
    // the premise: the feet-under-the-CoM starts diverge at this horizon
    assert!(diverged >= 2, "{diverged} solves from divergent starts");
}

/// A measured `x_0` that strays from the plan's (estimator noise) costs a warm start that
/// re-tracks the last plan's states ([`PlannerOptions::retrack`]) a third fewer iterations than one
/// that rolls the last plan's steps out unchanged, whose states the unstable pendulum carries
/// away. The loop of [`closed_loop`] with 2 cm/s of noise on the measured velocity, the same
/// noise for both planners; the iterations are counted over the cycles whose plan breaks no more
/// than `x_0` forces (where the noise leaves no such plan both end in the rescue's budget).
#[test]
fn a_warm_start_from_a_noisy_state_retracks_the_last_plan() {
    let robot = RobotParams::default();
    let mpc = MpcParams::default();
    let scen = map("env-05.json");
    // per planner: the cycles whose plan breaks no more than x_0 forces, and their iterations
    let mut held = [(0usize, 0usize); 2];
    for retrack in [false, true] {
        let mut planner = Planner::new(robot, mpc).unwrap();
        planner.set_options(PlannerOptions { retrack, ..PlannerOptions::realtime() });
        closed_loop_measured(&mut planner, &scen, 24, Some((Lcg(7), 0.02)), |_, _, req, plan| {
            // the stage-0 turn row with no turn: what x_0 alone breaks
            let (sin, cos) = req.state[4].sin_cos();
            let forced = (cos * req.state[1] + sin * req.state[3] - mpc.vx[1]).max(0.0);
            if plan.max_violation <= forced + 1e-6 {
                let h = &mut held[retrack as usize];
                (h.0, h.1) = (h.0 + 1, h.1 + plan.iterations);
            }
        });
    }
    let [(n_rolled, rolled), (n_retracked, retracked)] = held;
    assert!(n_rolled > 170 && n_retracked > 170, "cycles meeting every row x_0 allows: {n_rolled}, {n_retracked} of 192");
    // (983 against 1446 over 183 cycles each)
    assert!(retracked * 4 < rolled * 3, "iterations: retracked {retracked}, rolled out {rolled}");
}

/// An unchanged `x_0` leaves a re-tracked warm start as it was: the second cycle of one request
/// plans the same steps, bit for bit, in the same iterations, with and without
/// [`PlannerOptions::retrack`].
#[test]
fn retracking_from_the_same_state_changes_nothing() {
    let (scen, x, stance) = bench_start();
    let req = PlanRequest { state: x, stance, goal: scen.goal, obstacles: scen.obstacles.clone() };
    let second = |retrack: bool| {
        let mut planner = Planner::new(RobotParams::default(), MpcParams::default()).unwrap();
        planner.set_options(PlannerOptions { retrack, ..PlannerOptions::realtime() });
        planner.plan(&req).unwrap();
        planner.plan(&req).unwrap()
    };
    let (on, off) = (second(true), second(false));
    assert_eq!((on.controls.clone(), on.iterations), (off.controls.clone(), off.iterations));
    assert_eq!(on.status, Status::Optimal);
}

/// A cycle from the state the last plan started at (the exact plant between two landings:
/// its predicted `x_0` is the same) gets the last plan back with no iteration, bit for bit; the
/// solver's `accept_converged_start` off, the same cycle took 3 iterations back to it.
#[test]
fn a_replan_from_the_same_state_returns_the_last_plan_without_an_iteration() {
    let (scen, x, stance) = bench_start();
    let req = PlanRequest { state: x, stance, goal: scen.goal, obstacles: scen.obstacles.clone() };
    let plans = |accept: bool| {
        let settings = Settings { accept_converged_start: accept, ..Planner::default_settings() };
        let mut planner = Planner::with_settings(RobotParams::default(), MpcParams::default(), settings).unwrap();
        planner.set_options(PlannerOptions::realtime());
        let first = planner.plan(&req).unwrap();
        (first, planner.plan(&req).unwrap())
    };
    let ((first, again), (_, pushed)) = (plans(true), plans(false));
    assert_eq!((first.status, again.status), (Status::Optimal, Status::Optimal));
    assert_eq!(again.iterations, 0, "{again:?}");
    assert_eq!(again.controls, first.controls);
    assert!(pushed.iterations >= 2, "{} iterations without the test: no test", pushed.iterations);
    for (a, b) in pushed.controls.iter().zip(&first.controls) {
        assert!(a.iter().zip(b).all(|(p, q)| (p - q).abs() < 1e-6), "{a:?} vs {b:?}");
    }
}

/// A cycle whose only violation is what `x_0` forces (faster than `vx_max`: the stage-0 turn
/// row holds for no turn rate) reports `infeasible` with that violation, but its plan is the hard
/// problem's optimum with the turn pinned. The cycle settles there (no rescue: no plan meets
/// every row), and the next one warm-starts on the hard problem, not on the elastic one (which
/// took 120 and 5 iterations before; now 5 and 3).
#[test]
fn an_infeasibility_x0_forces_leaves_the_next_warm_start_on_the_hard_problem() {
    let (scen, mut x, stance) = bench_start();
    let (sin, cos) = x[4].sin_cos();
    let lon = cos * x[1] + sin * x[3];
    let extra = MpcParams::default().vx[1] + 0.03 - lon;
    (x[1], x[3]) = (x[1] + extra * cos, x[3] + extra * sin);
    let req = PlanRequest { state: x, stance, goal: scen.goal, obstacles: scen.obstacles.clone() };
    let mut planner = Planner::new(RobotParams::default(), MpcParams::default()).unwrap();
    planner.set_options(PlannerOptions::realtime());
    let first = planner.plan(&req).unwrap();
    let forced = planner.problem().x0_violation();
    assert!((forced - 0.03).abs() < 1e-9, "{forced}");
    assert_eq!(first.status, Status::Infeasible);
    assert!((first.max_violation - forced).abs() <= 1e-8, "{} against {forced}", first.max_violation);
    let second = planner.plan(&req).unwrap();
    assert_eq!(second.status, Status::Infeasible);
    assert!((second.max_violation - forced).abs() <= 1e-8);
    assert!(first.iterations <= 20 && second.iterations <= 3, "{} and {} iterations", first.iterations, second.iterations);
    for (a, b) in second.controls.iter().zip(&first.controls) {
        assert!(a.iter().zip(b).all(|(p, q)| (p - q).abs() < 1e-6), "{a:?} vs {b:?}");
    }
}

/// A problem turned by `pi` about the origin: positions, velocities and feet negated, headings
/// plus `pi`.
fn turned(req: &PlanRequest) -> PlanRequest {
    let x = req.state;
    PlanRequest { state: [-x[0], -x[1], -x[2], -x[3], x[4] + std::f64::consts::PI], goal: [-req.goal[0], -req.goal[1]], ..req.clone() }
}

#[test]
fn a_continuous_bearing_plans_a_turned_problem_as_the_original() {
    // Walking towards +x, the goal 5 cm to the right of the line of walk: spec §2's bearing stays
    // near 0. Turned by pi the walk heads towards -x and its CoM sways across the half-line
    // `py = gy, px > gx`, where `atan2` jumps by 2 pi: there the spec's heading term treats the
    // goal's latitude as a wall (the plan's last state stops on it, `max_iterations` after
    // 1385 iterations of `solve`'s starts). Followed continuously, the bearing gives the turned
    // problem the original's optimum.
    let req = PlanRequest { state: [0.0, 0.6, 0.0, 0.2, 0.0], stance: Stance::Left, goal: [10.0, -0.05], obstacles: vec![] };
    let mpc = MpcParams { continuous_bearing: true, ..MpcParams::default() };
    let mut planner = Planner::new(RobotParams::default(), mpc).unwrap();
    let a = planner.plan(&req).unwrap();
    let b = planner.plan(&turned(&req)).unwrap();
    assert_eq!((a.status, b.status), (Status::Optimal, Status::Optimal), "{}", problem_json(&mpc, &turned(&req)));
    assert!((a.objective - b.objective).abs() <= 1e-9 * a.objective, "objectives {} and {}", a.objective, b.objective);
    for (k, (ua, ub)) in a.controls.iter().zip(&b.controls).enumerate() {
        let d = (ua[0] + ub[0]).abs().max((ua[1] + ub[1]).abs()).max((ua[2] - ub[2]).abs());
        assert!(d < 1e-6, "step {k}: {ua:?} against the turned {ub:?}");
    }
    // the original problem does not meet the cut: the spec's formula gives the same plan
    let mut spec = Planner::new(RobotParams::default(), MpcParams::default()).unwrap();
    let s = spec.plan(&req).unwrap();
    assert_eq!(s.status, Status::Optimal);
    assert_eq!(s.objective.to_bits(), a.objective.to_bits(), "the two bearings agree away from the cut");
}

#[test]
fn a_continuous_bearing_takes_the_jump_out_of_the_heading_term() {
    // x_0 east of the goal, facing it; stage 1's CoM just north and just south of the goal's
    // latitude (spec §2's atan2: +pi - 1e-7 and -pi + 1e-7)
    let cost_at = |continuous: bool, py: f64| {
        let mpc = MpcParams { continuous_bearing: continuous, ..MpcParams::default() };
        let mut p = MpcProblem::new(&RobotParams::default(), &mpc).unwrap();
        p.set(&[2.0, -0.5, 0.0, 0.0, std::f64::consts::PI], Stance::Right, [0.0, 0.0], &[]);
        let mut grad = [0.0; 8];
        p.cost_and_gradient(1, &[1.0, -0.5, py, 0.0, std::f64::consts::PI], &[0.0; 3], &mut grad).unwrap()
    };
    let (north, south) = (1e-7, -1e-7);
    let jump = |continuous: bool| (cost_at(continuous, north) - cost_at(continuous, south)).abs();
    assert!(jump(false) > 1000.0, "spec §2: r ((2 pi)^2 - ...) across the cut, {}", jump(false));
    assert!(jump(true) < 1e-4, "continuous: {}", jump(true));
    // evaluate (the reported objective) follows the same rule
    let controls = [[1.0, 0.0, 0.0]];
    let obj = |continuous: bool, sway: f64| {
        let mpc = MpcParams { continuous_bearing: continuous, horizon: 1, ..MpcParams::default() };
        evaluate(&RobotParams::default(), &mpc, &[2.0, -0.5, 0.0, sway, std::f64::consts::PI], Stance::Right, [0.0, 0.0], &[], &controls).objective
    };
    assert!((obj(false, 1e-6) - obj(false, -1e-6)).abs() > 1000.0);
    assert!((obj(true, 1e-6) - obj(true, -1e-6)).abs() < 1e-3);
}
