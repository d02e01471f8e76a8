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

/// Scale of the stationarity residual: the largest term of `H x + g`.
pub(crate) fn gradient_scale(p: &QpProblem, x: &DVector<f64>) -> f64 {
    1.0 + (&p.h * x).amax().max(p.g.amax())
}

/// The active-set solution's KKT residuals (its own multipliers) and clarabel's (its own), both
/// within tolerance; the active-set solver's to rounding (it solves the KKT system exactly on its
/// active set), clarabel's to its interior-point tolerances.
pub(crate) fn assert_kkt(
    p: &QpProblem,
    gi: &ActiveSetSolver,
    xa: &DVector<f64>,
    cl: &ClarabelSolver,
    xc: &DVector<f64>,
    what: &str,
) {
    let (mut y, mut z) = (DVector::zeros(0), DVector::zeros(0));
    gi.multipliers(&mut y, &mut z);
    let ka = p.kkt_residuals(xa, &y, &z);
    let scale = gradient_scale(p, xa);
    let zscale = 1.0 + y.amax().max(z.amax());
    assert!(ka.stationarity < 1e-9 * scale, "{what}: active-set {ka:?}");
    assert!(ka.primal < 1e-7, "{what}: active-set {ka:?}");
    assert!(ka.dual == 0.0, "{what}: active-set {ka:?}");
    assert!(
        ka.complementarity < 1e-8 * zscale,
        "{what}: active-set {ka:?}"
    );
    assert!(
        (0..p.c.nrows()).all(|i| {
            let cx = p.c.row(i).dot(&xa.transpose());
            (z[i] >= 0.0 || cx - p.c_upper[i] > -1e-7) && (z[i] <= 0.0 || cx - p.c_lower[i] < 1e-7)
        }),
        "{what}: a multiplier sits on a bound that is not active"
    );
    cl.multipliers(&mut y, &mut z);
    let kc = p.kkt_residuals(xc, &y, &z);
    let zscale = 1.0 + y.amax().max(z.amax());
    assert!(kc.stationarity < 1e-6 * scale, "{what}: clarabel {kc:?}");
    assert!(kc.primal < 1e-6, "{what}: clarabel {kc:?}");
    assert!(kc.dual == 0.0, "{what}: clarabel {kc:?}");
    assert!(
        kc.complementarity < 1e-6 * zscale,
        "{what}: clarabel {kc:?}"
    );
}

/// Both solvers agree on thousands of random problems: same objective, feasible, same minimiser,
/// KKT residuals within tolerance. Problems come in runs of one shape, so the active-set solver
/// warm-starts from the previous (unrelated) problem's active set: a stale guess.
#[test]
fn active_set_matches_clarabel_on_random_problems() {
    let mut rng = StdRng::seed_from_u64(42);
    let mut gi = ActiveSetSolver::new();
    let mut cl = ClarabelSolver::default();
    let (mut xa, mut xc) = (DVector::zeros(0), DVector::zeros(0));
    let (mut n, mut m_eq, mut m_in) = (0, 0, 0);
    let mut starts = std::collections::HashMap::new();
    for trial in 0..2000 {
        if trial % 4 == 0 {
            n = rng.random_range(2..30);
            m_eq = rng.random_range(0..n / 2 + 1);
            m_in = rng.random_range(0..2 * n);
        }
        let p = random_problem(&mut rng, n, m_eq, m_in);
        gi.solve(&p, &mut xa)
            .unwrap_or_else(|e| panic!("trial {trial}: {e}"));
        *starts.entry(gi.last_start()).or_insert(0) += 1;
        cl.solve(&p, &mut xc)
            .unwrap_or_else(|e| panic!("trial {trial}: {e}"));
        assert_kkt(&p, &gi, &xa, &cl, &xc, &format!("trial {trial}"));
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
    // The stale guesses were exercised, repaired as well as accepted.
    assert!(
        starts.get(&WarmStart::Repaired).copied().unwrap_or(0) > 100,
        "{starts:?}"
    );
    assert!(
        starts.get(&WarmStart::Cold).copied().unwrap_or(0) > 100,
        "{starts:?}"
    );
}

/// Wrong working-set guesses still reach the optimum. Each guess would give a different point if the
/// solver trusted it (the minimum on the wrong face): forcing inactive constraints active (negative
/// multipliers), leaving active ones out (violations), every inequality at once (opposite bounds of
/// a row, more rows than variables: dependent), guesses from other problems. The right guess is
/// accepted without an iteration.
#[test]
fn warm_start_from_wrong_guesses_reaches_the_optimum() {
    let mut rng = StdRng::seed_from_u64(7);
    let mut cl = ClarabelSolver::default();
    let (mut x_ref, mut x, mut xc) = (DVector::zeros(0), DVector::zeros(0), DVector::zeros(0));
    let mut repaired = 0;
    for trial in 0..200 {
        let (n, m_eq, m_in) = (20, 4, 40);
        let p = random_problem(&mut rng, n, m_eq, m_in);
        let mut cold = ActiveSetSolver::new();
        cold.warm_start = false;
        cold.solve(&p, &mut x_ref).unwrap();
        let right: Vec<usize> = cold.active_inequalities().collect();
        cl.solve(&p, &mut xc).unwrap();
        let present = |k: usize| {
            let i = k / 2;
            if k.is_multiple_of(2) {
                p.c_lower[i].is_finite()
            } else {
                p.c_upper[i].is_finite()
            }
        };
        let inactive: Vec<usize> = (0..2 * m_in)
            .filter(|k| present(*k) && !right.contains(k))
            .collect();
        let mut wrong: Vec<(&str, Vec<usize>)> = vec![
            ("every inequality", (0..2 * m_in).collect()),
            ("every inactive one", inactive.clone()),
            ("the right ones plus inactive ones", {
                let mut g = right.clone();
                g.extend(inactive.iter().step_by(3));
                g
            }),
            (
                "random",
                (0..2 * m_in)
                    .filter(|_| rng.random_range(0..4) == 0)
                    .collect(),
            ),
        ];
        if !right.is_empty() {
            wrong.push(("one active left out", right[1..].to_vec()));
            wrong.push((
                "only the other bound of each active row",
                right.iter().map(|k| k ^ 1).collect(),
            ));
        }
        for (what, guess) in &wrong {
            let mut warm = ActiveSetSolver::new();
            warm.solve(&p, &mut x).unwrap(); // shape known: the guess is taken
            warm.set_guess(guess);
            warm.solve(&p, &mut x)
                .unwrap_or_else(|e| panic!("trial {trial}, guess {what}: {e}"));
            let mut sorted_guess: Vec<usize> =
                guess.iter().copied().filter(|&k| present(k)).collect();
            sorted_guess.sort_unstable();
            sorted_guess.dedup();
            let mut sorted_right = right.clone();
            sorted_right.sort_unstable();
            if sorted_guess != sorted_right {
                assert_ne!(
                    warm.last_start(),
                    WarmStart::Accepted,
                    "trial {trial}, guess {what}: a wrong guess was accepted"
                );
                repaired += 1;
            }
            assert!(
                (&x - &x_ref).amax() < 1e-8 * (1.0 + x_ref.amax()),
                "trial {trial}, guess {what}: x differs by {}",
                (&x - &x_ref).amax()
            );
            assert_kkt(
                &p,
                &warm,
                &x,
                &cl,
                &xc,
                &format!("trial {trial}, guess {what}"),
            );
        }
        // The right guess is accepted as it stands, and gives the same point.
        let mut warm = ActiveSetSolver::new();
        warm.solve(&p, &mut x).unwrap();
        warm.set_guess(&right);
        warm.solve(&p, &mut x).unwrap();
        assert_eq!(warm.last_start(), WarmStart::Accepted, "trial {trial}");
        assert_eq!(warm.last_iterations, 0);
        assert!((&x - &x_ref).amax() < 1e-8 * (1.0 + x_ref.amax()));
    }
    assert!(repaired > 500, "{repaired} wrong guesses");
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
    // With a guess too: the repaired run and the cold restart both find it infeasible.
    let mut warm = ActiveSetSolver::new();
    let mut feasible = p.clone();
    feasible.c_lower[0] = -1.0;
    warm.solve(&feasible, &mut x).unwrap();
    warm.set_guess(&[0, 2]);
    let e = warm.solve(&p, &mut x).unwrap_err();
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
