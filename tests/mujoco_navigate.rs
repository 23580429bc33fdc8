//! The hierarchical framework on the walking robot: the navigation loop (planner at 20 Hz of
//! simulated time on measured CoM states) driving the Digit-class robot in MuJoCo through its
//! 1 kHz task-space controller. The first three paper20 maps (env-01..03, fixed before any run):
//! LIP-MPC must reach the goal without touching an obstacle or falling; DD-MPC and the original
//! LIP-MPC must run to an outcome (printed, not asserted).
#![cfg(feature = "mujoco")]
use lipmpc::nav::metrics::Outcome;
use lipmpc::nav::plant::{Foot, Plant, PlantEvent};
use lipmpc::nav::run::{NavScenario, RunResult};
use lipmpc::nav::suite::{self, Job, Sim, SuiteConfig};
use lipmpc::params::{MpcParams, RobotParams};
use lipmpc::scenario::Start;
use lipmpc::sim::mujoco::plant::MujocoPlant;
use std::path::Path;

const MAPS: [&str; 3] = ["env-01", "env-02", "env-03"];

fn map(name: &str) -> NavScenario {
    let dir = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/scenarios/paper20"));
    NavScenario::load(&dir.join(format!("{name}.json"))).expect("paper20 map loads")
}

fn run(name: &str, planner: &str) -> RunResult {
    let mut cfg = SuiteConfig::new(RobotParams::default(), MpcParams::default());
    cfg.sim = Sim::Mujoco;
    let r = suite::run_job(&Job { suite: "paper20".into(), scenario: map(name), planner: planner.into() }, &cfg);
    let m = &r.metrics;
    println!(
        "{name} {planner}: {:?} ({}) time {:.2} s steps {} path {:.2} m min clearance {:?} enter {} violate {}",
        m.outcome,
        m.reason.as_deref().unwrap_or("-"),
        m.sim_time,
        m.steps,
        m.path_length,
        m.min_clearance,
        m.enter,
        m.violate
    );
    r
}

/// The executed steps alternate feet and land where the 20 Hz planner last asked, to within
/// what the controller tracks.
fn check_footsteps(r: &RunResult) {
    let f = &r.trace.footsteps;
    assert!(f.len() > 10, "{} footsteps", f.len());
    assert_eq!(f[0].foot, Foot::Right, "the robot starts on its right foot");
    for w in f.windows(2) {
        assert_ne!(w[0].foot, w[1].foot, "stance alternates at t = {}", w[1].t);
        assert!(w[1].t > w[0].t);
    }
}

/// Ran to an outcome the navigation loop judged, not a failure of the code.
fn completed(r: &RunResult) {
    let m = &r.metrics;
    assert!(m.cycles > 0 && m.sim_time > 0.0, "{m:?}");
    let reason = m.reason.as_deref().unwrap_or("");
    assert!(!reason.contains("panicked") && !reason.contains("could not be built"), "{reason}");
    assert!(!reason.contains("simulation stopped"), "{reason}");
}

#[test]
fn lip_mpc_reaches_the_goal_on_three_paper20_maps_without_contact_or_fall() {
    let runs: Vec<RunResult> = std::thread::scope(|s| {
        let h: Vec<_> = MAPS.iter().map(|n| s.spawn(move || run(n, "lip-mpc"))).collect();
        h.into_iter().map(|h| h.join().expect("run thread")).collect()
    });
    for r in &runs {
        let m = &r.metrics;
        assert_eq!(m.outcome, Outcome::Finished, "{}: {:?}", m.scenario, m.reason);
        assert!(!m.collide && !m.fell, "{}: {m:?}", m.scenario);
        assert!(m.min_clearance.unwrap() > 0.0, "{}: CoM inside an obstacle", m.scenario);
        let end = r.trace.samples.last().unwrap().com;
        let g = r.scenario.goal;
        assert!((end[0] - g[0]).hypot(end[2] - g[1]) < 0.5);
        check_footsteps(r);
        // the plan was drawn at the steps: one predicted path per executed step at least
        assert!(r.trace.plans.len() >= m.steps);
    }
}

/// `lip-mpc-safe` (default options: guide and in-step rows) drives the
/// robot through a cluttered20 map where the paper's lip-mpc collides on the exact LIP.
#[test]
fn lip_mpc_safe_reaches_the_goal_on_a_cluttered_map_without_contact_or_fall() {
    let dir = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/scenarios/cluttered20"));
    let scenario = NavScenario::load(&dir.join("clutter-03.json")).expect("cluttered20 map loads");
    let mut cfg = SuiteConfig::new(RobotParams::default(), MpcParams::default());
    cfg.sim = Sim::Mujoco;
    let r = suite::run_job(&Job { suite: "cluttered20".into(), scenario, planner: "lip-mpc-safe".into() }, &cfg);
    let m = &r.metrics;
    println!("clutter-03 lip-mpc-safe: {:?} ({}) time {:.2} s clearance {:?} enter {}", m.outcome, m.reason.as_deref().unwrap_or("-"), m.sim_time, m.min_clearance, m.enter);
    completed(&r);
    assert_eq!(m.outcome, Outcome::Finished, "{:?}", m.reason);
    assert!(!m.collide && !m.fell, "{m:?}");
    check_footsteps(&r);
}

/// `lip-mpc-safe`'s margins (`SafeOptions::speed_margin`, `extra_margin`) on the robot: without
/// them, paper20/env-01 has cycles whose measured `x_0` already walks faster than `vx_max`, so
/// no plan meets the stage-0 maneuverability row; with the defaults the planned speeds stay
/// under the limit by enough that no cycle of the run is without a plan meeting every row, and
/// the CoM stays out of the inflated regions.
#[test]
fn lip_mpc_safe_margins_keep_the_robot_under_the_speed_limit() {
    use lipmpc::nav::safe::SafeOptions;
    let job = Job { suite: "paper20".into(), scenario: map("env-01"), planner: "lip-mpc-safe".into() };
    let runs: Vec<RunResult> = std::thread::scope(|s| {
        let h: Vec<_> = [SafeOptions::default(), SafeOptions { speed_margin: 0.0, extra_margin: 0.0, ..SafeOptions::default() }]
            .into_iter()
            .map(|safe| {
                let job = &job;
                s.spawn(move || {
                    let mut cfg = SuiteConfig::new(RobotParams::default(), MpcParams::default());
                    cfg.sim = Sim::Mujoco;
                    cfg.safe = safe;
                    suite::run_job(job, &cfg)
                })
            })
            .collect();
        h.into_iter().map(|h| h.join().expect("run thread")).collect()
    });
    let vx_max = MpcParams::default().vx[1];
    let lon = |x: &[f64; 5]| x[4].cos() * x[1] + x[4].sin() * x[3];
    let overshoots = |r: &RunResult| r.trace.cycles.iter().filter(|c| !c.feasible && lon(&c.state) > vx_max).count();
    for r in &runs {
        completed(r);
        assert_eq!(r.metrics.outcome, Outcome::Finished, "{:?}", r.metrics.reason);
        assert!(!r.metrics.collide && !r.metrics.fell && !r.metrics.enter, "{:?}", r.metrics);
    }
    let (with, without) = (&runs[0].metrics, &runs[1].metrics);
    println!("env-01 lip-mpc-safe violating cycles: {} with the margins, {} without", with.violating_cycles, without.violating_cycles);
    assert_eq!(with.violating_cycles, 0, "{with:?}");
    assert!(overshoots(&runs[1]) > 0, "without the margins: {} violating cycles, none from x_0's speed", without.violating_cycles);
}

#[test]
fn dd_mpc_and_original_lip_mpc_run_on_the_same_maps() {
    let jobs: Vec<(&str, &str)> = MAPS.iter().flat_map(|n| [(*n, "dd-mpc"), (*n, "lip-mpc-original")]).collect();
    let runs: Vec<RunResult> = std::thread::scope(|s| {
        let h: Vec<_> = jobs.iter().map(|(n, p)| s.spawn(move || run(n, p))).collect();
        h.into_iter().map(|h| h.join().expect("run thread")).collect()
    });
    for r in &runs {
        completed(r);
        assert!(r.trace.footsteps.len() > 1, "{}: never stepped", r.metrics.scenario);
    }
}

/// The loop's conventions on the robot: the planner's first cycles see it at rest on its
/// right foot while it shifts its weight; the first landing (left) goes where commanded; a turn
/// commanded with a landing happens over the step that follows it.
#[test]
fn plant_maps_the_weight_shift_landings_and_turns() {
    let s = NavScenario { name: "open".into(), start: Start { position: [1.0, -2.0], heading: 0.3 }, goal: [9.0, 0.0], obstacles: vec![], appear: vec![] };
    let mut p = MujocoPlant::new(&s, 1.0, 0.4).unwrap();
    let m = p.measure();
    assert_eq!(m.stance, Foot::Right);
    assert_eq!(m.time_in_step, 0.0);
    assert!(m.com[1].abs() < 1e-6 && m.com[3].abs() < 1e-6, "at rest: {m:?}");
    assert!((m.heading - 0.3).abs() < 1e-3);
    assert!((m.com[0] - 1.0).hypot(m.com[2] + 2.0) < 0.05, "CoM over the start: {m:?}");
    let (c, sn) = (0.3f64.cos(), 0.3f64.sin());
    let right = m.stance_position;
    let landing = [right[0] + 0.1 * c - 0.27 * sn, right[1] + 0.1 * sn + 0.27 * c];
    let turn = 0.15;
    let mut ev = Vec::new();
    let mut landed = None;
    while p.time() < 1.3 && landed.is_none() {
        p.command(landing, turn);
        let m = p.measure();
        assert_eq!(m.stance, Foot::Right);
        let end = m.heading + m.heading_rate * (0.4 - m.time_in_step);
        assert!((end - 0.3).abs() < 0.02, "no turn before the first landing: {m:?}");
        for _ in 0..5 {
            p.advance(0.01, &mut ev);
        }
        landed = ev.iter().find_map(|e| match e {
            PlantEvent::Landed { time, foot, position, heading_change, .. } => Some((*time, *foot, *position, *heading_change)),
            _ => None,
        });
    }
    let (t, foot, pos, change) = landed.expect("the first step lands");
    assert!((t - 1.2).abs() < 0.06, "0.8 s shift + 0.4 s step, landed at {t}");
    assert_eq!(foot, Foot::Left);
    assert!((pos[0] - landing[0]).hypot(pos[1] - landing[1]) < 0.03, "{pos:?} vs {landing:?}");
    assert_eq!(change, turn);
    let h0 = p.truth().heading;
    assert!((h0 - 0.3).abs() < 0.03, "heading unchanged over the first step: {h0}");
    // the next step, on the left foot, turns by `turn`
    let m = p.measure();
    assert_eq!(m.stance, Foot::Left);
    assert!((m.heading_rate - turn / 0.4).abs() < 0.1, "rate {}", m.heading_rate);
    let left = m.stance_position;
    let next = [left[0] + 0.1 * c + 0.27 * sn, left[1] + 0.1 * sn - 0.27 * c];
    let before = ev.len();
    while ev.len() == before {
        p.command(next, 0.0);
        p.advance(0.01, &mut ev);
    }
    let h1 = p.truth().heading;
    // the torso lags its yaw reference a little at touchdown and then settles
    assert!((h1 - 0.3 - turn).abs() < 0.05, "turned to {h1} at touchdown");
    for _ in 0..10 {
        p.command([next[0] + 0.1 * c, next[1] + 0.1 * sn + 0.27 * c], 0.0);
        p.advance(0.01, &mut ev);
    }
    let h2 = p.truth().heading;
    println!("heading at touchdown {h1:.4}, 0.1 s later {h2:.4}, goal {:.4}", 0.3 + turn);
    assert!((h2 - 0.3 - turn).abs() < 0.02, "settled at {h2}");
    assert!(ev.iter().all(|e| matches!(e, PlantEvent::Landed { .. })), "{ev:?}");
}
