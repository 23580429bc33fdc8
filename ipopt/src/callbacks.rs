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
