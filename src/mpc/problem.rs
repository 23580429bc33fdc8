//! The LIP-MPC of spec §2 as a [`stageipm::StageProblem`].
//!
//! Stage `k` holds `z_k = [x_k; u_k] = [px, vx, py, vy, theta, fx, fy, omega]` (`u_N` empty).
//! Every row of the spec is placed on one stage, exactly and stage-locally:
//!
//! | stage | rows (in this order) |
//! |---|---|
//! | `k = 1..N` | velocity on `x_k`: longitudinal low/high, lateral low/high (the lateral sign is fixed by the foot of `u_{k-1}`, known from `stance`); on `k = 1..N-1` with maneuverability on, `lon <= vx_max` is left out because the maneuverability rows imply it |
//! | `k = 1..N-1` | reach on `(x_k, u_k)`; maneuverability `+omega`, `-omega` (if enabled); one DCBF row per obstacle; with `in_step_samples = M > 0`, `M` in-step rows per obstacle |
//! | `k = 0` | reach, DCBF and in-step rows; the maneuverability rows depend on `omega_0` only and become its bound |
//! | bounds | turning rate `|omega_k| <= Omega_max` on `u_k`; on `u_0` also the maneuverability rows ([`MpcProblem::omega_bound`]) |
//!
//! The report (objective, `max_violation`) never relies on this placement: it is recomputed
//! on every row of the spec by [`crate::mpc::evaluate()`].
//!
//! The DCBF row needs `x_{k+1}`; since the dynamics are linear and an equality of the problem,
//! we substitute `p_{k+1} = c p_k + (s/beta) v_k + (1 - c) f_k` and the row becomes a function
//! of `(x_k, u_k)`: the same feasible set, and the row stays on stage `k`.
//!
//! In-step rows (beyond the spec, `in_step_samples = M`): within step `k` the CoM follows the
//! continuous LIP about the stance foot, `p(t) = f_k + (p_k - f_k) cosh(beta t) + v_k sinh(beta t) / beta`,
//! linear in `(x_k, u_k)`; the rows `-h_j(p(t_i)) <= 0` at `t_i = i T / (M + 1)`, `i = 1..M`, keep
//! the CoM out of the inflated region between the step ends. Their `h_j` inflates by the margin
//! plus [`Lip::in_step_allowance`], which covers the path's bend between the instants. With `soft_dcbf > 0` the DCBF and
//! in-step rows are elastic ([`stageipm::RowKind::Soft`], exact L1 penalty `soft_dcbf`).
//!
//! Cost: `l_0 = 0` (`x_0` is fixed), `l_k = q |p_k - goal|^2 + r e_k^2` for `k = 1..N` with
//! `e_k = theta_k - atan2(gy - py_k, gx - px_k) - 2 pi m`, `m` fixed from `x_0`. When `p_k`
//! equals the goal exactly, `atan2(0, 0) = 0` and its derivatives are taken as zero: the only
//! place where the cost is not differentiable gets a finite, harmless value.

use crate::input::FieldError;
use crate::lip::{Lip, Stance, NU, NX};
use crate::obstacle::{Barrier, Obstacle};
use crate::params::{MpcParams, RobotParams};
use stageipm::{RowKind, StageDims, StageProblem};
use std::f64::consts::PI;

const PX: usize = 0;
const VX: usize = 1;
const PY: usize = 2;
const VY: usize = 3;
const TH: usize = 4;
const FX: usize = 5;
const FY: usize = 6;
const OM: usize = 7;
const NZ: usize = NX + NU;
/// Narrowest half-width of an `omega` bound interval (see [`MpcProblem::omega_bound`]).
pub const OMEGA_MIN_HALF_WIDTH: f64 = 1e-9;

/// What one inequality row is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Row {
    /// `vx_min - lon(x_k) <= 0`
    LonLow,
    /// `lon(x_k) - vx_max <= 0`
    LonHigh,
    /// `vy_min - sign * lat(x_k) <= 0`, `sign = +1` after a right foot, `-1` after a left one
    LatLow,
    /// `sign * lat(x_k) - vy_max <= 0`
    LatHigh,
    /// `|p_k - f_k|^2 - L_max^2 <= 0`
    Reach,
    /// `(alpha/pi) omega_k + lon(x_k) - vx_max <= 0`
    ManeuverPlus,
    /// `-(alpha/pi) omega_k + lon(x_k) - vx_max <= 0`
    ManeuverMinus,
    /// `-(h_j(p_{k+1}) + (gamma - 1) h_j(p_k)) <= 0`
    Dcbf(usize),
    /// `-h_j(p(t_i)) <= 0` at the in-step instant `t_i = i T / (M + 1)`, `i = 1..M` (`h_j` with
    /// the sampling allowance added to the margin)
    InStep { obstacle: usize, sample: usize },
}

/// Value, gradient (over all 8 stage variables) and Hessian of one row, stage-local.
struct RowEval {
    value: f64,
    grad: [f64; NZ],
    hess: [[f64; NZ]; NZ],
    /// highest derivative wanted: 0 value, 1 gradient, 2 Hessian (the solver asks for each
    /// separately; computing only what is asked keeps an evaluation cheap)
    order: u8,
}

impl RowEval {
    fn zero() -> RowEval {
        RowEval::with_order(2)
    }

    fn with_order(order: u8) -> RowEval {
        RowEval { value: 0.0, grad: [0.0; NZ], hess: [[0.0; NZ]; NZ], order }
    }
}

/// The LIP-MPC for one planning cycle. Build once with [`MpcProblem::new`]; [`MpcProblem::set`]
/// changes the cycle's data without allocating when the obstacle count does not grow.
#[derive(Clone, Debug)]
pub struct MpcProblem {
    lip: Lip,
    mpc: MpcParams,
    x0: [f64; NX],
    stance: Stance,
    goal: [f64; 2],
    barriers: Vec<Barrier>,
    /// the obstacles inflated for the in-step rows (margin plus the sampling allowance)
    in_step_barriers: Vec<Barrier>,
    /// `2 pi m` of the heading error.
    wrap: f64,
}

/// `atan2(gy - py, gx - px)` with gradient and Hessian in `(px, py)`; all zero at the goal.
pub fn bearing(goal: [f64; 2], px: f64, py: f64) -> (f64, [f64; 2], [[f64; 2]; 2]) {
    let (dx, dy) = (goal[0] - px, goal[1] - py);
    let r2 = dx * dx + dy * dy;
    if r2 == 0.0 {
        return (0.0, [0.0; 2], [[0.0; 2]; 2]);
    }
    let r4 = r2 * r2;
    let g = [dy / r2, -dx / r2];
    let hxx = 2.0 * dx * dy / r4;
    let hxy = (dy * dy - dx * dx) / r4;
    (dy.atan2(dx), g, [[hxx, hxy], [hxy, -hxx]])
}

/// The fixed winding `m` of spec §2: `round((theta_0 - atan2(gy - py_0, gx - px_0)) / 2 pi)`.
pub fn winding(x0: &[f64; NX], goal: [f64; 2]) -> f64 {
    ((x0[TH] - (goal[1] - x0[PY]).atan2(goal[0] - x0[PX])) / (2.0 * PI)).round()
}

impl MpcProblem {
    /// Validates the parameters; the cycle data start at rest at the origin with no obstacles.
    pub fn new(robot: &RobotParams, mpc: &MpcParams) -> Result<MpcProblem, FieldError> {
        robot.validate()?;
        mpc.validate()?;
        Ok(MpcProblem {
            lip: Lip::new(robot),
            mpc: *mpc,
            x0: [0.0; NX],
            stance: Stance::Right,
            goal: [0.0; 2],
            barriers: Vec::new(),
            in_step_barriers: Vec::new(),
            wrap: 0.0,
        })
    }

    /// Sets the cycle's initial state, first stance foot, goal and obstacles.
    pub fn set(&mut self, x0: &[f64; NX], stance: Stance, goal: [f64; 2], obstacles: &[Obstacle]) {
        self.x0 = *x0;
        self.stance = stance;
        self.goal = goal;
        self.barriers.clear();
        self.barriers.extend(obstacles.iter().map(|o| o.barrier(self.mpc.safety_margin)));
        self.in_step_barriers.clear();
        if self.mpc.in_step_samples > 0 {
            let d = self.mpc.safety_margin + self.lip.in_step_allowance(self.mpc.in_step_samples, self.mpc.leg_reach);
            self.in_step_barriers.extend(obstacles.iter().map(|o| o.barrier(d)));
        }
        self.wrap = 2.0 * PI * winding(x0, goal);
    }

    pub fn lip(&self) -> &Lip {
        &self.lip
    }

    pub fn params(&self) -> &MpcParams {
        &self.mpc
    }

    pub fn x0(&self) -> &[f64; NX] {
        &self.x0
    }

    pub fn stance(&self) -> Stance {
        self.stance
    }

    pub fn goal(&self) -> [f64; 2] {
        self.goal
    }

    pub fn barriers(&self) -> &[Barrier] {
        &self.barriers
    }

    /// `2 pi m`, the fixed heading offset of this cycle.
    pub fn heading_offset(&self) -> f64 {
        self.wrap
    }

    /// Stages `1..N-1` drop `lon <= vx_max` when the maneuverability rows are on: it is implied
    /// by them (`(alpha/pi)|omega| >= 0`), and keeping three rows that coincide at `omega = 0`
    /// would only make the multipliers non-unique.
    fn velocity_rows(&self, k: usize) -> &'static [Row] {
        if k == 0 {
            &[]
        } else if k < self.mpc.horizon && self.mpc.maneuverability {
            &[Row::LonLow, Row::LatLow, Row::LatHigh]
        } else {
            &[Row::LonLow, Row::LonHigh, Row::LatLow, Row::LatHigh]
        }
    }

    /// Maneuverability rows on stage `k`: none on stage 0, where `x_0` is fixed and they are the
    /// bound `|omega_0| <= (vx_max - lon(x_0)) pi / alpha` (see [`MpcProblem::omega_bound`]).
    fn maneuver_rows(&self, k: usize) -> usize {
        if self.mpc.maneuverability && k >= 1 && k < self.mpc.horizon {
            2
        } else {
            0
        }
    }

    fn n_step_rows(&self, k: usize) -> usize {
        if k < self.mpc.horizon {
            1 + self.maneuver_rows(k) + self.barriers.len() * (1 + self.mpc.in_step_samples)
        } else {
            0
        }
    }

    /// The meaning of row `i` of stage `k`.
    pub fn row(&self, k: usize, i: usize) -> Row {
        let vel = self.velocity_rows(k);
        if i < vel.len() {
            return vel[i];
        }
        let j = i - vel.len();
        if j == 0 {
            return Row::Reach;
        }
        let nm = self.maneuver_rows(k);
        if j <= nm {
            return if j == 1 { Row::ManeuverPlus } else { Row::ManeuverMinus };
        }
        let d = j - 1 - nm;
        let nb = self.barriers.len();
        if d < nb {
            return Row::Dcbf(d);
        }
        let m = self.mpc.in_step_samples.max(1);
        Row::InStep { obstacle: (d - nb) / m, sample: 1 + (d - nb) % m }
    }

    /// Instant `t_i = i T / (M + 1)` of in-step sample `i` (`1..=M`).
    pub fn in_step_time(&self, sample: usize) -> f64 {
        sample as f64 * self.lip.step_duration / (self.mpc.in_step_samples + 1) as f64
    }

    /// Largest `|omega_k|` allowed by the bounds. For `k >= 1` it is `Omega_max`; on stage 0 the
    /// maneuverability rows depend on `omega_0` alone and are folded in exactly:
    /// `min(Omega_max, (vx_max - lon(x_0)) pi / alpha)`. Two rows pinning `omega_0` from both
    /// sides (when `lon(x_0) = vx_max`) leave no interior and make an interior-point method's
    /// multipliers diverge; a bound does not. When the interval would be narrower than
    /// `[-1e-9, 1e-9]` (`Omega_max = 0`, `lon(x_0) >= vx_max`) it is widened to that, a
    /// relaxation of at most `1e-9 * max(1, alpha/pi)`, far inside the 1e-6 feasibility
    /// tolerance; if `x_0` itself violates the row, the plan reports it (see [`Self::x0_violation`]).
    pub fn omega_bound(&self, k: usize) -> f64 {
        let mut w = self.mpc.turn_rate_max;
        if k == 0 && self.mpc.maneuverability {
            let lon = self.x0[TH].cos() * self.x0[VX] + self.x0[TH].sin() * self.x0[VY];
            if self.mpc.alpha > 0.0 {
                w = w.min((self.mpc.vx[1] - lon) * PI / self.mpc.alpha);
            }
        }
        w.max(OMEGA_MIN_HALF_WIDTH)
    }

    /// How much `x_0` alone violates a row, whatever the controls (the stage-0 maneuverability
    /// row with `omega_0 = 0`): positive means the problem is infeasible.
    pub fn x0_violation(&self) -> f64 {
        if !self.mpc.maneuverability {
            return 0.0;
        }
        let lon = self.x0[TH].cos() * self.x0[VX] + self.x0[TH].sin() * self.x0[VY];
        (lon - self.mpc.vx[1]).max(0.0)
    }

    /// `+1` when `u_{k-1}` is the right foot, `-1` when it is the left one.
    fn lateral_sign(&self, k: usize) -> f64 {
        match self.stance.at_step(k - 1) {
            Stance::Right => 1.0,
            Stance::Left => -1.0,
        }
    }

    /// Stage variables as a fixed 8-vector (`u` zero-padded at stage N).
    fn stage_z(x: &[f64], u: &[f64]) -> [f64; NZ] {
        let mut z = [0.0; NZ];
        z[..NX].copy_from_slice(&x[..NX]);
        z[NX..NX + u.len()].copy_from_slice(u);
        z
    }

    /// Longitudinal velocity `cos(theta) vx + sin(theta) vy` with derivatives in `z`.
    fn longitudinal(z: &[f64; NZ], sign: f64, e: &mut RowEval) {
        let (sn, cs) = z[TH].sin_cos();
        let lon = cs * z[VX] + sn * z[VY];
        let lat = -sn * z[VX] + cs * z[VY];
        e.value += sign * lon;
        if e.order == 0 {
            return;
        }
        e.grad[VX] += sign * cs;
        e.grad[VY] += sign * sn;
        e.grad[TH] += sign * lat;
        if e.order == 1 {
            return;
        }
        e.hess[TH][TH] += -sign * lon;
        for (i, v) in [(VX, -sn), (VY, cs)] {
            e.hess[i][TH] += sign * v;
            e.hess[TH][i] += sign * v;
        }
    }

    /// Lateral velocity `-sin(theta) vx + cos(theta) vy` with derivatives in `z`.
    fn lateral(z: &[f64; NZ], sign: f64, e: &mut RowEval) {
        let (sn, cs) = z[TH].sin_cos();
        let lon = cs * z[VX] + sn * z[VY];
        let lat = -sn * z[VX] + cs * z[VY];
        e.value += sign * lat;
        if e.order == 0 {
            return;
        }
        e.grad[VX] += -sign * sn;
        e.grad[VY] += sign * cs;
        e.grad[TH] += -sign * lon;
        if e.order == 1 {
            return;
        }
        e.hess[TH][TH] += -sign * lat;
        for (i, v) in [(VX, -cs), (VY, -sn)] {
            e.hess[i][TH] += sign * v;
            e.hess[TH][i] += sign * v;
        }
    }

    /// Adds `w * h(p)` with `p = P z` for a linear map `P` (rows `px`, `py` over `z`).
    fn barrier_term(b: &Barrier, p_map: &[[f64; NZ]; 2], z: &[f64; NZ], w: f64, e: &mut RowEval) {
        let p = [dot(&p_map[0], z), dot(&p_map[1], z)];
        e.value += w * b.value(p);
        if e.order == 0 {
            return;
        }
        let g = b.gradient(p);
        for i in 0..NZ {
            e.grad[i] += w * (g[0] * p_map[0][i] + g[1] * p_map[1][i]);
        }
        if e.order == 1 {
            return;
        }
        Self::add_map_hessian(&b.hessian(), p_map, w, e);
    }

    /// `e.hess += w P^T M P` for a 2x2 `M` and the position map `P` (sparse: only the columns
    /// of `p`, `v` and `f` of each axis are non-zero).
    fn add_map_hessian(m: &[[f64; 2]; 2], p_map: &[[f64; NZ]; 2], w: f64, e: &mut RowEval) {
        const COLS: [usize; 6] = [PX, VX, FX, PY, VY, FY];
        for &i in &COLS {
            for &j in &COLS {
                let mut s = 0.0;
                for a in 0..2 {
                    for c in 0..2 {
                        s += p_map[a][i] * m[a][c] * p_map[c][j];
                    }
                }
                e.hess[i][j] += w * s;
            }
        }
    }

    /// Position maps: `p_k = P0 z`, `p_{k+1} = P1 z` (the substituted dynamics).
    fn position_maps(&self) -> ([[f64; NZ]; 2], [[f64; NZ]; 2]) {
        let mut p0 = [[0.0; NZ]; 2];
        p0[0][PX] = 1.0;
        p0[1][PY] = 1.0;
        let a = self.lip.a_axis();
        let b = self.lip.b_axis();
        let mut p1 = [[0.0; NZ]; 2];
        p1[0][PX] = a[0][0];
        p1[0][VX] = a[0][1];
        p1[0][FX] = b[0];
        p1[1][PY] = a[0][0];
        p1[1][VY] = a[0][1];
        p1[1][FY] = b[0];
        (p0, p1)
    }

    /// In-step position map: `p(t) = P_t z` (the continuous LIP about `f_k` from `x_k`).
    fn in_step_map(&self, t: f64) -> [[f64; NZ]; 2] {
        let b = self.lip.beta;
        let (ch, sh) = ((b * t).cosh(), (b * t).sinh());
        let mut pt = [[0.0; NZ]; 2];
        for (axis, (p, v, f)) in [(PX, VX, FX), (PY, VY, FY)].into_iter().enumerate() {
            pt[axis][p] = ch;
            pt[axis][v] = sh / b;
            pt[axis][f] = 1.0 - ch;
        }
        pt
    }

    /// Evaluates row `i` of stage `k` at `z`.
    fn eval_row(&self, k: usize, i: usize, z: &[f64; NZ]) -> RowEval {
        self.eval_row_order(k, i, z, 2)
    }

    /// As [`Self::eval_row`], computing derivatives only up to `order`.
    fn eval_row_order(&self, k: usize, i: usize, z: &[f64; NZ], order: u8) -> RowEval {
        let m = &self.mpc;
        let mut e = RowEval::with_order(order);
        match self.row(k, i) {
            Row::LonLow => {
                Self::longitudinal(z, -1.0, &mut e);
                e.value += m.vx[0];
            }
            Row::LonHigh => {
                Self::longitudinal(z, 1.0, &mut e);
                e.value -= m.vx[1];
            }
            Row::LatLow => {
                Self::lateral(z, -self.lateral_sign(k), &mut e);
                e.value += m.vy[0];
            }
            Row::LatHigh => {
                Self::lateral(z, self.lateral_sign(k), &mut e);
                e.value -= m.vy[1];
            }
            Row::Reach => {
                let (dx, dy) = (z[PX] - z[FX], z[PY] - z[FY]);
                e.value = dx * dx + dy * dy - m.leg_reach * m.leg_reach;
                e.grad[PX] = 2.0 * dx;
                e.grad[FX] = -2.0 * dx;
                e.grad[PY] = 2.0 * dy;
                e.grad[FY] = -2.0 * dy;
                for (p, f) in [(PX, FX), (PY, FY)] {
                    e.hess[p][p] = 2.0;
                    e.hess[f][f] = 2.0;
                    e.hess[p][f] = -2.0;
                    e.hess[f][p] = -2.0;
                }
            }
            Row::ManeuverPlus | Row::ManeuverMinus => {
                let sign = if self.row(k, i) == Row::ManeuverPlus { 1.0 } else { -1.0 };
                Self::longitudinal(z, 1.0, &mut e);
                e.value += sign * m.alpha / PI * z[OM] - m.vx[1];
                e.grad[OM] += sign * m.alpha / PI;
            }
            Row::Dcbf(j) => {
                let (p0, p1) = self.position_maps();
                let b = &self.barriers[j];
                Self::barrier_term(b, &p1, z, -1.0, &mut e);
                Self::barrier_term(b, &p0, z, 1.0 - m.gamma, &mut e);
            }
            Row::InStep { obstacle, sample } => {
                let pt = self.in_step_map(self.in_step_time(sample));
                Self::barrier_term(&self.in_step_barriers[obstacle], &pt, z, -1.0, &mut e);
            }
        }
        e
    }

    /// Stage cost with gradient and Hessian over `z` (zero at stage 0).
    fn eval_cost(&self, k: usize, z: &[f64; NZ]) -> RowEval {
        let mut e = RowEval::zero();
        if k == 0 {
            return e;
        }
        let q = self.mpc.q;
        let (dx, dy) = (z[PX] - self.goal[0], z[PY] - self.goal[1]);
        e.value = q * (dx * dx + dy * dy);
        e.grad[PX] = 2.0 * q * dx;
        e.grad[PY] = 2.0 * q * dy;
        e.hess[PX][PX] = 2.0 * q;
        e.hess[PY][PY] = 2.0 * q;
        let r = self.mpc.heading_weight();
        if r != 0.0 {
            let (phi, dphi, d2phi) = bearing(self.goal, z[PX], z[PY]);
            let err = z[TH] - phi - self.wrap;
            // de/dz over (px, py, theta) and d2e/dz2 = -d2phi on (px, py).
            let idx = [PX, PY, TH];
            let de = [-dphi[0], -dphi[1], 1.0];
            e.value += r * err * err;
            for a in 0..3 {
                e.grad[idx[a]] += 2.0 * r * err * de[a];
                for b in 0..3 {
                    e.hess[idx[a]][idx[b]] += 2.0 * r * de[a] * de[b];
                }
            }
            for a in 0..2 {
                for b in 0..2 {
                    e.hess[idx[a]][idx[b]] -= 2.0 * r * err * d2phi[a][b];
                }
            }
        }
        e
    }
}

fn dot(a: &[f64; NZ], b: &[f64; NZ]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

impl StageProblem for MpcProblem {
    fn horizon(&self) -> usize {
        self.mpc.horizon
    }

    fn dims(&self, k: usize) -> StageDims {
        let nu = if k < self.mpc.horizon { NU } else { 0 };
        StageDims { nx: NX, nu, ng: self.velocity_rows(k).len() + self.n_step_rows(k) }
    }

    fn initial_state(&self, x0: &mut [f64]) {
        x0.copy_from_slice(&self.x0);
    }

    fn cost(&self, k: usize, x: &[f64], u: &[f64]) -> f64 {
        self.eval_cost(k, &Self::stage_z(x, u)).value
    }

    fn cost_gradient(&self, k: usize, x: &[f64], u: &[f64], grad: &mut [f64]) {
        let e = self.eval_cost(k, &Self::stage_z(x, u));
        let nz = grad.len();
        grad.copy_from_slice(&e.grad[..nz]);
    }

    fn dynamics(&self, _k: usize, x: &[f64], u: &[f64], next: &mut [f64]) {
        let xs: &[f64; NX] = x.try_into().expect("x has length 5");
        let us: &[f64; NU] = u.try_into().expect("u has length 3");
        next.copy_from_slice(&self.lip.step(xs, us));
    }

    fn dynamics_jacobian(&self, _k: usize, _x: &[f64], _u: &[f64], jac: &mut [f64]) {
        let (a, b) = (self.lip.a_matrix(), self.lip.b_matrix());
        for i in 0..NX {
            for j in 0..NX {
                jac[j * NX + i] = a[i][j];
            }
            for j in 0..NU {
                jac[(NX + j) * NX + i] = b[i][j];
            }
        }
    }

    fn constraints(&self, k: usize, x: &[f64], u: &[f64], g: &mut [f64]) {
        let z = Self::stage_z(x, u);
        for (i, gi) in g.iter_mut().enumerate() {
            *gi = self.eval_row_order(k, i, &z, 0).value;
        }
    }

    fn constraints_jacobian(&self, k: usize, x: &[f64], u: &[f64], jac: &mut [f64]) {
        let z = Self::stage_z(x, u);
        let ng = self.dims(k).ng;
        let nz = x.len() + u.len();
        for i in 0..ng {
            let e = self.eval_row_order(k, i, &z, 1);
            for j in 0..nz {
                jac[j * ng + i] = e.grad[j];
            }
        }
    }

    fn lagrangian_hessian(
        &self,
        k: usize,
        x: &[f64],
        u: &[f64],
        sigma: f64,
        _pi_next: &[f64],
        lambda: &[f64],
        hess: &mut [f64],
    ) {
        // The dynamics are linear: pi_next contributes nothing.
        let z = Self::stage_z(x, u);
        let nz = x.len() + u.len();
        let mut h = [[0.0; NZ]; NZ];
        let c = self.eval_cost(k, &z);
        for a in 0..NZ {
            for b in 0..NZ {
                h[a][b] = sigma * c.hess[a][b];
            }
        }
        // DCBF rows: each Hessian is -P1^T M_j P1 + (1 - gamma) P0^T M_j P0, linear in M_j, so
        // the weighted sum needs two products in all instead of two per obstacle
        let mut msum = [[0.0; 2]; 2];
        for (i, &l) in lambda.iter().enumerate() {
            if l == 0.0 {
                continue;
            }
            if let Row::Dcbf(j) = self.row(k, i) {
                let m = self.barriers[j].hessian();
                for a in 0..2 {
                    for b in 0..2 {
                        msum[a][b] += l * m[a][b];
                    }
                }
                continue;
            }
            let e = self.eval_row(k, i, &z);
            for a in 0..NZ {
                for b in 0..NZ {
                    h[a][b] += l * e.hess[a][b];
                }
            }
        }
        if msum != [[0.0; 2]; 2] {
            let (p0, p1) = self.position_maps();
            let mut e = RowEval::zero();
            Self::add_map_hessian(&msum, &p1, -1.0, &mut e);
            Self::add_map_hessian(&msum, &p0, 1.0 - self.mpc.gamma, &mut e);
            for a in 0..NZ {
                for b in 0..NZ {
                    h[a][b] += e.hess[a][b];
                }
            }
        }
        // Mirror so both triangles are bitwise equal (rounding in the products differs).
        for j in 0..nz {
            for i in 0..nz {
                hess[j * nz + i] = 0.5 * (h[i][j] + h[j][i]);
            }
        }
    }

    /// The obstacle rows (DCBF and in-step) are elastic when `soft_dcbf > 0`.
    fn row_kind(&self, k: usize, i: usize) -> RowKind {
        if self.mpc.soft_dcbf > 0.0 && matches!(self.row(k, i), Row::Dcbf(_) | Row::InStep { .. }) {
            RowKind::Soft { l1: self.mpc.soft_dcbf, l2: 0.0 }
        } else {
            RowKind::Hard
        }
    }

    fn bounds(&self, k: usize, xlb: &mut [f64], xub: &mut [f64], ulb: &mut [f64], uub: &mut [f64]) {
        xlb.fill(f64::NEG_INFINITY);
        xub.fill(f64::INFINITY);
        ulb.fill(f64::NEG_INFINITY);
        uub.fill(f64::INFINITY);
        if k < self.mpc.horizon {
            let w = self.omega_bound(k);
            ulb[2] = -w;
            uub[2] = w;
        }
    }
}
