//! Dense dual active-set QP solver after Goldfarb & Idnani, "A numerically stable dual method for
//! solving strictly convex quadratic programs", Math. Programming 27 (1983) 1-33, with a warm start
//! from the previous solve's working set.
//!
//! # Factored form
//!
//! Goldfarb-Idnani (section 4) keep `J = L^-T Q` and `R` with `H = L L^T` and `J^T N_A = [R; 0]`,
//! `N_A` the normals of the active set A. We keep the same quantities in range-space form and never
//! form J: L itself (the Cholesky factor, whose column envelope follows H's block structure, here
//! `blockdiag(H_vdot, H_lambda_left, H_lambda_right)`), the columns `V = L^-1 N_A`, and the
//! Householder QR `V = Q [R; 0]` with Q held as its reflectors (Golub & Van Loan, *Matrix
//! Computations*, 4th ed., sections 5.1.2-5.2.2). Every product with J becomes two triangular solves
//! with L and q reflectors:
//!
//! - `d = J^T n = Q^T (L^-1 n)` (a forward solve that starts at the first non-zero of n, so a bound
//!   `x_k >= l` costs a solve inside k's block),
//! - the primal step `z = J_2 d_2 = L^-T Q [0; d_2]`, the dual step `r = R^-1 d_1` (GI eq. 4.3),
//! - adding a constraint appends one reflector (O(n)) instead of rotating all of J (O(n^2)),
//! - dropping one re-triangularises the QR from its position on, from the stored columns of V.
//!
//! The point and multipliers of an active set follow from the factors alone (GI section 4 with
//! `y = J^-1 x`): `y_1 = R^-T b_A`, `y_2 = -(Q^T L^-1 g)_2`, `x = L^-T Q y`,
//! `u = R^-1 (y_1 + (Q^T L^-1 g)_1)`.
//!
//! # Warm start
//!
//! The inequalities active at the previous solve of a problem of the same shape are the first guess
//! of the working set, factored together with the equalities in one pass. Then:
//!
//! 1. if the equality-constrained minimum on that set is feasible (to the tolerance the iterations
//!    stop at) and its multipliers are non-negative (no tolerance), it is the optimum (KKT) and the
//!    solve ends without an iteration ([`WarmStart::Accepted`]);
//! 2. otherwise guessed rows that are (numerically) dependent were left out when factoring, and the
//!    guessed inequality with the most negative multiplier is dropped, and the point re-solved, until
//!    all multipliers are non-negative. The pair is then an S-pair of GI (the minimum on its active
//!    set, dual feasible), from which the dual method converges like from the unconstrained minimum
//!    ([`WarmStart::Repaired`]);
//! 3. should that run fail (a degenerate step, no convergence, or infeasibility reported), the
//!    problem is solved again from a cold start, whose answer is returned ([`WarmStart::Restarted`]).
//!
//! A bad guess therefore costs time, never the answer. The cold start is the same code with an
//! empty guess: when the equality-constrained minimum is feasible (every tick of the scrape) it
//! ends after the factorisation, too.
//!
//! Written because clarabel, the maintained solver, needs more than the 0.5 ms/tick budget on our
//! 70-variable problem (figures in the crate README, `cargo bench -p humanoid-wbc`). All buffers
//! live in the solver and are reused: a solve of an unchanged shape does not allocate.

use super::{QpProblem, QpSolver};
use crate::WbcError;
use nalgebra::{DMatrix, DVector};

/// How the last solve started (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[non_exhaustive]
pub enum WarmStart {
    /// No guess tried: warm start off, the first solve of this shape, or an empty guess.
    #[default]
    Cold,
    /// The guessed working set was optimal as it stood (no iteration).
    Accepted,
    /// The guess was not optimal; the dual method iterated from its dual-feasible part.
    Repaired,
    /// The repaired run failed; the answer is a cold start's.
    Restarted,
}

/// The Goldfarb-Idnani solver with its workspace (see the module doc).
#[derive(Debug, Clone, Default)]
pub struct ActiveSetSolver {
    n: usize,
    m_eq: usize,
    m_in: usize,
    /// Per row of `[A_eq; C]`: `Some((k, a))` when the row is `a e_k` (a bound).
    unit: Vec<Option<(usize, f64)>>,
    /// Non-zeros counted per row while looking for bounds, and the column of the last one.
    nnz: Vec<usize>,
    last_nz: Vec<usize>,
    /// Rows of `[A_eq; C]` that are not bounds.
    dense: Vec<usize>,
    /// Equalities in the order they are factored, and the column of their last non-zero.
    eq_order: Vec<usize>,
    eq_end: Vec<usize>,
    /// Column r: row r of `[A_eq; C]` (filled for the rows that are not bounds).
    rows: DMatrix<f64>,
    /// One-sided right-hand sides: equality i is `a_i x = rhs[i]`; row i of C gives
    /// `c_i x >= rhs[m_eq + 2 i]` and `-c_i x >= rhs[m_eq + 2 i + 1]`.
    rhs: Vec<f64>,
    present: Vec<bool>,
    /// Cholesky factor of H (lower triangle; the upper holds leftovers of H).
    l: DMatrix<f64>,
    /// Column k of L is zero below row `l_end[k] - 1`.
    l_end: Vec<usize>,
    /// Column k: `L^-1 n` of the k-th active constraint.
    basis: DMatrix<f64>,
    /// Column k: Householder vector k (rows k..refl_end[k]).
    refl: DMatrix<f64>,
    refl_tau: Vec<f64>,
    refl_end: Vec<usize>,
    /// R of `V = Q [R; 0]` (top-left q x q).
    r: DMatrix<f64>,
    vc: Vec<f64>,
    d: Vec<f64>,
    z: Vec<f64>,
    rv: Vec<f64>,
    /// Multipliers of the active set, then the pending one of the constraint being added.
    u: Vec<f64>,
    work: Vec<f64>,
    active: Vec<usize>,
    is_active: Vec<bool>,
    guess: Vec<usize>,
    /// Try the previous active set first (on by default through [`ActiveSetSolver::new`]).
    pub warm_start: bool,
    /// Active-set changes in the last solve (iterations of the dual method, plus guessed
    /// inequalities dropped for a negative multiplier).
    pub last_iterations: usize,
    last_start: WarmStart,
}

const SOLVER: &str = "active-set";

/// A step or a new column shorter than this (relative to the vector it came from) counts as zero:
/// the constraint is dependent on the active set.
const DEPENDENT_REL: f64 = 1e2 * f64::EPSILON;
/// The same for a guessed row: a guess that close to dependent is left to the iterations.
const GUESS_DEPENDENT_REL: f64 = 1e-8;

/// Dot product with four accumulators (lets the compiler vectorise; the order of the sum differs
/// from a plain loop only by rounding).
#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0; 4];
    let chunks = n / 4;
    for c in 0..chunks {
        for l in 0..4 {
            acc[l] += a[4 * c + l] * b[4 * c + l];
        }
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for i in 4 * chunks..n {
        s += a[i] * b[i];
    }
    s
}

/// y += alpha x.
#[inline]
fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += alpha * xi;
    }
}

fn fail(reason: impl Into<String>) -> WbcError {
    WbcError::QpFailed {
        solver: SOLVER,
        reason: reason.into(),
    }
}

/// Feasibility tolerance of a one-sided constraint with right-hand side `rhs`.
#[inline]
fn feas_tol(rhs: f64) -> f64 {
    1e-9 * (1.0 + rhs.abs())
}

impl ActiveSetSolver {
    /// A solver with warm start on; buffers grow on the first solve.
    pub fn new() -> Self {
        Self {
            warm_start: true,
            ..Self::default()
        }
    }

    /// Indices (into the one-sided list: row i of C gives `2 i` for its lower bound and `2 i + 1`
    /// for its upper bound) of the inequalities active at the last solution.
    pub fn active_inequalities(&self) -> impl Iterator<Item = usize> + '_ {
        self.active
            .iter()
            .filter(|&&a| a >= self.m_eq)
            .map(move |&a| a - self.m_eq)
    }

    /// Sets the working-set guess of the next solve (one-sided indices as in
    /// [`ActiveSetSolver::active_inequalities`]), replacing the previous solution's. The guess is
    /// only used when warm start is on and the next problem has the shape of the last one solved;
    /// indices out of range, repeated, or of absent bounds are ignored.
    pub fn set_guess(&mut self, inequalities: &[usize]) {
        self.guess.clear();
        self.guess
            .extend(inequalities.iter().map(|&i| i + self.m_eq));
        self.guess.sort_unstable();
        self.guess.dedup();
    }

    /// How the last solve started.
    pub fn last_start(&self) -> WarmStart {
        self.last_start
    }

    /// The multipliers of the last solution, in the convention of [`QpProblem::kkt_residuals`]:
    /// `H x + g = A_eq^T y + C^T z`, with `z_i >= 0` where the lower bound of row i is active and
    /// `z_i <= 0` where its upper bound is.
    pub fn multipliers(&self, y_eq: &mut DVector<f64>, z_in: &mut DVector<f64>) {
        if y_eq.len() != self.m_eq {
            *y_eq = DVector::zeros(self.m_eq);
        }
        if z_in.len() != self.m_in {
            *z_in = DVector::zeros(self.m_in);
        }
        y_eq.fill(0.0);
        z_in.fill(0.0);
        for (k, &c) in self.active.iter().enumerate() {
            if c < self.m_eq {
                y_eq[c] = self.u[k];
            } else {
                let i = (c - self.m_eq) / 2;
                let sign = if (c - self.m_eq).is_multiple_of(2) {
                    1.0
                } else {
                    -1.0
                };
                z_in[i] += sign * self.u[k];
            }
        }
    }

    /// Row of `[A_eq; C]` and sign of one-sided constraint `c`.
    #[inline]
    fn row_sign(&self, c: usize) -> (usize, f64) {
        if c < self.m_eq {
            (c, 1.0)
        } else {
            let k = c - self.m_eq;
            (
                self.m_eq + k / 2,
                if k.is_multiple_of(2) { 1.0 } else { -1.0 },
            )
        }
    }

    fn load(&mut self, p: &QpProblem) {
        let n = p.n();
        let m_eq = p.a_eq.nrows();
        let m_in = p.c.nrows();
        let rows = m_eq + m_in;
        let total = m_eq + 2 * m_in;
        let same_shape =
            n == self.n && m_eq == self.m_eq && m_in == self.m_in && !self.l.is_empty();
        if !same_shape {
            self.unit = vec![None; rows];
            self.nnz = vec![0; rows];
            self.last_nz = vec![0; rows];
            self.dense = Vec::with_capacity(rows);
            self.eq_order = Vec::with_capacity(m_eq);
            self.eq_end = vec![0; m_eq];
            self.rows = DMatrix::zeros(n, rows);
            self.rhs = vec![0.0; total];
            self.present = vec![false; total];
            self.l = DMatrix::zeros(n, n);
            self.l_end = vec![0; n];
            self.basis = DMatrix::zeros(n, n);
            self.refl = DMatrix::zeros(n, n);
            self.refl_tau = vec![0.0; n];
            self.refl_end = vec![0; n];
            self.r = DMatrix::zeros(n, n);
            self.vc = vec![0.0; n];
            self.d = vec![0.0; n];
            self.z = vec![0.0; n];
            self.rv = vec![0.0; n];
            self.u = vec![0.0; n + 1];
            self.work = vec![0.0; n];
            self.active = Vec::with_capacity(n + 1);
            self.is_active = vec![false; total];
            self.guess.clear();
            self.guess.reserve(total);
        }
        self.n = n;
        self.m_eq = m_eq;
        self.m_in = m_in;
        // Bounds: rows with one non-zero (branch-free column-major scans, contiguous in A_eq and C).
        self.nnz.iter_mut().for_each(|c| *c = 0);
        for (offset, m) in [(0, &p.a_eq), (m_eq, &p.c)] {
            let (nnz, last) = (
                &mut self.nnz[offset..offset + m.nrows()],
                &mut self.last_nz[offset..offset + m.nrows()],
            );
            for k in 0..n {
                let col = &m.as_slice()[k * m.nrows()..(k + 1) * m.nrows()];
                for ((c, l), &a) in nnz.iter_mut().zip(last.iter_mut()).zip(col) {
                    let nz = a != 0.0;
                    *c += nz as usize;
                    *l = if nz { k } else { *l };
                }
            }
        }
        self.dense.clear();
        for r in 0..rows {
            self.unit[r] = if self.nnz[r] == 1 {
                let k = self.last_nz[r];
                let a = if r < m_eq {
                    p.a_eq[(r, k)]
                } else {
                    p.c[(r - m_eq, k)]
                };
                Some((k, a))
            } else {
                self.dense.push(r);
                None
            };
        }
        // Dense rows, transposed into contiguous columns.
        for k in 0..n {
            let (ca, cc) = (p.a_eq.column(k), p.c.column(k));
            for &r in &self.dense {
                self.rows[(k, r)] = if r < m_eq { ca[r] } else { cc[r - m_eq] };
            }
        }
        // Equalities in order of their last non-zero: for block-structured rows (the feet's, zero
        // on the contact forces) the reflectors stay inside the leading block.
        self.eq_order.clear();
        self.eq_order.extend(0..m_eq);
        for i in 0..m_eq {
            self.eq_end[i] = match self.unit[i] {
                Some((k, _)) => k,
                None => {
                    let col = &self.rows.as_slice()[i * n..(i + 1) * n];
                    col.iter().rposition(|&a| a != 0.0).unwrap_or(0)
                }
            };
        }
        // (insertion sort, stable, no allocation)
        for i in 1..m_eq {
            let mut j = i;
            while j > 0 && self.eq_end[self.eq_order[j - 1]] > self.eq_end[self.eq_order[j]] {
                self.eq_order.swap(j - 1, j);
                j -= 1;
            }
        }
        for i in 0..m_eq {
            self.rhs[i] = p.b_eq[i];
            self.present[i] = true;
        }
        for i in 0..m_in {
            let (lo, up) = (m_eq + 2 * i, m_eq + 2 * i + 1);
            self.rhs[lo] = p.c_lower[i];
            self.rhs[up] = -p.c_upper[i];
            self.present[lo] = p.c_lower[i].is_finite();
            self.present[up] = p.c_upper[i].is_finite();
        }
    }

    /// H = L L^T, right-looking by columns, skipping the zeros below each column's last non-zero
    /// (for a block-diagonal H the blocks factor independently).
    fn factor(&mut self, h: &DMatrix<f64>) -> Result<(), WbcError> {
        let n = self.n;
        self.l.copy_from(h);
        let a = self.l.as_mut_slice();
        for c in 0..n {
            let pivot = a[c * n + c];
            // (written so that a NaN pivot fails too)
            if pivot.partial_cmp(&(1e-14 * (1.0 + h[(c, c)].abs())))
                != Some(std::cmp::Ordering::Greater)
            {
                return Err(fail(format!(
                    "Hessian is not positive definite (pivot {pivot:e} at column {c})"
                )));
            }
            let lcc = pivot.sqrt();
            a[c * n + c] = lcc;
            let mut end = n;
            while end > c + 1 && a[c * n + end - 1] == 0.0 {
                end -= 1;
            }
            self.l_end[c] = end;
            for v in &mut a[c * n + c + 1..c * n + end] {
                *v /= lcc;
            }
            let (left, right) = a.split_at_mut((c + 1) * n);
            let col_c = &left[c * n..c * n + end];
            for k in c + 1..end {
                let akc = col_c[k];
                if akc != 0.0 {
                    let col_k = &mut right[(k - c - 1) * n..(k - c - 1) * n + end];
                    axpy(-akc, &col_c[k..end], &mut col_k[k..end]);
                }
            }
        }
        Ok(())
    }

    /// Solves L y = y in place for a y that is zero before `start`.
    fn forward(l: &DMatrix<f64>, l_end: &[usize], start: usize, y: &mut [f64]) {
        let n = y.len();
        let a = l.as_slice();
        for k in start..n {
            if y[k] != 0.0 {
                let col = &a[k * n..k * n + l_end[k]];
                let yk = y[k] / col[k];
                y[k] = yk;
                axpy(-yk, &col[k + 1..], &mut y[k + 1..l_end[k]]);
            }
        }
    }

    /// Solves L^T x = y in place.
    fn backward(l: &DMatrix<f64>, l_end: &[usize], y: &mut [f64]) {
        let n = y.len();
        let a = l.as_slice();
        for k in (0..n).rev() {
            let col = &a[k * n..k * n + l_end[k]];
            y[k] = (y[k] - dot(&col[k + 1..], &y[k + 1..l_end[k]])) / col[k];
        }
    }

    /// y <- Q^T y (reflectors 0..q in order).
    fn apply_qt(&self, q: usize, y: &mut [f64]) {
        let n = self.n;
        let h = self.refl.as_slice();
        for k in 0..q {
            let (tau, end) = (self.refl_tau[k], self.refl_end[k]);
            if tau != 0.0 {
                let v = &h[k * n + k..k * n + end];
                let s = tau * dot(v, &y[k..end]);
                axpy(-s, v, &mut y[k..end]);
            }
        }
    }

    /// y <- Q y (reflectors q-1..0).
    fn apply_q(&self, q: usize, y: &mut [f64]) {
        let n = self.n;
        let h = self.refl.as_slice();
        for k in (0..q).rev() {
            let (tau, end) = (self.refl_tau[k], self.refl_end[k]);
            if tau != 0.0 {
                let v = &h[k * n + k..k * n + end];
                let s = tau * dot(v, &y[k..end]);
                axpy(-s, v, &mut y[k..end]);
            }
        }
    }

    /// vc = L^-1 n_c, d = Q^T vc (q = the active set's size).
    fn load_candidate(&mut self, c: usize) {
        let n = self.n;
        let (row, sign) = self.row_sign(c);
        self.vc.iter_mut().for_each(|v| *v = 0.0);
        let start = match self.unit[row] {
            Some((k, a)) => {
                self.vc[k] = sign * a;
                k
            }
            None => {
                let col = &self.rows.as_slice()[row * n..(row + 1) * n];
                for (v, &a) in self.vc.iter_mut().zip(col) {
                    *v = sign * a;
                }
                col.iter().position(|&a| a != 0.0).unwrap_or(n)
            }
        };
        Self::forward(&self.l, &self.l_end, start, &mut self.vc);
        self.d.copy_from_slice(&self.vc);
        let mut d = std::mem::take(&mut self.d);
        self.apply_qt(self.active.len(), &mut d);
        self.d = d;
    }

    /// Householder reflector at position q that maps `y[q..]` onto `alpha e_q`; stores it and
    /// returns alpha (`y[q..]` is left untouched).
    fn make_reflector(&mut self, q: usize, y: &[f64]) -> f64 {
        let n = self.n;
        let mut end = n;
        while end > q && y[end - 1] == 0.0 {
            end -= 1;
        }
        let x0 = y[q];
        let tail: f64 = if end > q + 1 {
            dot(&y[q + 1..end], &y[q + 1..end])
        } else {
            0.0
        };
        if tail == 0.0 {
            self.refl_tau[q] = 0.0;
            self.refl_end[q] = q + 1;
            return x0;
        }
        let norm = (x0 * x0 + tail).sqrt();
        let alpha = if x0 >= 0.0 { -norm } else { norm };
        let col = &mut self.refl.as_mut_slice()[q * n..(q + 1) * n];
        col[q] = x0 - alpha;
        col[q + 1..end].copy_from_slice(&y[q + 1..end]);
        // v^T v = (x0 - alpha)^2 + tail = 2 norm (norm + |x0|)
        self.refl_tau[q] = 1.0 / (norm * (norm + x0.abs()));
        self.refl_end[q] = end;
        alpha
    }

    /// Appends constraint `c` whose `vc` and `d` are loaded, if it is independent of the active set
    /// (the part of d outside R's columns longer than `rel` times vc). Returns whether it was added.
    fn push_active(&mut self, c: usize, rel: f64) -> bool {
        let (n, q) = (self.n, self.active.len());
        if q >= n {
            return false;
        }
        let vnorm = dot(&self.vc, &self.vc).sqrt();
        let d = std::mem::take(&mut self.d);
        let alpha = self.make_reflector(q, &d);
        let ok = alpha.abs() > rel * vnorm && alpha.is_finite();
        if ok {
            self.r.view_mut((0, q), (q, 1)).copy_from_slice(&d[..q]);
            self.r[(q, q)] = alpha;
            self.basis.column_mut(q).copy_from_slice(&self.vc);
            self.active.push(c);
            self.is_active[c] = true;
        }
        self.d = d;
        ok
    }

    /// Removes the constraint at active position `pos`; its multiplier and those after it (the
    /// pending one included) shift down; the QR is recomputed from `pos` on from the stored columns.
    fn drop_active(&mut self, pos: usize) {
        let q = self.active.len();
        let c = self.active.remove(pos);
        self.is_active[c] = false;
        for i in pos..q {
            self.u[i] = self.u[i + 1];
        }
        self.u[q] = 0.0;
        for k in pos..q - 1 {
            let (left, right) = self.basis.as_mut_slice().split_at_mut((k + 1) * self.n);
            left[k * self.n..].copy_from_slice(&right[..self.n]);
        }
        let mut y = std::mem::take(&mut self.work);
        for k in pos..q - 1 {
            y.copy_from_slice(self.basis.column(k).as_slice());
            self.apply_qt(k, &mut y);
            let alpha = self.make_reflector(k, &y);
            self.r.view_mut((0, k), (k, 1)).copy_from_slice(&y[..k]);
            self.r[(k, k)] = alpha;
        }
        self.work = y;
    }

    /// The minimum on the active set and its multipliers from the factors (module doc).
    fn solve_on_active(&mut self, g: &DVector<f64>, x: &mut DVector<f64>) {
        let q = self.active.len();
        // h = Q^T L^-1 g
        let mut h = std::mem::take(&mut self.work);
        h.copy_from_slice(g.as_slice());
        let start = h.iter().position(|&v| v != 0.0).unwrap_or(self.n);
        Self::forward(&self.l, &self.l_end, start, &mut h);
        self.apply_qt(q, &mut h);
        // y_1 = R^-T b_A into rv
        for k in 0..q {
            let mut s = self.rhs[self.active[k]];
            for i in 0..k {
                s -= self.r[(i, k)] * self.rv[i];
            }
            self.rv[k] = s / self.r[(k, k)];
        }
        // u = R^-1 (y_1 + h_1)
        for k in (0..q).rev() {
            let mut s = self.rv[k] + h[k];
            for j in k + 1..q {
                s -= self.r[(k, j)] * self.u[j];
            }
            self.u[k] = s / self.r[(k, k)];
        }
        // x = L^-T Q [y_1; -h_2]
        let y = x.as_mut_slice();
        y[..q].copy_from_slice(&self.rv[..q]);
        for k in q..self.n {
            y[k] = -h[k];
        }
        self.apply_q(q, y);
        Self::backward(&self.l, &self.l_end, y);
        self.work = h;
    }

    /// Slack of one-sided constraint c at x (>= 0 when satisfied).
    #[inline]
    fn slack(&self, c: usize, x: &[f64]) -> f64 {
        let (row, sign) = self.row_sign(c);
        let cx = match self.unit[row] {
            Some((k, a)) => a * x[k],
            None => dot(&self.rows.as_slice()[row * self.n..(row + 1) * self.n], x),
        };
        sign * cx - self.rhs[c]
    }

    /// Most violated inactive inequality (GI's choice), by slack.
    fn most_violated(&self, x: &[f64]) -> Option<usize> {
        let mut best: Option<(usize, f64)> = None;
        for i in 0..self.m_in {
            let (lo, up) = (self.m_eq + 2 * i, self.m_eq + 2 * i + 1);
            let row = self.m_eq + i;
            let cx = match self.unit[row] {
                Some((k, a)) => a * x[k],
                None => dot(&self.rows.as_slice()[row * self.n..(row + 1) * self.n], x),
            };
            for (c, s) in [(lo, cx - self.rhs[lo]), (up, -cx - self.rhs[up])] {
                if self.present[c]
                    && !self.is_active[c]
                    && s < -feas_tol(self.rhs[c])
                    && best.is_none_or(|(_, bs)| s < bs)
                {
                    best = Some((c, s));
                }
            }
        }
        best.map(|b| b.0)
    }

    /// One run of the method from the equalities plus, with `use_guess`, the guessed working set.
    fn run(
        &mut self,
        p: &QpProblem,
        x: &mut DVector<f64>,
        use_guess: bool,
    ) -> Result<WarmStart, WbcError> {
        let n = self.n;
        self.active.clear();
        self.is_active.iter_mut().for_each(|a| *a = false);
        self.u.iter_mut().for_each(|u| *u = 0.0);
        self.last_iterations = 0;
        for e in 0..self.m_eq {
            let i = self.eq_order[e];
            self.load_candidate(i);
            if !self.push_active(i, DEPENDENT_REL) {
                return Err(fail(format!(
                    "equality {i} is linearly dependent on the others"
                )));
            }
        }
        let mut repaired = false;
        if use_guess {
            for k in 0..self.guess.len() {
                let c = self.guess[k];
                if c >= self.rhs.len() || !self.present[c] || self.is_active[c] {
                    continue;
                }
                self.load_candidate(c);
                if !self.push_active(c, GUESS_DEPENDENT_REL) {
                    repaired = true;
                }
            }
        }
        self.solve_on_active(&p.g, x);
        if use_guess {
            // Drop guessed inequalities with negative multipliers until the pair is dual feasible.
            // No tolerance: a multiplier of -1e-7 on a contact force whose curvature is the 1e-6
            // regularisation is 0.1 N off the optimum (GI's own steps keep u >= 0 exactly).
            loop {
                let mut worst: Option<(usize, f64)> = None;
                for k in self.m_eq..self.active.len() {
                    if self.u[k] < 0.0 && worst.is_none_or(|(_, w)| self.u[k] < w) {
                        worst = Some((k, self.u[k]));
                    }
                }
                let Some((pos, _)) = worst else { break };
                self.drop_active(pos);
                self.last_iterations += 1;
                repaired = true;
                self.solve_on_active(&p.g, x);
            }
        }
        let max_iter = 10 * (n + self.rhs.len()) + 100;
        let mut iterated = false;
        'outer: while let Some(c) = self.most_violated(x.as_slice()) {
            iterated = true;
            let iq0 = self.active.len();
            self.u[iq0] = 0.0;
            loop {
                self.last_iterations += 1;
                if self.last_iterations > max_iter {
                    return Err(fail(format!(
                        "no convergence after {max_iter} active-set changes"
                    )));
                }
                let iq = self.active.len();
                self.load_candidate(c);
                // Dual step r = R^-1 d_1.
                for i in (0..iq).rev() {
                    let mut s = self.d[i];
                    for k in i + 1..iq {
                        s -= self.r[(i, k)] * self.rv[k];
                    }
                    self.rv[i] = s / self.r[(i, i)];
                }
                // Primal step z = L^-T Q [0; d_2], and z^T n_c = |d_2|^2.
                let d2: f64 = dot(&self.d[iq..], &self.d[iq..]);
                let vn = dot(&self.vc, &self.vc);
                let has_step = d2 > (DEPENDENT_REL * DEPENDENT_REL) * vn;
                if has_step {
                    let mut z = std::mem::take(&mut self.z);
                    z[..iq].iter_mut().for_each(|v| *v = 0.0);
                    z[iq..].copy_from_slice(&self.d[iq..]);
                    self.apply_q(iq, &mut z);
                    Self::backward(&self.l, &self.l_end, &mut z);
                    self.z = z;
                }
                let mut t1 = f64::INFINITY;
                let mut leave = None;
                for k in 0..iq {
                    if self.active[k] >= self.m_eq && self.rv[k] > 0.0 {
                        let t = self.u[k] / self.rv[k];
                        if t < t1 {
                            t1 = t;
                            leave = Some(k);
                        }
                    }
                }
                let s = self.slack(c, x.as_slice());
                let t2 = if has_step { -s / d2 } else { f64::INFINITY };
                if t1.is_infinite() && t2.is_infinite() {
                    return Err(fail(format!(
                        "infeasible: inequality {} cannot be satisfied",
                        c - self.m_eq
                    )));
                }
                let t = t1.min(t2);
                if t2.is_finite() {
                    axpy(t, &self.z, x.as_mut_slice());
                }
                for k in 0..iq {
                    self.u[k] -= t * self.rv[k];
                }
                self.u[iq] += t;
                if t2.is_finite() && t2 <= t1 {
                    // (the pending multiplier u[iq] becomes the new constraint's)
                    if !self.push_active(c, DEPENDENT_REL) {
                        return Err(fail(format!(
                            "degenerate: inequality {} is dependent on the active set",
                            c - self.m_eq
                        )));
                    }
                    continue 'outer;
                }
                if let Some(pos) = leave {
                    self.drop_active(pos);
                }
            }
        }
        if iterated {
            // The point and multipliers of the final active set from the factors, free of the
            // rounding the steps accumulated.
            self.solve_on_active(&p.g, x);
        }
        Ok(if !use_guess {
            WarmStart::Cold
        } else if repaired || iterated {
            WarmStart::Repaired
        } else {
            WarmStart::Accepted
        })
    }
}

impl QpSolver for ActiveSetSolver {
    fn name(&self) -> &'static str {
        SOLVER
    }

    fn iterations(&self) -> usize {
        self.m_eq + self.last_iterations
    }

    fn solve(&mut self, p: &QpProblem, x: &mut DVector<f64>) -> Result<(), WbcError> {
        p.validate()?;
        self.load(p);
        self.factor(&p.h)?;
        if x.len() != self.n {
            *x = DVector::zeros(self.n);
        }
        let use_guess = self.warm_start && !self.guess.is_empty();
        let result = match self.run(p, x, use_guess) {
            Err(_) if use_guess => self.run(p, x, false).map(|_| WarmStart::Restarted),
            r => r,
        };
        self.guess.clear();
        match result {
            Ok(start) => {
                self.last_start = start;
                let m_eq = self.m_eq;
                self.guess
                    .extend(self.active.iter().copied().filter(|&a| a >= m_eq));
                self.guess.sort_unstable();
                Ok(())
            }
            Err(e) => {
                self.last_start = WarmStart::Cold;
                Err(e)
            }
        }
    }
}
