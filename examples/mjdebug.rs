//! Scratch: per-millisecond trace of a pushed walk (not part of the test suite).
use lipmpc::sim::mujoco::gait::*;
use lipmpc::sim::mujoco::*;
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let push: f64 = a.get(1).map(|s| s.parse().unwrap()).unwrap_or(-100.0);
    let (t_from, t_to): (f64, f64) = (a.get(2).map(|s| s.parse().unwrap()).unwrap_or(5.15), a.get(3).map(|s| s.parse().unwrap()).unwrap_or(5.35));
    let mut sim = DigitSim::new(&SceneSpec::new(Scenario::open_floor()), WalkParams::default()).unwrap();
    let lip = Lip { height: 1.0, step_time: 0.4, gravity: 9.81, width: 0.27 };
    sim.step_for(0.5).unwrap();
    let mut heading = 0.0;
    let mut k = 0usize;
    let mut turn = 0.0;
    while sim.time() < t_to {
        if k % 50 == 0 {
            let e = sim.estimate();
            let ramp = ((sim.time() - 0.5) / 2.0).min(1.0);
            let tgt = lip.landing(&e, 0.5 * ramp, heading + turn);
            sim.command_step(StepTarget { landing: tgt, heading_change: 0.0 }).unwrap();
            turn = 0.0;
        }
        if k == 4000 { sim.push([0.0, push, 0.0], 0.1); }
        sim.step_for(0.001).unwrap();
        k += 1;
        for ev in sim.take_events() { println!("{ev:?}"); if let SimEvent::Touchdown{..} = ev { heading += 0.0; } }
        let t = sim.time();
        if t >= t_from && k % 5 == 0 {
            let e = sim.estimate();
            let l = sim.foot_pos(Side::Left);
            let r = sim.foot_pos(Side::Right);
            println!("t {t:.3} st {:?} ts {:.3} L [{:.4} {:.4} {:.4}] R [{:.4} {:.4} {:.4}] contact {:?} tau {:?}", e.stance, e.time_in_step, l[0], l[1], l[2], r[0], r[1], r[2], e.foot_contact, sim.last_torques().iter().map(|x| x.round() as i64).collect::<Vec<_>>());
        }
    }
}
