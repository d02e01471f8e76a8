//! Non-rigid Coherent Point Drift (Myronenko and Song, "Point set registration: Coherent Point Drift",
//! IEEE TPAMI 32(12), 2010; the maths as in the project's REFERENCE.md).
//!
//! Notation: the data X (N x 3, the belt's segmented cloud) are samples of a Gaussian mixture whose M
//! centroids are the model points Y (M x 3). (The belt paper names the two sets the other way round.) The
//! model moves as T = Y + G W, with G the Gaussian kernel ([`Kernel`]). EM iterations:
//!
//! - E-step: P_mn = exp(-|x_n - t_m|^2 / 2 s2) / (sum_k exp(-|x_n - t_k|^2 / 2 s2) + c), with the outlier
//!   constant c = (2 pi s2)^(D/2) w / (1 - w) M / N; P1 = P 1, Pt1 = P^T 1, N_P = 1^T P1.
//! - M-step: (diag(P1) G + lambda s2 I) W = P X - diag(P1) Y; T = Y + G W;
//!   s2 = (sum_n Pt1_n |x_n|^2 - 2 sum_m (P X)_m . t_m + sum_m P1_m |t_m|^2) / (N_P D).
//!
//! Units are metres throughout (no normalisation, as in pycpd): beta in metres, s2 in m^2. The iteration
//! stops when the relative change of s2 falls below `tolerance`, or after `max_iterations`.

mod kernel;

use nalgebra::{DMatrix, Point3, Vector3};

pub use kernel::{Kernel, Solver};

/// Errors of the registration.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CpdError {
    /// The data cloud is empty.
    #[error("CPD: the data cloud is empty (no belt points)")]
    EmptyData,
    /// The model has no points.
    #[error("CPD: the model has no points")]
    EmptyModel,
    /// The model's size differs from the kernel's.
    #[error("CPD: model has {model} points but the kernel was built for {kernel}")]
    SizeMismatch {
        /// Points in the model.
        model: usize,
        /// Points in the kernel.
        kernel: usize,
    },
    /// A parameter is out of its domain.
    #[error("CPD: {name} = {value} is outside {domain}")]
    BadParameter {
        /// Which parameter.
        name: &'static str,
        /// Its value.
        value: f64,
        /// Its domain.
        domain: &'static str,
    },
    /// An input point is not finite.
    #[error("CPD: {set} point {index} is not finite")]
    NonFinite {
        /// "data" or "model".
        set: &'static str,
        /// Index of the point.
        index: usize,
    },
    /// The M-step system could not be factorised (should not happen for lambda > 0).
    #[error("CPD: the M-step system is not positive definite at iteration {iteration}")]
    Singular {
        /// The iteration.
        iteration: usize,
    },
}

/// CPD parameters (metres).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CpdParams {
    /// Outlier weight w in [0, 1): the share of the data explained by a uniform outlier component.
    pub outlier_weight: f64,
    /// Kernel width beta, metres: how far along the belt the motion stays coherent.
    pub beta_m: f64,
    /// Regularisation weight lambda > 0: larger keeps the model's shape stiffer.
    pub lambda: f64,
    /// Stop when |s2_old - s2| / s2_old < tolerance.
    pub tolerance: f64,
    /// Iteration cap.
    pub max_iterations: usize,
    /// Starting s2 (m^2). `None`: the mean squared data-to-model distance (1 / DMN) sum |x_n - y_m|^2.
    pub sigma2_init_m2: Option<f64>,
    /// How the M-step is solved.
    pub solver: Solver,
}

impl Default for CpdParams {
    /// Defaults tuned on the synthetic belt scenes (see the crate README): w = 0.1, beta = 0.25 m,
    /// lambda = 2, tolerance 1e-3, at most 150 iterations, dense solver.
    fn default() -> Self {
        Self {
            outlier_weight: 0.1,
            beta_m: 0.25,
            lambda: 2.0,
            tolerance: 1e-3,
            max_iterations: 150,
            sigma2_init_m2: None,
            solver: Solver::Dense,
        }
    }
}

impl CpdParams {
    /// Checks every parameter against its domain.
    pub fn validate(&self) -> Result<(), CpdError> {
        let bad = |name, value, domain| {
            Err(CpdError::BadParameter {
                name,
                value,
                domain,
            })
        };
        if !(0.0..1.0).contains(&self.outlier_weight) {
            return bad("outlier_weight", self.outlier_weight, "[0, 1)");
        }
        if !(self.beta_m.is_finite() && self.beta_m > 0.0) {
            return bad("beta_m", self.beta_m, "(0, inf) m");
        }
        if !(self.lambda.is_finite() && self.lambda > 0.0) {
            return bad("lambda", self.lambda, "(0, inf)");
        }
        if !(self.tolerance.is_finite() && self.tolerance >= 0.0) {
            return bad("tolerance", self.tolerance, "[0, inf)");
        }
        if self.max_iterations == 0 {
            return bad("max_iterations", 0.0, "1..");
        }
        if let Some(s2) = self.sigma2_init_m2 {
            if !(s2.is_finite() && s2 > 0.0) {
                return bad("sigma2_init_m2", s2, "(0, inf) m^2");
            }
        }
        Ok(())
    }
}

/// The registered model.
#[derive(Debug, Clone, PartialEq)]
pub struct CpdResult {
    /// T = Y + G W, the model points after registration, in the data's frame, metres.
    pub points: Vec<Point3<f64>>,
    /// Final s2, m^2.
    pub sigma2_m2: f64,
    /// EM iterations run.
    pub iterations: usize,
    /// Whether the tolerance was reached before the cap.
    pub converged: bool,
}

/// Smallest s2 the iteration keeps (m^2): (0.1 mm)^2, below any sensor's noise.
const SIGMA2_FLOOR_M2: f64 = 1e-8;
/// E-step terms with (|x - t|^2 - min_k |x - t_k|^2) / 2 s2 above this are dropped: exp(-20) = 2e-9 of
/// the largest term, which moves no posterior by more than M 2e-9 (2.5e-7 for M = 120).
const EXP_CUTOFF: f64 = 20.0;
/// P1 below this is treated as a node that owns no data.
const P1_FLOOR: f64 = 1e-12;

/// Sufficient statistics of the E-step.
struct Posterior {
    p1: Vec<f64>,
    pt1: Vec<f64>,
    px: Vec<Vector3<f64>>,
    np: f64,
}

/// E-step (see the module doc), computed point by point in data order. Each data point's terms are
/// scaled by exp(d2_min / 2 s2) so that none underflows; terms below exp(-`EXP_CUTOFF`) of the largest
/// are skipped.
fn e_step(
    x: &[Vector3<f64>],
    t: &[Vector3<f64>],
    sigma2: f64,
    w: f64,
    scratch: &mut [f64],
) -> Posterior {
    let (m, n) = (t.len(), x.len());
    let c = (2.0 * std::f64::consts::PI * sigma2).powf(1.5) * w / (1.0 - w) * m as f64 / n as f64;
    let inv_2s2 = 1.0 / (2.0 * sigma2);
    let mut post = Posterior {
        p1: vec![0.0; m],
        pt1: vec![0.0; n],
        px: vec![Vector3::zeros(); m],
        np: 0.0,
    };
    for (ni, xn) in x.iter().enumerate() {
        let mut d2_min = f64::INFINITY;
        for (s, tm) in scratch.iter_mut().zip(t) {
            *s = (xn - tm).norm_squared();
            d2_min = d2_min.min(*s);
        }
        let mut den = 0.0;
        for s in scratch.iter_mut() {
            let e = (*s - d2_min) * inv_2s2;
            *s = if e > EXP_CUTOFF { 0.0 } else { (-e).exp() };
            den += *s;
        }
        // c exp(d2_min / 2 s2): the outlier term on the same scale; infinite means "an outlier".
        den += c * (d2_min * inv_2s2).exp();
        if !den.is_finite() {
            continue;
        }
        let inv_den = 1.0 / den;
        let mut sum = 0.0;
        for (mi, &s) in scratch.iter().enumerate() {
            if s > 0.0 {
                let p = s * inv_den;
                post.p1[mi] += p;
                post.px[mi] += p * xn;
                sum += p;
            }
        }
        post.pt1[ni] = sum;
        post.np += sum;
    }
    post
}

/// M-step for W (see the module doc). Dense: the symmetric form (G + lambda s2 diag(P1)^-1) W =
/// diag(P1)^-1 P X - Y, equivalent for P1 > 0, by Cholesky; a node owning no data gets the right-hand side
/// 0 (its row of the original system reads lambda s2 w_m = 0). Low rank: the Woodbury identity
/// W = (1 / lambda s2) [R - diag(P1) Q (lambda s2 Lambda^-1 + Q^T diag(P1) Q)^-1 Q^T R],
/// with R = P X - diag(P1) Y. Returns G W.
fn m_step(
    kernel: &Kernel,
    y: &[Vector3<f64>],
    post: &Posterior,
    lambda_sigma2: f64,
    iteration: usize,
) -> Result<DMatrix<f64>, CpdError> {
    let m = y.len();
    match &kernel.low_rank {
        None => {
            let mut a = kernel.g.clone();
            let mut rhs = DMatrix::zeros(m, 3);
            for i in 0..m {
                let p1 = post.p1[i].max(P1_FLOOR);
                a[(i, i)] += lambda_sigma2 / p1;
                if post.p1[i] > P1_FLOOR {
                    let r = post.px[i] / post.p1[i] - y[i];
                    rhs.row_mut(i).copy_from(&r.transpose());
                }
            }
            let chol = a.cholesky().ok_or(CpdError::Singular { iteration })?;
            let w = chol.solve(&rhs);
            Ok(&kernel.g * w)
        }
        Some((q, lambda)) => {
            let k = q.ncols();
            let mut r = DMatrix::zeros(m, 3);
            for (i, yi) in y.iter().enumerate() {
                let ri = post.px[i] - post.p1[i] * yi;
                r.row_mut(i).copy_from(&ri.transpose());
            }
            // dq = diag(P1) Q.
            let mut dq = q.clone();
            for i in 0..m {
                dq.row_mut(i).scale_mut(post.p1[i]);
            }
            let mut inner = q.transpose() * &dq;
            for j in 0..k {
                inner[(j, j)] += lambda_sigma2 / lambda[j];
            }
            let chol = inner.cholesky().ok_or(CpdError::Singular { iteration })?;
            let qt_r = q.transpose() * &r;
            let w = (r - dq * chol.solve(&qt_r)) / lambda_sigma2;
            // G W ~ Q Lambda Q^T W.
            let mut qt_w = q.transpose() * w;
            for j in 0..k {
                qt_w.row_mut(j).scale_mut(lambda[j]);
            }
            Ok(q * qt_w)
        }
    }
}

/// Registers the model `initial` (Y, M points) onto `data` (X, N points) by non-rigid CPD with the kernel
/// built over the model's rest shape. Frames: both sets in the same frame, metres; the result is in it too.
pub fn register(
    initial: &[Point3<f64>],
    data: &[Point3<f64>],
    kernel: &Kernel,
    params: &CpdParams,
) -> Result<CpdResult, CpdError> {
    params.validate()?;
    if data.is_empty() {
        return Err(CpdError::EmptyData);
    }
    if initial.is_empty() {
        return Err(CpdError::EmptyModel);
    }
    if initial.len() != kernel.len() {
        return Err(CpdError::SizeMismatch {
            model: initial.len(),
            kernel: kernel.len(),
        });
    }
    for (set, pts) in [("data", data), ("model", initial)] {
        if let Some(index) = pts
            .iter()
            .position(|p| !p.coords.iter().all(|c| c.is_finite()))
        {
            return Err(CpdError::NonFinite { set, index });
        }
    }
    // Work about the data's centroid so that s2 is not the small difference of large sums.
    let centre = data.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / data.len() as f64;
    let x: Vec<Vector3<f64>> = data.iter().map(|p| p.coords - centre).collect();
    let y: Vec<Vector3<f64>> = initial.iter().map(|p| p.coords - centre).collect();
    let (m, n) = (y.len(), x.len());
    let mut t = y.clone();
    let mut sigma2 = match params.sigma2_init_m2 {
        Some(s2) => s2,
        None => {
            // (1 / DMN) sum_mn |x_n - y_m|^2 = (1/D) (mean |x|^2 + mean |y|^2 - 2 mean x . mean y).
            let mean_x2 = x.iter().map(|v| v.norm_squared()).sum::<f64>() / n as f64;
            let mean_y2 = y.iter().map(|v| v.norm_squared()).sum::<f64>() / m as f64;
            let my = y.iter().fold(Vector3::zeros(), |a, v| a + v) / m as f64;
            let mx = x.iter().fold(Vector3::zeros(), |a, v| a + v) / n as f64;
            ((mean_x2 + mean_y2 - 2.0 * mx.dot(&my)) / 3.0).max(SIGMA2_FLOOR_M2)
        }
    };
    let x_norm2: Vec<f64> = x.iter().map(|v| v.norm_squared()).collect();
    let mut scratch = vec![0.0; m];
    let mut iterations = 0;
    let mut converged = false;
    while iterations < params.max_iterations {
        iterations += 1;
        let post = e_step(&x, &t, sigma2, params.outlier_weight, &mut scratch);
        if post.np <= 0.0 {
            // Every data point is an outlier to the model: nothing to pull on.
            break;
        }
        let gw = m_step(kernel, &y, &post, params.lambda * sigma2, iterations)?;
        for (i, ti) in t.iter_mut().enumerate() {
            *ti = y[i] + Vector3::new(gw[(i, 0)], gw[(i, 1)], gw[(i, 2)]);
        }
        let sum_xx: f64 = post.pt1.iter().zip(&x_norm2).map(|(p, x2)| p * x2).sum();
        let sum_xt: f64 = post.px.iter().zip(&t).map(|(px, ti)| px.dot(ti)).sum();
        let sum_tt: f64 = post
            .p1
            .iter()
            .zip(&t)
            .map(|(p, ti)| p * ti.norm_squared())
            .sum();
        let old = sigma2;
        sigma2 = ((sum_xx - 2.0 * sum_xt + sum_tt) / (post.np * 3.0))
            .abs()
            .max(SIGMA2_FLOOR_M2);
        if ((old - sigma2) / old).abs() < params.tolerance || sigma2 <= SIGMA2_FLOOR_M2 {
            converged = true;
            break;
        }
    }
    Ok(CpdResult {
        points: t.iter().map(|v| Point3::from(v + centre)).collect(),
        sigma2_m2: sigma2,
        iterations,
        converged,
    })
}

#[cfg(test)]
mod tests;
