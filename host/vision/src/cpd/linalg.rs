//! The few dense kernels the M-step needs, on flat row-major buffers that the iteration reuses.
//!
//! Written here rather than taken from nalgebra because of a measurement: for the 120 x 120 M-step system,
//! `DMatrix::cholesky` costs 1.16 M instructions per factorisation (callgrind, `frame_profile cpd 20 6`;
//! then a quarter of a CPD iteration) and allocates; [`cholesky_in_place`] costs 0.40 M on the AVX2 path
//! and 0.51 M on the SSE2 baseline (0.60 M before its trailing update kept to the lower triangle), and
//! allocates nothing: 16.4 M inclusive over the workload's 41 factorisations (one per iteration), of
//! which 10.6 M in `matrixmultiply`. The dot products keep four partial sums so that the compiler can use
//! SIMD lanes (it may not reorder one floating-point sum by itself).

use nalgebra::{DMatrixView, DMatrixViewMut};

use super::simd::{vectorized, SimdPath};

/// sum_i a_i b_i over the common length, with four partial sums.
#[inline(always)]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    let mut acc = [0.0; 4];
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    let mut sum = (acc[0] + acc[2]) + (acc[1] + acc[3]);
    for (x, y) in ra.iter().zip(rb) {
        sum += x * y;
    }
    sum
}

/// y <- y + alpha x over the common length.
#[inline(always)]
pub(crate) fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += alpha * xi;
    }
}

/// Width of the column blocks of [`cholesky_in_place`].
const BLOCK: usize = 16;

/// Cholesky factorisation A = L L^T of a symmetric positive-definite n x n matrix, blocked right-looking:
/// for each block of `BLOCK` columns, the panel (the block's columns, from the diagonal down) is factored
/// column by column (L_jj = sqrt(a_jj), L_ij = a_ij / L_jj after the updates a_ij -= L_il L_jl from the
/// block's earlier columns l), then the lower triangle of the trailing matrix is updated, A22 -= L21 L21^T,
/// by one matrix product per block of trailing columns (nalgebra's `gemm`, which hands it to
/// `matrixmultiply` and its run-time-selected SIMD kernels): about half the work of the full A22 update.
///
/// `a` is column-major (for a symmetric matrix, also row-major); its lower triangle is overwritten by L
/// (the upper triangle is left undefined). Returns `false`, with `a` partly overwritten, when a pivot is
/// not positive (A is not positive definite to working precision).
///
/// Compiled for `path` ([`vectorized`]; plain loops, so bit-identical on every path). Not inlined, so
/// that callgrind shows its inclusive cost (`callgrind_annotate --inclusive=yes`; a `--toggle-collect`
/// on its name miscounts, the closure inside matching too).
#[inline(never)]
pub(crate) fn cholesky_in_place(path: SimdPath, a: &mut [f64], n: usize) -> bool {
    vectorized(
        path,
        #[inline(always)]
        || cholesky_lower(a, n),
    )
}

/// The arithmetic of [`cholesky_in_place`].
#[inline(always)]
fn cholesky_lower(a: &mut [f64], n: usize) -> bool {
    debug_assert_eq!(a.len(), n * n);
    for k0 in (0..n).step_by(BLOCK) {
        let k1 = (k0 + BLOCK).min(n);
        let (panel, trailing) = a[k0 * n..].split_at_mut((k1 - k0) * n);
        for j in k0..k1 {
            let (done, rest) = panel.split_at_mut((j - k0) * n);
            let col_j = &mut rest[..n];
            for l in k0..j {
                let col_l = &done[(l - k0) * n..(l - k0 + 1) * n];
                axpy(-col_l[j], &col_l[j..], &mut col_j[j..]);
            }
            let pivot = col_j[j];
            if !(pivot > 0.0 && pivot.is_finite()) {
                return false;
            }
            let d = pivot.sqrt();
            col_j[j] = d;
            col_j[j + 1..].iter_mut().for_each(|v| *v /= d);
        }
        // A22 -= L21 L21^T on the lower triangle only (the upper one is never read): for each block of
        // `BLOCK` trailing columns jb..je, rows jb.. of those columns -= L[jb.., block] L[jb..je, block]^T.
        let kb = k1 - k0;
        for jb in (k1..n).step_by(BLOCK) {
            let w = (jb + BLOCK).min(n) - jb;
            let lower = DMatrixView::from_slice_with_strides(&panel[jb..], n - jb, kb, 1, n);
            let right = DMatrixView::from_slice_with_strides(&panel[jb..], kb, w, n, 1);
            let mut a = DMatrixViewMut::from_slice_with_strides_mut(
                &mut trailing[(jb - k1) * n + jb..],
                n - jb,
                w,
                1,
                n,
            );
            a.gemm(-1.0, &lower, &right, 1.0);
        }
    }
    true
}

/// Solves L L^T z = b in place (`b` becomes z) with the column-major factor of [`cholesky_in_place`]:
/// forward substitution L y = b by column updates, then back substitution L^T z = y by column dot
/// products (both read L by contiguous columns).
#[inline(always)]
pub(crate) fn cholesky_solve_in_place(l: &[f64], n: usize, b: &mut [f64]) {
    debug_assert!(l.len() == n * n && b.len() == n);
    for j in 0..n {
        let col = &l[j * n..(j + 1) * n];
        b[j] /= col[j];
        let yj = b[j];
        axpy(-yj, &col[j + 1..], &mut b[j + 1..]);
    }
    for i in (0..n).rev() {
        let col = &l[i * n..(i + 1) * n];
        b[i] = (b[i] - dot(&col[i + 1..], &b[i + 1..])) / col[i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::{DMatrix, DVector};
    use proptest::prelude::*;

    /// A random symmetric positive-definite matrix B B^T + eps I, row-major.
    fn spd(n: usize, entries: &[f64], eps: f64) -> DMatrix<f64> {
        let b = DMatrix::from_fn(n, n, |i, j| entries[(i * n + j) % entries.len()]);
        &b * b.transpose() + DMatrix::identity(n, n) * eps
    }

    #[test]
    fn dot_and_axpy_match_the_plain_sums() {
        let a: Vec<f64> = (0..11).map(|i| 0.3 * i as f64 - 1.0).collect();
        let b: Vec<f64> = (0..13).map(|i| (i as f64).sin()).collect();
        let plain: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
        assert_relative_eq!(dot(&a, &b), plain, epsilon = 1e-14);
        let mut y = b.clone();
        axpy(2.0, &a, &mut y);
        assert_relative_eq!(y[10], b[10] + 2.0 * a[10]);
        assert_eq!((y[11], y[12]), (b[11], b[12]));
    }

    #[test]
    fn an_indefinite_matrix_is_refused() {
        for path in SimdPath::test_paths() {
            let mut a = vec![1.0, 2.0, 2.0, 1.0];
            assert!(!cholesky_in_place(path, &mut a, 2));
            let mut nan = vec![f64::NAN];
            assert!(!cholesky_in_place(path, &mut nan, 1));
        }
    }

    proptest! {
        /// L L^T reproduces A, L agrees with nalgebra's factor, and the solve inverts A.
        #[test]
        fn factor_and_solve_agree_with_nalgebra(n in 1usize..70,
                                                entries in proptest::collection::vec(-1.0..1.0f64, 7..50),
                                                rhs in proptest::collection::vec(-1.0..1.0f64, 70)) {
            let a = spd(n, &entries, 0.1);
            let mut flat = a.as_slice().to_vec();
            prop_assert!(cholesky_in_place(SimdPath::Baseline, &mut flat, n));
            for path in SimdPath::test_paths() {
                // Bit-identical on every path (the lower triangle, which is the factor).
                let mut other = a.as_slice().to_vec();
                prop_assert!(cholesky_in_place(path, &mut other, n));
                for j in 0..n {
                    prop_assert_eq!(&other[j * n + j..(j + 1) * n], &flat[j * n + j..(j + 1) * n]);
                }
            }
            let l = DMatrix::from_fn(n, n, |i, j| if j <= i { flat[i + j * n] } else { 0.0 });
            assert_relative_eq!(&l * l.transpose(), a, epsilon = 1e-10, max_relative = 1e-10);
            let reference = a.clone().cholesky().expect("SPD").l();
            assert_relative_eq!(l, reference, epsilon = 1e-10, max_relative = 1e-10);
            let mut z = rhs[..n].to_vec();
            cholesky_solve_in_place(&flat, n, &mut z);
            let back = &a * DVector::from_column_slice(&z);
            assert_relative_eq!(back, DVector::from_column_slice(&rhs[..n]), epsilon = 1e-8);
        }
    }
}
