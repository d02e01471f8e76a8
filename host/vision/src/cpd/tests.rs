use super::*;
use crate::model::GridModel;
use approx::assert_relative_eq;
use nalgebra::{DMatrix, Vector3};

/// A smooth bend of the flat belt: lift z = A sin(pi s / L) cos(t / W) and a small in-plane shear.
fn deform(p: &Point3<f64>, amp_m: f64) -> Point3<f64> {
    let (l, w) = (crate::model::BELT_LENGTH_M, crate::model::BELT_WIDTH_M);
    Point3::new(
        p.x + 0.02 * (p.y / w),
        p.y + 0.01 * (std::f64::consts::PI * p.x / l).sin(),
        p.z + amp_m * (std::f64::consts::PI * (p.x / l + 0.5)).sin() * (p.y / w).cos(),
    )
}

/// A dense sample (1 cm) of the deformed belt surface, placed 1.5 m in front of the camera.
fn dense_surface(amp_m: f64, keep: impl Fn(f64, f64) -> bool) -> Vec<Point3<f64>> {
    let mut out = Vec::new();
    for i in 0..=104 {
        for j in 0..=31 {
            let (s, t) = (i as f64 * 0.01 - 0.52, j as f64 * 0.01 - 0.155);
            if keep(s, t) {
                out.push(deform(&Point3::new(s, t, 0.0), amp_m) + Vector3::new(0.0, 0.0, 1.5));
            }
        }
    }
    out
}

fn placed(model: &GridModel) -> Vec<Point3<f64>> {
    model
        .rest_points()
        .iter()
        .map(|p| p + Vector3::new(0.0, 0.0, 1.5))
        .collect()
}

/// The E-step of the workspace on plain vectors, on `path`.
fn posterior_on(
    path: SimdPath,
    x: &[Vector3<f64>],
    t: &[Vector3<f64>],
    s2: f64,
    w: f64,
) -> Posterior {
    let xs: Vec<[f64; 3]> = x.iter().map(|v| (*v).into()).collect();
    let mut ts = Soa::default();
    ts.assign(t.iter().map(|v| (*v).into()));
    let mut post = Posterior::default();
    estep::e_step_with(path, &xs, &ts, s2, w, &mut post, &mut Scratch::default());
    post
}

/// [`posterior_on`] on the detected path.
fn posterior(x: &[Vector3<f64>], t: &[Vector3<f64>], s2: f64, w: f64) -> Posterior {
    posterior_on(SimdPath::detect(), x, t, s2, w)
}

fn px(post: &Posterior, m: usize) -> Vector3<f64> {
    Vector3::from(post.px.get(m))
}

fn nearest(p: &Point3<f64>, set: &[Point3<f64>]) -> f64 {
    set.iter()
        .map(|q| (p - q).norm())
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn recovers_a_known_deformation_of_its_own_nodes() {
    let model = GridModel::paper_belt(15, 4).unwrap();
    let y = placed(&model);
    let x: Vec<_> = model
        .rest_points()
        .iter()
        .map(|p| deform(p, 0.12) + Vector3::new(0.0, 0.0, 1.5))
        .collect();
    let params = CpdParams {
        outlier_weight: 0.0,
        tolerance: 1e-8,
        max_iterations: 500,
        ..CpdParams::default()
    };
    let kernel = Kernel::new(&model.rest_points(), params.beta_m, Solver::Dense).unwrap();
    let out = register(&y, &x, &kernel, &params).unwrap();
    let worst = out
        .points
        .iter()
        .zip(&x)
        .map(|(t, x)| (t - x).norm())
        .fold(0.0, f64::max);
    assert!(worst < 0.005, "worst node error {worst} m");
    assert!(out.converged);
}

#[test]
fn rigid_shift_is_recovered() {
    let model = GridModel::paper_belt(10, 3).unwrap();
    let y = placed(&model);
    let shift = Vector3::new(0.05, -0.03, 0.04);
    let x: Vec<_> = y.iter().map(|p| p + shift).collect();
    let params = CpdParams {
        outlier_weight: 0.0,
        tolerance: 1e-9,
        max_iterations: 500,
        ..CpdParams::default()
    };
    let kernel = Kernel::new(&model.rest_points(), params.beta_m, Solver::Dense).unwrap();
    let out = register(&y, &x, &kernel, &params).unwrap();
    for (t, x) in out.points.iter().zip(&x) {
        assert_relative_eq!(t, x, epsilon = 2e-3);
    }
}

#[test]
/// Tolerance 1e-7: the E-step drops terms below exp(-20) of the largest (at most M 2e-9 relative).
fn e_step_matches_the_full_posterior_matrix() {
    let model = GridModel::paper_belt(6, 3).unwrap();
    let t: Vec<_> = model.rest_points().iter().map(|p| p.coords).collect();
    let x: Vec<_> = dense_surface(0.05, |s, t| (s * 100.0).round() as i64 % 7 == 0 && t > -0.1)
        .iter()
        .map(|p| p.coords - Vector3::new(0.0, 0.0, 1.5))
        .collect();
    let (s2, w) = (0.004, 0.2);
    for path in SimdPath::test_paths() {
        let post = posterior_on(path, &x, &t, s2, w);
        check_full_posterior(&post, &x, &t, s2, w);
    }
}

fn check_full_posterior(post: &Posterior, x: &[Vector3<f64>], t: &[Vector3<f64>], s2: f64, w: f64) {
    let c = (2.0 * std::f64::consts::PI * s2).powf(1.5) * w / (1.0 - w) * t.len() as f64
        / x.len() as f64;
    let mut p1 = vec![0.0; t.len()];
    let mut np = 0.0;
    for (n, xn) in x.iter().enumerate() {
        let k: Vec<f64> = t
            .iter()
            .map(|tm| (-(xn - tm).norm_squared() / (2.0 * s2)).exp())
            .collect();
        let den: f64 = k.iter().sum::<f64>() + c;
        let row: f64 = k.iter().map(|v| v / den).sum();
        assert_relative_eq!(post.pt1[n], row, max_relative = 1e-7);
        for (m, v) in k.iter().enumerate() {
            p1[m] += v / den;
        }
        np += row;
    }
    for (a, b) in post.p1.iter().zip(&p1) {
        assert_relative_eq!(a, b, max_relative = 1e-7);
    }
    assert_relative_eq!(post.np, np, max_relative = 1e-7);
}

/// The dense M-step's symmetric form and the low-rank Woodbury form with every eigenpair both solve
/// Myronenko's system (diag(P1) G + lambda s2 I) W = P X - diag(P1) Y; compare G W against a direct LU solve.
#[test]
fn m_step_forms_solve_the_papers_system() {
    let model = GridModel::paper_belt(8, 3).unwrap();
    let y: Vec<_> = model.rest_points().iter().map(|p| p.coords).collect();
    let x: Vec<_> = dense_surface(0.1, |s, _| s > -0.3)
        .iter()
        .map(|p| p.coords - Vector3::new(0.0, 0.0, 1.5))
        .collect();
    let post = posterior(&x, &y, 0.003, 0.1);
    let ls2 = 2.0 * 0.003;
    let dense = Kernel::new(&model.rest_points(), 0.25, Solver::Dense).unwrap();
    let m = y.len();
    let mut a = dense.g.clone();
    let mut rhs = DMatrix::zeros(m, 3);
    for i in 0..m {
        a.row_mut(i).scale_mut(post.p1[i]);
        a[(i, i)] += ls2;
        let r = px(&post, i) - post.p1[i] * y[i];
        rhs.row_mut(i).copy_from(&r.transpose());
    }
    let gw_direct = &dense.g * a.lu().solve(&rhs).unwrap();
    let mut ys = Soa::default();
    ys.assign(y.iter().map(|v| (*v).into()));
    let full_rank = Kernel::new(&model.rest_points(), 0.25, Solver::LowRank { rank: m }).unwrap();
    for path in SimdPath::test_paths() {
        let gw = |kernel: &Kernel| {
            let out = gw_on(path, kernel, &ys, &post, ls2);
            DMatrix::from_fn(m, 3, |i, d| out.c[d][i])
        };
        assert_relative_eq!(gw(&dense), gw_direct, epsilon = 1e-9);
        assert_relative_eq!(gw(&full_rank), gw_direct, epsilon = 1e-7);
    }
}

/// G W of the M-step on `path`.
fn gw_on(path: SimdPath, kernel: &Kernel, y: &Soa, post: &Posterior, ls2: f64) -> Soa {
    let mut out = Soa::default();
    let mut scratch = MStepScratch::default();
    mstep::m_step_with(path, kernel, y, post, ls2, 1, &mut scratch, &mut out).unwrap();
    out
}

/// The M-step is the same plain arithmetic on every path (the compiler neither reorders nor fuses
/// floating-point operations): bit-identical G W on the paper's 120-point model, where the blocked
/// Cholesky runs several blocks, dense and low rank.
#[test]
fn m_step_is_bit_identical_on_every_path() {
    let model = GridModel::paper_belt(20, 6).unwrap();
    let y: Vec<_> = model.rest_points().iter().map(|p| p.coords).collect();
    let x: Vec<_> = dense_surface(0.1, |s, t| s > -0.4 && t < 0.12)
        .iter()
        .map(|p| p.coords - Vector3::new(0.0, 0.0, 1.5))
        .collect();
    let post = posterior(&x, &y, 0.002, 0.1);
    let mut ys = Soa::default();
    ys.assign(y.iter().map(|v| (*v).into()));
    for solver in [Solver::Dense, Solver::LowRank { rank: 11 }] {
        let kernel = Kernel::new(&model.rest_points(), 0.25, solver).unwrap();
        let runs: Vec<_> = SimdPath::test_paths()
            .into_iter()
            .map(|path| (path, gw_on(path, &kernel, &ys, &post, 0.004).c))
            .collect();
        let (_, base) = runs.last().unwrap();
        assert!(base[2].iter().any(|v| v.abs() > 1e-4), "a non-trivial step");
        for (path, gw) in &runs {
            assert_eq!(gw, base, "{path:?}, {solver:?}");
        }
    }
}

#[test]
fn sigma2_update_is_the_weighted_mean_square_residual() {
    // With T = Y after the first M-step is skipped (W = 0), the closed form must equal
    // sum_mn P_mn |x_n - t_m|^2 / (N_P D).
    let model = GridModel::paper_belt(5, 2).unwrap();
    let t: Vec<_> = model.rest_points().iter().map(|p| p.coords).collect();
    let x: Vec<_> = dense_surface(0.08, |_, t| t > 0.0)
        .iter()
        .map(|p| p.coords - Vector3::new(0.0, 0.0, 1.5))
        .collect();
    let s2 = 0.01;
    let post = posterior(&x, &t, s2, 0.1);
    let sum_xx: f64 = post
        .pt1
        .iter()
        .zip(&x)
        .map(|(p, xn)| p * xn.norm_squared())
        .sum();
    let sum_xt: f64 = t
        .iter()
        .enumerate()
        .map(|(m, tm)| px(&post, m).dot(tm))
        .sum();
    let sum_tt: f64 = post
        .p1
        .iter()
        .zip(&t)
        .map(|(p, tm)| p * tm.norm_squared())
        .sum();
    let closed = (sum_xx - 2.0 * sum_xt + sum_tt) / (post.np * 3.0);
    let c =
        (2.0 * std::f64::consts::PI * s2).powf(1.5) * 0.1 / 0.9 * t.len() as f64 / x.len() as f64;
    let mut brute = 0.0;
    for xn in &x {
        let k: Vec<f64> = t
            .iter()
            .map(|tm| (-(xn - tm).norm_squared() / (2.0 * s2)).exp())
            .collect();
        let den: f64 = k.iter().sum::<f64>() + c;
        brute += t
            .iter()
            .zip(&k)
            .map(|(tm, kv)| kv / den * (xn - tm).norm_squared())
            .sum::<f64>();
    }
    assert_relative_eq!(closed, brute / (post.np * 3.0), max_relative = 1e-7);
}

fn surface_error(points: &[Point3<f64>], truth: &[Point3<f64>]) -> f64 {
    points.iter().map(|p| nearest(p, truth)).sum::<f64>() / points.len() as f64
}

#[test]
fn robust_to_outliers() {
    let model = GridModel::paper_belt(10, 3).unwrap();
    let truth = dense_surface(0.1, |_, _| true);
    let mut data: Vec<_> = truth.iter().step_by(5).copied().collect();
    // 20 % outliers spread over a 1.6 x 0.8 x 0.6 m box hugging the belt (a fixed low-discrepancy pattern);
    // without them the error is 3.6 mm, with them and w = 0.1 it is 3 cm: the outlier weight is what helps.
    let n_out = data.len() / 5;
    for k in 0..n_out {
        let f = |a: f64| (k as f64 * a).fract();
        data.push(Point3::new(
            1.6 * f(0.618) - 0.8,
            0.8 * f(0.414) - 0.4,
            1.5 + 0.6 * f(0.732) - 0.3,
        ));
    }
    let kernel = Kernel::new(&model.rest_points(), 0.25, Solver::Dense).unwrap();
    let params = CpdParams {
        outlier_weight: 0.7,
        ..CpdParams::default()
    };
    let out = register(&placed(&model), &data, &kernel, &params).unwrap();
    let err = surface_error(&out.points, &truth);
    assert!(
        err < 0.01,
        "mean node-to-surface error {err} m with outliers"
    );
}

#[test]
fn robust_to_occlusion_of_a_third_of_the_belt() {
    let model = GridModel::paper_belt(15, 4).unwrap();
    let truth = dense_surface(0.1, |_, _| true);
    // A 35 cm band across the belt is missing (an arm in front of it).
    let data: Vec<_> = dense_surface(0.1, |s, _| !(-0.05..0.30).contains(&s))
        .into_iter()
        .step_by(4)
        .collect();
    let kernel = Kernel::new(&model.rest_points(), 0.25, Solver::Dense).unwrap();
    let out = register(&placed(&model), &data, &kernel, &CpdParams::default()).unwrap();
    let err = surface_error(&out.points, &truth);
    assert!(
        err < 0.015,
        "mean node-to-surface error {err} m under occlusion"
    );
    // Coherence keeps the hidden nodes spread: the model's length stays near the belt's.
    let ends = (out.points[0] - out.points[model.index(14, 0)]).norm();
    assert!(ends > 0.8, "model collapsed to {ends} m");
}

#[test]
fn bad_inputs_are_refused_by_name() {
    let model = GridModel::paper_belt(4, 2).unwrap();
    let kernel = Kernel::new(&model.rest_points(), 0.25, Solver::Dense).unwrap();
    let y = placed(&model);
    assert_eq!(
        register(&y, &[], &kernel, &CpdParams::default()),
        Err(CpdError::EmptyData)
    );
    let nan = [Point3::new(0.0, f64::NAN, 1.0)];
    assert_eq!(
        register(&y, &nan, &kernel, &CpdParams::default()),
        Err(CpdError::NonFinite {
            set: "data",
            index: 0
        })
    );
    let bad = CpdParams {
        outlier_weight: 1.0,
        ..CpdParams::default()
    };
    assert!(register(&y, &y, &kernel, &bad)
        .unwrap_err()
        .to_string()
        .contains("outlier_weight"));
    assert!(matches!(
        register(&y[..3], &y, &kernel, &CpdParams::default()),
        Err(CpdError::SizeMismatch { .. })
    ));
    assert!(Kernel::new(&model.rest_points(), 0.2, Solver::LowRank { rank: 99 }).is_err());
    assert!(Kernel::new(&model.rest_points(), -1.0, Solver::Dense)
        .unwrap_err()
        .to_string()
        .contains("beta_m"));
}
