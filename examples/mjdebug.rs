use lipmpc::sim::mujoco::*;
fn main() {
    let mode = std::env::args().nth(1).unwrap_or("stand".into());
    let mut sim = DigitSim::new(&SceneSpec::new(Scenario::open_floor()), WalkParams::default()).unwrap();
    let e = sim.estimate();
    println!("init com {:?} L {:?} R {:?}", e.com, sim.foot_pos(Side::Left), sim.foot_pos(Side::Right));
    let t0 = std::time::Instant::now();
    for k in 0..60 {
        if mode == "inplace" && k >= 4 {
            let e = sim.estimate();
            let sw = e.stance.other();
            let ps = e.stance_foot_pos;
            let tgt = [ps[0], ps[1] + sw.sign() * 0.27];
            sim.command_step(StepTarget { landing: tgt, heading_change: 0.0 }).unwrap();
        }
        sim.step_for(0.05).unwrap();
        let e = sim.estimate();
        println!("t {:.2} com [{:.3} {:.3} {:.3}] v [{:.2} {:.2} {:.2}] yaw {:.3} st {:?} {:.2} contact {:?} tau {:?}", e.time, e.com[0], e.com[1], e.com[2], e.com_vel[0], e.com_vel[1], e.com_vel[2], e.yaw, e.stance, e.time_in_step, e.foot_contact, sim.last_torques().iter().map(|t| t.round()).collect::<Vec<_>>());
        for ev in sim.take_events() { println!("  {ev:?}"); }
        if sim.fallen() { break; }
    }
    println!("wall {:?} sim {:.2}", t0.elapsed(), sim.time());
}
