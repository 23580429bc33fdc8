//! Regressions of bugs found by the test suite: settings validation, and the cases where the
//! exact-penalty merit line search (the former default) failed and the filter (now the
//! default) succeeds. The doc comment of each test says what went wrong before.

#![allow(clippy::needless_range_loop)]

mod common;

use common::check::{ipopt_solve, kkt, penalised_objective, CostScaled, Trajectory};
use common::random::{RandomOptions, RandomProblem};
use common::DiskProblem;
use stageipm::{Settings, Solver, Status};

/// Settings are not validated. With `mu_init = NaN` every row multiplier starts as NaN;
/// `errors()` folds residuals with `f64::max`, which drops NaN, so the start point is
/// declared optimal: got `Optimal` after 0 iterations, objective 288 (the optimum is 55.44),
/// `mu = NaN`. Expected: an error status (or a settings error naming `mu_init`).
#[test]
fn nan_mu_init_is_an_error_not_a_wrong_optimum() {
    let p = DiskProblem::new(8);
    let mut s = Solver::new(&p, Settings { mu_init: f64::NAN, ..Settings::default() }).unwrap();
    let info = s.solve(&p);
    assert_eq!(info.status, Status::NumericalError, "{info:?}");
}

/// `mu_init = -1` panics in `accept_trial` (`f64::clamp` with min > max:
/// `lam.clamp(mu / (K s), K mu / s)` for mu < 0). Expected: an error status, no panic.
#[test]
fn negative_mu_init_does_not_panic() {
    let p = DiskProblem::new(8);
    let mut s = Solver::new(&p, Settings { mu_init: -1.0, ..Settings::default() }).unwrap();
    let info = s.solve(&p);
    assert_eq!(info.status, Status::NumericalError, "{info:?}");
}

/// Generator problem `seed` with the options of `optimality.rs`'s nonconvex comparison
/// (horizon 3..7, nonlinearity 0.6); feasible by construction.
fn problem(seed: u64) -> RandomProblem {
    RandomProblem::new(seed, RandomOptions { horizon: 3 + (seed as usize - 300) % 5, nonlinearity: 0.6, ..RandomOptions::default() })
}

/// A FEASIBLE problem on which the default (merit) line search jams: in the hard phase
/// (iterations 6..14) theta stays at 0.171 with primal steps 1e-4..1e-11 while the dual
/// residual grows to 4e9; the stall test sends it to the elastic phase, which reaches a
/// feasible point (theta 1.7e-7) and then accepts steps of exactly 2^-17 every iteration
/// until max_iter. Got `MaxIterations` (200 iterations, elastic, stationarity 0.44);
/// expected `Optimal` at IPOPT's objective -12.3796671 (IPOPT: 12 iterations;
/// `LineSearch::Filter`: Optimal in 13). Likely the exact-penalty merit without a
/// second-order correction (Maratos effect: nu grows as dphi / theta0 when theta0 is tiny).
/// Before the elastic-phase stall fix it ended the same way after 35 iterations.
#[test]
fn default_line_search_solves_problem_331_like_ipopt() {
    let p = problem(331);
    let mut s = Solver::new(&p, Settings::default()).unwrap();
    let info = s.solve(&p);
    assert_eq!(info.status, Status::Optimal, "{info:?}");
    let r = ipopt_solve(&p);
    let (fo, fi) = (penalised_objective(&p, &Trajectory::of(&s)), penalised_objective(&p, &Trajectory::of_ipopt(&r)));
    assert!((fo - fi).abs() <= 1e-6 * (1.0 + fi.abs()), "ours {fo} vs IPOPT {fi}");
}

/// The default merit line search depends on the objective's scale. The generator's
/// problems 0..100 (default options, all feasible) with the objective multiplied by c:
/// c = 1e-2: 0 failures; c = 1e-3: 2 failures, mean 49.6 iterations (15 at c = 1);
/// c = 1e-4: 45 failures, mean 158.8 iterations, mostly reported `Infeasible` after 200
/// iterations via the elastic phase. `LineSearch::Filter`: 0 failures at every c (mean
/// 19.8 iterations at 1e-4); IPOPT solves them. Problem 0 at c = 1e-4: got `Infeasible`
/// after 200 iterations (elastic phase); expected `Optimal` (Filter: 16 iterations, IPOPT:
/// 27). Its hard phase stalls with theta near 1.8e-2 and steps 1e-2..1e-5 from iteration 6. Likely the merit penalty `nu` starting
/// at 1 (never decreased) dwarfs a small objective, so the merit is ruled by `|c|_1`, whose
/// curvature along the step then limits it (Maratos effect; no second-order correction).
#[test]
fn default_line_search_does_not_depend_on_the_objective_scale() {
    let p = CostScaled { inner: RandomProblem::new(0, RandomOptions::default()), c: 1e-4 };
    let mut s = Solver::new(&p, Settings::default()).unwrap();
    let info = s.solve(&p);
    assert_eq!(info.status, Status::Optimal, "{info:?}");
    assert!(kkt(&p, &s).primal < 1e-7);
}

/// Nocedal & Wright's Maratos example (15.4) as a stage problem: `min 2 (|x|^2 - 1) - x_1`
/// outside the unit circle (`1 - |x|^2 <= 0`), reached in one step `x_1 = u_0` from `x_0 = 0`.
/// The optimum `(1, 0)` lies on the circle; from a start on the circle, full Newton steps leave
/// it and raise the infeasibility, so the merit function cuts them short.
struct Maratos;

impl stageipm::StageProblem for Maratos {
    fn horizon(&self) -> usize {
        1
    }
    fn dims(&self, k: usize) -> stageipm::StageDims {
        if k == 0 {
            stageipm::StageDims { nx: 2, nu: 2, ng: 0 }
        } else {
            stageipm::StageDims { nx: 2, nu: 0, ng: 1 }
        }
    }
    fn initial_state(&self, x0: &mut [f64]) {
        x0.fill(0.0);
    }
    fn cost(&self, k: usize, x: &[f64], _u: &[f64]) -> f64 {
        if k == 0 { 0.0 } else { 2.0 * (x[0] * x[0] + x[1] * x[1] - 1.0) - x[0] }
    }
    fn cost_gradient(&self, k: usize, x: &[f64], _u: &[f64], g: &mut [f64]) {
        g.fill(0.0);
        if k == 1 {
            g[0] = 4.0 * x[0] - 1.0;
            g[1] = 4.0 * x[1];
        }
    }
    fn dynamics(&self, _k: usize, _x: &[f64], u: &[f64], next: &mut [f64]) {
        next.copy_from_slice(u);
    }
    fn dynamics_jacobian(&self, _k: usize, _x: &[f64], _u: &[f64], jac: &mut [f64]) {
        jac.fill(0.0);
        jac[2 * 2] = 1.0; // d next_0 / d u_0
        jac[3 * 2 + 1] = 1.0; // d next_1 / d u_1
    }
    fn constraints(&self, k: usize, x: &[f64], _u: &[f64], g: &mut [f64]) {
        if k == 1 {
            g[0] = 1.0 - x[0] * x[0] - x[1] * x[1];
        }
    }
    fn constraints_jacobian(&self, k: usize, x: &[f64], _u: &[f64], jac: &mut [f64]) {
        if k == 1 {
            jac[0] = -2.0 * x[0];
            jac[1] = -2.0 * x[1];
        }
    }
    fn lagrangian_hessian(&self, k: usize, _x: &[f64], _u: &[f64], sigma: f64, _pi: &[f64], lam: &[f64], h: &mut [f64]) {
        h.fill(0.0);
        if k == 1 {
            let d = 4.0 * sigma - 2.0 * lam[0];
            h[0] = d;
            h[3] = d;
        }
    }
}

/// The second-order correction against the Maratos effect: from a start on the circle, the
/// solve with it needs fewer iterations than without, and both reach the optimum `(1, 0)`.
#[test]
fn second_order_correction_keeps_full_steps_on_a_curved_active_row() {
    let run = |soc: bool| {
        let settings = Settings { second_order_correction: soc, line_search: stageipm::LineSearch::Merit, tol: 1e-9, ..Settings::default() };
        let mut s = Solver::new(&Maratos, settings).unwrap();
        s.set_u(0, &[0.5f64.cos(), 0.5f64.sin()]);
        let info = s.solve(&Maratos);
        assert_eq!(info.status, Status::Optimal, "soc {soc}: {info:?}");
        let x = s.x(1);
        assert!((x[0] - 1.0).abs() < 1e-6 && x[1].abs() < 1e-6, "soc {soc}: {x:?}");
        info.iterations
    };
    let (with, without) = (run(true), run(false));
    eprintln!("iterations: with the correction {with}, without {without}");
    assert!(with < without, "with {with}, without {without}");
}
