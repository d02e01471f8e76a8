//! [`QpSolver`] over `clarabel` (interior point, sparse): the maintained reference solver.

use super::{QpProblem, QpSolver};
use crate::WbcError;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::{DMatrix, DVector};

/// Clarabel with its default settings (tolerances 1e-8), quiet.
#[derive(Debug, Clone, Default)]
pub struct ClarabelSolver {
    /// Iterations of the last solve.
    pub last_iterations: u32,
    y_eq: DVector<f64>,
    z_in: DVector<f64>,
}

impl ClarabelSolver {
    /// The multipliers of the last solution in the convention of
    /// [`QpProblem::kkt_residuals`](super::QpProblem::kkt_residuals). Clarabel's own satisfy
    /// `H x + g + A^T z = 0` with `z >= 0` on our rows `[A_eq; C_upper; -C_lower]`, so `y = -z_eq`
    /// and `z_i = z_lower,i - z_upper,i`.
    pub fn multipliers(&self, y_eq: &mut DVector<f64>, z_in: &mut DVector<f64>) {
        y_eq.clone_from(&self.y_eq);
        z_in.clone_from(&self.z_in);
    }
}

fn csc(rows: &[&DMatrix<f64>], upper_only: bool) -> CscMatrix<f64> {
    let n = rows.first().map_or(0, |m| m.ncols());
    let m: usize = rows.iter().map(|r| r.nrows()).sum();
    let (mut colptr, mut rowval, mut nzval) = (vec![0usize], Vec::new(), Vec::new());
    for j in 0..n {
        let mut offset = 0;
        for block in rows {
            for i in 0..block.nrows() {
                let v = block[(i, j)];
                if v != 0.0 && (!upper_only || offset + i <= j) {
                    rowval.push(offset + i);
                    nzval.push(v);
                }
            }
            offset += block.nrows();
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(m, n, colptr, rowval, nzval)
}

impl QpSolver for ClarabelSolver {
    fn name(&self) -> &'static str {
        "clarabel"
    }

    fn iterations(&self) -> usize {
        self.last_iterations as usize
    }

    /// Maps the problem onto clarabel's `A x + s = b, s in K`: equalities in a zero cone, `C x <= u`
    /// and `-C x <= -l` rows (finite bounds only) in a non-negative cone.
    fn solve(&mut self, p: &QpProblem, x: &mut DVector<f64>) -> Result<(), WbcError> {
        p.validate()?;
        let n = p.n();
        let upper: Vec<usize> = (0..p.c.nrows())
            .filter(|&i| p.c_upper[i].is_finite())
            .collect();
        let lower: Vec<usize> = (0..p.c.nrows())
            .filter(|&i| p.c_lower[i].is_finite())
            .collect();
        let cu = DMatrix::from_fn(upper.len(), n, |r, c| p.c[(upper[r], c)]);
        let cl = DMatrix::from_fn(lower.len(), n, |r, c| -p.c[(lower[r], c)]);
        let a = csc(&[&p.a_eq, &cu, &cl], false);
        let hp = csc(&[&p.h], true);
        let mut b: Vec<f64> = p.b_eq.iter().copied().collect();
        b.extend(upper.iter().map(|&i| p.c_upper[i]));
        b.extend(lower.iter().map(|&i| -p.c_lower[i]));
        let cones = [
            SupportedConeT::ZeroConeT(p.a_eq.nrows()),
            SupportedConeT::NonnegativeConeT(upper.len() + lower.len()),
        ];
        let settings = DefaultSettings {
            verbose: false,
            ..DefaultSettings::default()
        };
        let mut solver = DefaultSolver::new(&hp, p.g.as_slice(), &a, &b, &cones, settings)
            .map_err(|e| WbcError::QpFailed {
                solver: "clarabel",
                reason: format!("{e:?}"),
            })?;
        solver.solve();
        self.last_iterations = solver.solution.iterations;
        match solver.solution.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {
                *x = DVector::from_column_slice(&solver.solution.x);
                let z = &solver.solution.z;
                let m_eq = p.a_eq.nrows();
                self.y_eq = -DVector::from_column_slice(&z[..m_eq]);
                self.z_in = DVector::zeros(p.c.nrows());
                for (k, &i) in upper.iter().enumerate() {
                    self.z_in[i] -= z[m_eq + k];
                }
                for (k, &i) in lower.iter().enumerate() {
                    self.z_in[i] += z[m_eq + upper.len() + k];
                }
                Ok(())
            }
            s => Err(WbcError::QpFailed {
                solver: "clarabel",
                reason: format!("status {s:?}"),
            }),
        }
    }
}
