//! Test problems shared by the solver's integration tests.
#![allow(dead_code, clippy::needless_range_loop)]
pub mod check;
pub mod random;
use stageipm::{RowKind, StageDims, StageProblem};

/// Bounds of the test problems with a speed box: free states, and (on stages with controls,
/// `controls`) every control within `[-max, max]`.
pub fn control_box(controls: bool, max: f64, xlb: &mut [f64], xub: &mut [f64], ulb: &mut [f64], uub: &mut [f64]) {
    xlb.fill(f64::NEG_INFINITY);
    xub.fill(f64::INFINITY);
    if controls {
        ulb.fill(-max);
        uub.fill(max);
    }
}

/// Linear-quadratic problem: `x+ = A x + B u`, cost `1/2 z^T W z + w^T z` per stage,
/// linear rows `C z <= d`, optional bounds on `u`. Same data at every stage.
#[derive(Clone, Debug)]
pub struct LqProblem {
    pub n: usize,
    pub nx: usize,
    pub nu: usize,
    pub a: Vec<f64>,
    pub b: Vec<f64>,
    pub w: Vec<f64>,
    pub wlin: Vec<f64>,
    pub wn: Vec<f64>,
    pub c: Vec<f64>,
    pub d: Vec<f64>,
    pub ng: usize,
    pub x0: Vec<f64>,
    pub ulb: Vec<f64>,
    pub uub: Vec<f64>,
    pub soft: Option<(f64, f64)>,
}

impl LqProblem {
    pub fn double_integrator(n: usize) -> Self {
        let dt = 0.1;
        let nx = 2;
        let nu = 1;
        let nz = 3;
        let mut w = vec![0.0; nz * nz];
        w[0] = 1.0;
        w[1 + nz] = 0.1;
        w[2 + 2 * nz] = 0.01;
        let mut wn = vec![0.0; 4];
        wn[0] = 10.0;
        wn[3] = 1.0;
        LqProblem {
            n,
            nx,
            nu,
            a: vec![1.0, 0.0, dt, 1.0],
            b: vec![0.5 * dt * dt, dt],
            w,
            wlin: vec![0.0; nz],
            wn,
            c: vec![],
            d: vec![],
            ng: 0,
            x0: vec![1.0, 0.5],
            ulb: vec![f64::NEG_INFINITY],
            uub: vec![f64::INFINITY],
            soft: None,
        }
    }
    fn nz(&self, k: usize) -> usize {
        if k < self.n { self.nx + self.nu } else { self.nx }
    }
}

impl StageProblem for LqProblem {
    fn horizon(&self) -> usize {
        self.n
    }
    fn dims(&self, k: usize) -> StageDims {
        StageDims { nx: self.nx, nu: if k < self.n { self.nu } else { 0 }, ng: if k < self.n { self.ng } else { 0 } }
    }
    fn initial_state(&self, x0: &mut [f64]) {
        x0.copy_from_slice(&self.x0);
    }
    fn cost(&self, k: usize, x: &[f64], u: &[f64]) -> f64 {
        let z: Vec<f64> = x.iter().chain(u.iter()).copied().collect();
        let nz = z.len();
        let w = if k < self.n { &self.w } else { &self.wn };
        let mut c = 0.0;
        for i in 0..nz {
            for j in 0..nz {
                c += 0.5 * z[i] * w[i + j * nz] * z[j];
            }
            if k < self.n {
                c += self.wlin[i] * z[i];
            }
        }
        c
    }
    fn cost_gradient(&self, k: usize, x: &[f64], u: &[f64], g: &mut [f64]) {
        let z: Vec<f64> = x.iter().chain(u.iter()).copied().collect();
        let nz = z.len();
        let w = if k < self.n { &self.w } else { &self.wn };
        for i in 0..nz {
            g[i] = (0..nz).map(|j| w[i + j * nz] * z[j]).sum::<f64>() + if k < self.n { self.wlin[i] } else { 0.0 };
        }
    }
    fn dynamics(&self, _k: usize, x: &[f64], u: &[f64], next: &mut [f64]) {
        for i in 0..self.nx {
            next[i] = (0..self.nx).map(|j| self.a[i + j * self.nx] * x[j]).sum::<f64>()
                + (0..self.nu).map(|j| self.b[i + j * self.nx] * u[j]).sum::<f64>();
        }
    }
    fn dynamics_jacobian(&self, _k: usize, _x: &[f64], _u: &[f64], jac: &mut [f64]) {
        let nx = self.nx;
        jac[..nx * nx].copy_from_slice(&self.a);
        jac[nx * nx..].copy_from_slice(&self.b);
    }
    /// (linear dynamics: every LQ test runs the solver's constant-Jacobian path)
    fn dynamics_jacobian_constant(&self) -> bool {
        true
    }
    fn constraints(&self, k: usize, x: &[f64], u: &[f64], g: &mut [f64]) {
        if k == self.n {
            return;
        }
        let z: Vec<f64> = x.iter().chain(u.iter()).copied().collect();
        for i in 0..self.ng {
            g[i] = (0..z.len()).map(|j| self.c[i + j * self.ng] * z[j]).sum::<f64>() - self.d[i];
        }
    }
    fn constraints_jacobian(&self, k: usize, _x: &[f64], _u: &[f64], jac: &mut [f64]) {
        if k < self.n {
            jac.copy_from_slice(&self.c);
        }
    }
    fn lagrangian_hessian(&self, k: usize, _x: &[f64], _u: &[f64], sigma: f64, _pi: &[f64], _l: &[f64], h: &mut [f64]) {
        let w = if k < self.n { &self.w } else { &self.wn };
        for (hi, wi) in h.iter_mut().zip(w.iter()) {
            *hi = sigma * wi;
        }
        let _ = self.nz(k);
    }
    fn bounds(&self, k: usize, xlb: &mut [f64], xub: &mut [f64], ulb: &mut [f64], uub: &mut [f64]) {
        xlb.fill(f64::NEG_INFINITY);
        xub.fill(f64::INFINITY);
        if k < self.n {
            ulb.copy_from_slice(&self.ulb);
            uub.copy_from_slice(&self.uub);
        }
    }
    fn row_kind(&self, _k: usize, _i: usize) -> RowKind {
        match self.soft {
            None => RowKind::Hard,
            Some((l1, l2)) => RowKind::Soft { l1, l2 },
        }
    }
}

/// A 2D point with velocity control (`p+ = p + dt v`) that must pass a disk:
/// row `R^2 - |p - c|^2 <= 0` at every stage. Nonconvex.
#[derive(Clone, Debug)]
pub struct DiskProblem {
    pub n: usize,
    pub center: [f64; 2],
    pub radius: f64,
    pub goal: [f64; 2],
    pub x0: [f64; 2],
    pub dt: f64,
    pub vmax: f64,
}

impl DiskProblem {
    pub fn new(n: usize) -> Self {
        DiskProblem { n, center: [2.0, 0.05], radius: 0.7, goal: [4.0, 0.0], x0: [0.0, 0.0], dt: 0.25, vmax: 2.0 }
    }
}

impl StageProblem for DiskProblem {
    fn horizon(&self) -> usize {
        self.n
    }
    fn dims(&self, k: usize) -> StageDims {
        StageDims { nx: 2, nu: if k < self.n { 2 } else { 0 }, ng: 1 }
    }
    fn initial_state(&self, x0: &mut [f64]) {
        x0.copy_from_slice(&self.x0);
    }
    fn cost(&self, k: usize, x: &[f64], u: &[f64]) -> f64 {
        let w = if k == self.n { 10.0 } else { 1.0 };
        let mut c = w * ((x[0] - self.goal[0]).powi(2) + (x[1] - self.goal[1]).powi(2));
        if !u.is_empty() {
            c += 0.1 * (u[0] * u[0] + u[1] * u[1]);
        }
        c
    }
    fn cost_gradient(&self, k: usize, x: &[f64], u: &[f64], g: &mut [f64]) {
        let w = if k == self.n { 10.0 } else { 1.0 };
        g[0] = 2.0 * w * (x[0] - self.goal[0]);
        g[1] = 2.0 * w * (x[1] - self.goal[1]);
        if !u.is_empty() {
            g[2] = 0.2 * u[0];
            g[3] = 0.2 * u[1];
        }
    }
    fn dynamics(&self, _k: usize, x: &[f64], u: &[f64], next: &mut [f64]) {
        next[0] = x[0] + self.dt * u[0];
        next[1] = x[1] + self.dt * u[1];
    }
    fn dynamics_jacobian(&self, _k: usize, _x: &[f64], _u: &[f64], jac: &mut [f64]) {
        jac.fill(0.0);
        jac[0] = 1.0;
        jac[3] = 1.0;
        jac[4] = self.dt;
        jac[7] = self.dt;
    }
    fn constraints(&self, _k: usize, x: &[f64], _u: &[f64], g: &mut [f64]) {
        let dx = x[0] - self.center[0];
        let dy = x[1] - self.center[1];
        g[0] = self.radius * self.radius - dx * dx - dy * dy;
    }
    fn constraints_jacobian(&self, _k: usize, x: &[f64], _u: &[f64], jac: &mut [f64]) {
        jac.fill(0.0);
        jac[0] = -2.0 * (x[0] - self.center[0]);
        jac[1] = -2.0 * (x[1] - self.center[1]);
    }
    fn lagrangian_hessian(&self, k: usize, _x: &[f64], u: &[f64], sigma: f64, _pi: &[f64], lam: &[f64], h: &mut [f64]) {
        let nz = 2 + u.len();
        h.fill(0.0);
        let w = if k == self.n { 10.0 } else { 1.0 };
        h[0] = 2.0 * w * sigma - 2.0 * lam[0];
        h[1 + nz] = 2.0 * w * sigma - 2.0 * lam[0];
        if nz == 4 {
            h[2 + 2 * nz] = 0.2 * sigma;
            h[3 + 3 * nz] = 0.2 * sigma;
        }
    }
    fn bounds(&self, k: usize, xlb: &mut [f64], xub: &mut [f64], ulb: &mut [f64], uub: &mut [f64]) {
        control_box(k < self.n, self.vmax, xlb, xub, ulb, uub);
    }
}
