//! The public solver object: settings, workspace and the last solve's info.

use crate::info::{Info, Work};
use crate::problem::StageProblem;
use crate::settings::Settings;
use crate::workspace::{ShapeError, Workspace};

/// Entries kept by the filter; the oldest is overwritten when full (no allocation).
const FILTER_CAPACITY: usize = 64;

/// Pairs `(theta, phi)` that a trial point must not be dominated by: a fixed array, so that a
/// solve never allocates and a cloned solver's filter is the original's (a `Vec` clone keeps
/// only its length as capacity: a fresh solver's clone once found its filter full at no entries).
#[derive(Clone, Debug)]
pub(crate) struct Filter {
    entries: [(f64, f64); FILTER_CAPACITY],
    len: usize,
    next: usize,
}

impl Filter {
    fn new() -> Self {
        Filter { entries: [(0.0, 0.0); FILTER_CAPACITY], len: 0, next: 0 }
    }

    pub(crate) fn clear(&mut self) {
        self.len = 0;
        self.next = 0;
    }

    /// Is `(theta, phi)` no better than some entry in both measures?
    pub(crate) fn dominates(&self, theta: f64, phi: f64) -> bool {
        self.entries[..self.len].iter().any(|&(t, f)| theta >= t && phi >= f)
    }

    pub(crate) fn add(&mut self, theta: f64, phi: f64) {
        if self.len < FILTER_CAPACITY {
            self.entries[self.len] = (theta, phi);
            self.len += 1;
        } else {
            self.entries[self.next % FILTER_CAPACITY] = (theta, phi);
            self.next += 1;
        }
    }
}

/// A reusable interior-point solver for one problem shape. Create it once; every
/// [`Solver::solve`] / [`Solver::solve_warm`] then runs without heap allocation.
#[derive(Clone, Debug)]
pub struct Solver {
    pub(crate) settings: Settings,
    pub(crate) ws: Workspace,
    pub(crate) info: Info,
    /// barrier parameter and L1-merit penalty of the current iterate
    pub(crate) mu: f64,
    pub(crate) nu: f64,
    /// the line-search filter (capacity fixed at construction)
    pub(crate) filter: Filter,
    /// an iterate from a previous solve exists (duals meaningful)
    pub(crate) has_iterate: bool,
    /// the current solve's counts, reported in [`Info::work`]
    pub(crate) work: Work,
    /// the KKT errors of the iterate a solve ends at, when the convergence test measured them
    /// there (the report reuses them)
    pub(crate) settled: Option<crate::ipm::Errors>,
}

impl Solver {
    /// Sizes all memory for the shape of `problem`.
    pub fn new<P: StageProblem + ?Sized>(problem: &P, settings: Settings) -> Result<Self, ShapeError> {
        Ok(Solver {
            settings,
            ws: Workspace::new(problem)?,
            info: Info::default(),
            mu: 0.0,
            nu: 1.0,
            filter: Filter::new(),
            has_iterate: false,
            work: Work::default(),
            settled: None,
        })
    }

    /// Does `problem` have the shape this solver was sized for?
    pub fn fits<P: StageProblem + ?Sized>(&self, problem: &P) -> bool {
        self.ws.fits(problem)
    }

    /// Horizon `N` of the sized shape.
    pub fn horizon(&self) -> usize {
        self.ws.horizon()
    }

    /// The settings the solves use.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// The settings, to change between solves: each solve reads them (one that fails
    /// `Settings::validate` ends it with `Status::NumericalError`).
    pub fn settings_mut(&mut self) -> &mut Settings {
        &mut self.settings
    }

    /// Statistics of the last solve.
    pub fn info(&self) -> &Info {
        &self.info
    }

    /// State `x_k` of the current iterate.
    pub fn x(&self, k: usize) -> &[f64] {
        self.ws.stages[k].x()
    }

    /// Control `u_k` of the current iterate (empty at `k = N`).
    pub fn u(&self, k: usize) -> &[f64] {
        self.ws.stages[k].u()
    }

    /// Sets the guess for `x_k` (used by `solve_warm`; a cold `solve` rolls states out).
    pub fn set_x(&mut self, k: usize, x: &[f64]) {
        let st = &mut self.ws.stages[k];
        let nx = st.dims.nx;
        st.z[..nx].copy_from_slice(x);
    }

    /// Sets the guess for `u_k`.
    pub fn set_u(&mut self, k: usize, u: &[f64]) {
        let st = &mut self.ws.stages[k];
        let nx = st.dims.nx;
        st.z[nx..].copy_from_slice(u);
    }

    /// Multipliers of the user rows of stage `k` (`>= 0`; bound multipliers are not included).
    pub fn lambda(&self, k: usize) -> &[f64] {
        let st = &self.ws.stages[k];
        &st.rows.lam[..st.rows.ng]
    }

    /// Slack `s` of the user rows of stage `k` (`g + s - t = 0`).
    pub fn slack(&self, k: usize) -> &[f64] {
        let st = &self.ws.stages[k];
        &st.rows.s[..st.rows.ng]
    }

    /// Elastic variables `t` of the user rows of stage `k` (zero for hard rows).
    pub fn elastic(&self, k: usize) -> &[f64] {
        let st = &self.ws.stages[k];
        &st.rows.t[..st.rows.ng]
    }

    /// Ids ([`crate::StageProblem::row_id`]) of the user rows of stage `k` in the stored
    /// iterate, in the order of [`Solver::lambda`] and [`Solver::slack`].
    pub fn row_ids(&self, k: usize) -> &[u64] {
        let st = &self.ws.stages[k];
        &st.rows.ids[..st.rows.ng]
    }

    /// Multiplier of the dynamics `f_{k-1}(x_{k-1}, u_{k-1}) - x_k = 0` (`k >= 1`).
    pub fn pi(&self, k: usize) -> &[f64] {
        &self.ws.stages[k].pi
    }

    /// Receding horizon: moves the whole primal-dual iterate one stage earlier; the last
    /// stage keeps its values and the last control is repeated. States, controls and dynamics
    /// multipliers move between stages of the same `nx` (controls of the same `nu`). Each row
    /// takes the slack and multipliers of the next stage's row with the same id
    /// ([`crate::StageProblem::row_id`]; bound rows: same variable and side), so stages with
    /// different rows still pass on the rows they share; a row the next stage lacks keeps its own.
    pub fn shift(&mut self) {
        let n = self.ws.horizon();
        for k in 0..n {
            let (head, tail) = self.ws.stages.split_at_mut(k + 1);
            let (a, b) = (&mut head[k], &tail[0]);
            if a.dims.nx != b.dims.nx {
                continue;
            }
            let nx = a.dims.nx;
            a.z[..nx].copy_from_slice(&b.z[..nx]);
            if b.dims.nu == a.dims.nu {
                let nu = a.dims.nu;
                a.z[nx..nx + nu].copy_from_slice(&b.z[nx..nx + nu]);
            }
            a.pi.copy_from_slice(&b.pi);
            // each row of stage k takes the values of the same row of stage k + 1 (same id, or
            // the bound on the same variable and side); rows k + 1 does not have keep theirs
            let (ra, rb) = (&mut a.rows, &b.rows);
            let mut next: usize = 0;
            for i in 0..ra.m {
                let found = rb.layout().matching(&ra.layout(), i, next);
                if let Some(j) = found {
                    (ra.s[i], ra.lam[i], ra.t[i], ra.zeta[i]) = (rb.s[j], rb.lam[j], rb.t[j], rb.zeta[j]);
                    next = j + 1;
                }
            }
        }
    }
}
