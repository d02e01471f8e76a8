//! Grasp points on the detected belt (paper, section V): the floor plane (RANSAC), the height of the model
//! above it, the rim points above a height threshold as grasp points, pre-grasp points at an offset, and the
//! bending / flat state.

use nalgebra::{Matrix3, Point3, SymmetricEigen, Vector3};
use rand::{RngExt, SeedableRng};

use crate::model::GridModel;

/// Errors of the floor fit and the grasp analysis.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum GraspError {
    /// Too few points off the belt to find the floor.
    #[error("floor: {found} points are too few to fit the floor plane (need at least {needed})")]
    TooFewFloorPoints {
        /// Points given.
        found: usize,
        /// Points needed.
        needed: usize,
    },
    /// No plane gathers enough inliers.
    #[error("floor: no plane found with at least {needed} inliers within {inlier_m} m (best had {best})")]
    NoFloor {
        /// Inliers needed.
        needed: usize,
        /// Best count found.
        best: usize,
        /// Inlier distance, metres.
        inlier_m: f64,
    },
    /// A parameter is out of range.
    #[error("grasp: {name} = {value} is outside {domain}")]
    BadParameter {
        /// Which parameter.
        name: &'static str,
        /// Its value.
        value: f64,
        /// Its domain.
        domain: &'static str,
    },
}

/// A plane n . p + d = 0 with unit normal n; signed distances are positive on the normal's side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    /// Unit normal.
    pub normal: Vector3<f64>,
    /// Offset d, metres.
    pub offset_m: f64,
}

impl Plane {
    /// Signed distance n . p + d of a point to the plane, metres.
    pub fn signed_distance(&self, p: &Point3<f64>) -> f64 {
        self.normal.dot(&p.coords) + self.offset_m
    }

    /// Least-squares plane through points: normal = eigenvector of the smallest eigenvalue of the scatter
    /// matrix sum (p - mu)(p - mu)^T, through the centroid mu. `None` for fewer than 3 points.
    pub fn least_squares(points: &[Point3<f64>]) -> Option<Plane> {
        if points.len() < 3 {
            return None;
        }
        let mu = points.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / points.len() as f64;
        let scatter = points.iter().fold(Matrix3::zeros(), |a, p| {
            let d = p.coords - mu;
            a + d * d.transpose()
        });
        let eig = SymmetricEigen::new(scatter);
        let k = eig.eigenvalues.imin();
        let normal: Vector3<f64> = eig.eigenvectors.column(k).into_owned();
        Some(Plane {
            normal,
            offset_m: -normal.dot(&mu),
        })
    }

    /// The same plane with its normal turned towards a viewpoint (the camera).
    pub fn facing(self, viewpoint: &Point3<f64>) -> Plane {
        if self.signed_distance(viewpoint) < 0.0 {
            Plane {
                normal: -self.normal,
                offset_m: -self.offset_m,
            }
        } else {
            self
        }
    }
}

/// RANSAC parameters of the floor fit.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RansacParams {
    /// Hypotheses tried.
    pub iterations: usize,
    /// A point within this distance of a plane is its inlier, metres.
    pub inlier_m: f64,
    /// Share of the points a floor must gather, in (0, 1].
    pub min_inlier_share: f64,
    /// Seed of the sampler (the fit is deterministic for a given seed).
    pub seed: u64,
}

impl Default for RansacParams {
    fn default() -> Self {
        Self {
            iterations: 200,
            inlier_m: 0.015,
            min_inlier_share: 0.3,
            seed: 7,
        }
    }
}

/// Fits the floor plane by RANSAC (Fischler and Bolles 1981): planes through random point triples, the
/// one with the most inliers (|n . p + d| < inlier_m) wins, then a least-squares refit on its inliers. The
/// normal is turned towards `viewpoint` (the camera, above the floor), so heights are positive upwards.
pub fn fit_floor(
    points: &[Point3<f64>],
    params: &RansacParams,
    viewpoint: &Point3<f64>,
) -> Result<Plane, GraspError> {
    if !(params.inlier_m.is_finite() && params.inlier_m > 0.0) {
        return Err(GraspError::BadParameter {
            name: "inlier_m",
            value: params.inlier_m,
            domain: "(0, inf) m",
        });
    }
    if !(params.min_inlier_share > 0.0 && params.min_inlier_share <= 1.0) {
        return Err(GraspError::BadParameter {
            name: "min_inlier_share",
            value: params.min_inlier_share,
            domain: "(0, 1]",
        });
    }
    const NEEDED: usize = 10;
    if points.len() < NEEDED {
        return Err(GraspError::TooFewFloorPoints {
            found: points.len(),
            needed: NEEDED,
        });
    }
    let mut rng = rand::rngs::StdRng::seed_from_u64(params.seed);
    let count = |plane: &Plane| {
        points
            .iter()
            .filter(|p| plane.signed_distance(p).abs() < params.inlier_m)
            .count()
    };
    let mut best: Option<(Plane, usize)> = None;
    for _ in 0..params.iterations.max(1) {
        let [a, b, c] = [0; 3].map(|_| points[rng.random_range(0..points.len())]);
        let Some(normal) = (b - a).cross(&(c - a)).try_normalize(1e-12) else {
            continue;
        };
        let plane = Plane {
            normal,
            offset_m: -normal.dot(&a.coords),
        };
        let n = count(&plane);
        if best.is_none_or(|(_, m)| n > m) {
            best = Some((plane, n));
        }
    }
    let needed = ((params.min_inlier_share * points.len() as f64).ceil() as usize).max(3);
    let (plane, n) = best.unwrap_or((
        Plane {
            normal: Vector3::z(),
            offset_m: 0.0,
        },
        0,
    ));
    if n < needed {
        return Err(GraspError::NoFloor {
            needed,
            best: n,
            inlier_m: params.inlier_m,
        });
    }
    let inliers: Vec<_> = points
        .iter()
        .copied()
        .filter(|p| plane.signed_distance(p).abs() < params.inlier_m)
        .collect();
    Ok(Plane::least_squares(&inliers)
        .unwrap_or(plane)
        .facing(viewpoint))
}

/// Thresholds and offsets of the grasp analysis (metres).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GraspParams {
    /// A rim point higher than this above the floor is a grasp point (paper: "a threshold").
    pub grasp_height_m: f64,
    /// The belt is in the bending state when some part of it is higher than this.
    pub bending_height_m: f64,
    /// Pre-grasp offset outwards from the rim, along the floor, metres.
    pub pre_grasp_out_m: f64,
    /// Pre-grasp offset upwards along the floor normal, metres.
    pub pre_grasp_up_m: f64,
    /// At most this many grasp points are returned, highest first.
    pub max_grasps: usize,
}

impl Default for GraspParams {
    fn default() -> Self {
        Self {
            grasp_height_m: 0.06,
            bending_height_m: 0.04,
            pre_grasp_out_m: 0.10,
            pre_grasp_up_m: 0.05,
            max_grasps: 5,
        }
    }
}

/// The belt's state (paper, Fig. 6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum BeltState {
    /// Lying flat on the floor.
    Flat,
    /// With a part raised off the floor.
    Bending,
}

/// A grasp point on the belt's rim and its pre-grasp point (same frame as the model).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grasp {
    /// Where the gripper closes on the rim, metres.
    pub grasp_m: Point3<f64>,
    /// Where the gripper goes first: grasp + out * (outward rim direction along the floor) + up * n.
    pub pre_grasp_m: Point3<f64>,
    /// Height of the grasp point above the floor, metres.
    pub height_m: f64,
    /// Index of the point in the surface grid ((rows + 2) x (cols + 2), row-major).
    pub surface_index: usize,
}

/// Result of the grasp analysis.
#[derive(Debug, Clone, PartialEq)]
pub struct GraspAnalysis {
    /// Height above the floor of each model node, metres.
    pub node_heights_m: Vec<f64>,
    /// Highest point of the belt surface, metres above the floor.
    pub max_height_m: f64,
    /// Flat or bending.
    pub state: BeltState,
    /// Grasp points, highest first (empty for a flat belt).
    pub grasps: Vec<Grasp>,
}

/// The grasp analysis of section V on the registered model: heights h = n . p + d above the floor of every
/// node and rim point; the rim points (border of [`crate::model::surface_grid`]) higher than
/// `grasp_height_m` are grasp points, highest first; each pre-grasp point is the grasp point moved by
/// `pre_grasp_out_m` along the outward rim direction projected on the floor and by `pre_grasp_up_m` along
/// the floor normal. `surface` is the surface grid of the nodes.
pub fn analyse(
    model: &GridModel,
    nodes: &[Point3<f64>],
    surface: &[Point3<f64>],
    floor: &Plane,
    params: &GraspParams,
) -> GraspAnalysis {
    let (nr, nc) = (model.rows + 2, model.cols + 2);
    let node_heights_m: Vec<f64> = nodes.iter().map(|p| floor.signed_distance(p)).collect();
    let max_height_m = surface
        .iter()
        .map(|p| floor.signed_distance(p))
        .fold(f64::NEG_INFINITY, f64::max);
    let state = if max_height_m > params.bending_height_m {
        BeltState::Bending
    } else {
        BeltState::Flat
    };
    let mut grasps = Vec::new();
    for r in 0..nr {
        for c in 0..nc {
            let on_rim = r == 0 || c == 0 || r == nr - 1 || c == nc - 1;
            let i = r * nc + c;
            let height_m = floor.signed_distance(&surface[i]);
            if !on_rim || height_m <= params.grasp_height_m {
                continue;
            }
            // Outward: from the inner neighbour (one step towards the grid's inside) to the rim point.
            let ri = r.clamp(1, nr - 2);
            let ci = c.clamp(1, nc - 2);
            let out = surface[i] - surface[ri * nc + ci];
            let out_floor = (out - floor.normal * out.dot(&floor.normal))
                .try_normalize(1e-9)
                .unwrap_or(Vector3::zeros());
            let pre = surface[i]
                + out_floor * params.pre_grasp_out_m
                + floor.normal * params.pre_grasp_up_m;
            grasps.push(Grasp {
                grasp_m: surface[i],
                pre_grasp_m: pre,
                height_m,
                surface_index: i,
            });
        }
    }
    grasps.sort_by(|a, b| b.height_m.total_cmp(&a.height_m));
    grasps.truncate(if state == BeltState::Bending {
        params.max_grasps
    } else {
        0
    });
    GraspAnalysis {
        node_heights_m,
        max_height_m,
        state,
        grasps,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn ransac_finds_the_floor_among_clutter() {
        // A tilted floor 1.5 m below the camera, plus a box of clutter above it.
        let normal = Vector3::new(0.1, -0.95, 0.2).normalize();
        let mut pts = Vec::new();
        let (e1, e2) = (
            normal.cross(&Vector3::x()).normalize(),
            normal.cross(&normal.cross(&Vector3::x())).normalize(),
        );
        for i in 0..30 {
            for j in 0..30 {
                let q = Point3::from(
                    -1.5 * normal + (i as f64 * 0.05 - 0.75) * e1 + (j as f64 * 0.05 - 0.75) * e2,
                );
                pts.push(q + normal * 0.002 * ((i * j) as f64).sin());
            }
        }
        for k in 0..300 {
            pts.push(Point3::new(
                (k as f64 * 0.37).sin(),
                (k as f64 * 0.21).cos(),
                1.0 + (k as f64 * 0.13).sin(),
            ));
        }
        let plane = fit_floor(&pts, &RansacParams::default(), &Point3::origin()).unwrap();
        assert_relative_eq!(plane.normal, normal, epsilon = 0.01);
        assert_relative_eq!(
            plane.signed_distance(&Point3::origin()),
            1.5,
            epsilon = 0.01
        );
        assert!(fit_floor(&pts[..5], &RansacParams::default(), &Point3::origin()).is_err());
    }

    #[test]
    fn grasps_on_a_raised_rim_with_outward_pre_grasp() {
        let model = GridModel::paper_belt(10, 3).unwrap();
        // Flat belt in the z = 0 floor plane, lifted along one long edge (c = cols - 1) in the middle.
        let nodes: Vec<_> = model
            .rest_points()
            .iter()
            .map(|p| {
                Point3::new(
                    p.x,
                    p.y,
                    (0.3 * (p.y + 0.155)) * (1.0 - (p.x / 0.3).powi(2)).max(0.0) * 2.0,
                )
            })
            .collect();
        let surface = crate::model::surface_grid(&model, &nodes);
        let floor = Plane {
            normal: Vector3::z(),
            offset_m: 0.0,
        };
        let a = analyse(&model, &nodes, &surface, &floor, &GraspParams::default());
        assert_eq!(a.state, BeltState::Bending);
        let g = a.grasps[0];
        assert_relative_eq!(g.grasp_m.y, 0.155, epsilon = 1e-9);
        assert!(g.height_m > 0.06);
        assert!(
            g.pre_grasp_m.y > g.grasp_m.y + 0.09,
            "pre-grasp is outside the rim"
        );
        assert_relative_eq!(g.pre_grasp_m.z - g.grasp_m.z, 0.05, epsilon = 1e-9);
        let flat: Vec<_> = model.rest_points();
        let a = analyse(
            &model,
            &flat,
            &crate::model::surface_grid(&model, &flat),
            &floor,
            &GraspParams::default(),
        );
        assert_eq!((a.state, a.grasps.len()), (BeltState::Flat, 0));
    }
}
