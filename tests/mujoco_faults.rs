//! A push in the MuJoCo world while the navigation loop walks the robot (issue 9). The push is
//! an external force on the torso CoM applied on purpose for 0.1 s, a disturbance: the robot is
//! otherwise moved only by its actuator torques, gravity and contact.
//!
//! Measured (0.1 s pushes at t = 4.0 s on the open map, LIP-MPC, 50 N steps): the robot
//! survives 150 N (15 N s) in all four directions; the first falls are 200 N forward and 250 N
//! to the left (300 N to the left survived: the outcome depends on the gait phase at the push);
//! backward and to the right it survives 400 N. The tests push with 100 N, a margin of 1.5
//! below the largest push survived in every direction.
#![cfg(feature = "mujoco")]
use lipmpc::nav::faults::{Faults, Push};
use lipmpc::nav::metrics::Outcome;
use lipmpc::nav::run::{NavScenario, RunResult};
use lipmpc::nav::suite::{self, Job, Sim, SuiteConfig};
use lipmpc::params::{MpcParams, RobotParams};
use lipmpc::scenario::Start;
use std::path::Path;

const FORCE: f64 = 100.0;
const AT: f64 = 4.0;

fn open_map() -> NavScenario {
    NavScenario { name: "open".into(), start: Start { position: [0.0, 0.0], heading: 0.0 }, goal: [6.0, 0.0], obstacles: vec![], appear: vec![] }
}

fn run(s: &NavScenario, pushes: Vec<Push>) -> RunResult {
    let mut cfg = SuiteConfig::new(RobotParams::default(), MpcParams::default());
    cfg.sim = Sim::Mujoco;
    cfg.faults = Faults { pushes, ..Faults::default() };
    suite::run_job(&Job { suite: "t".into(), scenario: s.clone(), planner: "lip-mpc".into() }, &cfg)
}

/// Reached the goal, did not fall or touch anything, kept planning after the push, and the
/// report counts the push.
fn survived(r: &RunResult, what: &str) {
    let m = &r.metrics;
    assert_eq!(m.outcome, Outcome::Finished, "{what}: {:?}", m.reason);
    assert!(!m.fell && !m.collide, "{what}: {m:?}");
    assert_eq!(m.faults.pushes, 1, "{what}: the push is reported");
    assert!(r.trace.cycles.iter().filter(|c| c.t > AT + 0.5).count() > 20, "{what}: planning went on");
}

/// Mean CoM velocity over the 0.2 s after the push starts.
fn velocity_after(r: &RunResult) -> [f64; 2] {
    let s: Vec<_> = r.trace.samples.iter().filter(|p| p.t > AT && p.t <= AT + 0.2).collect();
    let n = s.len() as f64;
    [s.iter().map(|p| p.com[1]).sum::<f64>() / n, s.iter().map(|p| p.com[3]).sum::<f64>() / n]
}

#[test]
fn the_walking_robot_survives_a_moderate_push_in_every_direction() {
    let s = open_map();
    let dirs = [[0.0, 1.0], [0.0, -1.0], [1.0, 0.0], [-1.0, 0.0]];
    let (base, runs): (RunResult, Vec<RunResult>) = std::thread::scope(|sc| {
        let b = sc.spawn(|| run(&s, vec![]));
        let h: Vec<_> = dirs
            .iter()
            .map(|d| {
                let s = &s;
                sc.spawn(move || run(s, vec![Push { time: AT, duration: 0.1, force: [FORCE * d[0], FORCE * d[1]] }]))
            })
            .collect();
        (b.join().unwrap(), h.into_iter().map(|h| h.join().unwrap()).collect())
    });
    assert_eq!(base.metrics.faults.pushes, 0);
    let v0 = velocity_after(&base);
    for (d, r) in dirs.iter().zip(&runs) {
        let what = format!("{FORCE} N along {d:?}");
        survived(r, &what);
        // the push really moved the robot along it (10 N s on a robot of about 50 kg)
        let v = velocity_after(r);
        let along = (v[0] - v0[0]) * d[0] + (v[1] - v0[1]) * d[1];
        println!("{what}: {:?}, time {:.2} s, velocity change along the push {along:.3} m/s", r.metrics.outcome, r.metrics.sim_time);
        assert!(along > 0.05, "{what}: velocity change {along}");
    }
}

#[test]
fn a_push_among_obstacles_does_not_cause_a_collision() {
    let dir = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/scenarios/paper20"));
    let s = NavScenario::load(&dir.join("env-01.json")).unwrap();
    let r = run(&s, vec![Push { time: AT, duration: 0.1, force: [FORCE * 0.7, -FORCE * 0.7] }]);
    survived(&r, "env-01");
    assert!(r.metrics.min_clearance.unwrap() > 0.0);
}
