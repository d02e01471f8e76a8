//! Drawing a regrasp plan (SVG): the cell seen from above with the part's route, and one side view
//! (world x-z) per plan node with the part and the holding gripper's fingers and palm.

use crate::pipeline::report::ReportError;
use crate::placement::hull2_indices;
use crate::regrasp::{Plan, RegraspGraph, StepKind};
use nalgebra::{Isometry3, Point3};
use parry3d_f64::math::Vector2;
use plotters::prelude::*;
use std::path::Path;

fn outline(points: &[Point3<f64>], axes: (usize, usize)) -> Vec<(f64, f64)> {
    let flat: Vec<Vector2> = points
        .iter()
        .map(|p| Vector2::new(p[axes.0], p[axes.1]))
        .collect();
    hull2_indices(&flat)
        .iter()
        .map(|&i| (flat[i].x, flat[i].y))
        .collect()
}

/// Draws `plan` of `graph` into an SVG file at `path`.
pub fn plan_svg(graph: &RegraspGraph, plan: &Plan, path: &Path) -> Result<(), ReportError> {
    let err = |x: String| ReportError::Plot {
        path: path.display().to_string(),
        reason: x,
    };
    let n = plan.nodes.len();
    let width = 260 * n.max(4) as u32;
    let root = SVGBackend::new(path, (width, 720)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| err(x.to_string()))?;
    let (top, bottom) = root.split_vertically(400);
    // Top view of the cell.
    let layout = &graph.layout;
    let xs = layout
        .arms
        .iter()
        .map(|a| a.pose_world_base.translation.x)
        .chain(layout.stations.iter().map(|s| s.position_world_m.x));
    let (x0, x1) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |a, x| {
        (a.0.min(x), a.1.max(x))
    });
    let mut chart = ChartBuilder::on(&top)
        .caption(
            format!(
                "{}: {} handovers, {} surface regrasps, cost {:.2}",
                graph.model.part.name,
                plan.handovers(),
                plan.surface_regrasps(),
                plan.cost
            ),
            ("sans-serif", 18),
        )
        .margin(15)
        .x_label_area_size(30)
        .y_label_area_size(40)
        .build_cartesian_2d((x0 - 0.3)..(x1 + 0.3), -0.3f64..0.7)
        .map_err(|x| err(x.to_string()))?;
    chart
        .configure_mesh()
        .x_desc("world x [m]")
        .y_desc("world y [m]")
        .draw()
        .map_err(|x| err(x.to_string()))?;
    for a in &layout.arms {
        let p = a.pose_world_base.translation.vector;
        chart
            .draw_series([Circle::new((p.x, p.y), 14, BLACK.mix(0.6).filled())])
            .map_err(|x| err(x.to_string()))?;
        chart
            .draw_series([Text::new(
                a.name.clone(),
                (p.x - 0.08, p.y - 0.08),
                ("sans-serif", 12),
            )])
            .map_err(|x| err(x.to_string()))?;
    }
    for s in &layout.stations {
        let p = s.position_world_m;
        chart
            .draw_series([Rectangle::new(
                [(p.x - 0.04, p.y - 0.04), (p.x + 0.04, p.y + 0.04)],
                BLUE.mix(0.3).filled(),
            )])
            .map_err(|x| err(x.to_string()))?;
        chart
            .draw_series([Text::new(
                s.name.clone(),
                (p.x - 0.08, p.y + 0.1),
                ("sans-serif", 12),
            )])
            .map_err(|x| err(x.to_string()))?;
    }
    if let Some(tray) = layout.station_of(crate::arm::StationKind::Tray) {
        let m = &graph.model;
        let pins = m
            .slot
            .pins_world_m(&m.placements, &layout.stations[tray].position_world_m);
        chart
            .draw_series(
                pins.iter()
                    .map(|p| Circle::new((p.x, p.y), 3, BLACK.filled())),
            )
            .map_err(|x| err(x.to_string()))?;
    }
    let route: Vec<(f64, f64)> = plan
        .nodes
        .iter()
        .map(|nd| {
            (
                nd.pose_world_part.translation.x,
                nd.pose_world_part.translation.y,
            )
        })
        .collect();
    chart
        .draw_series(LineSeries::new(route.clone(), RED.stroke_width(3)))
        .map_err(|x| err(x.to_string()))?;
    chart
        .draw_series(route.iter().map(|&p| Circle::new(p, 5, RED.filled())))
        .map_err(|x| err(x.to_string()))?;
    // One side view per node.
    let panels = bottom.split_evenly((1, n));
    let gripper = &graph.model.gripper;
    for (i, (nd, panel)) in plan.nodes.iter().zip(panels.iter()).enumerate() {
        let g = &graph.model.grasps[nd.grasp];
        let c = nd.pose_world_part.translation.vector;
        let r = graph.model.part.radius_m() * 2.5;
        let step = match plan.steps[i] {
            StepKind::Pick => "pick".to_string(),
            StepKind::Transfer => "transfer".to_string(),
            StepKind::SurfaceRegrasp => "surface regrasp".to_string(),
            StepKind::Handover { axes_cos, .. } => format!(
                "handover ({:.0} deg)",
                axes_cos.clamp(0.0, 1.0).acos().to_degrees()
            ),
        };
        let mut ch = ChartBuilder::on(panel)
            .caption(format!("{}: {}", i + 1, step), ("sans-serif", 13))
            .margin(8)
            .build_cartesian_2d((c.x - r)..(c.x + r), (c.z - r)..(c.z + r))
            .map_err(|x| err(x.to_string()))?;
        ch.configure_mesh()
            .disable_mesh()
            .draw()
            .map_err(|x| err(x.to_string()))?;
        let mesh = &graph.model.part.mesh;
        ch.draw_series((0..mesh.triangles.len()).map(|t| {
            let pts: Vec<(f64, f64)> = mesh
                .corners(t)
                .iter()
                .map(|p| {
                    let w = nd.pose_world_part * p;
                    (w.x, w.z)
                })
                .collect();
            Polygon::new(pts, RGBColor(150, 150, 150).mix(0.5).filled())
        }))
        .map_err(|x| err(x.to_string()))?;
        // The holding gripper (green) and, in a handover, the giver's (orange).
        let mut holders = vec![(g, GREEN)];
        if let (StepKind::Handover { .. }, Some(prev)) =
            (plan.steps[i], i.checked_sub(1).map(|k| &plan.nodes[k]))
        {
            holders.push((&graph.model.grasps[prev.grasp], RGBColor(255, 140, 0)));
        }
        for (grasp, colour) in holders {
            let tcp: Isometry3<f64> = nd.pose_world_part * grasp.pose_part_tcp;
            for b in gripper.boxes(grasp.width_m) {
                let corners: Vec<Point3<f64>> = b.corners_tcp().iter().map(|p| tcp * p).collect();
                ch.draw_series([Polygon::new(
                    outline(&corners, (0, 2)),
                    colour.mix(0.5).filled(),
                )])
                .map_err(|x| err(x.to_string()))?;
            }
        }
        ch.draw_series([Text::new(
            layout.arms[nd.arm].name.clone(),
            (c.x - r * 0.9, c.z - r * 0.9),
            ("sans-serif", 11),
        )])
        .map_err(|x| err(x.to_string()))?;
    }
    root.present().map_err(|x| err(x.to_string()))
}
