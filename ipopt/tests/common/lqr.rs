//! A small LQR stage problem (nx = 2, nu = 1) and its closed-form optimum by a backward
//! Riccati recursion. Shared by the tests and the timing example.
#![allow(dead_code, clippy::needless_range_loop)]

use stageipm::{StageDims, StageProblem};

pub struct Lqr {
    pub a: [[f64; 2]; 2],
    pub b: [f64; 2],
    pub q: [[f64; 2]; 2],
    pub r: f64,
    pub qf: [[f64; 2]; 2],
    pub x0: [f64; 2],
    pub n: usize,
}

impl Lqr {
    /// A lightly damped oscillator sampled at 0.1 s, N = 10.
    pub fn example() -> Lqr {
        Lqr {
            a: [[1.0, 0.1], [-0.2, 0.98]],
            b: [0.005, 0.1],
            q: [[2.0, 0.5], [0.5, 1.0]],
            r: 0.3,
            qf: [[10.0, 1.0], [1.0, 5.0]],
            x0: [1.0, -0.5],
            n: 10,
        }
    }

    fn next(&self, x: &[f64], u: f64) -> [f64; 2] {
        [
            self.a[0][0] * x[0] + self.a[0][1] * x[1] + self.b[0] * u,
            self.a[1][0] * x[0] + self.a[1][1] * x[1] + self.b[1] * u,
        ]
    }

    /// Closed form: `(x_0..=x_N, u_0..u_{N-1}, pi_1..=pi_N)` with `pi_k = P_k x_k`.
    pub fn riccati(&self) -> (Vec<[f64; 2]>, Vec<f64>, Vec<[f64; 2]>) {
        let mv = |m: &[[f64; 2]; 2], v: [f64; 2]| [m[0][0] * v[0] + m[0][1] * v[1], m[1][0] * v[0] + m[1][1] * v[1]];
        let mut p = vec![[[0.0; 2]; 2]; self.n + 1];
        let mut gain = vec![[0.0; 2]; self.n];
        p[self.n] = self.qf;
        for k in (0..self.n).rev() {
            let pk = p[k + 1];
            let pb = mv(&pk, self.b);
            let s = self.r + self.b[0] * pb[0] + self.b[1] * pb[1];
            // b^T P A (row) and the gain K = (b^T P A) / s
            let bpa = [
                pb[0] * self.a[0][0] + pb[1] * self.a[1][0],
                pb[0] * self.a[0][1] + pb[1] * self.a[1][1],
            ];
            let kk = [bpa[0] / s, bpa[1] / s];
            gain[k] = kk;
            let mut next = [[0.0; 2]; 2];
            for i in 0..2 {
                for j in 0..2 {
                    let mut apa = 0.0;
                    for a in 0..2 {
                        for b in 0..2 {
                            apa += self.a[a][i] * pk[a][b] * self.a[b][j];
                        }
                    }
                    next[i][j] = self.q[i][j] + apa - kk[i] * s * kk[j];
                }
            }
            p[k] = next;
        }
        let mut xs = vec![self.x0];
        let mut us = Vec::new();
        for k in 0..self.n {
            let x = xs[k];
            let u = -(gain[k][0] * x[0] + gain[k][1] * x[1]);
            us.push(u);
            xs.push(self.next(&x, u));
        }
        let pis = (1..=self.n).map(|k| mv(&p[k], xs[k])).collect();
        (xs, us, pis)
    }
}

impl StageProblem for Lqr {
    fn horizon(&self) -> usize {
        self.n
    }
    fn dims(&self, k: usize) -> StageDims {
        StageDims { nx: 2, nu: if k < self.n { 1 } else { 0 }, ng: 0 }
    }
    fn initial_state(&self, x0: &mut [f64]) {
        x0.copy_from_slice(&self.x0);
    }
    fn cost(&self, k: usize, x: &[f64], u: &[f64]) -> f64 {
        let m = if k < self.n { &self.q } else { &self.qf };
        let mut c = 0.0;
        for i in 0..2 {
            for j in 0..2 {
                c += 0.5 * x[i] * m[i][j] * x[j];
            }
        }
        c + u.iter().map(|u| 0.5 * self.r * u * u).sum::<f64>()
    }
    fn cost_gradient(&self, k: usize, x: &[f64], u: &[f64], grad: &mut [f64]) {
        let m = if k < self.n { &self.q } else { &self.qf };
        grad[0] = m[0][0] * x[0] + m[0][1] * x[1];
        grad[1] = m[1][0] * x[0] + m[1][1] * x[1];
        if k < self.n {
            grad[2] = self.r * u[0];
        }
    }
    fn dynamics(&self, _k: usize, x: &[f64], u: &[f64], next: &mut [f64]) {
        next.copy_from_slice(&self.next(x, u[0]));
    }
    fn dynamics_jacobian(&self, _k: usize, _x: &[f64], _u: &[f64], jac: &mut [f64]) {
        // 2 x 3 column-major: [A | b]
        jac.copy_from_slice(&[self.a[0][0], self.a[1][0], self.a[0][1], self.a[1][1], self.b[0], self.b[1]]);
    }
    fn constraints(&self, _k: usize, _x: &[f64], _u: &[f64], _g: &mut [f64]) {}
    fn constraints_jacobian(&self, _k: usize, _x: &[f64], _u: &[f64], _jac: &mut [f64]) {}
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
        let m = if k < self.n { &self.q } else { &self.qf };
        let nz = if k < self.n { 3 } else { 2 };
        hess.fill(0.0);
        for i in 0..2 {
            for j in 0..2 {
                hess[j * nz + i] = sigma * m[i][j];
            }
        }
        if k < self.n {
            hess[8] = sigma * self.r;
        }
    }
}
