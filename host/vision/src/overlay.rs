//! The overlay image: the registered model drawn on the colour image (grid lines, nodes, grasp and
//! pre-grasp points), by pinhole projection of camera-frame points.

use nalgebra::Point3;

use crate::camera::Intrinsics;
use crate::detect::Detection;
use crate::io::ColorImage;
use crate::model::GridModel;

const GRID: [u8; 3] = [255, 255, 0];
const NODE: [u8; 3] = [0, 255, 255];
const GRASP: [u8; 3] = [0, 80, 255];
const PRE_GRASP: [u8; 3] = [0, 255, 0];

fn line(img: &mut ColorImage, a: (f64, f64), b: (f64, f64), rgb: [u8; 3]) {
    let steps = ((b.0 - a.0).abs().max((b.1 - a.1).abs()).ceil() as usize).clamp(1, 4000);
    for k in 0..=steps {
        let f = k as f64 / steps as f64;
        img.put(
            (a.0 + f * (b.0 - a.0)).round() as i64,
            (a.1 + f * (b.1 - a.1)).round() as i64,
            rgb,
        );
    }
}

fn dot(img: &mut ColorImage, c: (f64, f64), radius: i64, rgb: [u8; 3]) {
    let (u, v) = (c.0.round() as i64, c.1.round() as i64);
    for dv in -radius..=radius {
        for du in -radius..=radius {
            if du * du + dv * dv <= radius * radius {
                img.put(u + du, v + dv, rgb);
            }
        }
    }
}

/// Draws the detection on a copy of the colour image: the node grid (yellow lines), the nodes (cyan), grasp
/// points (blue) and pre-grasp points (green) joined by a line.
pub fn draw(
    color: &ColorImage,
    k: &Intrinsics,
    model: &GridModel,
    detection: &Detection,
) -> ColorImage {
    let mut img = color.clone();
    let proj = |p: &Point3<f64>| k.project(p);
    let nodes = &detection.nodes_camera;
    for r in 0..model.rows {
        for c in 0..model.cols {
            let here = proj(&nodes[model.index(r, c)]);
            for (rn, cn) in [(r + 1, c), (r, c + 1)] {
                if rn < model.rows && cn < model.cols {
                    if let (Some(a), Some(b)) = (here, proj(&nodes[model.index(rn, cn)])) {
                        line(&mut img, a, b, GRID);
                    }
                }
            }
        }
    }
    for p in nodes.iter().filter_map(proj) {
        dot(&mut img, p, 2, NODE);
    }
    for g in &detection.analysis.grasps {
        if let (Some(a), Some(b)) = (proj(&g.grasp_m), proj(&g.pre_grasp_m)) {
            line(&mut img, a, b, PRE_GRASP);
            dot(&mut img, b, 4, PRE_GRASP);
            dot(&mut img, a, 5, GRASP);
        }
    }
    img
}
