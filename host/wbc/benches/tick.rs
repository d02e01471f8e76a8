//! Per-tick cost of the whole-body controller on the scenarios: model update + QP build + solve,
//! median, 99th percentile and worst, next to the anchors (the paper's 200 Hz = 5 ms per tick, and
//! TSID's 0.2-0.4 ms for a 60-variable QP) and the project's target of 0.5 ms (1 kHz).
//!
//! `cargo bench -p humanoid-wbc` (add `-- --quick` for a shorter run).

use humanoid_wbc::qp::{ActiveSetSolver, ClarabelSolver, QpSolver};
use humanoid_wbc::scenarios::{pick, scrape, RunOptions, ScenarioReport};
use humanoid_wbc::Model;
use nalgebra::DVector;
use std::time::Instant;

const PAPER_TICK_S: f64 = 5e-3;
const TSID_TICK_S: (f64, f64) = (0.2e-3, 0.4e-3);
const TARGET_TICK_S: f64 = 0.5e-3;

fn quantile(sorted: &[f64], q: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

fn print(label: &str, r: &ScenarioReport) -> f64 {
    let mut total: Vec<f64> = r.ticks.iter().map(|t| t.tick_compute_s).collect();
    total.sort_by(f64::total_cmp);
    let split = |k: usize| {
        let mut v: Vec<f64> = r.ticks.iter().map(|t| t.tick_split_s[k]).collect();
        v.sort_by(f64::total_cmp);
        quantile(&v, 0.5)
    };
    let n = r.qps.first().map_or(0, |q| q.problem.n());
    // p99 and worst include the scheduling noise of a shared 2-core machine.
    let (med, p99, worst) = (
        quantile(&total, 0.5),
        quantile(&total, 0.99),
        *total.last().unwrap_or(&0.0),
    );
    println!(
        "{label}: {} ticks, solver {}{}",
        total.len(),
        r.summary.solver,
        if n > 0 {
            format!(", {n} QP variables")
        } else {
            String::new()
        }
    );
    println!(
        "  per tick: median {:.3} ms (model {:.3}, build {:.3}, solve {:.3}), p99 {:.3} ms, worst {:.3} ms",
        med * 1e3,
        split(0) * 1e3,
        split(1) * 1e3,
        split(2) * 1e3,
        p99 * 1e3,
        worst * 1e3
    );
    println!(
        "  paper 5 ms (200 Hz) / ours = {:.1}; ours / TSID 0.2-0.4 ms (60-variable QP) = {:.2}-{:.2}; ours / target 0.5 ms = {:.2} ({})",
        PAPER_TICK_S / med,
        med / TSID_TICK_S.0,
        med / TSID_TICK_S.1,
        med / TARGET_TICK_S,
        if med <= TARGET_TICK_S { "meets" } else { "misses" }
    );
    med
}

fn solve_times(r: &ScenarioReport, solver: &mut dyn QpSolver) -> Vec<f64> {
    let mut x = DVector::zeros(0);
    let mut t: Vec<f64> = r
        .qps
        .iter()
        .map(|q| {
            let t0 = Instant::now();
            solver
                .solve(&q.problem, &mut x)
                .expect("recorded problem solves");
            t0.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let model = Model::humanoid().expect("shipped model");
    let scale = if quick { 0.2 } else { 1.0 };
    let base = RunOptions {
        time_scale: scale,
        record_qp_every: Some(50),
        ..RunOptions::default()
    };
    let scrape20 = scrape::run(
        &model,
        &scrape::ScrapeOptions::default(),
        &base,
        &mut |_| {},
    )
    .expect("scrape");
    let ours = print("scrape 20 N, active-set (ours)", &scrape20);
    let pick = pick::run(&model, &pick::PickOptions::default(), &base, &mut |_| {}).expect("pick");
    print("squat and pick, active-set (ours)", &pick);
    // The same recorded problems, solve only: clarabel against the active-set solver (cold, so
    // the comparison carries no warm-start advantage).
    let mut cold = ActiveSetSolver::new();
    cold.warm_start = false;
    let gi = solve_times(&scrape20, &mut cold);
    let cl = solve_times(&scrape20, &mut ClarabelSolver::default());
    println!("QP solve only, {} recorded scrape problems (70 variables, 18 equalities, 96 double-sided rows):", gi.len());
    println!(
        "  active-set (cold): median {:.3} ms, worst {:.3} ms",
        quantile(&gi, 0.5) * 1e3,
        gi[gi.len() - 1] * 1e3
    );
    println!(
        "  clarabel 0.11:     median {:.3} ms, worst {:.3} ms = {:.1}x the active-set median; with model and build it misses the 0.5 ms target by {:.1}x",
        quantile(&cl, 0.5) * 1e3,
        cl[cl.len() - 1] * 1e3,
        quantile(&cl, 0.5) / quantile(&gi, 0.5),
        (quantile(&cl, 0.5) + ours - quantile(&gi, 0.5)) / TARGET_TICK_S
    );
}
