//! MuJoCo simulation of a Digit-class humanoid walking footsteps under a 1 kHz task-space
//! controller. Built only with the `mujoco` cargo feature (links the system libmujoco 2.2.2).
pub mod digit;
mod ffi;
pub mod model;
pub mod scene;
pub mod controller;
pub mod estimator;
pub mod gait;
mod pose;
pub mod swing;
pub mod walker;

pub use digit::Side;
pub use estimator::EstimatedState;
pub use scene::{Obstacle, Scenario, SceneSpec};
pub use walker::{DigitSim, SimError, SimEvent, StepTarget, WalkParams};
