//! The structured (Riccati) Newton step against a dense LU factorisation (faer) of the FULL,
//! unreduced primal-dual Newton system, assembled here from the problem's own evaluations.
//!
//! Unknowns: `dz_k` (all stages, without `x_0`), `dpi_k` (k = 1..N), and per row `ds`,
//! `dlam`, plus `dt`, `dzeta` for soft rows. Equations: stationarity with the Lagrangian
//! Hessian + delta I, linearised dynamics, linearised rows `g + s - t = 0`, the two
//! complementarity rows and the soft-row stationarity `l2 dt - dlam - dzeta = -(l1 + l2 t - lam - zeta)`.

#![allow(clippy::needless_range_loop)]

mod common;

use common::random::{RandomOptions, RandomProblem, Rng};
use common::DiskProblem;
use faer::prelude::*;
use faer::Mat;
use stageipm::{RowKind, Settings, Solver, StageProblem};

/// Unknowns of one row: `ds`, `dlam`, and `(dt, dzeta)` for a soft row.
type RowUnknowns = (usize, usize, Option<(usize, usize)>);

/// Index of every unknown of the dense system.
struct Layout {
    /// `z[k][a]`: index of `dz_k[a]` (None for `x_0`)
    z: Vec<Vec<Option<usize>>>,
    /// `pi[k][i]`: index of `dpi_k[i]` (empty at k = 0)
    pi: Vec<Vec<usize>>,
    /// per stage and row: (ds, dlam, Some((dt, dzeta)) for soft rows)
    rows: Vec<Vec<RowUnknowns>>,
    n: usize,
}

/// Builds and solves the dense system at the solver's current point, then compares every
/// component of the solver's own step. Returns the largest difference relative to the
/// solution scale.
fn compare_with_dense<P: StageProblem>(p: &P, s: &Solver, mu: f64, delta: f64) -> f64 {
    let n = p.horizon();
    let mut lay = Layout { z: vec![], pi: vec![], rows: vec![], n: 0 };
    let mut next = 0usize;
    let mut take = || {
        next += 1;
        next - 1
    };
    for k in 0..=n {
        let d = p.dims(k);
        lay.z.push((0..d.nz()).map(|a| if k == 0 && a < d.nx { None } else { Some(take()) }).collect());
    }
    for k in 0..=n {
        let nx = if k == 0 { 0 } else { p.dims(k).nx };
        lay.pi.push((0..nx).map(|_| take()).collect());
    }
    for k in 0..=n {
        let v = s.debug_stage_step(k);
        lay.rows.push((0..v.m).map(|i| (take(), take(), if v.soft[i] { Some((take(), take())) } else { None })).collect());
    }
    lay.n = next;
    let dim = lay.n;
    let mut a = Mat::<f64>::zeros(dim, dim);
    let mut b = Mat::<f64>::zeros(dim, 1);

    for k in 0..=n {
        let d = p.dims(k);
        let (nx, ng, nz) = (d.nx, d.ng, d.nz());
        let (x, u) = (s.x(k), s.u(k));
        let v = s.debug_stage_step(k);
        let nb = v.m - ng;
        // problem evaluations at the current point
        let mut grad = vec![0.0; nz];
        p.cost_gradient(k, x, u, &mut grad);
        let mut gval = vec![0.0; ng];
        p.constraints(k, x, u, &mut gval);
        let mut gjac_user = vec![0.0; ng * nz];
        p.constraints_jacobian(k, x, u, &mut gjac_user);
        let pi_next: Vec<f64> = if k < n { s.pi(k + 1).to_vec() } else { vec![] };
        let mut hess = vec![0.0; nz * nz];
        p.lagrangian_hessian(k, x, u, 1.0, &pi_next, &v.lam[..ng], &mut hess);
        // full row Jacobian (user rows, then bound rows) and values, checked against the
        // problem's bounds
        let m = v.m;
        let mut gj = vec![0.0; m * nz];
        let mut g = vec![0.0; m];
        for i in 0..ng {
            g[i] = gval[i];
            for c in 0..nz {
                gj[i + c * m] = gjac_user[i + c * ng];
            }
        }
        let (mut xl, mut xu, mut ul, mut uu) = (vec![0.0; nx], vec![0.0; nx], vec![0.0; d.nu], vec![0.0; d.nu]);
        p.bounds(k, &mut xl, &mut xu, &mut ul, &mut uu);
        let lb: Vec<f64> = xl.iter().chain(&ul).copied().collect();
        let ub: Vec<f64> = xu.iter().chain(&uu).copied().collect();
        let expected_nb = (if k == 0 { nx } else { 0 }..nz)
            .map(|c| lb[c].is_finite() as usize + ub[c].is_finite() as usize)
            .sum::<usize>();
        assert_eq!(nb, expected_nb, "stage {k}: bound rows");
        for j in 0..nb {
            let (c, sg, bv) = (v.bidx[j], v.bsign[j], v.bval[j]);
            let want = if sg > 0.0 { ub[c] } else { lb[c] };
            assert_eq!(bv, want, "stage {k} bound row {j}");
            g[ng + j] = sg * (s.x(k).iter().chain(s.u(k)).nth(c).unwrap() - bv);
            gj[ng + j + c * m] = sg;
        }
        for i in 0..m {
            assert!((g[i] - v.g[i]).abs() <= 1e-12 * (1.0 + g[i].abs()), "stage {k} row {i}: g {} vs {}", g[i], v.g[i]);
        }
        // stationarity rows
        for a_ in 0..nz {
            let Some(r) = lay.z[k][a_] else { continue };
            let mut res = grad[a_];
            for b_ in 0..nz {
                if let Some(c) = lay.z[k][b_] {
                    a[(r, c)] += hess[a_ + b_ * nz] + if a_ == b_ { delta } else { 0.0 };
                }
            }
            if k < n {
                let nx1 = p.dims(k + 1).nx;
                let mut fj = vec![0.0; nx1 * nz];
                p.dynamics_jacobian(k, x, u, &mut fj);
                for i in 0..nx1 {
                    a[(r, lay.pi[k + 1][i])] += fj[i + a_ * nx1];
                    res += fj[i + a_ * nx1] * pi_next[i];
                }
            }
            if k > 0 && a_ < nx {
                a[(r, lay.pi[k][a_])] -= 1.0;
                res -= s.pi(k)[a_];
            }
            for i in 0..m {
                a[(r, lay.rows[k][i].1)] += gj[i + a_ * m];
                res += gj[i + a_ * m] * v.lam[i];
            }
            b[(r, 0)] = -res;
        }
        // linearised dynamics into stage k+1, written on the dpi_{k+1} equations
        if k < n {
            let nx1 = p.dims(k + 1).nx;
            let mut fj = vec![0.0; nx1 * nz];
            p.dynamics_jacobian(k, x, u, &mut fj);
            let mut f = vec![0.0; nx1];
            p.dynamics(k, x, u, &mut f);
            for i in 0..nx1 {
                let r = lay.pi[k + 1][i];
                for c in 0..nz {
                    if let Some(col) = lay.z[k][c] {
                        a[(r, col)] += fj[i + c * nx1];
                    }
                }
                a[(r, lay.z[k + 1][i].unwrap())] -= 1.0;
                b[(r, 0)] = -(f[i] - s.x(k + 1)[i]);
            }
        }
        // rows
        for i in 0..m {
            let (ids, idl, soft) = lay.rows[k][i];
            let (sv, lam, t, zeta) = (v.s[i], v.lam[i], v.t[i], v.zeta[i]);
            // linearised row, written on the ds equation slot
            for c in 0..nz {
                if let Some(col) = lay.z[k][c] {
                    a[(ids, col)] += gj[i + c * m];
                }
            }
            a[(ids, ids)] += 1.0;
            // complementarity S dlam + Lam ds, written on the dlam slot
            a[(idl, idl)] += sv;
            a[(idl, ids)] += lam;
            b[(idl, 0)] = mu - sv * lam;
            match soft {
                None => {
                    assert_eq!(t, 0.0, "hard row with t != 0");
                    b[(ids, 0)] = -(g[i] + sv);
                }
                Some((idt, idz)) => {
                    a[(ids, idt)] -= 1.0;
                    b[(ids, 0)] = -(g[i] + sv - t);
                    // T dzeta + Zeta dt
                    a[(idz, idz)] += t;
                    a[(idz, idt)] += zeta;
                    b[(idz, 0)] = mu - t * zeta;
                    // l2 dt - dlam - dzeta
                    let (l1, l2) = (v.l1[i], v.l2[i]);
                    a[(idt, idt)] += l2;
                    a[(idt, idl)] -= 1.0;
                    a[(idt, idz)] -= 1.0;
                    b[(idt, 0)] = -(l1 + l2 * t - lam - zeta);
                }
            }
        }
    }

    let lu = a.full_piv_lu();
    lu.solve_in_place(b.as_mut());
    let sol = |i: usize| b[(i, 0)];
    let scale = (0..dim).map(|i| sol(i).abs()).fold(1.0, f64::max);
    let mut worst: f64 = 0.0;
    let mut cmp = |what: &str, k: usize, i: usize, structured: f64, dense: f64| {
        let e = (structured - dense).abs() / scale;
        assert!(e.is_finite(), "{what} stage {k} [{i}]: {structured} vs {dense}");
        if e > 1e-10 {
            panic!("{what} stage {k} [{i}]: structured {structured:e} vs dense {dense:e} (scale {scale:e})");
        }
        worst = worst.max(e);
    };
    for k in 0..=n {
        let v = s.debug_stage_step(k);
        for (c, idx) in lay.z[k].iter().enumerate() {
            match idx {
                Some(i) => cmp("dz", k, c, v.dz[c], sol(*i)),
                None => cmp("dx_0", k, c, v.dz[c], 0.0),
            }
        }
        for (i, &idx) in lay.pi[k].iter().enumerate() {
            cmp("pi + dpi", k, i, v.pi_new[i], s.pi(k)[i] + sol(idx));
        }
        for (i, &(ids, idl, soft)) in lay.rows[k].iter().enumerate() {
            cmp("ds", k, i, v.ds[i], sol(ids));
            cmp("dlam", k, i, v.dlam[i], sol(idl));
            match soft {
                Some((idt, idz)) => {
                    cmp("dt", k, i, v.dt[i], sol(idt));
                    cmp("dzeta", k, i, v.dzeta[i], sol(idz));
                }
                None => {
                    cmp("dt (hard)", k, i, v.dt[i], 0.0);
                    cmp("dzeta (hard)", k, i, v.dzeta[i], 0.0);
                }
            }
        }
    }
    worst
}

fn random_options(rng: &mut Rng) -> RandomOptions {
    RandomOptions {
        horizon: rng.int(1, 6),
        max_nx: rng.int(1, 4),
        max_nu: rng.int(1, 3),
        max_ng: rng.int(0, 3),
        soft: 0.4,
        bounds: 0.4,
        nonlinearity: 0.4,
        pull: 2.0,
        equal_dims: false,
    }
}

/// Stages of equal size, as a robot model's: the Riccati recursion's fixed-size kernels (for
/// 2..=6 states and 1..=3 controls) and its run-time-size ones (here 7 states or 4 controls)
/// both give the dense KKT solution.
#[test]
fn structured_step_matches_dense_kkt_with_fixed_size_stages() {
    let mut compared = 0;
    for (case, (nx, nu)) in [(2, 1), (3, 2), (5, 3), (6, 3), (7, 2), (4, 4)].into_iter().enumerate() {
        for seed in 0..3u64 {
            let o = RandomOptions { horizon: 4, max_nx: nx, max_nu: nu, max_ng: 3, equal_dims: true, ..RandomOptions::default() };
            let p = RandomProblem::new(7000 + 10 * case as u64 + seed, o);
            let mut s = Solver::new(&p, Settings::default()).unwrap();
            for delta in [0.0, 1e-3, 1.0, 100.0] {
                if s.debug_newton_step(&p, 1e-2, delta).is_ok() {
                    compare_with_dense(&p, &s, 1e-2, delta);
                    compared += 1;
                    break;
                }
            }
        }
    }
    assert_eq!(compared, 18, "every case factorised");
}

/// Cold starting point (rolled-out states, pi = 0, lam = mu / s).
#[test]
fn structured_step_matches_dense_kkt_at_the_cold_start() {
    let mut rng = Rng::new(7);
    let (mut compared, mut without_delta) = (0, 0);
    let mut soft_rows = 0;
    let mut bound_rows = 0;
    for case in 0..40u64 {
        let p = RandomProblem::new(1000 + case, random_options(&mut rng));
        let mu = [0.1, 1e-2, 1e-4][case as usize % 3];
        let mut s = Solver::new(&p, Settings::default()).unwrap();
        // delta = 0 when the reduced Hessians are positive definite, else the smallest
        // regularisation of the list that makes them so
        for delta in [0.0, 1e-3, 1.0, 100.0] {
            if s.debug_newton_step(&p, mu, delta).is_ok() {
                compare_with_dense(&p, &s, mu, delta);
                compared += 1;
                without_delta += (delta == 0.0) as usize;
                for k in 0..=p.horizon() {
                    let v = s.debug_stage_step(k);
                    soft_rows += v.soft.iter().filter(|&&b| b).count();
                    bound_rows += v.m - p.dims(k).ng;
                }
                break;
            }
        }
    }
    assert_eq!(compared, 40, "the step could not be computed on some problems");
    assert!(without_delta >= 30, "only {without_delta} cases were regular without delta");
    assert!(soft_rows > 20 && bound_rows > 20, "too few soft ({soft_rows}) / bound ({bound_rows}) rows exercised");
}

/// From an iterate with non-zero dynamics defects and multipliers (a few iterations of a
/// solve, then states moved off the dynamics), with and without regularisation.
#[test]
fn structured_step_matches_dense_kkt_off_the_dynamics() {
    let mut rng = Rng::new(11);
    let mut compared = 0;
    for case in 0..30u64 {
        let p = RandomProblem::new(5000 + case, random_options(&mut rng));
        let mut s = Solver::new(&p, Settings { max_iter: 3, ..Settings::default() }).unwrap();
        s.solve(&p);
        let n = p.horizon();
        for k in 1..=n {
            let x: Vec<f64> = s.x(k).iter().map(|v| v + rng.range(-0.3, 0.3)).collect();
            s.set_x(k, &x);
        }
        let delta = [1e-2, 1.0, 100.0][case as usize % 3];
        let mu = [1e-3, 0.05][case as usize % 2];
        if s.debug_newton_step_warm(&p, mu, delta).is_ok() {
            assert!(
                (1..=n).any(|k| s.pi(k).iter().any(|v| v.abs() > 1e-6)),
                "case {case}: multipliers were not taken from the iterate"
            );
            compare_with_dense(&p, &s, mu, delta);
            compared += 1;
        }
    }
    assert!(compared >= 25, "only {compared} of 30 steps could be computed");
}

/// A nonconvex problem whose disk row is violated at the start (rows with `g > 0`).
#[test]
fn structured_step_matches_dense_kkt_on_the_disk_problem() {
    let p = DiskProblem::new(12);
    let mut s = Solver::new(&p, Settings::default()).unwrap();
    // the straight path through the disk centre from controls (2, 0)
    for k in 0..12 {
        s.set_u(k, &[2.0, 0.0]);
    }
    // lam = mu / s = 10 on violated rows makes the Hessian 2 - 2 lam < 0: regularise
    s.debug_newton_step(&p, 0.1, 50.0).expect("step");
    let violated = (0..=12).filter(|&k| s.debug_stage_step(k).g[0] > 0.0).count();
    assert!(violated > 0);
    compare_with_dense(&p, &s, 0.1, 50.0);
}

#[test]
fn soft_rows_with_quadratic_penalty_match_dense_kkt() {
    let mut rng = Rng::new(3);
    for case in 0..10u64 {
        let mut p = RandomProblem::new(9000 + case, RandomOptions { soft: 1.0, ..random_options(&mut rng) });
        for st in p.stages.iter_mut() {
            for kd in st.kind.iter_mut() {
                *kd = RowKind::Soft { l1: 2.0, l2: 3.0 };
            }
        }
        let mut s = Solver::new(&p, Settings::default()).unwrap();
        s.debug_newton_step(&p, 0.1, 1.0).expect("step");
        compare_with_dense(&p, &s, 0.1, 1.0);
    }
}
