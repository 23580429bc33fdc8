//! Solver settings, each with a documented default (the IPOPT names are given where they match).

/// Barrier-parameter strategy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MuStrategy {
    /// Fiacco–McCormick: solve each barrier problem to `kappa_epsilon * mu`, then
    /// `mu <- max(tol/10, min(kappa_mu * mu, mu^theta_mu))` (IPOPT's `mu_strategy monotone`).
    Monotone,
    /// Mehrotra-style: `mu` follows the current average complementarity times
    /// `(1 - alpha_aff)^3`-like centring, never increasing by more than the monotone rule allows.
    Adaptive,
    /// Mehrotra's predictor-corrector: each iteration first solves for the affine-scaling
    /// step (`mu = 0`) with the same factorisation, sets `mu = (mu_aff / mu_avg)^3 mu_avg`
    /// from the complementarity that step would reach, and then solves once more with that
    /// `mu` and the second-order correction `ds_aff dlam_aff`. One factorisation, two
    /// back-substitutions per iteration; typically far fewer iterations on MPC problems. After
    /// repeated short steps it hands over to the monotone rule.
    PredictorCorrector,
}

/// Globalisation of the Newton steps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LineSearch {
    /// Backtracking on the exact L1 merit `phi + nu |c|_1` with Armijo decrease; `nu` grows
    /// as needed for descent.
    Merit,
    /// IPOPT's filter (Waechter & Biegler 2006): accept a trial point that sufficiently
    /// decreases either the infeasibility or the barrier objective and is not dominated by
    /// an earlier iterate.
    Filter,
}

/// All tunables of the interior-point method.
#[derive(Clone, Debug)]
pub struct Settings {
    /// Scaled KKT (dual and complementarity) tolerance. Default `1e-6`... see `tol_primal` too.
    pub tol: f64,
    /// Primal feasibility tolerance on dynamics and rows (unscaled, absolute). Default `1e-8`.
    pub tol_primal: f64,
    /// "Acceptable" KKT tolerance (IPOPT `acceptable_tol`): when the scaled KKT error stays
    /// below it, with the primal tolerance met, for [`Settings::acceptable_iter`] iterations in
    /// a row, the solve stops with [`crate::Status::Acceptable`] (round-off can keep a tight
    /// `tol` out of reach). Default `1e-6`.
    pub acceptable_tol: f64,
    /// Consecutive acceptable iterations before stopping there; 0 turns it off. Default 10.
    pub acceptable_iter: usize,
    /// Stop with [`crate::Status::Acceptable`] sooner, after this many full Newton steps in a
    /// row at the acceptable level, each at the barrier parameter of the step before, that did
    /// not halve the smallest KKT error seen there: the round-off floor of an ill-conditioned
    /// problem, which the tight `tol` cannot pass and [`Settings::acceptable_iter`] only waits
    /// out (LIP-MPC at N = 50: the dual residual of the last stage sat at 1e-8 for 8 of a warm
    /// solve's 16 iterations). Steps cut short by the line search or the boundary do not count,
    /// nor the first step after the barrier parameter fell: that one moves along the central
    /// path, and the error may rise (a straight walk at N = 20 was stopped one step before its
    /// optimum). 0 turns it off. Default 0 (IPOPT has no such test).
    pub acceptable_stall_iter: usize,
    /// Stop with [`crate::Status::Acceptable`] at once when the iterate meets `tol` in all but
    /// the dual residual, and that residual is within this factor of its precision floor in
    /// every component: `eps` times the absolute terms it sums (gradient, `G^T lam`, the
    /// dynamics multipliers) plus the change one rounding of the iterate makes in it
    /// (`eps |H| |z|`, with the Lagrangian Hessian of the step before). Near a singular
    /// cost that floor is above `tol` and no step lowers the error: the LIP-MPC's heading term
    /// at a stage that reaches the goal, whose curvature grows as `1 / d^2` (4e7 at 1.4 mm,
    /// a floor of 1e-7 on positions near 10 m). 0 turns it off. Default 0 (IPOPT has no such
    /// test).
    pub dual_floor_factor: f64,
    /// Iteration limit. Default 200.
    pub max_iter: usize,
    /// Wall-time limit in seconds for one `solve`. Default: none (`f64::INFINITY`).
    pub time_limit: f64,
    /// Initial barrier parameter for a cold start. Default 0.1 (IPOPT `mu_init`).
    pub mu_init: f64,
    /// Initial barrier parameter for a warm start. Default 1e-3.
    pub mu_init_warm: f64,
    /// Barrier strategy. Default [`MuStrategy::Monotone`] (IPOPT's default, the most robust
    /// from a poor start). For repeated solves warm-started from the last solution, as in MPC,
    /// [`MuStrategy::PredictorCorrector`] chooses each step's barrier from the affine step and
    /// does not walk down from `mu_init_warm` one subproblem at a time: the crate docs' first
    /// problem takes 4 iterations from its own solution with it and 12 with the monotone rule
    /// (with [`Settings::accept_converged_start`] off; with it, none).
    pub mu_strategy: MuStrategy,
    /// Linear decrease factor of mu. Default 0.2 (IPOPT `mu_linear_decrease_factor`).
    pub kappa_mu: f64,
    /// Superlinear decrease power of mu. Default 1.5 (IPOPT `mu_superlinear_decrease_power`).
    pub theta_mu: f64,
    /// Barrier subproblem tolerance factor. Default 10 (IPOPT `barrier_tol_factor`).
    pub kappa_epsilon: f64,
    /// Fraction-to-boundary minimum. Default 0.99 (IPOPT `tau_min`).
    pub tau_min: f64,
    /// Line-search globalisation. Default [`LineSearch::Filter`]: unlike the merit function
    /// it does not depend on the objective's scale (see `solver/tests/line_search.rs`).
    pub line_search: LineSearch,
    /// Armijo constant of the merit line search. Default 1e-8.
    pub armijo: f64,
    /// Smallest step length before the line search gives up. Default 1e-12.
    pub alpha_min: f64,
    /// Primal Hessian regularisation: first trial when a stage factorisation fails. Default 1e-4
    /// (IPOPT `first_hessian_perturbation`).
    pub delta_w_first: f64,
    /// Smallest regularisation kept across iterations. Default 1e-20 (IPOPT `min_hessian_perturbation`).
    pub delta_w_min: f64,
    /// Largest regularisation before the step is declared a numerical failure. Default 1e40.
    pub delta_w_max: f64,
    /// Minimal slack / initial-point push from the boundary. Default 1e-2 (IPOPT `bound_push`).
    pub bound_push: f64,
    /// A warm start keeps each hard row's stored slack unless the row holds at the start point
    /// and its value there (`-g > 0`) and the slack differ by more than this factor (and by
    /// more than `bound_push`); such a slack is set from the row as a cold start sets it
    /// (`max(-g, floor)`, the multiplier kept). The stored slack belongs to another point (a
    /// shifted stage, a moved state or obstacle), and the primal residual `g + s` it leaves
    /// makes the first steps short at the boundary. A violated row keeps its slack: no slack
    /// closes its residual, and setting it to the floor cut the steps of the bench's shifted
    /// N = 20 start short (8 iterations kept, 46 set, 13 kept for violated rows only). Must be
    /// at least 1; infinite keeps every stored slack. Default 2. (IPOPT's warm start sets
    /// every slack from its constraint, violated or not.)
    pub warm_slack_ratio: f64,
    /// A warm start whose stored point meets the convergence test on the new problem as it is
    /// (before its slacks are pushed off the boundary to `bound_push` and `mu_init_warm`) returns
    /// that point, with no iteration (and no [`Settings::polish`]: the last solve's was tried
    /// there): the re-solve of a problem whose solution is stored, as a
    /// planner's cycle from the state its last plan started at. Without it the push moves the
    /// optimum's active slacks from about `mu` to 1e-3, and the solve takes its iterations to
    /// come back (the LIP-MPC planner: 3 at N = 3). The test is skipped, at the cost of one
    /// comparison per state, when a dynamics defect is above `tol_primal` (a moved `x_0`), and
    /// when a row has no stored slack. With [`Settings::elastic_start`] the test is on the
    /// all-elastic problem, and a point that passes it is classified as the elastic phase
    /// classifies its optimum. Default true. (IPOPT's warm start always pushes.)
    pub accept_converged_start: bool,
    /// When the hard problem is locally infeasible, re-solve with every row elastic and return
    /// the point of least violation with status `Infeasible`. Default true.
    pub elastic_fallback: bool,
    /// L1 penalty used by the elastic fallback. Default 1e4.
    pub elastic_penalty: f64,
    /// Skip the hard phase: solve the all-elastic problem straight away (then classify as the
    /// fallback does), for a problem expected to be infeasible, e.g. the next in a sequence
    /// whose last one was. With a warm start the stored rows' slacks and multipliers carry
    /// over, and the barrier follows `mu_strategy` (the fallback after a failed hard phase
    /// always takes the monotone rule). Needs `elastic_fallback`. Default false.
    pub elastic_start: bool,
    /// Iterations without progress in primal infeasibility (with tiny steps) after which the
    /// hard problem is declared locally infeasible. Default 8.
    pub infeasible_stall_iter: usize,
    /// Stop with [`crate::Status::Stalled`] after this many iterations at nearly feasible points
    /// (dynamics and rows within 1e-4) that did not halve the KKT error of such points (0:
    /// never). For problems without a regular optimum, e.g. an infimum at a point where the
    /// cost is not differentiable: the multipliers grow without bound and more iterations only
    /// cost time. Default 0 (off, as IPOPT).
    pub stall_iter: usize,
    /// When the first (full) trial step is refused, try one second-order correction of it
    /// (IPOPT's `max_soc`, here 0 or 1; IPOPT tries it only when the infeasibility did not
    /// fall): against the Maratos effect, where curved rows turn full Newton steps into tiny
    /// ones near the solution. Default true.
    pub second_order_correction: bool,
    /// The second-order correction only when the fraction to the boundary leaves at least this
    /// much of the step (`alpha_max >= soc_min_step`): a step the boundary already cut short is
    /// refused for the barrier, and correcting the rows' curvature seldom saves it. LIP-MPC at
    /// N = 50 from a straight guess through the obstacles, with every obstacle's rows: of the
    /// corrections of steps below 0.5, 1 in 42 was accepted; at full length, 11 in 12. Default
    /// 0 (every length, as IPOPT; the LIP-MPC planner's 0.5: 14 % of that solve's instructions
    /// with the planner's rows, 90.0 -> 77.5 M).
    pub soc_min_step: f64,
    /// Safeguard of the predictor-corrector: when the corrected step is shorter than this
    /// fraction of the affine step (primal or dual length), the second-order term is dropped and
    /// the step solved again (one more back-substitution): far from the central path
    /// Mehrotra's correction can turn a long affine step into a very short one (a LIP-MPC start
    /// without obstacles: affine 0.84, corrected 0.04). 0 turns it off. Default 0.3.
    pub corrector_safeguard: f64,
    /// With the predictor-corrector: once the barrier parameter sits at its floor and the last
    /// step was a full one, take the plain Newton step at the floor (one back-substitution)
    /// instead of the affine predictor and the corrector (two or three). Mehrotra's rule would
    /// choose the floor again. Default false (the LIP-MPC planner's true: 4 % of a warm N = 3
    /// solve's instructions, 8 % of a warm N = 50 one's).
    pub newton_at_floor: bool,
    /// Iterative-refinement steps of each Newton step against the unfactorised reduced
    /// system. Default 1 (recovers the digits the recursion loses when `Sigma` is large).
    pub refinement_steps: usize,
    /// Refinement only once the barrier parameter is at most this: before, the steps are cut by
    /// the line search and the boundary, and a residual of 1e-12 of the right-hand side is far
    /// finer than the iterate's own error, while the residual test alone costs about one
    /// back-substitution. Default `f64::INFINITY` (every step; the LIP-MPC planner's 1e-4: 4.6 %
    /// of a cold N = 3 solve's instructions, 5.4 % of a warm N = 50 one's, the same iterations;
    /// with 1e-6 two of eleven N = 20 straight walks took 22 iterations instead of 17; the DD-MPC
    /// baseline's monotone solves took 4 % more iterations with 1e-4).
    pub refine_mu_max: f64,
    /// Smallest slack the row weights `sigma = lam / s` of the reduced system see (`s` below it
    /// counts as `slack_floor`). Near the end of a solve the active rows' weights reach
    /// `lam^2 / mu`; several of them on one stage, more than its controls can move
    /// independently, make the recursion's control Hessians `R + B^T P B` sums of entries near
    /// 1e14 whose true smallest eigenvalue is lost to rounding, so the factorisation fails and
    /// the regularisation then spoils the steps. With the floor, a row whose slack is below it
    /// is taken a little less than exactly by one step; the KKT test is unchanged. In the rows'
    /// own units: keep it below `tol_primal`. Default 0 (the exact Newton step).
    pub slack_floor: f64,
    /// The monotone rule does not decrease the barrier parameter below this multiple of the
    /// primal infeasibility (max norm), and starts from at least that when the
    /// predictor-corrector hands over to it after short steps. A superlinear decrease can drop
    /// `mu` far below a residual the steps have not closed yet; the rows then sit at their
    /// boundary, every step is cut short and the infeasibility stalls (until the solve takes
    /// itself for locally infeasible). Default 0 (off).
    pub mu_primal_floor: f64,
    /// After convergence, try one Newton step with `mu = 0` that removes the barrier's bias
    /// (kept only if no KKT residual gets worse). Default true.
    pub polish: bool,
    /// Print one line per iteration on stderr: the barrier parameter, the infeasibility and
    /// dual error at the new point, the primal / dual step lengths taken, the inertia
    /// correction `delta`, the line search's trial points (`ls`, as IPOPT's log counts them)
    /// and the primal length the boundary allowed (`max`, where the line search began).
    /// Default false.
    pub verbose: bool,
}

impl Settings {
    /// Names the first setting that is out of its range (NaN counts as out of range).
    pub fn validate(&self) -> Result<(), &'static str> {
        let pos = |v: f64| v > 0.0 && v.is_finite();
        let frac = |v: f64| v > 0.0 && v < 1.0;
        if !pos(self.tol) {
            return Err("tol must be positive and finite");
        }
        if !pos(self.acceptable_tol) {
            return Err("acceptable_tol must be positive and finite");
        }
        if !pos(self.tol_primal) {
            return Err("tol_primal must be positive and finite");
        }
        if !(self.slack_floor >= 0.0 && self.slack_floor.is_finite()) {
            return Err("slack_floor must be non-negative and finite");
        }
        if !(self.mu_primal_floor >= 0.0 && self.mu_primal_floor.is_finite()) {
            return Err("mu_primal_floor must be non-negative and finite");
        }
        if !(self.time_limit >= 0.0) {
            return Err("time_limit must be non-negative (infinite for none; 0 stops at the first check)");
        }
        if !pos(self.mu_init) || !pos(self.mu_init_warm) {
            return Err("mu_init and mu_init_warm must be positive and finite");
        }
        if !(frac(self.kappa_mu) && self.theta_mu > 1.0 && self.theta_mu < 2.0 && pos(self.kappa_epsilon)) {
            return Err("barrier decrease: need 0 < kappa_mu < 1, 1 < theta_mu < 2, kappa_epsilon > 0");
        }
        if !(frac(self.tau_min) && self.armijo > 0.0 && self.armijo < 0.5 && frac(self.alpha_min)) {
            return Err("line search: need 0 < tau_min < 1, 0 < armijo < 0.5, 0 < alpha_min < 1");
        }
        if !(self.delta_w_min >= 0.0 && pos(self.delta_w_first) && self.delta_w_max > self.delta_w_first) {
            return Err("regularisation: need 0 <= delta_w_min, 0 < delta_w_first < delta_w_max");
        }
        if !(self.refine_mu_max >= 0.0) {
            return Err("refine_mu_max must be non-negative (infinite: refine every step)");
        }
        if !(self.corrector_safeguard >= 0.0 && self.corrector_safeguard <= 1.0) {
            return Err("corrector_safeguard must be in [0, 1]");
        }
        if !(self.soc_min_step >= 0.0 && self.soc_min_step <= 1.0) {
            return Err("soc_min_step must be in [0, 1]");
        }
        if !frac(self.bound_push) {
            return Err("bound_push must be in (0, 1)");
        }
        if !(self.warm_slack_ratio >= 1.0) {
            return Err("warm_slack_ratio must be at least 1 (infinite: keep every stored slack)");
        }
        if !(self.dual_floor_factor >= 0.0 && self.dual_floor_factor.is_finite()) {
            return Err("dual_floor_factor must be non-negative and finite");
        }
        if !pos(self.elastic_penalty) {
            return Err("elastic_penalty must be positive and finite");
        }
        Ok(())
    }
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            tol: 1e-6,
            tol_primal: 1e-8,
            acceptable_tol: 1e-6,
            acceptable_iter: 10,
            acceptable_stall_iter: 0,
            dual_floor_factor: 0.0,
            max_iter: 200,
            time_limit: f64::INFINITY,
            mu_init: 0.1,
            mu_init_warm: 1e-3,
            mu_strategy: MuStrategy::Monotone,
            kappa_mu: 0.2,
            theta_mu: 1.5,
            kappa_epsilon: 10.0,
            tau_min: 0.99,
            line_search: LineSearch::Filter,
            armijo: 1e-8,
            alpha_min: 1e-12,
            delta_w_first: 1e-4,
            delta_w_min: 1e-20,
            delta_w_max: 1e40,
            bound_push: 1e-2,
            warm_slack_ratio: 2.0,
            accept_converged_start: true,
            elastic_fallback: true,
            elastic_penalty: 1e4,
            elastic_start: false,
            infeasible_stall_iter: 8,
            stall_iter: 0,
            second_order_correction: true,
            corrector_safeguard: 0.3,
            newton_at_floor: false,
            soc_min_step: 0.0,
            refinement_steps: 1,
            refine_mu_max: f64::INFINITY,
            slack_floor: 0.0,
            mu_primal_floor: 0.0,
            polish: true,
            verbose: false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slack_floor_must_be_non_negative_and_finite() {
        assert!(Settings::default().validate().is_ok());
        assert!(Settings { slack_floor: 1e-10, ..Settings::default() }.validate().is_ok());
        for bad in [-1e-12, f64::NAN, f64::INFINITY] {
            assert_eq!(Settings { slack_floor: bad, ..Settings::default() }.validate(), Err("slack_floor must be non-negative and finite"));
        }
    }

    #[test]
    fn dual_floor_factor_must_be_non_negative_and_finite() {
        for ok in [0.0, 10.0] {
            assert!(Settings { dual_floor_factor: ok, ..Settings::default() }.validate().is_ok());
        }
        for bad in [-1.0, f64::NAN, f64::INFINITY] {
            let s = Settings { dual_floor_factor: bad, ..Settings::default() };
            assert_eq!(s.validate(), Err("dual_floor_factor must be non-negative and finite"));
        }
    }

    #[test]
    fn refine_mu_max_is_non_negative() {
        for ok in [0.0, 1e-6, f64::INFINITY] {
            assert!(Settings { refine_mu_max: ok, ..Settings::default() }.validate().is_ok());
        }
        for bad in [-1e-6, f64::NAN] {
            assert!(Settings { refine_mu_max: bad, ..Settings::default() }.validate().is_err());
        }
    }

    #[test]
    fn warm_slack_ratio_is_at_least_one() {
        for ok in [1.0, 2.0, f64::INFINITY] {
            assert!(Settings { warm_slack_ratio: ok, ..Settings::default() }.validate().is_ok());
        }
        for bad in [0.5, 0.0, -2.0, f64::NAN] {
            assert!(Settings { warm_slack_ratio: bad, ..Settings::default() }.validate().is_err(), "{bad}");
        }
    }

    #[test]
    fn the_fractions_are_checked() {
        type Set = fn(&mut Settings, f64);
        let fields: [(Set, &str); 2] = [
            (|s, v| s.corrector_safeguard = v, "corrector_safeguard must be in [0, 1]"),
            (|s, v| s.soc_min_step = v, "soc_min_step must be in [0, 1]"),
        ];
        for (set, message) in fields {
            let with = |v| {
                let mut s = Settings::default();
                set(&mut s, v);
                s.validate()
            };
            for ok in [0.0, 0.3, 1.0] {
                assert!(with(ok).is_ok(), "{message}: {ok}");
            }
            for bad in [-0.1, 1.5, f64::NAN] {
                assert_eq!(with(bad), Err(message));
            }
        }
    }
}
