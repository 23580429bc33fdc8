//! Closed-loop navigation in the exact LIP world: goal reaching, avoidance, executed steps that
//! satisfy the MPC's rows, determinism, parallel runs, and the command line.

use lipmpc::lip::Stance;
use lipmpc::nav::metrics::Outcome;
use lipmpc::nav::run::{NavScenario, RunResult};
use lipmpc::nav::safe::SafeOptions;
use lipmpc::nav::suite::{self, Job, SuiteConfig};
use lipmpc::obstacle::Obstacle;
use lipmpc::params::{MpcParams, RobotParams};
use lipmpc::scenario::{Scenario, Start};
use lipmpc::sim::lip::Disturbances;
use std::f64::consts::FRAC_PI_4;
use std::path::Path;
use std::process::Command;

fn scenario(name: &str, obstacles: Vec<Obstacle>) -> NavScenario {
    NavScenario {
        name: name.into(),
        start: Start { position: [0.0, 0.0], heading: FRAC_PI_4 },
        goal: [6.0, 6.0],
        obstacles,
        appear: vec![],
    }
}

fn run(s: &NavScenario, planner: &str, cfg: &SuiteConfig) -> RunResult {
    suite::run_job(&Job { suite: "test".into(), scenario: s.clone(), planner: planner.into() }, cfg)
}

fn exact() -> SuiteConfig {
    SuiteConfig::new(RobotParams::default(), MpcParams::default())
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// Every executed step (not the initial stance) satisfies the reach, turning and velocity rows
/// of spec §2 in the true motion, and the stance alternates.
fn check_steps(r: &RunResult, mpc: &MpcParams) {
    let f = &r.trace.footsteps;
    assert!(f.len() > 5, "too few steps: {}", f.len());
    assert_eq!(f[0].foot, Stance::Right, "the first stance foot is the right one");
    let tol = 1e-6;
    for i in 1..f.len() {
        assert_eq!(f[i].foot, f[i - 1].foot.other(), "stance alternates at step {i}");
        let reach = dist([f[i].com[0], f[i].com[2]], f[i].position);
        assert!(reach <= mpc.leg_reach + tol, "step {i}: reach {reach}");
        assert!(f[i].heading_change.abs() <= mpc.turn_rate_max + tol, "step {i}: turn {}", f[i].heading_change);
        if i + 1 < f.len() {
            // the state at the end of the step on foot i
            let (c, th) = (f[i + 1].com, f[i + 1].heading);
            let lon = th.cos() * c[1] + th.sin() * c[3];
            let lat = -th.sin() * c[1] + th.cos() * c[3];
            let lat = if f[i].foot == Stance::Right { lat } else { -lat };
            assert!(lon >= mpc.vx[0] - tol && lon <= mpc.vx[1] + tol, "step {i}: forward speed {lon}");
            assert!(lat >= mpc.vy[0] - tol && lat <= mpc.vy[1] + tol, "step {i}: lateral speed {lat}");
            assert!((th - f[i].heading - f[i].heading_change).abs() < 1e-9, "step {i}: heading turned as commanded");
        }
    }
}

#[test]
fn empty_map_straight_to_goal_at_walking_speed() {
    let cfg = exact();
    let s = scenario("empty", vec![]);
    let r = run(&s, "lip-mpc", &cfg);
    let m = &r.metrics;
    assert_eq!(m.outcome, Outcome::Finished, "{:?}", m.reason);
    assert!(!m.violate && !m.enter && !m.collide);
    let straight = dist(s.start.position, s.goal) - 0.5;
    assert!(m.path_length < 1.1 * straight, "path {} vs straight {straight}", m.path_length);
    let speed = m.path_length / m.time_to_goal.unwrap();
    assert!((0.4..=0.8).contains(&speed), "mean speed {speed}");
    // straight-ish: the CoM never strays more than 0.3 m from the start-goal line
    let n = [-FRAC_PI_4.sin(), FRAC_PI_4.cos()];
    for p in &r.trace.samples {
        assert!((n[0] * p.com[0] + n[1] * p.com[2]).abs() < 0.3);
    }
    check_steps(&r, &cfg.mpc);
}

#[test]
fn goes_around_an_obstacle_on_the_straight_line() {
    let cfg = exact();
    let s = scenario("one", vec![Obstacle::Circle { center: [3.0, 3.0], radius: 0.6 }]);
    for planner in ["lip-mpc", "lip-mpc-original"] {
        let r = run(&s, planner, &cfg);
        let m = &r.metrics;
        assert_eq!(m.outcome, Outcome::Finished, "{planner}: {:?}", m.reason);
        assert!(!m.collide, "{planner}: collided");
        // The paper's formulation constrains the step ends only: there the CoM is never inside
        // the inflated region.
        assert!(!m.enter_at_steps, "{planner}: inside the inflated region at a touchdown");
        // Between the step ends nothing constrains the CoM, which swings on its cosh/sinh arc
        // about the stance foot: lip-mpc grazes the inflated region by 1.0 cm on this map
        // (measured), lip-mpc-original keeps 4.7 cm out. Bound: twice the measured graze.
        // `in_step_rows_keep_the_com_out_at_every_instant` shows the option that closes it.
        let c = m.min_clearance_inflated.unwrap();
        assert!(c > -0.02, "{planner}: {c} m into the inflated region");
        assert!(m.min_clearance.unwrap() > 0.35, "{planner}");
        // it did go around: the path is longer than straight
        assert!(m.path_length > dist(s.start.position, s.goal) - 0.5 + 0.1, "{planner}");
        assert!(!m.violate, "{planner}: every cycle returned a point meeting every row");
        check_steps(&r, &cfg.mpc);
    }
}

/// The paper's lip-mpc plus in-step CoM rows (`SafeOptions::paper()` with `in_step_samples`):
/// on the map where lip-mpc grazes the inflated region within a step, the CoM now stays out at
/// every simulated instant (the judge checks every 10 ms), for one to three samples per step.
#[test]
fn in_step_rows_keep_the_com_out_at_every_instant() {
    let s = scenario("one", vec![Obstacle::Circle { center: [3.0, 3.0], radius: 0.6 }]);
    for samples in 1..=3 {
        let mut cfg = exact();
        cfg.safe = SafeOptions { in_step_samples: samples, ..SafeOptions::paper() };
        let r = run(&s, "lip-mpc-safe", &cfg);
        let m = &r.metrics;
        assert_eq!(m.outcome, Outcome::Finished, "{samples}: {:?}", m.reason);
        assert!(!m.enter && !m.collide, "{samples} samples: {:?} m from the inflated region", m.min_clearance_inflated);
        assert!(m.min_clearance_inflated.unwrap() >= 0.0);
        assert!(m.path_length > dist(s.start.position, s.goal) - 0.5 + 0.1);
        check_steps(&r, &cfg.mpc);
    }
}

/// `lip-mpc-safe` with every idea off is the paper's lip-mpc, run for run.
#[test]
fn safe_planner_with_every_option_off_is_lip_mpc() {
    let s = scenario("one", vec![Obstacle::Circle { center: [3.0, 3.0], radius: 0.6 }]);
    let mut cfg = exact();
    cfg.safe = SafeOptions::paper();
    let a = run(&s, "lip-mpc", &cfg);
    let b = run(&s, "lip-mpc-safe", &cfg);
    assert_eq!(fingerprint(&a), fingerprint(&b));
}

#[test]
fn dd_mpc_baseline_reaches_the_goal_on_an_empty_map() {
    let cfg = exact();
    let r = run(&scenario("empty", vec![]), "dd-mpc", &cfg);
    assert_eq!(r.metrics.outcome, Outcome::Finished, "{:?}", r.metrics.reason);
    let f = &r.trace.footsteps;
    for i in 1..f.len() {
        assert_eq!(f[i].foot, f[i - 1].foot.other());
        assert!(dist([f[i].com[0], f[i].com[2]], f[i].position) <= cfg.mpc.leg_reach + 1e-9, "clipped to reach");
    }
}

/// Only what does not depend on wall time: the motion, the steps and the solver's answers.
fn fingerprint(r: &RunResult) -> String {
    let cycles: Vec<_> = r.trace.cycles.iter().map(|c| (c.t, &c.status, c.iterations, c.landing, c.heading_change)).collect();
    serde_json::to_string(&(&r.trace.samples, &r.trace.footsteps, cycles, &r.metrics.outcome, r.metrics.path_length)).unwrap()
}

#[test]
fn same_seed_same_run_bit_for_bit() {
    let mut cfg = exact();
    cfg.disturbances = Disturbances::preset(42, 1.0);
    let s = scenario("one", vec![Obstacle::Circle { center: [3.0, 3.0], radius: 0.6 }]);
    let a = run(&s, "lip-mpc", &cfg);
    let b = run(&s, "lip-mpc", &cfg);
    assert_eq!(fingerprint(&a), fingerprint(&b));
    cfg.disturbances.seed = 43;
    let c = run(&s, "lip-mpc", &cfg);
    assert_ne!(fingerprint(&a), fingerprint(&c), "another seed gives another run");
    // disturbed motion differs from the exact one
    let e = run(&s, "lip-mpc", &exact());
    assert_ne!(fingerprint(&a), fingerprint(&e));
}

#[test]
fn parallel_runs_give_the_same_results_in_the_same_order() {
    let mut cfg = exact();
    cfg.disturbances = Disturbances::preset(1, 1.0);
    let groups = vec![(
        "g".to_string(),
        vec![
            scenario("a", vec![]),
            scenario("b", vec![Obstacle::Circle { center: [3.0, 3.0], radius: 0.6 }]),
            scenario("c", vec![Obstacle::Ellipse { center: [2.0, 2.5], semi_axes: [0.7, 0.3], angle: 0.3 }]),
        ],
    )];
    let planners: Vec<String> = ["lip-mpc-original", "dd-mpc"].iter().map(|s| s.to_string()).collect();
    let jobs = suite::jobs(&groups, &planners);
    let one = suite::run_all(&jobs, &cfg, 1, &|_, _| {});
    let three = suite::run_all(&jobs, &cfg, 3, &|_, _| {});
    assert_eq!(one.len(), 6);
    for (a, b) in one.iter().zip(&three) {
        assert_eq!((&a.metrics.scenario, &a.metrics.planner), (&b.metrics.scenario, &b.metrics.planner));
        assert_eq!(fingerprint(a), fingerprint(b));
    }
}

#[test]
fn unknown_planner_is_a_failed_run_with_its_reason() {
    let r = run(&scenario("a", vec![]), "no-such-planner", &exact());
    assert_eq!(r.metrics.outcome, Outcome::PlannerError);
    assert!(r.metrics.reason.as_deref().unwrap().contains("no-such-planner"));
}

fn lipmpc() -> Command {
    Command::new(env!("CARGO_BIN_EXE_lipmpc"))
}

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("lipmpc-nav-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn cli_suite_writes_results_pictures_and_report_and_shards_merge() {
    let dir = tmp("suite");
    let maps = dir.join("maps-in");
    std::fs::create_dir_all(&maps).unwrap();
    for (name, obs) in [("m1", "[]"), ("m2", r#"[{"circle": {"center": [3.0, 3.0], "radius": 0.6}}]"#)] {
        std::fs::write(
            maps.join(format!("{name}.json")),
            format!(r#"{{"name": "{name}", "start": {{"position": [0, 0], "heading": 0.785}}, "goal": [6, 6], "obstacles": {obs}}}"#),
        )
        .unwrap();
    }
    let out = dir.join("out");
    let o = lipmpc()
        .args(["navigate", maps.to_str().unwrap(), "--planner", "lip-mpc,dd-mpc", "--jobs", "2", "--quiet", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8(o.stdout).unwrap();
    let lines: Vec<serde_json::Value> = stdout.lines().filter(|l| l.starts_with('{')).map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(lines.len(), 4, "one JSON line per run");
    for l in &lines {
        for key in ["finish", "violate", "enter", "collide", "path_length", "time_to_goal", "min_clearance", "solve_time_p99", "cycle_cpu_p99", "cycle_cpu_max"] {
            assert!(l.get(key).is_some(), "{key} missing in {l}");
        }
    }
    assert!(stdout.contains("Table I: maps-in") && stdout.contains("Finish") && stdout.contains("cpu99/ms"), "{stdout}");
    for f in ["report.html", "results.jsonl", "table.txt", "table.json"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    for kind in ["runs", "maps", "plots"] {
        let ext = if kind == "runs" { "json" } else { "svg" };
        assert!(out.join(kind).join("maps-in").join("dd-mpc").join(format!("m2.{ext}")).is_file(), "{kind}");
    }
    assert!(out.join("overlays").join("maps-in").join("m2.svg").is_file(), "overlay of the planners");
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert_eq!(html.matches("<div class=\"run\">").count(), 4 + 2, "four runs and two overlays");
    assert!(!html.contains("src=\"http"), "self-contained");

    // two shards, merged, give the same table as the whole suite
    let mut shard_dirs = Vec::new();
    for i in 0..2 {
        let d = dir.join(format!("shard{i}"));
        let o = lipmpc()
            .args(["navigate", maps.to_str().unwrap(), "--planner", "lip-mpc,dd-mpc", "--quiet", "--shard", &format!("{i}/2"), "--out"])
            .arg(&d)
            .output()
            .unwrap();
        assert!(o.status.success());
        assert_eq!(String::from_utf8_lossy(&o.stdout).lines().filter(|l| l.starts_with('{')).count(), 2);
        shard_dirs.push(d);
    }
    let merged = dir.join("merged");
    let o = lipmpc().arg("report").args(&shard_dirs).arg("--out").arg(&merged).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let counts = |p: &Path| {
        let t: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(p.join("table.json")).unwrap()).unwrap();
        t[0]["rows"].as_array().unwrap().iter().map(|r| (r["planner"].clone(), r["finish"].clone(), r["enter"].clone(), r["runs"].clone())).collect::<Vec<_>>()
    };
    assert_eq!(counts(&merged), counts(&out));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn cli_refuses_bad_scenarios_and_options_clearly() {
    let dir = tmp("bad");
    let bad = dir.join("bad.json");
    std::fs::write(&bad, r#"{"name": "x", "start": {"position": [0, 0], "heading": 0}, "goal": [1, 1], "obstacles": [{"circle": {"center": [1, 1], "radius": -1}}]}"#).unwrap();
    let o = lipmpc().args(["navigate", bad.to_str().unwrap(), "--quiet", "--out"]).arg(dir.join("o")).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "refused input exits with 2, as for solve");
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("bad.json") && e.contains("obstacles[0].circle.radius"), "{e}");
    assert!(!e.contains("panicked"));
    let good = dir.join("good.json");
    std::fs::write(&good, r#"{"name": "x", "start": {"position": [0, 0], "heading": 0}, "goal": [1, 1]}"#).unwrap();
    for args in [
        &["--planner", "nope"][..],
        &["--shard", "2/2"],
        &["--sim", "mars"],
        &["--kick-rate=-1"],
        &["--jobs", "0"],
        &["--planner", "lip-mpc-safe", "--guide", "maybe"],
        &["--planner", "lip-mpc-safe", "--pace-shift", "yes"],
        &["--planner", "lip-mpc-safe", "--guide-past-goal", "yes"],
        &["--planner", "lip-mpc-safe", "--safe-horizon", "0"],
        &["--planner", "lip-mpc-safe", "--soft-dcbf=-1"],
        &["--planner", "lip-mpc-safe", "--in-step", "51"],
        &["--planner", "lip-mpc-safe", "--guide-lookahead", "0"],
        &["--planner", "lip-mpc-safe", "--safe-continuous-bearing", "yes"],
        &["--turn", "nan"],
        &["--turn", "inf"],
        &["--turn", "east"],
    ] {
        let o = lipmpc().arg("navigate").arg(&good).args(args).arg("--out").arg(dir.join("o")).output().unwrap();
        assert!(!o.status.success(), "{args:?}");
        assert!(String::from_utf8_lossy(&o.stderr).contains("error"), "{args:?}");
    }
    let o = lipmpc().args(["report"]).arg(dir.join("nothing")).output().unwrap();
    assert!(!o.status.success());
    let _ = std::fs::remove_dir_all(&dir);
}

/// The command line's in-step flag: with `--in-step 2` on top of the paper's settings the CoM
/// stays out of the inflated region on the map where plain lip-mpc grazes it.
#[test]
fn cli_in_step_flag_keeps_the_com_out() {
    let dir = tmp("instep");
    let map = dir.join("one.json");
    std::fs::write(&map, r#"{"name": "one", "start": {"position": [0, 0], "heading": 0.7853981633974483}, "goal": [6, 6], "obstacles": [{"circle": {"center": [3.0, 3.0], "radius": 0.6}}]}"#).unwrap();
    let line = |extra: &[&str]| -> serde_json::Value {
        let o = lipmpc().arg("navigate").arg(&map).args(extra).args(["--quiet", "--out"]).arg(dir.join("o")).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let out = String::from_utf8(o.stdout).unwrap();
        serde_json::from_str(out.lines().find(|l| l.starts_with('{')).unwrap()).unwrap()
    };
    let paper = line(&["--planner", "lip-mpc"]);
    assert_eq!(paper["enter"], true, "lip-mpc grazes the margin within a step: {paper}");
    let safe = ["--planner", "lip-mpc-safe", "--safe-horizon", "3", "--guide", "off", "--soft-dcbf", "0", "--in-step", "2"];
    let r = line(&safe);
    assert_eq!((r["finish"].as_bool(), r["enter"].as_bool(), r["collide"].as_bool()), (Some(true), Some(false), Some(false)), "{r}");
    let notes = std::fs::read_to_string(dir.join("o").join("report.html")).unwrap();
    assert!(notes.contains("--in-step 2"), "the report names the options used");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Near the goal the guide's intermediate goal runs on past it (`GuideParams::past_goal`): the
/// MPC's goal stays ahead of every step it plans and the last cycles converge like the others.
/// Without it the goal comes within the horizon, where the heading term's bearing has no limit
/// and the cost no regular minimum: on this map the cycles of the last 0.85 s stop at the
/// iteration limit (measured), and the run finishes at the same cycle either way.
#[test]
fn guide_past_goal_keeps_the_last_cycles_converging() {
    let s = scenario("one", vec![Obstacle::Circle { center: [3.0, 3.0], radius: 0.6 }]);
    let run_with = |past_goal: bool| {
        let mut cfg = exact();
        cfg.safe.guide_params.past_goal = past_goal;
        let r = run(&s, "lip-mpc-safe", &cfg);
        assert_eq!(r.metrics.outcome, Outcome::Finished, "past_goal {past_goal}: {:?}", r.metrics.reason);
        check_steps(&r, &cfg.mpc);
        r
    };
    let stopped = |r: &RunResult| r.trace.cycles.iter().filter(|c| c.status != "optimal").count();
    let (on, off) = (run_with(true), run_with(false));
    assert_eq!(stopped(&on), 0, "every cycle converges with the goal carried on");
    assert!(stopped(&off) >= 5, "without it the last cycles stop early: {}", stopped(&off));
    assert_eq!(on.trace.cycles.len(), off.trace.cycles.len());
}

#[test]
fn every_cycle_reports_the_planner_call_cpu_time_and_the_run_its_percentiles() {
    let s = scenario("one", vec![Obstacle::Circle { center: [3.0, 3.0], radius: 0.6 }]);
    let r = run(&s, "lip-mpc-safe", &exact());
    assert_eq!(r.metrics.outcome, Outcome::Finished);
    let mut cpu: Vec<f64> = r.trace.cycles.iter().map(|c| c.cpu_time_s).collect();
    // every cycle solved at least once: it took CPU time, and far less than a second
    assert!(cpu.iter().all(|&t| t > 0.0 && t < 1.0), "{cpu:?}");
    cpu.sort_by(|a, b| a.total_cmp(b));
    let m = &r.metrics;
    assert_eq!(m.cycle_cpu_max, *cpu.last().unwrap());
    let rank = (0.99 * cpu.len() as f64).ceil() as usize;
    assert_eq!(m.cycle_cpu_p99, cpu[rank - 1]);
}

/// cluttered20/clutter-14 drives lip-mpc into a least-violation plan it keeps for many steps.
/// Each new step's cycle then starts the elastic problem from the last least violation shifted
/// by a step (`elastic_start`), and that warm start takes the planner's predictor-corrector
/// barrier rule. With the monotone rule (at mu = 1e-3) those cycles took up to 43 iterations
/// each: of the run's 72 infeasible cycles, 7 took more than 20 iterations, and 18 at the
/// 90th percentile (with the rule: 3, and 12).
#[test]
fn warm_elastic_starts_converge_in_few_iterations() {
    let path = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/scenarios/cluttered20/clutter-14.json"));
    let s = Scenario::load(path).unwrap();
    let r = run(&s, "lip-mpc", &exact());
    let mut its: Vec<usize> = r.trace.cycles.iter().filter(|c| c.status == "infeasible").map(|c| c.iterations).collect();
    assert!(its.len() >= 40, "the run has {} least-violation cycles", its.len());
    its.sort_unstable();
    let p90 = its[its.len() * 9 / 10];
    let long = its.iter().filter(|&&i| i > 20).count();
    assert!(p90 <= 14 && long <= 4, "90th percentile {p90}, {long} cycles over 20 iterations: {its:?}");
}

/// `lip-mpc-ipopt` (feature `ipopt`): the modified LIP-MPC with IPOPT as its solver, in closed
/// loop on the map with an obstacle on the straight line, goes around it as `lip-mpc` does: the
/// goal reached, every cycle's plan meeting every row, every executed step within the rows, and
/// a path within 5 cm of `lip-mpc`'s.
#[cfg(feature = "ipopt")]
#[test]
fn ipopt_as_the_solver_walks_the_same_way_around_an_obstacle() {
    let cfg = exact();
    let s = scenario("one", vec![Obstacle::Circle { center: [3.0, 3.0], radius: 0.6 }]);
    let ours = run(&s, "lip-mpc", &cfg);
    let r = run(&s, "lip-mpc-ipopt", &cfg);
    let m = &r.metrics;
    assert_eq!(m.planner, "lip-mpc-ipopt");
    assert_eq!(m.outcome, Outcome::Finished, "{:?}", m.reason);
    assert!(!m.violate && !m.collide && !m.enter_at_steps);
    check_steps(&r, &cfg.mpc);
    assert!((m.path_length - ours.metrics.path_length).abs() < 0.05, "{} vs {}", m.path_length, ours.metrics.path_length);
    assert!(m.iterations_mean > 0.0);
}

/// Without the `ipopt` feature, `--planner lip-mpc-ipopt` is refused (exit 2) with the feature
/// named, and `all` does not include it.
#[cfg(not(feature = "ipopt"))]
#[test]
fn cli_refuses_the_ipopt_planner_without_the_feature() {
    let dir = tmp("noipopt");
    let good = dir.join("good.json");
    std::fs::write(&good, r#"{"name": "x", "start": {"position": [0, 0], "heading": 0}, "goal": [1, 1]}"#).unwrap();
    let o = lipmpc().arg("navigate").arg(&good).args(["--planner", "lip-mpc-ipopt", "--out"]).arg(dir.join("o")).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--features ipopt"));
    assert!(!lipmpc::nav::planners::PLANNERS.contains(&"lip-mpc-ipopt"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn with_a_continuous_bearing_a_map_turned_to_walk_west_is_walked_the_same_way() {
    // paper20/env-11 turned by 135 degrees: the walk heads towards -x, along the half-line
    // where spec §2's atan2 jumps by 2 pi, its CoM swaying across it (with the spec's bearing,
    // session 28: 3 more steps, 142 of its cycles on the fallback plan against 10, 4.8
    // iterations per cycle against 1.0)
    let map = Scenario::load(Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/scenarios/paper20/env-11.json"))).unwrap();
    let mpc = MpcParams { continuous_bearing: true, ..MpcParams::default() };
    let cfg = SuiteConfig::new(RobotParams::default(), mpc);
    let a = run(&map, "lip-mpc", &cfg);
    let b = run(&map.turned(0.75 * std::f64::consts::PI), "lip-mpc", &cfg);
    assert!(a.metrics.finish && b.metrics.finish, "{:?} / {:?}", a.metrics.outcome, b.metrics.outcome);
    assert_eq!(a.metrics.steps, b.metrics.steps, "steps");
    assert!((a.metrics.path_length - b.metrics.path_length).abs() < 1e-6, "path {} against {}", a.metrics.path_length, b.metrics.path_length);
    let (fa, fb) = (a.metrics.faults.fallback_cycles, b.metrics.faults.fallback_cycles);
    assert!(fb <= fa + 2, "fallback cycles {fb} against {fa}");
    assert!(b.metrics.iterations_mean <= 1.2 * a.metrics.iterations_mean, "iterations {} against {}", b.metrics.iterations_mean, a.metrics.iterations_mean);
}

/// `--turn`: every map turned about the midpoint of its start and goal, each angle a suite.
#[test]
fn cli_turn_runs_each_map_turned_by_each_angle() {
    let dir = tmp("turn");
    let map = dir.join("one.json");
    std::fs::write(&map, r#"{"name": "one", "start": {"position": [0, 0], "heading": 0.7853981633974483}, "goal": [6, 6], "obstacles": [{"circle": {"center": [3.0, 2.0], "radius": 0.6}}]}"#).unwrap();
    let o = lipmpc()
        .args(["navigate", map.to_str().unwrap(), "--planner", "lip-mpc-safe", "--turn", "0,-90,180", "--quiet", "--out"])
        .arg(dir.join("o"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let runs: Vec<serde_json::Value> =
        String::from_utf8_lossy(&o.stdout).lines().filter(|l| l.starts_with('{')).map(|l| serde_json::from_str(l).unwrap()).collect();
    let suites: Vec<&str> = runs.iter().map(|r| r["suite"].as_str().unwrap()).collect();
    assert_eq!(suites, ["files-turned0", "files-turned-90", "files-turned180"]);
    for r in &runs {
        assert_eq!(r["finish"], true, "{r}");
        let (a, b) = (r["path_length"].as_f64().unwrap(), runs[0]["path_length"].as_f64().unwrap());
        assert!((a - b).abs() < 0.05 * b, "the same walk turned: {a} against {b}");
    }
    // --random: a suite of maps drawn from their seeds, beside the given ones
    let o = lipmpc()
        .args(["navigate", map.to_str().unwrap(), "--planner", "lip-mpc-safe", "--random", "2", "--random-seed", "7", "--quiet", "--out"])
        .arg(dir.join("r"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let names: Vec<(String, String)> = String::from_utf8_lossy(&o.stdout)
        .lines()
        .filter(|l| l.starts_with('{'))
        .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
        .map(|r| (r["suite"].as_str().unwrap().to_string(), r["scenario"].as_str().unwrap().to_string()))
        .collect();
    let expect = [("files", "one"), ("random", "random-7"), ("random", "random-8")].map(|(a, b)| (a.to_string(), b.to_string()));
    assert_eq!(names, expect);
    assert_eq!(Scenario::random(8), Scenario::random(8), "a seed gives its map");
    assert_ne!(Scenario::random(8).goal, Scenario::random(9).goal);
    // the turned map itself: start, goal and obstacle turned about (3, 3)
    let s = Scenario::load(&map).unwrap().turned(std::f64::consts::PI);
    assert!(dist(s.start.position, [6.0, 6.0]) < 1e-12 && dist(s.goal, [0.0, 0.0]) < 1e-12);
    assert!(dist(s.obstacles[0].center(), [3.0, 4.0]) < 1e-12);
    assert!((s.start.heading - FRAC_PI_4 - std::f64::consts::PI).abs() < 1e-15);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn lip_mpc_safe_keeps_out_of_every_inflated_region_on_maps_in_every_direction() {
    // Safety holds on every map; reaching the goal is what the planner can do: a robot that
    // must walk forward at vx_min and turn at most Omega_max per step can still be caught where
    // no walk of the guide's leads on (README, Known limitations)
    let cfg = exact();
    let runs: Vec<RunResult> = (0..20).map(|seed| run(&Scenario::random(seed), "lip-mpc-safe", &cfg)).collect();
    for r in &runs {
        let m = &r.metrics;
        assert!(!m.enter && !m.collide && !m.fell, "{}: enter {} collide {} fell {}", r.scenario.name, m.enter, m.collide, m.fell);
    }
    let finished = runs.iter().filter(|r| r.metrics.finish).count();
    assert!(finished >= 18, "{finished} of 20 finished");
}

#[test]
fn lip_mpc_safe_walks_past_the_pockets_a_path_that_turns_on_the_spot_led_it_into() {
    // Random maps 260, 276 and 307: the grid path leaves behind the robot, and the robot's turn
    // towards it (session 28's arc in front of that path) ended facing the back of a pocket
    // between touching obstacles, where every cycle was infeasible and it stepped in place for
    // the 120 s. The guide's walk (forward only, on the robot's turning circle) leads past them.
    // On 1192 and 1230 the robot starts in a corner that only the plans' tightest circle leaves
    // (the walk's last try, on a circle a fifth tighter than the guide's).
    let cfg = exact();
    for seed in [260, 276, 307, 1192, 1230] {
        let r = run(&Scenario::random(seed), "lip-mpc-safe", &cfg);
        let m = &r.metrics;
        assert!(m.finish && !m.enter && !m.collide && !m.fell, "{}: {:?}", r.scenario.name, m.outcome);
        assert_eq!(m.violating_cycles, 0, "{}", r.scenario.name);
    }
}
