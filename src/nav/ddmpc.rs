//! The paper's hierarchical baseline, path layer: a differential-drive (unicycle) MPC with the
//! LIP-MPC's cost, goal, speed and turning limits and the same DCBFs, as a
//! [`stageipm::StageProblem`].
//!
//! Stage `k` holds `z_k = [x_k; u_k] = [px, py, theta, v, omega]`: the unicycle is the CoM,
//! `v` its forward speed (m/s) and `omega` the heading change over one step of `T` seconds
//! (rad per step, like the LIP-MPC's `omega`). Dynamics, the midpoint (second-order) rule over a
//! step, exact for straight lines and smooth in `omega` (no `1/omega` singularity):
//!
//! ```text
//! px+ = px + v T cos(theta + omega/2),  py+ = py + v T sin(theta + omega/2),  theta+ = theta + omega
//! ```
//!
//! Cost `l_k = q |p_k - goal|^2 + r e_k^2` (`k = 1..N`, `e_k` as in the LIP-MPC with the winding
//! fixed from `x_0`, and its bearing followed from `x_0`'s with
//! [`MpcParams::continuous_bearing`]); bounds `vx_min <= v <= vx_max`, `|omega| <= Omega_max`; rows
//! `-(h_j(p_{k+1}) + (gamma - 1) h_j(p_k)) <= 0` on stage `k = 0..N-1`, with `p_{k+1}`
//! substituted from the dynamics (same feasible set, stage-local rows). No reach, lateral
//! velocity or maneuverability rows: the unicycle cannot express them.

use crate::mpc::problem::{bearing, bearing_angle, unwrap_near, winding};
use crate::obstacle::{Barrier, Obstacle};
use crate::params::{MpcParams, RobotParams};
use stageipm::{StageDims, StageProblem};
use std::f64::consts::PI;

/// Unicycle state and control sizes.
pub const NX: usize = 3;
/// Unicycle control size (`[v, omega]`).
pub const NU: usize = 2;
const NZ: usize = NX + NU;

/// The DD-MPC of one planning cycle.
#[derive(Clone, Debug)]
pub struct DdMpcProblem {
    step_duration: f64,
    mpc: MpcParams,
    x0: [f64; NX],
    goal: [f64; 2],
    barriers: Vec<Barrier>,
    wrap: f64,
    /// `x_0`'s bearing to the goal when [`MpcParams::continuous_bearing`] is on
    bearing0: Option<f64>,
}

/// Next position, its Jacobian over `z` (2 x 5, row-major) and the Hessians of its two
/// components.
struct Motion {
    p: [f64; 2],
    jac: [[f64; NZ]; 2],
    hess: [[[f64; NZ]; NZ]; 2],
}

impl DdMpcProblem {
    /// A problem with the robot's step duration and the MPC's parameters, both validated; the
    /// cycle's data come from [`DdMpcProblem::set`].
    pub fn new(robot: &RobotParams, mpc: &MpcParams) -> Result<DdMpcProblem, String> {
        robot.validate().map_err(|e| e.to_string())?;
        mpc.validate().map_err(|e| e.to_string())?;
        Ok(DdMpcProblem {
            step_duration: robot.step_duration,
            mpc: *mpc,
            x0: [0.0; NX],
            goal: [0.0; 2],
            barriers: Vec::new(),
            wrap: 0.0,
            bearing0: None,
        })
    }

    /// The cycle's data: unicycle state `[px, py, theta]`, goal, true obstacles.
    pub fn set(&mut self, x0: [f64; NX], goal: [f64; 2], obstacles: &[Obstacle]) {
        self.x0 = x0;
        self.goal = goal;
        self.barriers.clear();
        self.barriers.extend(obstacles.iter().map(|o| o.barrier(self.mpc.safety_margin)));
        self.wrap = 2.0 * PI * winding(&[x0[0], 0.0, x0[1], 0.0, x0[2]], goal);
        self.bearing0 = self.mpc.continuous_bearing.then(|| bearing_angle(goal, x0[0], x0[1]));
    }

    /// The MPC parameters it was built with.
    pub fn params(&self) -> &MpcParams {
        &self.mpc
    }

    /// The current cycle's obstacle barriers, inflated by the safety margin.
    pub fn barriers(&self) -> &[Barrier] {
        &self.barriers
    }

    /// One step of the unicycle.
    pub fn step(&self, x: &[f64], u: &[f64]) -> [f64; NX] {
        let m = self.motion(x, u);
        [m.p[0], m.p[1], x[2] + u[1]]
    }

    fn motion(&self, x: &[f64], u: &[f64]) -> Motion {
        let t = self.step_duration;
        let (v, om) = (u[0], u[1]);
        let phi = x[2] + 0.5 * om;
        let (s, c) = phi.sin_cos();
        // index: 0 px, 1 py, 2 theta, 3 v, 4 omega
        let mut jac = [[0.0; NZ]; 2];
        jac[0] = [1.0, 0.0, -v * t * s, t * c, -0.5 * v * t * s];
        jac[1] = [0.0, 1.0, v * t * c, t * s, 0.5 * v * t * c];
        let mut hess = [[[0.0; NZ]; NZ]; 2];
        // d/dphi of (cos, sin) = (-sin, cos); dphi/dtheta = 1, dphi/domega = 1/2.
        let w = [0.0, 0.0, 1.0, 0.0, 0.5];
        for (i, (trig, dtrig)) in [(c, -s), (s, c)].into_iter().enumerate() {
            // p_i = base + v t trig(phi): second derivatives in (phi, phi), (phi, v)
            let hpp = -v * t * trig; // d2/dphi2 of v t trig = -v t trig
            let hpv = t * dtrig;
            for a in 0..NZ {
                for b in 0..NZ {
                    hess[i][a][b] = hpp * w[a] * w[b];
                }
            }
            for a in [2, 4] {
                hess[i][a][3] += hpv * w[a];
                hess[i][3][a] += hpv * w[a];
            }
        }
        Motion { p: [x[0] + v * t * c, x[1] + v * t * s], jac, hess }
    }

    /// Cost value, gradient and Hessian over `z`.
    fn eval_cost(&self, k: usize, z: &[f64; NZ]) -> (f64, [f64; NZ], [[f64; NZ]; NZ]) {
        let mut g = [0.0; NZ];
        let mut h = [[0.0; NZ]; NZ];
        if k == 0 {
            return (0.0, g, h);
        }
        let (q, r) = (self.mpc.q, self.mpc.heading_weight());
        let (dx, dy) = (z[0] - self.goal[0], z[1] - self.goal[1]);
        let (b, bg, bh) = bearing(self.goal, z[0], z[1]);
        let b = self.bearing0.map_or(b, |about| unwrap_near(b, about));
        let e = z[2] - b - self.wrap;
        let de = [-bg[0], -bg[1], 1.0];
        let value = q * (dx * dx + dy * dy) + r * e * e;
        g[0] = 2.0 * q * dx + 2.0 * r * e * de[0];
        g[1] = 2.0 * q * dy + 2.0 * r * e * de[1];
        g[2] = 2.0 * r * e;
        for a in 0..3 {
            for c in 0..3 {
                h[a][c] = 2.0 * r * de[a] * de[c];
            }
        }
        for a in 0..2 {
            h[a][a] += 2.0 * q;
            for c in 0..2 {
                h[a][c] -= 2.0 * r * e * bh[a][c];
            }
        }
        (value, g, h)
    }

    /// DCBF row `j`: value, gradient, Hessian over `z`.
    fn eval_row(&self, j: usize, z: &[f64; NZ]) -> (f64, [f64; NZ], [[f64; NZ]; NZ]) {
        let bar = &self.barriers[j];
        let m = self.motion(&z[..NX], &z[NX..]);
        let gm = self.mpc.gamma - 1.0;
        let p = [z[0], z[1]];
        let (hn, gn) = (bar.value(m.p), bar.gradient(m.p));
        let (h0, g0) = (bar.value(p), bar.gradient(p));
        let mm = bar.hessian();
        let value = -(hn + gm * h0);
        let mut grad = [0.0; NZ];
        for a in 0..NZ {
            grad[a] = -(gn[0] * m.jac[0][a] + gn[1] * m.jac[1][a]);
        }
        grad[0] -= gm * g0[0];
        grad[1] -= gm * g0[1];
        let mut hess = [[0.0; NZ]; NZ];
        for a in 0..NZ {
            for b in 0..NZ {
                let mut v = gn[0] * m.hess[0][a][b] + gn[1] * m.hess[1][a][b];
                for i in 0..2 {
                    for l in 0..2 {
                        v += m.jac[i][a] * mm[i][l] * m.jac[l][b];
                    }
                }
                hess[a][b] = -v;
            }
        }
        for a in 0..2 {
            for b in 0..2 {
                hess[a][b] -= gm * mm[a][b];
            }
        }
        (value, grad, hess)
    }

    fn z(x: &[f64], u: &[f64]) -> [f64; NZ] {
        let mut z = [0.0; NZ];
        z[..x.len()].copy_from_slice(x);
        z[NX..NX + u.len()].copy_from_slice(u);
        z
    }

    /// Largest violation of the bounds and rows at the rolled-out controls.
    pub fn max_violation(&self, controls: &[[f64; NU]]) -> f64 {
        let mut x = self.x0;
        let mut worst = 0.0f64;
        let tol_bound = |v: f64, lo: f64, hi: f64| (lo - v).max(v - hi).max(0.0);
        for u in controls {
            worst = worst.max(tol_bound(u[0], self.mpc.vx[0], self.mpc.vx[1]));
            worst = worst.max(tol_bound(u[1], -self.mpc.turn_rate_max, self.mpc.turn_rate_max));
            let z = Self::z(&x, u);
            for j in 0..self.barriers.len() {
                worst = worst.max(self.eval_row(j, &z).0);
            }
            x = self.step(&x, u);
        }
        worst
    }
}

impl StageProblem for DdMpcProblem {
    fn horizon(&self) -> usize {
        self.mpc.horizon
    }

    fn dims(&self, k: usize) -> StageDims {
        if k < self.mpc.horizon {
            StageDims { nx: NX, nu: NU, ng: self.barriers.len() }
        } else {
            StageDims { nx: NX, nu: 0, ng: 0 }
        }
    }

    fn initial_state(&self, x0: &mut [f64]) {
        x0.copy_from_slice(&self.x0);
    }

    fn cost(&self, k: usize, x: &[f64], u: &[f64]) -> f64 {
        self.eval_cost(k, &Self::z(x, u)).0
    }

    fn cost_gradient(&self, k: usize, x: &[f64], u: &[f64], grad: &mut [f64]) {
        let g = self.eval_cost(k, &Self::z(x, u)).1;
        let nz = grad.len();
        grad.copy_from_slice(&g[..nz]);
    }

    fn dynamics(&self, _k: usize, x: &[f64], u: &[f64], next: &mut [f64]) {
        next.copy_from_slice(&self.step(x, u));
    }

    fn dynamics_jacobian(&self, _k: usize, x: &[f64], u: &[f64], jac: &mut [f64]) {
        let m = self.motion(x, u);
        for a in 0..NZ {
            jac[a * NX] = m.jac[0][a];
            jac[a * NX + 1] = m.jac[1][a];
            jac[a * NX + 2] = if a == 2 || a == 4 { 1.0 } else { 0.0 };
        }
    }

    fn constraints(&self, _k: usize, x: &[f64], u: &[f64], g: &mut [f64]) {
        let z = Self::z(x, u);
        for (j, gj) in g.iter_mut().enumerate() {
            *gj = self.eval_row(j, &z).0;
        }
    }

    fn constraints_jacobian(&self, _k: usize, x: &[f64], u: &[f64], jac: &mut [f64]) {
        let z = Self::z(x, u);
        let ng = g_len(jac.len(), x.len() + u.len());
        for j in 0..ng {
            let grad = self.eval_row(j, &z).1;
            for a in 0..x.len() + u.len() {
                jac[a * ng + j] = grad[a];
            }
        }
    }

    fn lagrangian_hessian(
        &self,
        k: usize,
        x: &[f64],
        u: &[f64],
        sigma: f64,
        pi_next: &[f64],
        lambda: &[f64],
        hess: &mut [f64],
    ) {
        let z = Self::z(x, u);
        let nz = x.len() + u.len();
        let (_, _, hc) = self.eval_cost(k, &z);
        let mut h = [[0.0; NZ]; NZ];
        for a in 0..NZ {
            for b in 0..NZ {
                h[a][b] = sigma * hc[a][b];
            }
        }
        if !pi_next.is_empty() {
            let m = self.motion(x, u);
            for a in 0..NZ {
                for b in 0..NZ {
                    h[a][b] += pi_next[0] * m.hess[0][a][b] + pi_next[1] * m.hess[1][a][b];
                }
            }
        }
        for (j, &l) in lambda.iter().enumerate() {
            if l != 0.0 {
                let (_, _, hr) = self.eval_row(j, &z);
                for a in 0..NZ {
                    for b in 0..NZ {
                        h[a][b] += l * hr[a][b];
                    }
                }
            }
        }
        for j in 0..nz {
            for i in 0..nz {
                hess[j * nz + i] = h[i][j];
            }
        }
    }

    fn bounds(&self, k: usize, xlb: &mut [f64], xub: &mut [f64], ulb: &mut [f64], uub: &mut [f64]) {
        xlb.fill(f64::NEG_INFINITY);
        xub.fill(f64::INFINITY);
        ulb.fill(f64::NEG_INFINITY);
        uub.fill(f64::INFINITY);
        if k < self.mpc.horizon {
            ulb[0] = self.mpc.vx[0];
            uub[0] = self.mpc.vx[1];
            ulb[1] = -self.mpc.turn_rate_max;
            uub[1] = self.mpc.turn_rate_max;
        }
    }
}

fn g_len(jac_len: usize, nz: usize) -> usize {
    jac_len.checked_div(nz).unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn problem() -> DdMpcProblem {
        let mut p = DdMpcProblem::new(&RobotParams::default(), &MpcParams::default()).unwrap();
        let obs = [
            Obstacle::Circle { center: [2.0, 1.5], radius: 0.5 },
            Obstacle::Ellipse { center: [1.0, 3.0], semi_axes: [0.8, 0.3], angle: 0.7 },
        ];
        p.set([0.2, 0.1, 0.9], [10.0, 10.0], &obs);
        p
    }

    /// Finite differences of the gradients give the Lagrangian Hessian (cost, dynamics, rows).
    #[test]
    fn derivatives_match_finite_differences() {
        let p = problem();
        let x = [0.5, 0.4, 0.8];
        let u = [0.6, 0.1];
        let (sigma, pi, lambda) = (0.7, [0.3, -1.2, 0.5], [0.9, 0.4]);
        // Lagrangian gradient over z
        let lag_grad = |z: &[f64; NZ]| {
            let (x, u) = (&z[..NX], &z[NX..]);
            let mut g = [0.0; NZ];
            p.cost_gradient(1, x, u, &mut g);
            let mut out = [0.0; NZ];
            for a in 0..NZ {
                out[a] = sigma * g[a];
            }
            let mut dj = [0.0; NX * NZ];
            p.dynamics_jacobian(1, x, u, &mut dj);
            let mut cj = [0.0; 2 * NZ];
            p.constraints_jacobian(1, x, u, &mut cj);
            for a in 0..NZ {
                for i in 0..NX {
                    out[a] += pi[i] * dj[a * NX + i];
                }
                for j in 0..2 {
                    out[a] += lambda[j] * cj[a * 2 + j];
                }
            }
            out
        };
        let z = DdMpcProblem::z(&x, &u);
        let mut hess = [0.0; NZ * NZ];
        p.lagrangian_hessian(1, &x, &u, sigma, &pi, &lambda, &mut hess);
        let eps = 1e-6;
        for b in 0..NZ {
            let (mut hi, mut lo) = (z, z);
            hi[b] += eps;
            lo[b] -= eps;
            let (gh, gl) = (lag_grad(&hi), lag_grad(&lo));
            for a in 0..NZ {
                let fd = (gh[a] - gl[a]) / (2.0 * eps);
                assert!((fd - hess[b * NZ + a]).abs() < 1e-5 * (1.0 + fd.abs()), "H[{a},{b}] {fd} vs {}", hess[b * NZ + a]);
            }
        }
        // and the gradients themselves match the values
        let value = |z: &[f64; NZ]| {
            let mut g = [0.0; 2];
            p.constraints(0, &z[..NX], &z[NX..], &mut g);
            let mut n = [0.0; NX];
            p.dynamics(0, &z[..NX], &z[NX..], &mut n);
            (p.cost(1, &z[..NX], &z[NX..]), g, n)
        };
        let mut cg = [0.0; NZ];
        p.cost_gradient(1, &x, &u, &mut cg);
        let mut cj = [0.0; 2 * NZ];
        p.constraints_jacobian(0, &x, &u, &mut cj);
        let mut dj = [0.0; NX * NZ];
        p.dynamics_jacobian(0, &x, &u, &mut dj);
        for b in 0..NZ {
            let (mut hi, mut lo) = (z, z);
            hi[b] += eps;
            lo[b] -= eps;
            let ((ch, gh, nh), (cl, gl, nl)) = (value(&hi), value(&lo));
            assert!(((ch - cl) / (2.0 * eps) - cg[b]).abs() < 1e-5);
            for j in 0..2 {
                assert!(((gh[j] - gl[j]) / (2.0 * eps) - cj[b * 2 + j]).abs() < 1e-5);
            }
            for i in 0..NX {
                assert!(((nh[i] - nl[i]) / (2.0 * eps) - dj[b * NX + i]).abs() < 1e-6);
            }
        }
    }

    #[test]
    fn straight_motion_and_dcbf_sign() {
        let p = problem();
        let n = p.step(&[0.0, 0.0, 0.0], &[0.5, 0.0]);
        assert!((n[0] - 0.2).abs() < 1e-15 && n[1] == 0.0 && n[2] == 0.0);
        // far from obstacles every DCBF row holds
        let mut g = [0.0; 2];
        p.constraints(0, &[8.0, -3.0, 0.0], &[0.5, 0.0], &mut g);
        assert!(g.iter().all(|&v| v < 0.0));
        // stepping into the inflated circle breaks its row
        p.constraints(0, &[2.0, 0.4, PI / 2.0], &[0.8, 0.0], &mut g);
        assert!(g[0] > 0.0);
    }
}
