//! `lipmpc`: unified path and gait planning for bipedal robots.
//!
//! One model-predictive controller over the step-to-step Linear Inverted Pendulum (LIP) with a
//! heading state picks the next footstep and turn, keeping the robot out of inflated obstacles
//! with discrete-time control barrier functions (DCBF). The optimisation runs on [`stageipm`],
//! our stage-wise interior-point solver. The problem is specified in `../shared/spec/lip-mpc.md`.

pub mod input;
pub mod lip;
pub mod obstacle;
pub mod params;
pub mod scenario;
pub mod mpc;
pub mod guide;
pub mod nav;
pub mod report;
pub mod sim;
#[doc(hidden)]
pub mod fuzzing;

/// The README's Rust code, compiled and run as a doctest so that it follows the API.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
