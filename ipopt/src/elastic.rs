//! The elastic reformulation used as IPOPT's least-violation reference.

use stageipm::{RowKind, StageProblem};

/// The problem with every row elastic at penalty `l1` (no quadratic part): the formulation
/// the solver's elastic fallback minimises when the problem has no simple bounds.
pub struct AllElastic<'a, P: StageProblem> {
    /// The problem whose rows are all made elastic; everything else is passed through.
    pub inner: &'a P,
    /// L1 penalty of every row's elastic variable (`RowKind::Soft { l1, l2: 0.0 }`).
    pub l1: f64,
}

impl<P: StageProblem> StageProblem for AllElastic<'_, P> {
    fn horizon(&self) -> usize {
        self.inner.horizon()
    }
    fn dims(&self, k: usize) -> stageipm::StageDims {
        self.inner.dims(k)
    }
    fn max_dims(&self, k: usize) -> stageipm::StageDims {
        self.inner.max_dims(k)
    }
    fn row_id(&self, k: usize, i: usize) -> u64 {
        self.inner.row_id(k, i)
    }
    fn initial_state(&self, x0: &mut [f64]) {
        self.inner.initial_state(x0)
    }
    fn cost(&self, k: usize, x: &[f64], u: &[f64]) -> f64 {
        self.inner.cost(k, x, u)
    }
    fn cost_gradient(&self, k: usize, x: &[f64], u: &[f64], g: &mut [f64]) {
        self.inner.cost_gradient(k, x, u, g)
    }
    fn dynamics(&self, k: usize, x: &[f64], u: &[f64], next: &mut [f64]) {
        self.inner.dynamics(k, x, u, next)
    }
    fn dynamics_jacobian(&self, k: usize, x: &[f64], u: &[f64], jac: &mut [f64]) {
        self.inner.dynamics_jacobian(k, x, u, jac)
    }
    fn constraints(&self, k: usize, x: &[f64], u: &[f64], g: &mut [f64]) {
        self.inner.constraints(k, x, u, g)
    }
    fn constraints_jacobian(&self, k: usize, x: &[f64], u: &[f64], jac: &mut [f64]) {
        self.inner.constraints_jacobian(k, x, u, jac)
    }
    fn lagrangian_hessian(&self, k: usize, x: &[f64], u: &[f64], sigma: f64, pi: &[f64], lam: &[f64], h: &mut [f64]) {
        self.inner.lagrangian_hessian(k, x, u, sigma, pi, lam, h)
    }
    fn bounds(&self, k: usize, xlb: &mut [f64], xub: &mut [f64], ulb: &mut [f64], uub: &mut [f64]) {
        self.inner.bounds(k, xlb, xub, ulb, uub)
    }
    fn row_kind(&self, _k: usize, _i: usize) -> RowKind {
        RowKind::Soft { l1: self.l1, l2: 0.0 }
    }
}
