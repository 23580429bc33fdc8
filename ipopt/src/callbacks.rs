//! The IPOPT callbacks. `user_data` points to a [`Ctx`] that lives on the stack of
//! `IpoptSolve`'s caller. Every callback catches panics: a panic is recorded in
//! [`Ctx::failure`], the callback returns false, and the intermediate callback then asks
//! IPOPT to stop, so no unwinding ever crosses the C boundary.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::slice;

use stageipm::StageProblem;

use crate::ffi::{Bool, Index, Number, UserDataPtr};
use crate::layout::Layout;

/// What the callbacks need; borrowed for one `IpoptSolve`.
pub(crate) struct Ctx<'a> {
    pub problem: &'a dyn StageProblem,
    pub layout: &'a Layout,
    pub x0: &'a [f64],
    pub scratch: &'a mut Scratch,
    /// last iteration count reported by IPOPT
    pub iterations: usize,
    /// first panic message from a problem callback
    pub failure: Option<String>,
}

/// Per-stage buffers, sized for the largest stage.
pub(crate) struct Scratch {
    grad: Vec<f64>,
    vals: Vec<f64>,
    jac: Vec<f64>,
    hess: Vec<f64>,
}

impl Scratch {
    pub fn new(l: &Layout) -> Scratch {
        let big = l.max_nz * l.max_nx.max(l.max_ng);
        Scratch {
            grad: vec![0.0; l.max_nz],
            vals: vec![0.0; l.max_nx.max(l.max_ng)],
            jac: vec![0.0; big],
            hess: vec![0.0; l.max_nz * l.max_nz],
        }
    }
}

/// Runs `f` on the context, turning a panic into `false` and a recorded message.
unsafe fn guarded(ud: UserDataPtr, f: impl FnOnce(&mut Ctx) -> bool) -> Bool {
    if ud.is_null() {
        return 0;
    }
    let ctx = ud as *mut Ctx;
    if (*ctx).failure.is_some() {
        return 0;
    }
    match catch_unwind(AssertUnwindSafe(|| f(&mut *ctx))) {
        Ok(ok) => ok as Bool,
        Err(e) => {
            let msg = e
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| e.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic payload".into());
            (*ctx).failure = Some(format!("a StageProblem callback panicked: {msg}"));
            0
        }
    }
}

unsafe fn input<'a>(p: *const Number, n: usize) -> &'a [f64] {
    if n == 0 || p.is_null() {
        &[]
    } else {
        slice::from_raw_parts(p, n)
    }
}

unsafe fn output<'a>(p: *mut Number, n: usize) -> &'a mut [f64] {
    if n == 0 || p.is_null() {
        &mut []
    } else {
        slice::from_raw_parts_mut(p, n)
    }
}

pub(crate) unsafe extern "C" fn eval_f(
    n: Index,
    x: *mut Number,
    _new_x: Bool,
    obj: *mut Number,
    ud: UserDataPtr,
) -> Bool {
    guarded(ud, |c| {
        let v = input(x, n as usize);
        let l = c.layout;
        let mut f = 0.0;
        for k in 0..=l.horizon {
            let (xk, uk) = l.stage(k, v, c.x0);
            f += c.problem.cost(k, xk, uk);
        }
        for s in l.soft.iter().flatten().flatten() {
            let t = v[s.var];
            f += s.l1 * t + 0.5 * s.l2 * t * t;
        }
        *obj = f;
        f.is_finite()
    })
}

pub(crate) unsafe extern "C" fn eval_grad_f(
    n: Index,
    x: *mut Number,
    _new_x: Bool,
    grad: *mut Number,
    ud: UserDataPtr,
) -> Bool {
    guarded(ud, |c| {
        let v = input(x, n as usize);
        let out = output(grad, n as usize);
        let l = c.layout;
        for k in 0..=l.horizon {
            let (xk, uk) = l.stage(k, v, c.x0);
            let nz = l.dims[k].nz();
            let g = &mut c.scratch.grad[..nz];
            c.problem.cost_gradient(k, xk, uk, g);
            for col in l.first_col(k)..nz {
                out[l.var(k, col)] = g[col];
            }
        }
        for s in l.soft.iter().flatten().flatten() {
            out[s.var] = s.l1 + s.l2 * v[s.var];
        }
        out.iter().all(|g| g.is_finite())
    })
}

pub(crate) unsafe extern "C" fn eval_g(
    n: Index,
    x: *mut Number,
    _new_x: Bool,
    m: Index,
    g: *mut Number,
    ud: UserDataPtr,
) -> Bool {
    guarded(ud, |c| {
        let v = input(x, n as usize);
        let out = output(g, m as usize);
        let l = c.layout;
        for k in 0..l.horizon {
            let (xk, uk) = l.stage(k, v, c.x0);
            let nxn = l.dims[k + 1].nx;
            let f = &mut c.scratch.vals[..nxn];
            c.problem.dynamics(k, xk, uk, f);
            let xn = &v[l.x_off[k + 1]..l.x_off[k + 1] + nxn];
            for r in 0..nxn {
                out[l.dyn_row[k] + r] = f[r] - xn[r];
            }
        }
        for k in 0..=l.horizon {
            let (xk, uk) = l.stage(k, v, c.x0);
            let ng = l.dims[k].ng;
            let gk = &mut c.scratch.vals[..ng];
            c.problem.constraints(k, xk, uk, gk);
            for i in 0..ng {
                let t = l.soft[k][i].map_or(0.0, |s| v[s.var]);
                out[l.g_row[k] + i] = gk[i] - t;
            }
        }
        out.iter().all(|g| g.is_finite())
    })
}

pub(crate) unsafe extern "C" fn eval_jac_g(
    n: Index,
    x: *mut Number,
    _new_x: Bool,
    _m: Index,
    nele: Index,
    i_row: *mut Index,
    j_col: *mut Index,
    values: *mut Number,
    ud: UserDataPtr,
) -> Bool {
    guarded(ud, |c| {
        let l = c.layout;
        if nele as usize != l.jac_rows.len() {
            return false;
        }
        if values.is_null() {
            if i_row.is_null() || j_col.is_null() {
                return false;
            }
            slice::from_raw_parts_mut(i_row, nele as usize).copy_from_slice(&l.jac_rows);
            slice::from_raw_parts_mut(j_col, nele as usize).copy_from_slice(&l.jac_cols);
            return true;
        }
        let v = input(x, n as usize);
        let out = output(values, nele as usize);
        let mut e = 0;
        for k in 0..l.horizon {
            let (xk, uk) = l.stage(k, v, c.x0);
            let nxn = l.dims[k + 1].nx;
            let nz = l.dims[k].nz();
            let jac = &mut c.scratch.jac[..nxn * nz];
            c.problem.dynamics_jacobian(k, xk, uk, jac);
            let from = l.first_col(k) * nxn;
            out[e..e + jac.len() - from].copy_from_slice(&jac[from..]);
            e += jac.len() - from;
            out[e..e + nxn].fill(-1.0);
            e += nxn;
        }
        for k in 0..=l.horizon {
            let (xk, uk) = l.stage(k, v, c.x0);
            let ng = l.dims[k].ng;
            let nz = l.dims[k].nz();
            let jac = &mut c.scratch.jac[..ng * nz];
            c.problem.constraints_jacobian(k, xk, uk, jac);
            let from = l.first_col(k) * ng;
            out[e..e + jac.len() - from].copy_from_slice(&jac[from..]);
            e += jac.len() - from;
            for _ in l.soft[k].iter().flatten() {
                out[e] = -1.0;
                e += 1;
            }
        }
        debug_assert_eq!(e, out.len());
        out.iter().all(|g| g.is_finite())
    })
}

pub(crate) unsafe extern "C" fn eval_h(
    n: Index,
    x: *mut Number,
    _new_x: Bool,
    obj_factor: Number,
    m: Index,
    lambda: *mut Number,
    _new_lambda: Bool,
    nele: Index,
    i_row: *mut Index,
    j_col: *mut Index,
    values: *mut Number,
    ud: UserDataPtr,
) -> Bool {
    guarded(ud, |c| {
        let l = c.layout;
        if nele as usize != l.hess_rows.len() {
            return false;
        }
        if values.is_null() {
            if i_row.is_null() || j_col.is_null() {
                return false;
            }
            slice::from_raw_parts_mut(i_row, nele as usize).copy_from_slice(&l.hess_rows);
            slice::from_raw_parts_mut(j_col, nele as usize).copy_from_slice(&l.hess_cols);
            return true;
        }
        let v = input(x, n as usize);
        let mult = input(lambda, m as usize);
        let out = output(values, nele as usize);
        let mut e = 0;
        for k in 0..=l.horizon {
            let (xk, uk) = l.stage(k, v, c.x0);
            let d = l.dims[k];
            let nz = d.nz();
            // IPOPT's multiplier of (f_k - x_{k+1}) is our pi_{k+1}; of g_k - t our lambda_k.
            let pi_next: &[f64] = if k < l.horizon {
                &mult[l.dyn_row[k]..l.dyn_row[k] + l.dims[k + 1].nx]
            } else {
                &[]
            };
            let lam = &mult[l.g_row[k]..l.g_row[k] + d.ng];
            let h = &mut c.scratch.hess[..nz * nz];
            c.problem.lagrangian_hessian(k, xk, uk, obj_factor, pi_next, lam, h);
            for col in l.first_col(k)..nz {
                for r in col..nz {
                    out[e] = 0.5 * (h[col * nz + r] + h[r * nz + col]);
                    e += 1;
                }
            }
        }
        for s in l.soft.iter().flatten().flatten() {
            out[e] = obj_factor * s.l2;
            e += 1;
        }
        debug_assert_eq!(e, out.len());
        out.iter().all(|g| g.is_finite())
    })
}

/// Records the iteration count; stops IPOPT once a callback has panicked.
pub(crate) unsafe extern "C" fn intermediate(
    _alg_mod: Index,
    iter_count: Index,
    _obj: Number,
    _inf_pr: Number,
    _inf_du: Number,
    _mu: Number,
    _d_norm: Number,
    _reg: Number,
    _alpha_du: Number,
    _alpha_pr: Number,
    _ls: Index,
    ud: UserDataPtr,
) -> Bool {
    if ud.is_null() {
        return 0;
    }
    let ctx = &mut *(ud as *mut Ctx);
    ctx.iterations = iter_count.max(0) as usize;
    ctx.failure.is_none() as Bool
}

/// Checks the callbacks as IPOPT sees them: gradient, Jacobian and Hessian of the assembled
/// NLP against central differences of the assembled values, on a nonlinear problem with
/// stage-varying sizes and soft rows (derivatives of the problem itself come from
/// hyper-dual numbers, so they are exact).
#[cfg(test)]
mod tests {
    use super::*;
    use stageipm::{RowKind, StageDims};
    use std::ops::{Add, Mul, Sub};

    /// `a + b e1 + c e2 + d e1 e2` with `e1^2 = e2^2 = 0`: `d` carries a second derivative.
    #[derive(Clone, Copy, Debug)]
    struct H(f64, f64, f64, f64);
    impl Add for H {
        type Output = H;
        fn add(self, o: H) -> H {
            H(self.0 + o.0, self.1 + o.1, self.2 + o.2, self.3 + o.3)
        }
    }
    impl Sub for H {
        type Output = H;
        fn sub(self, o: H) -> H {
            H(self.0 - o.0, self.1 - o.1, self.2 - o.2, self.3 - o.3)
        }
    }
    impl Mul for H {
        type Output = H;
        fn mul(self, o: H) -> H {
            H(
                self.0 * o.0,
                self.0 * o.1 + self.1 * o.0,
                self.0 * o.2 + self.2 * o.0,
                self.0 * o.3 + self.1 * o.2 + self.2 * o.1 + self.3 * o.0,
            )
        }
    }
    impl H {
        fn c(v: f64) -> H {
            H(v, 0.0, 0.0, 0.0)
        }
        fn sin(self) -> H {
            let (s, c) = self.0.sin_cos();
            H(s, c * self.1, c * self.2, c * self.3 - s * self.1 * self.2)
        }
    }

    /// Stage sizes vary (nx 2 -> 3 -> 2); the dynamics and rows are nonlinear.
    struct Wobbly;
    const DIMS: [StageDims; 3] = [
        StageDims { nx: 2, nu: 1, ng: 2 },
        StageDims { nx: 3, nu: 2, ng: 2 },
        StageDims { nx: 2, nu: 0, ng: 1 },
    ];

    impl Wobbly {
        fn cost_h(&self, k: usize, z: &[H]) -> H {
            let mut c = H::c(0.0);
            for (i, zi) in z.iter().enumerate() {
                c = c + H::c(0.5 + i as f64 + k as f64) * *zi * *zi;
            }
            c + z[0] * z[z.len() - 1] * z[1] + z[1].sin()
        }
        fn dyn_h(&self, k: usize, z: &[H]) -> Vec<H> {
            if k == 0 {
                vec![z[0] + z[1] * z[2], (z[0] * z[2]).sin(), z[1] - z[2] * z[2]]
            } else {
                vec![z[0] * z[3] + z[2].sin(), z[1] + z[4] * z[4] * z[0]]
            }
        }
        fn rows_h(&self, k: usize, z: &[H]) -> Vec<H> {
            match k {
                0 => vec![z[0] * z[0] + z[1] - H::c(3.0), z[2] * z[2] * z[0] - H::c(1.0)],
                1 => vec![z[0] * z[4] - z[2].sin(), z[1] * z[1] + z[3] - H::c(0.5)],
                _ => vec![z[0] * z[1] * z[1] - H::c(2.0)],
            }
        }
        fn z(x: &[f64], u: &[f64]) -> Vec<f64> {
            x.iter().chain(u).copied().collect()
        }
        /// Value, gradient (seed e1 = i) and Hessian (seeds i, j) of a scalar function.
        fn derivs(z: &[f64], f: impl Fn(&[H]) -> H) -> (f64, Vec<f64>, Vec<f64>) {
            let n = z.len();
            let mut grad = vec![0.0; n];
            let mut hess = vec![0.0; n * n];
            let mut val = 0.0;
            for i in 0..n {
                for j in 0..n {
                    let zz: Vec<H> = (0..n)
                        .map(|m| H(z[m], (m == i) as u8 as f64, (m == j) as u8 as f64, 0.0))
                        .collect();
                    let r = f(&zz);
                    val = r.0;
                    grad[i] = r.1;
                    hess[j * n + i] = r.3;
                }
            }
            (val, grad, hess)
        }
        fn component(f: impl Fn(&[H]) -> Vec<H>, i: usize) -> impl Fn(&[H]) -> H {
            move |z| f(z)[i]
        }
        fn jac(z: &[f64], rows: usize, f: impl Fn(&[H]) -> Vec<H> + Copy, jac: &mut [f64]) {
            for r in 0..rows {
                let (_, g, _) = Self::derivs(z, Self::component(f, r));
                for c in 0..z.len() {
                    jac[c * rows + r] = g[c];
                }
            }
        }
    }

    impl StageProblem for Wobbly {
        fn horizon(&self) -> usize {
            2
        }
        fn dims(&self, k: usize) -> StageDims {
            DIMS[k]
        }
        fn initial_state(&self, x0: &mut [f64]) {
            x0.copy_from_slice(&[0.3, -0.7]);
        }
        fn cost(&self, k: usize, x: &[f64], u: &[f64]) -> f64 {
            Self::derivs(&Self::z(x, u), |z| self.cost_h(k, z)).0
        }
        fn cost_gradient(&self, k: usize, x: &[f64], u: &[f64], grad: &mut [f64]) {
            grad.copy_from_slice(&Self::derivs(&Self::z(x, u), |z| self.cost_h(k, z)).1)
        }
        fn dynamics(&self, k: usize, x: &[f64], u: &[f64], next: &mut [f64]) {
            let z: Vec<H> = Self::z(x, u).into_iter().map(H::c).collect();
            for (o, v) in next.iter_mut().zip(self.dyn_h(k, &z)) {
                *o = v.0;
            }
        }
        fn dynamics_jacobian(&self, k: usize, x: &[f64], u: &[f64], jac: &mut [f64]) {
            Self::jac(&Self::z(x, u), DIMS[k + 1].nx, |z: &[H]| self.dyn_h(k, z), jac)
        }
        fn constraints(&self, k: usize, x: &[f64], u: &[f64], g: &mut [f64]) {
            let z: Vec<H> = Self::z(x, u).into_iter().map(H::c).collect();
            for (o, v) in g.iter_mut().zip(self.rows_h(k, &z)) {
                *o = v.0;
            }
        }
        fn constraints_jacobian(&self, k: usize, x: &[f64], u: &[f64], jac: &mut [f64]) {
            Self::jac(&Self::z(x, u), DIMS[k].ng, |z: &[H]| self.rows_h(k, z), jac)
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
            let lag = |z: &[H]| {
                let mut l = H::c(sigma) * self.cost_h(k, z);
                if k < 2 {
                    for (p, f) in pi_next.iter().zip(self.dyn_h(k, z)) {
                        l = l + H::c(*p) * f;
                    }
                }
                for (m, g) in lambda.iter().zip(self.rows_h(k, z)) {
                    l = l + H::c(*m) * g;
                }
                l
            };
            hess.copy_from_slice(&Self::derivs(&Self::z(x, u), lag).2)
        }
        fn row_kind(&self, k: usize, i: usize) -> RowKind {
            match (k, i) {
                (1, 1) => RowKind::Soft { l1: 2.0, l2: 0.5 },
                (2, 0) => RowKind::Soft { l1: 1.0, l2: 0.0 },
                _ => RowKind::Hard,
            }
        }
    }

    #[test]
    fn assembled_derivatives_match_finite_differences() {
        let p = Wobbly;
        let l = Layout::new(&p).unwrap();
        // u_0 (1) + x_1, u_1 (5) + x_2 (2) + two elastic variables
        assert_eq!((l.n_vars, l.n_cons), (10, 3 + 2 + 5));
        let mut scratch = Scratch::new(&l);
        let x0 = [0.3, -0.7];
        let mut ctx = Ctx { problem: &p, layout: &l, x0: &x0, scratch: &mut scratch, iterations: 0, failure: None };
        let ud = &mut ctx as *mut Ctx as UserDataPtr;
        let (n, m) = (l.n_vars, l.n_cons);
        let nj = l.jac_rows.len();
        let nh = l.hess_rows.len();
        let v0: Vec<f64> = (0..n).map(|i| 0.4 + 0.37 * ((i * 7 % 5) as f64) - 0.3 * (i as f64).sin()).collect();
        let lam: Vec<f64> = (0..m).map(|i| 1.3 - 0.45 * i as f64).collect();
        let sigma = 0.7;
        let f = |v: &[f64]| {
            let mut v = v.to_vec();
            let mut o = 0.0;
            assert_eq!(unsafe { eval_f(n as i32, v.as_mut_ptr(), 1, &mut o, ud) }, 1);
            o
        };
        let grad = |v: &[f64]| {
            let mut v = v.to_vec();
            let mut g = vec![0.0; n];
            assert_eq!(unsafe { eval_grad_f(n as i32, v.as_mut_ptr(), 1, g.as_mut_ptr(), ud) }, 1);
            g
        };
        let cons = |v: &[f64]| {
            let mut v = v.to_vec();
            let mut g = vec![0.0; m];
            assert_eq!(unsafe { eval_g(n as i32, v.as_mut_ptr(), 1, m as i32, g.as_mut_ptr(), ud) }, 1);
            g
        };
        let (mut jr, mut jc) = (vec![0; nj], vec![0; nj]);
        let nul = std::ptr::null_mut();
        let ok = unsafe { eval_jac_g(n as i32, nul, 1, m as i32, nj as i32, jr.as_mut_ptr(), jc.as_mut_ptr(), nul, ud) };
        assert_eq!(ok, 1);
        let jac = |v: &[f64]| {
            let mut v = v.to_vec();
            let mut vals = vec![0.0; nj];
            let ok =
                unsafe { eval_jac_g(n as i32, v.as_mut_ptr(), 1, m as i32, nj as i32, nul as _, nul as _, vals.as_mut_ptr(), ud) };
            assert_eq!(ok, 1);
            let mut dense = vec![0.0; m * n];
            for e in 0..nj {
                dense[jr[e] as usize * n + jc[e] as usize] += vals[e];
            }
            dense
        };
        let (mut hr, mut hc) = (vec![0; nh], vec![0; nh]);
        let ok = unsafe {
            eval_h(n as i32, nul, 1, sigma, m as i32, nul, 1, nh as i32, hr.as_mut_ptr(), hc.as_mut_ptr(), nul, ud)
        };
        assert_eq!(ok, 1);
        assert!(hr.iter().zip(&hc).all(|(r, c)| r >= c), "Hessian entries must be in the lower triangle");
        let mut hv = vec![0.0; nh];
        let mut lam_m = lam.clone();
        let mut v_m = v0.clone();
        let ok = unsafe {
            eval_h(n as i32, v_m.as_mut_ptr(), 1, sigma, m as i32, lam_m.as_mut_ptr(), 1, nh as i32, nul as _, nul as _, hv.as_mut_ptr(), ud)
        };
        assert_eq!(ok, 1);
        let mut hess = vec![0.0; n * n];
        for e in 0..nh {
            let (r, c) = (hr[e] as usize, hc[e] as usize);
            hess[r * n + c] += hv[e];
            if r != c {
                hess[c * n + r] += hv[e];
            }
        }
        // grad of the IPOPT Lagrangian sigma f + lam^T c
        let lag_grad = |v: &[f64]| {
            let (g, j) = (grad(v), jac(v));
            (0..n).map(|i| sigma * g[i] + (0..m).map(|r| lam[r] * j[r * n + i]).sum::<f64>()).collect::<Vec<f64>>()
        };
        let h = 1e-6;
        let (g0, j0) = (grad(&v0), jac(&v0));
        for i in 0..n {
            let (mut vp, mut vm) = (v0.clone(), v0.clone());
            vp[i] += h;
            vm[i] -= h;
            let fd = (f(&vp) - f(&vm)) / (2.0 * h);
            assert!((fd - g0[i]).abs() < 1e-6 * (1.0 + fd.abs()), "grad[{i}]: {} vs fd {fd}", g0[i]);
            let (cp, cm) = (cons(&vp), cons(&vm));
            for r in 0..m {
                let fd = (cp[r] - cm[r]) / (2.0 * h);
                assert!((fd - j0[r * n + i]).abs() < 1e-6 * (1.0 + fd.abs()), "jac[{r},{i}]: {} vs fd {fd}", j0[r * n + i]);
            }
            let (lp, lm) = (lag_grad(&vp), lag_grad(&vm));
            for r in 0..n {
                let fd = (lp[r] - lm[r]) / (2.0 * h);
                assert!((fd - hess[r * n + i]).abs() < 1e-5 * (1.0 + fd.abs()), "hess[{r},{i}]: {} vs fd {fd}", hess[r * n + i]);
            }
        }
        // (stage 0's first row depends on x_0 only: a constant row with zero u_0 entries)
        assert!(ctx_failure_free(ud));
    }

    fn ctx_failure_free(ud: UserDataPtr) -> bool {
        unsafe { (*(ud as *mut Ctx)).failure.is_none() }
    }

    #[test]
    fn solves_the_nonlinear_problem_with_varying_stage_sizes() {
        let r = crate::solve(&Wobbly, None, None, &crate::IpoptOptions::default()).unwrap();
        assert!(r.status.is_success(), "{:?}", r.status);
        assert_eq!(r.x.iter().map(|x| x.len()).collect::<Vec<_>>(), vec![2, 3, 2]);
        assert_eq!(r.u.iter().map(|u| u.len()).collect::<Vec<_>>(), vec![1, 2]);
        assert_eq!(r.pi.iter().map(|p| p.len()).collect::<Vec<_>>(), vec![0, 3, 2]);
    }
}
