//! Tests exposing open solver bugs (allowed to fail until the lead fixes them; then move
//! them to the suite they belong to, e.g. `robustness.rs`).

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
fn merit_line_search_jams_on_a_feasible_problem() {
    let p = problem(331);
    let mut s = Solver::new(&p, Settings::default()).unwrap();
    let info = s.solve(&p);
    assert_eq!(info.status, Status::Optimal, "{info:?}");
    let r = ipopt_solve(&p);
    let (fo, fi) = (penalised_objective(&p, &Trajectory::of(&s)), penalised_objective(&p, &Trajectory::of_ipopt(&r)));
    assert!((fo - fi).abs() <= 1e-6 * (1.0 + fi.abs()), "ours {fo} vs IPOPT {fi}");
}

/// Not necessarily a bug (nonconvex: another KKT point), but the brief's "ours must not be
/// worse than IPOPT" fails: problem 334 (horizon 7) converges, with either line search and
/// at any tolerance, to a local optimum with objective -12.76977 where IPOPT finds -12.97957
/// (the trajectories differ by 1.56). 1 of 200 generated problems.
#[test]
fn worse_local_optimum_than_ipopt() {
    let p = problem(334);
    let mut s = Solver::new(&p, Settings::default()).unwrap();
    let info = s.solve(&p);
    assert_eq!(info.status, Status::Optimal);
    let e = kkt(&p, &s);
    assert!(e.stationarity < 1e-5 && e.primal < 1e-7, "{e:?}");
    let r = ipopt_solve(&p);
    let (fo, fi) = (penalised_objective(&p, &Trajectory::of(&s)), penalised_objective(&p, &Trajectory::of_ipopt(&r)));
    assert!(fo <= fi + 1e-6 * (1.0 + fi.abs()), "ours {fo} worse than IPOPT {fi}");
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
fn merit_line_search_fails_on_a_small_objective() {
    let p = CostScaled { inner: RandomProblem::new(0, RandomOptions::default()), c: 1e-4 };
    let mut s = Solver::new(&p, Settings::default()).unwrap();
    let info = s.solve(&p);
    assert_eq!(info.status, Status::Optimal, "{info:?}");
    assert!(kkt(&p, &s).primal < 1e-7);
}
