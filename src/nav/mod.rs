//! Closed-loop navigation: a planner ([`planner::NavPlanner`]) drives a walking plant
//! ([`plant::Plant`]) from start to goal; [`run`] is the loop, [`metrics`] judges it,
//! [`suite`] runs many scenarios and planners, [`planners`] holds the compared planners.
pub mod builtin;
pub mod clock;
pub mod ddmpc;
pub mod faults;
pub mod gait;
pub mod geometry;
pub mod lipmpc;
pub mod metrics;
pub mod plant;
pub mod planner;
pub mod planners;
#[cfg(feature = "ipopt")]
pub mod reference;
pub mod run;
pub mod safe;
pub mod suite;
