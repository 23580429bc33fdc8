//! Tests exposing open solver bugs (allowed to fail until the lead fixes them; then move
//! them to the suite they belong to, e.g. `robustness.rs`).

mod common;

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
