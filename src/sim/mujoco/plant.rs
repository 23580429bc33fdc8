//! The MuJoCo robot as a navigation [`Plant`]: the paper's hierarchical framework (its Fig. 8),
//! with the planner's footstep and turn targets going to the 1 kHz task-space controller of
//! [`DigitSim`], and the measured CoM state, stance foot and step phase coming back.
//!
//! Two conventions differ between the navigation loop and the simulation, and are mapped here:
//! - A command's heading change is, for the loop, the turn over the step *after* the landing;
//!   for [`DigitSim`] it is the turn over the current swing. So the last commanded turn is kept
//!   and handed to the simulation with every command of the following step.
//! - Before the first step the robot stands and then shifts its weight onto the right foot
//!   (0.8 s). Meanwhile the planner sees the robot as it is (at rest, right foot as stance) with
//!   the step not yet begun (`time_in_step = 0`): the flow to the "end of step" is then the one
//!   of the first single-support step that follows the shift.
//!
//! Falls and collisions come from the physics: a fall is the simulation's (pelvis below 0.6 m or
//! torso tilt over 45°), a collision is any contact between a robot geom and an obstacle geom.
use super::digit::Side;
use super::scene::{self, SceneSpec};
use super::swing::wrap;
use super::walker::{DigitSim, SimError, SimEvent, StepTarget, WalkParams};
use crate::nav::faults::Push;
use crate::nav::plant::{Foot, Measurement, Plant, PlantEvent, Truth};
use crate::scenario::Scenario;

/// Largest heading change per step the simulation accepts (rad).
const MAX_TURN: f64 = 0.8;

fn foot(s: Side) -> Foot {
    match s {
        Side::Left => Foot::Left,
        Side::Right => Foot::Right,
    }
}

/// [`DigitSim`] driven through the [`Plant`] interface.
pub struct MujocoPlant {
    sim: DigitSim,
    step_time: f64,
    /// Physics (and control) tick (s).
    tick: f64,
    /// Heading unwrapped over the run (the loop's heading is continuous; the IMU yaw wraps).
    heading: f64,
    /// Heading at which the current step ends (start of step + its turn).
    step_goal_heading: f64,
    /// Turn of the current step (handed to the simulation with every command).
    step_turn: f64,
    /// Turn of the next step (from the latest command).
    next_turn: f64,
    /// Set once the simulation has stopped (fall or failure): time no longer advances.
    stopped: bool,
}

impl MujocoPlant {
    /// The robot standing at the scenario's start; `com_height` and `step_time` are the
    /// planner's H and T, which the controller holds.
    pub fn new(scenario: &Scenario, com_height: f64, step_time: f64) -> Result<MujocoPlant, SimError> {
        let params = WalkParams { com_height, step_time, ..WalkParams::default() };
        let scene = SceneSpec::new(scene::Scenario::from(scenario));
        let sim = DigitSim::new(&scene, params)?;
        let heading = sim.estimate().yaw;
        Ok(MujocoPlant {
            sim,
            step_time,
            tick: scene.timestep,
            heading,
            step_goal_heading: heading,
            step_turn: 0.0,
            next_turn: 0.0,
            stopped: false,
        })
    }

    /// The simulation (e.g. for its counters).
    pub fn sim(&self) -> &DigitSim {
        &self.sim
    }

    /// Follows the wrapped IMU yaw continuously.
    fn track_heading(&mut self) {
        let yaw = self.sim.estimate().yaw;
        self.heading += wrap(yaw - self.heading);
    }

    fn send(&mut self, landing: [f64; 2]) -> Result<(), SimError> {
        self.sim.command_step(StepTarget { landing, heading_change: self.step_turn })
    }
}

impl Plant for MujocoPlant {
    fn time(&self) -> f64 {
        self.sim.time()
    }

    fn measure(&mut self) -> Measurement {
        let e = self.sim.estimate();
        let left = self.step_time - e.time_in_step;
        // The controller turns the torso over the step to the step's goal heading; the loop
        // extrapolates linearly, so the rate is the one that reaches that goal at the step's end.
        let heading_rate = if e.stepping && left > 1e-3 { (self.step_goal_heading - self.heading) / left } else { 0.0 };
        Measurement {
            com: [e.com[0], e.com_vel[0], e.com[1], e.com_vel[1]],
            heading: self.heading,
            heading_rate,
            stance: foot(e.stance),
            stance_position: [e.stance_foot_pos[0], e.stance_foot_pos[1]],
            time_in_step: e.time_in_step.min(self.step_time),
        }
    }

    fn truth(&self) -> Truth {
        // The simulation's estimate reads the physics state exactly (no estimator noise).
        let e = self.sim.estimate();
        Truth { com: [e.com[0], e.com_vel[0], e.com[1], e.com_vel[1]], heading: self.heading }
    }

    fn command(&mut self, landing: [f64; 2], heading_change: f64) {
        if self.stopped {
            return;
        }
        self.next_turn = heading_change.clamp(-MAX_TURN, MAX_TURN);
        // Only non-finite targets are refused; the loop then keeps the previous target.
        let _ = self.send(landing);
    }

    /// A horizontal force at the torso CoM for the push's duration: the simulation's only
    /// external force, a disturbance applied on purpose (it never holds the robot up).
    fn push(&mut self, push: &Push) -> Result<(), String> {
        if self.stopped {
            return Err("the simulation has stopped".into());
        }
        self.sim.push([push.force[0], push.force[1], 0.0], push.duration);
        Ok(())
    }

    fn advance(&mut self, dt: f64, events: &mut Vec<PlantEvent>) {
        // tick by tick, so a touchdown's state is the one at the touchdown
        let ticks = (dt / self.tick).round() as usize;
        for _ in 0..ticks {
            if self.stopped {
                return;
            }
            if let Err(e) = self.sim.step_for(self.tick) {
                self.stopped = true;
                events.push(PlantEvent::Fell { time: self.sim.time(), reason: format!("the simulation stopped: {e}") });
                return;
            }
            self.track_heading();
            for ev in self.sim.take_events() {
                match ev {
                    SimEvent::Touchdown { time, foot: f, landing, .. } => {
                        let e = self.sim.estimate();
                        self.step_turn = self.next_turn;
                        // the controller's heading reference: start plus every turn so far
                        self.step_goal_heading += self.step_turn;
                        events.push(PlantEvent::Landed {
                            time,
                            foot: foot(f),
                            position: landing,
                            com: [e.com[0], e.com_vel[0], e.com[1], e.com_vel[1]],
                            heading: self.heading,
                            heading_change: self.step_turn,
                        });
                    }
                    SimEvent::Fall { time, torso_height, tilt } => {
                        self.stopped = true;
                        events.push(PlantEvent::Fell {
                            time,
                            reason: format!("pelvis at {torso_height:.2} m, torso tilt {:.0} deg", tilt.to_degrees()),
                        });
                    }
                    SimEvent::ObstacleContact { time, obstacle } => {
                        events.push(PlantEvent::Collision { time, obstacle });
                    }
                }
            }
        }
    }
}
