//! Repeats one LIP-MPC solve for profiling (`valgrind --tool=callgrind` or `perf`): the
//! benchmark's N = 3 case with the 8 obstacles of paper20/env-01, from its start walked 4 steps.
//!
//! `cargo build --release --example solve_profile && valgrind --tool=callgrind
//! target/release/examples/solve_profile [N] [repeats] [cold|warm]`; the solver uses the
//! planner's settings (`MONOTONE=1`: the monotone barrier rule, `MU_WARM=..`: `mu_init_warm`,
//! `VERBOSE=1`: one line per iteration; `PACED=1`: instead, one verbose warm solve of the next
//! step's problem from the shifted solution with a walking-on last step; `SHIFTED=1`: the same
//! from the shifted solution as it is (the bench's shifted case); `FAR=f`: the goal
//! `f` times its distance further away, on the same line; `NO_OBS=1`: without obstacles;
//! `KEEP_ALL=1`: every obstacle's rows on every stage; `SLACK_FLOOR=..`: `slack_floor`,
//! `MU_PRIMAL=..`: `mu_primal_floor`, `REFINE=..`: `refinement_steps`, `MU_INIT=..`: `mu_init`,
//! `BOUND_PUSH=..`: `bound_push`, `ACC_ITER=..`: `acceptable_iter`, `ACC_STALL=..`:
//! `acceptable_stall_iter`, `DUAL_FLOOR=..`: `dual_floor_factor`, `SAFEGUARD=..`: `corrector_safeguard`, `REFINE_MU=..`:
//! `refine_mu_max`, `SOC_MIN=..`: `soc_min_step`, `AT_FLOOR=true|false`: `newton_at_floor`;
//! `WARM_SLACK_RATIO=..`: `warm_slack_ratio` (`inf`: keep every stored slack);
//! `NUDGE=i:d`: state component `i` moved by `d`; `DUMP=1`: the solution; `DIMS=1`: each
//! stage's rows (ids); `ELASTIC_START=1`: `elastic_start`, `ELASTIC_W=..`: `elastic_penalty`;
//! `ORACLE=1`: instead, one warm solve from the cold guess's primal point with the cold
//! optimum's multipliers and slacks (how far the duals alone are from a cold start's answer);
//! `IPOPT=1`: instead, IPOPT's own iteration log on the same problem from the same start;
//! `GUESS=walking|velocity`: that cold guess instead of the planner's first at this horizon).

use lipmpc::lip::{Lip, Stance, NX};
use lipmpc::mpc::planner::cold_guess;
use lipmpc::mpc::{MpcProblem, PlanRequest, Planner};
use lipmpc::params::{MpcParams, RobotParams};
use lipmpc::scenario::Scenario;
use stageipm::Solver;
use std::path::Path;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(3);
    let repeats: usize = args.get(2).and_then(|a| a.parse().ok()).unwrap_or(100);
    let warm = args.get(3).is_some_and(|a| a == "warm");
    let map = Scenario::load(Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/scenarios/paper20/env-01.json")))
        .expect("env-01 scenario");
    let robot = RobotParams::default();
    let lip = Lip::new(&robot);
    let mut planner = Planner::new(robot, MpcParams::default()).expect("default planner");
    let mut x: [f64; NX] = [map.start.position[0], 0.0, map.start.position[1], 0.0, map.start.heading];
    let mut stance = Stance::Right;
    for _ in 0..4 {
        let req = PlanRequest { state: x, stance, goal: map.goal, obstacles: map.obstacles.clone() };
        let plan = planner.plan(&req).expect("plan");
        x = lip.step(&x, &plan.controls[0]);
        stance = stance.other();
    }
    // NUDGE=i:d: state component i moved by d (the tests' starts moved by 1e-12)
    if let Some((i, d)) = std::env::var("NUDGE").ok().and_then(|v| {
        let (i, d) = v.split_once(':')?;
        Some((i.parse::<usize>().ok().filter(|&i| i < NX)?, d.parse::<f64>().ok()?))
    }) {
        x[i] += d;
    }
    // KEEP_ALL=1: every obstacle's rows on every stage (no `prune_far_obstacles`)
    let mpc = MpcParams { horizon: n, prune_far_obstacles: std::env::var("KEEP_ALL").is_err(), ..MpcParams::default() };
    // FAR=f: the goal moved on along the line from the state, f times its distance further
    let map = match std::env::var("FAR").ok().and_then(|v| v.parse::<f64>().ok()) {
        Some(f) => Scenario { goal: [map.goal[0] + f * (map.goal[0] - x[0]), map.goal[1] + f * (map.goal[1] - x[2])], ..map },
        None => map,
    };
    // NO_OBS=1: the same state and goal without the map's obstacles
    let map = if std::env::var("NO_OBS").is_ok() { Scenario { obstacles: Vec::new(), ..map } } else { map };
    let mut p = MpcProblem::new(&robot, &mpc).expect("problem");
    p.set(&x, stance, map.goal, &map.obstacles);
    // warm: alternate with the problem at a perturbed start, as the benchmark does
    let mut q = p.clone();
    let mut xq = x;
    for (v, d) in xq.iter_mut().zip([0.01, 0.005, -0.01, 0.005, 0.01]) {
        *v += d;
    }
    q.set(&xq, stance, map.goal, &map.obstacles);
    let mut guess = Vec::new();
    // GUESS=walking|velocity: that cold guess instead of the planner's first at this horizon
    match std::env::var("GUESS").as_deref() {
        Ok("walking") => lipmpc::mpc::planner::walking_guess(&lip, &x, stance, map.goal, &mpc, &mut guess),
        Ok("velocity") => lipmpc::mpc::planner::velocity_guess(&lip, &x, map.goal, &mpc, &mut guess),
        _ => cold_guess(&lip, &x, stance, map.goal, &mpc, &mut guess),
    }
    // the planner's settings (what the LIP-MPC ships); MONOTONE=1 for the monotone rule
    let mut settings = Planner::default_settings();
    // numeric knobs: a setting taken from the environment variable, when it parses
    fn knob<T: std::str::FromStr>(name: &str, slot: &mut T) {
        if let Some(v) = std::env::var(name).ok().and_then(|v| v.parse().ok()) {
            *slot = v;
        }
    }
    knob("MU_WARM", &mut settings.mu_init_warm);
    knob("MU_INIT", &mut settings.mu_init);
    knob("BOUND_PUSH", &mut settings.bound_push);
    knob("REFINE", &mut settings.refinement_steps);
    knob("MU_PRIMAL", &mut settings.mu_primal_floor);
    knob("SLACK_FLOOR", &mut settings.slack_floor);
    knob("TOL", &mut settings.tol);
    knob("ACC_ITER", &mut settings.acceptable_iter);
    knob("ACC_STALL", &mut settings.acceptable_stall_iter);
    knob("DUAL_FLOOR", &mut settings.dual_floor_factor);
    knob("SAFEGUARD", &mut settings.corrector_safeguard);
    knob("REFINE_MU", &mut settings.refine_mu_max);
    knob("SOC_MIN", &mut settings.soc_min_step);
    knob("AT_FLOOR", &mut settings.newton_at_floor);
    knob("WARM_SLACK_RATIO", &mut settings.warm_slack_ratio);
    if std::env::var("ELASTIC_START").is_ok() {
        settings.elastic_start = true;
    }
    knob("ELASTIC_W", &mut settings.elastic_penalty);
    if std::env::var("NOPOLISH").is_ok() {
        settings.polish = false;
    }
    if std::env::var("FILTER").is_ok() {
        settings.line_search = stageipm::LineSearch::Filter;
    }
    if std::env::var("MONOTONE").is_ok() {
        settings.mu_strategy = stageipm::MuStrategy::Monotone;
    }
    settings.verbose = std::env::var("VERBOSE").is_ok();
    if std::env::var("IPOPT").is_ok() {
        // IPOPT's own iteration log on the same problem from the same start, with the bench's
        // options (our tol, no bound relaxation)
        let opts = stageipm_ipopt::IpoptOptions {
            tol: settings.tol,
            print_level: 5,
            extra: vec![("bound_relax_factor".into(), 0.0.into())],
            ..Default::default()
        };
        let mut ip = stageipm_ipopt::IpoptSolver::new(&p, &opts).expect("IPOPT problem");
        let start: Vec<Vec<f64>> = guess.iter().map(|u| u.to_vec()).collect();
        let r = ip.solve(&p, Some(&start), None).expect("IPOPT solve");
        println!("IPOPT: {} iterations, {:?}", r.iterations, r.status);
        return;
    }
    let mut s = Solver::new(&p, settings).expect("solver");
    if std::env::var("PACED").is_ok() || std::env::var("SHIFTED").is_ok() {
        // the next step's problem from the shifted solution (with `PACED`, the planner's
        // `pace_shift` start), once, verbose
        for (k, u) in guess.iter().enumerate() {
            s.set_u(k, u);
        }
        s.solve(&p);
        let u0: [f64; 3] = s.u(0).try_into().expect("nu = 3");
        let x1 = lip.step(&x, &u0);
        let mut pn = p.clone();
        pn.set(&x1, stance.other(), map.goal, &map.obstacles);
        s.shift();
        let paced = std::env::var("PACED").is_ok();
        if paced {
            lipmpc::mpc::planner::pace_shifted(&mut s, &lip);
        }
        s.settings_mut().verbose = true;
        let i = s.solve_warm(&pn);
        println!("{}shifted: {} iterations, {}", if paced { "paced " } else { "" }, i.iterations, i.status.as_str());
        return;
    }
    if std::env::var("ORACLE").is_ok() {
        for (k, u) in guess.iter().enumerate() {
            s.set_u(k, u);
        }
        let i = s.solve(&p);
        eprintln!("cold: {} iterations", i.iterations);
        let mut xr = x;
        for (k, u) in guess.iter().enumerate() {
            s.set_x(k, &xr);
            s.set_u(k, u);
            xr = lip.step(&xr, u);
        }
        s.set_x(n, &xr);
        s.settings_mut().verbose = true;
        let i = s.solve_warm(&p);
        eprintln!("oracle duals, cold primal: {} iterations {}", i.iterations, i.status.as_str());
        return;
    }
    let start = std::time::Instant::now();
    let mut iters = 0;
    if warm {
        for (k, u) in guess.iter().enumerate() {
            s.set_u(k, u);
        }
        let i = s.solve(&p);
        eprintln!("initial cold solve: {} iterations, {}", i.iterations, i.status.as_str());
    }
    for r in 0..repeats {
        if !warm {
            for (k, u) in guess.iter().enumerate() {
                s.set_u(k, u);
            }
            iters += s.solve(&p).iterations;
        } else {
            iters += s.solve_warm(if r % 2 == 0 { &q } else { &p }).iterations;
        }
    }
    if std::env::var("DIMS").is_ok() {
        for k in 0..=n {
            eprintln!("stage {k}: rows {} ids {:?}", s.lambda(k).len(), s.row_ids(k));
        }
    }
    if std::env::var("DUMP").is_ok() {
        for k in 0..=n {
            let x = s.x(k);
            let d = ((x[0] - map.goal[0]).powi(2) + (x[2] - map.goal[1]).powi(2)).sqrt();
            println!("k {k:2} x {:?} u {:?} dist {d:.3e}", x, if k < n { s.u(k).to_vec() } else { vec![] });
        }
    }
    let t = start.elapsed().as_secs_f64() / repeats as f64;
    println!("N={n} {} {:.1} us per solve, {:.1} iterations, status {}, objective {:.9}", if warm { "warm" } else { "cold" },
        t * 1e6, iters as f64 / repeats as f64, s.info().status.as_str(), s.info().objective);
}
