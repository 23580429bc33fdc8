//! `stageipm-ipopt`: a reference solver for tests and benches. It turns any
//! [`stageipm::StageProblem`] into one sparse NLP and solves it with IPOPT 3.11 (Debian's
//! `coinor-libipopt`, MUMPS) through a hand-written binding of IPOPT's C interface.
//!
//! The NLP (see `layout`): variables `u_0, x_1, u_1, ..., x_N` then one elastic `t >= 0`
//! per soft row; constraints `f_k(x_k,u_k) - x_{k+1} = 0` then `g_k - t <= 0`; the
//! problem's simple bounds become IPOPT variable bounds (`x_0` is the fixed initial state,
//! its bounds are ignored); soft rows add `l1 t + l2/2 t^2` to the cost. The Hessian is the
//! exact one from [`stageipm::StageProblem::lagrangian_hessian`]; IPOPT's multipliers are
//! our `pi` (dynamics rows) and `lambda` (stage rows) with the same sign.
//!
//! ```no_run
//! # fn demo<P: stageipm::StageProblem>(p: &P) -> Result<(), String> {
//! let r = stageipm_ipopt::solve(p, None, None, &stageipm_ipopt::IpoptOptions::default())?;
//! assert!(r.status.is_success());
//! # Ok(()) }
//! ```
//!
//! Cost: building the NLP description and the IPOPT handle is done once by
//! [`IpoptSolver::new`]; IPOPT still repeats its own setup (MUMPS symbolic analysis,
//! structure checks) inside every solve, which [`IpoptResult::solve_time`] includes.
//! IPOPT reads an `ipopt.opt` file from the working directory if there is one.

mod callbacks;
mod ffi;
mod layout;
mod options;
mod solver;

pub use options::{IpoptOptions, IpoptStatus};
pub use solver::{solve, IpoptResult, IpoptSolver};
