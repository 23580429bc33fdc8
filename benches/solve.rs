//! Solve times: our `stageipm::Solver` (with the settings each planner ships:
//! `Planner::default_settings()` for the LIP-MPC — predictor-corrector, merit line search,
//! `tol = 1e-9`, slack floor 1e-10 — and the solver's defaults for the DD-MPC; cold `solve` from a fixed guess
//! and warm `solve_warm`) against IPOPT (`stageipm-ipopt`, exact Hessian, the same `tol` as
//! ours in each case, `bound_relax_factor = 0`, same start) on LIP-MPC problems from one
//! `paper20` state and on the DD-MPC problem. Both solvers get the same problems: the
//! planner's, which leave out the rows of obstacles the speed limits keep out of reach
//! (`MpcParams::prune_far_obstacles`; the summary's rows column says how many rows remain).
//!
//! The state: env-01's start, walked 4 closed-loop steps with the default planner, so it has
//! a nonzero velocity and is the same on every run. Cases: every horizon N in {3, 5, 10, 20,
//! 50} with every obstacle count in {0, 8, 16, 32} (the map's 8; more are copies of them,
//! shifted by fixed offsets; 0: no obstacle rows); DD-MPC at N = 3 with 8 obstacles.
//!
//! Warm: the solver alternates between the problem at `x_0` and at a slightly perturbed
//! `x_0` (as the next planning cycle would see it), each warm solve starting from the other
//! one's solution; IPOPT the same way (`warm_start_init_point yes` from the other solve's
//! primal-dual point, each row's multiplier from the row with its id, `mu_init` our
//! `mu_init_warm`). Shifted (LIP cases): solved at `x_0`, [`Solver::shift`]ed one stage, then
//! warm on the next step's problem (`x_0` moved by the solution's first step, the other stance
//! foot), as the receding horizon does at every touchdown; each timed run starts from a copy
//! of the shifted solver. Shifted, paced: the same with the new last step `pace`'s
//! walking-on step instead of the last control repeated (the LIP-MPC planner's `pace_shift`),
//! the last state its successor. Re-solve: warm on the problem whose solution is stored, each
//! solver from its own (a planner's cycle from the state its last plan started at, as between
//! two landings on an exact plant). Iterations and statuses go to stderr once per case. Besides criterion's
//! report, a median over up to 200 runs (at most ~1.5 s per measurement) of each is written to
//! `target/bench-summary.md`, with both solvers' iterations and how their cold solves (and IPOPT's warm ones) ended (a
//! failed solve's time is not a solve time). Run: `cargo bench --bench solve` (about 7 min for the 21 cases).

use criterion::{BenchmarkId, Criterion};
use lipmpc::lip::{Lip, Stance, NX};
use lipmpc::mpc::planner::{cold_guess, pace_shifted};
use lipmpc::mpc::{MpcProblem, PlanRequest, Planner};
use lipmpc::nav::ddmpc::DdMpcProblem;
use lipmpc::obstacle::Obstacle;
use lipmpc::params::{MpcParams, RobotParams};
use lipmpc::scenario::Scenario;
use stageipm::{Settings, Solver, StageProblem};
use stageipm_ipopt::{IpoptOptions, IpoptSolver};
use std::fmt::Write as _;
use std::path::Path;
use std::time::{Duration, Instant};

/// Offset added to every state component of `x_0` for the warm-start partner problem.
const PERTURB: [f64; NX] = [0.01, 0.005, -0.01, 0.005, 0.01];
/// Shifts for the obstacle copies (the 2nd, 3rd, 4th set of the map's 8).
const COPY_OFFSETS: [[f64; 2]; 3] = [[1.5, 1.0], [-1.2, 2.1], [2.3, -0.9]];

/// One line of the summary table.
struct Row {
    case: String,
    ours_cold_us: f64,
    ours_warm_us: f64,
    ipopt_us: f64,
    /// IPOPT warm-started as ours (the other problem's solution and multipliers,
    /// `warm_start_init_point yes`, `mu_init` our `mu_init_warm`): median µs, iterations (the
    /// larger of the two directions) and how those solves ended
    ipopt_warm: (f64, usize, String),
    ours_cold_iter: usize,
    ours_warm_iter: usize,
    ipopt_iter: usize,
    /// how the cold solves ended: a time of a failed solve is not a solve time
    ours_cold_status: &'static str,
    ipopt_status: String,
    runs: usize,
    /// stages `N + 1`, for the cost per iteration and stage
    stages: usize,
    /// warm start of the next step's problem from the shifted solution: µs and iterations
    ours_shift: Option<(f64, usize)>,
    /// the same with the new last step a walking-on step (`pace`, as the planner's `pace_shift`)
    /// rather than the last control repeated
    ours_shift_paced: Option<(f64, usize)>,
    /// warm re-solve of the problem whose solution is stored (a planner's cycle from the state
    /// its last plan started at), ours and IPOPT's each from its own: µs and iterations
    resolve: [(f64, usize); 2],
    /// inequality rows of the problem both solvers get, and of the problem with every row
    /// (the LIP-MPC leaves far obstacles' rows out: `MpcParams::prune_far_obstacles`)
    rows: (usize, usize),
}

/// IPOPT at our solver's `tol` (both measure the scaled KKT error IPOPT defines).
fn ipopt_options(tol: f64) -> IpoptOptions {
    IpoptOptions {
        tol,
        extra: vec![("bound_relax_factor".into(), 0.0.into())],
        ..IpoptOptions::default()
    }
}

/// The benchmark state: env-01's start walked 4 steps by the default planner.
fn bench_state(map: &Scenario) -> ([f64; NX], Stance) {
    let robot = RobotParams::default();
    let lip = Lip::new(&robot);
    let mut planner = Planner::new(robot, MpcParams::default()).expect("default planner");
    let mut x = [map.start.position[0], 0.0, map.start.position[1], 0.0, map.start.heading];
    let mut stance = Stance::Right;
    for _ in 0..4 {
        let req = PlanRequest { state: x, stance, goal: map.goal, obstacles: map.obstacles.clone() };
        let plan = planner.plan(&req).expect("plan from env-01 start");
        x = lip.step(&x, &plan.controls[0]);
        stance = stance.other();
    }
    (x, stance)
}

/// The map's obstacles followed by `copies` shifted copies of them.
fn obstacles(map: &Scenario, count: usize) -> Vec<Obstacle> {
    let base = &map.obstacles;
    let mut out = Vec::with_capacity(count);
    for (j, copy) in std::iter::once([0.0, 0.0]).chain(COPY_OFFSETS).enumerate() {
        for o in base {
            if out.len() == count {
                return out;
            }
            let shift = |c: [f64; 2]| [c[0] + copy[0], c[1] + copy[1]];
            out.push(match *o {
                Obstacle::Circle { center, radius } => Obstacle::Circle { center: shift(center), radius },
                Obstacle::Ellipse { center, semi_axes, angle } => {
                    Obstacle::Ellipse { center: shift(center), semi_axes, angle: angle + 0.3 * j as f64 }
                }
            });
        }
    }
    assert_eq!(out.len(), count, "at most {} obstacles", base.len() * (COPY_OFFSETS.len() + 1));
    out
}

/// One timed run (its own untimed setup inside, e.g. a clone of a prepared solver).
type TimedRun<'a> = Box<dyn FnMut() -> Duration + 'a>;

/// Median wall time in microseconds of each run, and its sample count. The runs are sampled in
/// rounds, each round timing every run in turn (the fast ones several times, so that a round
/// gives each about a quarter of the slowest one's time), until every run has 200 samples or
/// the case has spent its budget (at least five rounds). On this machine the speed drifts by a
/// fifth within a minute: medians taken one after the other, ours then IPOPT's, carried that
/// drift into their ratio; interleaved, every median sees the same machine.
fn interleaved_medians(runs: &mut [TimedRun<'_>]) -> Vec<(f64, usize)> {
    const SAMPLES: usize = 200;
    let budget = Duration::from_secs(6);
    let first: Vec<Duration> = runs.iter_mut().map(|r| r()).collect();
    let slowest = first.iter().max().copied().unwrap_or_default().as_secs_f64();
    let batch: Vec<usize> =
        first.iter().map(|t| ((slowest / t.as_secs_f64().max(1e-9) / 4.0).round() as usize).clamp(1, 20)).collect();
    let mut times: Vec<Vec<f64>> = first.iter().map(|t| vec![t.as_secs_f64() * 1e6]).collect();
    let start = Instant::now();
    let mut rounds = 0;
    while rounds < 5 || (times.iter().any(|t| t.len() < SAMPLES) && start.elapsed() < budget) {
        for ((run, &b), t) in runs.iter_mut().zip(&batch).zip(times.iter_mut()) {
            for _ in 0..b {
                t.push(run().as_secs_f64() * 1e6);
            }
        }
        rounds += 1;
    }
    times
        .into_iter()
        .map(|mut t| {
            t.sort_by(|a, b| a.total_cmp(b));
            (t[t.len() / 2], t.len())
        })
        .collect()
}

/// Times `f` once.
fn timed(f: impl FnOnce()) -> Duration {
    let t = Instant::now();
    f();
    t.elapsed()
}

/// Benchmarks one case: `pa` cold and both warm directions for ours, `pa` for IPOPT.
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
fn run_case<P: StageProblem>(
    c: &mut Criterion,
    case: &str,
    pa: &P,
    pb: &P,
    next: Option<(&P, &dyn Fn(&mut Solver))>,
    guess: &[Vec<f64>],
    settings: Settings,
    summary: Option<&mut Vec<Row>>,
) {
    let n = guess.len();
    let (tol, mu_init_warm) = (settings.tol, settings.mu_init_warm);
    let mut ours = Solver::new(pa, settings).expect("solver fits the problem");
    let cold = |s: &mut Solver| {
        for (k, u) in guess.iter().enumerate() {
            s.set_u(k, u);
        }
        s.solve(pa)
    };
    let mut ipopt = IpoptSolver::new(pa, &ipopt_options(tol)).expect("IPOPT problem");
    let warm_options = IpoptOptions { warm_start: true, mu_init: Some(mu_init_warm), ..ipopt_options(tol) };
    let mut ipopt_w = IpoptSolver::new(pa, &warm_options).expect("IPOPT problem");
    // shifted: solved at `pa`, shifted one stage, then warm on the next step's problem; paced:
    // the same shifted solver with its last step padded
    let shifted_solver = next.map(|_| {
        let mut s = ours.clone();
        cold(&mut s);
        s.shift();
        s
    });
    let prepare = |what: &str, pad: Option<&dyn Fn(&mut Solver)>| {
        let ((pn, _), base) = (next?, shifted_solver.as_ref()?);
        let mut prepared = base.clone();
        if let Some(pad) = pad {
            pad(&mut prepared);
        }
        let info = prepared.clone().solve_warm(pn);
        eprintln!("{case}: ours {what} warm {} it {}", info.iterations, info.status.as_str());
        Some((prepared, pn, info.iterations))
    };
    let shifted = prepare("shifted", None);
    let paced = prepare("shifted, paced", next.map(|(_, pad)| pad));
    // re-solve: warm on `pa` again from its own optimum (ours returns it with no iteration,
    // `accept_converged_start`; IPOPT's warm start pushes the point off the boundary first)
    let mut same_ours = ours.clone();
    cold(&mut same_ours);
    let info_same = same_ours.clone().solve_warm(pa);
    let mut ipopt_same = IpoptSolver::new(pa, &warm_options).expect("IPOPT problem");
    ipopt_same.solve(pa, Some(guess), None).expect("IPOPT solve");
    let ip_same = ipopt_same.solve(pa, None, None).expect("IPOPT solve");
    eprintln!(
        "{case}: re-solve at the optimum: ours {} it {}, IPOPT {} it {:?}",
        info_same.iterations,
        info_same.status.as_str(),
        ip_same.iterations,
        ip_same.status
    );

    // once, outside timing: iterations and statuses
    let info_cold = cold(&mut ours);
    let info_warm_b = ours.solve_warm(pb);
    let info_warm_a = ours.solve_warm(pa);
    let ip = ipopt.solve(pa, Some(guess), None).expect("IPOPT solve");
    // IPOPT's warm solves alternate as ours do, each from the other problem's solution
    ipopt_w.solve(pa, Some(guess), None).expect("IPOPT solve");
    let ip_warm_b = ipopt_w.solve(pb, None, None).expect("IPOPT solve");
    let ip_warm_a = ipopt_w.solve(pa, None, None).expect("IPOPT solve");
    eprintln!(
        "{case}: IPOPT warm {} / {} it {:?} / {:?} obj {:.9} / {:.9}",
        ip_warm_b.iterations, ip_warm_a.iterations, ip_warm_b.status, ip_warm_a.status, ip_warm_b.objective, ip_warm_a.objective
    );
    eprintln!(
        "{case}: ours cold {} it {} obj {:.9}, warm {} / {} it {} / {}; IPOPT {} it {:?} obj {:.9}",
        info_cold.iterations,
        info_cold.status.as_str(),
        info_cold.objective,
        info_warm_b.iterations,
        info_warm_a.iterations,
        info_warm_b.status.as_str(),
        info_warm_a.status.as_str(),
        ip.iterations,
        ip.status,
        ip.objective,
    );

    let mut group = c.benchmark_group(case);
    group
        .sample_size(if n >= 20 { 10 } else { 20 })
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_millis(1500));
    group.bench_function(BenchmarkId::new("ours", "cold"), |b| b.iter(|| cold(&mut ours)));
    let mut flip = false;
    let mut warm = |s: &mut Solver| {
        flip = !flip;
        if flip {
            s.solve_warm(pb)
        } else {
            s.solve_warm(pa)
        }
    };
    cold(&mut ours);
    group.bench_function(BenchmarkId::new("ours", "warm"), |b| b.iter(|| warm(&mut ours)));
    if let Some((prepared, pn, _)) = &shifted {
        group.bench_function(BenchmarkId::new("ours", "shifted"), |b| {
            b.iter_batched(|| prepared.clone(), |mut s| s.solve_warm(*pn), criterion::BatchSize::SmallInput)
        });
    }
    group.bench_function(BenchmarkId::new("ipopt", "cold"), |b| {
        b.iter(|| ipopt.solve(pa, Some(guess), None).expect("IPOPT solve"))
    });
    group.bench_function(BenchmarkId::new("ours", "resolve"), |b| b.iter(|| same_ours.solve_warm(pa)));
    group.bench_function(BenchmarkId::new("ipopt", "resolve"), |b| {
        b.iter(|| ipopt_same.solve(pa, None, None).expect("IPOPT solve"))
    });
    let mut flip_ipopt = false;
    let mut warm_ipopt = |s: &mut IpoptSolver| {
        flip_ipopt = !flip_ipopt;
        s.solve(if flip_ipopt { pb } else { pa }, None, None).expect("IPOPT solve")
    };
    group.bench_function(BenchmarkId::new("ipopt", "warm"), |b| b.iter(|| warm_ipopt(&mut ipopt_w)));
    group.finish();

    if let Some(rows) = summary {
        // the warm runs on their own copy, from `pa`'s solution, alternating as above (where
        // their iterations were counted)
        let mut warm_ours = ours.clone();
        cold(&mut warm_ours);
        let mut measured: Vec<TimedRun<'_>> = vec![
            Box::new(|| timed(|| {
                cold(&mut ours);
            })),
            Box::new(|| timed(|| {
                warm(&mut warm_ours);
            })),
            Box::new(|| timed(|| {
                ipopt.solve(pa, Some(guess), None).expect("IPOPT solve");
            })),
            Box::new(|| timed(|| {
                warm_ipopt(&mut ipopt_w);
            })),
        ];
        measured.push(Box::new(|| timed(|| {
            same_ours.solve_warm(pa);
        })));
        measured.push(Box::new(|| timed(|| {
            ipopt_same.solve(pa, None, None).expect("IPOPT solve");
        })));
        for (prepared, pn, _) in shifted.iter().chain(paced.iter()) {
            measured.push(Box::new(move || {
                let mut s = prepared.clone();
                timed(|| {
                    s.solve_warm(*pn);
                })
            }));
        }
        let medians = interleaved_medians(&mut measured);
        let [(cold_us, runs_c), (warm_us, runs_w), (ipopt_us, runs_i), (ipopt_warm_us, runs_iw)] = [medians[0], medians[1], medians[2], medians[3]];
        let resolve = [(medians[4].0, info_same.iterations), (medians[5].0, ip_same.iterations)];
        let mut shifted_medians = medians[6..].iter();
        let ours_shift = shifted.as_ref().map(|(_, _, it)| (shifted_medians.next().expect("timed").0, *it));
        let ours_shift_paced = paced.as_ref().map(|(_, _, it)| (shifted_medians.next().expect("timed").0, *it));
        let warm_status = if ip_warm_a.status == ip_warm_b.status {
            format!("{:?}", ip_warm_a.status)
        } else {
            format!("{:?} / {:?}", ip_warm_b.status, ip_warm_a.status)
        };
        rows.push(Row {
            case: case.to_string(),
            ours_cold_us: cold_us,
            ours_warm_us: warm_us,
            ipopt_us,
            ipopt_warm: (ipopt_warm_us, ip_warm_b.iterations.max(ip_warm_a.iterations), warm_status),
            ours_cold_iter: info_cold.iterations,
            ours_warm_iter: info_warm_b.iterations.max(info_warm_a.iterations),
            ipopt_iter: ip.iterations,
            ours_cold_status: info_cold.status.as_str(),
            ipopt_status: format!("{:?}", ip.status),
            runs: runs_c.min(runs_w).min(runs_i).min(runs_iw).min(medians[4].1).min(medians[5].1),
            stages: n + 1,
            rows: (0..=n).fold((0, 0), |(a, b), k| (a + pa.dims(k).ng, b + pa.max_dims(k).ng)),
            ours_shift,
            ours_shift_paced,
            resolve,
        });
    }
}

/// LIP-MPC case: problems at `x0` and `x0 + PERTURB`, cold guess of the planner.
fn lip_case(c: &mut Criterion, map: &Scenario, state: ([f64; NX], Stance), n: usize, m: usize, rows: Option<&mut Vec<Row>>) {
    let robot = RobotParams::default();
    let mpc = MpcParams { horizon: n, ..MpcParams::default() };
    let obs = obstacles(map, m);
    let (x0, stance) = state;
    let mut xb = x0;
    for (x, d) in xb.iter_mut().zip(PERTURB) {
        *x += d;
    }
    let mut pa = MpcProblem::new(&robot, &mpc).expect("LIP-MPC problem");
    pa.set(&x0, stance, map.goal, &obs);
    let mut pb = pa.clone();
    pb.set(&xb, stance, map.goal, &obs);
    let safety = obs.iter().map(|o| o.barrier(mpc.safety_margin).value([x0[0], x0[2]])).fold(f64::INFINITY, f64::min);
    assert!(safety > 0.0, "the benchmark state lies inside an inflated obstacle");
    let mut guess = Vec::new();
    cold_guess(&Lip::new(&robot), &x0, stance, map.goal, &mpc, &mut guess);
    let guess: Vec<Vec<f64>> = guess.iter().map(|u| u.to_vec()).collect();
    // the next step's problem: x_0 moved by the solution's first step, the other stance foot
    let mut first = Solver::new(&pa, Planner::default_settings()).expect("solver fits the problem");
    for (k, u) in guess.iter().enumerate() {
        first.set_u(k, u);
    }
    first.solve(&pa);
    let u0: [f64; 3] = first.u(0).try_into().expect("nu = 3");
    let lip = Lip::new(&robot);
    let x1 = lip.step(&x0, &u0);
    let mut pn = pa.clone();
    pn.set(&x1, stance.other(), map.goal, &obs);
    // the shifted iterate with the new last step a walking-on step (`pace`, as the planner's
    // `pace_shift`) and the last state its successor; the other states stay the shifted ones
    // (a roll-out through the unstable pendulum would amplify rounding by ~3.5 per step)
    let pad = move |s: &mut Solver| pace_shifted(s, &lip);
    run_case(c, &format!("lip N={n} obs={m}"), &pa, &pb, Some((&pn, &pad)), &guess, Planner::default_settings(), rows);
}

/// DD-MPC case at N = 3 with the map's obstacles; guess: mid speed, no turn.
fn ddmpc_case(c: &mut Criterion, map: &Scenario, state: ([f64; NX], Stance), rows: Option<&mut Vec<Row>>) {
    let robot = RobotParams::default();
    let mpc = MpcParams::default();
    let x = state.0;
    let (xa, xb) = ([x[0], x[2], x[4]], [x[0] + PERTURB[0], x[2] + PERTURB[2], x[4] + PERTURB[4]]);
    let mut pa = DdMpcProblem::new(&robot, &mpc).expect("DD-MPC problem");
    pa.set(xa, map.goal, &map.obstacles);
    let mut pb = pa.clone();
    pb.set(xb, map.goal, &map.obstacles);
    let guess = vec![vec![0.5 * (mpc.vx[0] + mpc.vx[1]), 0.0]; mpc.horizon];
    // the DD-MPC planner's own settings: the solver's defaults
    run_case(c, &format!("ddmpc N={} obs={}", mpc.horizon, map.obstacles.len()), &pa, &pb, None, &guess, Settings::default(), rows);
}

fn write_summary(rows: &[Row]) -> std::io::Result<std::path::PathBuf> {
    let mut s = String::new();
    // the machine's load matters on a shared 2-core box: record it with the numbers
    if let Ok(load) = std::fs::read_to_string("/proc/loadavg") {
        let _ = writeln!(s, "Load average (1/5/15 min) at the end of the run: {}\n", load.split_whitespace().take(3).collect::<Vec<_>>().join(" "));
    }
    s.push_str("| case | ours cold µs | ours warm µs | IPOPT cold µs | IPOPT warm µs | IPOPT / ours cold | IPOPT / ours warm (both warm) | iterations ours cold / warm, IPOPT cold / warm | status ours cold / IPOPT cold / IPOPT warm | ours shifted µs (iterations) | ours shifted, paced µs (iterations) | re-solve at the optimum µs (iterations), ours / IPOPT | ours cold µs per iteration and stage | rows (of all) | runs (min) |\n");
    s.push_str("|---|---:|---:|---:|---:|---:|---:|---|---|---:|---:|---|---:|---:|---:|\n");
    for r in rows {
        let _ = writeln!(
            s,
            "| {} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {} / {}, {} / {} | {} / {} / {} | {} | {} | {:.2} ({}) / {:.1} ({}) | {:.2} | {} ({}) | {} |",
            r.case,
            r.ours_cold_us,
            r.ours_warm_us,
            r.ipopt_us,
            r.ipopt_warm.0,
            r.ipopt_us / r.ours_cold_us,
            r.ipopt_warm.0 / r.ours_warm_us,
            r.ours_cold_iter,
            r.ours_warm_iter,
            r.ipopt_iter,
            r.ipopt_warm.1,
            r.ours_cold_status,
            r.ipopt_status,
            r.ipopt_warm.2,
            r.ours_shift.map_or("-".to_string(), |(us, it)| format!("{us:.1} ({it})")),
            r.ours_shift_paced.map_or("-".to_string(), |(us, it)| format!("{us:.1} ({it})")),
            r.resolve[0].0,
            r.resolve[0].1,
            r.resolve[1].0,
            r.resolve[1].1,
            r.ours_cold_us / (r.ours_cold_iter.max(1) * r.stages) as f64,
            r.rows.0,
            r.rows.1,
            r.runs,
        );
    }
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("target");
    std::fs::create_dir_all(&dir)?;
    let path = dir.join("bench-summary.md");
    std::fs::write(&path, s)?;
    Ok(path)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    // `cargo bench` passes `--bench`; `cargo test --benches` does not (criterion then runs each
    // benchmark once, as a test): the table only for the former
    let summarise = args.iter().any(|a| a == "--bench") && !args.iter().any(|a| a == "--list");
    let mut c = Criterion::default().configure_from_args();
    let map = Scenario::load(Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/scenarios/paper20/env-01.json")))
        .expect("env-01 scenario");
    let state = bench_state(&map);
    eprintln!("state x0 = {:?}, stance {:?}", state.0, state.1);
    let mut rows = Vec::new();
    for n in [3, 5, 10, 20, 50] {
        for m in [0, 8, 16, 32] {
            lip_case(&mut c, &map, state, n, m, summarise.then_some(&mut rows));
        }
    }
    ddmpc_case(&mut c, &map, state, summarise.then_some(&mut rows));
    c.final_summary();
    if summarise {
        match write_summary(&rows) {
            Ok(p) => eprintln!("summary written to {}", p.display()),
            Err(e) => eprintln!("could not write the summary: {e}"),
        }
    }
}
