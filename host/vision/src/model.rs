//! The belt's geometric model (paper, section III): a rows x cols grid of points over a plane of the belt's
//! size, initialised on the segmented cloud by its principal axes, then deformed by CPD.
//!
//! Rows run along the belt's length, columns across its width. Node (r, c) sits at the centre of its cell:
//! material coordinates s_r = (r + 1/2) L / rows - L/2 along the length and t_c = (c + 1/2) W / cols - W/2
//! across. Cell centres are where the Gaussian-mixture fit of CPD puts its centroids for a uniformly covered
//! belt (each centroid drifts to the mean of the points it owns); nodes on the belt's rim would be pulled half
//! a cell inwards. The belt's surface, with its rim, is recovered from the nodes by extending the grid half a
//! cell outwards ([`surface_grid`]).

use nalgebra::{Matrix3, Point3, SymmetricEigen, Vector3};

/// The paper's belt (section VI-A): 104 cm long, metres.
pub const BELT_LENGTH_M: f64 = 1.04;
/// The paper's belt: 31 cm wide, metres.
pub const BELT_WIDTH_M: f64 = 0.31;
/// The paper's belt: 0.11 cm thick, metres.
pub const BELT_THICKNESS_M: f64 = 0.0011;

/// Errors in building or initialising the model.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    /// Fewer than 2 rows or 2 columns.
    #[error("grid model {rows} x {cols} is too small (need at least 2 x 2)")]
    GridTooSmall {
        /// Rows asked for.
        rows: usize,
        /// Columns asked for.
        cols: usize,
    },
    /// The belt size is not a finite positive length.
    #[error("belt {name} = {value} m is invalid (must be finite and > 0)")]
    BadSize {
        /// Which dimension.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// Not enough points to find principal axes.
    #[error("{found} belt points are too few to place the model (need at least {needed})")]
    TooFewPoints {
        /// Points given.
        found: usize,
        /// Points needed.
        needed: usize,
    },
}

/// A rows x cols grid model of a belt of the given length and width.
#[derive(Debug, Clone, PartialEq)]
pub struct GridModel {
    /// Rows, along the length.
    pub rows: usize,
    /// Columns, across the width.
    pub cols: usize,
    /// Belt length, metres.
    pub length_m: f64,
    /// Belt width, metres.
    pub width_m: f64,
}

impl GridModel {
    /// A grid model; rows and columns at least 2.
    pub fn new(rows: usize, cols: usize, length_m: f64, width_m: f64) -> Result<Self, ModelError> {
        if rows < 2 || cols < 2 {
            return Err(ModelError::GridTooSmall { rows, cols });
        }
        for (name, value) in [("length", length_m), ("width", width_m)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(ModelError::BadSize { name, value });
            }
        }
        Ok(Self {
            rows,
            cols,
            length_m,
            width_m,
        })
    }

    /// A grid model of the paper's belt (104 x 31 cm).
    pub fn paper_belt(rows: usize, cols: usize) -> Result<Self, ModelError> {
        Self::new(rows, cols, BELT_LENGTH_M, BELT_WIDTH_M)
    }

    /// Number of nodes, rows x cols.
    pub fn len(&self) -> usize {
        self.rows * self.cols
    }

    /// Never true (a model has at least 2 x 2 nodes); here for API symmetry with `len`.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Index of node (r, c) in the point arrays: r * cols + c.
    pub fn index(&self, r: usize, c: usize) -> usize {
        r * self.cols + c
    }

    /// Material coordinates (s, t) of every node, metres, as points (s, t, 0) of the flat rest shape.
    pub fn rest_points(&self) -> Vec<Point3<f64>> {
        let (ds, dt) = (
            self.length_m / self.rows as f64,
            self.width_m / self.cols as f64,
        );
        let mut out = Vec::with_capacity(self.len());
        for r in 0..self.rows {
            for c in 0..self.cols {
                out.push(Point3::new(
                    (r as f64 + 0.5) * ds - self.length_m / 2.0,
                    (c as f64 + 0.5) * dt - self.width_m / 2.0,
                    0.0,
                ));
            }
        }
        out
    }

    /// Places the flat grid on a cloud by its principal axes (PCA): the centroid mu, the eigenvectors
    /// e1, e2 of the covariance (1/N) sum (y - mu)(y - mu)^T with the two largest eigenvalues, and node
    /// (s, t) at mu + a s e1 + b t e2. The scales a, b in [0.5, 1] shrink the grid to the cloud's extent along
    /// e1 and e2 (max - min of the projections) when that is shorter than the belt (a bent or partly hidden
    /// belt). e1 x e2 points towards the frame's origin (the camera). Points in the cloud's frame, metres.
    pub fn init_pca(&self, cloud: &[Point3<f64>]) -> Result<Vec<Point3<f64>>, ModelError> {
        const NEEDED: usize = 3;
        if cloud.len() < NEEDED {
            return Err(ModelError::TooFewPoints {
                found: cloud.len(),
                needed: NEEDED,
            });
        }
        let n = cloud.len() as f64;
        let mean = cloud.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / n;
        let cov = cloud.iter().fold(Matrix3::zeros(), |a, p| {
            let d = p.coords - mean;
            a + d * d.transpose()
        }) / n;
        let eig = SymmetricEigen::new(cov);
        let mut order = [0, 1, 2];
        order.sort_by(|&i, &j| eig.eigenvalues[j].total_cmp(&eig.eigenvalues[i]));
        let mut e1: Vector3<f64> = eig.eigenvectors.column(order[0]).into_owned();
        let mut e2: Vector3<f64> = eig.eigenvectors.column(order[1]).into_owned();
        if e1.x < 0.0 {
            e1 = -e1;
        }
        if e1.cross(&e2).dot(&mean) > 0.0 {
            e2 = -e2;
        }
        let extent = |e: &Vector3<f64>| {
            let (lo, hi) = cloud
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                    let s = (p.coords - mean).dot(e);
                    (lo.min(s), hi.max(s))
                });
            hi - lo
        };
        let a = (extent(&e1) / self.length_m).clamp(0.5, 1.0);
        let b = (extent(&e2) / self.width_m).clamp(0.5, 1.0);
        Ok(self
            .rest_points()
            .iter()
            .map(|q| Point3::from(mean + a * q.x * e1 + b * q.y * e2))
            .collect())
    }

    /// Triangles of the node grid (two per cell), indices into the node array.
    pub fn node_triangles(&self) -> Vec<[u32; 3]> {
        grid_triangles(self.rows, self.cols)
    }
}

/// The belt surface from the nodes: the grid extended by half a cell on every side by linear extrapolation
/// (p_rim = p_edge + (p_edge - p_inner) / 2, first along rows, then along columns), so its border is the
/// belt's rim. Returns (rows + 2) x (cols + 2) points, row-major.
pub fn surface_grid(model: &GridModel, nodes: &[Point3<f64>]) -> Vec<Point3<f64>> {
    let (rows, cols) = (model.rows, model.cols);
    let at = |r: usize, c: usize| nodes[r * cols + c];
    let extend = |edge: Point3<f64>, inner: Point3<f64>| edge + (edge - inner) * 0.5;
    // Rows first: (rows + 2) x cols.
    let mut tall = Vec::with_capacity((rows + 2) * cols);
    for c in 0..cols {
        tall.push(extend(at(0, c), at(1, c)));
    }
    for r in 0..rows {
        for c in 0..cols {
            tall.push(at(r, c));
        }
    }
    for c in 0..cols {
        tall.push(extend(at(rows - 1, c), at(rows - 2, c)));
    }
    let mut out = Vec::with_capacity((rows + 2) * (cols + 2));
    for r in 0..rows + 2 {
        let row = &tall[r * cols..(r + 1) * cols];
        out.push(extend(row[0], row[1]));
        out.extend_from_slice(row);
        out.push(extend(row[cols - 1], row[cols - 2]));
    }
    out
}

/// Triangles (two per cell) of a row-major nr x nc grid of points.
pub fn grid_triangles(nr: usize, nc: usize) -> Vec<[u32; 3]> {
    let i = |r: usize, c: usize| (r * nc + c) as u32;
    let mut tris = Vec::with_capacity(2 * (nr - 1) * (nc - 1));
    for r in 0..nr.saturating_sub(1) {
        for c in 0..nc.saturating_sub(1) {
            tris.push([i(r, c), i(r + 1, c), i(r + 1, c + 1)]);
            tris.push([i(r, c), i(r + 1, c + 1), i(r, c + 1)]);
        }
    }
    tris
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn rest_grid_has_cell_centre_nodes() {
        let m = GridModel::paper_belt(10, 3).unwrap();
        let rest = m.rest_points();
        assert_eq!(rest.len(), 30);
        assert_relative_eq!(rest[0].x, -0.52 + 0.052, epsilon = 1e-12);
        assert_relative_eq!(rest[m.index(9, 2)].y, 0.155 - 0.31 / 6.0, epsilon = 1e-12);
        let centroid = rest.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / 30.0;
        assert_relative_eq!(centroid, Vector3::zeros(), epsilon = 1e-12);
    }

    #[test]
    fn surface_grid_reaches_the_rim() {
        let m = GridModel::paper_belt(15, 4).unwrap();
        let s = surface_grid(&m, &m.rest_points());
        assert_eq!(s.len(), 17 * 6);
        assert_relative_eq!(s[0], Point3::new(-0.52, -0.155, 0.0), epsilon = 1e-12);
        assert_relative_eq!(
            s[17 * 6 - 1],
            Point3::new(0.52, 0.155, 0.0),
            epsilon = 1e-12
        );
        assert_eq!(grid_triangles(17, 6).len(), 2 * 16 * 5);
    }

    #[test]
    fn pca_recovers_a_placed_belt() {
        let m = GridModel::paper_belt(20, 6).unwrap();
        // A dense flat belt, rotated 30 deg about z and 1.5 m in front of the camera.
        let rot = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), 0.5);
        let mut cloud = Vec::new();
        for i in 0..105 {
            for j in 0..32 {
                let q = Vector3::new(i as f64 * 0.01 - 0.52, j as f64 * 0.01 - 0.155, 0.0);
                cloud.push(Point3::from(rot * q + Vector3::new(0.1, 0.2, 1.5)));
            }
        }
        let placed = m.init_pca(&cloud).unwrap();
        for (p, q) in placed.iter().zip(m.rest_points()) {
            // Same node up to the sign of the axes: compare distances to the centre.
            let r = p.coords - Vector3::new(0.1, 0.2, 1.5);
            assert_relative_eq!(r.norm(), q.coords.norm(), epsilon = 0.01);
            assert!(r.z.abs() < 1e-9);
        }
        assert!(matches!(
            m.init_pca(&cloud[..2]),
            Err(ModelError::TooFewPoints { found: 2, .. })
        ));
        assert!(GridModel::paper_belt(1, 3).is_err());
        assert!(GridModel::new(3, 3, f64::NAN, 0.3)
            .unwrap_err()
            .to_string()
            .contains("length"));
    }
}
