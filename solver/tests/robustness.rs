//! Bad numbers and limits: NaN/inf in problem data or in any evaluation is
//! `Status::NumericalError` (never a panic, never a NaN answer reported as a success);
//! `time_limit` gives `TimeLimit`, `max_iter` gives `MaxIterations`; bad shapes are errors.

#![allow(clippy::needless_range_loop)]

mod common;

use std::cell::Cell;

use common::random::{RandomOptions, RandomProblem};
use common::{DiskProblem, LqProblem};
use stageipm::{LineSearch, RowKind, Settings, ShapeError, Solver, StageDims, StageProblem, Status};

/// Which evaluation gets a bad number.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Site {
    InitialState,
    Cost,
    Gradient,
    Dynamics,
    DynamicsJacobian,
    Constraints,
    ConstraintsJacobian,
    Hessian,
    LowerBound,
    SoftPenalty,
}

const SITES: [Site; 10] = [
    Site::InitialState,
    Site::Cost,
    Site::Gradient,
    Site::Dynamics,
    Site::DynamicsJacobian,
    Site::Constraints,
    Site::ConstraintsJacobian,
    Site::Hessian,
    Site::LowerBound,
    Site::SoftPenalty,
];

/// Delegates to `inner`, but from the `from`-th call of `site` on (counted over all stages),
/// writes `bad` into the first output at stage `stage`.
struct Poisoned<P> {
    inner: P,
    site: Site,
    stage: usize,
    bad: f64,
    from: usize,
    calls: Cell<usize>,
}

impl<P> Poisoned<P> {
    fn new(inner: P, site: Site, stage: usize, bad: f64, from: usize) -> Self {
        Poisoned { inner, site, stage, bad, from, calls: Cell::new(0) }
    }
    fn hit(&self, site: Site, k: usize) -> bool {
        if site != self.site {
            return false;
        }
        let c = self.calls.get();
        self.calls.set(c + 1);
        k == self.stage && c >= self.from
    }
}

impl<P: StageProblem> StageProblem for Poisoned<P> {
    fn horizon(&self) -> usize {
        self.inner.horizon()
    }
    fn dims(&self, k: usize) -> StageDims {
        self.inner.dims(k)
    }
    fn max_dims(&self, k: usize) -> StageDims {
        self.inner.max_dims(k)
    }
    fn row_id(&self, k: usize, i: usize) -> u64 {
        self.inner.row_id(k, i)
    }
    fn initial_state(&self, x0: &mut [f64]) {
        self.inner.initial_state(x0);
        if self.hit(Site::InitialState, 0) {
            x0[0] = self.bad;
        }
    }
    fn cost(&self, k: usize, x: &[f64], u: &[f64]) -> f64 {
        let c = self.inner.cost(k, x, u);
        if self.hit(Site::Cost, k) { self.bad } else { c }
    }
    fn cost_gradient(&self, k: usize, x: &[f64], u: &[f64], g: &mut [f64]) {
        self.inner.cost_gradient(k, x, u, g);
        if self.hit(Site::Gradient, k) {
            g[g.len() - 1] = self.bad;
        }
    }
    fn dynamics(&self, k: usize, x: &[f64], u: &[f64], next: &mut [f64]) {
        self.inner.dynamics(k, x, u, next);
        if self.hit(Site::Dynamics, k) {
            next[0] = self.bad;
        }
    }
    fn dynamics_jacobian(&self, k: usize, x: &[f64], u: &[f64], jac: &mut [f64]) {
        self.inner.dynamics_jacobian(k, x, u, jac);
        if self.hit(Site::DynamicsJacobian, k) {
            jac[jac.len() - 1] = self.bad;
        }
    }
    fn constraints(&self, k: usize, x: &[f64], u: &[f64], g: &mut [f64]) {
        self.inner.constraints(k, x, u, g);
        if self.hit(Site::Constraints, k) && !g.is_empty() {
            g[0] = self.bad;
        }
    }
    fn constraints_jacobian(&self, k: usize, x: &[f64], u: &[f64], jac: &mut [f64]) {
        self.inner.constraints_jacobian(k, x, u, jac);
        if self.hit(Site::ConstraintsJacobian, k) && !jac.is_empty() {
            jac[0] = self.bad;
        }
    }
    fn lagrangian_hessian(&self, k: usize, x: &[f64], u: &[f64], sigma: f64, pi: &[f64], lam: &[f64], h: &mut [f64]) {
        self.inner.lagrangian_hessian(k, x, u, sigma, pi, lam, h);
        if self.hit(Site::Hessian, k) {
            h[0] = self.bad;
        }
    }
    fn bounds(&self, k: usize, xlb: &mut [f64], xub: &mut [f64], ulb: &mut [f64], uub: &mut [f64]) {
        self.inner.bounds(k, xlb, xub, ulb, uub);
        if self.hit(Site::LowerBound, k) {
            ulb[0] = self.bad;
        }
    }
    fn row_kind(&self, k: usize, i: usize) -> RowKind {
        let kind = self.inner.row_kind(k, i);
        if self.hit(Site::SoftPenalty, k) { RowKind::Soft { l1: self.bad, l2: 0.0 } } else { kind }
    }
}

/// Disk problem: every stage has a row, controls have bounds.
fn base() -> DiskProblem {
    DiskProblem::new(10)
}

fn clean_solution() -> f64 {
    let p = base();
    let mut s = Solver::new(&p, Settings::default()).unwrap();
    let info = s.solve(&p);
    assert_eq!(info.status, Status::Optimal);
    info.objective
}

fn assert_sane(s: &Solver, what: &str) {
    let info = s.info();
    if info.status != Status::NumericalError {
        assert!(info.objective.is_finite(), "{what}: {info:?}");
        for k in 0..=s.horizon() {
            assert!(s.x(k).iter().chain(s.u(k)).all(|v| v.is_finite()), "{what}: non-finite iterate with {info:?}");
        }
    }
}

#[test]
fn bad_number_from_the_start_is_a_numerical_error() {
    let clean = clean_solution();
    for site in SITES {
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            // the lower bound -inf is legitimate (no bound)
            if site == Site::LowerBound && bad == f64::NEG_INFINITY {
                continue;
            }
            for stage in [0, 4, 10] {
                if stage > 0 && site == Site::InitialState {
                    continue;
                }
                if stage == 10 && matches!(site, Site::Dynamics | Site::DynamicsJacobian | Site::LowerBound) {
                    continue; // not evaluated at the terminal stage
                }
                let p = Poisoned::new(base(), site, stage, bad, 0);
                let mut s = Solver::new(&p, Settings::default()).unwrap();
                let info = s.solve(&p);
                let what = format!("{site:?} = {bad} at stage {stage}");
                assert_eq!(info.status, Status::NumericalError, "{what}: {info:?}");
                assert_sane(&s, &what);
                // the same solver recovers on the clean problem
                let q = base();
                let info = s.solve(&q);
                assert_eq!(info.status, Status::Optimal, "{what}, then clean: {info:?}");
                assert!((info.objective - clean).abs() < 1e-6 * (1.0 + clean.abs()));
            }
        }
    }
}

/// A bad number that appears mid-solve and stays.
#[test]
fn bad_number_during_the_solve_is_a_numerical_error() {
    for site in [
        Site::Cost,
        Site::Gradient,
        Site::Dynamics,
        Site::DynamicsJacobian,
        Site::Constraints,
        Site::ConstraintsJacobian,
        Site::Hessian,
    ] {
        for (from, line_search) in [(15, LineSearch::Merit), (40, LineSearch::Filter), (100, LineSearch::Merit)] {
            for bad in [f64::NAN, f64::INFINITY] {
                let p = Poisoned::new(base(), site, 3, bad, from);
                let mut s = Solver::new(&p, Settings { line_search, ..Settings::default() }).unwrap();
                let info = s.solve(&p);
                let what = format!("{site:?} = {bad} from call {from} ({line_search:?})");
                assert!(p.calls.get() > from, "{what}: never reached ({} calls)", p.calls.get());
                assert_eq!(info.status, Status::NumericalError, "{what}: {info:?}");
                // a point with bad numbers is never accepted: the stored iterate stays finite
                for k in 0..=s.horizon() {
                    assert!(s.x(k).iter().chain(s.u(k)).all(|v| v.is_finite()), "{what}: non-finite iterate");
                }
            }
        }
    }
}

/// NaN in an evaluation at one trial point only (a region where the model is undefined): the
/// line search must step back, and the solve still succeeds. The cost, the dynamics or the rows
/// (the trial point's dynamics and rows are tested through its infeasibility).
#[test]
fn nan_at_a_rejected_trial_point_is_survived() {
    #[derive(Clone, Copy, Debug, PartialEq)]
    enum Where {
        Cost,
        Dynamics,
        Rows,
    }
    struct Undefined(DiskProblem, f64, Cell<usize>, Where);
    impl Undefined {
        /// undefined above y = self.1 (the optimum stays below)
        fn outside(&self, x: &[f64], at: Where) -> bool {
            let out = self.3 == at && x[1] > self.1;
            if out {
                self.2.set(self.2.get() + 1);
            }
            out
        }
    }
    impl StageProblem for Undefined {
        fn horizon(&self) -> usize {
            self.0.horizon()
        }
        fn dims(&self, k: usize) -> StageDims {
            self.0.dims(k)
        }
        fn initial_state(&self, x0: &mut [f64]) {
            self.0.initial_state(x0)
        }
        fn cost(&self, k: usize, x: &[f64], u: &[f64]) -> f64 {
            if self.outside(x, Where::Cost) {
                f64::NAN
            } else {
                self.0.cost(k, x, u)
            }
        }
        fn cost_gradient(&self, k: usize, x: &[f64], u: &[f64], g: &mut [f64]) {
            self.0.cost_gradient(k, x, u, g)
        }
        fn dynamics(&self, k: usize, x: &[f64], u: &[f64], n: &mut [f64]) {
            self.0.dynamics(k, x, u, n);
            if self.outside(x, Where::Dynamics) {
                n[0] = f64::NAN;
            }
        }
        fn dynamics_jacobian(&self, k: usize, x: &[f64], u: &[f64], j: &mut [f64]) {
            self.0.dynamics_jacobian(k, x, u, j)
        }
        fn constraints(&self, k: usize, x: &[f64], u: &[f64], g: &mut [f64]) {
            self.0.constraints(k, x, u, g);
            if !g.is_empty() && self.outside(x, Where::Rows) {
                g[0] = f64::NAN;
            }
        }
        fn constraints_jacobian(&self, k: usize, x: &[f64], u: &[f64], j: &mut [f64]) {
            self.0.constraints_jacobian(k, x, u, j)
        }
        fn lagrangian_hessian(&self, k: usize, x: &[f64], u: &[f64], s: f64, pi: &[f64], l: &[f64], h: &mut [f64]) {
            self.0.lagrangian_hessian(k, x, u, s, pi, l, h)
        }
        fn bounds(&self, k: usize, a: &mut [f64], b: &mut [f64], c: &mut [f64], d: &mut [f64]) {
            self.0.bounds(k, a, b, c, d)
        }
    }
    // the optimum's highest point, plus a margin
    let top = {
        let p = base();
        let mut s = Solver::new(&p, Settings::default()).unwrap();
        s.solve(&p);
        (0..=p.n).map(|k| s.x(k)[1]).fold(f64::NEG_INFINITY, f64::max)
    };
    for at in [Where::Cost, Where::Dynamics, Where::Rows] {
        let p = Undefined(base(), top + 0.02, Cell::new(0), at);
        for line_search in [LineSearch::Merit, LineSearch::Filter] {
            let mut s = Solver::new(&p, Settings { line_search, ..Settings::default() }).unwrap();
            let info = s.solve(&p);
            assert_eq!(info.status, Status::Optimal, "{at:?}, {line_search:?}: {info:?}");
            assert!((info.objective - clean_solution()).abs() < 1e-6 * (1.0 + info.objective.abs()));
            eprintln!("{at:?}, {line_search:?}: {} NaN evaluations met", p.2.get());
            assert!(p.2.get() > 0, "{at:?}, {line_search:?}: no trial point was in the undefined region");
            p.2.set(0);
        }
    }
}

#[test]
fn inverted_bounds_are_a_numerical_error() {
    let mut p = LqProblem::double_integrator(5);
    p.ulb = vec![1.0];
    p.uub = vec![-1.0];
    let mut s = Solver::new(&p, Settings::default()).unwrap();
    assert_eq!(s.solve(&p).status, Status::NumericalError);
}

/// Found by the `solver_stage_data` fuzz target: `-inf <= u <= -inf` was read as no bound.
#[test]
fn a_bound_at_the_wrong_infinity_is_a_numerical_error() {
    for (lb, ub) in [(f64::NEG_INFINITY, f64::NEG_INFINITY), (f64::INFINITY, f64::INFINITY)] {
        let mut p = LqProblem::double_integrator(5);
        p.ulb = vec![lb];
        p.uub = vec![ub];
        let mut s = Solver::new(&p, Settings::default()).unwrap();
        assert_eq!(s.solve(&p).status, Status::NumericalError, "{lb} <= u <= {ub}");
    }
}

#[test]
fn negative_soft_penalty_is_a_numerical_error() {
    let mut p = LqProblem::double_integrator(5);
    p.ng = 1;
    p.c = vec![0.0, 1.0, 0.0];
    p.d = vec![0.2];
    p.soft = Some((-1.0, 0.0));
    let mut s = Solver::new(&p, Settings::default()).unwrap();
    assert_eq!(s.solve(&p).status, Status::NumericalError);
}

#[test]
fn a_problem_of_another_shape_is_refused() {
    let p = LqProblem::double_integrator(5);
    let q = LqProblem::double_integrator(6);
    let mut s = Solver::new(&p, Settings::default()).unwrap();
    assert!(s.fits(&p) && !s.fits(&q));
    assert_eq!(s.solve(&q).status, Status::NumericalError);
    assert_eq!(s.solve(&p).status, Status::Optimal);
}

#[test]
fn bad_shapes_are_shape_errors() {
    struct Shape(usize, Vec<StageDims>);
    impl StageProblem for Shape {
        fn horizon(&self) -> usize {
            self.0
        }
        fn dims(&self, k: usize) -> StageDims {
            self.1[k]
        }
        fn initial_state(&self, _: &mut [f64]) {}
        fn cost(&self, _: usize, _: &[f64], _: &[f64]) -> f64 {
            0.0
        }
        fn cost_gradient(&self, _: usize, _: &[f64], _: &[f64], _: &mut [f64]) {}
        fn dynamics(&self, _: usize, _: &[f64], _: &[f64], _: &mut [f64]) {}
        fn dynamics_jacobian(&self, _: usize, _: &[f64], _: &[f64], _: &mut [f64]) {}
        fn constraints(&self, _: usize, _: &[f64], _: &[f64], _: &mut [f64]) {}
        fn constraints_jacobian(&self, _: usize, _: &[f64], _: &[f64], _: &mut [f64]) {}
        fn lagrangian_hessian(&self, _: usize, _: &[f64], _: &[f64], _: f64, _: &[f64], _: &[f64], _: &mut [f64]) {}
    }
    let d = |nx, nu| StageDims { nx, nu, ng: 0 };
    assert_eq!(Solver::new(&Shape(0, vec![d(1, 0)]), Settings::default()).err(), Some(ShapeError::EmptyHorizon));
    assert_eq!(
        Solver::new(&Shape(1, vec![d(1, 1), d(1, 2)]), Settings::default()).err(),
        Some(ShapeError::TerminalControls { nu: 2 })
    );
    assert_eq!(
        Solver::new(&Shape(2, vec![d(1, 1), d(0, 0), d(1, 0)]), Settings::default()).err(),
        Some(ShapeError::EmptyStage { k: 1 })
    );
    assert!(ShapeError::TerminalControls { nu: 2 }.to_string().contains("nu = 2"));
}

#[test]
fn max_iter_gives_max_iterations() {
    let p = base();
    for max_iter in [0, 1, 3] {
        let mut s = Solver::new(&p, Settings { max_iter, ..Settings::default() }).unwrap();
        let info = s.solve(&p);
        assert_eq!(info.status, Status::MaxIterations, "max_iter {max_iter}");
        assert_eq!(info.iterations, max_iter);
        assert_sane(&s, "max_iter");
        // the last accepted iterate is kept and solve_warm continues from it
        s.settings_mut().max_iter = 200;
        assert_eq!(s.solve_warm(&p).status, Status::Optimal);
    }
}

#[test]
fn a_point_already_optimal_needs_no_iteration() {
    // x_0 = 0 and no linear terms: zero is the optimum of the LQR
    let mut p = LqProblem::double_integrator(5);
    p.x0 = vec![0.0, 0.0];
    let mut s = Solver::new(&p, Settings { max_iter: 0, ..Settings::default() }).unwrap();
    let info = s.solve(&p);
    assert_eq!(info.status, Status::Optimal, "{info:?}");
    assert_eq!(info.iterations, 0);
}

#[test]
fn zero_time_limit_gives_time_limit() {
    let p = base();
    let mut s = Solver::new(&p, Settings { time_limit: 0.0, ..Settings::default() }).unwrap();
    let info = s.solve(&p);
    assert_eq!(info.status, Status::TimeLimit, "{info:?}");
    assert_sane(&s, "time limit");
}

/// Slow evaluations: the limit is hit after a few iterations, not at the start.
#[test]
fn small_time_limit_stops_a_slow_solve() {
    struct Slow(RandomProblem);
    impl StageProblem for Slow {
        fn horizon(&self) -> usize {
            self.0.horizon()
        }
        fn dims(&self, k: usize) -> StageDims {
            self.0.dims(k)
        }
        fn initial_state(&self, x0: &mut [f64]) {
            self.0.initial_state(x0)
        }
        fn cost(&self, k: usize, x: &[f64], u: &[f64]) -> f64 {
            self.0.cost(k, x, u)
        }
        fn cost_gradient(&self, k: usize, x: &[f64], u: &[f64], g: &mut [f64]) {
            self.0.cost_gradient(k, x, u, g)
        }
        fn dynamics(&self, k: usize, x: &[f64], u: &[f64], n: &mut [f64]) {
            self.0.dynamics(k, x, u, n)
        }
        fn dynamics_jacobian(&self, k: usize, x: &[f64], u: &[f64], j: &mut [f64]) {
            self.0.dynamics_jacobian(k, x, u, j)
        }
        fn constraints(&self, k: usize, x: &[f64], u: &[f64], g: &mut [f64]) {
            self.0.constraints(k, x, u, g)
        }
        fn constraints_jacobian(&self, k: usize, x: &[f64], u: &[f64], j: &mut [f64]) {
            self.0.constraints_jacobian(k, x, u, j)
        }
        fn lagrangian_hessian(&self, k: usize, x: &[f64], u: &[f64], s: f64, pi: &[f64], l: &[f64], h: &mut [f64]) {
            if k == 0 {
                std::thread::sleep(std::time::Duration::from_millis(5));
            }
            self.0.lagrangian_hessian(k, x, u, s, pi, l, h)
        }
        fn bounds(&self, k: usize, a: &mut [f64], b: &mut [f64], c: &mut [f64], d: &mut [f64]) {
            self.0.bounds(k, a, b, c, d)
        }
        fn row_kind(&self, k: usize, i: usize) -> RowKind {
            self.0.row_kind(k, i)
        }
    }
    let p = Slow(RandomProblem::new(42, RandomOptions::default()));
    let mut s = Solver::new(&p, Settings { time_limit: 0.012, ..Settings::default() }).unwrap();
    let info = s.solve(&p);
    assert_eq!(info.status, Status::TimeLimit, "{info:?}");
    assert!(info.iterations >= 1 && info.iterations < 8, "{info:?}");
    assert_sane(&s, "slow");
    // without the limit it converges
    s.settings_mut().time_limit = f64::INFINITY;
    assert_eq!(s.solve(&p).status, Status::Optimal);
}

/// An infeasible problem (a contradictory pair of rows at stage 3).
fn infeasible() -> RandomProblem {
    let mut p = RandomProblem::new(77, RandomOptions { horizon: 5, soft: 0.0, bounds: 0.0, ..RandomOptions::default() });
    p.make_infeasible(3, 5);
    p
}

/// Regression: the elastic phase clamped its starting multipliers with `f64::clamp(mu / s,
/// w / 2)`, which panics when `mu / s > w / 2`, i.e. for a small `elastic_penalty` or a
/// small `bound_push`.
#[test]
fn small_elastic_penalty_or_bound_push_do_not_panic() {
    for settings in [
        Settings { elastic_penalty: 1.0, ..Settings::default() },
        Settings { bound_push: 1e-8, ..Settings::default() },
    ] {
        let p = infeasible();
        let mut s = Solver::new(&p, settings.clone()).unwrap();
        let info = s.solve(&p);
        assert_eq!(info.status, Status::Infeasible, "{settings:?}: {info:?}");
        assert!(info.elastic);
    }
}

#[test]
fn without_elastic_fallback_infeasibility_is_reported_directly() {
    let p = infeasible();
    let mut s = Solver::new(&p, Settings { elastic_fallback: false, ..Settings::default() }).unwrap();
    let info = s.solve(&p);
    assert_eq!(info.status, Status::Infeasible, "{info:?}");
    assert!(!info.elastic && info.iterations < 40, "{info:?}");
    assert_sane(&s, "no fallback");
}

/// `Infeasible` certifies a least-violation point: an elastic phase cut short by the
/// iteration limit says `MaxIterations` (its point is no optimum of the elastic problem).
#[test]
fn an_elastic_phase_cut_short_is_not_reported_infeasible() {
    let p = infeasible();
    let mut s = Solver::new(&p, Settings { elastic_fallback: false, ..Settings::default() }).unwrap();
    let hard = s.solve(&p).iterations;
    let mut s = Solver::new(&p, Settings::default()).unwrap();
    let full = s.solve(&p);
    assert_eq!(full.status, Status::Infeasible, "{full:?}");
    assert!(full.iterations > hard + 4, "hard phase {hard}, both {full:?}");
    let mut s = Solver::new(&p, Settings { max_iter: (hard + full.iterations) / 2, ..Settings::default() }).unwrap();
    let cut = s.solve(&p);
    assert!(cut.elastic, "{cut:?}");
    assert_eq!(cut.status, Status::MaxIterations, "{cut:?}");
    assert_sane(&s, "cut short");
}

/// A row on `x_0` alone that `x_0` violates: nothing can be done, least violation is 0.5.
#[test]
fn row_violated_by_the_fixed_initial_state_is_infeasible() {
    let mut p = LqProblem::double_integrator(5);
    p.ng = 1;
    p.c = vec![1.0, 0.0, 0.0];
    p.d = vec![0.5]; // position - 0.5 <= 0, but x_0 = (1, 0.5)
    let mut s = Solver::new(&p, Settings::default()).unwrap();
    let info = s.solve(&p);
    assert_eq!(info.status, Status::Infeasible, "{info:?}");
    assert!((info.primal_infeasibility - 0.5).abs() < 1e-9, "{info:?}");
}

/// `lb == ub` fixes a control through two bound rows.
#[test]
fn equal_bounds_fix_the_variable() {
    let mut p = LqProblem::double_integrator(10);
    p.ulb = vec![0.3];
    p.uub = vec![0.3];
    let mut s = Solver::new(&p, Settings::default()).unwrap();
    let info = s.solve(&p);
    assert_eq!(info.status, Status::Optimal, "{info:?}");
    for k in 0..10 {
        assert!((s.u(k)[0] - 0.3).abs() < 1e-7, "u[{k}] = {}", s.u(k)[0]);
    }
}
