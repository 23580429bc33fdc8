//! The step-to-step LIP foot-placement law used by `lipmpc walk`: predict the CoM state at the
//! end of the current step and place the next foot so that, one step later, the CoM reaches the
//! periodic gait's boundary velocity (sagittal speed and lateral sway) in the new heading frame.
use super::estimator::EstimatedState;

/// Longest forward or backward step from the stance foot (m).
pub const MAX_STRIDE: f64 = 0.5;
/// Narrowest and widest sideways placement from the stance foot (m).
pub const MIN_WIDTH: f64 = 0.14;
/// Widest sideways placement from the stance foot (m).
pub const MAX_WIDTH: f64 = 0.7;

/// Gait parameters of the LIP.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lip {
    /// CoM height H (m).
    pub height: f64,
    /// Step time T (s).
    pub step_time: f64,
    /// Gravitational acceleration g (m/s²).
    pub gravity: f64,
    /// Lateral foot spacing (m), ankle to ankle.
    pub width: f64,
}

impl Lip {
    /// Natural frequency of the LIP, sqrt(g / H) (1/s).
    pub fn omega(&self) -> f64 {
        (self.gravity / self.height).sqrt()
    }

    /// CoM state relative to the stance foot after time `t` of LIP motion.
    pub fn propagate(&self, x: f64, v: f64, t: f64) -> (f64, f64) {
        let w = self.omega();
        let (c, s) = ((w * t).cosh(), (w * t).sinh());
        (x * c + v / w * s, x * w * s + v * c)
    }

    /// Landing point for the swing foot of the current step so that the next step (on that foot)
    /// ends at the periodic gait of forward speed `speed` in the heading `heading_next`.
    pub fn landing(&self, est: &EstimatedState, speed: f64, heading_next: f64) -> [f64; 2] {
        let w = self.omega();
        let t_left = (self.step_time - est.time_in_step).max(0.0);
        let p = est.stance_foot_pos;
        let (x_end, vx_end) = self.propagate(est.com[0] - p[0], est.com_vel[0], t_left);
        let (y_end, vy_end) = self.propagate(est.com[1] - p[1], est.com_vel[1], t_left);
        let com_end = [p[0] + x_end, p[1] + y_end];
        // Velocity at the end of the step in the next heading frame.
        let (c, s) = (heading_next.cos(), heading_next.sin());
        let v_fwd = c * vx_end + s * vy_end;
        let v_lat = -s * vx_end + c * vy_end;
        let wt = w * self.step_time;
        let half = wt / 2.0;
        // Periodic boundary velocities of the next step.
        let stride = speed * self.step_time;
        let v_fwd_target = stride / 2.0 * w / half.tanh();
        let next_stance = est.stance.other();
        let b = self.width / 2.0;
        let v_lat_target = -next_stance.sign() * b * w * half.tanh();
        let rel = |v_target: f64, v: f64| (v_target - v * wt.cosh()) / (w * wt.sinh());
        let fwd = -rel(v_fwd_target, v_fwd);
        let mut lat = -rel(v_lat_target, v_lat);
        // Keep the feet from crossing: at least 0.05 m out from the CoM on the swing side.
        let sigma = next_stance.sign();
        if sigma * lat < 0.05 {
            lat = sigma * 0.05;
        }
        let landing = [com_end[0] + c * fwd - s * lat, com_end[1] + s * fwd + c * lat];
        self.reachable(landing, p, heading_next, sigma)
    }

    /// Clamps a landing point to what the leg can reach from the stance foot `p`, in the
    /// heading frame: forward within ±MAX_STRIDE, sideways on the swing side between MIN_WIDTH
    /// and MAX_WIDTH (sigma is +1 when the left foot swings).
    pub fn reachable(&self, landing: [f64; 2], p: [f64; 3], heading: f64, sigma: f64) -> [f64; 2] {
        let (c, s) = (heading.cos(), heading.sin());
        let (dx, dy) = (landing[0] - p[0], landing[1] - p[1]);
        let fwd = (c * dx + s * dy).clamp(-MAX_STRIDE, MAX_STRIDE);
        let lat = sigma * (sigma * (-s * dx + c * dy)).clamp(MIN_WIDTH, MAX_WIDTH);
        [p[0] + c * fwd - s * lat, p[1] + s * fwd + c * lat]
    }
}

/// A walking command of `lipmpc walk`: forward speed and turn rate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WalkCommand {
    /// Forward speed along the heading (m/s).
    pub speed: f64,
    /// Heading change per step (rad).
    pub turn_per_step: f64,
}


/// A `walk` run: the command, how long, how often the foot-placement law re-plans, and an
/// optional lateral push (the only external force ever applied).
#[derive(Debug, Clone, PartialEq)]
pub struct WalkRun {
    /// Speed and turn rate to walk at.
    pub command: WalkCommand,
    /// Number of steps to walk (touchdowns).
    pub steps: usize,
    /// Time over which the speed ramps up from zero (s).
    pub speed_ramp: f64,
    /// Re-planning rate of the landing point (Hz); 20 like the MPC planner.
    pub plan_rate: f64,
    /// Optional push: world-frame force (N), start time and duration (s).
    pub push: Option<([f64; 3], f64, f64)>,
    /// Standing time before the first step is commanded (s).
    pub stand_time: f64,
    /// Record a trajectory sample at every re-plan.
    pub record: bool,
    /// Turn only on steps `from..from + count` (1-based step numbers), at full rate; `None`
    /// turns on every step, ramped with the speed.
    pub turn_steps: Option<(usize, usize)>,
    /// Stop once the CoM has travelled this far in the plane (m), if sooner than `steps`.
    pub stop_distance: Option<f64>,
}

impl WalkRun {
    /// A run of `steps` steps at `command`: 2 s speed ramp, 20 Hz re-planning, 0.5 s of standing,
    /// no push, no recording, turning on every step, no distance stop.
    pub fn new(command: WalkCommand, steps: usize) -> WalkRun {
        WalkRun { command, steps, speed_ramp: 2.0, plan_rate: 20.0, push: None, stand_time: 0.5, record: false, turn_steps: None, stop_distance: None }
    }
}

/// One trajectory sample for plotting.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Sample {
    /// Estimated state at the re-plan.
    pub state: EstimatedState,
    /// Landing point commanded at the re-plan, world frame (m).
    pub target: [f64; 2],
    /// Sole centre of the left foot, world frame (m).
    pub left_foot: [f64; 3],
    /// Sole centre of the right foot, world frame (m).
    pub right_foot: [f64; 3],
}

/// What a `walk` run measured.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct WalkReport {
    /// Steps completed (touchdowns).
    pub steps: usize,
    /// Whether the robot fell.
    pub fell: bool,
    /// Simulation time of the fall (s), `None` without a fall.
    pub fall_time: Option<f64>,
    /// Simulated duration of the run, standing included (s).
    pub sim_time: f64,
    /// Wall-clock duration of the run (s).
    pub wall_time: f64,
    /// Simulated seconds per wall-clock second.
    pub real_time_factor: f64,
    /// CPU time of the simulating thread (s), where the OS reports it (Linux); on a shared
    /// machine this is the fairer speed measure.
    pub cpu_time: Option<f64>,
    /// Simulated seconds per CPU second of the simulating thread.
    pub real_time_factor_cpu: Option<f64>,
    /// RMS over touchdowns of |landing - commanded landing| (m).
    pub landing_rms: f64,
    /// Max over touchdowns of |landing - commanded landing| (m).
    pub landing_max: f64,
    /// RMS and max of |CoM height - H| from the first step on (m).
    pub com_height_rms: f64,
    /// Max of |CoM height - H| from the first step on (m).
    pub com_height_max: f64,
    /// Final CoM position and torso yaw.
    pub final_com: [f64; 3],
    /// Final torso yaw (rad).
    pub final_yaw: f64,
    /// Distance travelled by the CoM in the plane (m).
    pub distance: f64,
    /// Number of times a robot geom started touching an obstacle (`SimEvent::ObstacleContact`).
    pub obstacle_contacts: usize,
    /// Control ticks whose planned stance wrench left the sole or the friction cone.
    pub support_violations: usize,
    /// Control ticks with a joint torque clipped to its limit.
    pub torque_saturations: usize,
    /// Largest stance-foot slip over one step (m).
    pub max_stance_slip: f64,
    /// Touchdowns that came after T (the foot was still in the air at T).
    pub late_touchdowns: usize,
    /// Samples taken at every re-plan when `WalkRun::record` is set; left out of the JSON when empty.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub trajectory: Vec<Sample>,
}

/// Walks `run.steps` footsteps placed by the LIP law and reports falls, landing errors, CoM
/// height errors and the real-time factor.
pub fn walk(sim: &mut super::DigitSim, run: &WalkRun) -> Result<WalkReport, super::SimError> {
    use super::SimEvent;
    let p = sim.params().clone();
    let lip = Lip { height: p.com_height, step_time: p.step_time, gravity: 9.81, width: p.stance_width };
    let dt_plan = 1.0 / run.plan_rate;
    let start = std::time::Instant::now();
    let cpu0 = thread_cpu_time();
    let t0 = sim.time();
    sim.step_for(run.stand_time)?;
    let com0 = sim.estimate().com;
    let mut heading = sim.estimate().yaw;
    let mut report = WalkReport::default();
    let (mut sq_land, mut sq_h, mut n_h) = (0.0, 0.0, 0usize);
    let walk_start = sim.time();
    let mut pushed = false;
    let mut target = [0.0; 2];
    let max_time = run.stand_time + p.shift_time + (run.steps as f64 + 2.0) * p.step_time + 1.0;
    let mut done = false;
    // Integral correction of the commanded speed from the CoM's measured progress per step,
    // absorbing the difference between the robot and the ideal LIP.
    let mut speed_bias = 0.0;
    let mut com_at_touchdown: Option<[f64; 3]> = None;
    while report.steps < run.steps && !done && sim.time() - t0 < max_time {
        let est = sim.estimate();
        let ramp = if run.speed_ramp > 0.0 { ((sim.time() - walk_start) / run.speed_ramp).min(1.0) } else { 1.0 };
        let speed = run.command.speed * ramp + speed_bias;
        let step_no = report.steps + 1;
        let turn = match run.turn_steps {
            None => run.command.turn_per_step * ramp,
            Some((from, count)) if step_no >= from && step_no < from + count => run.command.turn_per_step,
            Some(_) => 0.0,
        };
        target = lip.landing(&est, speed, heading + turn);
        sim.command_step(super::StepTarget { landing: target, heading_change: turn })?;
        if let Some((force, at, duration)) = run.push {
            if !pushed && sim.time() - walk_start >= at {
                sim.push(force, duration);
                pushed = true;
            }
        }
        if run.record {
            report.trajectory.push(Sample {
                state: est,
                target,
                left_foot: sim.foot_pos(super::Side::Left),
                right_foot: sim.foot_pos(super::Side::Right),
            });
        }
        // Advance in 1 ms ticks up to the next re-plan, sampling the CoM height each tick.
        let ticks = (dt_plan / 0.001).round() as usize;
        for _ in 0..ticks {
            sim.step_for(0.001)?;
            let e = sim.estimate();
            if e.stepping {
                let err = e.com[2] - p.com_height;
                sq_h += err * err;
                n_h += 1;
                report.com_height_max = report.com_height_max.max(err.abs());
            }
            for ev in sim.take_events() {
                match ev {
                    SimEvent::Touchdown { error, duration, .. } => {
                        report.steps += 1;
                        if duration > p.step_time + 0.0015 {
                            report.late_touchdowns += 1;
                        }
                        let c = sim.estimate().com;
                        if let Some(prev) = com_at_touchdown {
                            if ramp >= 1.0 {
                                let (hc, hs) = (heading.cos(), heading.sin());
                                let v_step = ((c[0] - prev[0]) * hc + (c[1] - prev[1]) * hs) / p.step_time;
                                speed_bias = (speed_bias + 0.5 * (run.command.speed - v_step)).clamp(-0.2, 0.2);
                            }
                        }
                        com_at_touchdown = Some(c);
                        sq_land += error * error;
                        report.landing_max = report.landing_max.max(error);
                        heading += turn;
                    }
                    SimEvent::Fall { time, .. } => {
                        report.fell = true;
                        report.fall_time = Some(time);
                    }
                    SimEvent::ObstacleContact { .. } => report.obstacle_contacts += 1,
                }
            }
            let c = sim.estimate().com;
            let travelled = ((c[0] - com0[0]).powi(2) + (c[1] - com0[1]).powi(2)).sqrt();
            if run.stop_distance.is_some_and(|d| travelled >= d) {
                done = true;
            }
            if report.fell || report.steps >= run.steps || done {
                break;
            }
        }
        if report.fell {
            break;
        }
    }
    let _ = target;
    report.sim_time = sim.time() - t0;
    report.wall_time = start.elapsed().as_secs_f64();
    report.real_time_factor = report.sim_time / report.wall_time.max(1e-9);
    if let (Some(a), Some(b)) = (cpu0, thread_cpu_time()) {
        report.cpu_time = Some(b - a);
        report.real_time_factor_cpu = Some(report.sim_time / (b - a).max(1e-9));
    }
    report.landing_rms = if report.steps > 0 { (sq_land / report.steps as f64).sqrt() } else { 0.0 };
    report.com_height_rms = if n_h > 0 { (sq_h / n_h as f64).sqrt() } else { 0.0 };
    report.support_violations = sim.support_violations();
    report.max_stance_slip = sim.max_stance_slip();
    report.torque_saturations = sim.saturated_ticks();
    let e = sim.estimate();
    report.final_com = e.com;
    report.final_yaw = e.yaw;
    report.distance = ((e.com[0] - com0[0]).powi(2) + (e.com[1] - com0[1]).powi(2)).sqrt();
    Ok(report)
}

/// CPU time consumed by the calling thread (s), from `/proc/thread-self/schedstat` (Linux).
pub fn thread_cpu_time() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = text.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}
