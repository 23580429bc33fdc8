//! The full NLP that IPOPT sees, built from the stage shapes.
//!
//! Variables: `u_0, x_1, u_1, ..., x_N` (stage order; `x_0` is the constant from
//! `initial_state`), then one elastic variable `t >= 0` per soft row.
//! Constraints: all dynamics rows `f_k(x_k,u_k) - x_{k+1} = 0` (k = 0..N-1), then all stage
//! rows `g_k - t <= 0` (k = 0..=N; `- t` only on soft rows).
//! Sparsity: every entry of each dense stage block, i.e. the pattern the stage structure
//! allows, whatever the values.

use stageipm::{RowKind, StageDims, StageProblem};

/// A soft row's elastic variable.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Soft {
    pub l1: f64,
    pub l2: f64,
    /// index of `t` in the NLP vector
    pub var: usize,
}

/// Offsets and sparsity of the NLP; fixed for a given problem shape.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Layout {
    pub horizon: usize,
    pub dims: Vec<StageDims>,
    /// NLP index of `x_k[0]` (unused for k = 0)
    pub x_off: Vec<usize>,
    /// NLP index of `u_k[0]`
    pub u_off: Vec<usize>,
    /// first constraint index of the dynamics rows of stage k (k < N)
    pub dyn_row: Vec<usize>,
    /// first constraint index of the stage rows of stage k
    pub g_row: Vec<usize>,
    /// per stage, per row: the elastic variable of a soft row
    pub soft: Vec<Vec<Option<Soft>>>,
    pub n_vars: usize,
    pub n_cons: usize,
    pub jac_rows: Vec<i32>,
    pub jac_cols: Vec<i32>,
    pub hess_rows: Vec<i32>,
    pub hess_cols: Vec<i32>,
    /// largest `nz`, `ng`, `nx` over stages (scratch sizes)
    pub max_nz: usize,
    pub max_ng: usize,
    pub max_nx: usize,
}

impl Layout {
    /// Reads and checks the shapes and row kinds of `p`.
    pub fn new(p: &dyn StageProblem) -> Result<Layout, String> {
        let horizon = p.horizon();
        if horizon == 0 {
            return Err("horizon is 0: with x_0 fixed there is nothing to optimise".into());
        }
        let dims: Vec<StageDims> = (0..=horizon).map(|k| p.dims(k)).collect();
        if dims[horizon].nu != 0 {
            return Err(format!("dims({horizon}).nu must be 0 at the terminal stage, got {}", dims[horizon].nu));
        }
        let mut x_off = vec![0; horizon + 1];
        let mut u_off = vec![0; horizon + 1];
        let mut n = 0usize;
        for k in 0..=horizon {
            if k > 0 {
                x_off[k] = n;
                n += dims[k].nx;
            }
            u_off[k] = n;
            n += dims[k].nu;
        }
        let mut soft = Vec::with_capacity(horizon + 1);
        for (k, d) in dims.iter().enumerate() {
            let mut rows = Vec::with_capacity(d.ng);
            for i in 0..d.ng {
                rows.push(match p.row_kind(k, i) {
                    RowKind::Hard => None,
                    RowKind::Soft { l1, l2 } => {
                        if !(l1.is_finite() && l1 >= 0.0 && l2.is_finite() && l2 >= 0.0) {
                            return Err(format!(
                                "row_kind({k}, {i}): Soft needs finite l1 >= 0 and l2 >= 0, got l1 = {l1}, l2 = {l2}"
                            ));
                        }
                        let s = Soft { l1, l2, var: n };
                        n += 1;
                        Some(s)
                    }
                });
            }
            soft.push(rows);
        }
        if n == 0 {
            return Err("the problem has no variables (all nu_k and nx_k for k >= 1 are 0)".into());
        }
        let mut m = 0usize;
        let mut dyn_row = vec![0; horizon];
        for k in 0..horizon {
            dyn_row[k] = m;
            m += dims[k + 1].nx;
        }
        let mut g_row = vec![0; horizon + 1];
        for k in 0..=horizon {
            g_row[k] = m;
            m += dims[k].ng;
        }
        let mut l = Layout {
            horizon,
            max_nz: dims.iter().map(|d| d.nz()).max().unwrap_or(0),
            max_ng: dims.iter().map(|d| d.ng).max().unwrap_or(0),
            max_nx: dims.iter().map(|d| d.nx).max().unwrap_or(0),
            dims,
            x_off,
            u_off,
            dyn_row,
            g_row,
            soft,
            n_vars: n,
            n_cons: m,
            jac_rows: Vec::new(),
            jac_cols: Vec::new(),
            hess_rows: Vec::new(),
            hess_cols: Vec::new(),
        };
        l.build_sparsity();
        if l.n_vars > i32::MAX as usize || l.n_cons > i32::MAX as usize || l.jac_rows.len() > i32::MAX as usize {
            return Err("problem too large for IPOPT's 32-bit indices".into());
        }
        Ok(l)
    }

    /// First stored column of stage k's `z = [x; u]` (x_0 is not a variable).
    pub fn first_col(&self, k: usize) -> usize {
        if k == 0 {
            self.dims[0].nx
        } else {
            0
        }
    }

    /// NLP index of column `c` of `z_k` (only for `c >= first_col(k)`).
    pub fn var(&self, k: usize, c: usize) -> usize {
        let nx = self.dims[k].nx;
        if c < nx {
            self.x_off[k] + c
        } else {
            self.u_off[k] + (c - nx)
        }
    }

    /// Jacobian entries stage by stage in the order the value callback writes them:
    /// dynamics block (columns of z_k, then -I on x_{k+1}), then row block (columns of z_k,
    /// then -1 on each soft row's t).
    fn build_sparsity(&mut self) {
        let (mut jr, mut jc) = (Vec::new(), Vec::new());
        for k in 0..self.horizon {
            let nxn = self.dims[k + 1].nx;
            let r0 = self.dyn_row[k];
            for c in self.first_col(k)..self.dims[k].nz() {
                for r in 0..nxn {
                    jr.push((r0 + r) as i32);
                    jc.push(self.var(k, c) as i32);
                }
            }
            for r in 0..nxn {
                jr.push((r0 + r) as i32);
                jc.push((self.x_off[k + 1] + r) as i32);
            }
        }
        for k in 0..=self.horizon {
            let ng = self.dims[k].ng;
            let r0 = self.g_row[k];
            for c in self.first_col(k)..self.dims[k].nz() {
                for r in 0..ng {
                    jr.push((r0 + r) as i32);
                    jc.push(self.var(k, c) as i32);
                }
            }
            for (i, s) in self.soft[k].iter().enumerate() {
                if let Some(s) = s {
                    jr.push((r0 + i) as i32);
                    jc.push(s.var as i32);
                }
            }
        }
        // Lower triangle (row >= col) of each stage's z-block, then the t diagonal.
        let (mut hr, mut hc) = (Vec::new(), Vec::new());
        for k in 0..=self.horizon {
            let nz = self.dims[k].nz();
            for c in self.first_col(k)..nz {
                for r in c..nz {
                    hr.push(self.var(k, r) as i32);
                    hc.push(self.var(k, c) as i32);
                }
            }
        }
        for s in self.soft.iter().flatten().flatten() {
            hr.push(s.var as i32);
            hc.push(s.var as i32);
        }
        self.jac_rows = jr;
        self.jac_cols = jc;
        self.hess_rows = hr;
        self.hess_cols = hc;
    }

    /// The stage slices of an NLP vector: `(x_k, u_k)`, with `x_0` taken from `x0`.
    pub fn stage<'a>(&self, k: usize, v: &'a [f64], x0: &'a [f64]) -> (&'a [f64], &'a [f64]) {
        let d = self.dims[k];
        let x = if k == 0 { x0 } else { &v[self.x_off[k]..self.x_off[k] + d.nx] };
        (x, &v[self.u_off[k]..self.u_off[k] + d.nu])
    }
}
