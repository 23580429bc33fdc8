//! The Newton step: the inequality rows condensed into each stage (`G^T Sigma G`), the reduced
//! stage system for the Riccati recursion, its right-hand side, and the rows' steps recovered
//! with their fraction-to-the-boundary lengths.

use crate::dense::*;
use crate::fold::{fold_hessian, rows_times, rows_transposed_times};
use crate::riccati;
use crate::settings::Settings;
use crate::shape::{with_shape, with_width, Shape, Width};
use crate::workspace::Stage;

/// The Newton step for a new barrier parameter `mu` on the factorisation already made: the
/// rows' terms `c` again (with the stored second-order corrections; the weights are the
/// factorisation's), the right-hand side, the back-substitution.
pub(super) fn resolve(stages: &mut [Stage], mu: f64) {
    condense_rows_rhs(stages, mu);
    build_rhs(stages);
    riccati::solve(stages);
}

/// Iterative refinement of the Newton step (`refinement_steps`) once the barrier parameter is at
/// most `refine_mu_max`.
pub(super) fn refine_step(stages: &mut [Stage], set: &Settings, mu: f64) {
    if mu <= set.refine_mu_max {
        for _ in 0..set.refinement_steps {
            riccati::refine(stages);
        }
    }
}

/// Per row: `dlam = sigma (G dz + c)` (see the module docs of `workspace`); `sigma` sees the
/// slack as at least `slack_floor` ([`crate::Settings::slack_floor`]).
pub(super) fn condense_rows(stages: &mut [Stage], mu: f64, slack_floor: f64) {
    for st in stages.iter_mut() {
        if st.rows.any_soft {
            condense_stage_rows::<true, true>(&mut st.rows, mu, slack_floor);
        } else {
            condense_stage_rows::<false, true>(&mut st.rows, mu, slack_floor);
        }
    }
}

/// [`condense_rows`]' terms `c` alone for a new `mu` or new second-order corrections: the
/// weights `Sigma` depend on neither, and the factorisation already holds them.
fn condense_rows_rhs(stages: &mut [Stage], mu: f64) {
    for st in stages.iter_mut() {
        if st.rows.any_soft {
            condense_stage_rows::<true, false>(&mut st.rows, mu, 0.0);
        } else {
            condense_stage_rows::<false, false>(&mut st.rows, mu, 0.0);
        }
    }
}

/// [`condense_rows`] of one stage; `SOFT = false` when no row is elastic (no branch per row),
/// `SIGMA = false` keeps the weights as they are.
#[inline(always)]
fn condense_stage_rows<const SOFT: bool, const SIGMA: bool>(r: &mut crate::workspace::Rows, mu: f64, slack_floor: f64) {
    let m = r.m;
    // every row array cut to `m` once: no bounds checks in the loop
    let (g, s, t, lam, zeta) = (&r.g[..m], &r.s[..m], &r.t[..m], &r.lam[..m], &r.zeta[..m]);
    let (corr_s, corr_t, soft, l1, l2) = (&r.corr_s[..m], &r.corr_t[..m], &r.soft[..m], &r.l1[..m], &r.l2[..m]);
    let (sigma, c) = (&mut r.sigma[..m], &mut r.c[..m]);
    for i in 0..m {
        let (s, lam) = (s[i], lam[i]);
        let res = g[i] + s - t[i];
        let (inv_dt, e) = if SOFT && soft[i] {
            let (t, zeta) = (t[i], zeta[i]);
            let mu_t = mu - corr_t[i];
            let rt = l1[i] + l2[i] * t - lam - zeta;
            let inv_dt = 1.0 / (l2[i] + zeta / t);
            (inv_dt, (mu_t / t - zeta - rt) * inv_dt)
        } else {
            (0.0, 0.0)
        };
        if SIGMA {
            sigma[i] = 1.0 / (max_of(slack_floor, s) / lam + inv_dt);
        }
        c[i] = res + (mu - corr_s[i]) / lam - s - e;
    }
}

/// `hred = H + G^T Sigma G + delta I` and the right-hand side ([`build_rhs`]): the stage's
/// inequality rows folded into its block (bound rows touch the diagonal only).
pub(super) fn build_reduced(stages: &mut [Stage], delta: f64) {
    let n = stages.len() - 1;
    for (k, st) in stages.iter_mut().enumerate() {
        let nz = st.dims.nz();
        let ng = st.dims.ng;
        let r = &st.rows;
        // `hred` is the fold's scratch: `regularise` writes it next; the first stage's control
        // block alone (its state is given)
        if k == 0 && n > 0 {
            with_shape!(st.dims.nx, st.dims.nu, st.nx_next, |shape| fold_hessian(
                shape.nz(),
                shape.nx(),
                &st.grow,
                &r.sigma,
                ng,
                &st.hess,
                &mut st.hred,
                &mut st.hbase
            ));
        } else {
            with_width!(nz, |w| fold_hessian(w.nz(), 0, &st.grow, &r.sigma, ng, &st.hess, &mut st.hred, &mut st.hbase));
        }
        for j in ng..r.m {
            let idx = r.bidx[j - ng];
            st.hbase[idx + idx * nz] += r.sigma[j];
        }
    }
    regularise(stages, delta);
    build_rhs(stages);
}

/// `hred = hbase + delta I`: all an inertia-correction retry has to redo before factorising
/// again (`delta` is kept for the refinement's residual).
pub(super) fn regularise(stages: &mut [Stage], delta: f64) {
    for st in stages.iter_mut() {
        let nz = st.dims.nz();
        st.hred.copy_from_slice(&st.hbase);
        if delta > 0.0 {
            for a in 0..nz {
                st.hred[a + a * nz] += delta;
            }
        }
        st.delta = delta;
    }
}

/// `qred = grad + G^T (lam + Sigma c)`: the only part of the reduced system that depends on
/// `mu` (through `c`), so a second right-hand side reuses the factorisation.
pub(super) fn build_rhs(stages: &mut [Stage]) {
    for st in stages.iter_mut() {
        let nz = st.dims.nz();
        let ng = st.dims.ng;
        let r = &st.rows;
        for (y, ((lam, sigma), c)) in st.rowy[..ng].iter_mut().zip(r.lam.iter().zip(&r.sigma).zip(&r.c)) {
            *y = lam + sigma * c;
        }
        with_width!(nz, |w| rows_transposed_times(w, &st.grow, &st.rowy, ng, &mut st.qred));
        // `qred = grad + G^T y` (addition commutes exactly)
        for (q, g) in st.qred.iter_mut().zip(&st.grad) {
            *q += g;
        }
        for j in ng..r.m {
            let b = j - ng;
            st.qred[r.bidx[b]] += r.bsign[b] * (r.lam[j] + r.sigma[j] * r.c[j]);
        }
    }
}

/// No second-order terms: the plain Newton step.
pub(super) fn clear_corrections(stages: &mut [Stage]) {
    for st in stages.iter_mut() {
        let m = st.rows.m;
        st.rows.corr_s[..m].fill(0.0);
        st.rows.corr_t[..m].fill(0.0);
    }
}

/// Row steps from `dz`, with what every caller needs of them next, in the same pass: the
/// longest primal and dual steps keeping `s, t` and `lam, zeta >= (1 - tau)` times their value
/// (fraction to the boundary), or `None` when any part of the step (`dz`, `pi_new`, the row
/// steps) is not finite.
pub(super) fn recover_row_steps(stages: &mut [Stage], mu: f64, tau: f64) -> Option<(f64, f64)> {
    let (mut ap, mut ad): (f64, f64) = (1.0, 1.0);
    let mut finite = true;
    for st in stages.iter_mut() {
        let nz = st.dims.nz();
        let ng = st.dims.ng;
        finite &= all_finite(&st.dz) && all_finite(&st.pi_new);
        with_width!(nz, |w| rows_times(w, &st.grow, &st.dz, ng, &mut st.rowy));
        let r = &mut st.rows;
        let m = r.m;
        for (b, gdz) in st.rowy[ng..m].iter_mut().enumerate() {
            *gdz = r.bsign[b] * st.dz[r.bidx[b]];
        }
        finite &= if r.any_soft {
            stage_row_steps::<true>(r, &st.rowy[..m], mu, tau, &mut ap, &mut ad)
        } else {
            stage_row_steps::<false>(r, &st.rowy[..m], mu, tau, &mut ap, &mut ad)
        };
    }
    finite.then_some((ap, ad))
}

/// [`recover_row_steps`] of one stage's rows from `gdz = G dz`: the steps, the longest lengths
/// folded into `ap`, `ad`, and whether every step is finite. `SOFT = false` when no row is
/// elastic: one branch-free pass for the steps, then one for the lengths.
#[inline(always)]
fn stage_row_steps<const SOFT: bool>(r: &mut crate::workspace::Rows, gdz: &[f64], mu: f64, tau: f64, ap: &mut f64, ad: &mut f64) -> bool {
    let lim = |v: f64, d: f64, a: &mut f64| {
        if d < 0.0 {
            *a = min_of(*a, -tau * v / d);
        }
    };
    let m = r.m;
    let (s, lam, sigma, c) = (&r.s[..m], &r.lam[..m], &r.sigma[..m], &r.c[..m]);
    let (t, zeta, soft, l1, l2) = (&r.t[..m], &r.zeta[..m], &r.soft[..m], &r.l1[..m], &r.l2[..m]);
    let (corr_s, corr_t) = (&r.corr_s[..m], &r.corr_t[..m]);
    let (ds, dlam, dt, dzeta) = (&mut r.ds[..m], &mut r.dlam[..m], &mut r.dt[..m], &mut r.dzeta[..m]);
    let gdz = &gdz[..m];
    // `x * 0` is zero for a finite `x` and NaN otherwise (see `all_finite`)
    let mut nan = 0.0;
    for i in 0..m {
        let (s, lam) = (s[i], lam[i]);
        let dl = sigma[i] * (gdz[i] + c[i]);
        let dsi = (mu - corr_s[i]) / lam - s - (s / lam) * dl;
        (dlam[i], ds[i]) = (dl, dsi);
        nan += dl * 0.0 + dsi * 0.0;
        if SOFT && soft[i] {
            let (t, zeta) = (t[i], zeta[i]);
            let mu_t = mu - corr_t[i];
            let rt = l1[i] + l2[i] * t - lam - zeta;
            let dti = (dl + mu_t / t - zeta - rt) / (l2[i] + zeta / t);
            let dzetai = mu_t / t - zeta - (zeta / t) * dti;
            (dt[i], dzeta[i]) = (dti, dzetai);
            nan += dti * 0.0 + dzetai * 0.0;
        } else {
            dt[i] = 0.0;
            dzeta[i] = 0.0;
        }
    }
    for i in 0..m {
        lim(s[i], ds[i], ap);
        lim(lam[i], dlam[i], ad);
        if SOFT && soft[i] {
            lim(t[i], dt[i], ap);
            lim(zeta[i], dzeta[i], ad);
        }
    }
    nan == 0.0
}

/// Exchanges the Newton direction, the defects and the row terms `c` with their `_keep`
/// copies: before a correction (which then reads the originals from `_keep`), and to undo a
/// refused one.
pub(super) fn exchange_step(stages: &mut [Stage]) {
    use std::mem::swap;
    for st in stages.iter_mut() {
        swap(&mut st.dz, &mut st.dz_keep);
        swap(&mut st.pi_new, &mut st.pi_keep);
        swap(&mut st.defect, &mut st.defect_keep);
        let r = &mut st.rows;
        swap(&mut r.ds, &mut r.ds_keep);
        swap(&mut r.dlam, &mut r.dlam_keep);
        swap(&mut r.dt, &mut r.dt_keep);
        swap(&mut r.dzeta, &mut r.dzeta_keep);
        swap(&mut r.c, &mut r.c_keep);
    }
}
