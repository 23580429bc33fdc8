//! The optimality measures: the scaled KKT errors that end a solve (IPOPT's, with `s_d` and
//! `s_c`), the dual residual's round-off floor, and the rows' violation.

use crate::dense::*;
use crate::fold::rows_transposed_times;
use crate::settings::Settings;
use crate::shape::{with_shape, with_width, Shape};
use crate::workspace::Stage;

/// Scaling threshold of the optimality error (IPOPT's `s_max`).
const S_MAX: f64 = 100.0;

/// Residual norms of the current iterate.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Errors {
    pub(super) primal: f64,
    pub(super) dual: f64,
    /// complementarity against 0 and against mu
    pub(super) compl0: f64,
    pub(super) compl_mu: f64,
    pub(super) s_d: f64,
    pub(super) s_c: f64,
}

impl Errors {
    pub(super) fn kkt(&self, mu_term: bool) -> f64 {
        let c = if mu_term { self.compl_mu } else { self.compl0 };
        (self.dual / self.s_d).max(c / self.s_c).max(self.primal)
    }

    /// The convergence test: `tol` on the scaled KKT error and on the dual residual,
    /// `tol_primal` on the infeasibility.
    pub(super) fn converged(&self, set: &Settings) -> bool {
        self.kkt(false) <= set.tol && self.primal <= set.tol_primal && self.dual / self.s_d <= set.tol
    }
}

/// The stationarity residual of one stage, `grad + G^T lam + F^T pi_{k+1} - [pi_k; 0]` plus the
/// bound rows' multipliers, into `gty` (which holds `G^T lam` on entry).
#[inline(always)]
fn stationarity_in_gty<S: Shape>(shape: S, st: &mut Stage, pi_next: &[f64]) {
    let (nx, nz, nx1) = (shape.nx(), shape.nz(), shape.nx1());
    let d = &mut st.gty[..nz];
    for (d, g) in d.iter_mut().zip(&st.grad[..nz]) {
        *d += g;
    }
    if !pi_next.is_empty() {
        let pi_next = &pi_next[..nx1];
        for (d, col) in d.iter_mut().zip(st.fjac[..nz * nx1].chunks_exact(nx1.max(1))) {
            *d += dot(col, pi_next);
        }
    }
    for (d, p) in d[..nx].iter_mut().zip(&st.pi[..nx]) {
        *d -= p;
    }
    let r = &st.rows;
    let ng = r.ng;
    for ((&idx, &sign), lam) in r.bidx[..r.m - ng].iter().zip(&r.bsign).zip(&r.lam[ng..r.m]) {
        d[idx] += sign * lam;
    }
}

/// Residuals of the KKT conditions at the current point (multipliers `pi`, `lam`, `zeta`).
pub(super) fn errors(stages: &mut [Stage], mu: f64) -> Errors {
    let n = stages.len() - 1;
    let mut e = Errors::default();
    let (mut mult_sum, mut mult_cnt, mut ineq_sum, mut ineq_cnt) = (0.0, 0usize, 0.0, 0usize);
    for k in 0..=n {
        let (head, tail) = stages.split_at_mut(k + 1);
        let st = &mut head[k];
        let (nx, nz, ng) = (st.dims.nx, st.dims.nz(), st.dims.ng);
        with_width!(nz, |w| rows_transposed_times(w, &st.grow, &st.rows.lam, ng, &mut st.gty));
        let pi_next: &[f64] = if k < n { &tail[0].pi } else { &[] };
        with_shape!(nx, st.dims.nu, st.nx_next, |shape| stationarity_in_gty(shape, st, pi_next));
        let first = if k == 0 { nx } else { 0 };
        if st.any_fixed {
            for (d, &fixed) in st.gty[first..nz].iter().zip(&st.fixed[first..nz]) {
                if !fixed {
                    e.dual = max_of(e.dual, d.abs());
                }
            }
        } else {
            e.dual = max_abs_of(e.dual, &st.gty[first..nz]);
        }
        let st = &head[k];
        let r = &st.rows;
        if k < n {
            e.primal = e.primal.max(norm_inf(&st.defect));
        }
        if k > 0 {
            for &v in &st.pi {
                mult_sum += v.abs();
                mult_cnt += 1;
            }
        }
        mult_cnt += r.m;
        ineq_cnt += r.m;
        if r.any_soft {
            add_row_errors::<true>(&mut e, r, mu, &mut mult_sum, &mut ineq_sum, &mut ineq_cnt);
        } else {
            add_row_errors::<false>(&mut e, r, mu, &mut mult_sum, &mut ineq_sum, &mut ineq_cnt);
        }
    }
    if e.dual.is_nan() {
        e.dual = f64::INFINITY;
    }
    if e.primal.is_nan() {
        e.primal = f64::INFINITY;
    }
    e.s_d = (S_MAX.max(mult_sum / mult_cnt.max(1) as f64)) / S_MAX;
    e.s_c = (S_MAX.max(ineq_sum / ineq_cnt.max(1) as f64)) / S_MAX;
    e
}

/// How far the dual residual left in `gty` by [`errors`] exceeds `factor` times its precision
/// floor, at worst over the components (scaled as [`Errors::dual`], NaN when it is): the floor of
/// a component is `eps` times the absolute values of the terms it sums (the gradient, `G^T lam`,
/// the dynamics multipliers `pi` and `F^T pi_next`) and of the change one rounding of the iterate
/// makes in it (`|H| |z|`, `H` the Lagrangian Hessian in `hess`). Read only at the end of a solve.
pub(super) fn dual_beyond_floor(stages: &[Stage], factor: f64) -> f64 {
    let n = stages.len() - 1;
    let mut worst = 0.0_f64;
    for (k, st) in stages.iter().enumerate() {
        let (nx, nz, ng, nx1) = (st.dims.nx, st.dims.nz(), st.dims.ng, st.nx_next);
        let pi_next: &[f64] = if k < n { &stages[k + 1].pi[..nx1] } else { &[] };
        let r = &st.rows;
        let (hess, z, grow, lam) = (&st.hess[..nz * nz], &st.z[..nz], &st.grow[..ng * nz], &r.lam[..r.m]);
        for j in if k == 0 { nx } else { 0 }..nz {
            if st.any_fixed && st.fixed[j] {
                continue;
            }
            let mut terms = st.grad[j].abs();
            for (h, zi) in hess[j * nz..(j + 1) * nz].iter().zip(z) {
                terms += (h * zi).abs();
            }
            for (g, l) in grow.chunks_exact(nz.max(1)).zip(&lam[..ng]) {
                terms += (g[j] * l).abs();
            }
            for (b, l) in r.bidx[..r.m - ng].iter().zip(&lam[ng..]) {
                if *b == j {
                    terms += l.abs();
                }
            }
            if j < nx && k > 0 {
                terms += st.pi[j].abs();
            }
            if !pi_next.is_empty() {
                for (f, p) in st.fjac[j * nx1..(j + 1) * nx1].iter().zip(pi_next) {
                    terms += (f * p).abs();
                }
            }
            let excess = st.gty[j].abs() - factor * f64::EPSILON * terms;
            if !(excess <= worst) {
                worst = excess;
            }
        }
    }
    worst
}

/// [`errors`]' terms of one stage's rows: infeasibility, complementarity and the multipliers'
/// sums; `SOFT = false` when no row is elastic (no branch per row).
#[inline(always)]
fn add_row_errors<const SOFT: bool>(
    e: &mut Errors,
    r: &crate::workspace::Rows,
    mu: f64,
    mult_sum: &mut f64,
    ineq_sum: &mut f64,
    ineq_cnt: &mut usize,
) {
    let m = r.m;
    let (g, s, t, lam, zeta) = (&r.g[..m], &r.s[..m], &r.t[..m], &r.lam[..m], &r.zeta[..m]);
    let (soft, l1, l2) = (&r.soft[..m], &r.l1[..m], &r.l2[..m]);
    for i in 0..m {
        e.primal = max_of(e.primal, (g[i] + s[i] - t[i]).abs());
        let c = s[i] * lam[i];
        e.compl0 = max_of(e.compl0, c);
        e.compl_mu = max_of(e.compl_mu, (c - mu).abs());
        *mult_sum += lam[i].abs();
        *ineq_sum += lam[i].abs();
        if SOFT && soft[i] {
            let rt = l1[i] + l2[i] * t[i] - lam[i] - zeta[i];
            e.dual = max_of(e.dual, rt.abs());
            let c = t[i] * zeta[i];
            e.compl0 = max_of(e.compl0, c);
            e.compl_mu = max_of(e.compl_mu, (c - mu).abs());
            *ineq_sum += zeta[i].abs();
            *ineq_cnt += 1;
        }
    }
}

/// Largest true violation: dynamics defects and `max(0, g)` of every hard row, at the
/// current point. Elastic rows of the user count too: the answer is about the real rows.
pub(crate) fn violation(stages: &[Stage]) -> f64 {
    let mut v: f64 = 0.0;
    for st in stages {
        v = v.max(norm_inf(&st.defect[..st.nx_next]));
        let r = &st.rows;
        for i in 0..r.m {
            let g = r.g[i];
            v = v.max(if g.is_nan() { f64::INFINITY } else { g.max(0.0) });
        }
    }
    v
}
