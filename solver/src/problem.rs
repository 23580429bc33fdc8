//! Problem data: what a user implements to describe a stage-wise optimal-control problem.
//!
//! ```text
//! minimise    sum_{k<N} l_k(x_k, u_k) + l_N(x_N)
//! subject to  x_{k+1} = f_k(x_k, u_k),      k = 0..N-1   (dynamics)
//!             x_0 = x0                                    (given)
//!             g_k(x_k, u_k) <= 0,           k = 0..N     (stage rows; g_N depends on x_N only)
//!             xlb_k <= x_k <= xub_k, ulb_k <= u_k <= uub_k (simple bounds, +-inf when absent)
//! ```
//!
//! Stage variables are `z_k = [x_k; u_k]` (`u_N` is empty). Every matrix is dense,
//! **column-major**, sized by the stage's [`StageDims`]. The solver never asks for `x_0`'s
//! derivatives to be meaningful beyond what the formulas give: `x_0` is fixed, so only the
//! `u_0` columns of stage 0 matter.

/// Sizes of one stage. `nu == 0` at the terminal stage.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct StageDims {
    /// state dimension of `x_k`
    pub nx: usize,
    /// control dimension of `u_k` (0 at stage N)
    pub nu: usize,
    /// number of inequality rows `g_k(x_k, u_k) <= 0`
    pub ng: usize,
}

impl StageDims {
    /// Length of `z_k = [x_k; u_k]`.
    pub fn nz(&self) -> usize {
        self.nx + self.nu
    }
}

/// How an inequality row is treated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RowKind {
    /// must hold: `g <= 0`
    Hard,
    /// elastic: `g <= t`, `t >= 0`, and `l1 * t + l2/2 * t^2` is added to the cost
    /// (an exact penalty when `l1` exceeds the row's multiplier).
    Soft {
        /// linear penalty weight: cost `l1` per unit of `t`
        l1: f64,
        /// quadratic penalty weight: cost `l2/2 * t^2`
        l2: f64,
    },
}

/// A stage-wise nonlinear program. All evaluation methods receive the stage index `k`,
/// `x = x_k`, `u = u_k` (empty at `k == N`) and write into caller-provided slices of exactly
/// the documented length. They must not allocate if the caller wants an allocation-free solve.
///
/// Multiplier convention of the Lagrangian (used by [`StageProblem::lagrangian_hessian`]):
/// `L = sigma * sum_k l_k + sum_k pi_{k+1}^T (f_k(x_k,u_k) - x_{k+1}) + sum_k lambda_k^T g_k`.
pub trait StageProblem {
    /// Horizon `N` (number of dynamics transitions). Stages are `0..=N`.
    fn horizon(&self) -> usize;

    /// Sizes of stage `k` (`0..=N`). For `k < N`, the dynamics map `R^{nx_k + nu_k}` to
    /// `R^{nx_{k+1}}`. At `k == N`, `nu` must be 0.
    fn dims(&self, k: usize) -> StageDims;

    /// The largest shape stage `k` takes while one solver serves this problem; the solver's
    /// memory is sized for it. Only the row count may vary between solves (`dims(k).ng <=
    /// max_dims(k).ng`, same `nx` and `nu`): a problem can leave out rows it has proven
    /// inactive for this solve without a new solver. Default: [`StageProblem::dims`].
    fn max_dims(&self, k: usize) -> StageDims {
        self.dims(k)
    }

    /// What row `i` of stage `k` is, for warm starts across changes of the row set: a warm
    /// start gives each row the slack and multipliers of the row with the same id in the
    /// stored iterate (after [`crate::Solver::shift`], the next stage's), and a row with no
    /// match starts cold. Ids must be distinct within a stage. Default: the index `i`.
    fn row_id(&self, _k: usize, i: usize) -> u64 {
        i as u64
    }

    /// The fixed initial state `x_0` (length `nx_0`).
    fn initial_state(&self, x0: &mut [f64]);

    /// Stage cost `l_k(x, u)`.
    fn cost(&self, k: usize, x: &[f64], u: &[f64]) -> f64;

    /// Gradient of `l_k` with respect to `z = [x; u]` (length `nz`).
    fn cost_gradient(&self, k: usize, x: &[f64], u: &[f64], grad: &mut [f64]);

    /// The cost and its gradient at once, for a cost whose value and gradient share work (the
    /// LIP-MPC's bearing to the goal is one `atan2`). Asked for where the rows' Jacobian is
    /// ([`StageProblem::constraints_and_jacobian_by_rows`]): at the first point of each line
    /// search. Returns the cost having written `grad`; the default writes nothing and returns
    /// `None`, and the solver calls [`StageProblem::cost`] (and the gradient once the point is
    /// accepted).
    fn cost_and_gradient(&self, _k: usize, _x: &[f64], _u: &[f64], _grad: &mut [f64]) -> Option<f64> {
        None
    }

    /// `f_k(x, u)` (length `nx_{k+1}`). Only called for `k < N`.
    fn dynamics(&self, k: usize, x: &[f64], u: &[f64], next: &mut [f64]);

    /// Jacobian of `f_k` with respect to `z`, `nx_{k+1} x nz`, column-major.
    fn dynamics_jacobian(&self, k: usize, x: &[f64], u: &[f64], jac: &mut [f64]);

    /// Whether every stage's dynamics Jacobian is the same at every point (linear dynamics, as
    /// IPOPT's `jac_c_constant`): the solver then evaluates it once per solve. Default false.
    fn dynamics_jacobian_constant(&self) -> bool {
        false
    }

    /// Inequality rows `g_k(x, u)` (length `ng`). Feasible means `<= 0`.
    fn constraints(&self, k: usize, x: &[f64], u: &[f64], g: &mut [f64]);

    /// Jacobian of `g_k` with respect to `z`, `ng x nz`, column-major.
    fn constraints_jacobian(&self, k: usize, x: &[f64], u: &[f64], jac: &mut [f64]);

    /// The same Jacobian by rows (row `i`, `dg_i/dz`, at `i nz..(i + 1) nz`), as the solver's
    /// row kernels read it: a problem that builds it row by row saves the solver a transposed
    /// copy. Returns whether it wrote `rows`; the default writes nothing and returns `false`,
    /// and the solver then calls [`StageProblem::constraints_jacobian`].
    fn constraints_jacobian_by_rows(&self, _k: usize, _x: &[f64], _u: &[f64], _rows: &mut [f64]) -> bool {
        false
    }

    /// The rows `g` and their Jacobian by rows at once. The solver asks for this at the first
    /// point of each line search (mostly the one it accepts), so that the Jacobian there does
    /// not evaluate the rows again. Returns whether it wrote both; the default writes nothing and
    /// returns `false`, and the solver then calls [`StageProblem::constraints`] (and the
    /// Jacobian once the point is accepted).
    fn constraints_and_jacobian_by_rows(&self, _k: usize, _x: &[f64], _u: &[f64], _g: &mut [f64], _rows: &mut [f64]) -> bool {
        false
    }

    /// Exact Hessian with respect to `z` of
    /// `sigma * l_k + pi_next^T f_k + lambda^T g_k`, dense `nz x nz` column-major (both
    /// triangles). `pi_next` is empty at `k == N`. The solver adds, it never reads old content:
    /// implementations must overwrite `hess` fully.
    #[allow(clippy::too_many_arguments)] // the stage's point and every multiplier, as plain slices
    fn lagrangian_hessian(
        &self,
        k: usize,
        x: &[f64],
        u: &[f64],
        sigma: f64,
        pi_next: &[f64],
        lambda: &[f64],
        hess: &mut [f64],
    );

    /// Simple bounds on `x_k` and `u_k`. Defaults to none (infinite). Bounds on `x_0` are ignored.
    fn bounds(&self, _k: usize, xlb: &mut [f64], xub: &mut [f64], ulb: &mut [f64], uub: &mut [f64]) {
        xlb.fill(f64::NEG_INFINITY);
        xub.fill(f64::INFINITY);
        ulb.fill(f64::NEG_INFINITY);
        uub.fill(f64::INFINITY);
    }

    /// Treatment of row `i` of stage `k`. Default: every row is hard.
    fn row_kind(&self, _k: usize, _i: usize) -> RowKind {
        RowKind::Hard
    }
}
