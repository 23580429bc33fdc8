//! The LIP-MPC (spec §2): the stage-wise problem, its independent evaluation, the problem
//! file, the embedding planner with its cold-start guesses, and (feature `ipopt`) IPOPT's plan
//! of the same problem.
//!
//! Choices where the spec leaves room (each documented where it is made):
//! - Row placement ([`problem`]): DCBF rows on stage `k` with `x_{k+1}` substituted through the
//!   linear dynamics; velocity rows on `x_k` itself; the turning rate, and on stage 0 the
//!   maneuverability rows (which depend on `omega_0` alone), as bounds on `omega`; the
//!   `lon <= vx_max` rows of stages `1..N-1` dropped when maneuverability rows imply them.
//!   All exact, except that an `omega` interval narrower than `[-1e-9, 1e-9]` is widened to it.
//! - Reported figures ([`mod@evaluate`]): `objective` and `max_violation` are recomputed on every
//!   row of the spec from `x_0` and the controls (states rolled out), never taken from the
//!   solver; reach violation is in the spec's squared units.
//! - Status ([`planner`]): `optimal` only if the rollout meets every row to 1e-6; the solver's
//!   `time_limit` is reported as `max_iterations`; `infeasible` is never reported for a point
//!   that meets every row (that is `max_iterations`), and always when `x_0` alone violates a
//!   row. A solve that stalls in round-off short of `tol = 1e-9` counts as optimal when its
//!   KKT residuals are within 1e-6 (IPOPT's "acceptable" level).
//! - No obstacle is ever skipped: a DCBF row limits the relative decrease of `h` per step, so
//!   it can be active however far away the obstacle is.
//! - Input ([`request`], [`crate::params`]): unknown fields are not read (the spec allows
//!   them) but listed, for a warning; every refusal names its field.

pub mod evaluate;
pub mod guess;
pub mod planner;
pub mod problem;
#[cfg(feature = "ipopt")]
pub mod reference;
pub mod request;

pub use evaluate::{evaluate, rollout, Evaluation};
pub use planner::{Plan, Planner, PlannerOptions};
pub use problem::{MpcProblem, Row};
pub use request::{PlanRequest, ProblemFile};
