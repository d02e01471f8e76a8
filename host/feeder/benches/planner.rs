//! Planner benchmarks (`cargo bench -p parts-feeder --bench planner`): regrasp graph build time per
//! part and for all eleven (target: under 5 s on one core), and query time per plan on a warm graph
//! (target: under 5 ms), printed with the ratio to each target.
//!
//! Queries: every accepted placement of every part at 8 yaws, robustness rule on. Each query is
//! timed `REPEATS` times and its best time kept (the machine is shared; the best run is the one
//! least disturbed by other processes). Times are reported as mean, median, p99 (nearest rank) and
//! worst, for all queries and split into queries that found a plan and queries that end without
//! one. The same queries are then timed with `plan_exhaustive`, the search without the feasibility
//! summary, and every result is checked to be identical.

use parts_feeder::arm::CellLayout;
use parts_feeder::grasp::{GraspParams, Gripper};
use parts_feeder::regrasp::{
    GraphParams, PartModel, Plan, RegraspGraph, SearchError, SearchOptions,
};
use std::time::Instant;

const BUILD_TARGET_S: f64 = 5.0;
const QUERY_TARGET_S: f64 = 5.0e-3;
const REPEATS: usize = 3;

/// Mean, median, p99 (nearest rank) and worst of `times`, s.
fn stats(times: &[f64]) -> Option<(f64, f64, f64, f64)> {
    if times.is_empty() {
        return None;
    }
    let mut t = times.to_vec();
    t.sort_by(f64::total_cmp);
    let rank = |q: f64| t[((q * t.len() as f64).ceil() as usize).clamp(1, t.len()) - 1];
    Some((
        t.iter().sum::<f64>() / t.len() as f64,
        rank(0.5),
        rank(0.99),
        t[t.len() - 1],
    ))
}

fn line(label: &str, times: &[f64]) -> String {
    match stats(times) {
        None => format!("  {label:34} (none)"),
        Some((mean, median, p99, worst)) => format!(
            "  {label:34} mean {:6.2}  median {:6.2}  p99 {:6.2}  worst {:6.2} ms   ratio to {:.0} ms: mean {:.2}  p99 {:.2}  worst {:.2}  ({} queries)",
            mean * 1e3,
            median * 1e3,
            p99 * 1e3,
            worst * 1e3,
            QUERY_TARGET_S * 1e3,
            mean / QUERY_TARGET_S,
            p99 / QUERY_TARGET_S,
            worst / QUERY_TARGET_S,
            times.len()
        ),
    }
}

/// Best of `REPEATS` runs of `f`, with its (identical) result.
fn timed(mut f: impl FnMut() -> Result<Plan, SearchError>) -> (f64, Result<Plan, SearchError>) {
    let mut best = f64::INFINITY;
    let mut out = None;
    for _ in 0..REPEATS {
        let t = Instant::now();
        let r = f();
        best = best.min(t.elapsed().as_secs_f64());
        out = Some(r);
    }
    (best, out.expect("REPEATS >= 1"))
}

#[derive(Default)]
struct Split {
    all: Vec<f64>,
    found: Vec<f64>,
    none: Vec<f64>,
}

impl Split {
    fn add(&mut self, dt: f64, found: bool) {
        self.all.push(dt);
        if found {
            self.found.push(dt);
        } else {
            self.none.push(dt);
        }
    }
    fn print(&self, what: &str) {
        println!("{}", line(&format!("{what}: all"), &self.all));
        println!("{}", line(&format!("{what}: found a plan"), &self.found));
        println!("{}", line(&format!("{what}: no plan"), &self.none));
    }
}

fn main() {
    let parts = parts_feeder::catalog().expect("catalogue parts");
    println!(
        "regrasp graph build (grasp sampling + graph + feasibility summary), best of 3 runs, one thread"
    );
    let mut total = 0.0;
    let mut graphs = Vec::new();
    for part in &parts {
        let mut best = f64::INFINITY;
        let mut graph = None;
        for _ in 0..3 {
            let t = Instant::now();
            let model = PartModel::new(part.clone(), Gripper::default(), &GraspParams::default())
                .expect("model");
            let g = RegraspGraph::build(model, CellLayout::four_arm(), GraphParams::default())
                .expect("graph");
            best = best.min(t.elapsed().as_secs_f64());
            graph = Some(g);
        }
        let g = graph.expect("built");
        println!(
            "  {:16} {:7.1} ms  ({} grasps, {} nodes, {} handover edges)",
            part.name,
            best * 1e3,
            g.model.grasps.len(),
            g.nodes.len(),
            g.handover_edge_count()
        );
        total += best;
        graphs.push(g);
    }
    println!(
        "  all eleven       {:7.3} s   target {:.1} s   ratio {:.2}",
        total,
        BUILD_TARGET_S,
        total / BUILD_TARGET_S
    );
    println!(
        "plan query on a warm graph (robustness rule on), every accepted placement x 8 yaws, best of {REPEATS}"
    );
    let opts = SearchOptions::default();
    let (mut fast, mut reference) = (Split::default(), Split::default());
    let (mut no_start, mut by_summary) = (0, 0);
    for g in &graphs {
        let mut times = Vec::new();
        for p in (0..g.model.placements.len()).filter(|&p| g.model.placements[p].accepted()) {
            for k in 0..8 {
                let pose = g
                    .surface_pose(p, 0.1 + k as f64 * 0.785)
                    .expect("placement");
                let (dt, r) = timed(|| g.plan(&pose, &opts));
                let (dt_ref, r_ref) = timed(|| g.plan_exhaustive(&pose, &opts));
                assert_eq!(
                    r, r_ref,
                    "{} placement {p} yaw {k}: the early exit changed the result",
                    g.model.part.name
                );
                fast.add(dt, r.is_ok());
                reference.add(dt_ref, r_ref.is_ok());
                times.push(dt);
                if r == Err(SearchError::NoStartGrasp) {
                    no_start += 1;
                } else if g.plan_may_exist(&pose, &opts) == Some(false) {
                    by_summary += 1;
                }
            }
        }
        let (mean, median, p99, worst) = stats(&times).expect("queries");
        println!(
            "  {:16} mean {:6.2}  median {:6.2}  p99 {:6.2}  worst {:6.2} ms  ({} queries)",
            g.model.part.name,
            mean * 1e3,
            median * 1e3,
            p99 * 1e3,
            worst * 1e3,
            times.len()
        );
    }
    fast.print("plan");
    println!(
        "  {} of {} queries end without a plan: {} proved by the feasibility summary without a search, {} without a start grasp, {} by an exhaustive search",
        fast.none.len(),
        fast.all.len(),
        by_summary,
        no_start,
        fast.none.len() - by_summary - no_start
    );
    println!("the same queries with plan_exhaustive (no summary; results identical)");
    reference.print("plan_exhaustive");
}
