//! Regrasp planning end to end on one catalogue part: the robustness rule, lazy re-validation, and
//! the pose-uncertainty claim of the paper (two perpendicular handovers reach the 1 mm kitting
//! accuracy, a single arm that has to regrasp on the surface does not).

use parts_feeder::arm::CellLayout;
use parts_feeder::grasp::{GraspParams, Gripper};
use parts_feeder::regrasp::{GraphParams, PartModel, RegraspGraph, SearchOptions, StepKind};
use parts_feeder::uncertainty::{slip_sweep, NoiseModel};
use std::sync::OnceLock;

fn graph(layout: CellLayout) -> RegraspGraph {
    let part = parts_feeder::catalog_part("box_notched").unwrap();
    let model = PartModel::new(part, Gripper::default(), &GraspParams::default()).unwrap();
    RegraspGraph::build(model, layout, GraphParams::default()).unwrap()
}

fn four_arm() -> &'static RegraspGraph {
    static G: OnceLock<RegraspGraph> = OnceLock::new();
    G.get_or_init(|| graph(CellLayout::four_arm()))
}

fn start_pose(g: &RegraspGraph, placement: usize, yaw: f64) -> nalgebra::Isometry3<f64> {
    g.surface_pose(placement, yaw).unwrap()
}

#[test]
fn robust_plans_have_two_non_parallel_perpendicular_handovers() {
    let g = four_arm();
    let opts = SearchOptions::default();
    let accepted: Vec<usize> = (0..g.model.placements.len())
        .filter(|&i| g.model.placements[i].accepted())
        .collect();
    assert!(!accepted.is_empty());
    for &p in &accepted {
        let pose = start_pose(g, p, 0.4);
        let plan = g.plan(&pose, &opts).unwrap();
        let axes: Vec<_> = plan
            .steps
            .iter()
            .filter_map(|s| match s {
                StepKind::Handover {
                    axes_cos,
                    cross_axis_part,
                } => Some((*axes_cos, *cross_axis_part)),
                _ => None,
            })
            .collect();
        assert!(axes.len() >= 2, "placement {p}: {} handovers", axes.len());
        for (c, _) in &axes {
            assert!(
                *c <= opts.perpendicular_tol_rad.sin() + 1e-12,
                "not perpendicular: cos {c}"
            );
        }
        let cos = axes[0].1.dot(&axes[1].1).abs();
        assert!(
            cos <= opts.min_cross_angle_rad.cos() + 1e-12,
            "cross axes parallel: cos {cos}"
        );
        // Every node's joints reach its grasp: FK of q gives the TCP pose of (part pose * grasp).
        for nd in &plan.nodes {
            let mount = &g.layout.arms[nd.arm];
            let tcp = nd.pose_world_part * g.model.grasps[nd.grasp].pose_part_tcp;
            let fk = mount.fk_world(&nd.q);
            assert!((fk.translation.vector - tcp.translation.vector).norm() < 1e-9);
        }
        // Transfers keep arm and grasp; handovers change the arm.
        for (w, s) in plan.nodes.windows(2).zip(&plan.steps[1..]) {
            match s {
                StepKind::Transfer => assert!(w[0].arm == w[1].arm && w[0].grasp == w[1].grasp),
                StepKind::Handover { .. } => assert_ne!(w[0].arm, w[1].arm),
                StepKind::SurfaceRegrasp => assert_eq!(w[0].arm, w[1].arm),
                StepKind::Pick => panic!("pick inside a plan"),
            }
        }
        // Without the rule the plan is never more expensive.
        let plain = g
            .plan(
                &pose,
                &SearchOptions {
                    robust: false,
                    ..opts.clone()
                },
            )
            .unwrap();
        assert!(plain.cost <= plan.cost * opts.heuristic_weight + 1e-9);
    }
}

#[test]
fn failed_motions_are_invalidated_and_replanned() {
    let mut g = four_arm().clone();
    let pose = start_pose(&g, 0, 1.0);
    let opts = SearchOptions::default();
    let first = g.plan(&pose, &opts).unwrap();
    let bad = (first.nodes[1].key(), first.nodes[2].key());
    let mut calls = 0;
    let (plan, failures) = g
        .plan_validated(&pose, &opts, 10, &mut |_, a, b| {
            calls += 1;
            (a.key(), b.key()) != bad
        })
        .unwrap();
    assert_eq!(failures, 1);
    assert!(calls > plan.nodes.len() - 1);
    assert!(g.is_invalid(bad.0, bad.1));
    assert!(plan
        .nodes
        .windows(2)
        .all(|w| (w[0].key(), w[1].key()) != bad));
    // The default check (gripper and part stay above the surfaces) accepts a plan too.
    let mut h = four_arm().clone();
    let (p2, _) = h
        .plan_validated(&pose, &opts, 50, &mut |g, a, b| {
            g.motion_clear_of_surfaces(a, b)
        })
        .unwrap();
    assert!(p2.handovers() >= 2);
    // A validator that refuses everything exhausts the attempts with a clear error.
    let mut k = four_arm().clone();
    let err = k
        .plan_validated(&pose, &opts, 3, &mut |_, _, _| false)
        .unwrap_err();
    assert_eq!(
        err,
        parts_feeder::regrasp::SearchError::ValidationExhausted(3)
    );
}

#[test]
fn two_perpendicular_handovers_reach_kitting_accuracy_and_a_single_arm_does_not() {
    let four = four_arm();
    let single = graph(CellLayout::single_arm());
    let noise = NoiseModel::default();
    let slot = four.model.slot.placement;
    let clearance = four.model.slot.clearance_m;
    let slips: Vec<f64> = (0..=10).map(|i| i as f64 * 0.1e-3).collect();
    let mut starts = 0;
    for start in (0..four.model.placements.len())
        .filter(|&i| i != slot && four.model.placements[i].accepted())
    {
        let sweep = slip_sweep(four, &single, start, 0.5, &noise, &slips).unwrap();
        for &(slip, two, one) in &sweep {
            // Two non-parallel perpendicular handovers remove the pick error whatever its size ...
            assert!(
                two < clearance,
                "start {start}, slip {slip}: two handovers {two}"
            );
            if slip >= 0.2e-3 - 1e-12 {
                assert!(two < one, "start {start}, slip {slip}: {two} >= {one}");
            }
            // ... a single arm carries it into the tray: beyond 1 mm once the slip reaches 0.6 mm.
            if slip >= 0.6e-3 - 1e-12 {
                assert!(
                    one > clearance,
                    "start {start}, slip {slip}: single arm {one}"
                );
            }
        }
        // The single arm's error grows with the slip; the two-handover error does not depend on it.
        assert!(sweep.windows(2).all(|w| w[1].2 >= w[0].2 - 1e-12));
        let (lo, hi) = sweep
            .iter()
            .fold((f64::INFINITY, 0.0f64), |a, r| (a.0.min(r.1), a.1.max(r.1)));
        assert!(hi - lo < 0.05e-3, "two-handover error varies {lo}..{hi}");
        starts += 1;
    }
    assert!(starts >= 2);
}
