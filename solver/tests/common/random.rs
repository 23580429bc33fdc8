//! A generic random stage-wise NLP with exact derivatives and varying stage shapes:
//! quadratic + sine costs, linear + sine dynamics, convex-quadratic + sine rows, some soft
//! rows, some simple bounds. Built around a reference trajectory that is strictly feasible,
//! so the problem is well posed unless [`RandomProblem::make_infeasible`] adds a
//! contradictory pair of rows. Evaluations never allocate (used by the allocation test).

use stageipm::{RowKind, StageDims, StageProblem};

/// Small deterministic generator (splitmix64), so problems are reproducible from a seed.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed ^ 0x9E37_79B9_7F4A_7C15)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in `[0, 1)`.
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    /// Uniform integer in `lo..=hi`.
    pub fn int(&mut self, lo: usize, hi: usize) -> usize {
        lo + (self.next_u64() % (hi - lo + 1) as u64) as usize
    }
    pub fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }
}

/// Data of one stage; matrices column-major.
#[derive(Clone, Debug)]
pub struct RandomStage {
    pub dims: StageDims,
    pub nx_next: usize,
    /// cost `1/2 z^T Q z + q^T z + sum_a w_a sin(z_a)`
    pub q: Vec<f64>,
    pub qlin: Vec<f64>,
    pub wsin: Vec<f64>,
    /// dynamics `f_i = (A z)_i + b_i sin((C z)_i)`, `A`, `C` are `nx_next x nz`
    pub a: Vec<f64>,
    pub bsin: Vec<f64>,
    pub csin: Vec<f64>,
    /// rows `g_j = (D z)_j + h_j/2 (e_j^T z)^2 + r_j sin(z_{idx_j}) - c_j`, `D`, `E` are `ng x nz`
    pub d: Vec<f64>,
    pub h: Vec<f64>,
    pub e: Vec<f64>,
    pub rsin: Vec<f64>,
    pub ridx: Vec<usize>,
    pub cst: Vec<f64>,
    pub kind: Vec<RowKind>,
    /// bounds on `z` (x then u)
    pub lb: Vec<f64>,
    pub ub: Vec<f64>,
}

/// Options of the generator.
#[derive(Clone, Copy, Debug)]
pub struct RandomOptions {
    pub horizon: usize,
    pub max_nx: usize,
    pub max_nu: usize,
    pub max_ng: usize,
    /// probability that a row is soft
    pub soft: f64,
    /// probability that a variable gets a bound (one- or two-sided)
    pub bounds: f64,
    /// amplitude of the sine terms (0 gives a QP with convex quadratic rows)
    pub nonlinearity: f64,
    /// size of the linear cost term (pulls the optimum away from the feasible reference)
    pub pull: f64,
    /// every stage exactly `max_nx` states and `max_nu` controls (the terminal none), as a robot
    /// model's stages: the solver's fixed-size kernels then take them
    pub equal_dims: bool,
}

impl Default for RandomOptions {
    fn default() -> Self {
        RandomOptions { horizon: 5, max_nx: 3, max_nu: 2, max_ng: 2, soft: 0.3, bounds: 0.3, nonlinearity: 0.3, pull: 3.0, equal_dims: false }
    }
}

#[derive(Clone, Debug)]
pub struct RandomProblem {
    pub stages: Vec<RandomStage>,
    pub x0: Vec<f64>,
    /// the strictly feasible reference trajectory the rows and bounds were built around
    pub z_ref: Vec<Vec<f64>>,
    /// also offer the optional evaluations: the rows' Jacobian by rows
    /// (`constraints_jacobian_by_rows`, `constraints_and_jacobian_by_rows`) and the cost with its
    /// gradient (`cost_and_gradient`), the same numbers as the plain ones
    pub fused: bool,
}

impl RandomProblem {
    pub fn new(seed: u64, o: RandomOptions) -> Self {
        let mut rng = Rng::new(seed);
        let n = o.horizon;
        let dims: Vec<StageDims> = (0..=n)
            .map(|k| StageDims {
                nx: if o.equal_dims { o.max_nx } else { rng.int(1, o.max_nx) },
                nu: if k == n { 0 } else if o.equal_dims { o.max_nu } else { rng.int(1, o.max_nu) },
                ng: rng.int(0, o.max_ng),
            })
            .collect();
        let amp = o.nonlinearity;
        let mut stages = Vec::with_capacity(n + 1);
        for k in 0..=n {
            let d = dims[k];
            let nz = d.nz();
            let nx1 = if k < n { dims[k + 1].nx } else { 0 };
            // Q = M^T M / nz + 0.5 I  (strictly convex, stronger than the sine terms)
            let m: Vec<f64> = (0..nz * nz).map(|_| rng.range(-1.0, 1.0)).collect();
            let mut q = vec![0.0; nz * nz];
            for i in 0..nz {
                for j in 0..nz {
                    let mut s = 0.0;
                    for l in 0..nz {
                        s += m[l + i * nz] * m[l + j * nz];
                    }
                    q[i + j * nz] = s / nz as f64 + if i == j { 0.5 } else { 0.0 };
                }
            }
            let qlin = (0..nz).map(|_| rng.range(-o.pull, o.pull)).collect();
            let wsin = (0..nz).map(|_| rng.range(-amp, amp)).collect();
            let a = (0..nx1 * nz).map(|_| rng.range(-0.8, 0.8)).collect();
            let bsin = (0..nx1).map(|_| rng.range(-amp, amp)).collect();
            let csin = (0..nx1 * nz).map(|_| rng.range(-1.0, 1.0)).collect();
            let ng = d.ng;
            let dm = (0..ng * nz).map(|_| rng.range(-1.0, 1.0)).collect();
            let h = (0..ng).map(|_| rng.range(0.0, 0.5)).collect();
            let e = (0..ng * nz).map(|_| rng.range(-1.0, 1.0)).collect();
            let rsin = (0..ng).map(|_| rng.range(-amp, amp)).collect();
            let ridx = (0..ng).map(|_| rng.int(0, nz - 1)).collect();
            let kind = (0..ng)
                .map(|_| {
                    if rng.chance(o.soft) {
                        RowKind::Soft { l1: rng.range(0.5, 5.0), l2: if rng.chance(0.5) { rng.range(0.1, 2.0) } else { 0.0 } }
                    } else {
                        RowKind::Hard
                    }
                })
                .collect();
            stages.push(RandomStage {
                dims: d,
                nx_next: nx1,
                q,
                qlin,
                wsin,
                a,
                bsin,
                csin,
                d: dm,
                h,
                e,
                rsin,
                ridx,
                cst: vec![0.0; ng],
                kind,
                lb: vec![f64::NEG_INFINITY; nz],
                ub: vec![f64::INFINITY; nz],
            });
        }
        let x0: Vec<f64> = (0..dims[0].nx).map(|_| rng.range(-1.0, 1.0)).collect();
        let mut p = RandomProblem { stages, x0: x0.clone(), z_ref: Vec::new(), fused: false };
        // reference trajectory from random controls
        let mut z_ref = Vec::with_capacity(n + 1);
        let mut x = x0;
        for k in 0..=n {
            let mut z = x.clone();
            z.extend((0..dims[k].nu).map(|_| rng.range(-1.0, 1.0)));
            if k < n {
                let mut next = vec![0.0; dims[k + 1].nx];
                p.dynamics(k, &z[..dims[k].nx], &z[dims[k].nx..], &mut next);
                x = next;
            }
            z_ref.push(z);
        }
        // rows strictly satisfied at the reference: g(z_ref) = -margin
        for k in 0..=n {
            let ng = dims[k].ng;
            let nx = dims[k].nx;
            let mut g = vec![0.0; ng];
            p.constraints(k, &z_ref[k][..nx], &z_ref[k][nx..], &mut g);
            for j in 0..ng {
                p.stages[k].cst[j] = g[j] + rng.range(0.1, 0.5);
            }
            // bounds around the reference (x_0 bounds are ignored by the solver anyway)
            for a in 0..dims[k].nz() {
                if (k > 0 || a >= nx) && rng.chance(o.bounds) {
                    let zr = z_ref[k][a];
                    match rng.int(0, 2) {
                        0 => p.stages[k].lb[a] = zr - rng.range(0.2, 1.5),
                        1 => p.stages[k].ub[a] = zr + rng.range(0.2, 1.5),
                        _ => {
                            p.stages[k].lb[a] = zr - rng.range(0.2, 1.5);
                            p.stages[k].ub[a] = zr + rng.range(0.2, 1.5);
                        }
                    }
                }
            }
        }
        p.z_ref = z_ref;
        p
    }

    /// Adds, at stage `k`, the hard pair `a^T z + 1 <= 0` and `1 - a^T z <= 0` (no point
    /// satisfies both; every point with `|a^T z| <= 1` violates them by 2 in total), and
    /// makes every other row hard and every variable unbounded, so that the least-violation
    /// problem is exactly the all-elastic problem with rows only.
    pub fn make_infeasible(&mut self, k: usize, seed: u64) {
        let mut rng = Rng::new(seed);
        for st in self.stages.iter_mut() {
            st.kind.iter_mut().for_each(|kd| *kd = RowKind::Hard);
            st.lb.fill(f64::NEG_INFINITY);
            st.ub.fill(f64::INFINITY);
        }
        let st = &mut self.stages[k];
        let nz = st.dims.nz();
        let a: Vec<f64> = (0..nz).map(|_| rng.range(-1.0, 1.0)).collect();
        let ng = st.dims.ng;
        let ng2 = ng + 2;
        let push_rows = |old: &Vec<f64>, extra: [&[f64]; 2]| -> Vec<f64> {
            // rebuild an ng x nz column-major matrix with two more rows
            let mut out = vec![0.0; ng2 * nz];
            for c in 0..nz {
                for r in 0..ng {
                    out[r + c * ng2] = old[r + c * ng];
                }
                out[ng + c * ng2] = extra[0][c];
                out[ng + 1 + c * ng2] = extra[1][c];
            }
            out
        };
        let neg: Vec<f64> = a.iter().map(|v| -v).collect();
        let zero = vec![0.0; nz];
        st.d = push_rows(&st.d, [&a, &neg]);
        st.e = push_rows(&st.e, [&zero, &zero]);
        st.h.extend([0.0, 0.0]);
        st.rsin.extend([0.0, 0.0]);
        st.ridx.extend([0, 0]);
        st.cst.extend([-1.0, -1.0]);
        st.kind.extend([RowKind::Hard, RowKind::Hard]);
        st.dims.ng = ng2;
    }

    fn st(&self, k: usize) -> &RandomStage {
        &self.stages[k]
    }
}

/// `z = [x; u]` element `a` without building a vector.
#[inline]
fn zat(x: &[f64], u: &[f64], a: usize) -> f64 {
    if a < x.len() { x[a] } else { u[a - x.len()] }
}

impl RandomProblem {
    /// The rows' Jacobian, entry `(j, a)` at `at(j, a)` (by columns or by rows).
    fn write_jacobian(&self, k: usize, x: &[f64], u: &[f64], at: impl Fn(usize, usize) -> usize, jac: &mut [f64]) {
        let s = self.st(k);
        let (nz, ng) = (s.dims.nz(), s.dims.ng);
        for j in 0..ng {
            let mut ez = 0.0;
            for a in 0..nz {
                ez += s.e[j + a * ng] * zat(x, u, a);
            }
            for a in 0..nz {
                jac[at(j, a)] = s.d[j + a * ng] + s.h[j] * ez * s.e[j + a * ng];
            }
            let r = s.ridx[j];
            jac[at(j, r)] += s.rsin[j] * zat(x, u, r).cos();
        }
    }
}

impl StageProblem for RandomProblem {
    fn horizon(&self) -> usize {
        self.stages.len() - 1
    }
    fn dims(&self, k: usize) -> StageDims {
        self.st(k).dims
    }
    fn initial_state(&self, x0: &mut [f64]) {
        x0.copy_from_slice(&self.x0);
    }
    fn cost(&self, k: usize, x: &[f64], u: &[f64]) -> f64 {
        let s = self.st(k);
        let nz = s.dims.nz();
        let mut c = 0.0;
        for i in 0..nz {
            let zi = zat(x, u, i);
            for j in 0..nz {
                c += 0.5 * zi * s.q[i + j * nz] * zat(x, u, j);
            }
            c += s.qlin[i] * zi + s.wsin[i] * zi.sin();
        }
        c
    }
    fn cost_gradient(&self, k: usize, x: &[f64], u: &[f64], g: &mut [f64]) {
        let s = self.st(k);
        let nz = s.dims.nz();
        for i in 0..nz {
            let mut v = s.qlin[i] + s.wsin[i] * zat(x, u, i).cos();
            for j in 0..nz {
                v += s.q[i + j * nz] * zat(x, u, j);
            }
            g[i] = v;
        }
    }
    fn cost_and_gradient(&self, k: usize, x: &[f64], u: &[f64], g: &mut [f64]) -> Option<f64> {
        self.fused.then(|| {
            self.cost_gradient(k, x, u, g);
            self.cost(k, x, u)
        })
    }
    fn dynamics(&self, k: usize, x: &[f64], u: &[f64], next: &mut [f64]) {
        let s = self.st(k);
        let (nz, nx1) = (s.dims.nz(), s.nx_next);
        for i in 0..nx1 {
            let (mut lin, mut arg) = (0.0, 0.0);
            for a in 0..nz {
                lin += s.a[i + a * nx1] * zat(x, u, a);
                arg += s.csin[i + a * nx1] * zat(x, u, a);
            }
            next[i] = lin + s.bsin[i] * arg.sin();
        }
    }
    fn dynamics_jacobian(&self, k: usize, x: &[f64], u: &[f64], jac: &mut [f64]) {
        let s = self.st(k);
        let (nz, nx1) = (s.dims.nz(), s.nx_next);
        for i in 0..nx1 {
            let mut arg = 0.0;
            for a in 0..nz {
                arg += s.csin[i + a * nx1] * zat(x, u, a);
            }
            let w = s.bsin[i] * arg.cos();
            for a in 0..nz {
                jac[i + a * nx1] = s.a[i + a * nx1] + w * s.csin[i + a * nx1];
            }
        }
    }
    fn constraints(&self, k: usize, x: &[f64], u: &[f64], g: &mut [f64]) {
        let s = self.st(k);
        let (nz, ng) = (s.dims.nz(), s.dims.ng);
        for j in 0..ng {
            let (mut lin, mut ez) = (0.0, 0.0);
            for a in 0..nz {
                lin += s.d[j + a * ng] * zat(x, u, a);
                ez += s.e[j + a * ng] * zat(x, u, a);
            }
            g[j] = lin + 0.5 * s.h[j] * ez * ez + s.rsin[j] * zat(x, u, s.ridx[j]).sin() - s.cst[j];
        }
    }
    fn constraints_jacobian(&self, k: usize, x: &[f64], u: &[f64], jac: &mut [f64]) {
        let ng = self.st(k).dims.ng;
        self.write_jacobian(k, x, u, |j, a| j + a * ng, jac);
    }
    fn constraints_jacobian_by_rows(&self, k: usize, x: &[f64], u: &[f64], rows: &mut [f64]) -> bool {
        let nz = self.st(k).dims.nz();
        self.fused && {
            self.write_jacobian(k, x, u, |j, a| j * nz + a, rows);
            true
        }
    }
    fn constraints_and_jacobian_by_rows(&self, k: usize, x: &[f64], u: &[f64], g: &mut [f64], rows: &mut [f64]) -> bool {
        self.fused && {
            self.constraints(k, x, u, g);
            self.constraints_jacobian_by_rows(k, x, u, rows)
        }
    }
    fn lagrangian_hessian(&self, k: usize, x: &[f64], u: &[f64], sigma: f64, pi: &[f64], lam: &[f64], h: &mut [f64]) {
        let s = self.st(k);
        let (nz, ng, nx1) = (s.dims.nz(), s.dims.ng, s.nx_next);
        for i in 0..nz * nz {
            h[i] = sigma * s.q[i];
        }
        for a in 0..nz {
            h[a + a * nz] -= sigma * s.wsin[a] * zat(x, u, a).sin();
        }
        for i in 0..pi.len().min(nx1) {
            let mut arg = 0.0;
            for a in 0..nz {
                arg += s.csin[i + a * nx1] * zat(x, u, a);
            }
            let w = -pi[i] * s.bsin[i] * arg.sin();
            for b in 0..nz {
                for a in 0..nz {
                    h[a + b * nz] += w * s.csin[i + a * nx1] * s.csin[i + b * nx1];
                }
            }
        }
        for j in 0..ng {
            for b in 0..nz {
                for a in 0..nz {
                    h[a + b * nz] += lam[j] * s.h[j] * s.e[j + a * ng] * s.e[j + b * ng];
                }
            }
            let r = s.ridx[j];
            h[r + r * nz] -= lam[j] * s.rsin[j] * zat(x, u, r).sin();
        }
    }
    fn bounds(&self, k: usize, xlb: &mut [f64], xub: &mut [f64], ulb: &mut [f64], uub: &mut [f64]) {
        let s = self.st(k);
        let nx = s.dims.nx;
        xlb.copy_from_slice(&s.lb[..nx]);
        xub.copy_from_slice(&s.ub[..nx]);
        ulb.copy_from_slice(&s.lb[nx..]);
        uub.copy_from_slice(&s.ub[nx..]);
    }
    fn row_kind(&self, k: usize, i: usize) -> RowKind {
        self.st(k).kind[i]
    }
}
