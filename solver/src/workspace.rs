//! The primal-dual iterate and all scratch memory, sized once per problem shape.
//!
//! One [`Stage`] holds everything that belongs to stage `k`: its variables `z_k = [x_k; u_k]`,
//! the multiplier `pi_k` of the dynamics that lead into it, its inequality rows (user rows
//! first, then one row per finite simple bound), the evaluations at the current and the trial
//! point, and the Riccati blocks of the Newton step.

use crate::problem::{RowKind, StageDims, StageProblem};

/// Bounds closer than this (relative to `max(1, |bound|)`) fix the variable.
pub const FIXED_WIDTH: f64 = 1e-8;

/// Inequality rows of one stage in slack form: `g + s - t = 0`, `s >= 0`, and for elastic
/// rows `t >= 0` with cost `l1 t + l2/2 t^2` (for hard rows `t` stays 0).
#[derive(Clone, Debug, Default)]
#[allow(dead_code)]
pub struct Rows {
    /// user rows (the first `ng` rows); the rest are bound rows
    pub ng: usize,
    pub m: usize,
    /// bound rows: variable index in `z`, sign (+1: `z - ub`, -1: `lb - z`), bound value
    pub bidx: Vec<usize>,
    pub bsign: Vec<f64>,
    pub bval: Vec<f64>,
    /// the user rows' ids ([`StageProblem::row_id`]), which a warm start matches rows by
    pub ids: Vec<u64>,
    /// the stored layout while [`Workspace::load_rows`] lays out the new one
    pub prev_ids: Vec<u64>,
    pub prev_bidx: Vec<usize>,
    pub prev_bsign: Vec<f64>,
    /// rows of a warm start that had no match in the stored iterate: they start cold
    pub fresh: Vec<bool>,
    /// elastic data: `soft[i]` and its penalty weights; `any_soft`: some row is (the row
    /// loops without elastic rows skip their branch)
    pub soft: Vec<bool>,
    pub any_soft: bool,
    pub l1: Vec<f64>,
    pub l2: Vec<f64>,
    /// row values at the current and the trial point
    pub g: Vec<f64>,
    pub g_trial: Vec<f64>,
    /// slack, multiplier, elastic variable and its multiplier
    pub s: Vec<f64>,
    pub lam: Vec<f64>,
    pub t: Vec<f64>,
    pub zeta: Vec<f64>,
    pub s_trial: Vec<f64>,
    pub t_trial: Vec<f64>,
    /// copies of `s, lam, t, zeta` while a polishing step is tried
    pub s_bak: Vec<f64>,
    pub lam_bak: Vec<f64>,
    pub t_bak: Vec<f64>,
    pub zeta_bak: Vec<f64>,
    /// Newton step of the row quantities
    pub ds: Vec<f64>,
    pub dlam: Vec<f64>,
    pub dt: Vec<f64>,
    pub dzeta: Vec<f64>,
    /// condensed row weight `sigma_i` and offset `c_i`: `dlam = sigma (G dz + c)`
    pub sigma: Vec<f64>,
    pub c: Vec<f64>,
    /// Mehrotra's second-order terms `ds_aff dlam_aff` and `dt_aff dzeta_aff` (zero otherwise):
    /// row `i` targets `s lam = mu - corr_s[i]`, `t zeta = mu - corr_t[i]`
    pub corr_s: Vec<f64>,
    pub corr_t: Vec<f64>,
    /// the Newton direction's row part and `c`, set aside while a second-order correction is tried
    pub ds_keep: Vec<f64>,
    pub dlam_keep: Vec<f64>,
    pub dt_keep: Vec<f64>,
    pub dzeta_keep: Vec<f64>,
    pub c_keep: Vec<f64>,
}

impl Rows {
    /// `ng` user rows laid out (ids `0..ng`), room for `nb_max` bound rows after them.
    fn new(ng: usize, nb_max: usize) -> Self {
        let m = ng + nb_max;
        let v = || vec![0.0; m];
        Rows {
            ng,
            m: ng,
            bidx: vec![0; nb_max],
            bsign: vec![0.0; nb_max],
            bval: vec![0.0; nb_max],
            ids: (0..ng as u64).collect(),
            prev_ids: vec![0; ng],
            prev_bidx: vec![0; nb_max],
            prev_bsign: vec![0.0; nb_max],
            fresh: vec![false; m],
            soft: vec![false; m],
            any_soft: false,
            l1: v(),
            l2: v(),
            g: v(),
            g_trial: v(),
            s: v(),
            lam: v(),
            t: v(),
            zeta: v(),
            s_trial: v(),
            t_trial: v(),
            s_bak: v(),
            lam_bak: v(),
            t_bak: v(),
            zeta_bak: v(),
            ds: v(),
            dlam: v(),
            dt: v(),
            dzeta: v(),
            sigma: v(),
            c: v(),
            corr_s: v(),
            corr_t: v(),
            ds_keep: v(),
            dlam_keep: v(),
            dt_keep: v(),
            dzeta_keep: v(),
            c_keep: v(),
        }
    }

    /// The current layout.
    pub(crate) fn layout(&self) -> RowLayout<'_> {
        let nb = self.m - self.ng;
        RowLayout { ids: &self.ids[..self.ng], bidx: &self.bidx[..nb], bsign: &self.bsign[..nb] }
    }

    /// The stored layout while a new one is laid out (`prev_*`).
    fn prev_layout(&self, ng: usize, m: usize) -> RowLayout<'_> {
        RowLayout { ids: &self.prev_ids[..ng], bidx: &self.prev_bidx[..m - ng], bsign: &self.prev_bsign[..m - ng] }
    }

    /// Moves `s, lam, t, zeta` from the stored layout (`prev_*`: `prev_ng` user rows, `prev_m`
    /// rows in all) to the current one: a user row takes the values of the row with its id, a
    /// bound row those of the bound on the same variable and side. Rows without a match are
    /// `fresh`. Nothing moves when the layouts agree.
    fn follow_layout(&mut self, prev_ng: usize, prev_m: usize) {
        let (ng, m) = (self.ng, self.m);
        let same = prev_ng == ng
            && prev_m == m
            && self.prev_ids[..ng] == self.ids[..ng]
            && self.prev_bidx[..m - ng] == self.bidx[..m - ng]
            && self.prev_bsign[..m - ng] == self.bsign[..m - ng];
        if same {
            return;
        }
        // the polishing copies are free outside a solve: they hold the stored values
        self.s_bak[..prev_m].copy_from_slice(&self.s[..prev_m]);
        self.lam_bak[..prev_m].copy_from_slice(&self.lam[..prev_m]);
        self.t_bak[..prev_m].copy_from_slice(&self.t[..prev_m]);
        self.zeta_bak[..prev_m].copy_from_slice(&self.zeta[..prev_m]);
        let mut next: usize = 0;
        for i in 0..m {
            let found = self.prev_layout(prev_ng, prev_m).matching(&self.layout(), i, next);
            match found {
                Some(j) => {
                    (self.s[i], self.lam[i], self.t[i], self.zeta[i]) = (self.s_bak[j], self.lam_bak[j], self.t_bak[j], self.zeta_bak[j]);
                    next = j + 1;
                }
                None => self.fresh[i] = true,
            }
        }
    }
}

/// Which rows a stage holds, in order: `ng` user rows with their ids, then bound rows by
/// variable and side. What a warm start and [`crate::Solver::shift`] match rows by.
#[derive(Clone, Copy)]
pub(crate) struct RowLayout<'a> {
    pub ids: &'a [u64],
    pub bidx: &'a [usize],
    pub bsign: &'a [f64],
}

impl RowLayout<'_> {
    /// The index here of row `i` of `other` (the same id, or the bound on the same variable
    /// and side), looked for from `hint` on first: two layouts of one problem usually list
    /// their rows in the same order.
    pub fn matching(&self, other: &RowLayout, i: usize, hint: usize) -> Option<usize> {
        let ng = self.ids.len();
        let first = |n: usize, from: usize| {
            let from = from.min(n);
            (from..n).chain(0..from)
        };
        match other.ids.get(i) {
            Some(&id) => first(ng, hint).find(|&j| self.ids[j] == id),
            None => {
                let b = i - other.ids.len();
                let (idx, sign) = (other.bidx[b], other.bsign[b]);
                first(self.bidx.len(), hint.saturating_sub(ng))
                    .find(|&j| self.bidx[j] == idx && self.bsign[j] == sign)
                    .map(|j| ng + j)
            }
        }
    }
}

/// Everything of stage `k`.
#[derive(Clone, Debug)]
pub struct Stage {
    /// this solve's shape (`ng` may change between solves, within `cap.ng`)
    pub dims: StageDims,
    /// the shape the memory is sized for ([`StageProblem::max_dims`])
    pub cap: StageDims,
    /// state dimension of the next stage (0 at the terminal stage)
    pub nx_next: usize,
    pub z: Vec<f64>,
    pub z_trial: Vec<f64>,
    /// multiplier of the dynamics `f_{k-1} - x_k = 0` (unused at `k = 0`)
    pub pi: Vec<f64>,
    pub pi_new: Vec<f64>,
    pub rows: Rows,
    // evaluations at the current point
    pub cost: f64,
    pub grad: Vec<f64>,
    pub hess: Vec<f64>,
    pub fval: Vec<f64>,
    pub fjac: Vec<f64>,
    /// `fjac` holds this solve's constant dynamics Jacobian already
    /// ([`crate::StageProblem::dynamics_jacobian_constant`])
    pub fjac_ready: bool,
    pub gjac: Vec<f64>,
    /// `gjac` by rows, as the row kernels read it ([`crate::fold`]); written by the problem directly
    /// when it can ([`crate::StageProblem::constraints_jacobian_by_rows`])
    pub grow: Vec<f64>,
    /// the KKT error's scratch: `G^T lam`, then the stage's stationarity residual
    pub gty: Vec<f64>,
    /// scratch of the row folding: `lam + Sigma c` (ng); also `G dz` of every row (bound
    /// rows included) when the row steps are recovered
    pub rowy: Vec<f64>,
    // at the trial point
    pub cost_trial: f64,
    pub fval_trial: Vec<f64>,
    /// the rows' Jacobian by rows at the trial point, when the problem wrote it with the values
    /// ([`crate::StageProblem::constraints_and_jacobian_by_rows`]; `grow_at_trial`)
    pub grow_trial: Vec<f64>,
    pub grow_at_trial: bool,
    /// `grow` already holds the Jacobian at the current point (from the accepted trial point)
    pub grow_ready: bool,
    /// the cost's gradient at the trial point, when the problem wrote it with the cost
    /// ([`crate::StageProblem::cost_and_gradient`]; `grad_at_trial`), and whether `grad` holds
    /// the accepted point's already (`grad_ready`)
    pub grad_trial: Vec<f64>,
    pub grad_at_trial: bool,
    pub grad_ready: bool,
    // Newton step and Riccati blocks
    pub dz: Vec<f64>,
    /// reduced Hessian `H + G^T Sigma G + delta_w I` and gradient
    pub hred: Vec<f64>,
    pub qred: Vec<f64>,
    /// cost-to-go `P_k`, `p_k`
    pub pmat: Vec<f64>,
    pub pvec: Vec<f64>,
    /// feedback `K_k` (nu x nx), stored transposed (`K^T`, nx x nu), and feed-forward `k_k`
    pub gain: Vec<f64>,
    pub ff: Vec<f64>,
    /// Cholesky factor of `R + B^T P B`
    pub ruu: Vec<f64>,
    /// `S + B^T P A` (nu x nx) and scratch `P [A B]` (nx_next x nz)
    pub sux: Vec<f64>,
    pub pf: Vec<f64>,
    /// scratch: `P b + p` and the defect `b_k = f_k - x_{k+1}`
    pub v: Vec<f64>,
    pub defect: Vec<f64>,
    pub tmp: Vec<f64>,
    /// `H + G^T Sigma G` before the regularisation `delta_w I`: an inertia-correction retry
    /// only changes `delta_w`, so the rows are folded once per iteration
    pub hbase: Vec<f64>,
    /// the regularisation `delta_w` in `hred` (iterative refinement: the residual of the
    /// unfactorised system is `hbase + delta_w I`), and saved right-hand sides
    pub delta: f64,
    pub qsave: Vec<f64>,
    pub dsave: Vec<f64>,
    pub dzsave: Vec<f64>,
    pub pisave: Vec<f64>,
    /// copies of `z` and `pi` while a polishing step is tried
    pub z_bak: Vec<f64>,
    pub pi_bak: Vec<f64>,
    /// the Newton direction and the defects, set aside while a second-order correction is tried
    pub dz_keep: Vec<f64>,
    pub pi_keep: Vec<f64>,
    pub defect_keep: Vec<f64>,
    /// Controls whose bounds pin them (`ub - lb <= FIXED_WIDTH`): held at the midpoint
    /// `fixed_at[i]` and taken out of the Newton step, as IPOPT's `make_parameter`. A pair of
    /// bound rows with no interior would otherwise stall every step at the boundary.
    pub fixed: Vec<bool>,
    pub fixed_at: Vec<f64>,
    pub any_fixed: bool,
}

impl Stage {
    fn new(dims: StageDims, nx_next: usize) -> Self {
        let nz = dims.nz();
        let z = || vec![0.0; nz];
        Stage {
            dims,
            cap: dims,
            nx_next,
            z: z(),
            z_trial: z(),
            pi: vec![0.0; dims.nx],
            pi_new: vec![0.0; dims.nx],
            rows: Rows::new(dims.ng, 2 * nz),
            cost: 0.0,
            grad: z(),
            hess: vec![0.0; nz * nz],
            fval: vec![0.0; nx_next],
            fjac: vec![0.0; nx_next * nz],
            gjac: vec![0.0; dims.ng * nz],
            grow: vec![0.0; dims.ng * nz],
            gty: z(),
            rowy: vec![0.0; dims.ng + 2 * nz],
            cost_trial: 0.0,
            fval_trial: vec![0.0; nx_next],
            grow_trial: vec![0.0; dims.ng * nz],
            grow_at_trial: false,
            grow_ready: false,
            fjac_ready: false,
            grad_trial: z(),
            grad_at_trial: false,
            grad_ready: false,
            dz: z(),
            hred: vec![0.0; nz * nz],
            qred: z(),
            pmat: vec![0.0; dims.nx * dims.nx],
            pvec: vec![0.0; dims.nx],
            gain: vec![0.0; dims.nu * dims.nx],
            ff: vec![0.0; dims.nu],
            ruu: vec![0.0; dims.nu * dims.nu],
            sux: vec![0.0; dims.nu * dims.nx],
            pf: vec![0.0; nx_next * nz],
            v: vec![0.0; nx_next],
            defect: vec![0.0; nx_next],
            tmp: vec![0.0; nz.max(nx_next)],
            hbase: vec![0.0; nz * nz],
            delta: 0.0,
            qsave: z(),
            dsave: vec![0.0; nx_next],
            dzsave: z(),
            pisave: vec![0.0; dims.nx],
            z_bak: z(),
            pi_bak: vec![0.0; dims.nx],
            dz_keep: z(),
            pi_keep: vec![0.0; dims.nx],
            defect_keep: vec![0.0; nx_next],
            fixed: vec![false; nz],
            fixed_at: z(),
            any_fixed: false,
        }
    }

    pub fn x(&self) -> &[f64] {
        &self.z[..self.dims.nx]
    }

    pub fn u(&self) -> &[f64] {
        &self.z[self.dims.nx..]
    }
}

/// Why a problem's shape cannot be used.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ShapeError {
    /// `horizon()` returned 0.
    EmptyHorizon,
    /// the terminal stage has controls
    TerminalControls {
        /// its control dimension (`max_dims(N).nu`)
        nu: usize,
    },
    /// a stage has no variables at all
    EmptyStage {
        /// the stage index
        k: usize,
    },
}

impl std::fmt::Display for ShapeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ShapeError::EmptyHorizon => write!(f, "horizon must be at least 1"),
            ShapeError::TerminalControls { nu } => {
                write!(f, "terminal stage must have no controls (has nu = {nu})")
            }
            ShapeError::EmptyStage { k } => write!(f, "stage {k} has no variables"),
        }
    }
}

impl std::error::Error for ShapeError {}

/// All stages of the problem.
#[derive(Clone, Debug)]
pub struct Workspace {
    pub stages: Vec<Stage>,
    /// scratch for bounds queries (sized to the largest stage)
    pub xlb: Vec<f64>,
    pub xub: Vec<f64>,
    pub ulb: Vec<f64>,
    pub uub: Vec<f64>,
}

impl Workspace {
    pub fn new<P: StageProblem + ?Sized>(p: &P) -> Result<Self, ShapeError> {
        let n = p.horizon();
        if n == 0 {
            return Err(ShapeError::EmptyHorizon);
        }
        let mut stages = Vec::with_capacity(n + 1);
        let mut nmax = 0;
        for k in 0..=n {
            let d = p.max_dims(k);
            if k == n && d.nu != 0 {
                return Err(ShapeError::TerminalControls { nu: d.nu });
            }
            if d.nz() == 0 {
                return Err(ShapeError::EmptyStage { k });
            }
            let nx_next = if k < n { p.max_dims(k + 1).nx } else { 0 };
            nmax = nmax.max(d.nz());
            stages.push(Stage::new(d, nx_next));
        }
        Ok(Workspace {
            stages,
            xlb: vec![0.0; nmax],
            xub: vec![0.0; nmax],
            ulb: vec![0.0; nmax],
            uub: vec![0.0; nmax],
        })
    }

    pub fn horizon(&self) -> usize {
        self.stages.len() - 1
    }

    /// Does `p` fit this memory: the same states and controls per stage, and rows (this
    /// solve's and at most) within the sized room?
    pub fn fits<P: StageProblem + ?Sized>(&self, p: &P) -> bool {
        let within = |d: StageDims, c: StageDims| d.nx == c.nx && d.nu == c.nu && d.ng <= c.ng;
        p.horizon() == self.horizon()
            && self.stages.iter().enumerate().all(|(k, s)| within(p.dims(k), s.cap) && within(p.max_dims(k), s.cap))
    }

    /// Reads this solve's rows, bounds and row kinds from the problem (they may change between
    /// solves). With `remap`, the stored slacks and multipliers follow their rows into the new
    /// layout (user rows by [`StageProblem::row_id`], bound rows by variable and side); rows
    /// without a match are marked `fresh`. Returns `false` on an inverted or NaN bound.
    pub fn load_rows<P: StageProblem + ?Sized>(&mut self, p: &P, elastic_all: Option<f64>, remap: bool) -> bool {
        let Workspace { stages, xlb, xub, ulb, uub } = self;
        for (k, st) in stages.iter_mut().enumerate() {
            st.dims = p.dims(k);
            let (nx, nu, ng) = (st.dims.nx, st.dims.nu, st.dims.ng);
            p.bounds(k, &mut xlb[..nx], &mut xub[..nx], &mut ulb[..nu], &mut uub[..nu]);
            let rows = &mut st.rows;
            let (prev_ng, prev_m) = (rows.ng, rows.m);
            if remap {
                rows.prev_ids[..prev_ng].copy_from_slice(&rows.ids[..prev_ng]);
                rows.prev_bidx[..prev_m - prev_ng].copy_from_slice(&rows.bidx[..prev_m - prev_ng]);
                rows.prev_bsign[..prev_m - prev_ng].copy_from_slice(&rows.bsign[..prev_m - prev_ng]);
            }
            rows.ng = ng;
            for (i, id) in rows.ids[..ng].iter_mut().enumerate() {
                *id = p.row_id(k, i);
            }
            let mut m = ng;
            st.any_fixed = false;
            for i in 0..nx + nu {
                let (lb, ub) = if i < nx { (xlb[i], xub[i]) } else { (ulb[i - nx], uub[i - nx]) };
                // a lower bound +inf or an upper bound -inf admits no value (and would be
                // dropped below as "absent" when the other bound is the same infinity)
                if lb.is_nan() || ub.is_nan() || lb > ub || lb == f64::INFINITY || ub == f64::NEG_INFINITY {
                    // a consistent layout (no bound rows) for the next load to start from
                    rows.m = ng;
                    return false;
                }
                st.fixed[i] = false;
                if k == 0 && i < nx {
                    continue; // x_0 is fixed
                }
                // only controls: a state is tied to its predecessor by the dynamics
                let pinned = lb.is_finite() && ub.is_finite() && ub - lb <= FIXED_WIDTH * lb.abs().max(ub.abs()).max(1.0);
                if i >= nx && pinned {
                    st.fixed[i] = true;
                    st.fixed_at[i] = 0.5 * (lb + ub);
                    st.any_fixed = true;
                    continue;
                }
                for (sign, b) in [(-1.0, lb), (1.0, ub)] {
                    if b.is_finite() {
                        rows.bidx[m - ng] = i;
                        rows.bsign[m - ng] = sign;
                        rows.bval[m - ng] = b;
                        m += 1;
                    }
                }
            }
            rows.m = m;
            rows.fresh[..m].fill(false);
            if remap {
                rows.follow_layout(prev_ng, prev_m);
            }
            rows.any_soft = false;
            for i in 0..m {
                let own = if i < ng { p.row_kind(k, i) } else { RowKind::Hard };
                let kind = match (elastic_all, own) {
                    (Some(w), RowKind::Hard) => RowKind::Soft { l1: w, l2: 0.0 },
                    _ => own,
                };
                match kind {
                    RowKind::Hard => {
                        rows.soft[i] = false;
                        rows.l1[i] = 0.0;
                        rows.l2[i] = 0.0;
                    }
                    RowKind::Soft { l1, l2 } => {
                        if !(l1 >= 0.0 && l2 >= 0.0 && l1.is_finite() && l2.is_finite()) {
                            return false;
                        }
                        rows.soft[i] = true;
                        rows.any_soft = true;
                        rows.l1[i] = l1;
                        rows.l2[i] = l2;
                    }
                }
            }
        }
        true
    }
}
