//! `lipmpc walk`: the MuJoCo Digit-class robot follows footsteps from the LIP foot-placement
//! law (straight, curved, in place) and reports falls, landing errors and the real-time factor.
use lipmpc::sim::mujoco::gait::{walk, WalkCommand, WalkRun};
use lipmpc::sim::mujoco::{DigitSim, Scenario, SceneSpec, WalkParams};
use crate::cli::{exit_usage_error, warn_unknown};
use std::io::Write;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct WalkArgs {
    /// Forward speed (m/s); 0 steps in place.
    #[arg(long, default_value_t = 0.5, allow_negative_numbers = true)]
    pub speed: f64,
    /// Heading change per step (degrees); non-zero walks a curve.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub turn: f64,
    /// Number of steps.
    #[arg(long, default_value_t = 30)]
    pub steps: usize,
    /// Stop after the CoM has travelled this far (m).
    #[arg(long)]
    pub distance: Option<f64>,
    /// Scenario JSON for the scene (floor and obstacles, start pose); default an open floor.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Lateral push on the torso (N, +y of the world), applied for 0.1 s.
    #[arg(long, allow_negative_numbers = true)]
    pub push: Option<f64>,
    /// Time after walking starts at which the push is applied (s).
    #[arg(long, default_value_t = 4.0)]
    pub push_at: f64,
    /// Write the trajectory (20 Hz samples): CSV if the name ends in .csv, JSON otherwise.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write the scene's MJCF (floor, obstacles, robot) to this file, e.g. for a MuJoCo viewer.
    #[arg(long)]
    pub mjcf: Option<PathBuf>,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: WalkArgs) -> Result<(), String> {
    if !args.speed.is_finite() || args.speed.abs() > 1.0 {
        exit_usage_error(&format!("--speed {} must be within -1..1 m/s", args.speed));
    }
    if !args.turn.is_finite() || args.turn.abs() > 30.0 {
        exit_usage_error(&format!("--turn {} must be within -30..30 degrees per step", args.turn));
    }
    let scenario = match &args.scenario {
        // a refused scenario file exits with code 2, as for `solve` and `navigate`
        Some(p) => {
            let (scenario, unknown) = lipmpc::scenario::Scenario::read(p).unwrap_or_else(|e| exit_usage_error(&e.to_string()));
            warn_unknown(&p.display().to_string(), &unknown);
            if !scenario.appear.is_empty() {
                // the scene is built once: obstacles that appear during a run are `navigate`'s
                eprintln!("lipmpc: warning: {}: `appear` ignored (walk builds the scene from `obstacles` only)", p.display());
            }
            Scenario::from(&scenario)
        }
        None => Scenario::open_floor(),
    };
    let scene = SceneSpec::new(scenario);
    if let Some(path) = &args.mjcf {
        std::fs::write(path, scene.to_mjcf()).map_err(|e| format!("--mjcf {}: {e}", path.display()))?;
    }
    let mut sim = DigitSim::new(&scene, WalkParams::default()).map_err(|e| e.0)?;
    let mut run = WalkRun::new(WalkCommand { speed: args.speed, turn_per_step: args.turn.to_radians() }, args.steps);
    run.stop_distance = args.distance;
    run.record = args.out.is_some();
    if let Some(f) = args.push {
        if !f.is_finite() {
            exit_usage_error("--push must be finite");
        }
        run.push = Some(([0.0, f, 0.0], args.push_at, 0.1));
    }
    let mut report = walk(&mut sim, &run).map_err(|e| e.0)?;
    if let Some(path) = &args.out {
        write_trajectory(path, &report).map_err(|e| format!("--out {}: {e}", path.display()))?;
    }
    report.trajectory.clear();
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?);
    } else {
        println!(
            "steps {}  fell {}  sim {:.1} s  wall {:.2} s  real-time factor {:.1} (per CPU second of the simulating thread: {})\nlanding error RMS {:.4} m (max {:.4})  stance slip max {:.4} m  CoM height error RMS {:.4} m (max {:.4})\ndistance {:.2} m  final CoM [{:.3}, {:.3}, {:.3}]  final yaw {:.3} rad  obstacle contacts {}  support violations {} ticks  late touchdowns {}  torque-clipped ticks {}",
            report.steps,
            report.fell,
            report.sim_time,
            report.wall_time,
            report.real_time_factor,
            report.real_time_factor_cpu.map_or("n/a".to_string(), |f| format!("{f:.1}")),
            report.landing_rms,
            report.landing_max,
            report.max_stance_slip,
            report.com_height_rms,
            report.com_height_max,
            report.distance,
            report.final_com[0],
            report.final_com[1],
            report.final_com[2],
            report.final_yaw,
            report.obstacle_contacts,
            report.support_violations,
            report.late_touchdowns,
            report.torque_saturations
        );
    }
    if report.fell {
        return Err(format!("the robot fell at t = {:.2} s", report.fall_time.unwrap_or(f64::NAN)));
    }
    Ok(())
}

fn write_trajectory(path: &std::path::Path, report: &lipmpc::sim::mujoco::gait::WalkReport) -> std::io::Result<()> {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
    if path.extension().is_some_and(|e| e == "csv") {
        writeln!(f, "t,com_x,com_y,com_z,vel_x,vel_y,vel_z,yaw,stance,stance_x,stance_y,target_x,target_y,left_x,left_y,left_z,right_x,right_y,right_z")?;
        for s in &report.trajectory {
            let e = &s.state;
            writeln!(
                f,
                "{:.3},{:.5},{:.5},{:.5},{:.4},{:.4},{:.4},{:.4},{},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5}",
                e.time, e.com[0], e.com[1], e.com[2], e.com_vel[0], e.com_vel[1], e.com_vel[2], e.yaw,
                e.stance.name(), e.stance_foot_pos[0], e.stance_foot_pos[1], s.target[0], s.target[1],
                s.left_foot[0], s.left_foot[1], s.left_foot[2], s.right_foot[0], s.right_foot[1], s.right_foot[2]
            )?;
        }
    } else {
        serde_json::to_writer(&mut f, &report.trajectory)?;
    }
    f.flush()
}
