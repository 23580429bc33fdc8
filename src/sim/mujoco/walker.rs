//! `DigitSim`: the simulated robot with its 1 kHz controller, driven by footstep commands.
//!
//! Phases: standing in double support; a weight shift onto the first stance foot (the right)
//! once the first step is commanded; then single-support steps of time T, the swing foot
//! following a smooth lifted trajectory to the latest commanded landing point (a 20 Hz planner
//! may move it mid-step). Only joint torques act on the robot, except in an explicit push.
use super::controller::{self, cop_inside, in_cone, Foot, Task, Weights, NBASE};
use super::pose::pose_standing;
use super::swing::{lift, min_jerk, quintic_step, rot_error, rot_z, wrap};
use super::digit::{self, Side};
use super::estimator::{tilt_of, yaw_of, yaw_of_quat, EstimatedState};
use super::model::{MjError, Model, ObjKind, Simulation};
use super::scene::SceneSpec;

/// Failure to build or run the simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct SimError(pub String);

impl std::fmt::Display for SimError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for SimError {}
impl From<MjError> for SimError {
    fn from(e: MjError) -> Self {
        SimError(e.0)
    }
}

/// Walking parameters: the LIP's H and T plus controller gains.
#[derive(Debug, Clone)]
pub struct WalkParams {
    /// CoM height H held by the controller (m).
    pub com_height: f64,
    /// Step time T (s).
    pub step_time: f64,
    /// Swing foot apex above the floor (m).
    pub swing_height: f64,
    /// Ankle-to-ankle width of the standing pose (m).
    pub stance_width: f64,
    /// Duration of the weight shift before the first step (s).
    pub shift_time: f64,
    /// Lateral CoM offset toward the first stance foot reached by the weight shift (m).
    pub shift_offset: f64,
    /// Proportional gain of the CoM height task (1/s²); the horizontal CoM task does not use it.
    pub kp_com: f64,
    /// Derivative gain of the CoM height task (1/s).
    pub kd_com: f64,
    /// Proportional gain of the torso orientation task: upright at the reference yaw (1/s²).
    pub kp_torso: f64,
    /// Derivative gain of the torso orientation task, on the torso angular velocity (1/s).
    pub kd_torso: f64,
    /// Proportional gain of the swing foot pose task, position and orientation (1/s²).
    pub kp_swing: f64,
    /// Derivative gain of the swing foot pose task, linear and angular velocity (1/s).
    pub kd_swing: f64,
    /// Weight of the LIP-consistent horizontal CoM task in single support.
    pub lip_weight: f64,
    /// Regularisation weights of the inverse-dynamics solve; a tick that re-solves because a sole
    /// would roll or twist, or a torque is over its limit, multiplies the moment weights by 100.
    pub weights: Weights,
}

impl Default for WalkParams {
    fn default() -> Self {
        WalkParams {
            com_height: 1.0,
            step_time: 0.4,
            swing_height: 0.08,
            stance_width: 0.27,
            shift_time: 0.8,
            shift_offset: 0.064,
            kp_com: 100.0,
            kd_com: 20.0,
            kp_torso: 300.0,
            kd_torso: 35.0,
            kp_swing: 600.0,
            kd_swing: 50.0,
            lip_weight: 10.0,
            weights: Weights::default(),
        }
    }
}

/// A footstep command for the current swing: where the sole centre lands and how much the
/// heading turns over the step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepTarget {
    /// Landing point of the swing sole centre, world frame (m).
    pub landing: [f64; 2],
    /// Heading turn over the step (rad), at most 0.8 in magnitude; the swing foot ends at the
    /// step's start heading plus this, the torso turns by it over the step.
    pub heading_change: f64,
}

/// Things that happened during `step_for`.
#[derive(Debug, Clone, PartialEq)]
pub enum SimEvent {
    /// The swing foot touched down and became the stance foot.
    /// `duration` is the swing's length (T, or up to 50 ms more for a late foot).
    Touchdown {
        /// Simulation time of the touchdown (s).
        time: f64,
        /// Number of completed steps including this one (1 for the first).
        step: usize,
        /// The foot that landed (the former swing foot).
        foot: Side,
        /// Where its sole centre landed, world frame (m).
        landing: [f64; 2],
        /// The commanded landing point of the swing, world frame (m).
        target: [f64; 2],
        /// Horizontal distance between `landing` and `target` (m).
        error: f64,
        /// Length of the swing (s).
        duration: f64,
    },
    /// Pelvis (torso body origin) below 0.6 m or torso tilted over 45 degrees; the run is over.
    Fall {
        /// Simulation time of the fall (s).
        time: f64,
        /// Height of the torso body origin, world z (m).
        torso_height: f64,
        /// Tilt of the torso from vertical (rad).
        tilt: f64,
    },
    /// A robot geom started touching an obstacle.
    ObstacleContact {
        /// Simulation time of the contact (s).
        time: f64,
        /// Index of the obstacle in the scenario's obstacle list.
        obstacle: usize,
    },
}

#[derive(Debug, Clone)]
enum Phase {
    Stand,
    Shift { t: f64, from: [f64; 2] },
    Single(Swing),
}

#[derive(Debug, Clone)]
struct Swing {
    stance: Side,
    t: f64,
    target: StepTarget,
    heading_start: f64,
    yaw_start: f64,
    z_start: f64,
    /// Horizontal reference state: position, velocity, acceleration per axis.
    ref_xy: [[f64; 3]; 2],
}

/// Final part of a swing during which new landing commands are ignored (s).
pub const COMMIT_TIME: f64 = 0.08;
/// The swing reference ends this far below the floor so the sole is loaded by T (m).
const LANDING_DEPTH: f64 = 0.006;
/// Longest extension of a swing whose foot has not touched the floor at T (s).
const LATE_TOUCHDOWN: f64 = 0.05;
/// Descent speed of a late swing foot (m/s).
const LATE_DESCENT: f64 = 0.3;

/// Index of a side in [left, right] arrays.
fn ix(s: Side) -> usize {
    match s {
        Side::Left => 0,
        Side::Right => 1,
    }
}

/// Jacobians of the current tick and of the previous one (for `Jdot qd`).
struct Jacs {
    com: Vec<f64>,
    torso: Vec<f64>,
    feet: [Vec<f64>; 2],
}

impl Jacs {
    fn new(nv: usize) -> Jacs {
        Jacs { com: vec![0.0; 3 * nv], torso: vec![0.0; 3 * nv], feet: [vec![0.0; 6 * nv], vec![0.0; 6 * nv]] }
    }
}

/// Robot simulation with the walking controller.
pub struct DigitSim {
    sim: Simulation,
    params: WalkParams,
    nv: usize,
    dt: f64,
    torso: usize,
    soles: [usize; 2],
    imu_quat: usize,
    foot_geoms: [usize; 2],
    robot_geoms: Vec<bool>,
    obstacle_of_geom: Vec<Option<usize>>,
    limits: Vec<f64>,
    mass: Vec<f64>,
    jac: Jacs,
    jac_prev: Option<Jacs>,
    phase: Phase,
    heading: f64,
    /// Stance sole position when the current step began (for slip measurement).
    stance_hold: [f64; 2],
    steps: usize,
    next_command: Option<StepTarget>,
    events: Vec<SimEvent>,
    /// Ticks since each obstacle was last touched (contact events restart after 50 free ticks).
    touching: Vec<usize>,
    fallen: bool,
    foot_force: [f64; 2],
    com_vel: [f64; 3],
    push: Option<([f64; 3], f64)>,
    last_tau: Vec<f64>,
    support_violations: usize,
    /// Floor friction coefficient, for the friction-cone check.
    friction: f64,
    max_slip: f64,
    saturated_ticks: usize,
}

impl DigitSim {
    /// Builds the scene, places the robot standing at the scenario's start with its CoM at H,
    /// and settles nothing: the first `step_for` runs the controller from rest.
    pub fn new(scene: &SceneSpec, params: WalkParams) -> Result<DigitSim, SimError> {
        if !(params.com_height > 0.7 && params.com_height < 1.1) {
            return Err(SimError(format!("params.com_height {} outside 0.7..1.1 m", params.com_height)));
        }
        if !(params.step_time >= 0.2 && params.step_time <= 1.5) {
            return Err(SimError(format!("params.step_time {} outside 0.2..1.5 s", params.step_time)));
        }
        let model = Model::from_xml_str(&scene.to_mjcf())?;
        let torso = model.id(ObjKind::Body, digit::TORSO)?;
        let soles = [
            model.id(ObjKind::Site, &digit::sole_site(Side::Left))?,
            model.id(ObjKind::Site, &digit::sole_site(Side::Right))?,
        ];
        let imu_quat = model.id(ObjKind::Sensor, digit::IMU_QUAT)?;
        let foot_geoms = [model.id(ObjKind::Geom, "left_foot_g")?, model.id(ObjKind::Geom, "right_foot_g")?];
        let robot_geoms = (0..model.ngeom()).map(|g| model.body_root(model.geom_body(g)) == torso).collect();
        let mut obstacle_of_geom = vec![None; model.ngeom()];
        for i in 0..scene.scenario.obstacles.len() {
            obstacle_of_geom[model.id(ObjKind::Geom, &format!("obstacle_{i}"))?] = Some(i);
        }
        let nv = model.nv();
        let mut limits = Vec::new();
        for a in 0..model.nu() {
            let dof = model.jnt_dofadr(model.actuator_joint(a));
            if dof != NBASE + a {
                return Err(SimError(format!("actuator {a} drives dof {dof}; expected the leg dofs in order")));
            }
            limits.push(model.actuator_ctrlrange(a)[1]);
        }
        let dt = model.timestep();
        let nobs = scene.scenario.obstacles.len();
        let mut sim = Simulation::new(model)?;
        let start = &scene.scenario.start;
        pose_standing(&mut sim, &params, torso, soles, start.position, start.heading)?;
        let stance_hold = [0.0, 0.0];
        Ok(DigitSim {
            sim,
            params,
            nv,
            dt,
            torso,
            soles,
            imu_quat,
            foot_geoms,
            robot_geoms,
            obstacle_of_geom,
            limits,
            mass: vec![0.0; nv * nv],
            jac: Jacs::new(nv),
            jac_prev: None,
            phase: Phase::Stand,
            heading: start.heading,
            stance_hold,
            steps: 0,
            next_command: None,
            events: Vec::new(),
            touching: vec![usize::MAX; nobs],
            fallen: false,
            foot_force: [0.0; 2],
            com_vel: [0.0; 3],
            push: None,
            last_tau: vec![0.0; 12],
            support_violations: 0,
            friction: scene.floor_friction,
            max_slip: 0.0,
            saturated_ticks: 0,
        })
    }

    /// The walking parameters the simulation was built with.
    pub fn params(&self) -> &WalkParams {
        &self.params
    }
    /// Simulation time (s).
    pub fn time(&self) -> f64 {
        self.sim.time()
    }
    /// Whether a fall has been detected; `step_for` then no longer advances.
    pub fn fallen(&self) -> bool {
        self.fallen
    }
    /// Number of completed steps (touchdowns).
    pub fn steps(&self) -> usize {
        self.steps
    }
    /// The underlying MuJoCo simulation (read access, e.g. for logging).
    pub fn simulation(&self) -> &Simulation {
        &self.sim
    }
    /// Torques sent at the last control tick (left leg then right leg).
    pub fn last_torques(&self) -> &[f64] {
        &self.last_tau
    }
    /// Control ticks whose solved stance wrench left the sole (centre of pressure) or the
    /// friction cone of the floor; MuJoCo's contact then differs from the plan.
    pub fn support_violations(&self) -> usize {
        self.support_violations
    }
    /// Control ticks at which some joint torque had to be clipped to its limit.
    pub fn saturated_ticks(&self) -> usize {
        self.saturated_ticks
    }
    /// Largest horizontal displacement of a stance sole over one completed step (m).
    pub fn max_stance_slip(&self) -> f64 {
        self.max_slip
    }
    /// Sole centre of a foot.
    pub fn foot_pos(&self, side: Side) -> [f64; 3] {
        self.sim.site_xpos(self.soles[ix(side)])
    }

    /// Events since the last call.
    pub fn take_events(&mut self) -> Vec<SimEvent> {
        std::mem::take(&mut self.events)
    }

    /// Sets the target of the current swing (ignored in its last `COMMIT_TIME`). While standing, the first command starts the
    /// weight shift onto the right foot and becomes the first (left) swing's target.
    pub fn command_step(&mut self, target: StepTarget) -> Result<(), SimError> {
        if !(target.landing.iter().all(|v| v.is_finite()) && target.heading_change.is_finite()) {
            return Err(SimError("command_step: landing and heading_change must be finite".into()));
        }
        if target.heading_change.abs() > 0.8 {
            return Err(SimError(format!("command_step: heading_change {} exceeds 0.8 rad", target.heading_change)));
        }
        match &mut self.phase {
            Phase::Stand => {
                let c = self.sim.subtree_com(self.torso);
                self.phase = Phase::Shift { t: 0.0, from: [c[0], c[1]] };
                self.next_command = Some(target);
            }
            Phase::Shift { .. } => self.next_command = Some(target),
            // In the last COMMIT_TIME of a swing the landing point is frozen: the foot is coming
            // down and a late move could not be followed smoothly.
            Phase::Single(sw) if sw.t >= self.params.step_time - COMMIT_TIME => {}
            Phase::Single(sw) => {
                sw.target = target;
            }
        }
        Ok(())
    }

    /// Applies an external force (world frame, N) at the torso CoM for `duration` seconds:
    /// the explicit push test, the only external force this simulation ever applies.
    pub fn push(&mut self, force: [f64; 3], duration: f64) {
        self.push = Some((force, self.sim.time() + duration));
    }

    /// What the robot knows about itself.
    pub fn estimate(&self) -> EstimatedState {
        let (stance, t, stepping) = match &self.phase {
            Phase::Single(sw) => (sw.stance, sw.t, true),
            _ => (Side::Right, 0.0, false),
        };
        EstimatedState {
            time: self.sim.time(),
            com: self.sim.subtree_com(self.torso),
            com_vel: self.com_vel,
            yaw: yaw_of_quat(self.sim.sensor(self.imu_quat)),
            stance,
            stance_foot_pos: self.sim.site_xpos(self.soles[ix(stance)]),
            time_in_step: t,
            foot_contact: [self.foot_force[0] > 30.0, self.foot_force[1] > 30.0],
            stepping,
        }
    }

    /// Advances the physics by `duration` (rounded to whole 1 ms ticks), running the controller
    /// every tick. Stops early at a fall.
    pub fn step_for(&mut self, duration: f64) -> Result<(), SimError> {
        let ticks = (duration / self.dt).round() as usize;
        for _ in 0..ticks {
            if self.fallen {
                break;
            }
            self.tick()?;
        }
        Ok(())
    }

    fn tick(&mut self) -> Result<(), SimError> {
        self.sim.step1();
        let tau = self.control()?;
        if tau.iter().zip(&self.limits).any(|(t, l)| t.abs() > *l) {
            self.saturated_ticks += 1;
        }
        for (a, t) in tau.iter().enumerate() {
            self.sim.ctrl_mut()[a] = t.clamp(-self.limits[a], self.limits[a]);
        }
        self.last_tau.copy_from_slice(self.sim.ctrl());
        let torso = self.torso;
        let now = self.sim.time();
        let force = match self.push {
            Some((f, until)) if now < until => f,
            _ => [0.0; 3],
        };
        self.sim.xfrc_applied_mut()[6 * torso..6 * torso + 3].copy_from_slice(&force);
        self.sim.step2();
        self.after_step();
        Ok(())
    }

    /// Contact bookkeeping, fall detection and phase timing after a physics step.
    fn after_step(&mut self) {
        let now = self.sim.time();
        self.foot_force = [0.0; 2];
        let mut touching = vec![false; self.touching.len()];
        for i in 0..self.sim.ncon() {
            let c = self.sim.contact(i);
            for (g, other) in [(c.geom1, c.geom2), (c.geom2, c.geom1)] {
                if let Some(f) = self.foot_geoms.iter().position(|&fg| fg == g) {
                    self.foot_force[f] += self.sim.contact_force(i)[0];
                }
                if let Some(o) = self.obstacle_of_geom[g] {
                    if self.robot_geoms[other] {
                        touching[o] = true;
                    }
                }
            }
        }
        for (o, &t) in touching.iter().enumerate() {
            if t {
                if self.touching[o] > 50 {
                    self.events.push(SimEvent::ObstacleContact { time: now, obstacle: o });
                }
                self.touching[o] = 0;
            } else {
                self.touching[o] = self.touching[o].saturating_add(1);
            }
        }
        let r = self.sim.body_xmat(self.torso);
        let z = self.sim.body_xpos(self.torso)[2];
        let tilt = tilt_of(&r);
        if z < 0.6 || tilt > std::f64::consts::FRAC_PI_4 {
            self.fallen = true;
            self.events.push(SimEvent::Fall { time: now, torso_height: z, tilt });
            return;
        }
        let dt = self.dt;
        let step_time = self.params.step_time;
        let shift_time = self.params.shift_time;
        match &mut self.phase {
            Phase::Stand => {}
            Phase::Shift { t, .. } => {
                *t += dt;
                if *t >= shift_time {
                    let target = self.next_command.take();
                    self.begin_step(Side::Right, target);
                }
            }
            Phase::Single(sw) => {
                sw.t += dt;
                // Touch down at T once the swing sole carries load; a late foot keeps descending
                // for at most LATE_TOUCHDOWN before the stance switches anyway.
                let swing_loaded = self.foot_force[ix(sw.stance.other())] > 0.0;
                if sw.t >= step_time - 0.5 * dt && (swing_loaded || sw.t >= step_time + LATE_TOUCHDOWN) {
                    let sw = sw.clone();
                    self.touchdown(&sw);
                }
            }
        }
    }

    fn touchdown(&mut self, sw: &Swing) {
        let swing = sw.stance.other();
        let ps = self.sim.site_xpos(self.soles[ix(sw.stance)]);
        let slip = (ps[0] - self.stance_hold[0]).hypot(ps[1] - self.stance_hold[1]);
        self.max_slip = self.max_slip.max(slip);
        let p = self.sim.site_xpos(self.soles[ix(swing)]);
        let target = sw.target.landing;
        let error = ((p[0] - target[0]).powi(2) + (p[1] - target[1]).powi(2)).sqrt();
        self.steps += 1;
        self.events.push(SimEvent::Touchdown {
            time: self.sim.time(),
            step: self.steps,
            foot: swing,
            landing: [p[0], p[1]],
            target,
            error,
            duration: sw.t,
        });
        self.heading = wrap(sw.heading_start + sw.target.heading_change);
        self.begin_step(swing, None);
    }

    /// Starts single support on `stance`; the swing target defaults to stepping in place.
    fn begin_step(&mut self, stance: Side, target: Option<StepTarget>) {
        let swing = stance.other();
        let ps = self.sim.site_xpos(self.soles[ix(stance)]);
        let pw = self.sim.site_xpos(self.soles[ix(swing)]);
        let (c, s) = (self.heading.cos(), self.heading.sin());
        let lat = swing.sign() * self.params.stance_width;
        let default = StepTarget { landing: [ps[0] - s * lat, ps[1] + c * lat], heading_change: 0.0 };
        self.stance_hold = [ps[0], ps[1]];
        self.phase = Phase::Single(Swing {
            stance,
            t: 0.0,
            target: target.unwrap_or(default),
            heading_start: self.heading,
            yaw_start: yaw_of(&self.sim.site_xmat(self.soles[ix(swing)])),
            z_start: pw[2],
            ref_xy: [[pw[0], 0.0, 0.0], [pw[1], 0.0, 0.0]],
        });
    }

    /// One control tick: references for the phase, then the inverse-dynamics solve.
    fn control(&mut self) -> Result<Vec<f64>, SimError> {
        let nv = self.nv;
        let p = self.params.clone();
        self.sim.mass_matrix(&mut self.mass);
        {
            let j = &mut self.jac;
            let mut scratch = vec![0.0; 3 * nv];
            self.sim.jac_subtree_com(self.torso, &mut j.com);
            self.sim.jac_body(self.torso, &mut scratch, &mut j.torso);
            for f in 0..2 {
                let (mut jp, mut jr) = (vec![0.0; 3 * nv], vec![0.0; 3 * nv]);
                self.sim.jac_site(self.soles[f], &mut jp, &mut jr);
                j.feet[f][..3 * nv].copy_from_slice(&jp);
                j.feet[f][3 * nv..].copy_from_slice(&jr);
            }
        }
        let qvel = self.sim.qvel().to_vec();
        let mul = |jm: &[f64], rows: usize| -> Vec<f64> {
            (0..rows).map(|r| (0..nv).map(|c| jm[r * nv + c] * qvel[c]).sum()).collect()
        };
        let jdqd = |cur: &[f64], prev: Option<&Vec<f64>>, rows: usize, dt: f64| -> Vec<f64> {
            match prev {
                None => vec![0.0; rows],
                Some(pj) => {
                    let d: Vec<f64> = cur.iter().zip(pj.iter()).map(|(a, b)| (a - b) / dt).collect();
                    (0..rows).map(|r| (0..nv).map(|c| d[r * nv + c] * qvel[c]).sum()).collect()
                }
            }
        };
        let prev = self.jac_prev.as_ref();
        let com_bias = jdqd(&self.jac.com, prev.map(|p| &p.com), 3, self.dt);
        let torso_bias = jdqd(&self.jac.torso, prev.map(|p| &p.torso), 3, self.dt);
        let feet_bias = [
            jdqd(&self.jac.feet[0], prev.map(|p| &p.feet[0]), 6, self.dt),
            jdqd(&self.jac.feet[1], prev.map(|p| &p.feet[1]), 6, self.dt),
        ];
        let com = self.sim.subtree_com(self.torso);
        let com_vel = mul(&self.jac.com, 3);
        self.com_vel = [com_vel[0], com_vel[1], com_vel[2]];
        let torso_w = mul(&self.jac.torso, 3);
        let feet_vel = [mul(&self.jac.feet[0], 6), mul(&self.jac.feet[1], 6)];

        // CoM task: height always; horizontally a PD to the support centre (or the weight-shift
        // goal) in double support, the LIP about the stance sole in single support.
        let mut com_acc = [0.0; 3];
        let mut com_w = [0.0, 0.0, 10.0];
        com_acc[2] = p.kp_com * (p.com_height - com[2]) - p.kd_com * com_vel[2];
        let (contact, yaw_ref, swing_ref) = match &mut self.phase {
            Phase::Stand | Phase::Shift { .. } => {
                let l = self.sim.site_xpos(self.soles[0]);
                let r = self.sim.site_xpos(self.soles[1]);
                let mid = [(l[0] + r[0]) / 2.0, (l[1] + r[1]) / 2.0];
                let mut target = mid;
                if let Phase::Shift { t, from } = &self.phase {
                    // Move toward the right foot by shift_offset with a minimum-jerk profile.
                    let (s, _, _) = min_jerk(*t / p.shift_time);
                    let dir = [r[0] - mid[0], r[1] - mid[1]];
                    let n = (dir[0] * dir[0] + dir[1] * dir[1]).sqrt().max(1e-9);
                    let goal = [mid[0] + dir[0] / n * p.shift_offset, mid[1] + dir[1] / n * p.shift_offset];
                    target = [from[0] + (goal[0] - from[0]) * s, from[1] + (goal[1] - from[1]) * s];
                }
                for k in 0..2 {
                    com_acc[k] = 60.0 * (target[k] - com[k]) - 16.0 * com_vel[k];
                    com_w[k] = 10.0;
                }
                ([true, true], self.heading, None)
            }
            Phase::Single(sw) => {
                let s = sw.t / p.step_time;
                let (m, md, mdd) = min_jerk(s);
                let swing = sw.stance.other();
                let tau = p.step_time - sw.t;
                let goal = sw.target.landing;
                for k in 0..2 {
                    sw.ref_xy[k] = quintic_step(sw.ref_xy[k], goal[k], tau, self.dt);
                }
                let (l, ld, ldd) = lift(s);
                let tt = p.step_time;
                let z_end = -LANDING_DEPTH;
                let late = (sw.t - tt).max(0.0);
                let z = sw.z_start + (z_end - sw.z_start) * m + p.swing_height * l - LATE_DESCENT * late;
                let zd = ((z_end - sw.z_start) * md + p.swing_height * ld) / tt - if late > 0.0 { LATE_DESCENT } else { 0.0 };
                let zdd = ((z_end - sw.z_start) * mdd + p.swing_height * ldd) / (tt * tt);
                let yaw_goal = sw.heading_start + sw.target.heading_change;
                let foot_yaw = sw.yaw_start + wrap(yaw_goal - sw.yaw_start) * m;
                let torso_yaw = sw.heading_start + sw.target.heading_change * m;
                let pos = [sw.ref_xy[0][0], sw.ref_xy[1][0], z];
                let vel = [sw.ref_xy[0][1], sw.ref_xy[1][1], zd];
                let acc = [sw.ref_xy[0][2], sw.ref_xy[1][2], zdd];
                // Make the CoM follow the LIP about the stance sole, so the foot-placement law's
                // predictions hold; ankle torque absorbs the swing leg's angular momentum.
                let ps = self.sim.site_xpos(self.soles[ix(sw.stance)]);
                let w2 = 9.81 / p.com_height;
                for k in 0..2 {
                    com_acc[k] = w2 * (com[k] - ps[k]);
                    com_w[k] = p.lip_weight;
                }
                let mut contact = [false, false];
                contact[ix(sw.stance)] = true;
                (contact, torso_yaw, Some((swing, pos, vel, acc, foot_yaw)))
            }
        };

        let r_torso = self.sim.body_xmat(self.torso);
        let e = rot_error(&r_torso, &rot_z(yaw_ref));
        let torso_acc: Vec<f64> = (0..3).map(|k| p.kp_torso * e[k] - p.kd_torso * torso_w[k]).collect();

        let mut swing_jac = vec![0.0; 6 * nv];
        let mut swing_bias = vec![0.0; 6];
        let mut swing_acc = vec![0.0; 6];
        let mut swing_w = vec![0.0; 6];
        if let Some((side, pos, vel, acc, yaw)) = swing_ref {
            let f = ix(side);
            let x = self.sim.site_xpos(self.soles[f]);
            let v = &feet_vel[f];
            for k in 0..3 {
                swing_acc[k] = acc[k] + p.kp_swing * (pos[k] - x[k]) + p.kd_swing * (vel[k] - v[k]);
            }
            let er = rot_error(&self.sim.site_xmat(self.soles[f]), &rot_z(yaw));
            for k in 0..3 {
                swing_acc[3 + k] = p.kp_swing * er[k] - p.kd_swing * v[3 + k];
            }
            swing_jac.copy_from_slice(&self.jac.feet[f]);
            swing_bias.copy_from_slice(&feet_bias[f]);
            swing_w = vec![10.0, 10.0, 10.0, 3.0, 3.0, 3.0];
        }
        // Stance feet: damp any residual sole velocity.
        let stance_acc = [
            feet_vel[0].iter().map(|v| -20.0 * v).collect::<Vec<f64>>(),
            feet_vel[1].iter().map(|v| -20.0 * v).collect::<Vec<f64>>(),
        ];
        let feet = [
            Foot { jac: &self.jac.feet[0], bias: &feet_bias[0], acc: &stance_acc[0], in_contact: contact[0] },
            Foot { jac: &self.jac.feet[1], bias: &feet_bias[1], acc: &stance_acc[1], in_contact: contact[1] },
        ];
        let bias = self.sim.qfrc_bias().to_vec();
        let foot_r = [self.sim.site_xmat(self.soles[0]), self.sim.site_xmat(self.soles[1])];
        let mut weights = p.weights.clone();
        let solve = |com_w: &[f64; 3], weights: &Weights| {
            let tasks = [
                Task { jac: &self.jac.com, bias: &com_bias, acc: &com_acc, weight: com_w },
                Task { jac: &self.jac.torso, bias: &torso_bias, acc: &torso_acc, weight: &[10.0, 10.0, 10.0] },
                Task { jac: &swing_jac, bias: &swing_bias, acc: &swing_acc, weight: &swing_w },
            ];
            controller::solve(nv, &self.mass, &bias, [&feet[0], &feet[1]], &tasks, weights).map_err(SimError)
        };
        // If the wrench would put the centre of pressure near a sole edge (the foot would roll),
        // twist the sole, or ask a torque over its limit (mostly the 42 Nm ankles), trade
        // horizontal CoM tracking for smaller sole moments and solve again, at most twice.
        let mut sol = solve(&com_w, &weights)?;
        for _ in 0..2 {
            let inside = (0..2).all(|f| !contact[f] || cop_inside(&sol.wrench[f], &foot_r[f], 0.8));
            let within = sol.tau.iter().zip(&self.limits).all(|(t, l)| t.abs() <= *l);
            if inside && within {
                break;
            }
            weights.moment *= 100.0;
            weights.yaw_moment *= 100.0;
            com_w[0] *= 0.1;
            com_w[1] *= 0.1;
            sol = solve(&com_w, &weights)?;
        }
        let mu = self.friction;
        if (0..2).any(|f| contact[f] && !(cop_inside(&sol.wrench[f], &foot_r[f], 1.0) && in_cone(&sol.wrench[f], mu))) {
            self.support_violations += 1;
        }
        // Keep this tick's Jacobians for the next tick's Jdot qd; the old ones become scratch.
        let cur = std::mem::replace(&mut self.jac, self.jac_prev.take().unwrap_or_else(|| Jacs::new(nv)));
        self.jac_prev = Some(cur);
        Ok(sol.tau)
    }
}

