//! Simulated plants that the planner can drive: the exact LIP world ([`lip`]) and, with the
//! `mujoco` feature, a physics simulation.
pub mod lip;
#[cfg(feature = "mujoco")]
pub mod mujoco;
