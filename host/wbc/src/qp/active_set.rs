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

fn fail(reason: impl Into<String>) -> WbcError {
    WbcError::QpFailed { solver: SOLVER, reason: reason.into() }
}

impl ActiveSetSolver {
    /// A solver with warm start on; buffers grow on the first solve.
    pub fn new() -> Self {
        Self { warm_start: true, ..Self::default() }
    }

    /// Indices (into the one-sided list: row i of C gives `2 i` for its lower bound and `2 i + 1`
    /// for its upper bound) of the inequalities active at the last solution.
    pub fn active_inequalities(&self) -> impl Iterator<Item = usize> + '_ {
        self.active.iter().filter(|&&a| a >= self.m_eq).map(move |&a| a - self.m_eq)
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
            self.rhs[i] = p.b_eq[i];
            self.present[i] = true;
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
            self.present[lo] = p.c_lower[i].is_finite();
            self.present[up] = p.c_upper[i].is_finite();
        }
        if !same_shape {
            self.prev_active.clear();
        }
    }

    /// H = L L^T in place in `j` (lower triangle), then J = L^-T (upper triangular).
    fn factor(&mut self, h: &DMatrix<f64>) -> Result<(), WbcError> {
        let n = self.n;
        let a = &mut self.j;
        a.copy_from(h);
        for c in 0..n {
            let pivot = a[(c, c)];
            if !(pivot > 1e-14 * (1.0 + h[(c, c)].abs())) {
                return Err(fail(format!("Hessian is not positive definite (pivot {pivot:e} at column {c})")));
            }
            let lcc = pivot.sqrt();
            a[(c, c)] = lcc;
            for i in c + 1..n {
                a[(i, c)] /= lcc;
            }
            for k in c + 1..n {
                let akc = a[(k, c)];
                if akc != 0.0 {
                    for i in k..n {
                        let v = a[(i, c)] * akc;
                        a[(i, k)] -= v;
                    }
                }
            }
        }
        // Invert L column by column (forward substitution) into the upper triangle of R, then
        // store J = L^-T in `j`.
        let r = &mut self.r;
        r.fill(0.0);
        for c in 0..n {
            // y = L^-1 e_c, stored as row c of J (J[c][i] = y_i).
            r[(c, c)] = 1.0 / a[(c, c)];
            for i in c + 1..n {
                let mut s = 0.0;
                for k in c..i {
                    s += a[(i, k)] * r[(c, k)];
                }
                r[(c, i)] = -s / a[(i, i)];
            }
        }
        std::mem::swap(&mut self.j, &mut self.r);
        self.r.fill(0.0);
        Ok(())
    }

    fn load_normal(&mut self, c: usize) {
        for k in 0..self.n {
            self.np[k] = self.normals[(k, c)];
        }
    }

    /// d = J^T n_p.
    fn compute_d(&mut self) {
        for k in 0..self.n {
            self.d[k] = self.j.column(k).iter().zip(&self.np).map(|(a, b)| a * b).sum();
        }
    }

    /// z = J_2 d_2 (primal step direction), r = R^-1 d_1 (dual step direction).
    fn update_z_r(&mut self) {
        let (n, iq) = (self.n, self.active.len());
        self.z.iter_mut().for_each(|v| *v = 0.0);
        for k in iq..n {
            let dk = self.d[k];
            if dk != 0.0 {
                for (zi, jik) in self.z.iter_mut().zip(self.j.column(k).iter()) {
                    *zi += jik * dk;
                }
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
            let h = cc.hypot(ss);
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
            for k in 0..n {
                let t1 = self.j[(k, jj - 1)];
                let t2 = self.j[(k, jj)];
                let a = t1 * cc + t2 * ss;
                self.j[(k, jj - 1)] = a;
                self.j[(k, jj)] = xny * (t1 + a) - t2;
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
            let h = cc.hypot(ss);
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
            for k in 0..n {
                let t1 = self.j[(k, jj)];
                let t2 = self.j[(k, jj + 1)];
                let a = t1 * cc + t2 * ss;
                self.j[(k, jj)] = a;
                self.j[(k, jj + 1)] = xny * (a + t1) - t2;
            }
        }
    }

    fn slack(&self, c: usize, x: &DVector<f64>) -> f64 {
        self.normals.column(c).dot(x) - self.rhs[c]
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

    fn solve(&mut self, p: &QpProblem, x: &mut DVector<f64>) -> Result<(), WbcError> {
        p.validate()?;
        self.load(p);
        self.factor(&p.h)?;
        let n = self.n;
        if x.len() != n {
            *x = DVector::zeros(n);
        }
        // Unconstrained minimum x = -H^-1 g = -J J^T g.
        self.np.iter_mut().zip(p.g.iter()).for_each(|(a, b)| *a = *b);
        self.compute_d();
        for i in 0..n {
            x[i] = -(0..n).map(|k| self.j[(i, k)] * self.d[k]).sum::<f64>();
        }
        self.active.clear();
        self.is_active.iter_mut().for_each(|a| *a = false);
        self.u.iter_mut().for_each(|u| *u = 0.0);
        self.r_norm = 1.0;
        self.last_iterations = 0;
        for i in 0..self.m_eq {
            self.load_normal(i);
            self.compute_d();
            self.update_z_r();
            let iq = self.active.len();
            let zn: f64 = self.z.iter().zip(&self.np).map(|(a, b)| a * b).sum();
            let t2 = if zn.abs() > 1e-14 { -self.slack(i, x) / zn } else { 0.0 };
            for k in 0..n {
                x[k] += t2 * self.z[k];
            }
            self.u[iq] = t2;
            for k in 0..iq {
                self.u[k] -= t2 * self.rv[k];
            }
            if !self.add_constraint(i) {
                return Err(fail(format!("equality {i} is linearly dependent on the others")));
            }
        }
        let max_iter = 10 * (n + self.rhs.len()) + 100;
        'outer: while let Some(c) = self.most_violated(x) {
            let iq0 = self.active.len();
            self.u[iq0] = 0.0;
            loop {
                self.last_iterations += 1;
                if self.last_iterations > max_iter {
                    return Err(fail(format!("no convergence after {max_iter} active-set changes")));
                }
                let iq = self.active.len();
                self.load_normal(c);
                self.compute_d();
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
                let zz: f64 = self.z.iter().map(|v| v * v).sum();
                let zn: f64 = self.z.iter().zip(&self.np).map(|(a, b)| a * b).sum();
                let s = self.slack(c, x);
                let t2 = if zz > 1e-24 && zn > 0.0 { -s / zn } else { f64::INFINITY };
                if t1.is_infinite() && t2.is_infinite() {
                    return Err(fail(format!("infeasible: inequality {} cannot be satisfied", c - self.m_eq)));
                }
                let t = t1.min(t2);
                if t2.is_finite() {
                    for k in 0..n {
                        x[k] += t * self.z[k];
                    }
                }
                for k in 0..iq {
                    self.u[k] -= t * self.rv[k];
                }
                self.u[iq] += t;
                if t2.is_finite() && t2 <= t1 {
                    if !self.add_constraint(c) {
                        return Err(fail(format!("degenerate: inequality {} is dependent on the active set", c - self.m_eq)));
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
        self.prev_active.extend(self.active.iter().copied().filter(|&a| a >= m_eq));
        Ok(())
    }
}
