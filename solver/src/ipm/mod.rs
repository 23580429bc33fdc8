//! The interior-point iteration: the main loop (barrier update, inertia-corrected Newton step,
//! line search, termination), polishing, and the elastic fallback for locally infeasible
//! problems. Its parts, one module each:
//! - [`start`]: the starting point, cold or warm;
//! - [`eval`]: the problem's values and derivatives at the iterate and at trial points;
//! - [`newton`]: the rows folded into each stage, the reduced system, the rows' steps;
//! - [`step`]: trial and accepted points;
//! - [`merit`]: what the line search measures and its acceptance test;
//! - [`barrier`]: Mehrotra's and the adaptive rule's barrier parameter;
//! - [`kkt`]: the optimality errors that end a solve;
//! - [`debug`]: test support.

use std::time::Instant;

use crate::info::{Info, Status, Work};
use crate::problem::StageProblem;
use crate::riccati;
use crate::settings::{LineSearch, MuStrategy};
use crate::solver::Solver;

mod barrier;
mod debug;
mod eval;
mod kkt;
mod merit;
mod newton;
mod start;
mod step;

use self::barrier::{complementarity_stats, mehrotra_mu, MU_MIN};
use self::eval::{eval_derivatives, eval_hessian, eval_values, trial_point};
use self::kkt::{dual_beyond_floor, errors, violation};
use self::merit::{barrier_parts, barrier_slope, primal_l1, BarrierParts, TrialReference, GAMMA_PHI, GAMMA_THETA, S_PHI, S_THETA};
use self::newton::{build_reduced, build_rhs, clear_corrections, condense_rows, exchange_step, recover_row_steps, refine_step, regularise, resolve};
use self::start::init_row;
use self::step::{accept_trial, keep_point};
pub use self::debug::StageStepView;
pub(crate) use self::kkt::Errors;

/// Primal residual below which an iterate counts for the progress test (`Settings::stall_iter`).
const NEARLY_FEASIBLE: f64 = 1e-4;
/// Merit line search: an accepted step shorter than this relaxes the penalty `nu` at the next
/// iteration (see `iterate`).
const NU_RELAX_ALPHA: f64 = 1e-2;
/// A step at least this long (primal and dual) counts as a full Newton step for the
/// round-off test at the acceptable level (`tau`'s fraction to the boundary is `1 - mu`).
const FULL_STEP: f64 = 0.99;
/// How an inner run of iterations ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Outcome {
    Done(Status),
    /// no progress towards feasibility: the hard problem looks locally infeasible
    LooksInfeasible,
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
        keep_point(stages, false);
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
            keep_point(stages, true);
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
