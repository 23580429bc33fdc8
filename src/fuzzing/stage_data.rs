//! `solver_stage_data`: the `stageipm` solver fed stage data read from bytes: sizes (capped
//! small, some shapes invalid), numbers finite or not, settings varied. A quadratic cost, linear
//! dynamics and rows with a curvature term `g_i = G_i z + h_i + w_i |z|^2 / 2`, so the Lagrangian
//! Hessian depends on the multipliers as in a real nonlinear program. A last byte decides whether
//! the problem also offers the fused evaluations (`StageProblem::cost_and_gradient` and the
//! by-rows Jacobians).

use super::{violated, Verdict, Violation};
use stageipm::{LineSearch, MuStrategy, RowKind, Settings, Solver, StageDims, StageProblem, Status};

/// Reads the fuzzer's bytes as small integers and numbers; zeros once they run out.
struct Bytes<'a> {
    data: &'a [u8],
    pos: usize,
}

impl Bytes<'_> {
    fn byte(&mut self) -> u8 {
        let b = self.data.get(self.pos).copied().unwrap_or(0);
        self.pos += 1;
        b
    }

    /// An integer in `0..=max`.
    fn upto(&mut self, max: u8) -> usize {
        (self.byte() % (max + 1)) as usize
    }

    /// Mostly modest numbers, but also any bit pattern, NaN, infinities and extreme magnitudes.
    fn number(&mut self) -> f64 {
        let tag = self.byte();
        match tag >> 4 {
            0..=7 => (self.byte() as i8) as f64 / 16.0,
            8 => f64::from_le_bytes(std::array::from_fn(|_| self.byte())),
            9 => f64::NAN,
            10 => f64::INFINITY,
            11 => f64::NEG_INFINITY,
            12 => {
                let sign = if tag & 1 == 0 { 1.0 } else { -1.0 };
                sign * 10f64.powf((self.byte() as i8) as f64 / 4.0)
            }
            _ => 0.0,
        }
    }

    fn numbers(&mut self, n: usize) -> Vec<f64> {
        (0..n).map(|_| self.number()).collect()
    }

    /// A bound: mostly absent (`absent`), sometimes a number.
    fn bound(&mut self, absent: f64) -> f64 {
        if self.byte().is_multiple_of(4) {
            self.number()
        } else {
            absent
        }
    }
}

/// One stage's data; matrices column-major.
struct StageData {
    dims: StageDims,
    nx_next: usize,
    /// cost Hessian `nz x nz` (symmetric) and gradient `nz`
    hess: Vec<f64>,
    grad: Vec<f64>,
    /// dynamics `A z + c`: `nx_next x nz` and `nx_next`
    a: Vec<f64>,
    c: Vec<f64>,
    /// rows: `ng x nz`, offsets and curvatures `ng`
    g: Vec<f64>,
    h: Vec<f64>,
    w: Vec<f64>,
    lb: Vec<f64>,
    ub: Vec<f64>,
    kinds: Vec<RowKind>,
}

/// A stage-wise problem read from bytes.
struct FuzzProblem {
    x0: Vec<f64>,
    stages: Vec<StageData>,
    /// also offer the fused evaluations (the rows' Jacobian by rows, the rows with it, the cost
    /// with its gradient): a last byte, so that inputs read before it keep their meaning
    fused: bool,
}

impl FuzzProblem {
    fn read(b: &mut Bytes) -> FuzzProblem {
        let n = b.upto(4);
        let dims: Vec<StageDims> = (0..=n)
            .map(|k| {
                let nx = b.upto(3);
                // the terminal stage has no controls, except now and then (a shape error)
                let nu = if k < n { b.upto(2) } else if b.byte().is_multiple_of(8) { 1 } else { 0 };
                StageDims { nx, nu, ng: b.upto(3) }
            })
            .collect();
        let x0 = b.numbers(dims[0].nx);
        let stages = (0..=n)
            .map(|k| {
                let d = dims[k];
                let (nz, ng) = (d.nz(), d.ng);
                let nx_next = if k < n { dims[k + 1].nx } else { 0 };
                let mut hess = vec![0.0; nz * nz];
                for i in 0..nz {
                    for j in 0..=i {
                        let v = b.number();
                        hess[i + j * nz] = v;
                        hess[j + i * nz] = v;
                    }
                }
                let kinds = (0..ng)
                    .map(|_| if b.byte().is_multiple_of(4) { RowKind::Soft { l1: b.number(), l2: b.number() } } else { RowKind::Hard })
                    .collect();
                StageData {
                    dims: d,
                    nx_next,
                    hess,
                    grad: b.numbers(nz),
                    a: b.numbers(nx_next * nz),
                    c: b.numbers(nx_next),
                    g: b.numbers(ng * nz),
                    h: b.numbers(ng),
                    w: b.numbers(ng),
                    lb: (0..nz).map(|_| b.bound(f64::NEG_INFINITY)).collect(),
                    ub: (0..nz).map(|_| b.bound(f64::INFINITY)).collect(),
                    kinds,
                }
            })
            .collect();
        FuzzProblem { x0, stages, fused: b.byte() & 1 == 1 }
    }

    /// What [`Solver::new`] must accept: a horizon, no terminal controls, no empty stage.
    fn shape_is_valid(&self) -> bool {
        let n = self.stages.len() - 1;
        n >= 1 && self.stages[n].dims.nu == 0 && self.stages.iter().all(|s| s.dims.nz() > 0)
    }

    /// Largest violation of dynamics, hard rows and bounds at the solver's iterate, and the
    /// largest magnitude of a term entering them (to scale the tolerance).
    fn violation(&self, solver: &Solver) -> (f64, f64) {
        let n = self.stages.len() - 1;
        let (mut worst, mut scale) = (0.0f64, 0.0f64);
        let mut z = Vec::new();
        for (k, st) in self.stages.iter().enumerate() {
            z.clear();
            z.extend_from_slice(solver.x(k));
            z.extend_from_slice(solver.u(k));
            if k < n {
                let next = solver.x(k + 1);
                for i in 0..st.nx_next {
                    let (v, s) = affine(&st.a, st.nx_next, i, &z, st.c[i]);
                    worst = worst.max((v - next[i]).abs());
                    scale = scale.max(s).max(next[i].abs());
                }
            }
            let zz: f64 = z.iter().map(|v| v * v).sum();
            for i in 0..st.dims.ng {
                if st.kinds[i] != RowKind::Hard {
                    continue;
                }
                let (v, s) = affine(&st.g, st.dims.ng, i, &z, st.h[i]);
                let curv = 0.5 * st.w[i] * zz;
                worst = worst.max(v + curv);
                scale = scale.max(s).max(curv.abs());
            }
            let first = if k == 0 { st.dims.nx } else { 0 };
            for j in first..z.len() {
                worst = worst.max(st.lb[j] - z[j]).max(z[j] - st.ub[j]);
                scale = scale.max(z[j].abs());
            }
        }
        (worst, scale)
    }
}

/// Row `i` of `m z + c` (`m` with `rows` rows, column-major) and the largest term's magnitude.
fn affine(m: &[f64], rows: usize, i: usize, z: &[f64], c: f64) -> (f64, f64) {
    let mut v = c;
    let mut s = c.abs();
    for (j, zj) in z.iter().enumerate() {
        let t = m[i + j * rows] * zj;
        v += t;
        s = s.max(t.abs());
    }
    (v, s)
}

/// `out = m z (+ out)` for a column-major `rows x z.len()` matrix.
fn mul_add(m: &[f64], rows: usize, z: &[f64], out: &mut [f64]) {
    for (j, zj) in z.iter().enumerate() {
        for i in 0..rows {
            out[i] += m[i + j * rows] * zj;
        }
    }
}

/// `z = [x; u]` into a fixed buffer (stages have at most 5 variables).
fn stack(x: &[f64], u: &[f64]) -> ([f64; 8], usize) {
    let mut z = [0.0; 8];
    z[..x.len()].copy_from_slice(x);
    z[x.len()..x.len() + u.len()].copy_from_slice(u);
    (z, x.len() + u.len())
}

impl StageProblem for FuzzProblem {
    fn horizon(&self) -> usize {
        self.stages.len() - 1
    }

    fn dims(&self, k: usize) -> StageDims {
        self.stages[k].dims
    }

    fn initial_state(&self, x0: &mut [f64]) {
        x0.copy_from_slice(&self.x0);
    }

    fn cost(&self, k: usize, x: &[f64], u: &[f64]) -> f64 {
        let st = &self.stages[k];
        let (z, nz) = stack(x, u);
        let z = &z[..nz];
        let mut hz = [0.0; 8];
        mul_add(&st.hess, nz, z, &mut hz[..nz]);
        z.iter().zip(&hz).zip(&st.grad).map(|((zi, hi), gi)| 0.5 * zi * hi + gi * zi).sum()
    }

    fn cost_gradient(&self, k: usize, x: &[f64], u: &[f64], grad: &mut [f64]) {
        let st = &self.stages[k];
        let (z, nz) = stack(x, u);
        grad.copy_from_slice(&st.grad);
        mul_add(&st.hess, nz, &z[..nz], grad);
    }

    fn dynamics(&self, k: usize, x: &[f64], u: &[f64], next: &mut [f64]) {
        let st = &self.stages[k];
        let (z, nz) = stack(x, u);
        next.copy_from_slice(&st.c);
        mul_add(&st.a, st.nx_next, &z[..nz], next);
    }

    fn dynamics_jacobian(&self, k: usize, _x: &[f64], _u: &[f64], jac: &mut [f64]) {
        jac.copy_from_slice(&self.stages[k].a);
    }

    fn constraints(&self, k: usize, x: &[f64], u: &[f64], g: &mut [f64]) {
        let st = &self.stages[k];
        let (z, nz) = stack(x, u);
        let zz: f64 = z[..nz].iter().map(|v| v * v).sum();
        g.copy_from_slice(&st.h);
        mul_add(&st.g, st.dims.ng, &z[..nz], g);
        for (gi, wi) in g.iter_mut().zip(&st.w) {
            *gi += 0.5 * wi * zz;
        }
    }

    fn constraints_jacobian(&self, k: usize, x: &[f64], u: &[f64], jac: &mut [f64]) {
        let st = &self.stages[k];
        let (z, nz) = stack(x, u);
        let ng = st.dims.ng;
        for j in 0..nz {
            for i in 0..ng {
                jac[i + j * ng] = st.g[i + j * ng] + st.w[i] * z[j];
            }
        }
    }

    fn cost_and_gradient(&self, k: usize, x: &[f64], u: &[f64], grad: &mut [f64]) -> Option<f64> {
        self.fused.then(|| {
            self.cost_gradient(k, x, u, grad);
            self.cost(k, x, u)
        })
    }

    fn constraints_jacobian_by_rows(&self, k: usize, x: &[f64], u: &[f64], rows: &mut [f64]) -> bool {
        if !self.fused {
            return false;
        }
        let st = &self.stages[k];
        let (z, nz) = stack(x, u);
        let ng = st.dims.ng;
        for i in 0..ng {
            for j in 0..nz {
                rows[i * nz + j] = st.g[i + j * ng] + st.w[i] * z[j];
            }
        }
        true
    }

    fn constraints_and_jacobian_by_rows(&self, k: usize, x: &[f64], u: &[f64], g: &mut [f64], rows: &mut [f64]) -> bool {
        self.fused && {
            self.constraints(k, x, u, g);
            self.constraints_jacobian_by_rows(k, x, u, rows)
        }
    }

    fn lagrangian_hessian(&self, k: usize, _x: &[f64], _u: &[f64], sigma: f64, _pi: &[f64], lambda: &[f64], hess: &mut [f64]) {
        let st = &self.stages[k];
        let nz = st.dims.nz();
        let curvature: f64 = lambda.iter().zip(&st.w).map(|(l, w)| l * w).sum();
        for (out, q) in hess.iter_mut().zip(&st.hess) {
            *out = sigma * q;
        }
        for i in 0..nz {
            hess[i + i * nz] += curvature;
        }
    }

    fn bounds(&self, k: usize, xlb: &mut [f64], xub: &mut [f64], ulb: &mut [f64], uub: &mut [f64]) {
        let st = &self.stages[k];
        let nx = st.dims.nx;
        xlb.copy_from_slice(&st.lb[..nx]);
        xub.copy_from_slice(&st.ub[..nx]);
        ulb.copy_from_slice(&st.lb[nx..]);
        uub.copy_from_slice(&st.ub[nx..]);
    }

    fn row_kind(&self, k: usize, i: usize) -> RowKind {
        self.stages[k].kinds[i]
    }
}

/// Solver settings varied by the bytes: iteration limit (small), line search, barrier rule,
/// elastic fallback, second-order correction, elastic start, progress test, slack floor, the
/// barrier's floor at a fraction of the infeasibility (the iteration byte's high bit), the
/// round-off stop at the acceptable level (its next bit), refinement only at small barrier
/// parameters (the next), the second-order correction only of long steps (the next), the
/// plain Newton step at the barrier's floor (the next) and the precision-floor stop (the next).
fn settings(b: &mut Bytes) -> Settings {
    let flags = b.byte();
    let iterations = b.byte();
    Settings {
        max_iter: 1 + (iterations % 60) as usize,
        mu_primal_floor: if iterations >= 128 { 0.1 } else { 0.0 },
        acceptable_stall_iter: if iterations & 64 != 0 { 2 } else { 0 },
        refine_mu_max: if iterations & 32 != 0 { 1e-4 } else { f64::INFINITY },
        soc_min_step: if iterations & 16 != 0 { 0.5 } else { 0.0 },
        newton_at_floor: iterations & 8 != 0,
        dual_floor_factor: if iterations & 4 != 0 { 10.0 } else { 0.0 },
        line_search: if flags & 1 == 0 { LineSearch::Filter } else { LineSearch::Merit },
        mu_strategy: match (flags & 2 == 0, flags & 64 == 0) {
            (true, _) => MuStrategy::Monotone,
            (false, true) => MuStrategy::Adaptive,
            (false, false) => MuStrategy::PredictorCorrector,
        },
        elastic_fallback: flags & 4 == 0,
        second_order_correction: flags & 8 == 0,
        elastic_start: flags & 16 != 0,
        stall_iter: if flags & 32 != 0 { 3 } else { 0 },
        slack_floor: if flags & 128 != 0 { 1e-10 } else { 0.0 },
        ..Settings::default()
    }
}

/// `Solver::new` refuses exactly the invalid shapes; a cold solve, then a warm one, then a
/// shifted warm one each stay within `max_iter` and, when `optimal` or `acceptable`, return a finite iterate
/// that meets the dynamics, hard rows and bounds.
pub fn solver_stage_data(data: &[u8]) -> Result<Verdict, Violation> {
    let mut b = Bytes { data, pos: 0 };
    let settings = settings(&mut b);
    let problem = FuzzProblem::read(&mut b);
    let mut solver = match Solver::new(&problem, settings.clone()) {
        Ok(s) if problem.shape_is_valid() => s,
        Ok(_) => return violated("Solver::new accepted an invalid shape".into()),
        Err(e) if problem.shape_is_valid() => return violated(format!("Solver::new refused a valid shape: {e}")),
        Err(e) => return Ok(Verdict::Refused(e.to_string())),
    };
    let mut how = Vec::new();
    for pass in ["cold", "warm", "shifted"] {
        let info = match pass {
            "cold" => solver.solve(&problem),
            "warm" => solver.solve_warm(&problem),
            _ => {
                solver.shift();
                solver.solve_warm(&problem)
            }
        };
        if info.iterations > settings.max_iter {
            return violated(format!("{pass} solve: {} iterations, max_iter {}", info.iterations, settings.max_iter));
        }
        if matches!(info.status, Status::Optimal | Status::Acceptable) {
            let n = problem.horizon();
            let finite = (0..=n).all(|k| solver.x(k).iter().chain(solver.u(k)).all(|v| v.is_finite()));
            if !finite || !info.objective.is_finite() {
                return violated(format!("{pass} solve: `{}` with a non-finite iterate or objective {info:?}", info.status.as_str()));
            }
            let (worst, scale) = problem.violation(&solver);
            if !(worst <= 1e-6 + 1e-9 * scale) {
                return violated(format!("{pass} solve: `{}` point violates a constraint by {worst} (scale {scale})", info.status.as_str()));
            }
        }
        how.push(format!("{pass}: {}", info.status.as_str()));
    }
    Ok(Verdict::Answered(how.join(", ")))
}
