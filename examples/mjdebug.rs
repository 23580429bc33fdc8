use lipmpc::sim::mujoco::gait::*;
use lipmpc::sim::mujoco::*;
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let speed: f64 = a.get(1).map(|s| s.parse().unwrap()).unwrap_or(0.0);
    let turn: f64 = a.get(2).map(|s| s.parse().unwrap()).unwrap_or(0.0);
    let steps: usize = a.get(3).map(|s| s.parse().unwrap()).unwrap_or(30);
    let push: f64 = a.get(4).map(|s| s.parse().unwrap()).unwrap_or(0.0);
    let mut sim = DigitSim::new(&SceneSpec::new(Scenario::open_floor()), WalkParams::default()).unwrap();
    let mut run = WalkRun::new(WalkCommand { speed, turn_per_step: turn }, steps);
    run.record = true;
    if push != 0.0 { run.push = Some(([0.0, push, 0.0], 4.0, 0.1)); }
    let mut r = walk(&mut sim, &run).unwrap();
    for s in r.trajectory.iter().step_by(4) {
        let e = &s.state;
        println!("t {:.2} com [{:.3} {:.3} {:.3}] v [{:.2} {:.2}] yaw {:.2} st {:?} tgt [{:.3} {:.3}] sf [{:.3} {:.3}]", e.time, e.com[0], e.com[1], e.com[2], e.com_vel[0], e.com_vel[1], e.yaw, e.stance, s.target[0], s.target[1], e.stance_foot_pos[0], e.stance_foot_pos[1]);
    }
    r.trajectory.clear();
    println!("{}", serde_json::to_string_pretty(&r).unwrap());
}
#[allow(dead_code)]
fn durations() {}
