//! Dense dual active-set QP solver after Goldfarb & Idnani, "A numerically stable dual method for
//! solving strictly convex quadratic programs", Math. Programming 27 (1983), in the factored form of
//! their section 4 (J = L^-T Q, R upper triangular, updated by Givens rotations when a constraint
//! enters or leaves the active set).
//!
//! Written because clarabel, the maintained solver, needs more than the 0.5 ms/tick budget on our
//! 70-variable problem (figures in the crate README, `cargo bench -p humanoid-wbc`). Warm start: the
//! constraints active at the previous solve are tried first when the problem has the same shape.
//! All buffers live in the solver and are reused: a solve of an unchanged shape does not allocate.

use super::{QpProblem, QpSolver};
use crate::WbcError;
use nalgebra::{DMatrix, DVector};

/// The Goldfarb-Idnani solver with its workspace (see the module doc).
#[derive(Debug, Clone, Default)]
pub struct ActiveSetSolver {
    n: usize,
    m_eq: usize,
    /// Columns: equality normals (a_i . x = b_i), then one-sided inequality normals (n_k . x >= b_k).
    normals: DMatrix<f64>,
    rhs: Vec<f64>,
    present: Vec<bool>,
    /// For a normal that is +-e_i (a bound): (i, sign); the slack and d = J^T n then cost O(1), O(n).
    unit: Vec<Option<(usize, f64)>>,
    j: DMatrix<f64>,
    r: DMatrix<f64>,
    d: Vec<f64>,
    z: Vec<f64>,
    rv: Vec<f64>,
    u: Vec<f64>,
    np: Vec<f64>,
    active: Vec<usize>,
    is_active: Vec<bool>,
    prev_active: Vec<usize>,
    r_norm: f64,
    /// Try the previous active set first (on by default through [`ActiveSetSolver::new`]).
    pub warm_start: bool,
    /// Active-set changes in the last solve.
    pub last_iterations: usize,
}

const SOLVER: &str = "active-set";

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

    fn load(&mut self, p: &QpProblem) {
        let n = p.n();
        let m_eq = p.a_eq.nrows();
        let m_one = 2 * p.c.nrows();
        let total = m_eq + m_one;
        let same_shape = n == self.n && m_eq == self.m_eq && total == self.rhs.len();
        if !same_shape {
            self.normals = DMatrix::zeros(n, total);
            self.rhs = vec![0.0; total];
            self.present = vec![false; total];
            self.unit = vec![None; total];
            self.j = DMatrix::zeros(n, n);
            self.r = DMatrix::zeros(n, n);
            self.d = vec![0.0; n];
            self.z = vec![0.0; n];
            self.rv = vec![0.0; n + 1];
            self.u = vec![0.0; n + 1];
            self.np = vec![0.0; n];
            self.active = Vec::with_capacity(n + 1);
            self.is_active = vec![false; total];
            self.prev_active = Vec::with_capacity(n + 1);
        }
        self.n = n;
        self.m_eq = m_eq;
        for i in 0..m_eq {
            for k in 0..n {
                self.normals[(k, i)] = p.a_eq[(i, k)];
            }
            // (rows of A_eq are strided in column-major storage; m_eq is small)
            self.rhs[i] = p.b_eq[i];
            self.present[i] = true;
            self.unit[i] = None;
        }
        for i in 0..p.c.nrows() {
            let (lo, up) = (m_eq + 2 * i, m_eq + 2 * i + 1);
            for k in 0..n {
                let c = p.c[(i, k)];
                self.normals[(k, lo)] = c;
                self.normals[(k, up)] = -c;
            }
            self.rhs[lo] = p.c_lower[i];
            self.rhs[up] = -p.c_upper[i];
            let row = p.c.row(i);
            let mut single = None;
            let mut count = 0;
            for k in 0..n {
                if row[k] != 0.0 {
                    count += 1;
                    single = Some(k);
                }
            }
            let unit = match (count, single) {
                (1, Some(k)) if row[k] == 1.0 => Some(k),
                _ => None,
            };
            self.unit[lo] = unit.map(|k| (k, 1.0));
            self.unit[up] = unit.map(|k| (k, -1.0));
            self.present[lo] = p.c_lower[i].is_finite();
            self.present[up] = p.c_upper[i].is_finite();
        }
        if !same_shape {
            self.prev_active.clear();
        }
    }

    /// H = L L^T (right-looking, column slices), then J = L^-T (upper triangular), the start of
    /// Goldfarb-Idnani's factored form.
    fn factor(&mut self, h: &DMatrix<f64>) -> Result<(), WbcError> {
        let n = self.n;
        let l = &mut self.r;
        l.copy_from(h);
        {
            let a = l.as_mut_slice();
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
                for v in &mut a[c * n + c + 1..(c + 1) * n] {
                    *v /= lcc;
                }
                let (left, right) = a.split_at_mut((c + 1) * n);
                let col_c = &left[c * n..(c + 1) * n];
                for k in c + 1..n {
                    let akc = col_c[k];
                    if akc != 0.0 {
                        let col_k = &mut right[(k - c - 1) * n..(k - c) * n];
                        for i in k..n {
                            col_k[i] -= col_c[i] * akc;
                        }
                    }
                }
            }
        }
        // J = L^-T: column c of L^-1 by column-oriented forward substitution, written as row c of J.
        let a = self.r.as_slice();
        let j = self.j.as_mut_slice();
        j.iter_mut().for_each(|v| *v = 0.0);
        let y = &mut self.z;
        for c in 0..n {
            y.iter_mut().for_each(|v| *v = 0.0);
            y[c] = 1.0;
            for k in c..n {
                let col = &a[k * n..(k + 1) * n];
                let yk = y[k] / col[k];
                y[k] = yk;
                if yk != 0.0 {
                    for i in k + 1..n {
                        y[i] -= col[i] * yk;
                    }
                }
            }
            for i in c..n {
                j[i * n + c] = y[i];
            }
        }
        self.r.fill(0.0);
        Ok(())
    }

    fn load_normal(&mut self, c: usize) {
        for k in 0..self.n {
            self.np[k] = self.normals[(k, c)];
        }
    }

    /// d = J^T n_p (for constraint `c`, or for the loaded `np` when `c` is `None`).
    fn compute_d(&mut self, c: Option<usize>) {
        if let Some((i, sign)) = c.and_then(|c| self.unit[c]) {
            for k in 0..self.n {
                self.d[k] = sign * self.j[(i, k)];
            }
            return;
        }
        let n = self.n;
        let j = self.j.as_slice();
        for k in 0..n {
            self.d[k] = dot(&j[k * n..(k + 1) * n], &self.np);
        }
    }

    /// z = J_2 d_2 (primal step direction), r = R^-1 d_1 (dual step direction).
    fn update_z_r(&mut self) {
        let (n, iq) = (self.n, self.active.len());
        self.z.iter_mut().for_each(|v| *v = 0.0);
        let j = self.j.as_slice();
        for k in iq..n {
            let dk = self.d[k];
            if dk != 0.0 {
                axpy(dk, &j[k * n..(k + 1) * n], &mut self.z);
            }
        }
        for i in (0..iq).rev() {
            let mut s = self.d[i];
            for k in i + 1..iq {
                s -= self.r[(i, k)] * self.rv[k];
            }
            self.rv[i] = s / self.r[(i, i)];
        }
    }

    /// Givens rotations that zero d[iq+1..] into d[iq], applied to J; appends column d[..=iq] to R.
    fn add_constraint(&mut self, c: usize) -> bool {
        let n = self.n;
        let iq = self.active.len();
        for jj in (iq + 1..n).rev() {
            let (mut cc, mut ss) = (self.d[jj - 1], self.d[jj]);
            let h = (cc * cc + ss * ss).sqrt();
            if h == 0.0 {
                continue;
            }
            self.d[jj] = 0.0;
            ss /= h;
            cc /= h;
            if cc < 0.0 {
                cc = -cc;
                ss = -ss;
                self.d[jj - 1] = -h;
            } else {
                self.d[jj - 1] = h;
            }
            let xny = ss / (1.0 + cc);
            let (left, right) = self.j.as_mut_slice().split_at_mut(jj * n);
            let (c0, c1) = (&mut left[(jj - 1) * n..], &mut right[..n]);
            for (a0, a1) in c0.iter_mut().zip(c1.iter_mut()) {
                let (t1, t2) = (*a0, *a1);
                let a = t1 * cc + t2 * ss;
                *a0 = a;
                *a1 = xny * (t1 + a) - t2;
            }
        }
        for i in 0..=iq {
            self.r[(i, iq)] = self.d[i];
        }
        if self.d[iq].abs() <= f64::EPSILON * self.r_norm.max(1.0) * 10.0 {
            for i in 0..=iq {
                self.r[(i, iq)] = 0.0;
            }
            return false;
        }
        self.r_norm = self.r_norm.max(self.d[iq].abs());
        self.active.push(c);
        self.is_active[c] = true;
        true
    }

    /// Removes the constraint at active position `pos` (its multiplier and R column shift out; the
    /// pending multiplier u[iq] moves down with them), re-triangularising R and rotating J.
    fn drop_constraint(&mut self, pos: usize) {
        let n = self.n;
        let iq = self.active.len();
        let c = self.active.remove(pos);
        self.is_active[c] = false;
        for i in pos..iq {
            self.u[i] = self.u[i + 1];
            for jr in 0..n {
                self.r[(jr, i)] = if i + 1 < iq { self.r[(jr, i + 1)] } else { 0.0 };
            }
        }
        self.u[iq] = 0.0;
        let iq = iq - 1;
        for jj in pos..iq {
            let (mut cc, mut ss) = (self.r[(jj, jj)], self.r[(jj + 1, jj)]);
            let h = (cc * cc + ss * ss).sqrt();
            if h == 0.0 {
                continue;
            }
            cc /= h;
            ss /= h;
            self.r[(jj + 1, jj)] = 0.0;
            if cc < 0.0 {
                self.r[(jj, jj)] = -h;
                cc = -cc;
                ss = -ss;
            } else {
                self.r[(jj, jj)] = h;
            }
            let xny = ss / (1.0 + cc);
            for k in jj + 1..iq {
                let t1 = self.r[(jj, k)];
                let t2 = self.r[(jj + 1, k)];
                let a = t1 * cc + t2 * ss;
                self.r[(jj, k)] = a;
                self.r[(jj + 1, k)] = xny * (t1 + a) - t2;
            }
            let (left, right) = self.j.as_mut_slice().split_at_mut((jj + 1) * n);
            let (c0, c1) = (&mut left[jj * n..], &mut right[..n]);
            for (a0, a1) in c0.iter_mut().zip(c1.iter_mut()) {
                let (t1, t2) = (*a0, *a1);
                let a = t1 * cc + t2 * ss;
                *a0 = a;
                *a1 = xny * (a + t1) - t2;
            }
        }
    }

    fn slack(&self, c: usize, x: &DVector<f64>) -> f64 {
        match self.unit[c] {
            Some((i, sign)) => sign * x[i] - self.rhs[c],
            None => {
                dot(
                    &self.normals.as_slice()[c * self.n..(c + 1) * self.n],
                    x.as_slice(),
                ) - self.rhs[c]
            }
        }
    }

    /// Most violated inactive inequality, previous active set first when warm starting.
    fn most_violated(&self, x: &DVector<f64>) -> Option<usize> {
        let tol = |c: usize| 1e-9 * (1.0 + self.rhs[c].abs());
        let pick = |iter: &mut dyn Iterator<Item = usize>| {
            let mut best: Option<(usize, f64)> = None;
            for c in iter {
                if !self.present[c] || self.is_active[c] {
                    continue;
                }
                let s = self.slack(c, x);
                if s < -tol(c) && best.is_none_or(|(_, bs)| s < bs) {
                    best = Some((c, s));
                }
            }
            best.map(|b| b.0)
        };
        if self.warm_start {
            if let Some(c) = pick(&mut self.prev_active.iter().copied()) {
                return Some(c);
            }
        }
        pick(&mut (self.m_eq..self.rhs.len()))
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
        let n = self.n;
        if x.len() != n {
            *x = DVector::zeros(n);
        }
        // Unconstrained minimum x = -H^-1 g = -J J^T g.
        self.np
            .iter_mut()
            .zip(p.g.iter())
            .for_each(|(a, b)| *a = *b);
        self.compute_d(None);
        x.fill(0.0);
        for k in 0..n {
            axpy(
                -self.d[k],
                &self.j.as_slice()[k * n..(k + 1) * n],
                x.as_mut_slice(),
            );
        }
        self.active.clear();
        self.is_active.iter_mut().for_each(|a| *a = false);
        self.u.iter_mut().for_each(|u| *u = 0.0);
        self.r_norm = 1.0;
        self.last_iterations = 0;
        for i in 0..self.m_eq {
            self.load_normal(i);
            self.compute_d(Some(i));
            self.update_z_r();
            let iq = self.active.len();
            let zn = dot(&self.z, &self.np);
            let t2 = if zn.abs() > 1e-14 {
                -self.slack(i, x) / zn
            } else {
                0.0
            };
            axpy(t2, &self.z, x.as_mut_slice());
            self.u[iq] = t2;
            for k in 0..iq {
                self.u[k] -= t2 * self.rv[k];
            }
            if !self.add_constraint(i) {
                return Err(fail(format!(
                    "equality {i} is linearly dependent on the others"
                )));
            }
        }
        let max_iter = 10 * (n + self.rhs.len()) + 100;
        'outer: while let Some(c) = self.most_violated(x) {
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
                self.load_normal(c);
                self.compute_d(Some(c));
                self.update_z_r();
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
                let zz = dot(&self.z, &self.z);
                let zn = dot(&self.z, &self.np);
                let s = self.slack(c, x);
                let t2 = if zz > 1e-24 && zn > 0.0 {
                    -s / zn
                } else {
                    f64::INFINITY
                };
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
                    if !self.add_constraint(c) {
                        return Err(fail(format!(
                            "degenerate: inequality {} is dependent on the active set",
                            c - self.m_eq
                        )));
                    }
                    continue 'outer;
                }
                if let Some(pos) = leave {
                    self.drop_constraint(pos);
                }
            }
        }
        self.prev_active.clear();
        let m_eq = self.m_eq;
        self.prev_active
            .extend(self.active.iter().copied().filter(|&a| a >= m_eq));
        Ok(())
    }
}
