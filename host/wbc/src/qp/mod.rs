//! The quadratic program solved every control tick, its solvers and its file format.
//!
//! Form (dense):
//!
//! ```text
//! minimise   1/2 x^T H x + g^T x
//! subject to A_eq x  = b_eq
//!            c_lower <= C x <= c_upper      (an infinite bound is absent)
//! ```
//!
//! Two solvers implement [`QpSolver`]: [`ClarabelSolver`] (the maintained interior-point solver, the
//! reference) and [`ActiveSetSolver`] (our dense Goldfarb-Idnani dual active-set solver, in
//! range-space form, warm-started from the previous tick's active set, no allocation per solve;
//! written because clarabel misses the 0.5 ms/tick budget; see the crate README for both figures).
//! Both report their multipliers, so a solution can be checked against the KKT conditions
//! ([`QpProblem::kkt_residuals`]).

mod active_set;
mod clarabel_adapter;
mod export;

pub use active_set::{ActiveSetSolver, WarmStart};
pub use clarabel_adapter::ClarabelSolver;
pub use export::{read_recorded, write_recorded, RecordedQp, FORMAT_VERSION};

use crate::WbcError;
use nalgebra::{DMatrix, DVector};

/// A dense convex QP (see the module doc for the form).
#[derive(Debug, Clone, PartialEq)]
pub struct QpProblem {
    /// Hessian H (n x n, symmetric positive definite for the active-set solver).
    pub h: DMatrix<f64>,
    /// Linear cost g (n).
    pub g: DVector<f64>,
    /// Equality rows A_eq (m_eq x n).
    pub a_eq: DMatrix<f64>,
    /// Equality right-hand side (m_eq).
    pub b_eq: DVector<f64>,
    /// Inequality rows C (m_in x n).
    pub c: DMatrix<f64>,
    /// Lower bounds of C x (`-inf` for none).
    pub c_lower: DVector<f64>,
    /// Upper bounds of C x (`+inf` for none).
    pub c_upper: DVector<f64>,
}

impl QpProblem {
    /// An empty problem with `n` variables, `m_eq` equalities and `m_in` inequalities (all zero,
    /// inequality bounds infinite).
    pub fn zeros(n: usize, m_eq: usize, m_in: usize) -> Self {
        Self {
            h: DMatrix::zeros(n, n),
            g: DVector::zeros(n),
            a_eq: DMatrix::zeros(m_eq, n),
            b_eq: DVector::zeros(m_eq),
            c: DMatrix::zeros(m_in, n),
            c_lower: DVector::from_element(m_in, f64::NEG_INFINITY),
            c_upper: DVector::from_element(m_in, f64::INFINITY),
        }
    }

    /// Number of variables.
    pub fn n(&self) -> usize {
        self.g.len()
    }

    /// Checks dimensions and values (NaN anywhere, lower above upper).
    pub fn validate(&self) -> Result<(), WbcError> {
        let n = self.n();
        let dims = [
            ("H rows", self.h.nrows(), n),
            ("H cols", self.h.ncols(), n),
            ("A_eq cols", self.a_eq.ncols(), n),
            ("b_eq", self.b_eq.len(), self.a_eq.nrows()),
            ("C cols", self.c.ncols(), n),
            ("c_lower", self.c_lower.len(), self.c.nrows()),
            ("c_upper", self.c_upper.len(), self.c.nrows()),
        ];
        for (what, got, expected) in dims {
            if got != expected {
                return Err(WbcError::Dimension {
                    what: what.into(),
                    expected,
                    got,
                });
            }
        }
        crate::error::check_finite("H", self.h.as_slice())?;
        crate::error::check_finite("g", self.g.as_slice())?;
        crate::error::check_finite("A_eq", self.a_eq.as_slice())?;
        crate::error::check_finite("b_eq", self.b_eq.as_slice())?;
        crate::error::check_finite("C", self.c.as_slice())?;
        for i in 0..self.c.nrows() {
            let (l, u) = (self.c_lower[i], self.c_upper[i]);
            if l.is_nan() || u.is_nan() || l > u || l == f64::INFINITY || u == f64::NEG_INFINITY {
                return Err(WbcError::BadValue {
                    what: format!("inequality {i} bounds [{l}, {u}]"),
                    value: l,
                    reason: "need lower <= upper, not NaN".into(),
                });
            }
        }
        Ok(())
    }

    /// Objective 1/2 x^T H x + g^T x.
    pub fn objective(&self, x: &DVector<f64>) -> f64 {
        0.5 * x.dot(&(&self.h * x)) + self.g.dot(x)
    }

    /// Largest constraint violation of `x` (equalities and inequalities), in the constraint's units.
    pub fn max_violation(&self, x: &DVector<f64>) -> f64 {
        let eq = (&self.a_eq * x - &self.b_eq).amax();
        let cx = &self.c * x;
        let mut worst: f64 = if self.b_eq.is_empty() { 0.0 } else { eq };
        for i in 0..cx.len() {
            worst = worst
                .max(self.c_lower[i] - cx[i])
                .max(cx[i] - self.c_upper[i]);
        }
        worst.max(0.0)
    }
}

/// How far a primal-dual pair is from the KKT conditions of a [`QpProblem`] (each the largest
/// absolute entry, in the units of its equation).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct KktResiduals {
    /// Stationarity `|H x + g - A_eq^T y - C^T z|_inf`.
    pub stationarity: f64,
    /// Primal feasibility: largest constraint violation ([`QpProblem::max_violation`]).
    pub primal: f64,
    /// Dual feasibility: a multiplier of the wrong sign, or on an absent bound.
    pub dual: f64,
    /// Complementarity `|z_i| |c_i x - bound_i|` on the bound `z_i` belongs to.
    pub complementarity: f64,
}

impl QpProblem {
    /// KKT residuals of `x` with multipliers `y_eq` (one per equality) and `z_in` (one per row of
    /// C; `z_i > 0` on an active lower bound, `z_i < 0` on an active upper bound), for the Lagrangian
    /// `1/2 x^T H x + g^T x - y^T (A_eq x - b_eq) - z_l^T (C x - c_lower) + z_u^T (C x - c_upper)`
    /// with `z = z_l - z_u` (Nocedal & Wright, *Numerical Optimization*, 2nd ed., eq. 16.37).
    pub fn kkt_residuals(
        &self,
        x: &DVector<f64>,
        y_eq: &DVector<f64>,
        z_in: &DVector<f64>,
    ) -> KktResiduals {
        let grad = &self.h * x + &self.g - self.a_eq.tr_mul(y_eq) - self.c.tr_mul(z_in);
        let cx = &self.c * x;
        let (mut dual, mut comp) = (0.0f64, 0.0f64);
        for i in 0..cx.len() {
            let z = z_in[i];
            let bound = if z > 0.0 {
                self.c_lower[i]
            } else {
                self.c_upper[i]
            };
            if z != 0.0 {
                if bound.is_finite() {
                    comp = comp.max(z.abs() * (cx[i] - bound).abs());
                } else {
                    dual = dual.max(z.abs());
                }
            }
        }
        KktResiduals {
            stationarity: grad.amax(),
            primal: self.max_violation(x),
            dual,
            complementarity: comp,
        }
    }
}

/// A QP solver.
pub trait QpSolver {
    /// Short name for reports (`active-set`, `clarabel`).
    fn name(&self) -> &'static str;
    /// Solves `problem`, writing the minimiser into `x` (resized if needed).
    fn solve(&mut self, problem: &QpProblem, x: &mut DVector<f64>) -> Result<(), WbcError>;
    /// Iterations of the last solve (active-set changes, or interior-point iterations).
    fn iterations(&self) -> usize;
}

#[cfg(test)]
pub(crate) mod tests;
