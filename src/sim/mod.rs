//! Simulated plants that the planner can drive.
#[cfg(feature = "mujoco")]
pub mod mujoco;
pub mod lip;
