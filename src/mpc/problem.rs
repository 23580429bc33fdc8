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
//! With [`MpcParams::speed_margin`] (beyond the spec) the rows on planned states (stages
//! `1..N`) use `vx_max - speed_margin`; the stage-0 bound, on the given `x_0`, keeps `vx_max`.
//!
//! The report (objective, `max_violation`) never relies on this placement: it is recomputed
//! on every row of the spec by [`crate::mpc::evaluate()`].
//!
//! Far obstacles: with [`MpcParams::prune_far_obstacles`] (the default) an obstacle's DCBF and
//! in-step rows are left out of the stages where the speed and reach limits prove them slack
//! at every feasible plan ([`MpcProblem::kept`]; the proof is at `keep_reachable`). The
//! solver is sized for every obstacle's rows (`max_dims`), and `row_id` names each row by its
//! kind and obstacle, so a warm start follows the rows that stay when the set changes.
//!
//! The DCBF row needs `x_{k+1}`; since the dynamics are linear and an equality of the problem,
//! we substitute `p_{k+1} = c p_k + (s/beta) v_k + (1 - c) f_k` and the row becomes a function
//! of `(x_k, u_k)`: the same feasible set, and the row stays on stage `k`.
//!
//! In-step rows (beyond the spec, `in_step_samples = M`): within step `k` the CoM follows the
//! continuous LIP about the stance foot, `p(t) = f_k + (p_k - f_k) cosh(beta t) + v_k sinh(beta t) / beta`,
//! linear in `(x_k, u_k)`; the rows `-h_j(p(t_i)) <= 0` at `t_i = i T / (M + 1)`, `i = 1..M`, keep
//! the CoM out of the inflated region between the step ends. Their `h_j` inflates by the margin
//! plus [`Lip::in_step_allowance`], which covers the path's bend between the instants. With
//! `soft_dcbf > 0` the DCBF and in-step rows are elastic ([`stageipm::RowKind::Soft`], exact L1
//! penalty `soft_dcbf`).
//!
//! Cost: `l_0 = 0` (`x_0` is fixed), `l_k = q |p_k - goal|^2 + r e_k^2` for `k = 1..N` with
//! `e_k = theta_k - atan2(gy - py_k, gx - px_k) - 2 pi m`, `m` fixed from `x_0`. When `p_k`
//! equals the goal exactly, `atan2(0, 0) = 0` and its derivatives are taken as zero: the only
//! place where the cost is not differentiable gets a finite, harmless value. With
//! [`MpcParams::continuous_bearing`] each stage's bearing is [`unwrap_near`] `x_0`'s: the same
//! derivatives, and no jump where `atan2` wraps.

use crate::input::FieldError;
use crate::lip::{Lip, Stance, NU, NX};
use crate::obstacle::{Barrier, Obstacle};
use crate::params::{MpcParams, RobotParams};
use stageipm::{RowKind, StageDims, StageProblem};
use std::cell::Cell;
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
    InStep {
        /// index `j` of the obstacle among the cycle's obstacles
        obstacle: usize,
        /// index `i` of the in-step instant (`1..=M`)
        sample: usize,
    },
}

/// What every row of one stage shares, computed once per evaluation call: the heading's
/// trigonometry, the body-frame velocities and the CoM now (`p0`) and after the step (`p1`).
struct StagePoint {
    z: [f64; NZ],
    sn: f64,
    cs: f64,
    /// `cos(theta) vx + sin(theta) vy`
    lon: f64,
    /// `-sin(theta) vx + cos(theta) vy`
    lat: f64,
    p0: [f64; 2],
    p1: [f64; 2],
}

/// A velocity or maneuverability row is `w_lon lon + w_lat lat + w_om omega + c`: one form
/// gives value, gradient and (summed over rows, weighted) Hessian.
#[derive(Clone, Copy)]
struct VelocityRow {
    w_lon: f64,
    w_lat: f64,
    w_om: f64,
    c: f64,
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
    /// `2 pi m` of the heading error.
    wrap: f64,
    /// `x_0`'s bearing to the goal, which the stages' bearings are kept within `pi` of
    /// ([`MpcParams::continuous_bearing`])
    bearing0: Option<f64>,
    /// `p_{k+1} = map1[0] p_k + map1[1] v_k + map1[2] f_k` per axis (the substituted dynamics)
    map1: [f64; 3],
    /// `[A B]` column-major, the dynamics' Jacobian at every point (the LIP is linear): written
    /// once, copied into the solver once per stage and solve (`dynamics_jacobian_constant`)
    fjac: [f64; NX * NZ],
    /// the obstacles inflated for the in-step rows (margin plus the sampling allowance)
    in_step_barriers: Vec<Barrier>,
    /// `p(t_i)` per axis as `map[0] p_k + map[1] v_k + map[2] f_k`, one per in-step sample
    in_step_maps: Vec<[f64; 3]>,
    /// the obstacles with rows on stage `k`: `kept[kept_at[k]..kept_at[k + 1]]`, ascending
    /// (all of them unless [`MpcParams::prune_far_obstacles`] proves some inactive)
    kept: Vec<usize>,
    kept_at: Vec<usize>,
    /// every stage's rows in order, `table[table_at[k] + i]` (filled by `set`: the evaluations
    /// look a row up once per row and call)
    table: Vec<Row>,
    table_at: Vec<usize>,
    /// per stage: the trigonometry of its last evaluation (emptied by `set`, which moves the goal)
    trig: Vec<TrigMemo>,
}

/// `dst = src[..dst.len()]`, with the length known at compile time for a stage's two widths
/// (states and controls, the last stage's states): a row of 8 is two vector moves, not a call
/// to `memcpy`.
#[inline(always)]
fn copy_head(dst: &mut [f64], src: &[f64; NZ]) {
    if let Ok(d) = <&mut [f64; NZ]>::try_from(&mut *dst) {
        *d = *src;
    } else if let Ok(d) = <&mut [f64; NX]>::try_from(&mut *dst) {
        *d = [src[0], src[1], src[2], src[3], src[4]];
    } else {
        dst.copy_from_slice(&src[..dst.len()]);
    }
}

/// `hess` (`n x n`) = the symmetric part of `h`'s leading block, written to both triangles.
#[inline(always)]
fn mirror(h: &[[f64; NZ]; NZ], n: usize, hess: &mut [f64]) {
    let hess = &mut hess[..n * n];
    for j in 0..n {
        for i in j..n {
            let v = 0.5 * (h[i][j] + h[j][i]);
            hess[j * n + i] = v;
            hess[i * n + j] = v;
        }
    }
}

/// `atan2(gy - py, gx - px)`, zero at the goal.
pub fn bearing_angle(goal: [f64; 2], px: f64, py: f64) -> f64 {
    let (dx, dy) = (goal[0] - px, goal[1] - py);
    if dx * dx + dy * dy == 0.0 { 0.0 } else { dy.atan2(dx) }
}

/// The angle `phi` moved by `2 pi` to within `pi` of `about` (unchanged when it is already): a
/// bearing followed continuously from `about` ([`MpcParams::continuous_bearing`]).
pub fn unwrap_near(phi: f64, about: f64) -> f64 {
    if phi - about > PI {
        phi - 2.0 * PI
    } else if phi - about < -PI {
        phi + 2.0 * PI
    } else {
        phi
    }
}

/// [`bearing_angle`] with gradient and Hessian in `(px, py)`; all zero at the goal.
pub fn bearing(goal: [f64; 2], px: f64, py: f64) -> (f64, [f64; 2], [[f64; 2]; 2]) {
    let (g, h) = bearing_slopes(goal, px, py);
    (bearing_angle(goal, px, py), g, h)
}

/// [`bearing`]'s gradient and Hessian alone.
fn bearing_slopes(goal: [f64; 2], px: f64, py: f64) -> ([f64; 2], [[f64; 2]; 2]) {
    let (dx, dy) = (goal[0] - px, goal[1] - py);
    let r2 = dx * dx + dy * dy;
    if r2 == 0.0 {
        return ([0.0; 2], [[0.0; 2]; 2]);
    }
    let r4 = r2 * r2;
    let g = [dy / r2, -dx / r2];
    let hxx = 2.0 * dx * dy / r4;
    let hxy = (dy * dy - dx * dx) / r4;
    (g, [[hxx, hxy], [hxy, -hxx]])
}

/// One stage's trigonometry at the last point it was asked for, keyed by the inputs' bits.
/// The solver evaluates a point in separate calls (the rows and the cost at a trial point,
/// the Hessian once it is accepted), and `atan2` and `sin_cos` are the slowest operations of
/// an evaluation; a hit returns exactly what a fresh call would (IPOPT's `new_x`, kept by the
/// problem). Two small memos, not one: each call reads only the one it needs.
#[derive(Clone, Debug)]
struct TrigMemo {
    /// `theta`'s bits and `sin_cos(theta)`
    heading: Cell<(u64, f64, f64)>,
    /// `(px, py)`'s bits and the goal's bearing from there
    bearing: Cell<([u64; 2], f64)>,
}

impl TrigMemo {
    /// Keyed by a NaN and holding NaNs: what a fresh call on that input gives.
    fn empty() -> TrigMemo {
        TrigMemo { heading: Cell::new((u64::MAX, f64::NAN, f64::NAN)), bearing: Cell::new(([u64::MAX; 2], f64::NAN)) }
    }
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
        let lip = Lip::new(robot);
        let (a, b) = (lip.a_axis(), lip.b_axis());
        let mut fjac = [0.0; NX * NZ];
        let (am, bm) = (lip.a_matrix(), lip.b_matrix());
        for i in 0..NX {
            for j in 0..NX {
                fjac[j * NX + i] = am[i][j];
            }
            for j in 0..NU {
                fjac[(NX + j) * NX + i] = bm[i][j];
            }
        }
        let mut p = MpcProblem {
            map1: [a[0][0], a[0][1], b[0]],
            fjac,
            lip,
            mpc: *mpc,
            x0: [0.0; NX],
            stance: Stance::Right,
            goal: [0.0; 2],
            barriers: Vec::new(),
            wrap: 0.0,
            bearing0: None,
            in_step_barriers: Vec::new(),
            in_step_maps: Vec::new(),
            kept: Vec::new(),
            kept_at: Vec::with_capacity(mpc.horizon + 2),
            table: Vec::new(),
            table_at: Vec::with_capacity(mpc.horizon + 2),
            trig: (0..=mpc.horizon).map(|_| TrigMemo::empty()).collect(),
        };
        p.keep_reachable();
        p.fill_table();
        Ok(p)
    }

    /// Sets the cycle's initial state, first stance foot, goal and obstacles.
    pub fn set(&mut self, x0: &[f64; NX], stance: Stance, goal: [f64; 2], obstacles: &[Obstacle]) {
        self.x0 = *x0;
        self.stance = stance;
        self.goal = goal;
        self.trig.iter_mut().for_each(|m| *m = TrigMemo::empty());
        self.barriers.clear();
        self.barriers.extend(obstacles.iter().map(|o| o.barrier(self.mpc.safety_margin)));
        self.wrap = 2.0 * PI * winding(x0, goal);
        self.bearing0 = self.mpc.continuous_bearing.then(|| bearing_angle(goal, x0[PX], x0[PY]));
        self.in_step_barriers.clear();
        self.in_step_maps.clear();
        let samples = self.mpc.in_step_samples;
        if samples > 0 {
            let d = self.mpc.safety_margin + self.lip.in_step_allowance(samples, self.mpc.leg_reach);
            self.in_step_barriers.extend(obstacles.iter().map(|o| o.barrier(d)));
            let beta = self.lip.beta;
            for i in 1..=samples {
                let t = self.in_step_time(i);
                let (ch, sh) = ((beta * t).cosh(), (beta * t).sinh());
                self.in_step_maps.push([ch, sh / beta, 1.0 - ch]);
            }
        }
        self.keep_reachable();
        self.fill_table();
    }

    /// Lays out every stage's rows into `table`.
    fn fill_table(&mut self) {
        self.table.clear();
        let most: usize = (0..=self.mpc.horizon).map(|k| self.max_dims(k).ng).sum();
        self.table.reserve(most);
        self.table_at.clear();
        for k in 0..=self.mpc.horizon {
            self.table_at.push(self.table.len());
            for i in 0..self.dims(k).ng {
                let row = self.layout_row(k, i);
                self.table.push(row);
            }
        }
        self.table_at.push(self.table.len());
    }

    /// Fills `kept`: obstacle `j` keeps its rows on stage `k` unless the limits prove them
    /// slack at every feasible plan. The proof bounds where the CoM can be:
    /// - The dynamics give `p_{k+1} - p_k = tau (v_k + v_{k+1})` with
    ///   `tau = (c - 1) / (beta s)`, and `|v_k| <= V` on stages `1..N` (the velocity rows,
    ///   `V = |(max |vx|, max |vy|)|`). So a step moves the CoM at most
    ///   `S_k = tau (|v_k| + V)` (`v_0` is known), and `p_k` lies within `rho_k = S_0 + ... + S_{k-1}`
    ///   of `p_0`.
    /// - The DCBF row of stage `k` is then at least its least value over those `p_k` and
    ///   steps ([`Barrier::dcbf_holds_within`]).
    /// - The in-step CoM lies within `(c - 1) L_max + (s / beta) |v_k|` of `p_k` (the reach row),
    ///   and the in-step rows need `h > 0` there ([`Barrier::clear_within`]).
    ///
    /// The limits are widened by a relative 1e-6, so the proof covers plans that meet the kept
    /// rows to the solver's tolerance. Far from an obstacle a DCBF row can still bind (it limits
    /// the *decrease* of `h` per step), which is why the test is on the step, not on distance alone.
    fn keep_reachable(&mut self) {
        const WIDEN: f64 = 1e-6;
        let n = self.mpc.horizon;
        let nb = self.barriers.len();
        self.kept.clear();
        // room for every obstacle on every stage: which ones are kept moves with `x_0`, and a
        // later cycle must not allocate
        self.kept.reserve(nb * (n + 1));
        self.kept_at.clear();
        self.kept_at.push(0);
        let (beta, c, s) = (self.lip.beta, self.lip.c, self.lip.s);
        let tau = (c - 1.0) / (beta * s);
        let m = &self.mpc;
        let widen = |v: f64| v * (1.0 + WIDEN) + WIDEN;
        let v_max = widen(m.vx[0].abs().max(m.vx[1].abs()).hypot(m.vy[0].abs().max(m.vy[1].abs())));
        let reach = widen(m.leg_reach);
        let q = [self.x0[PX], self.x0[PY]];
        let mut rho = 0.0;
        for k in 0..=n {
            let v_k = if k == 0 { widen(self.x0[VX].hypot(self.x0[VY])) } else { v_max };
            let step = tau * (v_k + v_max);
            let swing = (c - 1.0) * reach + s / beta * v_k;
            let prune = m.prune_far_obstacles && k < n;
            for j in 0..nb {
                let slack = prune
                    && self.barriers[j].dcbf_holds_within(q, rho, step, m.gamma)
                    && (m.in_step_samples == 0 || self.in_step_barriers[j].clear_within(q, rho + swing));
                if !slack {
                    self.kept.push(j);
                }
            }
            self.kept_at.push(self.kept.len());
            rho += step;
        }
    }

    /// The obstacles with rows on stage `k` (indices into the cycle's obstacles; all of them
    /// unless [`MpcParams::prune_far_obstacles`] left some out).
    pub fn kept(&self, k: usize) -> &[usize] {
        &self.kept[self.kept_at[k]..self.kept_at[k + 1]]
    }

    /// Instant `t_i = i T / (M + 1)` of in-step sample `i` (`1..=M`).
    pub fn in_step_time(&self, sample: usize) -> f64 {
        sample as f64 * self.lip.step_duration / (self.mpc.in_step_samples + 1) as f64
    }

    /// The pendulum constants of the robot parameters.
    pub fn lip(&self) -> &Lip {
        &self.lip
    }

    /// The MPC parameters.
    pub fn params(&self) -> &MpcParams {
        &self.mpc
    }

    /// The cycle's initial state `x_0 = [px, vx, py, vy, theta]`.
    pub fn x0(&self) -> &[f64; NX] {
        &self.x0
    }

    /// The foot of `u_0` this cycle (the feet alternate from it).
    pub fn stance(&self) -> Stance {
        self.stance
    }

    /// The cycle's goal position `[gx, gy]` (m).
    pub fn goal(&self) -> [f64; 2] {
        self.goal
    }

    /// The barriers of the cycle's obstacles, in order, inflated by the safety margin (those of the
    /// DCBF rows; the in-step rows inflate further).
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

    /// Reach, maneuverability and obstacle rows of stage `k`, for `obstacles` obstacles.
    fn n_step_rows(&self, k: usize, obstacles: usize) -> usize {
        if k < self.mpc.horizon {
            1 + self.maneuver_rows(k) + obstacles * (1 + self.mpc.in_step_samples)
        } else {
            0
        }
    }

    /// The meaning of row `i` of stage `k`.
    #[inline]
    pub fn row(&self, k: usize, i: usize) -> Row {
        self.table[self.table_at[k] + i]
    }

    /// Every row of stage `k`, in order.
    #[inline]
    fn rows(&self, k: usize) -> &[Row] {
        &self.table[self.table_at[k]..self.table_at[k + 1]]
    }

    /// Row `i` of stage `k` by the layout of the module docs.
    fn layout_row(&self, k: usize, i: usize) -> Row {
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
        let kept = self.kept(k);
        let nb = kept.len();
        if d < nb {
            return Row::Dcbf(kept[d]);
        }
        let m = self.mpc.in_step_samples.max(1);
        Row::InStep { obstacle: kept[(d - nb) / m], sample: 1 + (d - nb) % m }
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
        self.stance.at_step(k - 1).lateral_side()
    }

    /// `z = [x; u]`, `u` zero-padded at stage N.
    fn stage_z(x: &[f64], u: &[f64]) -> [f64; NZ] {
        let mut z = [0.0; NZ];
        z[..NX].copy_from_slice(&x[..NX]);
        z[NX..NX + u.len()].copy_from_slice(u);
        z
    }

    /// `sin_cos(theta)` of stage `k`, from its memo when `theta` is the last one asked for.
    #[inline(always)]
    fn heading_sin_cos(&self, k: usize, theta: f64) -> (f64, f64) {
        let memo = &self.trig[k].heading;
        let (key, sn, cs) = memo.get();
        if key == theta.to_bits() {
            return (sn, cs);
        }
        let (sn, cs) = theta.sin_cos();
        memo.set((theta.to_bits(), sn, cs));
        (sn, cs)
    }

    /// [`bearing_angle`] to the goal from stage `k`'s CoM, from its memo when `(px, py)` is the
    /// last one asked for.
    #[inline(always)]
    fn goal_bearing(&self, k: usize, px: f64, py: f64) -> f64 {
        let memo = &self.trig[k].bearing;
        let key = [px.to_bits(), py.to_bits()];
        let (last, phi) = memo.get();
        if last == key {
            return phi;
        }
        let phi = bearing_angle(self.goal, px, py);
        let phi = self.bearing0.map_or(phi, |about| unwrap_near(phi, about));
        memo.set((key, phi));
        phi
    }

    /// The shared quantities of stage `k`'s variables `(x, u)` (`u` zero-padded at stage N).
    #[inline(always)]
    fn stage_point(&self, k: usize, x: &[f64], u: &[f64]) -> StagePoint {
        let z = Self::stage_z(x, u);
        let (sn, cs) = self.heading_sin_cos(k, z[TH]);
        let [a, b, c] = self.map1;
        StagePoint {
            z,
            sn,
            cs,
            lon: cs * z[VX] + sn * z[VY],
            lat: -sn * z[VX] + cs * z[VY],
            p0: [z[PX], z[PY]],
            p1: [a * z[PX] + b * z[VX] + c * z[FX], a * z[PY] + b * z[VY] + c * z[FY]],
        }
    }

    /// The linear form of a velocity or maneuverability row; `None` for the other rows.
    fn velocity_row(&self, k: usize, row: Row) -> Option<VelocityRow> {
        let m = &self.mpc;
        let r = |w_lon, w_lat, w_om, c| Some(VelocityRow { w_lon, w_lat, w_om, c });
        // (these rows are on planned states `x_1..x_N`: the limit less `speed_margin`)
        let vx_max = m.vx_max_planned();
        match row {
            Row::LonLow => r(-1.0, 0.0, 0.0, m.vx[0]),
            Row::LonHigh => r(1.0, 0.0, 0.0, -vx_max),
            Row::LatLow => r(0.0, -self.lateral_sign(k), 0.0, m.vy[0]),
            Row::LatHigh => r(0.0, self.lateral_sign(k), 0.0, -m.vy[1]),
            Row::ManeuverPlus => r(1.0, 0.0, m.alpha / PI, -vx_max),
            Row::ManeuverMinus => r(1.0, 0.0, -m.alpha / PI, -vx_max),
            Row::Reach | Row::Dcbf(_) | Row::InStep { .. } => None,
        }
    }

    /// Value of `row` at `sp`; with `grad` (zeroed by the caller), also its gradient over `z`.
    /// Inlined into its callers, so that the value-only loop (every trial point of the line
    /// search) loses the gradient's branches: 5 % of a long-horizon solve's instructions.
    #[inline(always)]
    fn row_value(&self, k: usize, row: Row, sp: &StagePoint, grad: Option<&mut [f64; NZ]>) -> f64 {
        let z = &sp.z;
        if let Some(v) = self.velocity_row(k, row) {
            if let Some(g) = grad {
                g[VX] = v.w_lon * sp.cs - v.w_lat * sp.sn;
                g[VY] = v.w_lon * sp.sn + v.w_lat * sp.cs;
                g[TH] = v.w_lon * sp.lat - v.w_lat * sp.lon;
                g[OM] = v.w_om;
            }
            return v.w_lon * sp.lon + v.w_lat * sp.lat + v.w_om * z[OM] + v.c;
        }
        match row {
            Row::Reach => {
                let (dx, dy) = (z[PX] - z[FX], z[PY] - z[FY]);
                if let Some(g) = grad {
                    g[PX] = 2.0 * dx;
                    g[FX] = -2.0 * dx;
                    g[PY] = 2.0 * dy;
                    g[FY] = -2.0 * dy;
                }
                dx * dx + dy * dy - self.mpc.leg_reach * self.mpc.leg_reach
            }
            Row::Dcbf(j) => {
                // -(h(p_{k+1}) + (gamma - 1) h(p_k))
                let b = &self.barriers[j];
                let w0 = 1.0 - self.mpc.gamma;
                if let Some(g) = grad {
                    let (g1, g0) = (b.gradient(sp.p1), b.gradient(sp.p0));
                    let [a, bv, c] = self.map1;
                    for (axis, (p, v, f)) in [(PX, VX, FX), (PY, VY, FY)].into_iter().enumerate() {
                        g[p] = -a * g1[axis] + w0 * g0[axis];
                        g[v] = -bv * g1[axis];
                        g[f] = -c * g1[axis];
                    }
                }
                -b.value(sp.p1) + w0 * b.value(sp.p0)
            }
            Row::InStep { obstacle, sample } => {
                let b = &self.in_step_barriers[obstacle];
                let map = self.in_step_maps[sample - 1];
                let pt = [map[0] * z[PX] + map[1] * z[VX] + map[2] * z[FX], map[0] * z[PY] + map[1] * z[VY] + map[2] * z[FY]];
                if let Some(g) = grad {
                    let gh = b.gradient(pt);
                    for (axis, (p, v, f)) in [(PX, VX, FX), (PY, VY, FY)].into_iter().enumerate() {
                        g[p] = -map[0] * gh[axis];
                        g[v] = -map[1] * gh[axis];
                        g[f] = -map[2] * gh[axis];
                    }
                }
                -b.value(pt)
            }
            _ => unreachable!("velocity rows are handled above"),
        }
    }

    /// [`MpcProblem::row_value`] with the gradient written to `row` (the stage's width): a
    /// full-width row in place, the last stage's (no controls) through a copy.
    #[inline(always)]
    fn row_value_into(&self, k: usize, kind: Row, sp: &StagePoint, row: &mut [f64]) -> f64 {
        if let Ok(full) = <&mut [f64; NZ]>::try_from(&mut *row) {
            *full = [0.0; NZ];
            return self.row_value(k, kind, sp, Some(full));
        }
        let mut grad = [0.0; NZ];
        let value = self.row_value(k, kind, sp, Some(&mut grad));
        copy_head(row, &grad);
        value
    }

    /// `h += P^T M P` for the position map `P = [m0 0 m1 0 0 m2 0 0; 0 0 m0 m1 0 0 m2 0]`
    /// (columns px, vx, py, vy, theta, fx, fy, omega) and a symmetric 2x2 `M`.
    fn add_map_hessian(msum: &[[f64; 2]; 2], map: [f64; 3], h: &mut [[f64; NZ]; NZ]) {
        const AXIS: [[usize; 3]; 2] = [[PX, VX, FX], [PY, VY, FY]];
        for a in 0..2 {
            for c in 0..2 {
                let w = msum[a][c];
                if w == 0.0 {
                    continue;
                }
                for (i, &ci) in AXIS[a].iter().enumerate() {
                    for (j, &cj) in AXIS[c].iter().enumerate() {
                        h[ci][cj] += w * map[i] * map[j];
                    }
                }
            }
        }
    }

    /// Stage cost alone, for the line search's trial points: no derivatives, no trigonometry
    /// beyond the bearing.
    fn cost_value(&self, k: usize, z: &[f64; NZ]) -> f64 {
        if k == 0 {
            return 0.0;
        }
        let (dx, dy) = (z[PX] - self.goal[0], z[PY] - self.goal[1]);
        let mut value = self.mpc.q * (dx * dx + dy * dy);
        let r = self.mpc.heading_weight();
        if r != 0.0 {
            let err = z[TH] - self.goal_bearing(k, z[PX], z[PY]) - self.wrap;
            value += r * err * err;
        }
        value
    }

    /// The stage cost's value and gradient over `z` and, with `hess` (zeroed by the caller), its
    /// Hessian (all zero at stage 0). The gradient alone skips the Hessian's products; the value
    /// is [`MpcProblem::cost_value`]'s, bit for bit.
    #[inline(always)]
    fn cost_derivatives(&self, k: usize, z: &[f64; NZ], mut hess: Option<&mut [[f64; NZ]; NZ]>) -> (f64, [f64; NZ]) {
        let mut grad = [0.0; NZ];
        if k == 0 {
            return (0.0, grad);
        }
        let q = self.mpc.q;
        let (dx, dy) = (z[PX] - self.goal[0], z[PY] - self.goal[1]);
        let mut value = q * (dx * dx + dy * dy);
        grad[PX] = 2.0 * q * dx;
        grad[PY] = 2.0 * q * dy;
        if let Some(h) = hess.as_deref_mut() {
            h[PX][PX] = 2.0 * q;
            h[PY][PY] = 2.0 * q;
        }
        let r = self.mpc.heading_weight();
        if r != 0.0 {
            let phi = self.goal_bearing(k, z[PX], z[PY]);
            let (dphi, d2phi) = bearing_slopes(self.goal, z[PX], z[PY]);
            let err = z[TH] - phi - self.wrap;
            value += r * err * err;
            // de/dz over (px, py, theta) and d2e/dz2 = -d2phi on (px, py).
            let idx = [PX, PY, TH];
            let de = [-dphi[0], -dphi[1], 1.0];
            for a in 0..3 {
                grad[idx[a]] += 2.0 * r * err * de[a];
            }
            if let Some(h) = hess {
                for a in 0..3 {
                    for b in 0..3 {
                        h[idx[a]][idx[b]] += 2.0 * r * de[a] * de[b];
                    }
                }
                for a in 0..2 {
                    for b in 0..2 {
                        h[idx[a]][idx[b]] -= 2.0 * r * err * d2phi[a][b];
                    }
                }
            }
        }
        (value, grad)
    }
}

impl StageProblem for MpcProblem {
    fn horizon(&self) -> usize {
        self.mpc.horizon
    }

    fn dims(&self, k: usize) -> StageDims {
        let nu = if k < self.mpc.horizon { NU } else { 0 };
        StageDims { nx: NX, nu, ng: self.velocity_rows(k).len() + self.n_step_rows(k, self.kept(k).len()) }
    }

    /// Every obstacle's rows: the shape of the solver's memory, whatever this cycle leaves out.
    fn max_dims(&self, k: usize) -> StageDims {
        let nu = if k < self.mpc.horizon { NU } else { 0 };
        StageDims { nx: NX, nu, ng: self.velocity_rows(k).len() + self.n_step_rows(k, self.barriers.len()) }
    }

    /// Stable over cycles: the kind of row, and the obstacle (and sample) of an obstacle row.
    fn row_id(&self, k: usize, i: usize) -> u64 {
        let nb = self.barriers.len() as u64;
        match self.row(k, i) {
            Row::LonLow => 0,
            Row::LonHigh => 1,
            Row::LatLow => 2,
            Row::LatHigh => 3,
            Row::Reach => 4,
            Row::ManeuverPlus => 5,
            Row::ManeuverMinus => 6,
            Row::Dcbf(j) => 8 + j as u64,
            Row::InStep { obstacle, sample } => {
                8 + nb + (obstacle * self.mpc.in_step_samples + sample - 1) as u64
            }
        }
    }

    fn initial_state(&self, x0: &mut [f64]) {
        x0.copy_from_slice(&self.x0);
    }

    fn cost(&self, k: usize, x: &[f64], u: &[f64]) -> f64 {
        self.cost_value(k, &Self::stage_z(x, u))
    }

    fn cost_gradient(&self, k: usize, x: &[f64], u: &[f64], grad: &mut [f64]) {
        let (_, g) = self.cost_derivatives(k, &Self::stage_z(x, u), None);
        copy_head(grad, &g);
    }

    fn cost_and_gradient(&self, k: usize, x: &[f64], u: &[f64], grad: &mut [f64]) -> Option<f64> {
        let (value, g) = self.cost_derivatives(k, &Self::stage_z(x, u), None);
        copy_head(grad, &g);
        Some(value)
    }

    fn dynamics(&self, _k: usize, x: &[f64], u: &[f64], next: &mut [f64]) {
        let xs: &[f64; NX] = x.try_into().expect("x has length 5");
        let us: &[f64; NU] = u.try_into().expect("u has length 3");
        next.copy_from_slice(&self.lip.step(xs, us));
    }

    fn dynamics_jacobian(&self, _k: usize, _x: &[f64], _u: &[f64], jac: &mut [f64]) {
        let jac: &mut [f64; NX * NZ] = jac.try_into().expect("F is 5 x 8");
        *jac = self.fjac;
    }

    /// The LIP is linear: `[A B]` everywhere.
    fn dynamics_jacobian_constant(&self) -> bool {
        true
    }

    fn constraints(&self, k: usize, x: &[f64], u: &[f64], g: &mut [f64]) {
        let sp = self.stage_point(k, x, u);
        for (gi, &row) in g.iter_mut().zip(self.rows(k)) {
            *gi = self.row_value(k, row, &sp, None);
        }
    }

    fn constraints_jacobian(&self, k: usize, x: &[f64], u: &[f64], jac: &mut [f64]) {
        let sp = self.stage_point(k, x, u);
        let ng = self.dims(k).ng;
        for i in 0..ng {
            let mut grad = [0.0; NZ];
            self.row_value(k, self.row(k, i), &sp, Some(&mut grad));
            for (j, &gj) in grad[..x.len() + u.len()].iter().enumerate() {
                jac[j * ng + i] = gj;
            }
        }
    }

    fn constraints_and_jacobian_by_rows(&self, k: usize, x: &[f64], u: &[f64], g: &mut [f64], rows: &mut [f64]) -> bool {
        let sp = self.stage_point(k, x, u);
        let nz = x.len() + u.len();
        for ((gi, row), &kind) in g.iter_mut().zip(rows.chunks_exact_mut(nz)).zip(self.rows(k)) {
            *gi = self.row_value_into(k, kind, &sp, row);
        }
        true
    }

    /// (The loop of `constraints_and_jacobian_by_rows` without the values: one shared helper
    /// with the values optional measured 0.7 % more instructions at N = 3.)
    fn constraints_jacobian_by_rows(&self, k: usize, x: &[f64], u: &[f64], rows: &mut [f64]) -> bool {
        let sp = self.stage_point(k, x, u);
        let nz = x.len() + u.len();
        for (row, &kind) in rows.chunks_exact_mut(nz).zip(self.rows(k)) {
            self.row_value_into(k, kind, &sp, row);
        }
        true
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
        // The dynamics are linear: pi_next contributes nothing. Every row's Hessian is linear
        // in a few weights, so the rows are summed first: velocity rows by their lon/lat
        // weights, reach rows by their multiplier, DCBF rows by `sum lambda_j M_j`.
        let sp = self.stage_point(k, x, u);
        let nz = x.len() + u.len();
        let mut h = [[0.0; NZ]; NZ];
        self.cost_derivatives(k, &sp.z, Some(&mut h));
        if sigma != 1.0 {
            for row in h.iter_mut() {
                for v in row.iter_mut() {
                    *v *= sigma;
                }
            }
        }
        let (mut w_lon, mut w_lat, mut w_reach) = (0.0, 0.0, 0.0);
        let mut msum = [[0.0; 2]; 2];
        for (i, &l) in lambda.iter().enumerate() {
            if l == 0.0 {
                continue;
            }
            let row = self.row(k, i);
            if let Some(v) = self.velocity_row(k, row) {
                w_lon += l * v.w_lon;
                w_lat += l * v.w_lat;
            } else if let Row::Dcbf(j) = row {
                let m = self.barriers[j].hessian();
                for a in 0..2 {
                    for b in 0..2 {
                        msum[a][b] += l * m[a][b];
                    }
                }
            } else if let Row::InStep { obstacle, sample } = row {
                // -P_t^T M_j P_t for the in-step map of this sample
                let m = self.in_step_barriers[obstacle].hessian().map(|r| r.map(|v| -l * v));
                Self::add_map_hessian(&m, self.in_step_maps[sample - 1], &mut h);
            } else {
                w_reach += l;
            }
        }
        // d2 lon: (th,th) -lon, (vx,th) -sin, (vy,th) cos; d2 lat: (th,th) -lat, (vx,th) -cos, (vy,th) -sin
        h[TH][TH] -= w_lon * sp.lon + w_lat * sp.lat;
        let hvx = -w_lon * sp.sn - w_lat * sp.cs;
        let hvy = w_lon * sp.cs - w_lat * sp.sn;
        h[VX][TH] += hvx;
        h[TH][VX] += hvx;
        h[VY][TH] += hvy;
        h[TH][VY] += hvy;
        if w_reach != 0.0 {
            for (p, f) in [(PX, FX), (PY, FY)] {
                h[p][p] += 2.0 * w_reach;
                h[f][f] += 2.0 * w_reach;
                h[p][f] -= 2.0 * w_reach;
                h[f][p] -= 2.0 * w_reach;
            }
        }
        if msum != [[0.0; 2]; 2] {
            // each DCBF Hessian is -P1^T M_j P1 + (1 - gamma) P0^T M_j P0
            let neg = msum.map(|r| r.map(|v| -v));
            Self::add_map_hessian(&neg, self.map1, &mut h);
            // P0's map is [1, 0, 0] over each axis's (p, v, f): it picks the position, so its
            // term is the four (px, py) entries alone (the general map's other products are zeros)
            let w0 = 1.0 - self.mpc.gamma;
            for (a, &pa) in [PX, PY].iter().enumerate() {
                for (c, &pc) in [PX, PY].iter().enumerate() {
                    h[pa][pc] += w0 * msum[a][c];
                }
            }
        }
        // Mirror so both triangles are bitwise equal (rounding in the products differs).
        // (each width a constant in its arm: the loops unroll without bounds checks)
        match nz {
            NZ => mirror(&h, NZ, hess),
            NX => mirror(&h, NX, hess),
            n => mirror(&h, n, hess),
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
