//! MuJoCo simulation of a Digit-class humanoid walking footsteps under a 1 kHz task-space
//! controller. Built only with the `mujoco` cargo feature (links the system libmujoco 2.2.2).
//!
//! Layers, bottom up: [`model`] (safe wrapper over the C API through a small C shim),
//! [`digit`] (our MJCF of the robot) and [`scene`] (floor + scenario obstacles), [`controller`]
//! (inverse-dynamics least squares), [`walker`] ([`DigitSim`]: phases, swing references,
//! events), [`estimator`] and [`gait`] (the LIP foot-placement law and the `walk` driver).
//!
//! Driving the robot from a planner (e.g. at 20 Hz):
//! ```no_run
//! use lipmpc::sim::mujoco::{DigitSim, Scenario, SceneSpec, SimEvent, StepTarget, WalkParams};
//! let mut sim = DigitSim::new(&SceneSpec::new(Scenario::open_floor()), WalkParams::default())?;
//! loop {
//!     let est = sim.estimate(); // CoM, CoM velocity, yaw, stance foot and where, time in step
//!     let landing = [est.stance_foot_pos[0] + 0.2, -est.stance_foot_pos[1]];
//!     sim.command_step(StepTarget { landing, heading_change: 0.0 })?; // current swing's target
//!     sim.step_for(0.05)?; // 50 physics + control ticks of 1 ms
//!     for ev in sim.take_events() {
//!         if let SimEvent::Fall { .. } = ev { return Ok(()); }
//!     }
//! }
//! # Ok::<(), lipmpc::sim::mujoco::SimError>(())
//! ```
//! The first command starts a 0.8 s weight shift onto the right foot; then steps of T = 0.4 s
//! alternate, first stance right (`estimate().stepping` turns true). Commands in the last
//! 80 ms of a swing are ignored. A fall (pelvis below 0.6 m or torso tilt over 45°) ends the run.
pub mod controller;
pub mod digit;
pub mod estimator;
mod ffi;
pub mod gait;
pub mod model;
pub mod plant;
mod pose;
pub mod scene;
pub mod swing;
pub mod walker;

pub use digit::Side;
pub use estimator::EstimatedState;
pub use scene::{Obstacle, Scenario, SceneSpec};
pub use walker::{DigitSim, SimError, SimEvent, StepTarget, WalkParams};
