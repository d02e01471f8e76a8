//! Voxel-grid filter: one point per occupied cubic voxel, at the centroid of the points inside it.

use std::collections::HashMap;

use nalgebra::{Point3, Vector3};

use super::CloudError;

/// Per voxel: sum of positions, sum of colours, point count.
type Cell = (Vector3<f64>, [u32; 3], u32);
/// Voxel centroids and their mean colours.
type Filtered = (Vec<Point3<f64>>, Vec<[u8; 3]>);

fn voxel_key(p: &Point3<f64>, leaf_m: f64) -> (i64, i64, i64) {
    (
        (p.x / leaf_m).floor() as i64,
        (p.y / leaf_m).floor() as i64,
        (p.z / leaf_m).floor() as i64,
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

/// Voxel-grid down-sampling: the space is cut into cubes of side `leaf_m` (metres, aligned on the origin of
/// the points' frame) and each occupied cube is replaced by the centroid (1/n) sum p_i of its points.
/// The output is sorted by voxel index, so it does not depend on the input order.
pub fn voxel_filter(points: &[Point3<f64>], leaf_m: f64) -> Result<Vec<Point3<f64>>, CloudError> {
    let colors = vec![[0u8; 3]; points.len()];
    Ok(voxel_filter_colored(points, &colors, leaf_m)?.0)
}

/// [`voxel_filter`] that also averages the points' colours per voxel. `colors.len()` must equal
/// `points.len()` (extra colours are ignored, missing ones count as black).
pub fn voxel_filter_colored(
    points: &[Point3<f64>],
    colors: &[[u8; 3]],
    leaf_m: f64,
) -> Result<Filtered, CloudError> {
    check(points, leaf_m)?;
    let mut cells: HashMap<(i64, i64, i64), Cell> = HashMap::with_capacity(points.len() / 8);
    for (i, p) in points.iter().enumerate() {
        let c = colors.get(i).copied().unwrap_or([0; 3]);
        let cell = cells
            .entry(voxel_key(p, leaf_m))
            .or_insert((Vector3::zeros(), [0; 3], 0));
        cell.0 += p.coords;
        for (sum, channel) in cell.1.iter_mut().zip(c) {
            *sum += u32::from(channel);
        }
        cell.2 += 1;
    }
    let mut cells: Vec<_> = cells.into_iter().collect();
    cells.sort_unstable_by_key(|(k, _)| *k);
    Ok(cells
        .into_iter()
        .map(|(_, (sum, rgb, n))| {
            let mean_rgb = rgb.map(|s| ((s + n / 2) / n) as u8);
            (Point3::from(sum / f64::from(n)), mean_rgb)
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
        }
    }
}
