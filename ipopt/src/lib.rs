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
//! Cost: building the NLP description and the IPOPT handle (`CreateIpoptProblem`, about
//! 0.5 ms here) is done once by [`IpoptSolver::new`]; IPOPT still repeats its own setup
//! (structure checks, MUMPS analysis; about 1.5 ms on the N = 10 LQR test problem, which
//! takes a single iteration) inside every solve, and [`IpoptResult::solve_time`] includes it.
//! `cargo run --release -p stageipm-ipopt --example time_lqr` prints current figures.
//!
//! Solves are serialised by a process-wide lock (IPOPT with MUMPS is not safe to run
//! concurrently). IPOPT reads an `ipopt.opt` file from the working directory if there is one.
//! Its default `bound_relax_factor` (1e-8) lets bounds and rows be exceeded by about that
//! much; pass `("bound_relax_factor".into(), 0.0.into())` in [`IpoptOptions::extra`] for
//! exact bounds.

mod callbacks;
mod ffi;
mod layout;
mod options;
mod solver;
mod elastic;

pub use options::{IpoptOptions, IpoptStatus, OptionValue};
pub use solver::{solve, IpoptResult, IpoptSolver};
pub use elastic::AllElastic;
