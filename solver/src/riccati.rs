//! The structured Newton step: a Riccati recursion over the stages.
//!
//! Each stage's reduced Hessian `hred = H + G^T Sigma G + delta_w I` and gradient `qred` (rows
//! already folded in) define the equality-constrained QP
//!
//! ```text
//! min sum_k 1/2 dz_k^T hred_k dz_k + qred_k^T dz_k   s.t.  dx_{k+1} = F_k dz_k + b_k,  dx_0 = 0
//! ```
//!
//! whose solution and new dynamics multipliers `pi_{k+1} = P_{k+1} dx_{k+1} + p_{k+1}` are the
//! Newton step. The recursion is split into [`factor`] (matrices; fails when a reduced control
//! Hessian `R + B^T P B` is not positive definite, which is exactly when the KKT matrix has the
//! wrong inertia) and [`solve`] (vectors), so a second right-hand side reuses the factorisation.

use crate::dense::*;
use crate::shape::{with_shape, Shape};
use crate::workspace::Stage;

/// Relative stationarity residual (against the largest right-hand side entry, at least 1) below
/// which [`refine`] leaves the step as it is.
pub const REFINE_REL: f64 = 1e-12;

/// Backward matrix recursion. Overwrites `hred` with `hred + F^T P F`. Returns the stage
/// whose reduced control Hessian is not positive definite, if any.
pub fn factor(stages: &mut [Stage]) -> Result<(), usize> {
    let n = stages.len() - 1;
    {
        let last = &mut stages[n];
        let nx = last.dims.nx;
        last.pmat.copy_from_slice(&last.hred[..nx * nx]);
    }
    for k in (1..n).rev() {
        let (head, tail) = stages.split_at_mut(k + 1);
        let st = &mut head[k];
        let next = &tail[0];
        if !with_shape!(st.dims.nx, st.dims.nu, st.nx_next, |shape| factor_stage(shape, st, &next.pmat)) {
            return Err(k);
        }
    }
    if n > 0 {
        let (head, tail) = stages.split_at_mut(1);
        let (st, next) = (&mut head[0], &tail[0]);
        if !with_shape!(st.dims.nx, st.dims.nu, st.nx_next, |shape| factor_first_stage(shape, st, &next.pmat)) {
            return Err(0);
        }
    }
    Ok(())
}

/// [`factor_stage`] of the first stage, whose state is given (`dx_0 = 0`): its feedback gain and
/// cost-to-go `P_0` act on `dx_0` only, so only `R + B^T P B` is formed, from the control columns
/// of `P F` (each entry summed in the order of [`factor_stage`]: the same bits). At N = 3 the first
/// of three stages.
#[inline(always)]
fn factor_first_stage<S: Shape>(shape: S, st: &mut Stage, pnext: &[f64]) -> bool {
    let (nx, nu, nz, nx1) = (shape.nx(), shape.nu(), shape.nz(), shape.nx1());
    let (fu, pnext) = (&st.fjac[nx1 * nx..nx1 * nz], &pnext[..nx1 * nx1]);
    let (pfu, hred, ruu) = (&mut st.pf[nx1 * nx..nx1 * nz], &st.hred[..nz * nz], &mut st.ruu[..nu * nu]);
    // pf's control columns = P_1 B
    gemm_nn(pnext, fu, nx1, nx1, nu, pfu, false);
    // Ruu = hred[u,u] + B^T P_1 B: the control block of `factor_stage`'s product
    for (j, col) in ruu.chunks_exact_mut(nu.max(1)).enumerate() {
        col.copy_from_slice(&hred[nx + (nx + j) * nz..][..nu]);
    }
    gemm_tn_sym_acc_sparse(fu, pfu, nx1, nu, ruu);
    cholesky_in_place(ruu, nu)
}

/// One step of [`factor`]: `false` when `R + B^T P B` is not positive definite.
#[inline(always)]
fn factor_stage<S: Shape>(shape: S, st: &mut Stage, pnext: &[f64]) -> bool {
    let (nx, nu, nz, nx1) = (shape.nx(), shape.nu(), shape.nz(), shape.nx1());
    // every block cut to its size once: at a compile-time shape the loops below then unroll
    // without a bounds check per entry
    let (fjac, pnext) = (&st.fjac[..nx1 * nz], &pnext[..nx1 * nx1]);
    let (pf, hred) = (&mut st.pf[..nx1 * nz], &mut st.hred[..nz * nz]);
    // pf = P_{k+1} F_k ; hred += F^T pf
    gemm_nn(pnext, fjac, nx1, nx1, nz, pf, false);
    gemm_tn_sym_acc_sparse(fjac, pf, nx1, nz, hred);
    let (ruu, sux, gain, pmat) = (&mut st.ruu[..nu * nu], &mut st.sux[..nu * nx], &mut st.gain[..nx * nu], &mut st.pmat[..nx * nx]);
    // Ruu = hred[u,u], Sux = hred[u,x]
    for j in 0..nu {
        for i in 0..nu {
            ruu[i + j * nu] = hred[(nx + i) + (nx + j) * nz];
        }
    }
    for j in 0..nx {
        for i in 0..nu {
            sux[i + j * nu] = hred[(nx + i) + j * nz];
        }
    }
    if !cholesky_in_place(ruu, nu) {
        return false;
    }
    // K = -Ruu^{-1} Sux, kept transposed (`gain` = K^T): the solves of its nx columns side by
    // side, a row at a time
    for i in 0..nu {
        for l in 0..nx {
            gain[l + i * nx] = sux[i + l * nu];
        }
    }
    cholesky_solve_transposed_in_place(ruu, nu, gain, nx);
    for g in gain.iter_mut() {
        *g = -*g;
    }
    // P_k = Mxx + Sux^T K, symmetrised (each sum in the order of a column dot product)
    for j in 0..nx {
        for i in 0..nx {
            let mut sum = 0.0;
            for k in 0..nu {
                sum += sux[k + i * nu] * gain[j + k * nx];
            }
            pmat[i + j * nx] = hred[i + j * nz] + sum;
        }
    }
    for j in 0..nx {
        for i in 0..j {
            let a = 0.5 * (pmat[i + j * nx] + pmat[j + i * nx]);
            pmat[i + j * nx] = a;
            pmat[j + i * nx] = a;
        }
    }
    true
}

/// Vector recursion and forward roll-out after [`factor`]: fills `dz` and `pi_new` from
/// `qred` and `defect` (`b_k = f_k - x_{k+1}`).
pub fn solve(stages: &mut [Stage]) {
    let n = stages.len() - 1;
    {
        let last = &mut stages[n];
        let nx = last.dims.nx;
        last.pvec.copy_from_slice(&last.qred[..nx]);
    }
    for k in (1..n).rev() {
        let (head, tail) = stages.split_at_mut(k + 1);
        let st = &mut head[k];
        let next = &tail[0];
        with_shape!(st.dims.nx, st.dims.nu, st.nx_next, |shape| backward_stage(shape, st, next));
    }
    if n > 0 {
        let (head, tail) = stages.split_at_mut(1);
        let (st, next) = (&mut head[0], &tail[0]);
        with_shape!(st.dims.nx, st.dims.nu, st.nx_next, |shape| backward_first_stage(shape, st, next));
    }
    // forward
    stages[0].dz[..stages[0].dims.nx].fill(0.0);
    for k in 0..n {
        let (head, tail) = stages.split_at_mut(k + 1);
        let st = &mut head[k];
        let next = &mut tail[0];
        with_shape!(st.dims.nx, st.dims.nu, st.nx_next, |shape| forward_stage(shape, st, next));
    }
}

/// One step of [`solve`]'s backward pass: `ff_k` and `p_k` from `p_{k+1}`.
#[inline(always)]
fn backward_stage<S: Shape>(shape: S, st: &mut Stage, next: &Stage) {
    let (nx, nu, nz, nx1) = (shape.nx(), shape.nu(), shape.nz(), shape.nx1());
    // (each block cut to its size once, as in `factor_stage`)
    let (pnext, pvec_next) = (&next.pmat[..nx1 * nx1], &next.pvec[..nx1]);
    let (fjac, defect, qred) = (&st.fjac[..nx1 * nz], &st.defect[..nx1], &st.qred[..nz]);
    let (ruu, sux) = (&st.ruu[..nu * nu], &st.sux[..nu * nx]);
    let (v, tmp, ff, pvec) = (&mut st.v[..nx1], &mut st.tmp[..nz], &mut st.ff[..nu], &mut st.pvec[..nx]);
    next_cost_gradient(pnext, defect, pvec_next, nx1, v);
    // h = qred + F^T v
    gemv_t(fjac, v, nx1, nz, tmp, false);
    for i in 0..nz {
        tmp[i] += qred[i];
    }
    // ff = -Ruu^{-1} hu
    for i in 0..nu {
        ff[i] = -tmp[nx + i];
    }
    cholesky_solve_in_place(ruu, nu, ff);
    // p_k = hx + Sux^T ff
    pvec.copy_from_slice(&tmp[..nx]);
    gemv_t(sux, ff, nu, nx, pvec, true);
}

/// `v = P_{k+1} b_k + p_{k+1}`: the next stage's cost-to-go gradient at the defect.
#[inline(always)]
fn next_cost_gradient(pnext: &[f64], defect: &[f64], pvec_next: &[f64], nx1: usize, v: &mut [f64]) {
    gemv_n(pnext, defect, nx1, nx1, v, false);
    for i in 0..nx1 {
        v[i] += pvec_next[i];
    }
}

/// [`backward_stage`] of the first stage (see [`factor_first_stage`]): `ff_0` alone, from the
/// control rows (`p_0` would act on `dx_0 = 0`).
#[inline(always)]
fn backward_first_stage<S: Shape>(shape: S, st: &mut Stage, next: &Stage) {
    let (nx, nu, nz, nx1) = (shape.nx(), shape.nu(), shape.nz(), shape.nx1());
    let (pnext, pvec_next) = (&next.pmat[..nx1 * nx1], &next.pvec[..nx1]);
    let (fu, defect, qu) = (&st.fjac[nx1 * nx..nx1 * nz], &st.defect[..nx1], &st.qred[nx..nz]);
    let (v, hu, ff) = (&mut st.v[..nx1], &mut st.tmp[nx..nz], &mut st.ff[..nu]);
    next_cost_gradient(pnext, defect, pvec_next, nx1, v);
    // hu = qred[u] + B^T v
    gemv_t(fu, v, nx1, nu, hu, false);
    for i in 0..nu {
        hu[i] += qu[i];
    }
    // ff = -Ruu^{-1} hu
    for i in 0..nu {
        ff[i] = -hu[i];
    }
    cholesky_solve_in_place(&st.ruu[..nu * nu], nu, ff);
}

/// One step of [`solve`]'s forward pass: `du_k`, `dx_{k+1}` and `pi_{k+1}`.
#[inline(always)]
fn forward_stage<S: Shape>(shape: S, st: &mut Stage, next: &mut Stage) {
    let (nx, nu, nz, nx1) = (shape.nx(), shape.nu(), shape.nz(), shape.nx1());
    let (gain, fjac, defect) = (&st.gain[..nx * nu], &st.fjac[..nx1 * nz], &st.defect[..nx1]);
    let dz = &mut st.dz[..nz];
    // du = K dx + ff (K's column l is row l of `gain`)
    {
        let (dx, du) = dz.split_at_mut(nx);
        du.copy_from_slice(&st.ff[..nu]);
        for (l, &xl) in dx.iter().enumerate() {
            if xl != 0.0 {
                for (i, d) in du.iter_mut().enumerate() {
                    *d += gain[l + i * nx] * xl;
                }
            }
        }
    }
    // dx_{k+1} = F dz + b
    let dxn = &mut next.dz[..nx1];
    gemv_n(fjac, dz, nx1, nz, dxn, false);
    for i in 0..nx1 {
        dxn[i] += defect[i];
    }
    // pi_{k+1} = P dx + p
    let (pmat, pvec, pi_new) = (&next.pmat[..nx1 * nx1], &next.pvec[..nx1], &mut next.pi_new[..nx1]);
    gemv_n(pmat, dxn, nx1, nx1, pi_new, false);
    for i in 0..nx1 {
        pi_new[i] += pvec[i];
    }
}

/// `tmp = (hbase + delta I) dz + qred + F^T pi_{k+1}` of one stage (`pi_next` empty at the
/// last one).
#[inline(always)]
fn stationarity_residual<S: Shape>(shape: S, st: &mut Stage, pi_next: &[f64]) {
    let (nz, nx1) = (shape.nz(), shape.nx1());
    let (hbase, dz, qred, tmp) = (&st.hbase[..nz * nz], &st.dz[..nz], &st.qred[..nz], &mut st.tmp[..nz]);
    gemv_n_shifted(hbase, st.delta, dz, nz, tmp);
    for i in 0..nz {
        tmp[i] += qred[i];
    }
    if !pi_next.is_empty() {
        gemv_t(&st.fjac[..nx1 * nz], &pi_next[..nx1], nx1, nz, tmp, true);
    }
}

/// [`stationarity_residual`] of the first stage's control rows, the state rows zero (`x_0` is
/// given: they are no residual). `dz`'s state part is zero there, so each sum is the full
/// product's.
#[inline(always)]
fn stationarity_residual_first<S: Shape>(shape: S, st: &mut Stage, pi_next: &[f64]) {
    let (nx, nu, nz, nx1) = (shape.nx(), shape.nu(), shape.nz(), shape.nx1());
    let (hbase, dz, qred, tmp) = (&st.hbase[..nz * nz], &st.dz[..nz], &st.qred[..nz], &mut st.tmp[..nz]);
    let delta = st.delta;
    tmp.fill(0.0);
    // as `gemv_n_shifted`: by columns, a zero entry of `dz` skipped
    for l in nx..nz {
        let xl = dz[l];
        if xl != 0.0 {
            for i in nx..nz {
                let a = hbase[i + l * nz];
                let a = if i == l && delta != 0.0 { a + delta } else { a };
                tmp[i] += a * xl;
            }
        }
    }
    for i in nx..nz {
        tmp[i] += qred[i];
    }
    if !pi_next.is_empty() {
        gemv_t(&st.fjac[nx1 * nx..nx1 * nz], &pi_next[..nx1], nx1, nu, &mut tmp[nx..nz], true);
    }
}

/// One step of iterative refinement of the Newton step against the unfactorised reduced
/// system (`hbase + delta I`): when row weights `Sigma` reach 1e10 and more near convergence, the
/// recursion loses digits; the residual is solved for with the same factorisation. Skipped
/// when the residual is already below [`REFINE_REL`] of the right-hand side (most steps away
/// from convergence). Returns the infinity norm of the stationarity residual before the correction.
pub fn refine(stages: &mut [Stage]) -> f64 {
    let n = stages.len() - 1;
    let (mut worst, mut scale): (f64, f64) = (0.0, 1.0);
    for k in 0..=n {
        let (head, tail) = stages.split_at_mut(k + 1);
        let st = &mut head[k];
        let (nx, nz) = (st.dims.nx, st.dims.nz());
        // res = (hbase + delta I) dz + qred + F^T pi_{k+1} - [pi_k; 0]
        let pi_next: &[f64] = if k < n { &tail[0].pi_new } else { &[] };
        if k > 0 || n == 0 {
            with_shape!(st.dims.nx, st.dims.nu, st.nx_next, |shape| stationarity_residual(shape, st, pi_next));
        } else {
            with_shape!(st.dims.nx, st.dims.nu, st.nx_next, |shape| stationarity_residual_first(shape, st, pi_next));
        }
        if k > 0 {
            for i in 0..nx {
                st.tmp[i] -= st.pi_new[i];
            }
        } else {
            st.tmp[..nx].fill(0.0); // x_0 is fixed
        }
        worst = max_abs_of(worst, &st.tmp[..nz]);
        scale = max_abs_of(scale, &st.qred[..nz]);
    }
    if !(worst > REFINE_REL * scale) {
        return worst;
    }
    for st in stages.iter_mut() {
        let nz = st.dims.nz();
        st.qsave.copy_from_slice(&st.qred);
        st.qred.copy_from_slice(&st.tmp[..nz]);
        st.dsave.copy_from_slice(&st.defect);
        st.defect.fill(0.0);
        st.dzsave.copy_from_slice(&st.dz);
        st.pisave.copy_from_slice(&st.pi_new);
    }
    solve(stages);
    for (k, st) in stages.iter_mut().enumerate() {
        for i in 0..st.dz.len() {
            st.dz[i] += st.dzsave[i];
        }
        if k > 0 {
            for i in 0..st.pi_new.len() {
                st.pi_new[i] += st.pisave[i];
            }
        }
        st.qred.copy_from_slice(&st.qsave);
        st.defect.copy_from_slice(&st.dsave);
    }
    worst
}
