//! Solutions against closed forms (LQR by a Riccati recursion computed here, box-constrained
//! tracking whose optimum is a clip), independent KKT checks, and IPOPT on small
//! nonconvex stage-wise NLPs.

#![allow(clippy::needless_range_loop)]

mod common;

use common::check::{ipopt_solve, kkt, penalised_objective, Trajectory};
use common::random::{RandomOptions, RandomProblem, Rng};
use common::{DiskProblem, LqProblem};
use faer::linalg::solvers::DenseSolveCore;
use faer::Mat;
use stageipm::{MuStrategy, Settings, Solver, StageDims, StageProblem, Status};
use stageipm_ipopt::IpoptStatus;

fn random_lq(seed: u64, n: usize, nx: usize, nu: usize) -> LqProblem {
    let mut rng = Rng::new(seed);
    let nz = nx + nu;
    let mut p = LqProblem::double_integrator(n);
    p.nx = nx;
    p.nu = nu;
    p.a = (0..nx * nx).map(|_| rng.range(-1.0, 1.0)).collect();
    p.b = (0..nx * nu).map(|_| rng.range(-1.0, 1.0)).collect();
    let sym_pd = |rng: &mut Rng, m: usize, shift: f64| {
        let r: Vec<f64> = (0..m * m).map(|_| rng.range(-1.0, 1.0)).collect();
        let mut w = vec![0.0; m * m];
        for i in 0..m {
            for j in 0..m {
                w[i + j * m] = (0..m).map(|l| r[l + i * m] * r[l + j * m]).sum::<f64>() + if i == j { shift } else { 0.0 };
            }
        }
        w
    };
    p.w = sym_pd(&mut rng, nz, 0.1); // with x-u cross terms
    p.wlin = (0..nz).map(|_| rng.range(-1.0, 1.0)).collect();
    p.wn = sym_pd(&mut rng, nx, 0.5);
    p.x0 = (0..nx).map(|_| rng.range(-2.0, 2.0)).collect();
    p.ulb = vec![f64::NEG_INFINITY; nu];
    p.uub = vec![f64::INFINITY; nu];
    p
}

/// States, controls and costates of an LQR solution, one column vector per stage.
type Rollout = (Vec<Mat<f64>>, Vec<Mat<f64>>, Vec<Mat<f64>>);

/// Backward Riccati recursion with linear terms, then the forward roll-out. Returns the
/// states, controls and costates `pi_k = P_k x_k + p_k` (k = 1..=N).
fn riccati(p: &LqProblem) -> Rollout {
    let (n, nx, nu) = (p.n, p.nx, p.nu);
    let nz = nx + nu;
    let a = Mat::<f64>::from_fn(nx, nx, |i, j| p.a[i + j * nx]);
    let b = Mat::<f64>::from_fn(nx, nu, |i, j| p.b[i + j * nx]);
    let w = |i: usize, j: usize| p.w[i + j * nz];
    let qxx = Mat::<f64>::from_fn(nx, nx, w);
    let quu = Mat::<f64>::from_fn(nu, nu, |i, j| w(nx + i, nx + j));
    let qux = Mat::<f64>::from_fn(nu, nx, |i, j| w(nx + i, j));
    let qx = Mat::<f64>::from_fn(nx, 1, |i, _| p.wlin[i]);
    let qu = Mat::<f64>::from_fn(nu, 1, |i, _| p.wlin[nx + i]);
    let mut pm = vec![Mat::<f64>::zeros(nx, nx); n + 1];
    let mut pv = vec![Mat::<f64>::zeros(nx, 1); n + 1];
    let mut gain = vec![Mat::<f64>::zeros(nu, nx); n];
    let mut ff = vec![Mat::<f64>::zeros(nu, 1); n];
    pm[n] = Mat::<f64>::from_fn(nx, nx, |i, j| p.wn[i + j * nx]);
    for k in (0..n).rev() {
        let r = &quu + b.transpose() * &pm[k + 1] * &b;
        let s = &qux + b.transpose() * &pm[k + 1] * &a;
        let q = &qxx + a.transpose() * &pm[k + 1] * &a;
        let rv = &qu + b.transpose() * &pv[k + 1];
        let qv = &qx + a.transpose() * &pv[k + 1];
        let rinv = r.partial_piv_lu().inverse();
        gain[k] = -(&rinv * &s);
        ff[k] = -(&rinv * &rv);
        pm[k] = &q + s.transpose() * &gain[k];
        pv[k] = &qv + s.transpose() * &ff[k];
    }
    let mut xs = vec![Mat::<f64>::from_fn(nx, 1, |i, _| p.x0[i])];
    let mut us = Vec::new();
    let mut pis = vec![Mat::<f64>::zeros(nx, 1)];
    for k in 0..n {
        let u = &gain[k] * &xs[k] + &ff[k];
        let x = &a * &xs[k] + &b * &u;
        pis.push(&pm[k + 1] * &x + &pv[k + 1]);
        us.push(u);
        xs.push(x);
    }
    (xs, us, pis)
}

#[test]
fn unconstrained_lqr_equals_the_riccati_solution() {
    for (seed, n, nx, nu) in [(1, 10, 2, 1), (2, 8, 3, 2), (3, 15, 4, 2), (4, 1, 2, 2)] {
        let p = random_lq(seed, n, nx, nu);
        let (xs, us, pis) = riccati(&p);
        let mut s = Solver::new(&p, Settings::default()).unwrap();
        let info = s.solve(&p);
        assert_eq!(info.status, Status::Optimal, "seed {seed}: {info:?}");
        // a QP without rows is solved by the first full Newton step
        assert!(info.iterations <= 2, "seed {seed}: {} iterations", info.iterations);
        let scale = 1.0 + xs.iter().chain(&us).map(|m| m.norm_max()).fold(0.0, f64::max);
        for k in 0..=n {
            for i in 0..nx {
                assert!((s.x(k)[i] - xs[k][(i, 0)]).abs() < 1e-9 * scale, "seed {seed} x[{k}][{i}]");
                if k > 0 {
                    let pi = pis[k][(i, 0)];
                    assert!((s.pi(k)[i] - pi).abs() < 1e-8 * (1.0 + pi.abs()), "seed {seed} pi[{k}][{i}] {} vs {pi}", s.pi(k)[i]);
                }
            }
            if k < n {
                for i in 0..nu {
                    assert!((s.u(k)[i] - us[k][(i, 0)]).abs() < 1e-9 * scale, "seed {seed} u[{k}][{i}]");
                }
            }
        }
        let t = Trajectory::of(&s);
        let obj = common::check::objective(&p, &t);
        assert!((info.objective - obj).abs() <= 1e-12 * (1.0 + obj.abs()));
    }
}

/// `x_{k+1} = u_k` (2-D), cost `1/2 |x_k - r_k|^2`, boxes on `x_k` and `u_k`: the optimum is
/// `x_k = clip(r_k)` onto the intersection of the box of `x_k` and that of `u_{k-1}`.
struct ClipTracking {
    n: usize,
    r: Vec<[f64; 2]>,
    xl: Vec<[f64; 2]>,
    xu: Vec<[f64; 2]>,
    ul: Vec<[f64; 2]>,
    uu: Vec<[f64; 2]>,
    x0: [f64; 2],
}

impl ClipTracking {
    fn new(seed: u64, n: usize) -> Self {
        let mut rng = Rng::new(seed);
        let mut pair = |lo: f64, hi: f64| [rng.range(lo, hi), rng.range(lo, hi)];
        let r = (0..=n).map(|_| pair(-3.0, 3.0)).collect();
        let xl = (0..=n).map(|_| pair(-2.0, -0.5)).collect();
        let xu = (0..=n).map(|_| pair(0.0, 2.0)).collect();
        let ul = (0..n).map(|_| pair(-1.5, -0.2)).collect();
        let uu = (0..n).map(|_| pair(0.5, 1.5)).collect();
        // x_0 outside its own box: x_0's bounds must be ignored
        ClipTracking { n, r, xl, xu, ul, uu, x0: [5.0, -5.0] }
    }
    fn expected(&self, k: usize) -> [f64; 2] {
        let mut x = [0.0; 2];
        for i in 0..2 {
            let lo = self.xl[k][i].max(self.ul[k - 1][i]);
            let hi = self.xu[k][i].min(self.uu[k - 1][i]);
            x[i] = self.r[k][i].clamp(lo, hi);
        }
        x
    }
}

impl StageProblem for ClipTracking {
    fn horizon(&self) -> usize {
        self.n
    }
    fn dims(&self, k: usize) -> StageDims {
        StageDims { nx: 2, nu: if k < self.n { 2 } else { 0 }, ng: 0 }
    }
    fn initial_state(&self, x0: &mut [f64]) {
        x0.copy_from_slice(&self.x0);
    }
    fn cost(&self, k: usize, x: &[f64], _u: &[f64]) -> f64 {
        0.5 * ((x[0] - self.r[k][0]).powi(2) + (x[1] - self.r[k][1]).powi(2))
    }
    fn cost_gradient(&self, k: usize, x: &[f64], u: &[f64], g: &mut [f64]) {
        g[0] = x[0] - self.r[k][0];
        g[1] = x[1] - self.r[k][1];
        g[2..2 + u.len()].fill(0.0);
    }
    fn dynamics(&self, _k: usize, _x: &[f64], u: &[f64], next: &mut [f64]) {
        next.copy_from_slice(u);
    }
    fn dynamics_jacobian(&self, _k: usize, _x: &[f64], _u: &[f64], jac: &mut [f64]) {
        jac.fill(0.0);
        jac[4] = 1.0;
        jac[7] = 1.0;
    }
    fn constraints(&self, _k: usize, _x: &[f64], _u: &[f64], _g: &mut [f64]) {}
    fn constraints_jacobian(&self, _k: usize, _x: &[f64], _u: &[f64], _jac: &mut [f64]) {}
    fn lagrangian_hessian(&self, _k: usize, _x: &[f64], u: &[f64], sigma: f64, _pi: &[f64], _l: &[f64], h: &mut [f64]) {
        let nz = 2 + u.len();
        h.fill(0.0);
        h[0] = sigma;
        h[1 + nz] = sigma;
    }
    fn bounds(&self, k: usize, xlb: &mut [f64], xub: &mut [f64], ulb: &mut [f64], uub: &mut [f64]) {
        xlb.copy_from_slice(&self.xl[k]);
        xub.copy_from_slice(&self.xu[k]);
        if k < self.n {
            ulb.copy_from_slice(&self.ul[k]);
            uub.copy_from_slice(&self.uu[k]);
        }
    }
}

#[test]
fn box_constrained_tracking_optimum_is_the_clip() {
    for seed in 0..6 {
        let p = ClipTracking::new(seed, 12);
        // tight tolerance: at tol = 1e-6 an active bound is only met to about mu / lambda
        let mut s = Solver::new(&p, Settings { tol: 1e-10, ..Settings::default() }).unwrap();
        let info = s.solve(&p);
        assert_eq!(info.status, Status::Optimal, "seed {seed}: {info:?}");
        assert_eq!(s.x(0), &p.x0, "x_0 must stay the given state");
        let mut active = 0;
        for k in 1..=p.n {
            let e = p.expected(k);
            for i in 0..2 {
                assert!((s.x(k)[i] - e[i]).abs() < 1e-8, "seed {seed} x[{k}][{i}] = {} vs clip {}", s.x(k)[i], e[i]);
                assert!((s.u(k - 1)[i] - e[i]).abs() < 1e-8, "seed {seed} u[{}][{i}]", k - 1);
                active += (e[i] != p.r[k][i]) as usize;
            }
        }
        assert!(active > 3, "seed {seed}: too few active bounds ({active}) to test anything");
        let e = kkt(&p, &s);
        assert!(e.primal <= 1e-8 && e.stationarity <= 1e-6, "seed {seed}: {e:?}");
    }
}

/// Double integrator with a velocity floor row and control bounds: independent KKT check
/// and the same point as IPOPT.
#[test]
fn linear_rows_qp_is_a_kkt_point_and_matches_ipopt() {
    let mut p = LqProblem::double_integrator(20);
    p.x0 = vec![1.0, 0.5];
    // -v - 0.3 <= 0 and u - 0.8 <= 0 as rows (z = [p, v, u])
    p.ng = 2;
    p.c = vec![0.0, 0.0, -1.0, 0.0, 0.0, 1.0];
    p.d = vec![0.3, 0.8];
    p.ulb = vec![-1.5];
    p.uub = vec![1.5];
    let mut s = Solver::new(&p, Settings::default()).unwrap();
    let info = s.solve(&p);
    assert_eq!(info.status, Status::Optimal, "{info:?}");
    let e = kkt(&p, &s);
    assert!(e.primal <= 1e-8 && e.stationarity <= 1e-6 && e.dual <= 1e-8 && e.complementarity <= 1e-6, "{e:?}");
    let active = (0..p.n).filter(|&k| s.lambda(k)[0] > 1e-3).count();
    assert!(active > 0, "velocity floor never active");
    let r = ipopt_solve(&p);
    assert_eq!(r.status, IpoptStatus::SolveSucceeded);
    let d = Trajectory::of(&s).distance(&Trajectory::of_ipopt(&r));
    assert!(d < 1e-5, "distance to IPOPT {d}");
    assert!((info.objective - r.objective).abs() <= 1e-6 * (1.0 + r.objective.abs()));
    for k in 0..p.n {
        for i in 0..2 {
            assert!((s.lambda(k)[i] - r.lambda[k][i]).abs() < 1e-4 * (1.0 + r.lambda[k][i].abs()), "lambda[{k}][{i}]");
        }
    }
}

/// Ours vs IPOPT on a nonconvex problem: both optimal, same objective to 1e-6 relative
/// (ours never worse), same solution when the objectives agree.
fn compare_with_ipopt<P: StageProblem>(name: &str, p: &P) -> (usize, usize) {
    // default tolerances first: optimal, and the objective already as good as IPOPT's
    let mut s = Solver::new(p, Settings::default()).unwrap();
    let info = s.solve(p);
    assert_eq!(info.status, Status::Optimal, "{name} (default tol): {info:?}");
    let f_default = penalised_objective(p, &Trajectory::of(&s));
    let iters_default = info.iterations;
    // then tight, for comparing solutions in flat directions
    let mut s = Solver::new(p, Settings { tol: 1e-9, ..Settings::default() }).unwrap();
    let info = s.solve(p);
    assert_eq!(info.status, Status::Optimal, "{name}: {info:?}");
    let e = kkt(p, &s);
    assert!(e.primal <= 1e-7 && e.stationarity <= 1e-5 && e.dual <= 1e-7, "{name}: {e:?}");
    let r = ipopt_solve(p);
    assert_eq!(r.status, IpoptStatus::SolveSucceeded, "{name}");
    let (ours, theirs) = (Trajectory::of(&s), Trajectory::of_ipopt(&r));
    let (fo, fi) = (penalised_objective(p, &ours), penalised_objective(p, &theirs));
    let rel = 1e-6 * (1.0 + fi.abs());
    assert!(fo <= fi + rel, "{name}: ours {fo} worse than IPOPT {fi}");
    assert!(f_default <= fi + rel, "{name}: ours at default tol {f_default} worse than IPOPT {fi}");
    if (fo - fi).abs() <= rel {
        let d = ours.distance(&theirs);
        assert!(d < 1e-4, "{name}: same objective but solutions {d} apart");
    }
    (iters_default, r.iterations)
}

#[test]
fn nonconvex_disk_problem_matches_ipopt() {
    for n in [8, 16, 30] {
        let p = DiskProblem::new(n);
        let (ours, ipopt) = compare_with_ipopt(&format!("disk N={n}"), &p);
        eprintln!("disk N={n}: {ours} iterations (IPOPT {ipopt})");
    }
}

#[test]
fn nonconvex_random_problems_match_ipopt() {
    let mut compared = 0;
    for seed in 0..12u64 {
        let o = RandomOptions { horizon: 3 + (seed as usize % 5), nonlinearity: 0.6, ..RandomOptions::default() };
        let p = RandomProblem::new(300 + seed, o);
        let (ours, ipopt) = compare_with_ipopt(&format!("random seed {seed}"), &p);
        eprintln!("random seed {seed}: {ours} iterations (IPOPT {ipopt})");
        compared += 1;
    }
    assert_eq!(compared, 12);
}

/// A floor on the slacks the row weights see (`Settings::slack_floor`) takes the nearly active
/// rows a little less than exactly per step; the convergence test is the same, so the solve
/// must reach a KKT point to the same accuracy, with the exact steps' objective (on problems
/// where both reach one optimum).
#[test]
fn a_slack_floor_in_the_row_weights_reaches_the_same_kkt_point() {
    fn check<P: StageProblem>(name: &str, p: &P) {
        let tight = Settings { tol: 1e-9, ..Settings::default() };
        let mut exact = Solver::new(p, tight.clone()).unwrap();
        let info = exact.solve(p);
        assert_eq!(info.status, Status::Optimal, "{name}");
        let mut iterations = vec![info.iterations];
        let f_exact = penalised_objective(p, &Trajectory::of(&exact));
        for floor in [1e-3, 1e-6] {
            let mut s = Solver::new(p, Settings { slack_floor: floor, ..tight.clone() }).unwrap();
            let info = s.solve(p);
            assert_eq!(info.status, Status::Optimal, "{name}, floor {floor}: {info:?}");
            let e = kkt(p, &s);
            assert!(e.primal <= 1e-7 && e.stationarity <= 1e-5 && e.dual <= 1e-7, "{name}, floor {floor}: {e:?}");
            let f = penalised_objective(p, &Trajectory::of(&s));
            assert!((f - f_exact).abs() <= 1e-6 * (1.0 + f_exact.abs()), "{name}, floor {floor}: {f} vs {f_exact}");
            iterations.push(info.iterations);
            // the floor binds: another path to the point
            assert!(Trajectory::of(&s).distance(&Trajectory::of(&exact)) > 0.0, "{name}, floor {floor}");
        }
        eprintln!("{name}: iterations exact / floor 1e-3 / 1e-6: {iterations:?}");
    }
    for n in [8, 16] {
        check(&format!("disk N={n}"), &DiskProblem::new(n));
    }
    for seed in 0..6u64 {
        let o = RandomOptions { horizon: 3 + (seed as usize % 5), nonlinearity: 0.6, ..RandomOptions::default() };
        check(&format!("random seed {seed}"), &RandomProblem::new(300 + seed, o));
    }
}

/// Pendulum `theta'' = -sin(theta) + u` (explicit Euler), swing towards upright with bounded
/// torque: trigonometric dynamics, a nonconvex Lagrangian.
struct Pendulum {
    n: usize,
    dt: f64,
    umax: f64,
}

impl StageProblem for Pendulum {
    fn horizon(&self) -> usize {
        self.n
    }
    fn dims(&self, k: usize) -> StageDims {
        StageDims { nx: 2, nu: if k < self.n { 1 } else { 0 }, ng: 0 }
    }
    fn initial_state(&self, x0: &mut [f64]) {
        x0.copy_from_slice(&[0.3, 0.0]);
    }
    fn cost(&self, k: usize, x: &[f64], u: &[f64]) -> f64 {
        let w = if k == self.n { 20.0 } else { 1.0 };
        w * (1.0 + x[0].cos() + 0.1 * x[1] * x[1]) + u.iter().map(|v| 0.05 * v * v).sum::<f64>()
    }
    fn cost_gradient(&self, k: usize, x: &[f64], u: &[f64], g: &mut [f64]) {
        let w = if k == self.n { 20.0 } else { 1.0 };
        g[0] = -w * x[0].sin();
        g[1] = 0.2 * w * x[1];
        if !u.is_empty() {
            g[2] = 0.1 * u[0];
        }
    }
    fn dynamics(&self, _k: usize, x: &[f64], u: &[f64], next: &mut [f64]) {
        next[0] = x[0] + self.dt * x[1];
        next[1] = x[1] + self.dt * (-x[0].sin() + u[0]);
    }
    fn dynamics_jacobian(&self, _k: usize, x: &[f64], _u: &[f64], jac: &mut [f64]) {
        // column-major 2 x 3
        jac.copy_from_slice(&[1.0, -self.dt * x[0].cos(), self.dt, 1.0, 0.0, self.dt]);
    }
    fn constraints(&self, _k: usize, _x: &[f64], _u: &[f64], _g: &mut [f64]) {}
    fn constraints_jacobian(&self, _k: usize, _x: &[f64], _u: &[f64], _jac: &mut [f64]) {}
    fn lagrangian_hessian(&self, k: usize, x: &[f64], u: &[f64], sigma: f64, pi: &[f64], _l: &[f64], h: &mut [f64]) {
        let nz = 2 + u.len();
        let w = if k == self.n { 20.0 } else { 1.0 };
        h.fill(0.0);
        h[0] = -sigma * w * x[0].cos();
        h[1 + nz] = 0.2 * sigma * w;
        if nz == 3 {
            h[2 + 2 * nz] = 0.1 * sigma;
            h[0] += pi[1] * self.dt * x[0].sin();
        }
    }
    fn bounds(&self, k: usize, xlb: &mut [f64], xub: &mut [f64], ulb: &mut [f64], uub: &mut [f64]) {
        common::control_box(k < self.n, self.umax, xlb, xub, ulb, uub);
    }
}

#[test]
fn pendulum_swing_matches_ipopt() {
    let p = Pendulum { n: 40, dt: 0.1, umax: 0.8 };
    let (ours, ipopt) = compare_with_ipopt("pendulum", &p);
    eprintln!("pendulum: {ours} iterations (IPOPT {ipopt})");
}

/// A control pinned by equal (or nearly equal) bounds is held at their midpoint and taken
/// out of the Newton step; the rest is still optimal: the same objective as IPOPT, which
/// makes such variables parameters. A pair of bound rows with no interior would otherwise
/// leave every step stuck at the fraction-to-boundary rule.
#[test]
fn pinned_control_is_held_and_the_rest_is_optimal() {
    for (lo, hi) in [(0.25, 0.25), (0.25 - 1e-9, 0.25 + 1e-9)] {
        let mut p = random_lq(7, 12, 3, 2);
        p.ulb = vec![f64::NEG_INFINITY, lo];
        p.uub = vec![f64::INFINITY, hi];
        let r = ipopt_solve(&p);
        assert_eq!(r.status, IpoptStatus::SolveSucceeded);
        for mu_strategy in [MuStrategy::Monotone, MuStrategy::PredictorCorrector] {
            let mut s = Solver::new(&p, Settings { mu_strategy, ..Settings::default() }).unwrap();
            let info = s.solve(&p);
            assert_eq!(info.status, Status::Optimal, "{mu_strategy:?} [{lo}, {hi}]: {info:?}");
            assert!(info.iterations <= 30, "{mu_strategy:?}: {} iterations", info.iterations);
            for k in 0..p.n {
                assert_eq!(s.u(k)[1], 0.5 * (lo + hi), "u[{k}] not held");
            }
            assert!((info.objective - r.objective).abs() <= 1e-6 * (1.0 + r.objective.abs()), "{} vs IPOPT {}", info.objective, r.objective);
        }
    }
}

/// A constant dynamics Jacobian (`dynamics_jacobian_constant`, which the LQ problems declare) is
/// evaluated once per solve, and a pinned control's columns are taken out of that copy: a solver
/// that held the control pinned in one solve and then solves with it free gives the bits of a new
/// solver, and so does one that pins it again.
#[test]
fn a_constant_dynamics_jacobian_is_taken_anew_in_each_solve() {
    let mut p = random_lq(7, 12, 3, 2);
    let free = (p.ulb.clone(), p.uub.clone());
    let pinned = (vec![f64::NEG_INFINITY, 0.25], vec![f64::INFINITY, 0.25]);
    let bits = |s: &Solver, n: usize| (0..n).map(|k| s.u(k).iter().map(|v| v.to_bits()).collect::<Vec<_>>()).collect::<Vec<_>>();
    let mut reused = Solver::new(&p, Settings::default()).unwrap();
    for (lb, ub) in [pinned.clone(), free, pinned] {
        (p.ulb, p.uub) = (lb, ub);
        // (a cold solve starts from the stored controls: the fresh solver's, zero)
        for k in 0..p.n {
            reused.set_u(k, &vec![0.0; p.nu]);
        }
        let a = reused.solve(&p);
        let mut fresh = Solver::new(&p, Settings::default()).unwrap();
        let b = fresh.solve(&p);
        assert_eq!(a.status, Status::Optimal, "{a:?}");
        assert_eq!((a.iterations, a.objective.to_bits()), (b.iterations, b.objective.to_bits()), "{a:?} {b:?}");
        assert_eq!(bits(&reused, p.n), bits(&fresh, p.n));
    }
}

/// A tolerance below round-off cannot be met: the solve stops at IPOPT's "acceptable level"
/// (KKT error under `acceptable_tol` for `acceptable_iter` iterations in a row) at the same
/// optimum; with that rule off it never claims to have converged.
#[test]
fn unreachable_tolerance_stops_at_the_acceptable_level() {
    let p = random_lq(3, 10, 3, 2);
    let mut exact = Solver::new(&p, Settings::default()).unwrap();
    let reference = exact.solve(&p);
    assert_eq!(reference.status, Status::Optimal);
    let tight = Settings { tol: 1e-300, polish: false, max_iter: 80, ..Settings::default() };
    let mut s = Solver::new(&p, tight.clone()).unwrap();
    let info = s.solve(&p);
    assert_eq!(info.status, Status::Acceptable, "{info:?}");
    assert!(info.iterations < 80);
    assert!((info.objective - reference.objective).abs() <= 1e-6 * (1.0 + reference.objective.abs()));
    let mut s = Solver::new(&p, Settings { acceptable_iter: 0, ..tight }).unwrap();
    let status = s.solve(&p).status;
    assert!(matches!(status, Status::MaxIterations | Status::NumericalError), "{status:?}");
}
