//! Test support: one Newton step without a line search, and a view of a stage's step.

use crate::info::Status;
use crate::problem::StageProblem;
use crate::riccati;
use crate::solver::Solver;
use super::eval::{eval_derivatives, eval_hessian};
use super::newton::{build_reduced, clear_corrections, condense_rows, recover_row_steps};

/// Read-only view of one stage's rows and Newton step, for checking the structured step
/// against a dense factorisation of the full KKT system in tests.
#[doc(hidden)]
pub struct StageStepView<'a> {
    pub dz: &'a [f64],
    /// new dynamics multiplier `pi_k + dpi_k` (stage `k >= 1`)
    pub pi_new: &'a [f64],
    /// rows: first the user rows, then bound rows (`bidx`, `bsign`, `bval`)
    pub m: usize,
    pub bidx: &'a [usize],
    pub bsign: &'a [f64],
    pub bval: &'a [f64],
    pub soft: &'a [bool],
    pub l1: &'a [f64],
    pub l2: &'a [f64],
    pub g: &'a [f64],
    pub s: &'a [f64],
    pub lam: &'a [f64],
    pub t: &'a [f64],
    pub zeta: &'a [f64],
    pub ds: &'a [f64],
    pub dlam: &'a [f64],
    pub dt: &'a [f64],
    pub dzeta: &'a [f64],
}

impl Solver {
    /// Builds the cold starting point and computes one Newton step at barrier `mu` with
    /// regularisation `delta` (no line search, the iterate is not moved). Test support.
    #[doc(hidden)]
    pub fn debug_newton_step<P: StageProblem + ?Sized>(&mut self, p: &P, mu: f64, delta: f64) -> Result<(), Status> {
        self.settings.mu_init = mu;
        self.prepare(p, false, false)?;
        self.debug_step(p, mu, delta)
    }

    /// As [`Solver::debug_newton_step`], but from the stored primal-dual iterate the way
    /// `solve_warm` starts (stored states, so dynamics defects can be non-zero, and stored
    /// multipliers). Test support.
    #[doc(hidden)]
    pub fn debug_newton_step_warm<P: StageProblem + ?Sized>(&mut self, p: &P, mu: f64, delta: f64) -> Result<(), Status> {
        self.settings.mu_init_warm = mu;
        self.prepare(p, true, false)?;
        self.debug_step(p, mu, delta)
    }

    pub(super) fn debug_step<P: StageProblem + ?Sized>(&mut self, p: &P, mu: f64, delta: f64) -> Result<(), Status> {
        if !eval_derivatives(p, &mut self.ws.stages) || !eval_hessian(p, &mut self.ws.stages) {
            return Err(Status::NumericalError);
        }
        clear_corrections(&mut self.ws.stages);
        // the exact Newton step, whatever `slack_floor` is (the tests compare it with a dense KKT solve)
        condense_rows(&mut self.ws.stages, mu, 0.0);
        build_reduced(&mut self.ws.stages, delta);
        riccati::factor(&mut self.ws.stages).map_err(|_| Status::NumericalError)?;
        riccati::solve(&mut self.ws.stages);
        recover_row_steps(&mut self.ws.stages, mu, 1.0);
        Ok(())
    }

    #[doc(hidden)]
    pub fn debug_stage_step(&self, k: usize) -> StageStepView<'_> {
        let st = &self.ws.stages[k];
        let r = &st.rows;
        let m = r.m;
        let nb = m - st.dims.ng;
        StageStepView {
            dz: &st.dz,
            pi_new: &st.pi_new,
            m,
            bidx: &r.bidx[..nb],
            bsign: &r.bsign[..nb],
            bval: &r.bval[..nb],
            soft: &r.soft[..m],
            l1: &r.l1[..m],
            l2: &r.l2[..m],
            g: &r.g[..m],
            s: &r.s[..m],
            lam: &r.lam[..m],
            t: &r.t[..m],
            zeta: &r.zeta[..m],
            ds: &r.ds[..m],
            dlam: &r.dlam[..m],
            dt: &r.dt[..m],
            dzeta: &r.dzeta[..m],
        }
    }
}
