//! Small dense kernels on column-major blocks (a stage block is at most a few dozen wide).
//!
//! Why hand-written: at these sizes (3..20) call and dispatch overhead of a general library
//! dominates; these loops are allocation-free and the compiler vectorises them well enough.
//! The dense reference path in the tests uses faer.

/// `a . b` over the shorter length (callers pass equal lengths).
#[inline]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut sum = 0.0;
    for (x, y) in a.iter().zip(b) {
        sum += x * y;
    }
    sum
}

/// `c += a^T b` for `a`, `b` of size `p x n` whose product is known to be symmetric
/// (`a^T W a` with `b = W a`): only the lower triangle is computed, and added to both.
#[inline(always)]
pub fn gemm_tn_sym_acc(a: &[f64], b: &[f64], p: usize, n: usize, c: &mut [f64]) {
    if p == 0 || n == 0 {
        return;
    }
    let c = &mut c[..n * n];
    for (j, bj) in b[..p * n].chunks_exact(p).enumerate() {
        // from the diagonal entry (j, j) on: (i, j) is at i - j, (j, i) at (i - j) n
        let from_diag = &mut c[j * n + j..];
        for (d, ai) in a[j * p..p * n].chunks_exact(p).enumerate() {
            let sum = dot(ai, bj);
            from_diag[d] += sum;
            if d > 0 {
                from_diag[d * n] += sum;
            }
        }
    }
}

/// [`gemm_tn_sym_acc`] for an `a` with structural zeros, as a dynamics Jacobian `[A B]` mostly
/// is: each column of `a` is read once and its zeros are skipped (the LIP's `F^T P F`: 59
/// products instead of 180). The same sums in the same order as the dense kernel, so the same
/// bits for a finite `b`.
#[inline(always)]
pub fn gemm_tn_sym_acc_sparse(a: &[f64], b: &[f64], p: usize, n: usize, c: &mut [f64]) {
    const MAX: usize = 16;
    if n > MAX {
        return gemm_tn_sym_acc(a, b, p, n, c);
    }
    if p == 0 || n == 0 {
        return;
    }
    let (b, c) = (&b[..p * n], &mut c[..n * n]);
    for (i, ai) in a[..p * n].chunks_exact(p).enumerate() {
        // row i of the lower triangle, (i, 0..=i)
        let mut row = [0.0; MAX];
        let row = &mut row[..=i];
        for (l, &al) in ai.iter().enumerate() {
            if al != 0.0 {
                for (j, s) in row.iter_mut().enumerate() {
                    *s += al * b[l + j * p];
                }
            }
        }
        for (j, &s) in row.iter().enumerate() {
            c[i + j * n] += s;
            if j < i {
                c[j + i * n] += s;
            }
        }
    }
}

/// `c = a b` where `a` is `m x p` and `b` is `p x n` (sub-block of columns of a larger
/// matrix is allowed through `b`'s slice). With `acc`, adds to `c`.
#[inline(always)]
pub fn gemm_nn(a: &[f64], b: &[f64], m: usize, p: usize, n: usize, c: &mut [f64], acc: bool) {
    if m == 0 {
        return;
    }
    for j in 0..n {
        gemv_n(a, &b[j * p..(j + 1) * p], m, p, &mut c[j * m..(j + 1) * m], acc);
    }
}

/// `y (+)= a^T x`, `a` is `p x m`, `x` has length `p`, `y` length `m`.
#[inline(always)]
pub fn gemv_t(a: &[f64], x: &[f64], p: usize, m: usize, y: &mut [f64], acc: bool) {
    if p == 0 {
        if !acc {
            y[..m].fill(0.0);
        }
        return;
    }
    let x = &x[..p];
    for (ai, yi) in a.chunks_exact(p).take(m).zip(y.iter_mut()) {
        let sum = dot(ai, x);
        *yi = if acc { *yi + sum } else { sum };
    }
}

/// `y (+)= a x`, `a` is `m x p`.
#[inline(always)]
pub fn gemv_n(a: &[f64], x: &[f64], m: usize, p: usize, y: &mut [f64], acc: bool) {
    let y = &mut y[..m];
    if !acc {
        y.fill(0.0);
    }
    if m == 0 {
        return;
    }
    for (al, &xl) in a.chunks_exact(m).take(p).zip(x) {
        if xl != 0.0 {
            for (yi, ai) in y.iter_mut().zip(al) {
                *yi += ai * xl;
            }
        }
    }
}

/// `y = (a + delta I) x` for an `n x n` matrix `a`, bitwise the product [`gemv_n`] takes with
/// the matrix `a + delta I` itself (the refinement's residual without a copy of it).
#[inline(always)]
pub fn gemv_n_shifted(a: &[f64], delta: f64, x: &[f64], n: usize, y: &mut [f64]) {
    if delta == 0.0 {
        gemv_n(a, x, n, n, y, false);
        return;
    }
    let y = &mut y[..n];
    y.fill(0.0);
    if n == 0 {
        return;
    }
    for (l, (col, &xl)) in a[..n * n].chunks_exact(n).zip(x).enumerate() {
        if xl != 0.0 {
            for (i, (yi, &ai)) in y.iter_mut().zip(col).enumerate() {
                let ai = if i == l { ai + delta } else { ai };
                *yi += ai * xl;
            }
        }
    }
}

/// In-place Cholesky `a = L L^T` of an `n x n` symmetric matrix (lower triangle read and
/// overwritten by `L`, its diagonal stored inverted, `1 / L_jj`, as HPIPM keeps it: the
/// substitutions then multiply where they would divide; the strict upper triangle is zeroed).
/// Returns `false` if `a` is not numerically positive definite (a pivot `<= 0` or not finite).
#[inline(always)]
pub fn cholesky_in_place(a: &mut [f64], n: usize) -> bool {
    for j in 0..n {
        let mut d = a[j + j * n];
        for l in 0..j {
            let v = a[j + l * n];
            d -= v * v;
        }
        if !(d > 0.0) || !d.is_finite() {
            return false;
        }
        let inv = 1.0 / d.sqrt();
        a[j + j * n] = inv;
        for i in j + 1..n {
            let mut v = a[i + j * n];
            for l in 0..j {
                v -= a[i + l * n] * a[j + l * n];
            }
            a[i + j * n] = v * inv;
        }
        for i in 0..j {
            a[i + j * n] = 0.0;
        }
    }
    true
}

/// Solves `L L^T x = b` in place for a vector `b` of length `n` (`l` from
/// [`cholesky_in_place`], its diagonal inverted).
#[inline(always)]
pub fn cholesky_solve_in_place(l: &[f64], n: usize, b: &mut [f64]) {
    for i in 0..n {
        let mut v = b[i];
        for k in 0..i {
            v -= l[i + k * n] * b[k];
        }
        b[i] = v * l[i + i * n];
    }
    for i in (0..n).rev() {
        let mut v = b[i];
        for k in i + 1..n {
            v -= l[k + i * n] * b[k];
        }
        b[i] = v * l[i + i * n];
    }
}

/// Solves `L L^T X = B` in place for `B` with `n` rows and `m` columns, given transposed:
/// `bt = B^T` (`m x n`), so that each step of the two substitutions is one row of `X` across
/// every right-hand side, a contiguous run of `m` entries (the solves of the columns side by
/// side, their divisions independent). Each entry sees the operations of
/// [`cholesky_solve_in_place`] in its order: the same bits as solving column by column.
#[inline(always)]
pub fn cholesky_solve_transposed_in_place(l: &[f64], n: usize, bt: &mut [f64], m: usize) {
    let bt = &mut bt[..n * m];
    for i in 0..n {
        let (done, rest) = bt.split_at_mut(i * m);
        let row = &mut rest[..m];
        for k in 0..i {
            let lik = l[i + k * n];
            for (r, &x) in row.iter_mut().zip(&done[k * m..(k + 1) * m]) {
                *r -= lik * x;
            }
        }
        let inv = l[i + i * n];
        for r in row.iter_mut() {
            *r *= inv;
        }
    }
    for i in (0..n).rev() {
        let (head, tail) = bt.split_at_mut((i + 1) * m);
        let row = &mut head[i * m..];
        for k in i + 1..n {
            let lki = l[k + i * n];
            for (r, &x) in row.iter_mut().zip(&tail[(k - i - 1) * m..(k - i) * m]) {
                *r -= lki * x;
            }
        }
        let inv = l[i + i * n];
        for r in row.iter_mut() {
            *r *= inv;
        }
    }
}

/// `a.max(b)` for an accumulator `a` that is never NaN: one `maxsd` where `f64::max` spends
/// three more instructions on NaN rules. A NaN `b` is ignored, as `f64::max` ignores it.
#[inline(always)]
pub fn max_of(a: f64, b: f64) -> f64 {
    if b > a { b } else { a }
}

/// `max_of(acc, |v_i|)` over `v`, in four lanes. The maximum of a set does not depend on the
/// order it is taken in (NaN entries ignored, as [`max_of`] ignores them), so this gives the
/// serial loop's bits with a quarter of its chain of dependent comparisons.
#[inline(always)]
pub fn max_abs_of(acc: f64, v: &[f64]) -> f64 {
    let mut lanes = [acc; 4];
    let chunks = v.chunks_exact(4);
    let rest = chunks.remainder();
    for c in chunks {
        for (l, x) in lanes.iter_mut().zip(c) {
            *l = max_of(*l, x.abs());
        }
    }
    let mut m = max_of(max_of(lanes[0], lanes[1]), max_of(lanes[2], lanes[3]));
    for x in rest {
        m = max_of(m, x.abs());
    }
    m
}

/// `a.min(b)` for an accumulator `a` that is never NaN (see [`max_of`]).
#[inline(always)]
pub fn min_of(a: f64, b: f64) -> f64 {
    if b < a { b } else { a }
}

/// Largest absolute value, treating NaN as infinite (so it fails every tolerance test).
pub fn norm_inf(v: &[f64]) -> f64 {
    let mut m: f64 = 0.0;
    for &x in v {
        let a = x.abs();
        if a.is_nan() {
            return f64::INFINITY;
        }
        if a > m {
            m = a;
        }
    }
    m
}

/// Every entry finite? `x * 0` is zero for a finite `x` and NaN otherwise; four independent lanes
/// of those sums vectorise (no early exit, no reassociation needed).
#[inline(always)]
pub fn all_finite(v: &[f64]) -> bool {
    let mut lanes = [0.0f64; 4];
    let chunks = v.chunks_exact(4);
    let rest = chunks.remainder();
    for c in chunks {
        for (l, x) in lanes.iter_mut().zip(c) {
            *l += x * 0.0;
        }
    }
    let tail = rest.iter().fold(0.0, |a, x| a + x * 0.0);
    (lanes[0] + lanes[1]) + (lanes[2] + lanes[3]) + tail == 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_largest_magnitude_in_lanes_is_the_serial_one_bitwise() {
        let pool = [0.0, -0.0, 3.5, -7.25, f64::NAN, 1e-300, -1e300, f64::INFINITY, 2.0, -3.5];
        for n in 0..=11 {
            for shift in 0..pool.len() {
                let v: Vec<f64> = (0..n).map(|i| pool[(i * 3 + shift) % pool.len()]).collect();
                for acc in [0.0, -0.0, 1.0, 5.0] {
                    let serial = v.iter().fold(acc, |m, x| max_of(m, x.abs()));
                    assert_eq!(max_abs_of(acc, &v).to_bits(), serial.to_bits(), "{v:?} from {acc}");
                }
            }
        }
    }

    #[test]
    fn all_finite_finds_any_non_finite_entry_in_lanes_and_tail() {
        assert!(all_finite(&[]));
        assert!(all_finite(&[-0.0, 1e308, -1e308, 5e-324, 1.0, -2.0, 3.0]));
        for n in 1..=9 {
            for i in 0..n {
                for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                    let mut v = vec![1.5; n];
                    v[i] = bad;
                    assert!(!all_finite(&v), "n {n}, entry {i}: {bad}");
                }
            }
        }
    }

    #[test]
    fn the_sparse_symmetric_product_is_the_dense_one_bitwise() {
        // a with zero columns, zero rows and scattered zeros; b dense; both sizes of the
        // stack row and the dense fallback above it
        for (p, n) in [(1, 1), (5, 8), (3, 5), (6, 16), (4, 17), (0, 3), (3, 0)] {
            let a: Vec<f64> = (0..p * n).map(|i| if i % 3 == 1 || i % 7 == 0 { 0.0 } else { (i as f64 * 0.37).sin() }).collect();
            let b: Vec<f64> = (0..p * n).map(|i| (i as f64 * 0.91).cos() * 1e3).collect();
            let c0: Vec<f64> = (0..n * n).map(|i| i as f64 * 0.5).collect();
            let (mut dense, mut sparse) = (c0.clone(), c0.clone());
            gemm_tn_sym_acc(&a, &b, p, n, &mut dense);
            gemm_tn_sym_acc_sparse(&a, &b, p, n, &mut sparse);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&dense), bits(&sparse), "p {p}, n {n}");
            if p > 0 && n > 1 {
                assert_ne!(dense, c0, "p {p}, n {n}: the product added nothing");
            }
        }
    }

    #[test]
    fn cholesky_solves_spd_system_and_rejects_indefinite() {
        let mut a = vec![4.0, 2.0, 0.6, 2.0, 5.0, 1.0, 0.6, 1.0, 3.0];
        let a0 = a.clone();
        assert!(cholesky_in_place(&mut a, 3));
        // the stored factor: L below the diagonal, 1 / L_jj on it, zeros above
        let l = |i: usize, j: usize| match i.cmp(&j) {
            std::cmp::Ordering::Greater => a[i + j * 3],
            std::cmp::Ordering::Equal => 1.0 / a[i + i * 3],
            std::cmp::Ordering::Less => {
                assert_eq!(a[i + j * 3], 0.0);
                0.0
            }
        };
        for i in 0..3 {
            for j in 0..3 {
                let llt: f64 = (0..3).map(|k| l(i, k) * l(j, k)).sum();
                assert!((llt - a0[i + j * 3]).abs() < 1e-12, "({i}, {j}): {llt} against {}", a0[i + j * 3]);
            }
        }
        let mut b = vec![1.0, -2.0, 0.5];
        let b0 = b.clone();
        cholesky_solve_in_place(&a, 3, &mut b);
        let mut r = vec![0.0; 3];
        gemv_n(&a0, &b, 3, 3, &mut r, false);
        for i in 0..3 {
            assert!((r[i] - b0[i]).abs() < 1e-12);
        }
        let mut bad = vec![1.0, 2.0, 2.0, 1.0];
        assert!(!cholesky_in_place(&mut bad, 2));
    }

    #[test]
    fn the_transposed_solve_is_the_column_solve_bitwise() {
        // an SPD matrix of each small size against right-hand sides with zeros and a wide range
        for n in 1..=4usize {
            let m = 5;
            let mut a: Vec<f64> = (0..n * n).map(|i| ((i * 7 % 5) as f64 - 2.0) * 0.3).collect();
            for i in 0..n {
                for j in 0..i {
                    a[i + j * n] = a[j + i * n];
                }
                a[i + i * n] = 3.0 + i as f64;
            }
            assert!(cholesky_in_place(&mut a, n));
            let b: Vec<f64> = (0..n * m).map(|i| if i % 4 == 3 { 0.0 } else { (i as f64 * 1.3).sin() * 10f64.powi(i as i32 % 5 - 2) }).collect();
            let mut by_columns = b.clone();
            cholesky_solve_mat_in_place(&a, n, &mut by_columns, m);
            let mut bt = vec![0.0; n * m];
            for i in 0..n {
                for j in 0..m {
                    bt[j + i * m] = b[i + j * n];
                }
            }
            cholesky_solve_transposed_in_place(&a, n, &mut bt, m);
            for i in 0..n {
                for j in 0..m {
                    assert_eq!(bt[j + i * m].to_bits(), by_columns[i + j * n].to_bits(), "n {n}, entry ({i}, {j})");
                }
            }
            assert_ne!(by_columns, b, "n {n}: the solve changed nothing");
        }
    }

    #[test]
    fn products_match_naive_definitions() {
        // a: 2x3, b: 3x2
        let a = [1.0, 4.0, 2.0, 5.0, 3.0, 6.0];
        let b = [1.0, 0.0, -1.0, 2.0, 1.0, 0.5];
        let mut c = [0.0; 4];
        gemm_nn(&a, &b, 2, 3, 2, &mut c, false);
        assert_eq!(c, [1.0 - 3.0, 4.0 - 6.0, 2.0 + 2.0 + 1.5, 8.0 + 5.0 + 3.0]);
        // a^T a (3x3) via the symmetric product with p = 2
        let mut d = [0.0; 9];
        gemm_tn_sym_acc(&a, &a, 2, 3, &mut d);
        assert_eq!(d[0], 17.0);
        assert_eq!(d[1 + 2 * 3], 2.0 * 3.0 + 5.0 * 6.0);
        assert_eq!(d[2 + 3], d[1 + 2 * 3]);
    }

    #[test]
    fn shifted_product_is_bitwise_the_product_with_the_shifted_matrix() {
        let n = 4;
        let a: Vec<f64> = (0..n * n).map(|i| ((i * 5 + 1) % 7) as f64 * 10f64.powi(i as i32 % 4 - 1) - 0.7).collect();
        let x = [0.3, 0.0, -2e3, 1.0 / 7.0];
        for delta in [0.0, 1e-4, 3.7, 1e8] {
            let mut shifted = a.clone();
            for i in 0..n {
                shifted[i + i * n] += delta;
            }
            let (mut want, mut got) = (vec![0.0; n], vec![f64::NAN; n]);
            gemv_n(&shifted, &x, n, n, &mut want, false);
            gemv_n_shifted(&a, delta, &x, n, &mut got);
            assert_eq!(got.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), want.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), "delta {delta}");
        }
    }

    /// The `solver_stage_data` fuzz target found an empty product that panicked (a stage without
    /// states or controls next to rows): empty sides do nothing.
    #[test]
    fn products_and_solves_with_an_empty_side_do_nothing() {
        let a = [1.0, 2.0];
        let mut c: [f64; 0] = [];
        gemm_tn_sym_acc(&a, &[], 2, 0, &mut c);
        gemm_tn_sym_acc_sparse(&a, &[], 2, 0, &mut c);
        let l = [2.0];
        let mut none: [f64; 0] = [];
        cholesky_solve_transposed_in_place(&l, 1, &mut none, 0);
        cholesky_solve_transposed_in_place(&[], 0, &mut none, 3);
    }

    /// The column-by-column solve the transposed one must equal.
    fn cholesky_solve_mat_in_place(l: &[f64], n: usize, b: &mut [f64], ncols: usize) {
        for j in 0..ncols {
            cholesky_solve_in_place(l, n, &mut b[j * n..j * n + n]);
        }
    }
}
