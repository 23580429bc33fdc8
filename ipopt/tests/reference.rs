//! The IPOPT reference solver against closed forms, independent KKT checks and bad input.

#![allow(clippy::needless_range_loop)]

mod common;

use common::lqr::Lqr;
use common::{kkt, DiskAvoid, Reach};
use stageipm::{RowKind, StageDims, StageProblem};
use stageipm_ipopt::{solve, IpoptOptions, IpoptSolver, IpoptStatus};

fn opts() -> IpoptOptions {
    IpoptOptions::default()
}

#[test]
fn lqr_matches_the_riccati_solution() {
    let p = Lqr::example();
    let (xs, us, pis) = p.riccati();
    let r = solve(&p, None, None, &opts()).unwrap();
    assert_eq!(r.status, IpoptStatus::SolveSucceeded);
    assert!(r.iterations >= 1, "intermediate callback counted {} iterations", r.iterations);
    assert_eq!((r.x.len(), r.u.len(), r.pi.len(), r.lambda.len()), (11, 10, 11, 11));
    assert_eq!(r.x[0], p.x0.to_vec());
    for k in 0..p.n {
        assert!((r.u[k][0] - us[k]).abs() < 1e-7, "u[{k}] = {} vs {}", r.u[k][0], us[k]);
    }
    for k in 1..=p.n {
        for i in 0..2 {
            assert!((r.x[k][i] - xs[k][i]).abs() < 1e-7, "x[{k}][{i}] = {} vs {}", r.x[k][i], xs[k][i]);
            // costate of the Riccati recursion = IPOPT's dynamics multiplier
            let pi = pis[k - 1][i];
            assert!((r.pi[k][i] - pi).abs() < 1e-6 * (1.0 + pi.abs()), "pi[{k}][{i}] = {} vs {pi}", r.pi[k][i]);
        }
    }
    let cost: f64 = (0..=p.n)
        .map(|k| p.cost(k, &xs[k], if k < p.n { &us[k..k + 1] } else { &[] }))
        .sum();
    assert!((r.objective - cost).abs() < 1e-9 * (1.0 + cost), "objective {} vs {cost}", r.objective);
}

#[test]
fn lqr_start_point_does_not_change_the_optimum() {
    let p = Lqr::example();
    let (_, us, _) = p.riccati();
    let su: Vec<Vec<f64>> = (0..p.n).map(|k| vec![0.3 * k as f64 - 1.0]).collect();
    let sx: Vec<Vec<f64>> = (0..=p.n).map(|k| vec![k as f64, -1.0]).collect();
    let r = solve(&p, Some(&su), Some(&sx), &opts()).unwrap();
    assert_eq!(r.status, IpoptStatus::SolveSucceeded);
    for k in 0..p.n {
        assert!((r.u[k][0] - us[k]).abs() < 1e-7);
    }
}

#[test]
fn disk_avoidance_is_a_kkt_point() {
    let p = DiskAvoid::example();
    let r = solve(&p, None, None, &opts()).unwrap();
    assert_eq!(r.status, IpoptStatus::SolveSucceeded);
    let e = kkt(&p, &r);
    assert!(e.stationarity < 1e-6, "{e:?}");
    assert!(e.dynamics < 1e-9, "{e:?}");
    assert!(e.primal < 1e-8, "{e:?}");
    assert!(e.complementarity < 1e-7, "{e:?}");
    assert!(e.dual < 1e-8, "{e:?}");
    // The straight line from (-3, 0.2) to (3, 0) crosses the disk: the optimum must bend
    // around it, touching it where the row multiplier is positive.
    let clearance = |k: usize| (r.x[k][0].powi(2) + r.x[k][1].powi(2)).sqrt() - p.radius;
    assert!((0..=p.n).all(|k| clearance(k) > -1e-8));
    let touching: Vec<usize> = (0..=p.n).filter(|&k| r.lambda[k][0] > 1e-4).collect();
    assert!(!touching.is_empty(), "no active disk row: {:?}", r.lambda);
    assert!(touching.iter().all(|&k| clearance(k).abs() < 1e-6));
    assert!(r.x.iter().any(|x| x[1] > 0.5), "path does not go around the disk");
    assert!((r.x[p.n][0] - p.goal[0]).abs() < 0.5);
}

#[test]
fn infeasible_hard_row_is_reported_not_panicked() {
    // |u| <= 0.1 over 5 steps reaches at most 0.5 < 2.
    let p = Reach { n: 5, x0: 0.0, r: 1.0, umax: Some(0.1), target: 2.0, kind: RowKind::Hard };
    let r = solve(&p, None, None, &opts()).unwrap();
    assert!(!r.status.is_success(), "status {:?}", r.status);
    assert_eq!(r.status, IpoptStatus::InfeasibleProblemDetected);
}

#[test]
fn soft_row_gives_the_l1_optimal_point() {
    // Same infeasible row made soft with l1 = 10 > r * umax: every control saturates,
    // x_N = 0.5, the elastic variable takes the rest, and the row multiplier equals l1.
    let p = Reach { n: 5, x0: 0.0, r: 1.0, umax: Some(0.1), target: 2.0, kind: RowKind::Soft { l1: 10.0, l2: 0.0 } };
    let r = solve(&p, None, None, &opts()).unwrap();
    assert_eq!(r.status, IpoptStatus::SolveSucceeded);
    for k in 0..5 {
        assert!((r.u[k][0] - 0.1).abs() < 1e-7, "u[{k}] = {}", r.u[k][0]);
        // d/du of the cost is r u - lambda = 0.1 - 10 < 0: the upper bound holds it
        assert!((r.u_bound_mult[k][0] - 9.9).abs() < 1e-6, "{}", r.u_bound_mult[k][0]);
    }
    assert!((r.x[5][0] - 0.5).abs() < 1e-7);
    assert!((r.slack[5][0] - 1.5).abs() < 1e-7, "t = {}", r.slack[5][0]);
    assert!((r.lambda[5][0] - 10.0).abs() < 1e-6);
    // IPOPT relaxes bounds by bound_relax_factor = 1e-8 while iterating, and the reported
    // objective is that of the relaxed point: 5 controls x 1e-8 x l1 = 5e-7 below.
    assert!((r.objective - (5.0 * 0.5 * 0.01 + 10.0 * 1.5)).abs() < 1e-6, "objective {}", r.objective);
    let exact = IpoptOptions { extra: vec![("bound_relax_factor".into(), 0.0.into())], ..opts() };
    let r0 = solve(&p, None, None, &exact).unwrap();
    assert!((r0.objective - (5.0 * 0.5 * 0.01 + 10.0 * 1.5)).abs() < 1e-9, "objective {}", r0.objective);
    let e = kkt(&p, &r);
    assert!(e.stationarity < 1e-6 && e.primal < 1e-8 && e.complementarity < 1e-7 && e.dual < 1e-6, "{e:?}");
}

#[test]
fn soft_row_with_quadratic_penalty() {
    // N = 1: min u^2/2 + l1 t + l2 t^2/2 with t = 2 - u > 0 gives u = (l1 + 2 l2) / (1 + l2).
    let (l1, l2) = (0.5, 1.0);
    let p = Reach { n: 1, x0: 0.0, r: 1.0, umax: None, target: 2.0, kind: RowKind::Soft { l1, l2 } };
    let r = solve(&p, None, None, &opts()).unwrap();
    assert_eq!(r.status, IpoptStatus::SolveSucceeded);
    let u = (l1 + 2.0 * l2) / (1.0 + l2);
    assert!((r.u[0][0] - u).abs() < 1e-7, "u = {}", r.u[0][0]);
    assert!((r.slack[1][0] - (2.0 - u)).abs() < 1e-7);
    assert!((r.lambda[1][0] - (l1 + l2 * (2.0 - u))).abs() < 1e-6);
}

#[test]
fn soft_row_with_large_l1_is_exact() {
    // Feasible row, l1 above its multiplier 2/N: same point as the hard row, t = 0.
    let hard = Reach { n: 4, x0: 0.0, r: 1.0, umax: None, target: 2.0, kind: RowKind::Hard };
    let soft = Reach { kind: RowKind::Soft { l1: 10.0, l2: 0.0 }, ..hard };
    let h = solve(&hard, None, None, &opts()).unwrap();
    let s = solve(&soft, None, None, &opts()).unwrap();
    assert!(h.status.is_success() && s.status.is_success());
    for k in 0..4 {
        assert!((h.u[k][0] - 0.5).abs() < 1e-7 && (s.u[k][0] - 0.5).abs() < 1e-7);
    }
    assert!((h.lambda[4][0] - 0.5).abs() < 1e-6 && (s.lambda[4][0] - 0.5).abs() < 1e-6);
    assert!(s.slack[4][0].abs() < 1e-7 && h.slack[4][0] == 0.0);
}

#[test]
fn prepared_solver_reuses_and_rebuilds() {
    let mut p = Reach { n: 4, x0: 0.0, r: 1.0, umax: None, target: 2.0, kind: RowKind::Hard };
    let mut s = IpoptSolver::new(&p, &opts()).unwrap();
    let a = s.solve(&p, None, None).unwrap();
    let b = s.solve(&p, None, None).unwrap();
    assert_eq!(a.u, b.u);
    // changed bounds: the solver must notice and rebuild IPOPT's bounds
    p.umax = Some(0.4);
    let c = s.solve(&p, None, None).unwrap();
    assert_eq!(c.status, IpoptStatus::InfeasibleProblemDetected);
    p.umax = Some(0.6);
    let d = s.solve(&p, None, None).unwrap();
    assert!(d.status.is_success());
    assert!(d.u.iter().all(|u| (u[0] - 0.5).abs() < 1e-7));
    // a different horizon is a different shape: rebuilt too
    p.n = 8;
    let e = s.solve(&p, None, None).unwrap();
    assert!(e.u.len() == 8 && e.u.iter().all(|u| (u[0] - 0.25).abs() < 1e-7));
}

#[test]
fn warm_start_from_the_previous_solve() {
    let p = DiskAvoid::example();
    let cold = solve(&p, None, None, &opts()).unwrap();
    let mut s = IpoptSolver::new(&p, &IpoptOptions { warm_start: true, mu_init: Some(1e-6), ..opts() }).unwrap();
    let first = s.solve(&p, None, None).unwrap();
    let warm = s.solve(&p, None, None).unwrap();
    assert!(first.status.is_success() && warm.status.is_success());
    for k in 0..p.n {
        for i in 0..2 {
            assert!((warm.u[k][i] - cold.u[k][i]).abs() < 1e-6);
        }
    }
    assert!(warm.iterations < first.iterations, "warm {} vs first {}", warm.iterations, first.iterations);
}

/// [`DiskAvoid`] without stage `drop`'s row (inactive there), so that every later stage's row
/// sits one constraint earlier in IPOPT's vector.
struct Thinned {
    base: DiskAvoid,
    drop: usize,
}

impl StageProblem for Thinned {
    fn horizon(&self) -> usize {
        self.base.horizon()
    }
    fn dims(&self, k: usize) -> StageDims {
        StageDims { ng: if k == self.drop { 0 } else { 1 }, ..self.base.dims(k) }
    }
    fn initial_state(&self, x0: &mut [f64]) {
        self.base.initial_state(x0)
    }
    fn cost(&self, k: usize, x: &[f64], u: &[f64]) -> f64 {
        self.base.cost(k, x, u)
    }
    fn cost_gradient(&self, k: usize, x: &[f64], u: &[f64], grad: &mut [f64]) {
        self.base.cost_gradient(k, x, u, grad)
    }
    fn dynamics(&self, k: usize, x: &[f64], u: &[f64], next: &mut [f64]) {
        self.base.dynamics(k, x, u, next)
    }
    fn dynamics_jacobian(&self, k: usize, x: &[f64], u: &[f64], jac: &mut [f64]) {
        self.base.dynamics_jacobian(k, x, u, jac)
    }
    fn constraints(&self, k: usize, x: &[f64], u: &[f64], g: &mut [f64]) {
        if k != self.drop {
            self.base.constraints(k, x, u, g)
        }
    }
    fn constraints_jacobian(&self, k: usize, x: &[f64], u: &[f64], jac: &mut [f64]) {
        if k != self.drop {
            self.base.constraints_jacobian(k, x, u, jac)
        }
    }
    #[allow(clippy::too_many_arguments)]
    fn lagrangian_hessian(&self, k: usize, x: &[f64], u: &[f64], sigma: f64, pi_next: &[f64], lambda: &[f64], hess: &mut [f64]) {
        let lambda = if k == self.drop { &[0.0][..] } else { lambda };
        self.base.lagrangian_hessian(k, x, u, sigma, pi_next, lambda, hess)
    }
    fn bounds(&self, k: usize, xlb: &mut [f64], xub: &mut [f64], ulb: &mut [f64], uub: &mut [f64]) {
        self.base.bounds(k, xlb, xub, ulb, uub)
    }
}

/// A warm start after the row set changed: each row gets the multiplier of the stored row with
/// its id (here the stage's only row, id 0), not of the row at its old position in IPOPT's
/// vector. With stage 1's row gone (inactive: the start is 3 m from the disk) the warm start
/// from the full problem's solution needs fewer iterations than a cold start of the thinned
/// problem, and reaches its solution. (Before, a changed constraint count meant a cold start.)
#[test]
fn warm_start_carries_multipliers_by_row_id_when_rows_change() {
    let thin = Thinned { base: DiskAvoid::example(), drop: 1 };
    let cold = solve(&thin, None, None, &opts()).unwrap();
    let mut s = IpoptSolver::new(&thin.base, &IpoptOptions { warm_start: true, mu_init: Some(1e-6), ..opts() }).unwrap();
    let full = s.solve(&thin.base, None, None).unwrap();
    assert!(full.lambda[1][0] < 1e-6, "stage 1's row must be inactive: {}", full.lambda[1][0]);
    let warm = s.solve(&thin, None, None).unwrap();
    assert!(cold.status.is_success() && warm.status.is_success());
    for k in 0..thin.base.n {
        for i in 0..2 {
            assert!((warm.u[k][i] - cold.u[k][i]).abs() < 1e-6, "u[{k}][{i}]");
        }
    }
    assert!(warm.iterations < cold.iterations, "warm {} vs cold {}", warm.iterations, cold.iterations);
    assert!(warm.lambda[1].is_empty() && (warm.lambda[5][0] - full.lambda[5][0]).abs() <= 1e-3 * full.lambda[5][0].abs().max(1.0));
}

#[test]
fn bad_input_is_an_error_naming_the_field() {
    let p = Lqr::example();
    let short = vec![vec![0.0]; 3];
    let e = solve(&p, Some(&short), None, &opts()).unwrap_err();
    assert!(e.contains("start_u"), "{e}");
    let wide = vec![vec![0.0, 0.0, 0.0]; 11];
    let e = solve(&p, None, Some(&wide), &opts()).unwrap_err();
    assert!(e.contains("start_x[0]"), "{e}");
    let e = solve(&p, None, None, &IpoptOptions { extra: vec![("no_such_option".into(), 1.into())], ..opts() })
        .unwrap_err();
    assert!(e.contains("no_such_option"), "{e}");
    let e = solve(&p, None, None, &IpoptOptions { extra: vec![("tol".into(), "tight".into())], ..opts() }).unwrap_err();
    assert!(e.contains("IpoptOptions.extra") && e.contains("tol"), "{e}");
    let bad = Reach { n: 2, x0: 0.0, r: 1.0, umax: Some(-1.0), target: 0.0, kind: RowKind::Hard };
    let e = solve(&bad, None, None, &opts()).unwrap_err();
    assert!(e.contains("bounds(0)"), "{e}");
    let neg = Reach { n: 2, x0: 0.0, r: 1.0, umax: None, target: 0.0, kind: RowKind::Soft { l1: -1.0, l2: 0.0 } };
    let e = solve(&neg, None, None, &opts()).unwrap_err();
    assert!(e.contains("row_kind(2, 0)"), "{e}");
}

/// Panics in the Hessian after a few calls, i.e. inside an IPOPT callback.
struct Faulty(Lqr, std::cell::Cell<usize>);

impl StageProblem for Faulty {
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
    #[allow(clippy::too_many_arguments)]
    fn lagrangian_hessian(&self, k: usize, x: &[f64], u: &[f64], s: f64, pi: &[f64], l: &[f64], h: &mut [f64]) {
        self.1.set(self.1.get() + 1);
        if self.1.get() > 5 {
            panic!("deliberate failure in lagrangian_hessian");
        }
        self.0.lagrangian_hessian(k, x, u, s, pi, l, h)
    }
}

#[test]
fn panic_in_a_callback_becomes_an_error() {
    let p = Faulty(Lqr::example(), std::cell::Cell::new(0));
    let e = solve(&p, None, None, &opts()).unwrap_err();
    assert!(e.contains("deliberate failure"), "{e}");
}
