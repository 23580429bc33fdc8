//! Independent checks of a returned solution, recomputed from the problem's own evaluations
//! at `solver.x(k)`, `solver.u(k)` and the reported multipliers (nothing read from the
//! solver's internal residuals).

use stageipm::{RowKind, Solver, StageProblem};
use stageipm_ipopt::{IpoptOptions, IpoptResult, IpoptSolver};

/// The primal trajectory of a solve.
#[derive(Clone, Debug)]
pub struct Trajectory {
    pub x: Vec<Vec<f64>>,
    pub u: Vec<Vec<f64>>,
}

impl Trajectory {
    pub fn of(s: &Solver) -> Self {
        let n = s.horizon();
        Trajectory { x: (0..=n).map(|k| s.x(k).to_vec()).collect(), u: (0..=n).map(|k| s.u(k).to_vec()).collect() }
    }
    pub fn of_ipopt(r: &IpoptResult) -> Self {
        let mut u = r.u.clone();
        u.push(Vec::new());
        Trajectory { x: r.x.clone(), u }
    }
    /// Largest componentwise difference.
    pub fn distance(&self, o: &Trajectory) -> f64 {
        let mut d: f64 = 0.0;
        for (a, b) in self.x.iter().zip(&o.x).chain(self.u.iter().zip(&o.u)) {
            for (p, q) in a.iter().zip(b) {
                d = d.max((p - q).abs());
            }
        }
        d
    }
}

/// `sum_k l_k` at a trajectory.
pub fn objective<P: StageProblem + ?Sized>(p: &P, t: &Trajectory) -> f64 {
    (0..=p.horizon()).map(|k| p.cost(k, &t.x[k], &t.u[k])).sum()
}

/// Per-row `g_k(x_k, u_k)`.
pub fn rows<P: StageProblem + ?Sized>(p: &P, t: &Trajectory) -> Vec<Vec<f64>> {
    (0..=p.horizon())
        .map(|k| {
            let mut g = vec![0.0; p.dims(k).ng];
            p.constraints(k, &t.x[k], &t.u[k], &mut g);
            g
        })
        .collect()
}

/// Largest violation of `x_0`, dynamics, hard rows and bounds (soft rows are ignored here).
pub fn hard_violation<P: StageProblem + ?Sized>(p: &P, t: &Trajectory) -> f64 {
    let n = p.horizon();
    let mut v: f64 = 0.0;
    let mut x0 = vec![0.0; p.dims(0).nx];
    p.initial_state(&mut x0);
    for (a, b) in x0.iter().zip(&t.x[0]) {
        v = v.max((a - b).abs());
    }
    let g = rows(p, t);
    for k in 0..=n {
        let d = p.dims(k);
        if k < n {
            let mut f = vec![0.0; d.nx.max(p.dims(k + 1).nx)];
            let nx1 = p.dims(k + 1).nx;
            p.dynamics(k, &t.x[k], &t.u[k], &mut f[..nx1]);
            for i in 0..nx1 {
                v = v.max((f[i] - t.x[k + 1][i]).abs());
            }
        }
        for i in 0..d.ng {
            if p.row_kind(k, i) == RowKind::Hard {
                v = v.max(g[k][i].max(0.0));
            }
        }
        if k > 0 || d.nu > 0 {
            let (mut xl, mut xu, mut ul, mut uu) = (vec![0.0; d.nx], vec![0.0; d.nx], vec![0.0; d.nu], vec![0.0; d.nu]);
            p.bounds(k, &mut xl, &mut xu, &mut ul, &mut uu);
            if k > 0 {
                for i in 0..d.nx {
                    v = v.max(xl[i] - t.x[k][i]).max(t.x[k][i] - xu[i]);
                }
            }
            for i in 0..d.nu {
                v = v.max(ul[i] - t.u[k][i]).max(t.u[k][i] - uu[i]);
            }
        }
    }
    v
}

/// Sum over all rows of `max(0, g)` (the L1 violation the elastic problem minimises).
pub fn l1_row_violation<P: StageProblem + ?Sized>(p: &P, t: &Trajectory) -> f64 {
    rows(p, t).iter().flatten().map(|g| g.max(0.0)).sum()
}

/// Independent first-order optimality errors.
#[derive(Clone, Copy, Debug, Default)]
pub struct Kkt {
    /// stationarity of the Lagrangian in every free variable, with the bound multipliers
    /// eliminated (their sign is checked instead), scaled as the solver's `s_d`
    pub stationarity: f64,
    /// hard violation (see [`hard_violation`]) and soft rows `g <= t`, `t >= 0`
    pub primal: f64,
    /// negative multipliers, soft-row multipliers above their penalty slope
    pub dual: f64,
    /// `lambda_i * (t_i - g_i)` and `(l1 + l2 t - lambda) * t`
    pub complementarity: f64,
}

/// Largest complementarity product accepted for an (unreported) bound multiplier.
pub const BOUND_COMPL: f64 = 1e-6;

pub fn kkt<P: StageProblem + ?Sized>(p: &P, s: &Solver) -> Kkt {
    let n = p.horizon();
    let t = Trajectory::of(s);
    let mut e = Kkt { primal: hard_violation(p, &t), ..Kkt::default() };
    let g = rows(p, &t);
    let (mut msum, mut mcnt) = (0.0, 0usize);
    let mut raw_stat: f64 = 0.0;
    for k in 0..=n {
        let d = p.dims(k);
        let (nx, nu, ng, nz) = (d.nx, d.nu, d.ng, d.nz());
        let (x, u) = (&t.x[k], &t.u[k]);
        let lam = s.lambda(k);
        let tt = s.elastic(k);
        // stationarity without bound multipliers
        let mut r = vec![0.0; nz];
        p.cost_gradient(k, x, u, &mut r);
        if k < n {
            let nx1 = p.dims(k + 1).nx;
            let mut fj = vec![0.0; nx1 * nz];
            p.dynamics_jacobian(k, x, u, &mut fj);
            let pin = s.pi(k + 1);
            for a in 0..nz {
                for i in 0..nx1 {
                    r[a] += fj[i + a * nx1] * pin[i];
                }
            }
        }
        if k > 0 {
            for a in 0..nx {
                r[a] -= s.pi(k)[a];
                msum += s.pi(k)[a].abs();
                mcnt += 1;
            }
        }
        let mut gj = vec![0.0; ng * nz];
        p.constraints_jacobian(k, x, u, &mut gj);
        for a in 0..nz {
            for i in 0..ng {
                r[a] += gj[i + a * ng] * lam[i];
            }
        }
        let (mut xl, mut xu, mut ul, mut uu) = (vec![0.0; nx], vec![0.0; nx], vec![0.0; nu], vec![0.0; nu]);
        p.bounds(k, &mut xl, &mut xu, &mut ul, &mut uu);
        for a in (if k == 0 { nx } else { 0 })..nz {
            let (lb, ub, z) = if a < nx { (xl[a], xu[a], x[a]) } else { (ul[a - nx], uu[a - nx], u[a - nx]) };
            // grad + nu_ub - nu_lb = 0 with nu >= 0: a residual is explained by a bound
            // multiplier of the right sign whose complementarity product is small
            let explained_lb = lb.is_finite() && r[a] > 0.0 && r[a] * (z - lb).max(0.0) <= BOUND_COMPL;
            let explained_ub = ub.is_finite() && r[a] < 0.0 && -r[a] * (ub - z).max(0.0) <= BOUND_COMPL;
            let err = if explained_lb || explained_ub { 0.0 } else { r[a].abs() };
            raw_stat = raw_stat.max(err);
        }
        for i in 0..ng {
            msum += lam[i].abs();
            mcnt += 1;
            e.dual = e.dual.max(-lam[i]);
            match p.row_kind(k, i) {
                RowKind::Hard => {
                    e.complementarity = e.complementarity.max(lam[i] * (-g[k][i]).max(0.0));
                }
                RowKind::Soft { l1, l2 } => {
                    let ti = tt[i];
                    e.primal = e.primal.max(g[k][i] - ti).max(-ti);
                    let slope = l1 + l2 * ti;
                    e.dual = e.dual.max(lam[i] - slope);
                    e.complementarity = e.complementarity.max(lam[i] * (ti - g[k][i]).max(0.0));
                    e.complementarity = e.complementarity.max((slope - lam[i]).max(0.0) * ti);
                }
            }
        }
    }
    let s_d = (100.0f64).max(msum / mcnt.max(1) as f64) / 100.0;
    e.stationarity = raw_stat / s_d;
    e
}

/// IPOPT with exact bounds and a tight tolerance.
pub fn ipopt_opts() -> IpoptOptions {
    IpoptOptions { tol: 1e-10, extra: vec![("bound_relax_factor".into(), 0.0.into())], ..IpoptOptions::default() }
}

pub fn ipopt_solve<P: StageProblem>(p: &P) -> IpoptResult {
    let mut s = IpoptSolver::new(p, &ipopt_opts()).expect("IPOPT setup");
    s.solve(p, None, None).expect("IPOPT solve")
}


/// `sum_k l_k` plus the soft-row penalties at `t = max(g, 0)` (the optimal elastic value
/// for a given trajectory): the objective IPOPT and the solver both minimise.
pub fn penalised_objective<P: StageProblem + ?Sized>(p: &P, t: &Trajectory) -> f64 {
    let g = rows(p, t);
    let mut obj = objective(p, t);
    for k in 0..=p.horizon() {
        for (i, gi) in g[k].iter().enumerate() {
            if let RowKind::Soft { l1, l2 } = p.row_kind(k, i) {
                let e = gi.max(0.0);
                obj += l1 * e + 0.5 * l2 * e * e;
            }
        }
    }
    obj
}

/// The problem with its objective (stage costs and soft-row penalties) multiplied by `c`:
/// the same minimisers, a differently scaled Lagrangian.
pub struct CostScaled<P: StageProblem> {
    pub inner: P,
    pub c: f64,
}

impl<P: StageProblem> StageProblem for CostScaled<P> {
    fn horizon(&self) -> usize {
        self.inner.horizon()
    }
    fn dims(&self, k: usize) -> stageipm::StageDims {
        self.inner.dims(k)
    }
    fn max_dims(&self, k: usize) -> stageipm::StageDims {
        self.inner.max_dims(k)
    }
    fn row_id(&self, k: usize, i: usize) -> u64 {
        self.inner.row_id(k, i)
    }
    fn initial_state(&self, x0: &mut [f64]) {
        self.inner.initial_state(x0)
    }
    fn cost(&self, k: usize, x: &[f64], u: &[f64]) -> f64 {
        self.c * self.inner.cost(k, x, u)
    }
    fn cost_gradient(&self, k: usize, x: &[f64], u: &[f64], g: &mut [f64]) {
        self.inner.cost_gradient(k, x, u, g);
        g.iter_mut().for_each(|v| *v *= self.c);
    }
    fn dynamics(&self, k: usize, x: &[f64], u: &[f64], next: &mut [f64]) {
        self.inner.dynamics(k, x, u, next)
    }
    fn dynamics_jacobian(&self, k: usize, x: &[f64], u: &[f64], jac: &mut [f64]) {
        self.inner.dynamics_jacobian(k, x, u, jac)
    }
    fn constraints(&self, k: usize, x: &[f64], u: &[f64], g: &mut [f64]) {
        self.inner.constraints(k, x, u, g)
    }
    fn constraints_jacobian(&self, k: usize, x: &[f64], u: &[f64], jac: &mut [f64]) {
        self.inner.constraints_jacobian(k, x, u, jac)
    }
    fn lagrangian_hessian(&self, k: usize, x: &[f64], u: &[f64], sigma: f64, pi: &[f64], lam: &[f64], h: &mut [f64]) {
        self.inner.lagrangian_hessian(k, x, u, sigma * self.c, pi, lam, h)
    }
    fn bounds(&self, k: usize, xlb: &mut [f64], xub: &mut [f64], ulb: &mut [f64], uub: &mut [f64]) {
        self.inner.bounds(k, xlb, xub, ulb, uub)
    }
    fn row_kind(&self, k: usize, i: usize) -> RowKind {
        match self.inner.row_kind(k, i) {
            RowKind::Hard => RowKind::Hard,
            RowKind::Soft { l1, l2 } => RowKind::Soft { l1: l1 * self.c, l2: l2 * self.c },
        }
    }
}
