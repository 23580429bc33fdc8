//! The inequality rows folded into their stage: `H + G^T Sigma G`, `G^T y` and `G dz`.
//!
//! The problem writes a stage's row Jacobian `G` (`ng x nz`) by columns; these kernels read a
//! copy by rows, so that each row is one contiguous block of the stage's width and the loops
//! over it vectorise once the width is a compile-time constant ([`Width`]). Every sum runs
//! over the rows in the same order as the dot product of a column would, so the results are
//! bitwise those of the column-wise products.

use crate::shape::Width;

/// Entries of a column summed in one local array (registers) by the row kernels.
const BLOCK: usize = 16;

/// `grow` = the first `ng` rows of `G` by rows (row `i` at `i nz..(i + 1) nz`), from `gjac`
/// by columns.
#[inline(always)]
pub(crate) fn copy_by_rows<W: Width>(w: W, gjac: &[f64], ng: usize, grow: &mut [f64]) {
    let nz = w.nz();
    if ng == 0 || nz == 0 {
        return;
    }
    let gjac = &gjac[..ng * nz];
    for (i, row) in grow[..ng * nz].chunks_exact_mut(nz).enumerate() {
        for (a, v) in row.iter_mut().enumerate() {
            *v = gjac[a * ng + i];
        }
    }
}

/// `hbase = hess + G^T diag(sigma) G` over the first `ng` rows of `grow`, in the trailing block
/// of rows and columns `first..nz` (0: all of it; the first stage's state is given, so only its
/// control block `nx..nz` is read, `riccati::factor_first_stage`). The rows' rank-one terms are
/// summed by columns in `acc` (`nz x nz` scratch: the vectorised part), only on and below the
/// diagonal; that lower triangle is then added to both triangles of `hess`, so they stay bitwise
/// equal. Callers pass a stage [`Width`]'s or [`Shape`](crate::shape::Shape)'s sizes: inlined,
/// the loops keep compile-time bounds.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn fold_hessian(nz: usize, first: usize, grow: &[f64], sigma: &[f64], ng: usize, hess: &[f64], acc: &mut [f64], hbase: &mut [f64]) {
    let (hess, hbase) = (&hess[..nz * nz], &mut hbase[..nz * nz]);
    if ng == 0 || nz == 0 {
        hbase.copy_from_slice(hess);
        return;
    }
    let acc = &mut acc[..nz * nz];
    // column by column from the diagonal down (the lower triangle, all that is read below)
    for b in first..nz {
        fold_column(grow, sigma, ng, nz, b, &mut acc[b * nz..(b + 1) * nz]);
    }
    add_folded(hess, acc, hbase, nz, first);
}

/// Column `b` of the rows' rank-one sums `G^T Sigma G` from the diagonal down, into `col`, in
/// blocks of a local array (which the compiler keeps in registers).
#[inline(always)]
fn fold_column(grow: &[f64], sigma: &[f64], ng: usize, nz: usize, b: usize, col: &mut [f64]) {
    for a0 in (b..nz).step_by(BLOCK) {
        let len = BLOCK.min(nz - a0);
        let mut sum = [0.0; BLOCK];
        for (g, &s) in grow[..ng * nz].chunks_exact(nz).zip(&sigma[..ng]) {
            let wb = s * g[b];
            for (c, &ga) in sum[..len].iter_mut().zip(&g[a0..a0 + len]) {
                *c += ga * wb;
            }
        }
        col[a0..a0 + len].copy_from_slice(&sum[..len]);
    }
}

/// `hbase = hess + acc` from the lower triangle of `acc`'s columns `from..nz`, into both
/// triangles.
#[inline(always)]
fn add_folded(hess: &[f64], acc: &[f64], hbase: &mut [f64], nz: usize, from: usize) {
    for b in from..nz {
        for a in b..nz {
            let v = acc[a + b * nz];
            hbase[a + b * nz] = hess[a + b * nz] + v;
            hbase[b + a * nz] = hess[b + a * nz] + v;
        }
    }
}

/// `out = G^T y` over the first `ng` rows of `grow`.
#[inline(always)]
pub(crate) fn rows_transposed_times<W: Width>(w: W, grow: &[f64], y: &[f64], ng: usize, out: &mut [f64]) {
    let nz = w.nz();
    let out = &mut out[..nz];
    if ng == 0 || nz == 0 {
        out.fill(0.0);
        return;
    }
    for a0 in (0..nz).step_by(BLOCK) {
        let len = BLOCK.min(nz - a0);
        let mut sum = [0.0; BLOCK];
        for (g, &yi) in grow[..ng * nz].chunks_exact(nz).zip(&y[..ng]) {
            for (o, &ga) in sum[..len].iter_mut().zip(&g[a0..a0 + len]) {
                *o += ga * yi;
            }
        }
        out[a0..a0 + len].copy_from_slice(&sum[..len]);
    }
}

/// `out = G v` over the first `ng` rows of `grow`: one dot product per row, in column order.
#[inline(always)]
pub(crate) fn rows_times<W: Width>(w: W, grow: &[f64], v: &[f64], ng: usize, out: &mut [f64]) {
    let nz = w.nz();
    if nz == 0 {
        out[..ng].fill(0.0);
        return;
    }
    let v = &v[..nz];
    for (o, g) in out[..ng].iter_mut().zip(grow[..ng * nz].chunks_exact(nz)) {
        let mut sum = 0.0;
        for (ga, va) in g.iter().zip(v) {
            sum += ga * va;
        }
        *o = sum;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dense::{gemm_tn_sym_acc, gemv_n, gemv_t};
    use crate::shape::{Cols, DynWidth, Shape};

    /// An `ng x nz` block with entries of many magnitudes (so any change of summation order
    /// shows), row weights and a symmetric Hessian.
    fn block(ng: usize, nz: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let gjac: Vec<f64> = (0..ng * nz).map(|i| ((i * 7 + 3) % 11) as f64 * 10f64.powi(i as i32 % 5 - 2) - 0.3).collect();
        let sigma: Vec<f64> = (0..ng).map(|i| [1e10, 3.7e-3, 0.91][i % 3] * (1.0 + i as f64)).collect();
        let mut hess = vec![0.0; nz * nz];
        for b in 0..nz {
            for a in 0..nz {
                hess[a + b * nz] = 1.0 / (1.0 + a as f64 + b as f64);
            }
        }
        (gjac, sigma, hess)
    }

    fn by_rows(gjac: &[f64], ng: usize, nz: usize) -> Vec<f64> {
        let mut grow = vec![0.0; ng * nz];
        copy_by_rows(DynWidth(nz), gjac, ng, &mut grow);
        grow
    }

    fn bits(v: &[f64]) -> Vec<u64> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    /// The shapes checked: a robot-sized stage at both widths, and one wider than a block.
    const SHAPES: [(usize, usize); 2] = [(3, 4), (5, 21)];

    #[test]
    fn copy_by_rows_transposes() {
        let grow = by_rows(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0], 2, 3);
        assert_eq!(grow, [1.0, 3.0, 5.0, 2.0, 4.0, 6.0]);
    }

    #[test]
    fn fold_is_bitwise_the_column_wise_product() {
        for (ng, nz) in SHAPES {
            let (gjac, sigma, hess) = block(ng, nz);
            // the column-wise reference: hess + G^T (Sigma G)
            let mut wg = gjac.clone();
            for (a, v) in wg.iter_mut().enumerate() {
                *v *= sigma[a % ng];
            }
            let mut want = hess.clone();
            gemm_tn_sym_acc(&gjac, &wg, ng, nz, &mut want);
            let grow = by_rows(&gjac, ng, nz);
            let (mut acc, mut got) = (vec![f64::NAN; nz * nz], vec![f64::NAN; nz * nz]);
            fold_hessian(DynWidth(nz).nz(), 0, &grow, &sigma, ng, &hess, &mut acc, &mut got);
            assert_eq!(bits(&got), bits(&want), "{ng} x {nz}");
            if nz == 4 {
                got.fill(f64::NAN);
                fold_hessian(Cols::<4>.nz(), 0, &grow, &sigma, ng, &hess, &mut acc, &mut got);
                assert_eq!(bits(&got), bits(&want), "{ng} x {nz} at a compile-time width");
            }
            // without rows: the Hessian itself
            fold_hessian(DynWidth(nz).nz(), 0, &grow, &sigma, 0, &hess, &mut acc, &mut got);
            assert_eq!(got, hess);
        }
    }

    /// The first stage's fold: its control block is bitwise the full fold's, at a compile-time
    /// shape (5 states, 3 controls) and a run-time one (wider than a block), and nothing
    /// outside the block is written.
    #[test]
    fn control_fold_is_bitwise_the_full_folds_block() {
        use crate::shape::{Dyn, Fixed};
        for (ng, nx, nu) in [(7, 5, 3), (5, 13, 8)] {
            let nz = nx + nu;
            let (gjac, sigma, hess) = block(ng, nz);
            let grow = by_rows(&gjac, ng, nz);
            let (mut acc, mut want) = (vec![0.0; nz * nz], vec![0.0; nz * nz]);
            fold_hessian(DynWidth(nz).nz(), 0, &grow, &sigma, ng, &hess, &mut acc, &mut want);
            let mut got = vec![f64::NAN; nz * nz];
            if nz == 8 {
                fold_hessian(Fixed::<5, 3, 5>.nz(), Fixed::<5, 3, 5>.nx(), &grow, &sigma, ng, &hess, &mut acc, &mut got);
            } else {
                fold_hessian(Dyn { nx, nu, nx1: nx }.nz(), nx, &grow, &sigma, ng, &hess, &mut acc, &mut got);
            }
            for b in 0..nz {
                for a in 0..nz {
                    let (g, w) = (got[a + b * nz], want[a + b * nz]);
                    if a >= nx && b >= nx {
                        assert_eq!(g.to_bits(), w.to_bits(), "({a}, {b}) of {nx} + {nu}");
                    } else {
                        assert!(g.is_nan(), "({a}, {b}) of {nx} + {nu} written");
                    }
                }
            }
        }
    }

    #[test]
    fn product_is_bitwise_the_column_sums() {
        for (ng, nz) in SHAPES {
            let (gjac, _, _) = block(ng, nz);
            let v: Vec<f64> = (0..nz).map(|i| [0.25, -3e5, 1.0 / 3.0, 0.0, 7.0][i % 5]).collect();
            let mut want = vec![0.0; ng];
            gemv_n(&gjac, &v, ng, nz, &mut want, false);
            let grow = by_rows(&gjac, ng, nz);
            let mut got = vec![f64::NAN; ng];
            rows_times(DynWidth(nz), &grow, &v, ng, &mut got);
            assert_eq!(got, want, "{ng} x {nz}");
            if nz == 4 {
                rows_times(Cols::<4>, &grow, &v, ng, &mut got);
                assert_eq!(got, want);
            }
        }
    }

    #[test]
    fn transposed_product_is_bitwise_the_column_dots() {
        for (ng, nz) in SHAPES {
            let (gjac, _, _) = block(ng, nz);
            let y: Vec<f64> = (0..ng).map(|i| [0.25, -3e5, 1.0 / 3.0][i % 3] * (1.0 + i as f64)).collect();
            let mut want = vec![0.0; nz];
            gemv_t(&gjac, &y, ng, nz, &mut want, false);
            let grow = by_rows(&gjac, ng, nz);
            let mut got = vec![f64::NAN; nz];
            rows_transposed_times(DynWidth(nz), &grow, &y, ng, &mut got);
            assert_eq!(bits(&got), bits(&want), "{ng} x {nz}");
            if nz == 4 {
                rows_transposed_times(Cols::<4>, &grow, &y, ng, &mut got);
                assert_eq!(bits(&got), bits(&want));
            }
            rows_transposed_times(DynWidth(nz), &grow, &y, 0, &mut got);
            assert_eq!(got, vec![0.0; nz]);
        }
    }
}
