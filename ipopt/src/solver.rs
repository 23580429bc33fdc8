//! The prepared solver: one IPOPT problem handle reused across solves.

use std::ffi::CString;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr;
use std::sync::Mutex;
use std::time::Instant;

use stageipm::StageProblem;

use crate::callbacks::{self, Ctx, Scratch};
use crate::ffi;
use crate::layout::Layout;
use crate::options::{IpoptOptions, IpoptStatus, OptionValue};

/// IPOPT's "infinite" bound (its `nlp_*_bound_inf` default is 1e19).
const INF: f64 = 1e20;

/// IPOPT with MUMPS is not safe to run concurrently (test harnesses run tests in parallel
/// threads), so every `IpoptSolve` holds this lock.
static IPOPT_LOCK: Mutex<()> = Mutex::new(());

/// A solution in the stage layout of [`StageProblem`].
#[derive(Clone, Debug)]
pub struct IpoptResult {
    /// How IPOPT ended the solve (its return status).
    pub status: IpoptStatus,
    /// Final NLP objective: `sum_k l_k` plus the soft-row penalties `l1 t + l2/2 t^2`.
    pub objective: f64,
    /// States `x_0..=x_N` (`x[0]` is the problem's initial state).
    pub x: Vec<Vec<f64>>,
    /// Controls `u_0..u_{N-1}`.
    pub u: Vec<Vec<f64>>,
    /// Dynamics multipliers: `pi[k]` multiplies `f_{k-1} - x_k` (k = 1..=N); `pi[0]` is empty.
    pub pi: Vec<Vec<f64>>,
    /// Row multipliers `lambda[k]` (k = 0..=N), `>= 0` at a KKT point.
    pub lambda: Vec<Vec<f64>>,
    /// Elastic variables `t` per stage and row (0 for hard rows).
    pub slack: Vec<Vec<f64>>,
    /// Net bound multipliers of `x_k` (upper minus lower), so that stationarity reads
    /// `grad_x L + x_bound_mult[k] = 0`; zeros for `x_0`.
    pub x_bound_mult: Vec<Vec<f64>>,
    /// Net bound multipliers of `u_k` (upper minus lower).
    pub u_bound_mult: Vec<Vec<f64>>,
    /// IPOPT iterations (from the intermediate callback; includes restoration iterations).
    pub iterations: usize,
    /// Wall time of the `IpoptSolve` call in seconds (includes IPOPT's per-solve setup,
    /// e.g. MUMPS' symbolic analysis, but not building this crate's NLP description).
    pub solve_time: f64,
}

/// A primal-dual point in IPOPT's vectors.
#[derive(Clone)]
struct Point {
    v: Vec<f64>,
    mult_g: Vec<f64>,
    zl: Vec<f64>,
    zu: Vec<f64>,
}

/// The primal-dual point of the previous solve, for warm starts, with its layout and row ids
/// ([`StageProblem::row_id`]): a warm start after the row set changed gives each row the
/// multiplier of the stored row with its id, as `stageipm` does.
struct Previous {
    point: Point,
    layout: Layout,
    ids: Vec<Vec<u64>>,
}

impl Previous {
    /// The stored point in layout `l` with row ids `ids`: states, controls, their bound
    /// multipliers and the dynamics multipliers as stored; each stage row's multiplier (and a
    /// soft row's elastic variable with its bound multipliers) from the stored row of that stage
    /// with the same id, zero for a new row. `None` when the states' or controls' shapes differ.
    fn carried_to(&self, l: &Layout, ids: &[Vec<u64>]) -> Option<Point> {
        let (p, old) = (&self.layout, &self.point);
        let same_stages = p.horizon == l.horizon && p.dims.iter().zip(&l.dims).all(|(a, b)| a.nx == b.nx && a.nu == b.nu);
        if !same_stages {
            return None;
        }
        if p == l && self.ids == ids {
            return Some(old.clone());
        }
        // states and controls come first in both layouts, then the elastic variables; the
        // dynamics rows come first among the constraints
        let n_xu = l.u_off[l.horizon] + l.dims[l.horizon].nu;
        let mut v = vec![0.0; l.n_vars];
        let (mut zl, mut zu) = (vec![0.0; l.n_vars], vec![0.0; l.n_vars]);
        v[..n_xu].copy_from_slice(&old.v[..n_xu]);
        zl[..n_xu].copy_from_slice(&old.zl[..n_xu]);
        zu[..n_xu].copy_from_slice(&old.zu[..n_xu]);
        let mut mult_g = vec![0.0; l.n_cons];
        let n_dyn = l.g_row[0];
        mult_g[..n_dyn].copy_from_slice(&old.mult_g[..n_dyn]);
        for k in 0..=l.horizon {
            for (i, id) in ids[k].iter().enumerate() {
                let Some(j) = self.ids[k].iter().position(|o| o == id) else { continue };
                mult_g[l.g_row[k] + i] = old.mult_g[p.g_row[k] + j];
                if let (Some(new), Some(was)) = (l.soft[k][i], p.soft[k][j]) {
                    (v[new.var], zl[new.var], zu[new.var]) = (old.v[was.var], old.zl[was.var], old.zu[was.var]);
                }
            }
        }
        Some(Point { v, mult_g, zl, zu })
    }
}

/// Every stage's row ids.
fn row_ids(p: &dyn StageProblem, l: &Layout) -> Vec<Vec<u64>> {
    (0..=l.horizon).map(|k| (0..l.dims[k].ng).map(|i| p.row_id(k, i)).collect()).collect()
}

/// Owns the C handle.
struct Handle(ffi::IpoptProblem);

impl Drop for Handle {
    fn drop(&mut self) {
        // The handle owns IPOPT's application and with it the MUMPS instance, which is
        // terminated here: that must not overlap a solve in another thread (seen as
        // "Instance Error 1 in DMUMPS_F77" + MPI_ABORT with parallel tests).
        let _guard = IPOPT_LOCK.lock().unwrap_or_else(|e| e.into_inner());
        // SAFETY: created by CreateIpoptProblem and freed exactly once.
        unsafe { ffi::FreeIpoptProblem(self.0) }
    }
}

/// A reusable IPOPT setup for a stage problem shape: the NLP description and the IPOPT
/// problem handle are made once and kept while shapes, row kinds and bounds stay the same
/// (they are rebuilt automatically when they change). Note that IPOPT itself still redoes
/// its own per-solve setup (structure checks, MUMPS analysis) in every `IpoptSolve`.
pub struct IpoptSolver {
    opts: IpoptOptions,
    layout: Layout,
    xl: Vec<f64>,
    xu: Vec<f64>,
    handle: Option<Handle>,
    scratch: Scratch,
    prev: Option<Previous>,
}

impl IpoptSolver {
    /// Reads the problem's shapes and bounds and creates the IPOPT problem with `opts`.
    pub fn new<P: StageProblem>(problem: &P, opts: &IpoptOptions) -> Result<IpoptSolver, String> {
        let layout = Layout::new(problem)?;
        let (xl, xu) = read_bounds(problem, &layout)?;
        let handle = create(&layout, &xl, &xu, opts)?;
        Ok(IpoptSolver {
            opts: opts.clone(),
            scratch: Scratch::new(&layout),
            layout,
            xl,
            xu,
            handle: Some(handle),
            prev: None,
        })
    }

    /// The options in use.
    pub fn options(&self) -> &IpoptOptions {
        &self.opts
    }

    /// Replaces the options (the IPOPT handle is recreated on the next solve).
    pub fn set_options(&mut self, opts: &IpoptOptions) {
        self.opts = opts.clone();
        self.handle = None;
    }

    /// Solves `problem`. Start: `start_u` (N controls) and `start_x` (N+1 states, `x_0`
    /// entry ignored) when given; missing controls are 0 (projected into their bounds),
    /// missing states are rolled out through the dynamics from `x_0`. With
    /// `warm_start` and a previous solve with the same states and controls, the multipliers
    /// (and, when neither start is given, the primal point) of that solve are used, each row's
    /// from the stored row with the same [`StageProblem::row_id`] (zero for a new row).
    pub fn solve<P: StageProblem>(
        &mut self,
        problem: &P,
        start_u: Option<&[Vec<f64>]>,
        start_x: Option<&[Vec<f64>]>,
    ) -> Result<IpoptResult, String> {
        self.refresh(problem)?;
        let l = &self.layout;
        let x0 = initial_state(problem, l)?;
        let ids = row_ids(problem, l);
        let warm = if self.opts.warm_start { self.prev.as_ref().and_then(|p| p.carried_to(l, &ids)) } else { None };
        let warm_start = warm.is_some();
        let Point { mut v, mut mult_g, mut zl, mut zu } = match warm {
            Some(w) if start_u.is_none() && start_x.is_none() => w,
            Some(w) => Point { v: start_point(problem, l, &self.xl, &self.xu, &x0, start_u, start_x)?, ..w },
            None => Point {
                v: start_point(problem, l, &self.xl, &self.xu, &x0, start_u, start_x)?,
                mult_g: vec![0.0; l.n_cons],
                zl: vec![0.0; l.n_vars],
                zu: vec![0.0; l.n_vars],
            },
        };
        let handle = match &self.handle {
            Some(h) => h.0,
            None => {
                self.handle = Some(create(l, &self.xl, &self.xu, &self.opts)?);
                self.handle.as_ref().map(|h| h.0).unwrap_or(ptr::null_mut())
            }
        };
        set_str(handle, "warm_start_init_point", if warm_start { "yes" } else { "no" })?;

        let mut g = vec![0.0; l.n_cons];
        let mut obj = 0.0;
        let mut ctx = Ctx {
            problem,
            layout: l,
            x0: &x0,
            scratch: &mut self.scratch,
            iterations: 0,
            failure: None,
        };
        let guard = IPOPT_LOCK.lock().unwrap_or_else(|e| e.into_inner());
        let t0 = Instant::now();
        // SAFETY: all arrays have the sizes given to CreateIpoptProblem; `ctx` outlives the call
        // and is only touched through `user_data` by the callbacks during it.
        let code = unsafe {
            ffi::IpoptSolve(
                handle,
                v.as_mut_ptr(),
                g.as_mut_ptr(),
                &mut obj,
                mult_g.as_mut_ptr(),
                zl.as_mut_ptr(),
                zu.as_mut_ptr(),
                &mut ctx as *mut Ctx as ffi::UserDataPtr,
            )
        };
        let solve_time = t0.elapsed().as_secs_f64();
        drop(guard);
        let Ctx { iterations, failure, .. } = ctx;
        if let Some(msg) = failure {
            self.prev = None;
            return Err(msg);
        }
        let r = extract(l, &x0, &v, &mult_g, &zl, &zu, IpoptStatus::from_code(code), obj, iterations, solve_time);
        self.prev = Some(Previous { point: Point { v, mult_g, zl, zu }, layout: l.clone(), ids });
        Ok(r)
    }

    /// Re-reads shapes and bounds; rebuilds the handle if they changed.
    fn refresh(&mut self, problem: &dyn StageProblem) -> Result<(), String> {
        let layout = Layout::new(problem)?;
        let (xl, xu) = read_bounds(problem, &layout)?;
        if layout != self.layout || xl != self.xl || xu != self.xu {
            // (a stored point keeps its own layout: `Previous::carried_to` maps it)
            self.scratch = Scratch::new(&layout);
            self.layout = layout;
            self.xl = xl;
            self.xu = xu;
            self.handle = None;
        }
        Ok(())
    }
}

/// One-shot solve; see [`IpoptSolver::solve`] for the starting point.
pub fn solve<P: StageProblem>(
    problem: &P,
    start_u: Option<&[Vec<f64>]>,
    start_x: Option<&[Vec<f64>]>,
    opts: &IpoptOptions,
) -> Result<IpoptResult, String> {
    IpoptSolver::new(problem, opts)?.solve(problem, start_u, start_x)
}

fn set_str(h: ffi::IpoptProblem, key: &str, val: &str) -> Result<(), String> {
    let (k, v) = (cstring(key)?, cstring(val)?);
    // SAFETY: IPOPT copies both strings.
    let ok = unsafe { ffi::AddIpoptStrOption(h, k.as_ptr() as *mut _, v.as_ptr() as *mut _) };
    if ok != 0 {
        Ok(())
    } else {
        Err(format!("IPOPT rejected option {key} = {val}"))
    }
}

fn set_num(h: ffi::IpoptProblem, key: &str, val: f64) -> Result<(), String> {
    let k = cstring(key)?;
    // SAFETY: IPOPT copies the keyword.
    let ok = unsafe { ffi::AddIpoptNumOption(h, k.as_ptr() as *mut _, val) };
    if ok != 0 {
        Ok(())
    } else {
        Err(format!("IPOPT rejected option {key} = {val}"))
    }
}

fn set_int(h: ffi::IpoptProblem, key: &str, val: i32) -> Result<(), String> {
    let k = cstring(key)?;
    // SAFETY: IPOPT copies the keyword.
    let ok = unsafe { ffi::AddIpoptIntOption(h, k.as_ptr() as *mut _, val) };
    if ok != 0 {
        Ok(())
    } else {
        Err(format!("IPOPT rejected option {key} = {val}"))
    }
}

fn cstring(s: &str) -> Result<CString, String> {
    CString::new(s).map_err(|_| format!("IPOPT option text {s:?} contains a NUL byte"))
}

/// Creates the IPOPT problem and applies the options.
fn create(l: &Layout, xl: &[f64], xu: &[f64], opts: &IpoptOptions) -> Result<Handle, String> {
    let (mut gl, mut gu) = (vec![0.0; l.n_cons], vec![0.0; l.n_cons]);
    for k in 0..=l.horizon {
        gl[l.g_row[k]..l.g_row[k] + l.dims[k].ng].fill(-INF);
    }
    let (mut xl, mut xu) = (xl.to_vec(), xu.to_vec());
    // SAFETY: IPOPT copies the bound arrays; sizes match n and m.
    let h = unsafe {
        ffi::CreateIpoptProblem(
            l.n_vars as i32,
            xl.as_mut_ptr(),
            xu.as_mut_ptr(),
            l.n_cons as i32,
            gl.as_mut_ptr(),
            gu.as_mut_ptr(),
            l.jac_rows.len() as i32,
            l.hess_rows.len() as i32,
            0,
            Some(callbacks::eval_f),
            Some(callbacks::eval_g),
            Some(callbacks::eval_grad_f),
            Some(callbacks::eval_jac_g),
            Some(callbacks::eval_h),
        )
    };
    if h.is_null() {
        return Err("CreateIpoptProblem failed".into());
    }
    let handle = Handle(h);
    // SAFETY: valid handle; the callback has the documented signature.
    if unsafe { ffi::SetIntermediateCallback(h, Some(callbacks::intermediate)) } == 0 {
        return Err("SetIntermediateCallback failed".into());
    }
    set_str(h, "sb", "yes")?;
    set_num(h, "tol", opts.tol)?;
    set_int(h, "max_iter", opts.max_iter)?;
    set_int(h, "print_level", opts.print_level)?;
    set_str(h, "hessian_approximation", "exact")?;
    if let Some(mu) = opts.mu_init {
        set_num(h, "mu_init", mu)?;
    }
    for (key, val) in &opts.extra {
        match val {
            OptionValue::Str(v) => set_str(h, key, v),
            OptionValue::Int(v) => set_int(h, key, *v),
            OptionValue::Num(v) => set_num(h, key, *v),
        }
        .map_err(|e| format!("IpoptOptions.extra: {e}"))?;
    }
    Ok(handle)
}

/// Variable bounds in NLP order (x_0's bounds are ignored; t >= 0).
fn read_bounds(p: &dyn StageProblem, l: &Layout) -> Result<(Vec<f64>, Vec<f64>), String> {
    let (mut xl, mut xu) = (vec![-INF; l.n_vars], vec![INF; l.n_vars]);
    for k in 0..=l.horizon {
        let d = l.dims[k];
        let (mut a, mut b, mut c, mut e) = (vec![0.0; d.nx], vec![0.0; d.nx], vec![0.0; d.nu], vec![0.0; d.nu]);
        catch(|| p.bounds(k, &mut a, &mut b, &mut c, &mut e), "bounds")?;
        let mut put = |name: &str, lo: &[f64], hi: &[f64], off: usize| -> Result<(), String> {
            for i in 0..lo.len() {
                let (lo, hi) = (lo[i], hi[i]);
                if lo.is_nan() || hi.is_nan() || lo > hi || lo == f64::INFINITY || hi == f64::NEG_INFINITY {
                    return Err(format!("bounds({k}): {name} bound {i} is [{lo}, {hi}], not a nonempty interval"));
                }
                xl[off + i] = lo.max(-INF);
                xu[off + i] = hi.min(INF);
            }
            Ok(())
        };
        if k > 0 {
            put("x", &a, &b, l.x_off[k])?;
        }
        put("u", &c, &e, l.u_off[k])?;
    }
    for s in l.soft.iter().flatten().flatten() {
        xl[s.var] = 0.0;
    }
    Ok((xl, xu))
}

/// Runs a problem method, turning a panic into an error naming it.
fn catch<T>(f: impl FnOnce() -> T, what: &str) -> Result<T, String> {
    catch_unwind(AssertUnwindSafe(f)).map_err(|_| format!("StageProblem::{what} panicked"))
}

fn initial_state(p: &dyn StageProblem, l: &Layout) -> Result<Vec<f64>, String> {
    let mut x0 = vec![0.0; l.dims[0].nx];
    catch(|| p.initial_state(&mut x0), "initial_state")?;
    if let Some(i) = x0.iter().position(|v| !v.is_finite()) {
        return Err(format!("initial_state: x0[{i}] = {} is not finite", x0[i]));
    }
    Ok(x0)
}

/// The NLP starting point: given or default controls, given or rolled-out states, and
/// elastic variables at the violation `max(g, 0)`.
fn start_point(
    p: &dyn StageProblem,
    l: &Layout,
    xl: &[f64],
    xu: &[f64],
    x0: &[f64],
    start_u: Option<&[Vec<f64>]>,
    start_x: Option<&[Vec<f64>]>,
) -> Result<Vec<f64>, String> {
    let n = l.horizon;
    let mut v = vec![0.0; l.n_vars];
    check_start("start_u", start_u, n, |k| l.dims[k].nu)?;
    check_start("start_x", start_x, n + 1, |k| l.dims[k].nx)?;
    for k in 0..n {
        let o = l.u_off[k];
        for i in 0..l.dims[k].nu {
            v[o + i] = match start_u {
                Some(u) => u[k][i],
                None => 0.0_f64.max(xl[o + i]).min(xu[o + i]),
            };
        }
    }
    match start_x {
        Some(xs) => {
            for k in 1..=n {
                v[l.x_off[k]..l.x_off[k] + l.dims[k].nx].copy_from_slice(&xs[k]);
            }
        }
        None => {
            let mut next = vec![0.0; l.max_nx];
            for k in 0..n {
                let nxn = l.dims[k + 1].nx;
                {
                    let (xk, uk) = l.stage(k, &v, x0);
                    catch(|| p.dynamics(k, xk, uk, &mut next[..nxn]), "dynamics")?;
                }
                v[l.x_off[k + 1]..l.x_off[k + 1] + nxn].copy_from_slice(&next[..nxn]);
            }
        }
    }
    let mut g = vec![0.0; l.max_ng];
    for k in 0..=n {
        let ng = l.dims[k].ng;
        {
            let (xk, uk) = l.stage(k, &v, x0);
            catch(|| p.constraints(k, xk, uk, &mut g[..ng]), "constraints")?;
        }
        for (i, s) in l.soft[k].iter().enumerate() {
            if let Some(s) = s {
                v[s.var] = if g[i] > 0.0 { g[i] } else { 0.0 };
            }
        }
    }
    Ok(v)
}

fn check_start(name: &str, s: Option<&[Vec<f64>]>, len: usize, dim: impl Fn(usize) -> usize) -> Result<(), String> {
    let Some(s) = s else { return Ok(()) };
    if s.len() != len {
        return Err(format!("{name}: expected {len} stages, got {}", s.len()));
    }
    for (k, sk) in s.iter().enumerate() {
        if sk.len() != dim(k) {
            return Err(format!("{name}[{k}]: expected length {}, got {}", dim(k), sk.len()));
        }
        if let Some(i) = sk.iter().position(|v| !v.is_finite()) {
            return Err(format!("{name}[{k}][{i}] = {} is not finite", sk[i]));
        }
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn extract(
    l: &Layout,
    x0: &[f64],
    v: &[f64],
    mult_g: &[f64],
    zl: &[f64],
    zu: &[f64],
    status: IpoptStatus,
    objective: f64,
    iterations: usize,
    solve_time: f64,
) -> IpoptResult {
    let n = l.horizon;
    let seg = |a: &[f64], o: usize, len: usize| a[o..o + len].to_vec();
    let net = |o: usize, len: usize| (o..o + len).map(|i| zu[i] - zl[i]).collect::<Vec<f64>>();
    let mut r = IpoptResult {
        status,
        objective,
        x: vec![x0.to_vec()],
        u: Vec::with_capacity(n),
        pi: vec![Vec::new()],
        lambda: Vec::with_capacity(n + 1),
        slack: Vec::with_capacity(n + 1),
        x_bound_mult: vec![vec![0.0; x0.len()]],
        u_bound_mult: Vec::with_capacity(n),
        iterations,
        solve_time,
    };
    for k in 0..=n {
        let d = l.dims[k];
        if k > 0 {
            r.x.push(seg(v, l.x_off[k], d.nx));
            r.x_bound_mult.push(net(l.x_off[k], d.nx));
            r.pi.push(seg(mult_g, l.dyn_row[k - 1], d.nx));
        }
        if k < n {
            r.u.push(seg(v, l.u_off[k], d.nu));
            r.u_bound_mult.push(net(l.u_off[k], d.nu));
        }
        r.lambda.push(seg(mult_g, l.g_row[k], d.ng));
        r.slack.push(l.soft[k].iter().map(|s| s.map_or(0.0, |s| v[s.var])).collect());
    }
    r
}
