//! Stage problems and an independent KKT check shared by the tests.
#![allow(dead_code, clippy::needless_range_loop)]

pub mod lqr;

use stageipm::{RowKind, StageDims, StageProblem};
use stageipm_ipopt::IpoptResult;

/// A planar double integrator `[p; v]`, `u = a`, driven past a disk it must not enter:
/// row `R^2 - |p - c|^2 <= 0` at every stage (at stage 0 it only depends on `x_0`).
pub struct DiskAvoid {
    pub n: usize,
    pub dt: f64,
    pub x0: [f64; 4],
    pub goal: [f64; 2],
    pub centre: [f64; 2],
    pub radius: f64,
    pub amax: f64,
    pub vmax: f64,
}

impl DiskAvoid {
    pub fn example() -> DiskAvoid {
        DiskAvoid {
            n: 20,
            dt: 0.25,
            x0: [-3.0, 0.2, 0.0, 0.0],
            goal: [3.0, 0.0],
            centre: [0.0, 0.0],
            radius: 1.0,
            amax: 2.0,
            vmax: 3.0,
        }
    }
    const WU: f64 = 1.0;
    const WP: f64 = 0.1;
    const WF: f64 = 50.0;
}

impl StageProblem for DiskAvoid {
    fn horizon(&self) -> usize {
        self.n
    }
    fn dims(&self, k: usize) -> StageDims {
        StageDims { nx: 4, nu: if k < self.n { 2 } else { 0 }, ng: 1 }
    }
    fn initial_state(&self, x0: &mut [f64]) {
        x0.copy_from_slice(&self.x0);
    }
    fn cost(&self, k: usize, x: &[f64], u: &[f64]) -> f64 {
        let e2 = (x[0] - self.goal[0]).powi(2) + (x[1] - self.goal[1]).powi(2);
        if k < self.n {
            0.5 * Self::WU * (u[0] * u[0] + u[1] * u[1]) + 0.5 * Self::WP * e2
        } else {
            0.5 * Self::WF * (e2 + x[2] * x[2] + x[3] * x[3])
        }
    }
    fn cost_gradient(&self, k: usize, x: &[f64], u: &[f64], grad: &mut [f64]) {
        let (ex, ey) = (x[0] - self.goal[0], x[1] - self.goal[1]);
        if k < self.n {
            grad.copy_from_slice(&[Self::WP * ex, Self::WP * ey, 0.0, 0.0, Self::WU * u[0], Self::WU * u[1]]);
        } else {
            grad.copy_from_slice(&[Self::WF * ex, Self::WF * ey, Self::WF * x[2], Self::WF * x[3]]);
        }
    }
    fn dynamics(&self, _k: usize, x: &[f64], u: &[f64], next: &mut [f64]) {
        let (dt, h) = (self.dt, 0.5 * self.dt * self.dt);
        next[0] = x[0] + dt * x[2] + h * u[0];
        next[1] = x[1] + dt * x[3] + h * u[1];
        next[2] = x[2] + dt * u[0];
        next[3] = x[3] + dt * u[1];
    }
    fn dynamics_jacobian(&self, _k: usize, _x: &[f64], _u: &[f64], jac: &mut [f64]) {
        let (dt, h) = (self.dt, 0.5 * self.dt * self.dt);
        jac.fill(0.0);
        let mut set = |r: usize, c: usize, v: f64| jac[c * 4 + r] = v;
        for i in 0..4 {
            set(i, i, 1.0);
        }
        set(0, 2, dt);
        set(1, 3, dt);
        set(0, 4, h);
        set(1, 5, h);
        set(2, 4, dt);
        set(3, 5, dt);
    }
    fn constraints(&self, _k: usize, x: &[f64], _u: &[f64], g: &mut [f64]) {
        g[0] = self.radius.powi(2) - (x[0] - self.centre[0]).powi(2) - (x[1] - self.centre[1]).powi(2);
    }
    fn constraints_jacobian(&self, _k: usize, x: &[f64], _u: &[f64], jac: &mut [f64]) {
        jac.fill(0.0);
        jac[0] = -2.0 * (x[0] - self.centre[0]);
        jac[1] = -2.0 * (x[1] - self.centre[1]);
    }
    fn lagrangian_hessian(
        &self,
        k: usize,
        _x: &[f64],
        _u: &[f64],
        sigma: f64,
        _pi_next: &[f64],
        lambda: &[f64],
        hess: &mut [f64],
    ) {
        let nz = self.dims(k).nz();
        hess.fill(0.0);
        let w = if k < self.n { Self::WP } else { Self::WF };
        hess[0] = sigma * w - 2.0 * lambda[0];
        hess[nz + 1] = sigma * w - 2.0 * lambda[0];
        if k < self.n {
            hess[4 * nz + 4] = sigma * Self::WU;
            hess[5 * nz + 5] = sigma * Self::WU;
        } else {
            hess[2 * nz + 2] = sigma * Self::WF;
            hess[3 * nz + 3] = sigma * Self::WF;
        }
    }
    fn bounds(&self, _k: usize, xlb: &mut [f64], xub: &mut [f64], ulb: &mut [f64], uub: &mut [f64]) {
        xlb.copy_from_slice(&[f64::NEG_INFINITY, f64::NEG_INFINITY, -self.vmax, -self.vmax]);
        xub.copy_from_slice(&[f64::INFINITY, f64::INFINITY, self.vmax, self.vmax]);
        ulb.fill(-self.amax);
        uub.fill(self.amax);
    }
}

/// `x_{k+1} = x_k + u_k` in 1-D from `x0`, cost `r/2 sum u^2`, optional `|u| <= umax`,
/// and one terminal row `target - x_N <= 0` of the given kind.
pub struct Reach {
    pub n: usize,
    pub x0: f64,
    pub r: f64,
    pub umax: Option<f64>,
    pub target: f64,
    pub kind: RowKind,
}

impl StageProblem for Reach {
    fn horizon(&self) -> usize {
        self.n
    }
    fn dims(&self, k: usize) -> StageDims {
        if k < self.n {
            StageDims { nx: 1, nu: 1, ng: 0 }
        } else {
            StageDims { nx: 1, nu: 0, ng: 1 }
        }
    }
    fn initial_state(&self, x0: &mut [f64]) {
        x0[0] = self.x0;
    }
    fn cost(&self, _k: usize, _x: &[f64], u: &[f64]) -> f64 {
        u.iter().map(|u| 0.5 * self.r * u * u).sum()
    }
    fn cost_gradient(&self, k: usize, _x: &[f64], u: &[f64], grad: &mut [f64]) {
        grad[0] = 0.0;
        if k < self.n {
            grad[1] = self.r * u[0];
        }
    }
    fn dynamics(&self, _k: usize, x: &[f64], u: &[f64], next: &mut [f64]) {
        next[0] = x[0] + u[0];
    }
    fn dynamics_jacobian(&self, _k: usize, _x: &[f64], _u: &[f64], jac: &mut [f64]) {
        jac.copy_from_slice(&[1.0, 1.0]);
    }
    fn constraints(&self, _k: usize, x: &[f64], _u: &[f64], g: &mut [f64]) {
        if !g.is_empty() {
            g[0] = self.target - x[0];
        }
    }
    fn constraints_jacobian(&self, _k: usize, _x: &[f64], _u: &[f64], jac: &mut [f64]) {
        if !jac.is_empty() {
            jac[0] = -1.0;
        }
    }
    fn lagrangian_hessian(
        &self,
        k: usize,
        _x: &[f64],
        _u: &[f64],
        sigma: f64,
        _pi_next: &[f64],
        _lambda: &[f64],
        hess: &mut [f64],
    ) {
        hess.fill(0.0);
        if k < self.n {
            hess[3] = sigma * self.r;
        }
    }
    fn bounds(&self, _k: usize, xlb: &mut [f64], xub: &mut [f64], ulb: &mut [f64], uub: &mut [f64]) {
        xlb.fill(f64::NEG_INFINITY);
        xub.fill(f64::INFINITY);
        let m = self.umax.unwrap_or(f64::INFINITY);
        ulb.fill(-m);
        uub.fill(m);
    }
    fn row_kind(&self, _k: usize, _i: usize) -> RowKind {
        self.kind
    }
}

/// Worst KKT residuals of a result, recomputed from the problem's own functions.
#[derive(Debug, Default)]
pub struct Kkt {
    /// max |grad of the Lagrangian| over all variables (incl. bound multipliers)
    pub stationarity: f64,
    /// max |f_k(x_k,u_k) - x_{k+1}|
    pub dynamics: f64,
    /// max(0, g - t) over rows, and bound violations
    pub primal: f64,
    /// max |lambda (g - t)| and |bound multiplier * distance to its bound|
    pub complementarity: f64,
    /// max(0, -lambda) and soft-row dual violations (lambda must be <= l1 + l2 t, and equal when t > 0)
    pub dual: f64,
}

pub fn kkt(p: &dyn StageProblem, r: &IpoptResult) -> Kkt {
    let n = p.horizon();
    let mut out = Kkt::default();
    let upd = |m: &mut f64, v: f64| *m = m.max(v.abs());
    // gradient of the Lagrangian w.r.t. each x_k (k >= 1) and u_k, accumulated per stage
    let mut gx: Vec<Vec<f64>> = (0..=n).map(|k| vec![0.0; p.dims(k).nx]).collect();
    let mut gu: Vec<Vec<f64>> = (0..=n).map(|k| vec![0.0; p.dims(k).nu]).collect();
    for k in 0..=n {
        let d = p.dims(k);
        let (x, u) = (&r.x[k], if k < n { &r.u[k][..] } else { &[][..] });
        let nz = d.nz();
        let mut grad = vec![0.0; nz];
        p.cost_gradient(k, x, u, &mut grad);
        let mut add = |c: usize, v: f64| {
            if c < d.nx {
                gx[k][c] += v
            } else {
                gu[k][c - d.nx] += v
            }
        };
        for c in 0..nz {
            add(c, grad[c]);
        }
        if k < n {
            let nxn = p.dims(k + 1).nx;
            let mut f = vec![0.0; nxn];
            p.dynamics(k, x, u, &mut f);
            for i in 0..nxn {
                upd(&mut out.dynamics, f[i] - r.x[k + 1][i]);
            }
            let mut jf = vec![0.0; nxn * nz];
            p.dynamics_jacobian(k, x, u, &mut jf);
            for c in 0..nz {
                let s: f64 = (0..nxn).map(|i| jf[c * nxn + i] * r.pi[k + 1][i]).sum();
                add(c, s);
            }
        }
        let mut g = vec![0.0; d.ng];
        p.constraints(k, x, u, &mut g);
        let mut jg = vec![0.0; d.ng * nz];
        p.constraints_jacobian(k, x, u, &mut jg);
        for c in 0..nz {
            let s: f64 = (0..d.ng).map(|i| jg[c * d.ng + i] * r.lambda[k][i]).sum();
            add(c, s);
        }
        for i in 0..d.ng {
            let (lam, t) = (r.lambda[k][i], r.slack[k][i]);
            let row = g[i] - t;
            out.primal = out.primal.max(row).max(-t);
            upd(&mut out.complementarity, lam * row);
            out.dual = out.dual.max(-lam);
            match p.row_kind(k, i) {
                RowKind::Hard => upd(&mut out.dual, t),
                RowKind::Soft { l1, l2 } => {
                    let cap = l1 + l2 * t;
                    out.dual = out.dual.max(lam - cap);
                    if t > 1e-8 {
                        upd(&mut out.dual, lam - cap);
                    }
                }
            }
        }
        if k > 0 {
            gx[k][..].iter_mut().zip(&r.pi[k]).for_each(|(g, pi)| *g -= pi);
        }
    }
    for k in 0..=n {
        let d = p.dims(k);
        let (mut xl, mut xu, mut ul, mut uu) = (vec![0.0; d.nx], vec![0.0; d.nx], vec![0.0; d.nu], vec![0.0; d.nu]);
        p.bounds(k, &mut xl, &mut xu, &mut ul, &mut uu);
        let check = |g: f64, v: f64, nu: f64, lo: f64, hi: f64, out: &mut Kkt| {
            upd(&mut out.stationarity, g + nu);
            out.primal = out.primal.max(lo - v).max(v - hi);
            let dist = if nu > 0.0 { hi - v } else { v - lo };
            if nu != 0.0 {
                upd(&mut out.complementarity, if dist.is_finite() { nu * dist } else { nu });
            }
        };
        if k > 0 {
            for i in 0..d.nx {
                check(gx[k][i], r.x[k][i], r.x_bound_mult[k][i], xl[i], xu[i], &mut out);
            }
        }
        for i in 0..d.nu {
            check(gu[k][i], r.u[k][i], r.u_bound_mult[k][i], ul[i], uu[i], &mut out);
        }
    }
    out
}
