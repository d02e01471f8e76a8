//! The active-set solver against clarabel on random problems, and the export format round trip.

use super::*;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

/// A random strictly convex QP that is feasible by construction (bounds placed around a point x0).
pub(crate) fn random_problem(rng: &mut StdRng, n: usize, m_eq: usize, m_in: usize) -> QpProblem {
    let b = DMatrix::from_fn(n + 3, n, |_, _| rng.random_range(-1.0..1.0));
    let mut p = QpProblem::zeros(n, m_eq, m_in);
    p.h = b.transpose() * &b + DMatrix::identity(n, n) * rng.random_range(1e-3..1.0);
    p.g = DVector::from_fn(n, |_, _| rng.random_range(-5.0..5.0));
    let x0 = DVector::from_fn(n, |_, _| rng.random_range(-1.0..1.0));
    p.a_eq = DMatrix::from_fn(m_eq, n, |_, _| rng.random_range(-1.0..1.0));
    p.b_eq = &p.a_eq * &x0;
    p.c = DMatrix::from_fn(m_in, n, |_, _| {
        if rng.random_range(0.0..1.0) < 0.3 {
            0.0
        } else {
            rng.random_range(-1.0..1.0)
        }
    });
    let cx = &p.c * &x0;
    for i in 0..m_in {
        let kind = rng.random_range(0..4);
        let lo = cx[i] - rng.random_range(0.0..0.5);
        let up = cx[i] + rng.random_range(0.0..0.5);
        match kind {
            0 => p.c_lower[i] = lo,
            1 => p.c_upper[i] = up,
            _ => {
                p.c_lower[i] = lo;
                p.c_upper[i] = up;
            }
        }
    }
    p
}

/// Both solvers agree on thousands of random problems: same objective, feasible, same minimiser.
#[test]
fn active_set_matches_clarabel_on_random_problems() {
    let mut rng = StdRng::seed_from_u64(42);
    let mut gi = ActiveSetSolver::new();
    let mut cl = ClarabelSolver::default();
    let (mut xa, mut xc) = (DVector::zeros(0), DVector::zeros(0));
    for trial in 0..2000 {
        let n = rng.random_range(2..30);
        let m_eq = rng.random_range(0..n / 2 + 1);
        let m_in = rng.random_range(0..2 * n);
        let p = random_problem(&mut rng, n, m_eq, m_in);
        gi.solve(&p, &mut xa)
            .unwrap_or_else(|e| panic!("trial {trial}: {e}"));
        cl.solve(&p, &mut xc)
            .unwrap_or_else(|e| panic!("trial {trial}: {e}"));
        let (fa, fc) = (p.objective(&xa), p.objective(&xc));
        assert!(
            p.max_violation(&xa) < 1e-7,
            "trial {trial}: violation {}",
            p.max_violation(&xa)
        );
        assert!(
            (fa - fc).abs() < 1e-6 * (1.0 + fc.abs()),
            "trial {trial}: objective {fa} vs {fc}"
        );
        assert!(
            (&xa - &xc).amax() < 1e-4 * (1.0 + xc.amax()),
            "trial {trial}: x differs by {}",
            (&xa - &xc).amax()
        );
    }
}

/// Warm start gives the same answer as a cold start on a sequence of slowly changing problems.
#[test]
fn warm_start_changes_nothing_but_the_work() {
    let mut rng = StdRng::seed_from_u64(4);
    let base = random_problem(&mut rng, 20, 4, 40);
    let (mut warm, mut cold) = (ActiveSetSolver::new(), ActiveSetSolver::new());
    cold.warm_start = false;
    let (mut xw, mut xc) = (DVector::zeros(0), DVector::zeros(0));
    let (mut iw, mut ic) = (0, 0);
    for k in 0..50 {
        let mut p = base.clone();
        p.g += DVector::from_element(20, 0.01 * k as f64);
        warm.solve(&p, &mut xw).unwrap();
        cold.solve(&p, &mut xc).unwrap();
        assert!((&xw - &xc).amax() < 1e-8);
        iw += warm.last_iterations;
        ic += cold.last_iterations;
    }
    assert!(iw <= ic, "warm {iw} vs cold {ic}");
}

#[test]
fn infeasible_and_malformed_problems_are_errors() {
    let mut p = QpProblem::zeros(2, 0, 2);
    p.h = DMatrix::identity(2, 2);
    p.c = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, -1.0, 0.0]);
    p.c_lower[0] = 1.0; // x0 >= 1
    p.c_lower[1] = 0.0; // -x0 >= 0
    let mut x = DVector::zeros(2);
    let e = ActiveSetSolver::new().solve(&p, &mut x).unwrap_err();
    assert!(e.to_string().contains("infeasible"), "{e}");
    assert!(ClarabelSolver::default().solve(&p, &mut x).is_err());
    let mut bad = p.clone();
    bad.g[1] = f64::NAN;
    assert!(ActiveSetSolver::new()
        .solve(&bad, &mut x)
        .unwrap_err()
        .to_string()
        .contains("g[1]"));
    let mut not_pd = p.clone();
    not_pd.h[(1, 1)] = -1.0;
    not_pd.c_lower[0] = f64::NEG_INFINITY;
    assert!(ActiveSetSolver::new()
        .solve(&not_pd, &mut x)
        .unwrap_err()
        .to_string()
        .contains("positive definite"));
}

#[test]
fn export_round_trips_and_rejects_bad_records() {
    let mut rng = StdRng::seed_from_u64(8);
    let p = random_problem(&mut rng, 6, 2, 5);
    let mut x = DVector::zeros(0);
    ActiveSetSolver::new().solve(&p, &mut x).unwrap();
    let rec = RecordedQp {
        scenario: "test".into(),
        tick: 3,
        time_s: 0.003,
        variables: (0..6).map(|i| format!("x{i}")).collect(),
        problem: p,
        solver: "active-set".into(),
        x,
    };
    let mut buf = Vec::new();
    write_recorded(&mut buf, std::slice::from_ref(&rec), "mem").unwrap();
    let back = read_recorded(std::io::Cursor::new(&buf), "mem").unwrap();
    assert_eq!(back.len(), 1);
    assert_eq!(back[0].problem.c_lower, rec.problem.c_lower);
    assert!((&back[0].problem.h - &rec.problem.h).amax() < 1e-12);
    let text = String::from_utf8(buf)
        .unwrap()
        .replace(FORMAT_VERSION, "other/9");
    let e = read_recorded(std::io::Cursor::new(text.as_bytes()), "qp.jsonl").unwrap_err();
    assert!(e.to_string().contains("qp.jsonl line 1"), "{e}");
}
