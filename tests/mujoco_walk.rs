//! Walking checks of the Digit-class robot in MuJoCo under the 1 kHz task-space controller:
//! stand, step in place, walk straight, turn, survive a push, touch an obstacle. Every run must
//! end without a fall, with RMS landing error under 3 cm and the CoM within 3 cm of H.
//! Measured figures are printed (run with `--nocapture`); speed is reported, never asserted.
#![cfg(feature = "mujoco")]
use lipmpc::sim::mujoco::gait::{walk, WalkCommand, WalkReport, WalkRun};
use lipmpc::sim::mujoco::*;
use std::f64::consts::FRAC_PI_2;

fn open_floor_sim() -> DigitSim {
    DigitSim::new(&SceneSpec::new(Scenario::open_floor()), WalkParams::default()).expect("simulation builds")
}

fn check(name: &str, r: &WalkReport) {
    println!(
        "{name}: steps {} fell {} sim {:.1} s wall {:.2} s real-time factor {:.1} (CPU {:.1}) landing RMS {:.4} m (max {:.4}) CoM height RMS {:.4} m (max {:.4}) distance {:.2} m final yaw {:.3} support violations {} stance slip max {:.4} m",
        r.steps, r.fell, r.sim_time, r.wall_time, r.real_time_factor, r.real_time_factor_cpu.unwrap_or(f64::NAN), r.landing_rms, r.landing_max,
        r.com_height_rms, r.com_height_max, r.distance, r.final_yaw, r.support_violations, r.max_stance_slip
    );
    assert!(!r.fell, "{name}: fell at {:?}", r.fall_time);
    assert!(r.landing_rms < 0.03, "{name}: landing RMS {}", r.landing_rms);
    assert!(r.com_height_max < 0.03, "{name}: CoM height error {}", r.com_height_max);
    assert!(r.max_stance_slip < 0.01, "{name}: stance foot slipped {} m", r.max_stance_slip);
}

#[test]
fn stands_for_ten_seconds() {
    let mut sim = open_floor_sim();
    let c0 = sim.estimate().com;
    let h = sim.params().com_height;
    let mut worst: f64 = 0.0;
    for _ in 0..200 {
        sim.step_for(0.05).unwrap();
        worst = worst.max((sim.estimate().com[2] - h).abs());
    }
    let e = sim.estimate();
    println!("stand: CoM height max error {worst:.5} m, drift {:.5} m", (e.com[0] - c0[0]).hypot(e.com[1] - c0[1]));
    assert!(!sim.fallen());
    assert!((sim.time() - 10.0).abs() < 1e-6);
    assert!(worst < 0.03, "CoM height error {worst}");
    assert!((e.com[0] - c0[0]).hypot(e.com[1] - c0[1]) < 0.02);
    assert_eq!(e.foot_contact, [true, true]);
    assert!(!e.stepping);
    assert!(sim.take_events().is_empty());
}

#[test]
fn steps_in_place_for_thirty_steps() {
    let mut sim = open_floor_sim();
    let r = walk(&mut sim, &WalkRun::new(WalkCommand { speed: 0.0, turn_per_step: 0.0 }, 30)).unwrap();
    check("in place", &r);
    assert_eq!(r.steps, 30);
    assert!(r.distance < 0.2, "drifted {} m", r.distance);
}

#[test]
fn walks_ten_metres_straight_at_half_a_metre_per_second() {
    let mut sim = open_floor_sim();
    let mut run = WalkRun::new(WalkCommand { speed: 0.5, turn_per_step: 0.0 }, 200);
    run.stop_distance = Some(10.0);
    run.record = true;
    let r = walk(&mut sim, &run).unwrap();
    check("straight 10 m", &r);
    assert!(r.distance >= 10.0, "walked {} m", r.distance);
    assert!(r.final_com[1].abs() < 0.5, "veered to y = {}", r.final_com[1]);
    // Cruise speed over the second half, after the ramp-up: the commanded 0.5 m/s.
    let half: Vec<_> = r.trajectory.iter().filter(|s| s.state.com[0] >= 5.0).collect();
    let (a, b) = (half.first().unwrap().state, half.last().unwrap().state);
    let cruise = (b.com[0] - a.com[0]) / (b.time - a.time);
    println!("straight 10 m: cruise speed {cruise:.3} m/s over the last {:.1} m", b.com[0] - a.com[0]);
    assert!((cruise - 0.5).abs() < 0.03, "cruise speed {cruise}");
}

#[test]
fn walks_a_ninety_degree_turn() {
    let mut sim = open_floor_sim();
    let yaw0 = sim.estimate().yaw;
    let mut run = WalkRun::new(WalkCommand { speed: 0.4, turn_per_step: FRAC_PI_2 / 10.0 }, 24);
    run.turn_steps = Some((6, 10));
    let r = walk(&mut sim, &run).unwrap();
    check("90 degree turn", &r);
    let turned = r.final_yaw - yaw0;
    assert!((turned - FRAC_PI_2).abs() < 0.1, "turned {turned} rad");
    // Walking after the turn heads along +y.
    let e = sim.estimate();
    assert!(e.com_vel[1] > 0.2 && e.com_vel[0].abs() < 0.25, "velocity after the turn {:?}", e.com_vel);
}

#[test]
fn survives_a_lateral_push_while_walking() {
    // 100 N for 0.1 s at the torso CoM, to the left and to the right, in mid-walk.
    for force in [100.0, -100.0] {
        let mut sim = open_floor_sim();
        let mut run = WalkRun::new(WalkCommand { speed: 0.5, turn_per_step: 0.0 }, 30);
        run.push = Some(([0.0, force, 0.0], 4.0, 0.1));
        run.record = true;
        let r = walk(&mut sim, &run).unwrap();
        check(&format!("push {force} N for 0.1 s"), &r);
        assert_eq!(r.steps, 30);
        // The push really moved the robot sideways: lateral CoM speed peaks well above the sway.
        let peak = r.trajectory.iter().map(|s| s.state.com_vel[1] * force.signum()).fold(0.0, f64::max);
        assert!(peak > 0.3, "lateral speed peak {peak} along the push");
    }
}

#[test]
fn walking_into_an_obstacle_reports_contact() {
    let scenario = Scenario::from_json(
        r#"{"name": "wall", "start": {"position": [0, 0], "heading": 0}, "goal": [5, 0],
            "obstacles": [{"ellipse": {"center": [1.6, 0], "semi_axes": [0.3, 0.8], "angle": 0}},
                          {"circle": {"center": [0, 3], "radius": 0.5}}]}"#,
    )
    .unwrap();
    let mut sim = DigitSim::new(&SceneSpec::new(scenario), WalkParams::default()).unwrap();
    let mut run = WalkRun::new(WalkCommand { speed: 0.4, turn_per_step: 0.0 }, 30);
    run.speed_ramp = 1.0;
    let r = walk(&mut sim, &run).unwrap();
    println!("obstacle: contacts {} fell {} steps {}", r.obstacle_contacts, r.fell, r.steps);
    assert!(r.obstacle_contacts >= 1, "no robot-obstacle contact reported");
}

#[test]
fn scenario_files_build_scenes() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/scenarios/paper20");
    let path = std::path::Path::new(dir).join("env-01.json");
    let scenario = Scenario::from_file(&path).unwrap();
    assert!(!scenario.obstacles.is_empty());
    let start = scenario.start.clone();
    let sim = DigitSim::new(&SceneSpec::new(scenario), WalkParams::default()).unwrap();
    let e = sim.estimate();
    assert!((e.com[0] - start.position[0]).abs() < 1e-6 && (e.com[1] - start.position[1]).abs() < 1e-6);
    assert!((e.yaw - start.heading).abs() < 1e-6);
}

#[test]
fn bad_inputs_are_errors_naming_the_field() {
    let err = Scenario::from_json(r#"{"name": "x", "start": {"position": [0, 0], "heading": 0}, "goal": [1, 1],
        "obstacles": [{"circle": {"center": [1, 1], "radius": -1}}]}"#)
    .unwrap_err();
    assert!(err.contains("obstacles[0]"), "{err}");
    let err = Scenario::from_json(r#"{"name": "x", "goal": [1, 1]}"#).unwrap_err();
    assert!(err.contains("start"), "{err}");
    let params = WalkParams { com_height: 3.0, ..WalkParams::default() };
    let err = DigitSim::new(&SceneSpec::new(Scenario::open_floor()), params).err().unwrap();
    assert!(err.0.contains("com_height"), "{err}");
    let mut sim = open_floor_sim();
    let err = sim.command_step(StepTarget { landing: [f64::NAN, 0.0], heading_change: 0.0 }).unwrap_err();
    assert!(err.0.contains("landing"), "{err}");
}

#[test]
fn walk_command_reports_json_and_writes_a_trajectory() {
    let out = std::env::temp_dir().join(format!("lipmpc-walk-{}.csv", std::process::id()));
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_lipmpc"))
        .args(["walk", "--speed", "0.3", "--steps", "6", "--json", "--out"])
        .arg(&out)
        .output()
        .expect("lipmpc runs");
    assert!(status.status.success(), "{}", String::from_utf8_lossy(&status.stderr));
    let report: serde_json::Value = serde_json::from_slice(&status.stdout).expect("JSON report");
    assert_eq!(report["steps"], 6);
    assert_eq!(report["fell"], false);
    assert!(report["real_time_factor"].as_f64().unwrap() > 0.0);
    let csv = std::fs::read_to_string(&out).unwrap();
    std::fs::remove_file(&out).ok();
    let lines: Vec<&str> = csv.lines().collect();
    assert!(lines[0].starts_with("t,com_x,com_y,com_z"));
    assert!(lines.len() > 40, "20 Hz samples over the run: {}", lines.len());
    let bad = std::process::Command::new(env!("CARGO_BIN_EXE_lipmpc"))
        .args(["walk", "--speed", "5"])
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--speed"));
    // a scenario field the scene does not read is named in a warning; the walk goes on
    let map = std::env::temp_dir().join(format!("lipmpc-walk-map-{}.json", std::process::id()));
    std::fs::write(
        &map,
        r#"{"name": "m", "start": {"position": [0, 0], "heading": 0}, "goal": [3, 0], "obstacle": [],
            "appear": [{"time": 1, "circle": {"center": [5, 0], "radius": 0.3}}]}"#,
    )
    .unwrap();
    let warned = std::process::Command::new(env!("CARGO_BIN_EXE_lipmpc"))
        .args(["walk", "--speed", "0.3", "--steps", "2", "--json", "--scenario"])
        .arg(&map)
        .output()
        .unwrap();
    std::fs::remove_file(&map).ok();
    let err = String::from_utf8_lossy(&warned.stderr);
    assert!(warned.status.success(), "{err}");
    assert!(err.contains("unknown field `obstacle` ignored (did you mean `obstacles`?)"), "{err}");
    // so is a field it reads but cannot use: obstacles appearing during a run
    assert!(err.contains("`appear` ignored (walk builds the scene from `obstacles` only)"), "{err}");
}

#[test]
fn torques_stay_within_the_facts_sheet_limits() {
    let mut sim = open_floor_sim();
    let limits: Vec<f64> = [Side::Left, Side::Right]
        .iter()
        .flat_map(|_| digit::LEG_JOINTS.iter().map(|j| j.2))
        .collect();
    let mut run = WalkRun::new(WalkCommand { speed: 0.5, turn_per_step: 0.0 }, 6);
    run.stand_time = 0.2;
    walk(&mut sim, &run).unwrap();
    for (t, l) in sim.last_torques().iter().zip(&limits) {
        assert!(t.abs() <= *l + 1e-9, "torque {t} over limit {l}");
    }
    assert!(sim.last_torques().iter().any(|t| t.abs() > 1.0));
}

#[test]
fn landing_target_moved_mid_step_is_followed() {
    let mut sim = open_floor_sim();
    sim.step_for(0.2).unwrap();
    let first = StepTarget { landing: [0.05, 0.135], heading_change: 0.0 };
    sim.command_step(first).unwrap();
    // Weight shift, then 0.15 s into the first (left) swing the planner moves the target.
    while !sim.estimate().stepping {
        sim.step_for(0.001).unwrap();
    }
    sim.step_for(0.15).unwrap();
    let moved = StepTarget { landing: [0.15, 0.17], heading_change: 0.1 };
    sim.command_step(moved).unwrap();
    let mut touchdown = None;
    for _ in 0..400 {
        sim.step_for(0.001).unwrap();
        for ev in sim.take_events() {
            if let SimEvent::Touchdown { foot, landing, target, .. } = ev {
                touchdown = Some((foot, landing, target));
            }
        }
        if touchdown.is_some() {
            break;
        }
    }
    let (foot, landing, target) = touchdown.expect("the first step touches down");
    assert_eq!(foot, Side::Left);
    assert_eq!(target, moved.landing);
    let err = (landing[0] - 0.15).hypot(landing[1] - 0.17);
    assert!(err < 0.01, "landed at {landing:?}");
    assert_eq!(sim.estimate().stance, Side::Left);
    sim.step_for(0.03).unwrap();
    let e = sim.estimate();
    assert!(e.time_in_step < 0.04);
    assert!(e.foot_contact[0], "new stance foot carries load");
    assert!(!e.foot_contact[1], "old stance foot lifted");
    assert!((sim.foot_pos(Side::Left)[2]).abs() < 0.01);
}

#[test]
fn a_large_push_is_reported_as_a_fall_and_ends_the_run() {
    let mut sim = open_floor_sim();
    let mut run = WalkRun::new(WalkCommand { speed: 0.3, turn_per_step: 0.0 }, 30);
    run.push = Some(([0.0, 1500.0, 0.0], 2.0, 0.3));
    let r = walk(&mut sim, &run).unwrap();
    assert!(r.fell, "a 1500 N push for 0.3 s must topple the robot");
    assert!(sim.fallen());
    let t = sim.time();
    sim.step_for(1.0).unwrap();
    assert_eq!(sim.time(), t, "no stepping after a fall");
}

#[test]
fn replanning_out_of_phase_with_the_steps_still_lands_on_target() {
    // 17 Hz re-planning drifts against the 0.4 s steps, so updates arrive at every phase of a swing.
    let mut sim = open_floor_sim();
    let mut run = WalkRun::new(WalkCommand { speed: 0.5, turn_per_step: 0.0 }, 20);
    run.plan_rate = 17.0;
    let r = walk(&mut sim, &run).unwrap();
    check("17 Hz re-planning", &r);
    assert_eq!(r.steps, 20);
}
