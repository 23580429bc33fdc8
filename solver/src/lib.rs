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
//!
//! A first problem: a double integrator (position, velocity; acceleration as the control)
//! brought from rest at 1 to the origin with `|u| <= 1` as simple bounds and the row
//! `p >= 0` (no overshoot) on every stage (column-major matrices, `z = [x; u]`):
//!
//! ```
//! use stageipm::{Settings, Solver, StageDims, StageProblem, Status};
//!
//! struct Cart { n: usize, dt: f64 }
//!
//! impl StageProblem for Cart {
//!     fn horizon(&self) -> usize { self.n }
//!     fn dims(&self, k: usize) -> StageDims {
//!         StageDims { nx: 2, nu: if k < self.n { 1 } else { 0 }, ng: 1 }
//!     }
//!     fn initial_state(&self, x0: &mut [f64]) { x0.copy_from_slice(&[1.0, 0.0]); }
//!     // l_k = p^2 + 0.1 v^2 + 0.01 u^2 (no u at the terminal stage)
//!     fn cost(&self, _k: usize, x: &[f64], u: &[f64]) -> f64 {
//!         x[0] * x[0] + 0.1 * x[1] * x[1] + u.iter().map(|u| 0.01 * u * u).sum::<f64>()
//!     }
//!     fn cost_gradient(&self, _k: usize, x: &[f64], u: &[f64], grad: &mut [f64]) {
//!         grad[0] = 2.0 * x[0];
//!         grad[1] = 0.2 * x[1];
//!         if let Some(u) = u.first() { grad[2] = 0.02 * u; }
//!     }
//!     fn dynamics(&self, _k: usize, x: &[f64], u: &[f64], next: &mut [f64]) {
//!         next[0] = x[0] + self.dt * x[1];
//!         next[1] = x[1] + self.dt * u[0];
//!     }
//!     // 2 x 3: the columns of p, v and u
//!     fn dynamics_jacobian(&self, _k: usize, _x: &[f64], _u: &[f64], jac: &mut [f64]) {
//!         jac.copy_from_slice(&[1.0, 0.0, self.dt, 1.0, 0.0, self.dt]);
//!     }
//!     fn dynamics_jacobian_constant(&self) -> bool { true }
//!     // g = -p <= 0
//!     fn constraints(&self, _k: usize, x: &[f64], _u: &[f64], g: &mut [f64]) { g[0] = -x[0]; }
//!     fn constraints_jacobian(&self, _k: usize, _x: &[f64], _u: &[f64], jac: &mut [f64]) {
//!         jac.fill(0.0);
//!         jac[0] = -1.0;
//!     }
//!     // the cost's curvature alone: the dynamics and the row are linear
//!     fn lagrangian_hessian(&self, _k: usize, _x: &[f64], u: &[f64], sigma: f64, _pi_next: &[f64],
//!                           _lambda: &[f64], hess: &mut [f64]) {
//!         let nz = 2 + u.len();
//!         hess.fill(0.0);
//!         hess[0] = 2.0 * sigma;
//!         hess[nz + 1] = 0.2 * sigma;
//!         if nz == 3 { hess[8] = 0.02 * sigma; }
//!     }
//!     fn bounds(&self, _k: usize, xlb: &mut [f64], xub: &mut [f64], ulb: &mut [f64], uub: &mut [f64]) {
//!         xlb.fill(f64::NEG_INFINITY);
//!         xub.fill(f64::INFINITY);
//!         ulb.fill(-1.0);
//!         uub.fill(1.0);
//!     }
//! }
//!
//! let p = Cart { n: 30, dt: 0.1 };
//! let mut solver = Solver::new(&p, Settings::default())?; // all memory, once
//! let info = solver.solve(&p); // cold, from u = 0; no allocation inside
//! assert_eq!(info.status, Status::Optimal);
//! assert!((0..=p.n).all(|k| solver.x(k)[0] >= -1e-8));
//! assert!((0..p.n).all(|k| solver.u(k)[0].abs() <= 1.0 + 1e-8));
//! // the next cycle's problem, started from this solution: `solver.solve_warm(&next)`. This
//! // problem again gets its solution back with no iteration (`accept_converged_start`):
//! assert_eq!(solver.solve_warm(&p).iterations, 0);
//! // Without that test the warm start pushes the slacks off the boundary first, and the way
//! // back pays with `MuStrategy::PredictorCorrector` (the LIP-MPC planner's rule): 4
//! // iterations so (10 cold), 12 with the default monotone rule, which walks the barrier down
//! // from `mu_init_warm` one subproblem at a time.
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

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
