//! Faults in the closed loop (issue 9) in the LIP world: a starved solver (the planner executes
//! its last feasible plan, shifted), skipped cycles, a noisy and delayed estimate, an obstacle
//! that appears in the robot's path. The robot stays safe and the run's report counts each.

use lipmpc::lip::Stance;
use lipmpc::mpc::planner::{Planner, PlannerOptions};
use lipmpc::mpc::request::PlanRequest;
use lipmpc::nav::faults::{Faults, Push};
use lipmpc::nav::metrics::Outcome;
use lipmpc::nav::planner::{NavPlanner, PlanContext, PlanError, StepCommand};
use lipmpc::nav::planners;
use lipmpc::nav::run::{run, NavScenario, RunResult};
use lipmpc::nav::suite::{self, Job, Sim, SuiteConfig};
use lipmpc::obstacle::Obstacle;
use lipmpc::params::{MpcParams, RobotParams};
use lipmpc::scenario::{Appearing, Start};
use lipmpc::sim::lip::{Disturbances, LipPlant, LipPlantConfig};
use std::process::Command;

fn scenario(obstacles: Vec<Obstacle>) -> NavScenario {
    NavScenario {
        name: "faults".into(),
        start: Start { position: [0.0, 0.0], heading: 0.0 },
        goal: [8.0, 0.5],
        obstacles,
        appear: vec![],
    }
}

fn one_obstacle() -> NavScenario {
    scenario(vec![Obstacle::Circle { center: [4.0, 0.2], radius: 0.5 }])
}

fn config(faults: Faults) -> SuiteConfig {
    let mut c = SuiteConfig::new(RobotParams::default(), MpcParams::default());
    c.faults = faults;
    c
}

fn run_job(s: &NavScenario, cfg: &SuiteConfig) -> RunResult {
    suite::run_job(&Job { suite: "t".into(), scenario: s.clone(), planner: "lip-mpc".into() }, cfg)
}

/// Reached the goal with no collision, no inflated region entered at a touchdown, and every
/// planned cycle met every row.
fn assert_safe(r: &RunResult) {
    let m = &r.metrics;
    assert_eq!(m.outcome, Outcome::Finished, "{:?}", m.reason);
    assert!(!m.collide && !m.fell && !m.enter_at_steps, "{m:?}");
    assert!(m.min_clearance.is_none_or(|c| c > 0.2), "min clearance {:?}", m.min_clearance);
}

/// Records every command a planner gives, with the cycle's time.
struct Recorder {
    inner: Box<dyn NavPlanner>,
    log: Vec<(f64, StepCommand)>,
}

impl NavPlanner for Recorder {
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn plan(&mut self, ctx: &PlanContext) -> Result<StepCommand, PlanError> {
        let c = self.inner.plan(ctx)?;
        self.log.push((ctx.time, c.clone()));
        Ok(c)
    }
    fn starve_next_cycle(&mut self, iterations: usize) -> bool {
        self.inner.starve_next_cycle(iterations)
    }
}

#[test]
fn a_starved_cycle_executes_the_last_plan_shifted() {
    // the planner alone: plan, take one step exactly as planned, then starve the solver
    let (robot, mpc) = (RobotParams::default(), MpcParams::default());
    let mut p = Planner::new(robot, mpc).unwrap();
    p.set_options(PlannerOptions::realtime());
    let obstacles = vec![Obstacle::Circle { center: [2.0, 0.3], radius: 0.4 }];
    let req = PlanRequest { state: [0.0, 0.4, 0.0, 0.1, 0.0], stance: Stance::Left, goal: [6.0, 0.0], obstacles };
    let first = p.plan(&req).unwrap();
    assert!(!first.fallback && first.max_violation <= 1e-6, "{:?}", first.status);
    let next = PlanRequest { state: first.states[1], stance: Stance::Right, ..req.clone() };
    p.set_options(PlannerOptions { iteration_budget: 1, ..PlannerOptions::realtime() });
    let starved = p.plan(&next).unwrap();
    assert!(starved.fallback, "one iteration is not enough: {:?}", starved.status);
    assert_eq!(starved.status_str(), "max_iterations");
    let n = mpc.horizon;
    for k in 0..n - 1 {
        assert_eq!(starved.controls[k], first.controls[k + 1], "step {k} is the stored step {}", k + 1);
    }
    // then a step that walks on straight (speed kept, sway mirrored)
    let x = starved.states[n - 1];
    assert_eq!(starved.controls[n - 1], lipmpc::mpc::planner::pace(p.problem().lip(), &x));
    // the executed step is the stored plan's next one, and it still meets every row
    assert_eq!(starved.footsteps().next(), first.footsteps().nth(1));
    let stored = lipmpc::mpc::evaluate::evaluate(&robot, &mpc, &next.state, next.stance, next.goal, &next.obstacles, &starved.controls[..n - 1]);
    assert!(stored.max_violation <= 1e-6, "{stored:?}");
    // starved again within the same step: the same (unshifted) plan
    let again = p.plan(&next).unwrap();
    assert!(again.fallback);
    assert_eq!(again.controls, starved.controls);
    // with its budget back it solves normally
    p.set_options(PlannerOptions::realtime());
    let normal = p.plan(&next).unwrap();
    assert!(!normal.fallback && normal.status_str() == "optimal", "{:?}", normal.status);
}

#[test]
fn starved_cycles_in_the_loop_fall_back_and_stay_safe() {
    let s = one_obstacle();
    // the first cycle of steps 2..20 (a step is 8 cycles), and a few mid-step cycles
    let starve: Vec<usize> = (2..20).map(|k| 8 * k).chain([21, 45, 77]).collect();
    let cfg = config(Faults { starve_cycles: starve.clone(), ..Faults::default() });
    let robot = cfg.robot;
    let pc = LipPlantConfig {
        com_height: robot.com_height,
        gravity: robot.gravity,
        step_duration: robot.step_duration,
        fall_distance: cfg.fall_distance,
        collision_growth: 0.2,
        disturbances: Disturbances::default(),
    };
    let mut plant = LipPlant::new(&pc, s.start.position, s.start.heading, &s.obstacles);
    let mut rec = Recorder { inner: planners::make("lip-mpc", &robot, &cfg.mpc, &cfg.safe).unwrap(), log: Vec::new() };
    let r = run(&s, &mut rec, &mut plant, &cfg.loop_config());
    assert_safe(&r);
    let f = &r.metrics.faults;
    assert_eq!(f.starved_cycles, starve.iter().filter(|&&c| c < r.metrics.cycles).count());
    assert!(f.fallback_cycles * 2 >= f.starved_cycles && f.fallback_cycles > 5, "{f:?}");
    assert_eq!(f.fallback_cycles, r.trace.cycles.iter().filter(|c| c.fallback).count());
    // exact world: the stored plan is still feasible, so every starved cycle falls back unless
    // its one iteration was enough (a warm start within a step can be)
    for c in r.trace.cycles.iter().filter(|c| c.starved) {
        assert!(c.fallback || (c.status == "optimal" && c.iterations <= 1), "t = {}: {} after {}", c.t, c.status, c.iterations);
    }
    let starved_fallbacks = r.trace.cycles.iter().filter(|c| c.fallback && c.starved).count();
    assert!(starved_fallbacks >= 18, "{starved_fallbacks} of {f:?}: every first cycle of a step");
    let (mut checked, mut feasible) = (0, 0);
    for i in 1..rec.log.len() {
        let (t, c) = &rec.log[i];
        let (_, prev) = &rec.log[i - 1];
        // the previous cycle's plan is the stored one when it was a solved plan
        if !c.stats.fallback || prev.stats.fallback || prev.stats.status != "optimal" {
            continue;
        }
        assert!(c.stats.max_violation.is_finite());
        feasible += c.stats.feasible as usize;
        let cycle = (t * 20.0).round() as usize;
        // exact world: the new x_0 is the stored plan's x_1 (first cycle of a step) or its x_0
        // (same step); the fallback's predicted path is the stored one from there on
        let shift = if cycle.is_multiple_of(8) { 1 } else { 0 };
        let n = prev.predicted.len() - 1;
        assert_eq!(c.landing, [prev.footsteps[shift][0], prev.footsteps[shift][1]], "t = {t}: the executed step");
        assert_eq!(c.footsteps[..n - shift], prev.footsteps[shift..], "t = {t}");
        for k in 0..=(n - shift) {
            let (a, b) = (c.predicted[k], prev.predicted[k + shift]);
            assert!((a[0] - b[0]).abs() < 1e-6 && (a[1] - b[1]).abs() < 1e-6, "t = {t}, k = {k}: {a:?} vs {b:?}");
        }
        checked += shift;
    }
    assert!(checked > 5, "fallbacks at the first cycle of a step: {checked}");
    println!("{f:?}; {checked} checked at the first cycle of a step, {feasible} shifted plans met every row");
}

#[test]
fn skipped_cycles_keep_the_last_command_and_stay_safe() {
    let s = one_obstacle();
    let listed: Vec<usize> = (10..26).collect(); // 0.8 s (two steps) without planning
    let cfg = config(Faults { seed: 3, skip_probability: 0.3, skip_cycles: listed, ..Faults::default() });
    let r = run_job(&s, &cfg);
    assert_safe(&r);
    let f = &r.metrics.faults;
    assert!(f.skipped_cycles >= 16 + 20, "{f:?}");
    let total = (r.metrics.sim_time * 20.0).ceil() as usize;
    assert_eq!(r.trace.cycles.len() + f.skipped_cycles, total, "every cycle planned or skipped");
    assert!(r.trace.cycles.iter().all(|c| !(10..26).contains(&((c.t * 20.0).round() as usize))));
    // the same seed skips the same cycles
    let again = run_job(&s, &cfg);
    assert_eq!(again.trace.footsteps, r.trace.footsteps);
    assert_eq!(again.metrics.faults, r.metrics.faults);
}

#[test]
fn a_noisy_and_delayed_estimate_stays_safe() {
    let s = one_obstacle();
    let mut cfg = config(Faults { delay: true, ..Faults::default() });
    cfg.disturbances = Disturbances { seed: 4, noise_position: 0.01, noise_velocity: 0.03, noise_heading: 0.01, ..Disturbances::default() };
    let r = run_job(&s, &cfg);
    assert_safe(&r);
    assert_eq!(r.metrics.faults.delayed_cycles, r.metrics.cycles - 1, "all but the first cycle");
    // the delay changes what the planner sees
    let mut on_time = cfg.clone();
    on_time.faults.delay = false;
    let r0 = run_job(&s, &on_time);
    assert_safe(&r0);
    assert_eq!(r0.metrics.faults.delayed_cycles, 0);
    assert_ne!(r0.trace.cycles[5].state, r.trace.cycles[5].state);
}

#[test]
fn an_obstacle_that_appears_ahead_is_avoided() {
    // on an empty map: where the robot is at t = 4 s, and where it is 4 s later
    let empty = scenario(vec![]);
    let cfg = config(Faults::default());
    let base = run_job(&empty, &cfg);
    assert_safe(&base);
    let t_appear = 4.0;
    let at = |t: f64| base.trace.samples.iter().find(|p| p.t >= t).map(|p| [p.com[0], p.com[2]]).unwrap();
    let (p, ahead) = (at(t_appear), at(t_appear + 4.0));
    let d = (ahead[0] - p[0]).hypot(ahead[1] - p[1]);
    assert!((1.5..4.0).contains(&d), "a few metres ahead: {d}");
    let circle = Obstacle::Circle { center: ahead, radius: 0.4 };
    // without it the robot walks right through it
    let through = base.trace.samples.iter().any(|q| (q.com[0] - ahead[0]).hypot(q.com[2] - ahead[1]) < 0.4);
    assert!(through, "the obstacle is in the robot's path");

    let s = NavScenario { appear: vec![Appearing { time: t_appear, obstacle: circle }], ..empty };
    let r = run_job(&s, &cfg);
    assert_safe(&r);
    assert_eq!(r.metrics.faults.appeared_obstacles, 1);
    assert!(r.metrics.min_clearance.is_some(), "the appeared obstacle is judged");
    // identical until it appears, then it is seen and avoided
    let before = |r: &RunResult| r.trace.samples.iter().filter(|q| q.t < t_appear).cloned().collect::<Vec<_>>();
    assert_eq!(before(&r), before(&base));
    for q in &r.trace.samples {
        assert!((q.com[0] - ahead[0]).hypot(q.com[2] - ahead[1]) > 0.4 + 0.2, "t = {}: CoM in the grown obstacle", q.t);
    }
}

#[test]
fn worlds_refuse_the_faults_they_cannot_produce() {
    let push = Faults { pushes: vec![Push { time: 1.0, duration: 0.1, force: [50.0, 0.0] }], ..Faults::default() };
    let r = run_job(&scenario(vec![]), &config(push));
    assert_eq!(r.metrics.outcome, Outcome::PlannerError);
    assert!(r.metrics.reason.as_deref().unwrap().contains("pushes need the MuJoCo world"), "{:?}", r.metrics.reason);
    let s = NavScenario { appear: vec![Appearing { time: 1.0, obstacle: Obstacle::Circle { center: [3.0, 0.0], radius: 0.3 } }], ..scenario(vec![]) };
    let e = suite::world_supports(Sim::Mujoco, &s, &Faults::default()).unwrap_err();
    assert!(e.contains("appear"), "{e}");
}

#[test]
fn cli_fault_options_are_reported() {
    let dir = std::env::temp_dir().join(format!("lipmpc-faults-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let map = dir.join("m.json");
    std::fs::write(
        &map,
        r#"{"name": "m", "start": {"position": [0, 0], "heading": 0}, "goal": [6, 0],
            "appear": [{"time": 2.0, "circle": {"center": [3.5, 0.1], "radius": 0.3}}]}"#,
    )
    .unwrap();
    let lipmpc = || Command::new(env!("CARGO_BIN_EXE_lipmpc"));
    let o = lipmpc()
        .args(["navigate", map.to_str().unwrap(), "--quiet", "--skip-cycles", "3,4,5", "--starve-cycles", "16,24", "--delay", "--out"])
        .arg(dir.join("o"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8(o.stdout).unwrap();
    assert!(stdout.contains("Faults (seed 0): skipped cycles") && stdout.contains("3 skipped"), "{stdout}");
    let line = stdout.lines().find(|l| l.starts_with('{')).unwrap().to_string();
    let m: serde_json::Value = serde_json::from_str(&line).unwrap();
    let f = &m["faults"];
    assert_eq!(f["skipped_cycles"], 3, "{m}");
    assert_eq!(f["starved_cycles"], 2, "{m}");
    assert_eq!(f["appeared_obstacles"], 1, "{m}");
    assert!(f["delayed_cycles"].as_u64().unwrap() > 10 && f.get("fallback_cycles").is_some(), "{m}");
    assert_eq!(m["finish"], true, "{m}");
    assert_eq!(m["collide"], false, "{m}");
    let summary = std::fs::read_to_string(dir.join("o").join("report.html")).unwrap();
    assert!(summary.contains("fallback cycles"), "the report notes the faults");
    for bad in [&["--skip-probability", "2"][..], &["--push", "1:20"], &["--push", "1:20,0"], &["--budget-iterations", "0"]] {
        let o = lipmpc().arg("navigate").arg(&map).args(bad).arg("--out").arg(dir.join("o")).output().unwrap();
        assert!(!o.status.success(), "{bad:?}");
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(e.contains("error") && !e.contains("panicked"), "{bad:?}: {e}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
