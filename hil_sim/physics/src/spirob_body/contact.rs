//! Contact geometry in the plane: a circle (an object) against a unit, and a unit's vertex against
//! another unit. Units are their outline hexagon, tested for inside-ness through their two convex
//! halves.

use spirob_design::geometry::{self, Vec2};

/// Closest point on segment a-b to p, and its distance.
pub(crate) fn closest_on_segment(a: Vec2, b: Vec2, p: Vec2) -> (Vec2, f64) {
    let ab = geometry::sub(b, a);
    let t = (geometry::dot(geometry::sub(p, a), ab) / geometry::dot(ab, ab).max(1e-300))
        .clamp(0.0, 1.0);
    let c = geometry::add(a, geometry::scale(ab, t));
    (c, geometry::norm(geometry::sub(p, c)))
}

/// True when p is inside the convex counter-clockwise polygon.
fn inside_convex(poly: &[Vec2; 4], p: Vec2) -> bool {
    (0..4).all(|k| {
        geometry::cross(
            geometry::sub(poly[(k + 1) % 4], poly[k]),
            geometry::sub(p, poly[k]),
        ) >= 0.0
    })
}

/// Nearest outline edge to p: (closest point, distance, outward unit normal of that edge).
fn nearest_edge(outline: &[Vec2; 6], p: Vec2) -> (Vec2, f64, Vec2) {
    let mut best = ([0.0; 2], f64::INFINITY, [0.0; 2]);
    for k in 0..6 {
        let (a, b) = (outline[k], outline[(k + 1) % 6]);
        let (c, d) = closest_on_segment(a, b, p);
        if d < best.1 {
            let e = geometry::sub(b, a);
            let len = geometry::norm(e).max(1e-300);
            best = (c, d, [e[1] / len, -e[0] / len]);
        }
    }
    best
}

/// A penetration: contact point, unit normal (direction the second body is pushed) and depth, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Penetration {
    pub point_m: Vec2,
    pub normal: Vec2,
    pub depth_m: f64,
}

/// A circle of radius `r` at `centre` against a unit (world outline and halves). The normal points
/// from the unit to the circle; the point is on the unit's surface.
pub(crate) fn circle_vs_unit(
    outline: &[Vec2; 6],
    halves: &[[Vec2; 4]; 2],
    centre: Vec2,
    r: f64,
) -> Option<Penetration> {
    let (closest, dist, edge_normal) = nearest_edge(outline, centre);
    if halves.iter().any(|h| inside_convex(h, centre)) {
        return Some(Penetration {
            point_m: closest,
            normal: edge_normal,
            depth_m: r + dist,
        });
    }
    if dist >= r {
        return None;
    }
    let d = geometry::sub(centre, closest);
    let normal = if dist > 1e-12 {
        geometry::scale(d, 1.0 / dist)
    } else {
        edge_normal
    };
    Some(Penetration {
        point_m: closest,
        normal,
        depth_m: r - dist,
    })
}

/// A vertex `v` of one unit inside another unit: the normal is the outward normal of the nearest edge
/// of the penetrated unit (the vertex is pushed along it), the point is the vertex.
pub(crate) fn vertex_in_unit(
    outline: &[Vec2; 6],
    halves: &[[Vec2; 4]; 2],
    v: Vec2,
) -> Option<Penetration> {
    if !halves.iter().any(|h| inside_convex(h, v)) {
        return None;
    }
    let (_, dist, normal) = nearest_edge(outline, v);
    Some(Penetration {
        point_m: v,
        normal,
        depth_m: dist,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> ([Vec2; 6], [[Vec2; 4]; 2]) {
        // A 2 x 2 square centred at the origin, split along the x axis like a unit.
        let outline = [
            [-1.0, 0.0],
            [-1.0, -1.0],
            [1.0, -1.0],
            [1.0, 0.0],
            [1.0, 1.0],
            [-1.0, 1.0],
        ];
        let halves = [
            [[-1.0, 0.0], [1.0, 0.0], [1.0, 1.0], [-1.0, 1.0]],
            [[1.0, 0.0], [-1.0, 0.0], [-1.0, -1.0], [1.0, -1.0]],
        ];
        (outline, halves)
    }

    #[test]
    fn circle_touching_from_above() {
        let (o, h) = square();
        let c = circle_vs_unit(&o, &h, [0.2, 1.5], 0.6).expect("contact");
        assert!((c.depth_m - 0.1).abs() < 1e-12);
        assert!((c.normal[1] - 1.0).abs() < 1e-12 && c.normal[0].abs() < 1e-12);
        assert!((c.point_m[0] - 0.2).abs() < 1e-12 && (c.point_m[1] - 1.0).abs() < 1e-12);
        assert!(circle_vs_unit(&o, &h, [0.2, 1.7], 0.6).is_none());
        // Centre inside: pushed out through the nearest edge.
        let deep = circle_vs_unit(&o, &h, [0.9, 0.3], 0.5).expect("deep");
        assert!((deep.normal[0] - 1.0).abs() < 1e-12 && (deep.depth_m - 0.6).abs() < 1e-12);
    }

    #[test]
    fn vertex_inside() {
        let (o, h) = square();
        let p = vertex_in_unit(&o, &h, [0.5, -0.9]).expect("inside");
        assert!((p.depth_m - 0.1).abs() < 1e-12 && (p.normal[1] + 1.0).abs() < 1e-12);
        assert!(vertex_in_unit(&o, &h, [0.5, -1.1]).is_none());
    }
}
