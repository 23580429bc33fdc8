//! Evaluation of the problem at the iterate and at trial points: values, dynamics defects,
//! the rows' Jacobians and the Hessians, each stage once per point.

use crate::dense::*;
use crate::fold::copy_by_rows;
use crate::problem::StageProblem;
use crate::shape::with_width;
use crate::workspace::Stage;
use super::merit::{add_rows_l1, add_stage_barrier, BarrierParts, LogSum};
use super::step::set_stage_trial;

/// Cost, dynamics and rows at the current point; `false` when any is not finite.
pub(super) fn eval_values<P: StageProblem + ?Sized>(p: &P, stages: &mut [Stage]) -> bool {
    eval_point(p, stages, false)
}

/// [`eval_values`], and with `jacobian` the rows' Jacobian and the cost's gradient too where the
/// problem provides them with the values (the starting point: the first iteration's derivatives
/// are then not evaluated again).
pub(super) fn eval_point<P: StageProblem + ?Sized>(p: &P, stages: &mut [Stage], jacobian: bool) -> bool {
    let n = stages.len() - 1;
    let mut ok = true;
    for (k, st) in stages.iter_mut().enumerate() {
        ok &= eval_stage_values(p, k, n, st, false, jacobian);
    }
    update_defects(stages);
    ok
}

/// Cost, dynamics and rows of stage `k` at the current or the trial point; with `jacobian`,
/// the rows' Jacobian and the cost's gradient too when the problem provides them with the
/// values (flagged `_at_trial` at a trial point, `_ready` at the current one).
#[inline]
fn eval_stage_values<P: StageProblem + ?Sized>(p: &P, k: usize, n: usize, st: &mut Stage, trial: bool, jacobian: bool) -> bool {
    let mut ok = true;
    let nx = st.dims.nx;
    let ng = st.dims.ng;
    let z = if trial { &st.z_trial } else { &st.z };
    let (x, u) = z.split_at(nx);
    let grad = if trial { &mut st.grad_trial } else { &mut st.grad };
    let fused = if jacobian { p.cost_and_gradient(k, x, u, grad) } else { None };
    if trial {
        st.grad_at_trial = fused.is_some();
    } else {
        st.grad_ready = fused.is_some();
    }
    let c = fused.unwrap_or_else(|| p.cost(k, x, u));
    // at a trial point, a value that is not finite makes the infeasibility `theta` so, which
    // `trial_point` tests once (the dynamics' defects and every row enter it)
    if k < n {
        let f = if trial { &mut st.fval_trial } else { &mut st.fval };
        p.dynamics(k, x, u, f);
        ok &= trial || all_finite(f);
    }
    let r = &mut st.rows;
    let g = if trial { &mut r.g_trial } else { &mut r.g };
    let nz = st.dims.nz();
    let grow = if trial { &mut st.grow_trial } else { &mut st.grow };
    let with_rows = jacobian && p.constraints_and_jacobian_by_rows(k, x, u, &mut g[..ng], &mut grow[..ng * nz]);
    if trial {
        st.grow_at_trial = with_rows;
    } else {
        st.grow_ready = with_rows;
    }
    if !with_rows {
        p.constraints(k, x, u, &mut g[..ng]);
    }
    for j in ng..r.m {
        let b = j - ng;
        g[j] = r.bsign[b] * (z[r.bidx[b]] - r.bval[b]);
    }
    ok &= c.is_finite() && (trial || all_finite(&g[..r.m]));
    if trial {
        st.cost_trial = c;
    } else {
        st.cost = c;
    }
    ok
}

/// The trial point `z + alpha dz` (with its slacks) evaluated, and its barrier parts and
/// infeasibility `theta`; `None` when an evaluation is not finite. One pass over the stages:
/// each stage is stepped, evaluated and measured while its data is in cache (a long horizon's
/// workspace does not fit in L1, and the line search visits two or three points per iteration).
pub(super) fn trial_point<P: StageProblem + ?Sized>(p: &P, stages: &mut [Stage], alpha: f64, jacobian: bool) -> Option<(BarrierParts, f64)> {
    let n = stages.len() - 1;
    let (mut ok, mut theta) = (true, 0.0);
    let mut parts = BarrierParts::default();
    let mut logs = LogSum::default();
    for k in 0..=n {
        let (done, rest) = stages.split_at_mut(k);
        let st = &mut rest[0];
        set_stage_trial(st, alpha);
        ok &= eval_stage_values(p, k, n, st, true, jacobian);
        // the sum in `primal_l1`'s order: stage k - 1's defect needs x_k, then its rows
        if let Some(prev) = done.last() {
            for (f, x) in prev.fval_trial[..prev.nx_next].iter().zip(&st.z_trial) {
                theta += (f - x).abs();
            }
            theta = add_rows_l1(theta, &prev.rows, true);
        }
        add_stage_barrier(&mut parts, &mut logs, st, true);
    }
    theta = add_rows_l1(theta, &stages[n].rows, true);
    parts.logs = logs.total();
    (ok && theta.is_finite()).then_some((parts, theta))
}

/// `b_k = f_k(z_k) - x_{k+1}` at the current point.
pub(super) fn update_defects(stages: &mut [Stage]) {
    let n = stages.len() - 1;
    for k in 0..n {
        let (head, tail) = stages.split_at_mut(k + 1);
        let (st, next) = (&mut head[k], &tail[0]);
        let nx1 = st.nx_next;
        for ((d, f), x) in st.defect[..nx1].iter_mut().zip(&st.fval[..nx1]).zip(&next.z[..nx1]) {
            *d = f - x;
        }
    }
}

pub(super) fn eval_derivatives<P: StageProblem + ?Sized>(p: &P, stages: &mut [Stage]) -> bool {
    let n = stages.len() - 1;
    let mut ok = true;
    let constant = p.dynamics_jacobian_constant();
    for (k, st) in stages.iter_mut().enumerate() {
        let nx = st.dims.nx;
        let (x, u) = st.z.split_at(nx);
        // (written with the accepted trial point's cost, or here)
        if !std::mem::take(&mut st.grad_ready) {
            p.cost_gradient(k, x, u, &mut st.grad);
        }
        if k < n && !(constant && st.fjac_ready) {
            p.dynamics_jacobian(k, x, u, &mut st.fjac);
            ok &= all_finite(&st.fjac);
            st.fjac_ready = true;
        }
        let (nz, ng) = (st.dims.nz(), st.dims.ng);
        let grow = &mut st.grow[..ng * nz];
        // (written with the accepted trial point's rows, or here)
        let ready = std::mem::take(&mut st.grow_ready);
        if !ready && !p.constraints_jacobian_by_rows(k, x, u, grow) {
            let gjac = &mut st.gjac[..ng * nz];
            p.constraints_jacobian(k, x, u, gjac);
            with_width!(nz, |w| copy_by_rows(w, gjac, ng, grow));
        }
        ok &= all_finite(&st.grad) && all_finite(grow);
        if st.any_fixed {
            // a fixed control is a parameter: no gradient, no coupling in the Newton step
            let nx1 = st.nx_next;
            for a in (0..nz).filter(|&a| st.fixed[a]) {
                st.grad[a] = 0.0;
                st.fjac[a * nx1..(a + 1) * nx1].fill(0.0);
                for row in grow.chunks_exact_mut(nz) {
                    row[a] = 0.0;
                }
            }
        }
    }
    ok
}

pub(super) fn eval_hessian<P: StageProblem + ?Sized>(p: &P, stages: &mut [Stage]) -> bool {
    let n = stages.len() - 1;
    let mut ok = true;
    for k in 0..=n {
        let (head, tail) = stages.split_at_mut(k + 1);
        let st = &mut head[k];
        let pi_next: &[f64] = if k < n { &tail[0].pi } else { &[] };
        let nx = st.dims.nx;
        let (x, u) = st.z.split_at(nx);
        p.lagrangian_hessian(k, x, u, 1.0, pi_next, &st.rows.lam[..st.dims.ng], &mut st.hess);
        ok &= all_finite(&st.hess);
        if st.any_fixed {
            let nz = st.z.len();
            for a in (0..nz).filter(|&a| st.fixed[a]) {
                for b in 0..nz {
                    st.hess[a + b * nz] = 0.0;
                    st.hess[b + a * nz] = 0.0;
                }
                st.hess[a + a * nz] = 1.0;
            }
        }
    }
    ok
}
