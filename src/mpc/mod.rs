//! The LIP-MPC (spec §2): the stage-wise problem, its independent evaluation, the problem
//! file, and the embedding planner.

pub mod evaluate;
pub mod problem;
pub mod request;

pub use evaluate::{evaluate, rollout, Evaluation};
pub use problem::{MpcProblem, Row};
pub use request::{PlanRequest, ProblemFile};
pub mod planner;
pub use planner::{Plan, Planner};
