//! Voxel-grid filter: one point per occupied cubic voxel, at the centroid of the points inside it.

use std::collections::HashMap;

use nalgebra::{Point3, Vector3};

use super::CloudError;

/// Voxel centroids and their mean colours.
type Filtered = (Vec<Point3<f64>>, Vec<[u8; 3]>);
/// Integer voxel coordinates (floor(x / leaf), floor(y / leaf), floor(z / leaf)).
type Key = (i64, i64, i64);

/// Per voxel: sum of positions, sum of colours, point count.
#[derive(Debug, Clone, Copy)]
struct Cell {
    sum: Vector3<f64>,
    rgb: [u32; 3],
    n: u32,
}

/// floor(q) as an integer, exactly, without the libm call of `f64::floor` (the x86-64 baseline has no
/// rounding instruction): truncate, then step down for negative non-integers. Saturates like `as` for
/// |q| >= 2^63.
fn floor_i64(q: f64) -> i64 {
    let t = q as i64;
    if (t as f64) > q {
        t.saturating_sub(1)
    } else {
        t
    }
}

fn voxel_key(p: &Point3<f64>, leaf_m: f64) -> Key {
    (
        floor_i64(p.x / leaf_m),
        floor_i64(p.y / leaf_m),
        floor_i64(p.z / leaf_m),
    )
}

fn check(points: &[Point3<f64>], leaf_m: f64) -> Result<(), CloudError> {
    if !(leaf_m.is_finite() && leaf_m > 0.0) {
        return Err(CloudError::BadLeaf { leaf_m });
    }
    match points
        .iter()
        .position(|p| !p.coords.iter().all(|c| c.is_finite()))
    {
        Some(index) => Err(CloudError::NonFinite {
            index,
            point: points[index].coords.into(),
        }),
        None => Ok(()),
    }
}

/// A voxel-grid filter that keeps its tables between calls (a tracker filters every frame): once the
/// sizes have been seen, a call allocates nothing but its output.
///
/// The cells live in a vector and a hash map (foldhash, a fast non-cryptographic hash; the standard
/// library's SipHash was more than half of the filter's instructions under callgrind) maps voxel keys to
/// them. Points from an image come in row
/// order, so consecutive points often share a voxel: the last key is remembered and skips the map.
#[derive(Debug, Clone, Default)]
pub struct VoxelGrid {
    index: HashMap<Key, u32, foldhash::fast::FixedState>,
    cells: Vec<Cell>,
    order: Vec<(Key, u32)>,
}

impl VoxelGrid {
    /// Voxel-grid down-sampling: the space is cut into cubes of side `leaf_m` (metres, aligned on the
    /// origin of the points' frame) and each occupied cube is replaced by the centroid (1/n) sum p_i of its
    /// points, written to `out` (cleared first). The output is sorted by voxel index, so it does not depend
    /// on the input order.
    pub fn filter_into(
        &mut self,
        points: &[Point3<f64>],
        leaf_m: f64,
        out: &mut Vec<Point3<f64>>,
    ) -> Result<(), CloudError> {
        check(points, leaf_m)?;
        self.accumulate(points, None, leaf_m);
        out.clear();
        out.extend(self.order.iter().map(|&(_, i)| {
            let c = &self.cells[i as usize];
            Point3::from(c.sum / f64::from(c.n))
        }));
        Ok(())
    }

    /// Sums the points (and colours) per voxel, then sorts the occupied voxels by key into `order`.
    fn accumulate(&mut self, points: &[Point3<f64>], colors: Option<&[[u8; 3]]>, leaf_m: f64) {
        self.index.clear();
        self.cells.clear();
        let mut last: Option<(Key, usize)> = None;
        for (i, p) in points.iter().enumerate() {
            let key = voxel_key(p, leaf_m);
            let cell = match last {
                Some((k, c)) if k == key => c,
                _ => {
                    let next = self.cells.len() as u32;
                    let c = *self.index.entry(key).or_insert(next) as usize;
                    if c == self.cells.len() {
                        self.cells.push(Cell {
                            sum: Vector3::zeros(),
                            rgb: [0; 3],
                            n: 0,
                        });
                    }
                    last = Some((key, c));
                    c
                }
            };
            let cell = &mut self.cells[cell];
            cell.sum += p.coords;
            cell.n += 1;
            if let Some(colors) = colors {
                let rgb = colors.get(i).copied().unwrap_or([0; 3]);
                for (sum, channel) in cell.rgb.iter_mut().zip(rgb) {
                    *sum += u32::from(channel);
                }
            }
        }
        self.order.clear();
        self.order.extend(self.index.iter().map(|(&k, &i)| (k, i)));
        self.order.sort_unstable_by_key(|&(k, _)| k);
    }
}

/// Voxel-grid down-sampling (see [`VoxelGrid::filter_into`]) with fresh tables.
pub fn voxel_filter(points: &[Point3<f64>], leaf_m: f64) -> Result<Vec<Point3<f64>>, CloudError> {
    let mut out = Vec::new();
    VoxelGrid::default().filter_into(points, leaf_m, &mut out)?;
    Ok(out)
}

/// [`voxel_filter`] that also averages the points' colours per voxel (rounded to the nearest count).
/// `colors.len()` must equal `points.len()` (extra colours are ignored, missing ones count as black).
pub fn voxel_filter_colored(
    points: &[Point3<f64>],
    colors: &[[u8; 3]],
    leaf_m: f64,
) -> Result<Filtered, CloudError> {
    check(points, leaf_m)?;
    let mut grid = VoxelGrid::default();
    grid.accumulate(points, Some(colors), leaf_m);
    Ok(grid
        .order
        .iter()
        .map(|&(_, i)| {
            let c = &grid.cells[i as usize];
            let mean_rgb = c.rgb.map(|s| ((s + c.n / 2) / c.n) as u8);
            (Point3::from(c.sum / f64::from(c.n)), mean_rgb)
        })
        .unzip())
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    #[test]
    fn centroid_per_voxel() {
        let pts = [
            Point3::new(0.01, 0.01, 0.01),
            Point3::new(0.03, 0.05, 0.02),
            Point3::new(0.15, 0.01, 0.01),
            Point3::new(-0.01, 0.0, 0.0),
        ];
        let out = voxel_filter(&pts, 0.1).unwrap();
        assert_eq!(out.len(), 3);
        assert_relative_eq!(out[1], Point3::new(0.02, 0.03, 0.015), epsilon = 1e-12);
        assert_relative_eq!(out[0], Point3::new(-0.01, 0.0, 0.0));
        assert_relative_eq!(out[2], Point3::new(0.15, 0.01, 0.01));
    }

    #[test]
    fn bad_leaf_and_nan_are_refused() {
        let pts = [Point3::new(0.0, f64::NAN, 0.0)];
        assert_eq!(
            voxel_filter(&pts, 0.0),
            Err(CloudError::BadLeaf { leaf_m: 0.0 })
        );
        assert!(matches!(
            voxel_filter(&pts, 0.01),
            Err(CloudError::NonFinite { index: 0, .. })
        ));
    }

    #[test]
    fn floor_is_exact_at_and_around_integers() {
        for q in [
            -2.0,
            -1.5,
            -1.0,
            -0.5,
            -1e-300,
            0.0,
            0.5,
            1.0,
            2.5,
            1e15 + 0.5,
            -1e15 - 0.5,
        ] {
            assert_eq!(floor_i64(q), q.floor() as i64, "{q}");
        }
        assert_eq!(floor_i64(f64::MAX), i64::MAX);
        assert_eq!(floor_i64(-f64::MAX), i64::MIN);
    }

    #[test]
    fn colours_are_averaged_and_the_grid_is_reusable() {
        let pts = [
            Point3::new(0.01, 0.01, 0.01),
            Point3::new(0.02, 0.02, 0.02),
            Point3::new(0.31, 0.01, 0.01),
        ];
        let (out, rgb) =
            voxel_filter_colored(&pts, &[[10, 20, 30], [20, 31, 0], [255, 0, 0]], 0.1).unwrap();
        assert_eq!(out.len(), 2);
        assert_eq!(rgb, vec![[15, 26, 15], [255, 0, 0]]);
        let mut grid = VoxelGrid::default();
        let mut a = Vec::new();
        grid.filter_into(&pts, 0.1, &mut a).unwrap();
        grid.filter_into(&pts[..1], 0.1, &mut a).unwrap();
        assert_eq!(a, vec![pts[0]]);
    }

    proptest! {
        /// Every output point lies in a voxel that held input points, the outputs are one per occupied
        /// voxel.
        #[test]
        fn one_point_per_occupied_voxel(raw in proptest::collection::vec((-2.0..2.0f64, -2.0..2.0f64, 0.2..4.0f64), 1..300),
                                        leaf in 0.01..0.5f64) {
            let pts: Vec<_> = raw.iter().map(|&(x, y, z)| Point3::new(x, y, z)).collect();
            let out = voxel_filter(&pts, leaf).unwrap();
            let occupied: std::collections::HashSet<_> = pts.iter().map(|p| voxel_key(p, leaf)).collect();
            prop_assert_eq!(out.len(), occupied.len());
            for q in &out {
                prop_assert!(occupied.contains(&voxel_key(q, leaf)));
            }
            // The same result whatever the input order.
            let mut reversed = pts.clone();
            reversed.reverse();
            let again = voxel_filter(&reversed, leaf).unwrap();
            for (a, b) in out.iter().zip(&again) {
                prop_assert!((a - b).norm() < 1e-12);
            }
        }
    }
}
