//! `stageipm`: a primal-dual interior-point solver for stage-wise nonlinear optimal control.
//!
//! The problem class is in [`problem`]; the user implements [`StageProblem`]. Newton steps are
//! computed by a Riccati recursion over the stages, with each stage's inequality rows folded
//! into its Hessian as `G^T Sigma G`, so a step costs `O(N (nx + nu)^3)`. All memory is sized
//! once by [`Solver::new`]; `solve` does not allocate.
//!
//! Modules: [`problem`] (what the user describes), [`settings`] (tunables with defaults),
//! [`info`] (status and statistics), `workspace` (the iterate and scratch memory),
//! `iterate` (a saved primal-dual point, [`Iterate`]), `fold` (the rows folded into their
//! stage), `riccati` (the structured KKT solve), `ipm` (the interior-point iteration), `shape`
//! (stage dimensions as compile-time constants for the small kernels), `dense` (the kernels).

pub mod info;
pub mod problem;
pub mod settings;

pub use info::{Info, Status, Work};
pub use problem::{RowKind, StageDims, StageProblem};
pub use settings::{LineSearch, MuStrategy, Settings};

mod dense;
mod fold;
mod ipm;
mod iterate;
mod riccati;
mod shape;
mod solver;
mod workspace;

pub use iterate::{Iterate, IterateShapeError};
pub use solver::Solver;
#[doc(hidden)]
pub use ipm::StageStepView;
pub use workspace::ShapeError;
