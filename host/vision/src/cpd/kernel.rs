//! The Gaussian kernel matrix G of non-rigid CPD and its low-rank approximation.

use nalgebra::{DMatrix, DVector, Point3, SymmetricEigen};

use super::CpdError;

/// How the M-step's linear system is solved.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Solver {
    /// The full M x M kernel; Cholesky of the symmetric system G + lambda sigma^2 diag(P1)^-1.
    Dense,
    /// The top `rank` eigenpairs G ~ Q Lambda Q^T and the Woodbury identity (Myronenko and Song 2010,
    /// section 6.1): O(M rank^2) per iteration instead of O(M^3).
    LowRank {
        /// Number of eigenpairs kept (about sqrt(M) in the reference implementation).
        rank: usize,
    },
}

/// G_ij = exp(-|r_i - r_j|^2 / (2 beta^2)) over the model's nodes r (metres; beta in metres), with its
/// low-rank factors when the solver asks for them.
///
/// The nodes are the model's material (rest) coordinates, so that G couples nodes that are close *along
/// the belt*: two layers of a folded belt lie close in space but are not coherent. For a model placed
/// rigidly on the data (the first frame), the rest and placed distances are the same and G is Myronenko's.
#[derive(Debug, Clone)]
pub struct Kernel {
    pub(crate) g: DMatrix<f64>,
    pub(crate) low_rank: Option<(DMatrix<f64>, DVector<f64>)>,
    pub(crate) beta_m: f64,
}

impl Kernel {
    /// Builds G over `rest_points` for the kernel width `beta_m` (metres), and its top `rank` eigenpairs
    /// (by the symmetric eigen-decomposition) for [`Solver::LowRank`].
    pub fn new(rest_points: &[Point3<f64>], beta_m: f64, solver: Solver) -> Result<Self, CpdError> {
        if !(beta_m.is_finite() && beta_m > 0.0) {
            return Err(CpdError::BadParameter {
                name: "beta_m",
                value: beta_m,
                domain: "(0, inf) m",
            });
        }
        let m = rest_points.len();
        if m == 0 {
            return Err(CpdError::EmptyModel);
        }
        let two_beta2 = 2.0 * beta_m * beta_m;
        let g = DMatrix::from_fn(m, m, |i, j| {
            (-(rest_points[i] - rest_points[j]).norm_squared() / two_beta2).exp()
        });
        let low_rank = match solver {
            Solver::Dense => None,
            Solver::LowRank { rank } => {
                if rank == 0 || rank > m {
                    return Err(CpdError::BadParameter {
                        name: "rank",
                        value: rank as f64,
                        domain: "1..=M (the number of model points)",
                    });
                }
                let eig = SymmetricEigen::new(g.clone());
                let mut order: Vec<usize> = (0..m).collect();
                order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
                let q = DMatrix::from_fn(m, rank, |i, k| eig.eigenvectors[(i, order[k])]);
                let lambda = DVector::from_fn(rank, |k, _| {
                    eig.eigenvalues[order[k]].max(f64::MIN_POSITIVE)
                });
                Some((q, lambda))
            }
        };
        Ok(Self {
            g,
            low_rank,
            beta_m,
        })
    }

    /// Number of model points M.
    pub fn len(&self) -> usize {
        self.g.nrows()
    }

    /// Never true: a kernel has at least one point.
    pub fn is_empty(&self) -> bool {
        self.g.nrows() == 0
    }

    /// The solver this kernel was built for.
    pub fn solver(&self) -> Solver {
        match &self.low_rank {
            None => Solver::Dense,
            Some((q, _)) => Solver::LowRank { rank: q.ncols() },
        }
    }

    /// The kernel width beta, metres.
    pub fn beta_m(&self) -> f64 {
        self.beta_m
    }

    /// The full kernel matrix.
    pub fn matrix(&self) -> &DMatrix<f64> {
        &self.g
    }
}
