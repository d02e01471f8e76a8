//! The ground-truth belt surface of a synthetic scene: the paper's belt lying on the floor, flat or with a
//! raised bend, parametrised by arc length so its length along the surface stays 104 cm.

use nalgebra::{Point3, Vector3};

use crate::model::{BELT_LENGTH_M, BELT_THICKNESS_M, BELT_WIDTH_M};

/// A raised bend: the belt's centreline rises as h(u) = height sin^2(pi (u - u0) / span) over a
/// horizontal span, and the edge at t = +W/2 rises more than the other by the factor (1 + edge_lift t / (W/2)),
/// which gives the bend one raised edge (the bending state of the paper's Fig. 6).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Bend {
    /// Where along the belt the bend is centred, as a fraction of its length in (0, 1).
    pub at_fraction: f64,
    /// Horizontal span of the bend, metres.
    pub span_m: f64,
    /// Height of the bend's crest at the centreline, metres.
    pub height_m: f64,
    /// Extra rise of the t = +W/2 edge relative to the centreline, in [0, 1).
    pub edge_lift: f64,
}

/// Where and how the belt lies, in the world frame (z up, floor z = 0).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BeltPlacement {
    /// Belt centre on the floor (x, y), metres.
    pub centre_xy_m: [f64; 2],
    /// Direction of the belt's length, radians about z from the world x axis.
    pub yaw_rad: f64,
    /// The raised bend, or `None` for a flat belt.
    pub bend: Option<Bend>,
}

/// Samples of the belt's top surface on a regular grid of material coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct BeltSurface {
    /// Samples along the length.
    pub n_s: usize,
    /// Samples across the width.
    pub n_t: usize,
    /// Points, world frame, metres, row-major: index i_s * n_t + i_t; i_t = n_t - 1 is the t = +W/2 edge.
    pub points_world: Vec<Point3<f64>>,
}

impl BeltPlacement {
    /// The centreline's (horizontal offset u, height h) as a function of arc length, tabulated every
    /// `du` metres of u: returns (s, u, h) rows. With no bend, u = s and h = 0.
    fn centreline_table(&self) -> Vec<(f64, f64, f64)> {
        let du = 0.0005;
        let height = |u: f64| match self.bend {
            Some(b) => {
                let u0 = b.at_fraction * BELT_LENGTH_M - b.span_m / 2.0;
                if (u0..=u0 + b.span_m).contains(&u) {
                    b.height_m * (std::f64::consts::PI * (u - u0) / b.span_m).sin().powi(2)
                } else {
                    0.0
                }
            }
            None => 0.0,
        };
        let mut table = vec![(0.0, 0.0, 0.0)];
        let (mut s, mut u, mut h) = (0.0, 0.0, 0.0);
        while s < BELT_LENGTH_M {
            let (u1, h1) = (u + du, height(u + du));
            s += ((u1 - u).powi(2) + (h1 - h).powi(2)).sqrt();
            (u, h) = (u1, h1);
            table.push((s, u, h));
        }
        table
    }

    /// The belt's top surface on an n_s x n_t grid of material coordinates (arc length s in [0, L] along,
    /// t in [-W/2, W/2] across): P(s, t) = c + (u(s) - u(L)/2) e_len + t e_wid + (thickness + h(s) (1 + k t /
    /// (W/2))) z, with e_len = (cos yaw, sin yaw, 0), e_wid = z x e_len, k the bend's edge lift.
    pub fn surface(&self, n_s: usize, n_t: usize) -> BeltSurface {
        let table = self.centreline_table();
        let u_end = table.last().map_or(BELT_LENGTH_M, |r| r.1);
        let e_len = Vector3::new(self.yaw_rad.cos(), self.yaw_rad.sin(), 0.0);
        let e_wid = Vector3::z().cross(&e_len);
        let centre = Vector3::new(self.centre_xy_m[0], self.centre_xy_m[1], 0.0);
        let lift = self.bend.map_or(0.0, |b| b.edge_lift);
        let mut points_world = Vec::with_capacity(n_s * n_t);
        let mut k = 0;
        for i in 0..n_s {
            let s = BELT_LENGTH_M * i as f64 / (n_s - 1) as f64;
            while k + 1 < table.len() && table[k + 1].0 < s {
                k += 1;
            }
            let (s0, u0, h0) = table[k];
            let (s1, u1, h1) = table[(k + 1).min(table.len() - 1)];
            let f = if s1 > s0 {
                ((s - s0) / (s1 - s0)).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let (u, h) = (u0 + f * (u1 - u0), h0 + f * (h1 - h0));
            for j in 0..n_t {
                let t = BELT_WIDTH_M * (j as f64 / (n_t - 1) as f64 - 0.5);
                let z = BELT_THICKNESS_M + h * (1.0 + lift * t / (BELT_WIDTH_M / 2.0));
                points_world.push(Point3::from(
                    centre + (u - u_end / 2.0) * e_len + t * e_wid + z * Vector3::z(),
                ));
            }
        }
        BeltSurface {
            n_s,
            n_t,
            points_world,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn centreline_length(surface: &BeltSurface) -> f64 {
        let mid = surface.n_t / 2;
        (1..surface.n_s)
            .map(|i| {
                (surface.points_world[i * surface.n_t + mid]
                    - surface.points_world[(i - 1) * surface.n_t + mid])
                    .norm()
            })
            .sum()
    }

    #[test]
    fn flat_belt_has_the_papers_size() {
        let p = BeltPlacement {
            centre_xy_m: [1.0, 0.2],
            yaw_rad: 0.3,
            bend: None,
        };
        let s = p.surface(105, 32);
        assert_relative_eq!(centreline_length(&s), BELT_LENGTH_M, epsilon = 1e-9);
        let width = (s.points_world[31] - s.points_world[0]).norm();
        assert_relative_eq!(width, BELT_WIDTH_M, epsilon = 1e-9);
        assert!(s
            .points_world
            .iter()
            .all(|q| (q.z - BELT_THICKNESS_M).abs() < 1e-12));
    }

    #[test]
    fn bent_belt_keeps_its_length_and_raises_one_edge() {
        let bend = Bend {
            at_fraction: 0.4,
            span_m: 0.35,
            height_m: 0.15,
            edge_lift: 0.3,
        };
        let p = BeltPlacement {
            centre_xy_m: [1.0, 0.0],
            yaw_rad: 0.0,
            bend: Some(bend),
        };
        let s = p.surface(209, 32);
        assert_relative_eq!(centreline_length(&s), BELT_LENGTH_M, epsilon = 2e-3);
        let top = s.points_world.iter().map(|q| q.z).fold(0.0, f64::max);
        assert_relative_eq!(top, BELT_THICKNESS_M + 0.15 * 1.3, epsilon = 2e-3);
        let top_index = s
            .points_world
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.z.total_cmp(&b.1.z))
            .unwrap()
            .0;
        assert_eq!(top_index % 32, 31, "the t = +W/2 edge is the raised one");
    }
}
