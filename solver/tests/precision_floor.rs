//! The dual residual's precision floor (`Settings::dual_floor_factor`): a problem whose
//! optimum no double-precision iterate can meet to `tol`, because its curvature times the
//! rounding of the iterate is above `tol`.
use stageipm::{Settings, Solver, StageDims, StageProblem, Status};

/// `x1 = x0 + u`, cost `u^2 / 2` and, at the last stage, `w (x1 - a)^2 / 2`: the optimum
/// `x1 = w a / (1 + w)` lies about 1000 from the origin, where `x1` is a multiple of
/// `ulp(1000) = 1.1e-13`, so that the gradient `w (x1 - a)` moves by `w ulp` = 1.1e-6 from one
/// representable `x1` to the next: the residual left is a few 1e-9 (the rounding of the
/// step lands within a fraction of an ulp), above `tol` (1e-9), below the acceptable level.
struct FarMinimum {
    w: f64,
    a: f64,
}

impl StageProblem for FarMinimum {
    fn horizon(&self) -> usize {
        1
    }
    fn dims(&self, k: usize) -> StageDims {
        StageDims { nx: 1, nu: if k == 0 { 1 } else { 0 }, ng: 0 }
    }
    fn initial_state(&self, x0: &mut [f64]) {
        x0[0] = 0.0;
    }
    fn cost(&self, k: usize, x: &[f64], u: &[f64]) -> f64 {
        if k == 0 { 0.5 * u[0] * u[0] } else { 0.5 * self.w * (x[0] - self.a) * (x[0] - self.a) }
    }
    fn cost_gradient(&self, k: usize, x: &[f64], u: &[f64], g: &mut [f64]) {
        if k == 0 {
            (g[0], g[1]) = (0.0, u[0]);
        } else {
            g[0] = self.w * (x[0] - self.a);
        }
    }
    fn dynamics(&self, _k: usize, x: &[f64], u: &[f64], next: &mut [f64]) {
        next[0] = x[0] + u[0];
    }
    fn dynamics_jacobian(&self, _k: usize, _x: &[f64], _u: &[f64], jac: &mut [f64]) {
        jac.copy_from_slice(&[1.0, 1.0]);
    }
    fn constraints(&self, _k: usize, _x: &[f64], _u: &[f64], _g: &mut [f64]) {}
    fn constraints_jacobian(&self, _k: usize, _x: &[f64], _u: &[f64], _jac: &mut [f64]) {}
    fn lagrangian_hessian(&self, k: usize, _x: &[f64], _u: &[f64], sigma: f64, _pi: &[f64], _lam: &[f64], h: &mut [f64]) {
        if k == 0 {
            h.copy_from_slice(&[0.0, 0.0, 0.0, sigma]);
        } else {
            h[0] = sigma * self.w;
        }
    }
    fn bounds(&self, _k: usize, xlb: &mut [f64], xub: &mut [f64], ulb: &mut [f64], uub: &mut [f64]) {
        xlb.fill(f64::NEG_INFINITY);
        xub.fill(f64::INFINITY);
        ulb.fill(f64::NEG_INFINITY);
        uub.fill(f64::INFINITY);
    }
}

fn solve(p: &FarMinimum, dual_floor_factor: f64) -> (stageipm::Info, f64) {
    let settings = Settings { tol: 1e-9, dual_floor_factor, ..Settings::default() };
    let mut s = Solver::new(p, settings).unwrap();
    let info = s.solve(p);
    (info, s.x(1)[0])
}

/// Without the test the solve repeats Newton steps that land on the optimum to the last bit
/// and leave a residual of a few `w ulp` each time, until `acceptable_iter` (10) runs out;
/// with it, the first such point ends the solve, at the same optimum.
#[test]
fn a_residual_at_its_precision_floor_ends_the_solve() {
    let p = FarMinimum { w: 1e7, a: 1000.3 };
    let exact = p.w * p.a / (1.0 + p.w);
    let (patient, x_patient) = solve(&p, 0.0);
    let (floored, x_floored) = solve(&p, 10.0);
    eprintln!("without: {patient:?}\nwith: {floored:?}");
    for (info, x) in [(&patient, x_patient), (&floored, x_floored)] {
        assert_eq!(info.status, Status::Acceptable, "{info:?}");
        assert!((x - exact).abs() <= 1e-12 * exact, "x1 {x} against {exact}");
        assert!(info.dual_infeasibility <= 1e-5, "{info:?}");
    }
    // tol is out of reach: the residual stays above it
    assert!(patient.dual_infeasibility > 1e-9, "{patient:?}");
    assert!(patient.iterations >= 10, "{patient:?}");
    assert!(floored.iterations <= 2, "{floored:?}");
}

/// A problem that reaches `tol` is not cut: at `w = 1` the floor is far below it, and the
/// solve ends optimal in the same iterations with the test on or off.
#[test]
fn a_well_conditioned_solve_is_not_cut() {
    let p = FarMinimum { w: 1.0, a: 1000.3 };
    let (a, _) = solve(&p, 0.0);
    let (b, _) = solve(&p, 10.0);
    assert_eq!((a.status, b.status), (Status::Optimal, Status::Optimal), "{a:?} {b:?}");
    assert_eq!(a.iterations, b.iterations);
}
