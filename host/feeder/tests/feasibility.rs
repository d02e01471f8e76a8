//! The feasibility summary that lets `plan` prove "no plan" without a search: the early exit never
//! changes a result (same plan, same cost, same error as `plan_exhaustive`, the search without it),
//! it never reports "no plan" when the search finds one, and invalidated edges (lazy re-validation)
//! keep it current.

use nalgebra::{Isometry3, Vector3};
use parts_feeder::arm::CellLayout;
use parts_feeder::grasp::{GraspParams, Gripper};
use parts_feeder::regrasp::graph::NodeKey;
use parts_feeder::regrasp::{
    GraphParams, PartModel, RegraspGraph, SearchError, SearchOptions, StepKind,
};
use std::sync::OnceLock;

const PARTS: [&str; 4] = ["shaft_stepped", "cam_lever", "box_notched", "pin_flange"];

/// Four-arm graph of one of `PARTS`, built once for all tests (a copy, to invalidate edges in).
fn graph(name: &str) -> RegraspGraph {
    static GRAPHS: [OnceLock<RegraspGraph>; 4] = [const { OnceLock::new() }; 4];
    let i = PARTS.iter().position(|&p| p == name).unwrap();
    GRAPHS[i]
        .get_or_init(|| {
            let part = parts_feeder::catalog_part(name).unwrap();
            let model = PartModel::new(part, Gripper::default(), &GraspParams::default()).unwrap();
            RegraspGraph::build(model, CellLayout::four_arm(), GraphParams::default()).unwrap()
        })
        .clone()
}

/// Start poses: every accepted placement at `yaws` yaws.
fn starts(g: &RegraspGraph, yaws: usize) -> Vec<Isometry3<f64>> {
    (0..g.model.placements.len())
        .filter(|&p| g.model.placements[p].accepted())
        .flat_map(|p| {
            (0..yaws).map(move |k| {
                g.surface_pose(p, 0.1 + std::f64::consts::TAU * k as f64 / yaws as f64)
                    .unwrap()
            })
        })
        .collect()
}

#[derive(Debug, Default)]
struct Tally {
    found: usize,
    no_plan: usize,
    proved_by_summary: usize,
}

/// `plan` and `plan_exhaustive` agree exactly on every query, and wherever the summary says
/// "no plan" the exhaustive search finds none.
fn check_agreement(g: &RegraspGraph, poses: &[Isometry3<f64>], opts: &SearchOptions) -> Tally {
    let mut t = Tally::default();
    for (i, pose) in poses.iter().enumerate() {
        let fast = g.plan(pose, opts);
        let reference = g.plan_exhaustive(pose, opts);
        let may = g.plan_may_exist(pose, opts);
        if may == Some(false) {
            assert_eq!(
                reference,
                Err(SearchError::NoPath {
                    robust: opts.robust
                }),
                "{} query {i}: the summary says no plan, the exhaustive search disagrees",
                g.model.part.name
            );
            t.proved_by_summary += 1;
        }
        assert_eq!(
            fast, reference,
            "{} query {i}: the early exit changed the result",
            g.model.part.name
        );
        match reference {
            Ok(_) => t.found += 1,
            Err(_) => t.no_plan += 1,
        }
    }
    t
}

#[test]
fn early_exit_returns_the_exhaustive_result_on_several_parts() {
    let opts = SearchOptions::default();
    let mut total = Tally::default();
    for (name, yaws) in [
        ("shaft_stepped", 1),
        ("cam_lever", 4),
        ("box_notched", 2),
        ("pin_flange", 2),
    ] {
        let g = graph(name);
        let t = check_agreement(&g, &starts(&g, yaws), &opts);
        total.found += t.found;
        total.no_plan += t.no_plan;
        total.proved_by_summary += t.proved_by_summary;
    }
    // Both outcomes occur, and the early exit fires (else the test would prove nothing about it).
    assert!(total.found >= 10, "{total:?}");
    assert!(total.proved_by_summary >= 8, "{total:?}");
    assert!(total.no_plan >= total.proved_by_summary, "{total:?}");
}

#[test]
fn stricter_rules_and_other_options_agree_with_the_exhaustive_search() {
    // Tighter tolerances turn found plans into proofs of none on parts with tilted axes; the
    // summary for each rule is prepared on demand. Costs do not change which summary answers.
    let rules = [
        SearchOptions {
            min_cross_angle_rad: 85f64.to_radians(),
            perpendicular_tol_rad: 2f64.to_radians(),
            ..SearchOptions::default()
        },
        SearchOptions {
            allow_surface_regrasp: false,
            regrasp_cost: 2.0,
            ..SearchOptions::default()
        },
        SearchOptions {
            robust: false,
            ..SearchOptions::default()
        },
    ];
    let mut total = Tally::default();
    for name in ["cam_lever", "pin_flange"] {
        let mut g = graph(name);
        for opts in &rules {
            assert_eq!(
                g.plan_may_exist(&starts(&g, 1)[0], opts),
                None,
                "no summary yet"
            );
            g.prepare_feasibility(opts);
            let t = check_agreement(&g, &starts(&g, 2), opts);
            total.found += t.found;
            total.no_plan += t.no_plan;
            total.proved_by_summary += t.proved_by_summary;
        }
    }
    assert!(total.found >= 10, "{total:?}");
    assert!(total.proved_by_summary >= 4, "{total:?}");
}

/// Handover edges (giver key, receiver key) of `g`, with their cross axes.
fn handover_edges(g: &RegraspGraph) -> Vec<(NodeKey, NodeKey, f64, Vector3<f64>)> {
    g.handovers
        .iter()
        .enumerate()
        .flat_map(|(i, es)| {
            es.iter()
                .map(move |e| (g.key(i as u32), g.key(e.to), e.axes_cos, e.cross_axis_part))
        })
        .collect()
}

/// The arm that works at the tray.
fn tray_arm(g: &RegraspGraph) -> usize {
    let tray = g
        .layout
        .station_of(parts_feeder::arm::cell::StationKind::Tray)
        .unwrap();
    (0..g.layout.arms.len())
        .find(|&a| g.layout.serves(a, tray))
        .unwrap()
}

#[test]
fn invalidated_edges_update_the_summary_exactly() {
    // Random batches of invalidated handover edges: after each batch the summary kept up to date
    // by `invalidate_edges` answers like one computed from scratch, and `plan` still returns the
    // exhaustive result, until no query has a plan left.
    let mut g = graph("cam_lever");
    let opts = SearchOptions::default();
    let poses = starts(&g, 1);
    let edges = handover_edges(&g);
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let mut rounds = 0;
    loop {
        let mut fresh = g.clone();
        fresh.refresh_feasibility();
        for (i, pose) in poses.iter().enumerate() {
            assert_eq!(
                g.plan_may_exist(pose, &opts),
                fresh.plan_may_exist(pose, &opts),
                "round {rounds}, query {i}: the updated summary differs from a fresh one"
            );
        }
        let t = check_agreement(&g, &poses, &opts);
        if t.found == 0 {
            assert!(t.proved_by_summary > 0, "{t:?}");
            break;
        }
        // Invalidate a third of the remaining handover edges, and the pick of a plan found (an
        // edge out of a start, checked per query).
        let mut batch: Vec<(NodeKey, NodeKey)> = edges
            .iter()
            .filter(|e| !g.is_invalid(e.0, e.1) && next() % 3 == 0)
            .map(|e| (e.0, e.1))
            .collect();
        if let Some(plan) = poses.iter().find_map(|p| g.plan(p, &opts).ok()) {
            batch.push((plan.nodes[0].key(), plan.nodes[1].key()));
        }
        g.invalidate_edges(batch);
        rounds += 1;
        assert!(rounds < 40, "handover edges never ran out");
    }
    assert!(rounds >= 2, "{rounds} rounds");
}

#[test]
fn invalidating_every_last_handover_is_proved_without_a_search() {
    let mut g = graph("box_notched");
    let opts = SearchOptions::default();
    let pose = starts(&g, 1)[0];
    assert_eq!(g.plan_may_exist(&pose, &opts), Some(true));
    let plan = g.plan(&pose, &opts).unwrap();
    // Keep only the last handover of this plan among the handovers to the tray arm.
    let arm = tray_arm(&g);
    let last = plan
        .nodes
        .windows(2)
        .zip(&plan.steps[1..])
        .filter(|(_, s)| matches!(s, StepKind::Handover { .. }))
        .map(|(w, _)| (w[0].key(), w[1].key()))
        .find(|e| e.1 .0 == arm)
        .unwrap();
    let others: Vec<(NodeKey, NodeKey)> = handover_edges(&g)
        .into_iter()
        .map(|e| (e.0, e.1))
        .filter(|e| e.1 .0 == arm && *e != last)
        .collect();
    g.invalidate_edges(others);
    let replanned = g.plan(&pose, &opts).unwrap();
    assert_eq!(replanned, g.plan_exhaustive(&pose, &opts).unwrap());
    assert!(replanned
        .nodes
        .windows(2)
        .any(|w| (w[0].key(), w[1].key()) == last));
    // Lazy re-validation: the motion of that handover fails. It is invalidated, the summary is
    // updated, and the next attempt ends at once with "no plan" instead of exhausting attempts.
    let mut checked = 0;
    let err = g
        .plan_validated(&pose, &opts, 5, &mut |_, a, b| {
            checked += 1;
            (a.key(), b.key()) != last
        })
        .unwrap_err();
    assert_eq!(err, SearchError::NoPath { robust: true });
    assert!(checked >= 1);
    assert!(g.is_invalid(last.0, last.1));
    // (The exhaustive search, slow here, is run for two start poses.)
    for (i, p) in starts(&g, 2).iter().enumerate() {
        assert_eq!(g.plan_may_exist(p, &opts), Some(false));
        assert_eq!(g.plan(p, &opts), Err(SearchError::NoPath { robust: true }));
        if i < 2 {
            assert_eq!(g.plan(p, &opts), g.plan_exhaustive(p, &opts));
        }
    }
    // Without the rule no plan is left either (the tray arm gets the part only by a handover).
    let plain = SearchOptions {
        robust: false,
        ..SearchOptions::default()
    };
    g.prepare_feasibility(&plain);
    assert_eq!(g.plan_may_exist(&pose, &plain), Some(false));
    assert_eq!(
        g.plan_exhaustive(&pose, &plain),
        Err(SearchError::NoPath { robust: false })
    );
}

#[test]
fn parallel_cross_axes_alone_cannot_satisfy_the_rule() {
    // Leave only perpendicular handovers whose cross axis is parallel to one direction: every
    // robust plan needs two cross axes 60 deg apart, so none is left, while plans without the
    // rule still exist. The summary's cross-axis classes must see this.
    let mut g = graph("box_notched");
    let opts = SearchOptions::default();
    let sin_perp = opts.perpendicular_tol_rad.sin();
    let pose = starts(&g, 1)[0];
    let plan = g.plan(&pose, &opts).unwrap();
    let keep = plan
        .steps
        .iter()
        .find_map(|s| match s {
            StepKind::Handover {
                cross_axis_part, ..
            } => Some(*cross_axis_part),
            _ => None,
        })
        .unwrap();
    let drop: Vec<(NodeKey, NodeKey)> = handover_edges(&g)
        .into_iter()
        .filter(|e| e.2 <= sin_perp && e.3.dot(&keep).abs() < 0.99)
        .map(|e| (e.0, e.1))
        .collect();
    assert!(!drop.is_empty());
    g.invalidate_edges(drop);
    for (i, p) in starts(&g, 2).iter().enumerate() {
        assert_eq!(g.plan_may_exist(p, &opts), Some(false));
        assert_eq!(g.plan(p, &opts), Err(SearchError::NoPath { robust: true }));
        if i >= 2 {
            continue;
        }
        assert_eq!(
            g.plan_exhaustive(p, &opts),
            Err(SearchError::NoPath { robust: true })
        );
        let plain = g
            .plan(
                p,
                &SearchOptions {
                    robust: false,
                    ..SearchOptions::default()
                },
            )
            .unwrap();
        assert!(plain.handovers() >= 2);
    }
}
