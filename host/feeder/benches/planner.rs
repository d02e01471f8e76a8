//! Planner benchmarks (`cargo bench -p parts-feeder`): regrasp graph build time per part and for
//! all eleven (target: under 5 s on one core), and query time per plan on a warm graph (target:
//! under 5 ms), printed with the ratio to each target.

use parts_feeder::arm::CellLayout;
use parts_feeder::grasp::{GraspParams, Gripper};
use parts_feeder::regrasp::{GraphParams, PartModel, RegraspGraph, SearchOptions};
use std::time::Instant;

const BUILD_TARGET_S: f64 = 5.0;
const QUERY_TARGET_S: f64 = 5.0e-3;

fn main() {
    let parts = parts_feeder::catalog().expect("catalogue parts");
    println!("regrasp graph build (grasp sampling + graph), best of 3 runs, one thread");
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
    println!("plan query on a warm graph (robustness rule on), every accepted placement x 8 yaws");
    let opts = SearchOptions::default();
    let mut all = Vec::new();
    let mut failures = 0;
    let (mut ok_times, mut failed_times) = (Vec::new(), Vec::new());
    for g in &graphs {
        let mut times = Vec::new();
        for p in (0..g.model.placements.len()).filter(|&p| g.model.placements[p].accepted()) {
            for k in 0..8 {
                let pose = g
                    .surface_pose(p, 0.1 + k as f64 * 0.785)
                    .expect("placement");
                let t = Instant::now();
                let r = g.plan(&pose, &opts);
                times.push(t.elapsed().as_secs_f64());
                let dt = *times.last().expect("just pushed");
                if r.is_err() {
                    failures += 1;
                    failed_times.push(dt);
                } else {
                    ok_times.push(dt);
                }
            }
        }
        times.sort_by(f64::total_cmp);
        let mean = times.iter().sum::<f64>() / times.len().max(1) as f64;
        println!(
            "  {:16} mean {:6.2} ms  median {:6.2} ms  max {:6.2} ms  ({} queries)",
            g.model.part.name,
            mean * 1e3,
            times[times.len() / 2] * 1e3,
            times[times.len() - 1] * 1e3,
            times.len()
        );
        all.extend(times);
    }
    all.sort_by(f64::total_cmp);
    let mean = all.iter().sum::<f64>() / all.len().max(1) as f64;
    let median = all[all.len() / 2];
    println!(
        "  all parts        mean {:6.2} ms  median {:6.2} ms  target {:.1} ms   ratio (mean) {:.2}  ratio (median) {:.2}  ({} of {} found no robust plan)",
        mean * 1e3,
        median * 1e3,
        QUERY_TARGET_S * 1e3,
        mean / QUERY_TARGET_S,
        median / QUERY_TARGET_S,
        failures,
        all.len()
    );
    let mean_of = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    println!(
        "  queries that found a plan: mean {:.2} ms (ratio {:.2}); exhaustive searches that proved none: mean {:.2} ms",
        mean_of(&ok_times) * 1e3,
        mean_of(&ok_times) / QUERY_TARGET_S,
        mean_of(&failed_times) * 1e3
    );
}
