//! Cold solves of many LIP-MPC problems under one setting of the cold start, for tuning it:
//! states along closed-loop LIP runs of the default planner through `paper20` and `cluttered20`
//! (every 8th step), each solved cold from the planner's guess at N = 3, 5, 10, 20 and 50.
//!
//! `cargo run --release --example cold_sweep` prints, per horizon, the iterations summed over
//! the problems and the statuses. Knobs: `MU_INIT=..`, `BOUND_PUSH=..`, `ALPHA_MIN=..`,
//! `MAX_ITER=..`, `TAU_MIN=..`, `DUAL_FLOOR=..` and `SAFEGUARD=..` set `mu_init`, `bound_push`,
//! `alpha_min`, `max_iter`, `tau_min`, `dual_floor_factor` and `corrector_safeguard` (the sweep's solves only: the closed-loop
//! runs that pick the states keep the planner's settings); `CASE=text` keeps the
//! problems whose label contains `text` (`VERBOSE=1`: their iteration logs); `HORIZON=n`
//! solves at that horizon only; `OUT=file` writes one line per problem (horizon, case, status,
//! iterations, objective), to compare the optima two settings reach. `IPOPT=k`: instead, IPOPT
//! (the bench's options) on every `k`-th problem from the same start, beside ours (`LIST=1`:
//! one line per problem). `PLANNER=1`: instead, each problem through a fresh `Planner` with
//! these settings, as `lipmpc solve` poses it (every cold start, the rescues).

use lipmpc::lip::{Lip, Stance, NX};
use lipmpc::mpc::planner::cold_guess;
use lipmpc::mpc::{MpcProblem, PlanRequest, Planner};
use lipmpc::params::{MpcParams, RobotParams};
use lipmpc::scenario::Scenario;
use stageipm::Solver;
use std::io::Write;
use std::path::Path;

const HORIZONS: [usize; 5] = [3, 5, 10, 20, 50];

/// [`HORIZONS`], or the one `HORIZON=n` names.
fn horizons() -> Vec<usize> {
    match std::env::var("HORIZON").ok().and_then(|v| v.parse().ok()) {
        Some(n) => vec![n],
        None => HORIZONS.to_vec(),
    }
}

fn main() {
    let robot = RobotParams::default();
    let lip = Lip::new(&robot);
    let mut cases = Vec::new();
    for suite in ["paper20", "cluttered20"] {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/scenarios").join(suite);
        for map in Scenario::load_dir(&dir).expect("scenario suite") {
            let mut planner = Planner::new(robot, MpcParams::default()).expect("default planner");
            let mut x: [f64; NX] = [map.start.position[0], 0.0, map.start.position[1], 0.0, map.start.heading];
            let mut stance = Stance::Right;
            for step in 0..200 {
                let req = PlanRequest { state: x, stance, goal: map.goal, obstacles: map.obstacles.clone() };
                if step % 8 == 0 {
                    cases.push((format!("{suite}/{} step {step}", map.name), req.clone()));
                }
                let Ok(plan) = planner.plan(&req) else { break };
                x = lip.step(&x, &plan.controls[0]);
                stance = stance.other();
                if (x[0] - map.goal[0]).hypot(x[2] - map.goal[1]) < 0.3 {
                    break;
                }
            }
        }
    }
    // CASE=text: only the problems whose label contains it (e.g. `clutter-06 step 48`)
    if let Ok(only) = std::env::var("CASE") {
        cases.retain(|(label, _)| label.contains(&only));
    }
    let mut settings = Planner::default_settings();
    settings.verbose = std::env::var("VERBOSE").is_ok();
    knob("MU_INIT", &mut settings.mu_init);
    knob("BOUND_PUSH", &mut settings.bound_push);
    knob("ALPHA_MIN", &mut settings.alpha_min);
    knob("MAX_ITER", &mut settings.max_iter);
    knob("TAU_MIN", &mut settings.tau_min);
    knob("DUAL_FLOOR", &mut settings.dual_floor_factor);
    knob("SAFEGUARD", &mut settings.corrector_safeguard);
    let mut out = std::env::var("OUT").ok().map(|f| std::fs::File::create(f).expect("OUT file"));
    if std::env::var("PLANNER").is_ok() {
        return through_planner(&robot, &cases, settings, &mut out);
    }
    if let Some(every) = std::env::var("IPOPT").ok().and_then(|v| v.parse::<usize>().ok()) {
        return against_ipopt(&robot, &lip, &cases, settings, every.max(1));
    }
    let mut guess = Vec::new();
    let mut total = 0;
    for n in horizons() {
        let mpc = MpcParams { horizon: n, ..MpcParams::default() };
        let mut p = MpcProblem::new(&robot, &mpc).expect("problem");
        let (mut iters, mut trials, mut statuses) = (0, 0, std::collections::BTreeMap::new());
        for (label, req) in &cases {
            let info = cold_solve(&mut p, &lip, req, &settings, &mut guess);
            iters += info.iterations;
            trials += info.work.trial_points;
            *statuses.entry(info.status.as_str()).or_insert(0) += 1;
            if let Some(f) = out.as_mut() {
                writeln!(f, "{n}\t{label}\t{}\t{}\t{:.12e}", info.status.as_str(), info.iterations, info.objective).expect("OUT write");
            }
        }
        total += iters;
        println!("N={n:2}: {} problems, {iters} iterations ({:.1} per solve, {trials} trial points), {statuses:?}", cases.len(), iters as f64 / cases.len() as f64);
    }
    println!("total {total} iterations");
}

/// A setting from the environment variable `name`, when it parses.
fn knob<T: std::str::FromStr>(name: &str, slot: &mut T) {
    if let Some(v) = std::env::var(name).ok().and_then(|v| v.parse().ok()) {
        *slot = v;
    }
}

/// `req` set into `p` and solved once cold from the planner's first guess (left in `guess`), by
/// a solver sized for its obstacles.
fn cold_solve(p: &mut MpcProblem, lip: &Lip, req: &PlanRequest, settings: &stageipm::Settings, guess: &mut Vec<[f64; 3]>) -> stageipm::Info {
    p.set(&req.state, req.stance, req.goal, &req.obstacles);
    let mut s = Solver::new(p, settings.clone()).expect("solver");
    cold_guess(lip, &req.state, req.stance, req.goal, p.params(), guess);
    for (k, u) in guess.iter().enumerate() {
        s.set_u(k, u);
    }
    s.solve(p)
}

/// Ours and IPOPT (`tol` ours, no bound relaxation, as in the bench) on every `every`-th
/// problem: per horizon, the statuses of both and the iterations summed where both succeed.
fn against_ipopt(robot: &RobotParams, lip: &Lip, cases: &[(String, PlanRequest)], settings: stageipm::Settings, every: usize) {
    let opts = stageipm_ipopt::IpoptOptions {
        tol: settings.tol,
        extra: vec![("bound_relax_factor".into(), 0.0.into())],
        ..Default::default()
    };
    let mut guess = Vec::new();
    for n in horizons() {
        let mpc = MpcParams { horizon: n, ..MpcParams::default() };
        let mut p = MpcProblem::new(robot, &mpc).expect("problem");
        let (mut ours, mut theirs) = (std::collections::BTreeMap::new(), std::collections::BTreeMap::new());
        let (mut it_ours, mut it_theirs, mut lower, mut higher) = (0, 0, 0, 0);
        for (label, req) in cases.iter().step_by(every) {
            let info = cold_solve(&mut p, lip, req, &settings, &mut guess);
            *ours.entry(info.status.as_str().to_string()).or_insert(0) += 1;
            let start: Vec<Vec<f64>> = guess.iter().map(|u| u.to_vec()).collect();
            let mut ip = stageipm_ipopt::IpoptSolver::new(&p, &opts).expect("IPOPT problem");
            let r = ip.solve(&p, Some(&start), None).expect("IPOPT solve");
            *theirs.entry(format!("{:?}", r.status)).or_insert(0) += 1;
            if std::env::var("LIST").is_ok() {
                println!("  N={n} {label}: ours {} {} it {:.9e}, IPOPT {:?} {} it {:.9e}", info.status.as_str(), info.iterations, info.objective, r.status, r.iterations, r.objective);
            }
            if matches!(info.status, stageipm::Status::Optimal | stageipm::Status::Acceptable) && matches!(r.status, stageipm_ipopt::IpoptStatus::SolveSucceeded | stageipm_ipopt::IpoptStatus::SolvedToAcceptableLevel) {
                it_ours += info.iterations;
                it_theirs += r.iterations;
                let gap = 1e-6 * r.objective.abs().max(1.0);
                if info.objective < r.objective - gap {
                    lower += 1;
                } else if info.objective > r.objective + gap {
                    higher += 1;
                }
            }
        }
        println!("N={n:2}: ours {ours:?}, IPOPT {theirs:?}; both succeed: iterations {it_ours} / {it_theirs}, optimum lower {lower}, higher {higher} (ours, by 1e-6 relative)");
    }
}

/// Each problem through a fresh [`Planner`] (what `lipmpc solve` does with a problem file):
/// per horizon, the plans' statuses, iterations and time, and `OUT` lines as above with the
/// plan's `max_violation` last.
fn through_planner(robot: &RobotParams, cases: &[(String, PlanRequest)], settings: stageipm::Settings, out: &mut Option<std::fs::File>) {
    for n in horizons() {
        let mpc = MpcParams { horizon: n, ..MpcParams::default() };
        let (mut statuses, mut iters, mut time) = (std::collections::BTreeMap::new(), 0, 0.0);
        for (label, req) in cases {
            let mut planner = Planner::with_settings(*robot, mpc, settings.clone()).expect("planner");
            let plan = planner.plan(req).expect("plan");
            *statuses.entry(plan.status_str()).or_insert(0) += 1;
            iters += plan.iterations;
            time += plan.solve_time_s;
            if let Some(f) = out.as_mut() {
                let (st, it, v) = (plan.status_str(), plan.iterations, plan.max_violation);
                writeln!(f, "{n}\t{label}\t{st}\t{it}\t{:.12e}\t{v:.3e}", plan.objective).expect("OUT write");
            }
        }
        println!("N={n:2}: {statuses:?}, {:.0} iterations and {:.2} ms per plan", iters as f64 / cases.len() as f64, 1e3 * time / cases.len() as f64);
    }
}
