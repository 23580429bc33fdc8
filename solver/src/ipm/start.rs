//! The starting point: a cold start's rolled-out states and pushed slacks, a warm start's
//! stored point (returned as it is when it already solves the problem).

use crate::dense::*;
use crate::info::Status;
use crate::problem::StageProblem;
use crate::settings::Settings;
use crate::solver::Solver;
use crate::workspace::Stage;
use super::eval::{eval_derivatives, eval_point};
use super::kkt::{errors, Errors};

impl Solver {
    /// Loads bounds and row kinds (every row elastic with `elastic`), sets `x_0`, builds the
    /// starting point. Returns the errors of a warm start's stored point when it meets the
    /// convergence test as it is ([`Settings::accept_converged_start`]).
    pub(super) fn prepare<P: StageProblem + ?Sized>(&mut self, p: &P, warm: bool, elastic: bool) -> Result<Option<Errors>, Status> {
        let rows = elastic.then_some(self.settings.elastic_penalty);
        if self.settings.validate().is_err() || !self.ws.fits(p) || !self.ws.load_rows(p, rows, warm) {
            return Err(Status::NumericalError);
        }
        for st in self.ws.stages.iter_mut() {
            st.fjac_ready = false;
        }
        for st in self.ws.stages.iter_mut().filter(|st| st.any_fixed) {
            for i in 0..st.z.len() {
                if st.fixed[i] {
                    st.z[i] = st.fixed_at[i];
                }
            }
        }
        let st0 = &mut self.ws.stages[0];
        let nx0 = st0.dims.nx;
        p.initial_state(&mut st0.z[..nx0]);
        if !all_finite(&st0.z[..nx0]) {
            return Err(Status::NumericalError);
        }
        let n = self.ws.horizon();
        if !warm {
            // roll the states out through the dynamics from the stored controls
            for k in 0..n {
                let (head, tail) = self.ws.stages.split_at_mut(k + 1);
                let (st, next) = (&mut head[k], &mut tail[0]);
                for v in st.z.iter_mut() {
                    if !v.is_finite() {
                        *v = 0.0;
                    }
                }
                let nx = st.dims.nx;
                let nx1 = st.nx_next;
                p.dynamics(k, &st.z[..nx], &st.z[nx..], &mut next.z[..nx1]);
                for v in next.z[..nx1].iter_mut() {
                    if !v.is_finite() {
                        *v = 0.0;
                    }
                }
                next.pi.fill(0.0);
            }
        }
        if !eval_point(p, &mut self.ws.stages, true) {
            return Err(Status::NumericalError);
        }
        if warm && self.settings.accept_converged_start {
            if let Some(err) = converged_start(p, &mut self.ws.stages, &self.settings) {
                return Ok(Some(err));
            }
        }
        let push = self.settings.bound_push;
        let mu = if warm { self.settings.mu_init_warm } else { self.settings.mu_init };
        // the relative difference above which a stored slack is stale (none: keep every one)
        let ratio = self.settings.warm_slack_ratio;
        let stale_above = ratio.is_finite().then(|| 1.0 - 1.0 / ratio);
        for st in self.ws.stages.iter_mut() {
            let r = &mut st.rows;
            for i in 0..r.m {
                if warm && !r.fresh[i] {
                    let floor = push.min(1e-3).max(mu);
                    if !r.soft[i] && stale_above.is_some_and(|f| stale_slack(r.g[i], r.s[i], f, push)) {
                        r.s[i] = (-r.g[i]).max(floor);
                    }
                    r.s[i] = r.s[i].max(floor);
                    r.lam[i] = r.lam[i].max(mu / r.s[i]).min(1e8);
                    if r.soft[i] {
                        let tmin = (r.g[i] + r.s[i]).max(0.0);
                        r.t[i] = r.t[i].max(floor).max(tmin);
                        // an elastic row's multiplier stays below its penalty (l1 + l2 t = lam + zeta)
                        r.lam[i] = r.lam[i].min(r.l1[i] + r.l2[i] * r.t[i]).max(mu / r.s[i]);
                        r.zeta[i] = r.zeta[i].max(mu / r.t[i]);
                    } else {
                        r.t[i] = 0.0;
                        r.zeta[i] = 0.0;
                    }
                } else {
                    init_row(r, i, push, mu);
                }
            }
        }
        Ok(None)
    }
}

/// The errors of a warm start's stored point, before its slacks are pushed off the boundary,
/// when that point meets the convergence test on the problem now loaded: the re-solve of a
/// problem whose solution is stored (a planner's cycle from the state its last plan started
/// at). `None` when a row is new, a dynamics defect is above `tol_primal` (a moved `x_0`: the
/// test is then not worth its derivatives) or the test fails; the derivatives evaluated for it
/// are then kept for the first iteration, since the push moves no primal variable.
fn converged_start<P: StageProblem + ?Sized>(p: &P, stages: &mut [Stage], set: &Settings) -> Option<Errors> {
    let n = stages.len() - 1;
    let moved = stages[..n].iter().any(|st| !(norm_inf(&st.defect[..st.nx_next]) <= set.tol_primal));
    if moved || stages.iter().any(|st| st.rows.fresh[..st.rows.m].iter().any(|&f| f)) {
        return None;
    }
    // a hard row's elastic part (stored by an elastic solve) is no part of this problem: its
    // residual is `g + s`, as the push below sets it
    for st in stages.iter_mut() {
        let r = &mut st.rows;
        for i in (0..r.m).filter(|&i| !r.soft[i]) {
            (r.t[i], r.zeta[i]) = (0.0, 0.0);
        }
    }
    if !eval_derivatives(p, stages) {
        return None;
    }
    let err = errors(stages, 0.0);
    if err.converged(set) {
        return Some(err);
    }
    for st in stages.iter_mut() {
        (st.grad_ready, st.grow_ready) = (true, true);
    }
    None
}

/// A warm start's stored slack `s` of a hard row whose value is now `g` no longer describes
/// the row ([`crate::Settings::warm_slack_ratio`] `r`): the row holds (`-g > 0`), and `s` and
/// `-g` differ by more than the factor `r`, a relative difference above `1 - 1/r`, and by more
/// than `push`. A violated row keeps its slack: none closes its residual, and the stored one
/// keeps the slack off its boundary.
fn stale_slack(g: f64, s: f64, stale_above: f64, push: f64) -> bool {
    let v = -g;
    v > 0.0 && (s - v).abs() > stale_above * s.max(v).max(push)
}

/// Starting slack, elastic variable and multipliers of row `i` (`g + s - t = 0` holds).
pub(super) fn init_row(r: &mut crate::workspace::Rows, i: usize, push: f64, mu: f64) {
    let g = r.g[i];
    if r.soft[i] {
        r.t[i] = g.max(0.0) + push;
        r.s[i] = r.t[i] - g;
        r.zeta[i] = mu / r.t[i];
    } else {
        r.s[i] = (-g).max(push);
        r.t[i] = 0.0;
        r.zeta[i] = 0.0;
    }
    r.lam[i] = mu / r.s[i];
}
