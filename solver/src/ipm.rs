//! The interior-point iteration: evaluation, row condensation, inertia-corrected Newton step,
//! fraction-to-boundary rule, L1-merit line search, barrier update, termination, and the
//! elastic fallback for locally infeasible problems.

use std::time::Instant;

use crate::dense::*;
use crate::fold::{copy_by_rows, fold_hessian, rows_times, rows_transposed_times};
use crate::info::{Info, Status, Work};
use crate::problem::StageProblem;
use crate::riccati;
use crate::settings::{LineSearch, MuStrategy, Settings};
use crate::shape::{with_shape, with_width, Shape, Width};
use crate::solver::Solver;
use crate::workspace::Stage;

/// `kappa_Sigma` of IPOPT: keeps each row multiplier within a factor of `mu / s`.
const KAPPA_SIGMA: f64 = 1e10;
/// Primal residual below which an iterate counts for the progress test (`Settings::stall_iter`).
const NEARLY_FEASIBLE: f64 = 1e-4;
/// Smallest barrier parameter (IPOPT's `mu_min`): below it the row weights `Sigma` pass
/// 1e20 and the Newton steps are round-off.
const MU_MIN: f64 = 1e-11;
/// Merit line search: an accepted step shorter than this relaxes the penalty `nu` at the next
/// iteration (see `iterate`).
const NU_RELAX_ALPHA: f64 = 1e-2;
/// A step at least this long (primal and dual) counts as a full Newton step for the
/// round-off test at the acceptable level (`tau`'s fraction to the boundary is `1 - mu`).
const FULL_STEP: f64 = 0.99;
/// Scaling threshold of the optimality error (IPOPT's `s_max`).
const S_MAX: f64 = 100.0;
/// Filter margins and switching-condition exponents (IPOPT's defaults).
const GAMMA_THETA: f64 = 1e-5;
const GAMMA_PHI: f64 = 1e-8;
const S_THETA: f64 = 1.1;
const S_PHI: f64 = 2.3;

/// How an inner run of iterations ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Outcome {
    Done(Status),
    /// no progress towards feasibility: the hard problem looks locally infeasible
    LooksInfeasible,
}

/// Residual norms of the current iterate.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Errors {
    primal: f64,
    dual: f64,
    /// complementarity against 0 and against mu
    compl0: f64,
    compl_mu: f64,
    s_d: f64,
    s_c: f64,
}

impl Errors {
    fn kkt(&self, mu_term: bool) -> f64 {
        let c = if mu_term { self.compl_mu } else { self.compl0 };
        (self.dual / self.s_d).max(c / self.s_c).max(self.primal)
    }

    /// The convergence test: `tol` on the scaled KKT error and on the dual residual,
    /// `tol_primal` on the infeasibility.
    fn converged(&self, set: &Settings) -> bool {
        self.kkt(false) <= set.tol && self.primal <= set.tol_primal && self.dual / self.s_d <= set.tol
    }
}

/// What a trial point of the line search is measured against.
struct TrialReference {
    theta0: f64,
    phi0: f64,
    dphi: f64,
    merit0: f64,
    dmerit: f64,
    theta_max: f64,
    theta_min: f64,
}

impl Solver {
    /// Cold start: the stored controls (zeros unless set) are kept, states are rolled out
    /// through the dynamics from `x_0`, multipliers are reset.
    pub fn solve<P: StageProblem + ?Sized>(&mut self, p: &P) -> Info {
        self.run(p, false)
    }

    /// Warm start from the stored primal-dual iterate (the previous solution, possibly
    /// [`Solver::shift`]ed). Falls back to a cold start when there is none. A stored point that
    /// already solves `p` is returned with no iteration
    /// ([`Settings::accept_converged_start`](crate::Settings::accept_converged_start)).
    pub fn solve_warm<P: StageProblem + ?Sized>(&mut self, p: &P) -> Info {
        let warm = self.has_iterate;
        self.run(p, warm)
    }

    fn run<P: StageProblem + ?Sized>(&mut self, p: &P, warm: bool) -> Info {
        let start = Instant::now();
        let mut info = Info::default();
        self.work = Work::default();
        self.settled = None;
        let elastic_start = self.settings.elastic_start && self.settings.elastic_fallback;
        // a stored point that solves the problem already (`accept_converged_start`) keeps the
        // barrier parameter the last solve ended with; on the all-elastic problem it is then
        // only classified, as the elastic phase classifies its optimum
        let mut elastic_converged = false;
        let outcome = self.prepare(p, warm, elastic_start).map(|converged| match converged {
            // no iteration and no polishing (the last solve's polish, when on, was tried here)
            Some(err) if !elastic_start => {
                self.settled = Some(err);
                Outcome::Done(Status::Optimal)
            }
            Some(_) => {
                elastic_converged = true;
                Outcome::LooksInfeasible
            }
            None => {
                self.mu = if warm { self.settings.mu_init_warm } else { self.settings.mu_init };
                self.nu = 1.0;
                if elastic_start { Outcome::LooksInfeasible } else { self.iterate(p, start, &mut info.iterations) }
            }
        });
        let mut status = match outcome {
            Ok(Outcome::Done(s)) => s,
            Ok(Outcome::LooksInfeasible) => Status::Infeasible,
            Err(s) => s,
        };
        if outcome == Ok(Outcome::LooksInfeasible) && self.settings.elastic_fallback {
            info.elastic = true;
            status = self.elastic_resolve(p, start, &mut info.iterations, elastic_start, elastic_converged);
            // (its errors were of the elastic problem)
            self.settled = None;
        }
        self.has_iterate = outcome.is_ok();
        self.fill_info(p, &mut info, status, start);
        self.info = info;
        info
    }

    /// Loads bounds and row kinds (every row elastic with `elastic`), sets `x_0`, builds the
    /// starting point. Returns the errors of a warm start's stored point when it meets the
    /// convergence test as it is ([`Settings::accept_converged_start`]).
    fn prepare<P: StageProblem + ?Sized>(&mut self, p: &P, warm: bool, elastic: bool) -> Result<Option<Errors>, Status> {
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

    /// The main loop on the current row kinds. `iters` counts across calls.
    fn iterate<P: StageProblem + ?Sized>(&mut self, p: &P, start: Instant, iters: &mut usize) -> Outcome {
        let set = self.settings.clone();
        // the last line search took its first point: the next one asks for the rows' Jacobian
        // with its first point (wasted when that point is refused, as in long crawls)
        let mut first_taken = true;
        if !eval_derivatives(p, &mut self.ws.stages) {
            return Outcome::Done(Status::NumericalError);
        }
        let mut delta_last = 0.0_f64;
        let mut stall = 0usize;
        self.filter.clear();
        let (mut filter_ready, mut theta_max, mut theta_min) = (false, f64::INFINITY, 0.0);
        // the predictor-corrector's safeguard: after a failed line search or repeated short
        // steps it hands over to the monotone rule from the current mu (IPOPT's free/fixed modes).
        // Handing back once the monotone rule has solved a barrier problem was tried: 36 -> 30
        // iterations on the bench's N = 20 walk, but a sixth more instructions per iteration at
        // N = 50 with obstacles, where the predictor-corrector's two solves then run again.
        let mut strategy = set.mu_strategy;
        // the barrier's floor: a tenth of the tolerance, never below IPOPT's `mu_min`
        let mu_floor = (set.tol / 10.0).max(MU_MIN);
        // the barrier parts and the infeasibility at the current point, once it is an accepted
        // trial point (the same numbers, computed once)
        let mut current: Option<(BarrierParts, f64)> = None;
        let mut short_steps = 0usize;
        let mut nu_relax = false;
        let mut acceptable = 0usize;
        // the acceptable level's round-off test (`acceptable_stall_iter`): steps in a row that did
        // not halve the smallest error there, and whether the last step was a full one
        let (mut flat, mut acceptable_best, mut last_full) = (0usize, f64::INFINITY, false);
        // the barrier parameter of the last step, and whether the step before had it too
        let (mut last_mu, mut mu_steady) = (f64::NAN, false);
        // progress test at nearly feasible points: the KKT error to beat, and the number of such
        // iterations since it was set
        let (mut progress_best, mut no_progress) = (f64::INFINITY, 0usize);
        // the stages' Hessians are this solve's (of the step before): the precision floor's
        let mut hess_known = false;
        loop {
            let mut err = errors(&mut self.ws.stages, self.mu);
            if err.converged(&set) {
                return self.settle(p, err, Status::Optimal);
            }
            // only the dual residual misses `tol`, and only by what rounding leaves of it
            if set.dual_floor_factor > 0.0
                && hess_known
                && err.primal <= set.tol.min(set.tol_primal)
                && err.compl0 / err.s_c <= set.tol
                && dual_beyond_floor(&self.ws.stages, set.dual_floor_factor) / err.s_d <= set.tol
            {
                return self.settle(p, err, Status::Acceptable);
            }
            if err.kkt(false) <= set.acceptable_tol && err.primal <= set.tol_primal {
                acceptable += 1;
                // the round-off floor: full steps at an unchanged barrier parameter that no
                // longer halve the error (after mu falls, the error follows the central path)
                flat = if last_full && mu_steady && err.kkt(false) > 0.5 * acceptable_best { flat + 1 } else { 0 };
                acceptable_best = acceptable_best.min(err.kkt(false));
                let flat_stop = set.acceptable_stall_iter > 0 && flat >= set.acceptable_stall_iter;
                if flat_stop || (set.acceptable_iter > 0 && acceptable >= set.acceptable_iter) {
                    return self.settle(p, err, Status::Acceptable);
                }
            } else {
                (acceptable, flat, acceptable_best) = (0, 0, f64::INFINITY);
            }
            // (the infeasibility test covers the other points)
            if err.primal <= NEARLY_FEASIBLE {
                if err.kkt(false) <= 0.5 * progress_best {
                    (progress_best, no_progress) = (err.kkt(false), 0);
                } else {
                    no_progress += 1;
                    if set.stall_iter > 0 && no_progress >= set.stall_iter {
                        return Outcome::Done(Status::Stalled);
                    }
                }
            }
            // barrier update (possibly several in a row, as IPOPT)
            match strategy {
                MuStrategy::Monotone => {
                    while err.kkt(true) <= set.kappa_epsilon * self.mu && self.mu > mu_floor {
                        let next = mu_floor.max((set.kappa_mu * self.mu).min(self.mu.powf(set.theta_mu)));
                        let next = next.max(set.mu_primal_floor * err.primal);
                        if next >= self.mu {
                            break;
                        }
                        self.mu = next;
                        err = errors(&mut self.ws.stages, self.mu);
                        self.filter.clear();
                    }
                }
                MuStrategy::Adaptive => {
                    let (avg, min) = complementarity_stats(&self.ws.stages);
                    if avg > 0.0 {
                        let xi = (min / avg).clamp(1e-12, 1.0);
                        let sigma = 0.1 * (0.05 * (1.0 - xi) / xi).min(2.0).powi(3);
                        let mu_new = mu_floor.max(sigma * avg).min(1e5);
                        if mu_new != self.mu {
                            self.filter.clear();
                        }
                        self.mu = mu_new;
                    }
                }
                MuStrategy::PredictorCorrector => {} // chosen after the affine step below
            }
            if *iters >= set.max_iter {
                return Outcome::Done(Status::MaxIterations);
            }
            // (no clock read without a limit: a tenth of a microsecond per iteration)
            if set.time_limit.is_finite() && start.elapsed().as_secs_f64() > set.time_limit {
                return Outcome::Done(Status::TimeLimit);
            }
            *iters += 1;
            if !eval_hessian(p, &mut self.ws.stages) {
                return Outcome::Done(Status::NumericalError);
            }
            hess_known = true;
            let pc = strategy == MuStrategy::PredictorCorrector;
            // at the barrier's floor after a full step, Mehrotra's centring has nothing left to
            // choose (it would pick the floor again): the plain Newton step at the floor, one
            // back-substitution instead of the predictor's and the corrector's
            let at_floor = pc && set.newton_at_floor && last_full && self.mu <= mu_floor;
            let predict = pc && !at_floor;
            clear_corrections(&mut self.ws.stages);
            // the predictor: the affine-scaling direction (mu = 0)
            condense_rows(&mut self.ws.stages, if predict { 0.0 } else { self.mu }, set.slack_floor);
            // inertia correction: IPOPT's delta_w schedule
            let mut delta = 0.0_f64;
            build_reduced(&mut self.ws.stages, delta);
            loop {
                if delta > 0.0 {
                    regularise(&mut self.ws.stages, delta);
                }
                if riccati::factor(&mut self.ws.stages).is_ok() {
                    break;
                }
                delta = if delta == 0.0 {
                    if delta_last == 0.0 { set.delta_w_first } else { (delta_last / 3.0).max(set.delta_w_min) }
                } else if delta_last == 0.0 {
                    delta * 100.0
                } else {
                    delta * 8.0
                };
                if delta > set.delta_w_max {
                    return Outcome::Done(Status::NumericalError);
                }
            }
            if delta > 0.0 {
                delta_last = delta;
            }
            riccati::solve(&mut self.ws.stages);
            self.work.back_substitutions += 1;
            // the affine step's longest lengths (`tau = 1`), which set the centring
            let mut affine = (0.0, 0.0);
            if predict {
                let Some(lengths) = recover_row_steps(&mut self.ws.stages, 0.0, 1.0) else {
                    return Outcome::Done(Status::NumericalError);
                };
                affine = lengths;
                let mu_new = mehrotra_mu(&mut self.ws.stages, affine, mu_floor);
                if mu_new != self.mu {
                    self.filter.clear();
                }
                self.mu = mu_new;
                // the corrector: same factorisation, new right-hand side
                resolve(&mut self.ws.stages, self.mu);
                self.work.back_substitutions += 1;
            }
            let mu = self.mu;
            let tau = set.tau_min.max(1.0 - mu);
            let Some(mut lengths) = self.refined_row_steps(mu, tau) else {
                return Outcome::Done(Status::NumericalError);
            };
            // the corrector's safeguard: a second-order term that cuts the affine step short is
            // dropped (the centred Newton step with the same mu)
            let f = set.corrector_safeguard;
            if predict && (lengths.0 < f * affine.0 || lengths.1 < f * affine.1) {
                clear_corrections(&mut self.ws.stages);
                resolve(&mut self.ws.stages, mu);
                self.work.back_substitutions += 1;
                let Some(centred) = self.refined_row_steps(mu, tau) else {
                    return Outcome::Done(Status::NumericalError);
                };
                lengths = centred;
            }
            let (alpha_p_max, alpha_d) = lengths;

            // line search on theta = |c|_1 and the barrier objective phi
            let (parts0, theta0) = current.unwrap_or_else(|| (barrier_parts(&self.ws.stages), primal_l1(&self.ws.stages)));
            let (phi0, dphi) = (parts0.phi(mu), barrier_slope(&self.ws.stages, mu));
            if !filter_ready {
                theta_max = 1e4 * theta0.max(1.0);
                theta_min = 1e-4 * theta0.max(1.0);
                filter_ready = true;
            }
            let alpha_min = {
                let a = if dphi < 0.0 {
                    GAMMA_THETA.min(GAMMA_PHI * theta0 / -dphi).min(theta0.powf(S_THETA) / (-dphi).powf(S_PHI))
                } else {
                    GAMMA_THETA
                };
                (0.05 * a).max(set.alpha_min)
            };
            // exact L1 merit: nu >= grad_phi^T d / ((1 - rho) |c|_1), rho = 0.1 (Nocedal & Wright 18.36)
            if set.line_search == LineSearch::Merit && theta0 > 0.0 && dphi > 0.0 {
                let nu_req = dphi / (0.9 * theta0);
                if nu_req > self.nu {
                    self.nu = nu_req.max(1.5 * self.nu);
                }
            } else if nu_relax {
                // The last step was short although phi descends without the penalty's help: a
                // large nu from early iterations weighs the rows' curvature along the step
                // (|c|_1 grows as alpha^2) against a tiny |c|_1 and keeps every step short.
                // A tenth of it (at least 1) still gives descent here.
                self.nu = (self.nu / 10.0).max(1.0);
            }
            let merit0 = phi0 + self.nu * theta0;
            let dmerit = dphi - self.nu * theta0;
            let reference = TrialReference { theta0, phi0, dphi, merit0, dmerit, theta_max, theta_min };
            let mut alpha = alpha_p_max;
            let mut alpha_d = alpha_d;
            let mut soc_tried = !set.second_order_correction;
            let trials_before = self.work.trial_points;
            let mut trial = (parts0, theta0);
            let accepted = loop {
                self.work.trial_points += 1;
                // the first point, mostly the accepted one, with the rows' Jacobian
                let with_jacobian = first_taken && alpha == alpha_p_max;
                let theta = if let Some(point) = trial_point(p, &mut self.ws.stages, alpha, with_jacobian) {
                    trial = point;
                    if self.acceptable_trial(&reference, alpha, trial.1, trial.0.phi(mu)) {
                        break true;
                    }
                    trial.1
                } else {
                    f64::INFINITY
                };
                // The full step was refused: the rows' curvature (the Maratos effect). Correct
                // the step for the residuals at the trial point with the same factorisation,
                // and test the corrected point. IPOPT tries this only when the infeasibility
                // did not fall; a step that lowers it can still be refused by the merit for
                // its curvature (straight walks at N = 10: 29 iterations that way, 15 this way).
                // Not for a step the boundary already cut short (`soc_min_step`): it was refused
                // for the barrier, not for the rows' curvature.
                if !soc_tried && alpha == alpha_p_max && alpha >= set.soc_min_step && theta.is_finite() {
                    soc_tried = true;
                    self.work.second_order_corrections += 1;
                    self.work.back_substitutions += 1;
                    if let Some((alpha_soc, alpha_d_soc)) = self.second_order_step(alpha, mu, tau) {
                        self.work.trial_points += 1;
                        if let Some(point) = trial_point(p, &mut self.ws.stages, alpha_soc, false) {
                            trial = point;
                            // judged with the original step's length, as IPOPT does
                            if self.acceptable_trial(&reference, alpha, trial.1, trial.0.phi(mu)) {
                                (alpha, alpha_d) = (alpha_soc, alpha_d_soc);
                                break true;
                            }
                        }
                        exchange_step(&mut self.ws.stages);
                    }
                }
                alpha *= 0.5;
                let floor = if set.line_search == LineSearch::Filter { alpha_min } else { set.alpha_min };
                if alpha < floor {
                    break false;
                }
            };
            if pc && (!accepted || alpha < 0.05) {
                short_steps += if accepted { 1 } else { usize::MAX / 2 };
                if short_steps >= 3 {
                    strategy = MuStrategy::Monotone;
                    self.mu = self.mu.max(set.mu_primal_floor * err.primal);
                    self.filter.clear();
                    if !accepted {
                        continue;
                    }
                }
            } else {
                short_steps = 0;
            }
            if !accepted {
                // no acceptable point along the Newton direction: restoration is needed; at a
                // feasible point already at the acceptable level, that level is the answer
                // (IPOPT's "solved to acceptable level" when restoration fails)
                let e = errors(&mut self.ws.stages, mu);
                return if e.primal > set.tol_primal {
                    Outcome::LooksInfeasible
                } else if set.acceptable_iter > 0 && e.kkt(false) <= set.acceptable_tol {
                    Outcome::Done(Status::Acceptable)
                } else {
                    Outcome::Done(Status::NumericalError)
                };
            }
            first_taken = alpha == alpha_p_max;
            nu_relax = set.line_search == LineSearch::Merit && alpha < NU_RELAX_ALPHA;
            accept_trial(&mut self.ws.stages, alpha, alpha_d, mu);
            last_full = alpha >= FULL_STEP && alpha_d >= FULL_STEP;
            (mu_steady, last_mu) = (mu == last_mu, mu);
            current = Some(trial);
            if !eval_derivatives(p, &mut self.ws.stages) {
                return Outcome::Done(Status::NumericalError);
            }
            let theta1 = trial.1;
            if set.verbose {
                // (`ls`: the line search's trial points, IPOPT's column; `max`: the boundary's
                // primal step length, where the line search started)
                eprintln!(
                    "iter {:3} mu {:.2e} theta {:.3e} dual {:.3e} alpha {:.2e}/{:.2e} delta {:.1e} ls {} max {:.2e}",
                    *iters, mu, theta1, err.dual, alpha, alpha_d, delta, self.work.trial_points - trials_before, alpha_p_max
                );
            }
            // local infeasibility: infeasibility no longer decreasing while steps are tiny,
            // or the penalty needed for descent explodes
            if theta1 > set.tol_primal && theta1 > 0.999 * theta0 && alpha < 1e-2 {
                stall += 1;
                if stall >= set.infeasible_stall_iter {
                    return Outcome::LooksInfeasible;
                }
            } else {
                stall = 0;
            }
        }
    }

    /// The Newton step's refinement (`refinement_steps`, once `mu <= refine_mu_max`) and its
    /// row steps with their longest lengths ([`recover_row_steps`]).
    fn refined_row_steps(&mut self, mu: f64, tau: f64) -> Option<(f64, f64)> {
        refine_step(&mut self.ws.stages, &self.settings, mu);
        recover_row_steps(&mut self.ws.stages, mu, tau)
    }

    /// The line search's test of a trial point with infeasibility `theta` and barrier
    /// objective `phi` at step length `alpha` (merit: Armijo on the exact L1 merit; filter:
    /// IPOPT's switching condition, Armijo on `phi` or sufficient decrease against the filter).
    fn acceptable_trial(&mut self, r: &TrialReference, alpha: f64, theta: f64, phi: f64) -> bool {
        let set = &self.settings;
        match set.line_search {
            LineSearch::Merit => {
                let merit = phi + self.nu * theta;
                merit.is_finite() && merit <= r.merit0 + set.armijo * alpha * r.dmerit.min(0.0) + 1e-14 * r.merit0.abs()
            }
            LineSearch::Filter => {
                if !(phi.is_finite() && theta <= r.theta_max) || self.filter.dominates(theta, phi) {
                    return false;
                }
                let switching = r.dphi < 0.0 && alpha * (-r.dphi).powf(S_PHI) > r.theta0.powf(S_THETA);
                if r.theta0 <= r.theta_min && switching {
                    // f-type: filter unchanged
                    phi <= r.phi0 + 1e-4 * alpha * r.dphi + 10.0 * f64::EPSILON * r.phi0.abs()
                } else if theta <= (1.0 - GAMMA_THETA) * r.theta0 || phi <= r.phi0 - GAMMA_PHI * r.theta0 {
                    self.filter.add((1.0 - GAMMA_THETA) * r.theta0, r.phi0 - GAMMA_PHI * r.theta0);
                    true
                } else {
                    false
                }
            }
        }
    }

    /// Second-order correction (Waechter & Biegler 2006, 2.4): the Newton system again, with
    /// the equality residuals `alpha c(x) + c(x + alpha d)` (dynamics defects and row residuals
    /// at the refused trial point), on the same factorisation; the direction is kept aside
    /// ([`exchange_step`]). Returns the corrected step's primal and dual lengths.
    fn second_order_step(&mut self, alpha: f64, mu: f64, tau: f64) -> Option<(f64, f64)> {
        let stages = &mut self.ws.stages;
        exchange_step(stages);
        let n = stages.len() - 1;
        for k in 0..=n {
            let (head, tail) = stages.split_at_mut(k + 1);
            let st = &mut head[k];
            if k < n {
                let next = &tail[0];
                for i in 0..st.nx_next {
                    st.defect[i] = alpha * st.defect_keep[i] + (st.fval_trial[i] - next.z_trial[i]);
                }
            }
            let r = &mut st.rows;
            for i in 0..r.m {
                let res = r.g[i] + r.s[i] - r.t[i];
                let res_trial = r.g_trial[i] + r.s_trial[i] - r.t_trial[i];
                r.c[i] = r.c_keep[i] + (alpha - 1.0) * res + res_trial;
            }
        }
        build_rhs(stages);
        riccati::solve(stages);
        refine_step(stages, &self.settings, mu);
        let lengths = recover_row_steps(stages, mu, tau);
        if lengths.is_none() {
            exchange_step(stages);
        }
        lengths
    }

    /// The end of a converged solve: polished (`Settings::polish`) or with its errors kept as
    /// they are.
    fn settle<P: StageProblem + ?Sized>(&mut self, p: &P, err: Errors, status: Status) -> Outcome {
        if self.settings.polish {
            self.polish(p, err);
        } else {
            self.settled = Some(err);
        }
        Outcome::Done(status)
    }

    /// At a converged point, one Newton step on the KKT conditions with `mu = 0` (the
    /// barrier's bias of order `m mu` removed): kept only if the point stays feasible and
    /// every KKT residual gets no worse; otherwise the iterate is restored.
    fn polish<P: StageProblem + ?Sized>(&mut self, p: &P, before: Errors) {
        let stages = &mut self.ws.stages;
        if !eval_hessian(p, stages) {
            return;
        }
        for st in stages.iter_mut() {
            st.z_bak.copy_from_slice(&st.z);
            st.pi_bak.copy_from_slice(&st.pi);
            let r = &mut st.rows;
            r.s_bak.copy_from_slice(&r.s);
            r.lam_bak.copy_from_slice(&r.lam);
            r.t_bak.copy_from_slice(&r.t);
            r.zeta_bak.copy_from_slice(&r.zeta);
        }
        // up to three Newton steps: the first removes the bias, the next ones the
        // second-order infeasibility it leaves on curved rows
        let mut ok = true;
        for step in 0..3 {
            if step > 0 && !eval_hessian(p, stages) {
                ok = false;
                break;
            }
            clear_corrections(stages);
            condense_rows(stages, 0.0, 0.0);
            build_reduced(stages, 0.0);
            ok = riccati::factor(stages).is_ok();
            if ok {
                riccati::solve(stages);
                self.work.back_substitutions += 1;
                refine_step(stages, &self.settings, 0.0);
                ok = recover_row_steps(stages, 0.0, 1.0).is_some();
            }
            if !ok {
                break;
            }
            const FLOOR: f64 = 1e-13;
            for (k, st) in stages.iter_mut().enumerate() {
                for i in 0..st.z.len() {
                    st.z[i] += st.dz[i];
                }
                if k > 0 {
                    st.pi.copy_from_slice(&st.pi_new);
                }
                let r = &mut st.rows;
                for i in 0..r.m {
                    r.s[i] = (r.s[i] + r.ds[i]).max(FLOOR);
                    r.lam[i] = (r.lam[i] + r.dlam[i]).max(FLOOR);
                    if r.soft[i] {
                        r.t[i] = (r.t[i] + r.dt[i]).max(FLOOR);
                        r.zeta[i] = (r.zeta[i] + r.dzeta[i]).max(FLOOR);
                    }
                }
            }
            ok = eval_values(p, stages) && eval_derivatives(p, stages);
            if !ok {
                break;
            }
            let after = errors(stages, 0.0);
            let tol_p = self.settings.tol_primal;
            ok = after.kkt(false) <= before.kkt(false)
                && after.dual / after.s_d <= self.settings.tol
                && after.primal <= tol_p.max(before.primal)
                && violation(stages) <= tol_p.max(before.primal);
            if ok {
                break;
            }
        }
        if !ok {
            for st in stages.iter_mut() {
                st.z.copy_from_slice(&st.z_bak);
                st.pi.copy_from_slice(&st.pi_bak);
                let r = &mut st.rows;
                r.s.copy_from_slice(&r.s_bak);
                r.lam.copy_from_slice(&r.lam_bak);
                r.t.copy_from_slice(&r.t_bak);
                r.zeta.copy_from_slice(&r.zeta_bak);
            }
            let _ = eval_values(p, stages) && eval_derivatives(p, stages);
        }
    }

    /// Re-solves with every row elastic (exact L1 penalty) from the current iterate, then
    /// classifies against the user's own row kinds.
    /// With `prepared`, the rows are elastic already and the starting point is built
    /// ([`Settings::elastic_start`](crate::Settings::elastic_start)); with `converged`, that
    /// point solves the elastic problem already (a warm start's stored one,
    /// [`Settings::accept_converged_start`](crate::Settings::accept_converged_start)) and is
    /// only classified.
    fn elastic_resolve<P: StageProblem + ?Sized>(&mut self, p: &P, start: Instant, iters: &mut usize, prepared: bool, converged: bool) -> Status {
        let w = self.settings.elastic_penalty;
        let push = self.settings.bound_push;
        if !prepared {
            if !self.ws.load_rows(p, Some(w), false) || !eval_values(p, &mut self.ws.stages) {
                return Status::NumericalError;
            }
            self.mu = self.mu.max(1e-2);
            for st in self.ws.stages.iter_mut() {
                let r = &mut st.rows;
                for i in 0..r.m {
                    let lam = r.lam[i];
                    init_row(r, i, push, self.mu);
                    // not `clamp`: it panics when mu / s > w / 2 (small elastic_penalty or bound_push)
                    r.lam[i] = lam.min(0.5 * w).max(self.mu / r.s[i]);
                }
            }
        }
        // the all-elastic problem is feasible by construction: slow progress there is not
        // local infeasibility, so its stall test is off (else it stops far from the optimum)
        let stall = self.settings.infeasible_stall_iter;
        self.settings.infeasible_stall_iter = usize::MAX;
        // After a failed hard solve the elastic problem starts far from its optimum: the monotone
        // rule is the robust one there. A prepared (warm) start is near the last problem's least
        // violation, where the configured rule serves as it does for any warm start: the
        // LIP-MPC's new-step cycles in persistent infeasibility (cluttered20, the previous least
        // violation shifted by a step) took 43 iterations at the monotone rule's mu = 1e-3 where
        // Mehrotra's takes 26 (clutter-14, cycle 72).
        let strategy = if prepared {
            self.settings.mu_strategy
        } else {
            std::mem::replace(&mut self.settings.mu_strategy, MuStrategy::Monotone)
        };
        let outcome = if converged { Outcome::Done(Status::Optimal) } else { self.iterate(p, start, iters) };
        self.settings.infeasible_stall_iter = stall;
        self.settings.mu_strategy = strategy;
        // The elastic problem is feasible by construction (its stall test is off): what ends it
        // as `LooksInfeasible` is a line search that found no acceptable point while its own
        // equalities are still violated. That is a failure, not a least-violation point.
        let status = match outcome {
            Outcome::Done(s) => s,
            Outcome::LooksInfeasible => Status::NumericalError,
        };
        // back to the user's row kinds for honest classification
        if !self.ws.load_rows(p, None, false) || !eval_values(p, &mut self.ws.stages) {
            return Status::NumericalError;
        }
        let feasible = violation(&self.ws.stages) <= 10.0 * self.settings.tol_primal;
        match status {
            Status::NumericalError => Status::NumericalError,
            // stopped before the least violation: not a certificate of anything
            Status::MaxIterations | Status::TimeLimit | Status::Stalled if !feasible => status,
            _ if !feasible => Status::Infeasible,
            Status::Optimal | Status::Acceptable => status,
            Status::TimeLimit => Status::TimeLimit,
            _ => {
                // a feasible point but no convergence: one more hard attempt from it
                let mu = self.mu.max(1e-3);
                self.mu = mu;
                for st in self.ws.stages.iter_mut() {
                    let r = &mut st.rows;
                    for i in 0..r.m {
                        let lam = r.lam[i];
                        init_row(r, i, push, mu);
                        r.lam[i] = lam.max(mu / r.s[i]);
                    }
                }
                match self.iterate(p, start, iters) {
                    Outcome::Done(s) => s,
                    Outcome::LooksInfeasible => Status::MaxIterations,
                }
            }
        }
    }

    fn fill_info<P: StageProblem + ?Sized>(&mut self, p: &P, info: &mut Info, status: Status, start: Instant) {
        let stages = &mut self.ws.stages;
        // the iterate the convergence test just measured: its values and errors are at hand
        // (the errors used here do not depend on mu)
        let (ok, e) = match self.settled.take() {
            Some(e) => (true, e),
            None => (eval_values(p, stages), errors(stages, 0.0)),
        };
        info.status = if ok { status } else { Status::NumericalError };
        info.objective = stages.iter().map(|s| s.cost).sum();
        info.primal_infeasibility = violation(stages);
        info.dual_infeasibility = e.dual / e.s_d;
        info.complementarity = e.compl0;
        info.mu = self.mu;
        info.work = self.work;
        info.solve_time = start.elapsed().as_secs_f64();
        if !info.objective.is_finite() || !info.primal_infeasibility.is_finite() {
            info.status = Status::NumericalError;
        }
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
fn init_row(r: &mut crate::workspace::Rows, i: usize, push: f64, mu: f64) {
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

/// The Newton step for a new barrier parameter `mu` on the factorisation already made: the
/// rows' terms `c` again (with the stored second-order corrections; the weights are the
/// factorisation's), the right-hand side, the back-substitution.
fn resolve(stages: &mut [Stage], mu: f64) {
    condense_rows_rhs(stages, mu);
    build_rhs(stages);
    riccati::solve(stages);
}

/// Iterative refinement of the Newton step (`refinement_steps`) once the barrier parameter is at
/// most `refine_mu_max`.
fn refine_step(stages: &mut [Stage], set: &Settings, mu: f64) {
    if mu <= set.refine_mu_max {
        for _ in 0..set.refinement_steps {
            riccati::refine(stages);
        }
    }
}

/// Cost, dynamics and rows at the current point; `false` when any is not finite.
fn eval_values<P: StageProblem + ?Sized>(p: &P, stages: &mut [Stage]) -> bool {
    eval_point(p, stages, false)
}

/// [`eval_values`], and with `jacobian` the rows' Jacobian and the cost's gradient too where the
/// problem provides them with the values (the starting point: the first iteration's derivatives
/// are then not evaluated again).
fn eval_point<P: StageProblem + ?Sized>(p: &P, stages: &mut [Stage], jacobian: bool) -> bool {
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
fn trial_point<P: StageProblem + ?Sized>(p: &P, stages: &mut [Stage], alpha: f64, jacobian: bool) -> Option<(BarrierParts, f64)> {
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
fn update_defects(stages: &mut [Stage]) {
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

fn eval_derivatives<P: StageProblem + ?Sized>(p: &P, stages: &mut [Stage]) -> bool {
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

fn eval_hessian<P: StageProblem + ?Sized>(p: &P, stages: &mut [Stage]) -> bool {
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

/// Per row: `dlam = sigma (G dz + c)` (see the module docs of `workspace`); `sigma` sees the
/// slack as at least `slack_floor` ([`crate::Settings::slack_floor`]).
fn condense_rows(stages: &mut [Stage], mu: f64, slack_floor: f64) {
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
fn build_reduced(stages: &mut [Stage], delta: f64) {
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
fn regularise(stages: &mut [Stage], delta: f64) {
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
fn build_rhs(stages: &mut [Stage]) {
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

/// Mehrotra's centring from the affine step in `ds, dlam, dt, dzeta`: the average
/// complementarity `mu_aff` after the longest steps to the boundary `(ap, ad)`, and
/// `mu = (mu_aff / mu_avg)^3 mu_avg` (at least `mu_min`). Stores the second-order
/// corrections of the corrector step.
fn mehrotra_mu(stages: &mut [Stage], (ap, ad): (f64, f64), mu_min: f64) -> f64 {
    let (mut sum, mut sum_aff, mut cnt) = (0.0, 0.0, 0usize);
    for st in stages.iter_mut() {
        let r = &mut st.rows;
        let m = r.m;
        let (s, lam, ds, dlam) = (&r.s[..m], &r.lam[..m], &r.ds[..m], &r.dlam[..m]);
        let (t, zeta, dt, dzeta, soft) = (&r.t[..m], &r.zeta[..m], &r.dt[..m], &r.dzeta[..m], &r.soft[..m]);
        let (corr_s, corr_t) = (&mut r.corr_s[..m], &mut r.corr_t[..m]);
        for i in 0..m {
            sum += s[i] * lam[i];
            sum_aff += (s[i] + ap * ds[i]) * (lam[i] + ad * dlam[i]);
            corr_s[i] = ds[i] * dlam[i];
            cnt += 1;
            if soft[i] {
                sum += t[i] * zeta[i];
                sum_aff += (t[i] + ap * dt[i]) * (zeta[i] + ad * dzeta[i]);
                corr_t[i] = dt[i] * dzeta[i];
                cnt += 1;
            }
        }
    }
    if cnt == 0 || !(sum > 0.0) {
        return mu_min;
    }
    let (avg, avg_aff) = (sum / cnt as f64, (sum_aff / cnt as f64).max(0.0));
    let sigma = (avg_aff / avg).min(1.0).powi(3);
    (sigma * avg).max(mu_min)
}

/// No second-order terms: the plain Newton step.
fn clear_corrections(stages: &mut [Stage]) {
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
fn recover_row_steps(stages: &mut [Stage], mu: f64, tau: f64) -> Option<(f64, f64)> {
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
fn exchange_step(stages: &mut [Stage]) {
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

/// `z + alpha dz` and the slacks' trial values of one stage (`dx_0 = 0`: `x_0` stays fixed).
#[inline]
fn set_stage_trial(st: &mut Stage, alpha: f64) {
    for (zt, (z, dz)) in st.z_trial.iter_mut().zip(st.z.iter().zip(&st.dz)) {
        *zt = z + alpha * dz;
    }
    let r = &mut st.rows;
    let m = r.m;
    let (s, ds, t, dt, soft) = (&r.s[..m], &r.ds[..m], &r.t[..m], &r.dt[..m], &r.soft[..m]);
    let (s_trial, t_trial) = (&mut r.s_trial[..m], &mut r.t_trial[..m]);
    if r.any_soft {
        for i in 0..m {
            s_trial[i] = s[i] + alpha * ds[i];
            t_trial[i] = if soft[i] { t[i] + alpha * dt[i] } else { 0.0 };
        }
    } else {
        for i in 0..m {
            s_trial[i] = s[i] + alpha * ds[i];
        }
        t_trial.fill(0.0);
    }
}

fn accept_trial(stages: &mut [Stage], alpha: f64, alpha_d: f64, mu: f64) {
    for (k, st) in stages.iter_mut().enumerate() {
        std::mem::swap(&mut st.z, &mut st.z_trial);
        std::mem::swap(&mut st.fval, &mut st.fval_trial);
        st.cost = st.cost_trial;
        st.grow_ready = st.grow_at_trial;
        if st.grow_ready {
            std::mem::swap(&mut st.grow, &mut st.grow_trial);
        }
        st.grad_ready = st.grad_at_trial;
        if st.grad_ready {
            std::mem::swap(&mut st.grad, &mut st.grad_trial);
        }
        if k > 0 {
            for (pi, pi_new) in st.pi.iter_mut().zip(&st.pi_new) {
                *pi += alpha * (pi_new - *pi);
            }
        }
        let r = &mut st.rows;
        std::mem::swap(&mut r.g, &mut r.g_trial);
        std::mem::swap(&mut r.s, &mut r.s_trial);
        std::mem::swap(&mut r.t, &mut r.t_trial);
        let m = r.m;
        let (s, t, dlam, dzeta, soft) = (&r.s[..m], &r.t[..m], &r.dlam[..m], &r.dzeta[..m], &r.soft[..m]);
        let (lam, zeta) = (&mut r.lam[..m], &mut r.zeta[..m]);
        for i in 0..m {
            let l = lam[i] + alpha_d * dlam[i];
            lam[i] = kappa_clamp(l, s[i], mu);
            if soft[i] {
                let z = zeta[i] + alpha_d * dzeta[i];
                zeta[i] = kappa_clamp(z, t[i], mu);
            }
        }
    }
    update_defects(stages);
}

/// A row multiplier `l` of slack `s` kept within `[mu / (kappa s), kappa mu / s]`
/// (`KAPPA_SIGMA`). The bounds take two divisions; a product `l s` well inside
/// `[mu / kappa, kappa mu]` (a factor 2 from either end, far beyond rounding) shows `l` inside
/// them, so only a multiplier near a bound pays for them (the result is the same bits).
#[inline(always)]
fn kappa_clamp(l: f64, s: f64, mu: f64) -> f64 {
    let c = l * s;
    if c >= 2.0 * (mu / KAPPA_SIGMA) && c <= 0.5 * (KAPPA_SIGMA * mu) {
        l
    } else {
        l.clamp(mu / (KAPPA_SIGMA * s), KAPPA_SIGMA * mu / s)
    }
}

/// `theta = |c|_1` at the current point: the defects and the rows' residuals `g + s - t`.
fn primal_l1(stages: &[Stage]) -> f64 {
    let mut sum = 0.0;
    for st in stages {
        for d in &st.defect[..st.nx_next] {
            sum += d.abs();
        }
        sum = add_rows_l1(sum, &st.rows, false);
    }
    sum
}

/// `sum + sum_i |g_i + s_i - t_i|` over one stage's rows, in row order.
#[inline]
fn add_rows_l1(mut sum: f64, r: &crate::workspace::Rows, trial: bool) -> f64 {
    let m = r.m;
    let (g, s, t) = if trial { (&r.g_trial[..m], &r.s_trial[..m], &r.t_trial[..m]) } else { (&r.g[..m], &r.s[..m], &r.t[..m]) };
    for i in 0..m {
        sum += (g[i] + s[i] - t[i]).abs();
    }
    sum
}

/// The parts of the barrier objective `phi = cost + penalty - mu logs` at one point, which do
/// not depend on `mu`: those of an accepted trial point serve the next iteration's `phi0`.
#[derive(Clone, Copy, Debug)]
struct BarrierParts {
    /// stage costs
    cost: f64,
    /// elastic penalties `l1 t + l2 t^2 / 2`
    penalty: f64,
    /// `sum ln s + sum ln t`
    logs: f64,
    /// every slack positive (else `phi` is infinite)
    interior: bool,
}

impl Default for BarrierParts {
    fn default() -> Self {
        BarrierParts { cost: 0.0, penalty: 0.0, logs: 0.0, interior: true }
    }
}

impl BarrierParts {
    fn phi(&self, mu: f64) -> f64 {
        if self.interior { self.cost + self.penalty - mu * self.logs } else { f64::INFINITY }
    }
}

/// The barrier parts at the current point.
fn barrier_parts(stages: &[Stage]) -> BarrierParts {
    let mut p = BarrierParts::default();
    let mut logs = LogSum::default();
    for st in stages {
        add_stage_barrier(&mut p, &mut logs, st, false);
    }
    p.logs = logs.total();
    p
}

/// Adds one stage's cost, elastic penalties and slacks (into `logs`) to `p`.
#[inline]
fn add_stage_barrier(p: &mut BarrierParts, logs: &mut LogSum, st: &Stage, trial: bool) {
    p.cost += if trial { st.cost_trial } else { st.cost };
    let r = &st.rows;
    let m = r.m;
    let (s, t) = if trial { (&r.s_trial[..m], &r.t_trial[..m]) } else { (&r.s[..m], &r.t[..m]) };
    let (soft, l1, l2) = (&r.soft[..m], &r.l1[..m], &r.l2[..m]);
    for i in 0..m {
        logs.add(s[i]);
        p.interior &= s[i] > 0.0;
        if r.any_soft && soft[i] {
            let t = t[i];
            p.penalty += l1[i] * t + 0.5 * l2[i] * t * t;
            logs.add(t);
        }
    }
}

/// `sum ln v` as the logarithm of running products: one `ln` per few factors instead of one per
/// row (the logarithms were a tenth of a long-horizon solve, two per row and trial point). Each
/// product stays within `1e+-200` (a factor outside `1e+-100` takes its own `ln`), so it neither
/// overflows nor loses digits; a factor `<= 0` or NaN gives NaN or `-inf`, as its own `ln`
/// would (the caller's `interior` flag decides).
struct LogSum {
    /// logarithms taken so far
    sum: f64,
    /// product of the factors since (1 when none)
    prod: f64,
}

impl Default for LogSum {
    fn default() -> Self {
        LogSum { sum: 0.0, prod: 1.0 }
    }
}

impl LogSum {
    const WIDE: f64 = 1e100;

    #[inline]
    fn add(&mut self, v: f64) {
        if !(v > 1.0 / Self::WIDE && v < Self::WIDE) {
            self.sum += v.ln();
            return;
        }
        self.prod *= v;
        if !(self.prod > 1.0 / Self::WIDE && self.prod < Self::WIDE) {
            self.sum += self.prod.ln();
            self.prod = 1.0;
        }
    }

    fn total(&self) -> f64 {
        self.sum + self.prod.ln()
    }
}

/// Derivative of the barrier objective along the step at the current point.
fn barrier_slope(stages: &[Stage], mu: f64) -> f64 {
    let mut dphi = 0.0;
    for st in stages {
        dphi += dot(&st.grad, &st.dz);
        let r = &st.rows;
        let m = r.m;
        let (s, ds, t, dt) = (&r.s[..m], &r.ds[..m], &r.t[..m], &r.dt[..m]);
        let (soft, l1, l2) = (&r.soft[..m], &r.l1[..m], &r.l2[..m]);
        for i in 0..m {
            dphi -= mu * ds[i] / s[i];
            if soft[i] {
                dphi += (l1[i] + l2[i] * t[i] - mu / t[i]) * dt[i];
            }
        }
    }
    dphi
}

fn complementarity_stats(stages: &[Stage]) -> (f64, f64) {
    let (mut sum, mut cnt, mut min) = (0.0, 0usize, f64::INFINITY);
    for st in stages {
        let r = &st.rows;
        for i in 0..r.m {
            let c = r.s[i] * r.lam[i];
            sum += c;
            cnt += 1;
            min = min.min(c);
            if r.soft[i] {
                let c = r.t[i] * r.zeta[i];
                sum += c;
                cnt += 1;
                min = min.min(c);
            }
        }
    }
    if cnt == 0 {
        (0.0, 0.0)
    } else {
        (sum / cnt as f64, min)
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
fn errors(stages: &mut [Stage], mu: f64) -> Errors {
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
fn dual_beyond_floor(stages: &[Stage], factor: f64) -> f64 {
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

    fn debug_step<P: StageProblem + ?Sized>(&mut self, p: &P, mu: f64, delta: f64) -> Result<(), Status> {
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

#[cfg(test)]
mod tests {
    use super::{kappa_clamp, LogSum, KAPPA_SIGMA};

    /// The clamp's shortcut returns the bits of the plain clamp everywhere, near either bound
    /// (within a few ulps and a factor 2 of it) as well as well inside and far outside.
    #[test]
    fn kappa_clamp_is_bitwise_the_plain_clamp() {
        let plain = |l: f64, s: f64, mu: f64| l.clamp(mu / (KAPPA_SIGMA * s), KAPPA_SIGMA * mu / s);
        let mut checked = 0;
        for &mu in &[1e-11, 3.7e-7, 1e-3, 0.9, 1e5] {
            for &s in &[1e-13, 2.2e-9, 0.013, 1.0, 7.5e3] {
                let (lo, hi) = (mu / (KAPPA_SIGMA * s), KAPPA_SIGMA * mu / s);
                let mut ls = vec![0.0, 1e-300, 1.0, 1e300, f64::INFINITY];
                for b in [lo, hi] {
                    for f in [0.25, 0.5, 0.999, 1.0, 1.001, 2.0, 4.0] {
                        ls.push(b * f);
                    }
                    let mut v = b;
                    for _ in 0..4 {
                        v = v.next_down();
                        ls.push(v);
                    }
                    v = b;
                    for _ in 0..4 {
                        v = v.next_up();
                        ls.push(v);
                    }
                }
                ls.push((lo * hi).sqrt());
                for l in ls {
                    assert_eq!(kappa_clamp(l, s, mu).to_bits(), plain(l, s, mu).to_bits(), "l {l:e} s {s:e} mu {mu:e}");
                    checked += 1;
                }
            }
        }
        assert_eq!(checked, 25 * 36);
    }

    fn log_sum(values: &[f64]) -> f64 {
        let mut l = LogSum::default();
        for &v in values {
            l.add(v);
        }
        l.total()
    }

    #[test]
    fn log_sum_equals_the_sum_of_logarithms_over_the_whole_positive_range() {
        assert_eq!(log_sum(&[]), 0.0);
        let mut values = Vec::new();
        // slacks from 1e-300 to 1e300, in an order that drives the product both ways
        for e in (-300..=300).step_by(7) {
            values.push(10f64.powi(e));
            values.push(10f64.powi(-e / 2) * 3.7);
        }
        values.extend([f64::MIN_POSITIVE, 5e-324, f64::MAX, 1.0, 0.5, 2.0]);
        let exact: f64 = values.iter().map(|v| v.ln()).sum();
        let got = log_sum(&values);
        assert!((got - exact).abs() <= 1e-12 * exact.abs().max(1.0), "{got} vs {exact}");
        // many factors near 1e-3 (a converging solve's slacks): the product is flushed in time
        let small = vec![1.3e-3f64; 1000];
        let exact: f64 = small.iter().map(|v| v.ln()).sum();
        assert!((log_sum(&small) - exact).abs() <= 1e-10 * exact.abs());
    }

    #[test]
    fn log_sum_of_a_non_positive_or_nan_factor_is_not_finite() {
        assert_eq!(log_sum(&[1.0, 0.0, 2.0]), f64::NEG_INFINITY);
        assert!(log_sum(&[0.5, -1.0, 3.0]).is_nan());
        assert!(log_sum(&[0.5, f64::NAN]).is_nan());
        assert_eq!(log_sum(&[0.5, f64::INFINITY]), f64::INFINITY);
    }
}
