//! Kitting: the last place of the part into its pocket of the kitting tray.
//!
//! A tray slot holds the part in one stable placement (by default the most stable accepted one, as a
//! tray designer would choose) at a fixed yaw. The pocket has locating pins around the footprint with
//! [`TraySlot::clearance_m`] of play (the paper's "about 1 millimetre"), and walls
//! [`TraySlot::wall_height_m`] high, below which the jaws may not reach. The part goes in when the
//! horizontal displacement of every footprint corner stays within the clearance.

use crate::placement::Placement;
use nalgebra::{Isometry3, Point3, Translation3, Vector2};

/// A pocket of the kitting tray.
#[derive(Debug, Clone, PartialEq)]
pub struct TraySlot {
    /// Index of the placement the part rests in (into the part's placement list).
    pub placement: usize,
    /// Yaw of the part in the tray, rad.
    pub yaw_rad: f64,
    /// Pocket centre relative to the tray station, m.
    pub offset_m: Vector2<f64>,
    /// Lateral play of the pins and pocket, m.
    pub clearance_m: f64,
    /// Lowest height of the jaws above the pocket floor, m.
    pub wall_height_m: f64,
}

impl TraySlot {
    /// The default slot: the accepted placement with the largest margin, yaw 0, 1 mm clearance,
    /// jaws down to 0.5 mm above the floor. `None` when no placement is accepted.
    pub fn default_for(placements: &[Placement]) -> Option<TraySlot> {
        let (i, _) = placements
            .iter()
            .enumerate()
            .filter(|(_, p)| p.accepted())
            .max_by(|a, b| a.1.margin.total_cmp(&b.1.margin))?;
        Some(TraySlot {
            placement: i,
            yaw_rad: 0.0,
            offset_m: Vector2::zeros(),
            clearance_m: 1.0e-3,
            wall_height_m: 0.5e-3,
        })
    }

    /// Pose of the part in the world when seated, given the tray station's centre.
    pub fn pose_world_part(
        &self,
        placements: &[Placement],
        tray_world_m: &Point3<f64>,
    ) -> Isometry3<f64> {
        Translation3::new(tray_world_m.x, tray_world_m.y, tray_world_m.z)
            * placements[self.placement].pose_surface_part(
                self.offset_m.x,
                self.offset_m.y,
                self.yaw_rad,
            )
    }

    /// Locating pins (world xy, m): just outside the footprint at its two extreme corners along the
    /// footprint's longest direction, `clearance_m` away from the part.
    pub fn pins_world_m(
        &self,
        placements: &[Placement],
        tray_world_m: &Point3<f64>,
    ) -> Vec<Point3<f64>> {
        let pose = self.pose_world_part(placements, tray_world_m);
        let pts: Vec<Point3<f64>> = placements[self.placement]
            .facet_part_m
            .iter()
            .map(|p| pose * p)
            .collect();
        let centre = pts
            .iter()
            .fold(Point3::origin(), |a, p| a + p.coords / pts.len() as f64);
        let far = |from: &Point3<f64>| {
            pts.iter()
                .copied()
                .max_by(|a, b| (a - from).norm().total_cmp(&(b - from).norm()))
                .unwrap_or(*from)
        };
        let a = far(&centre);
        let b = far(&a);
        [a, b]
            .iter()
            .map(|p| {
                let out = (p - centre).normalize();
                p + out * self.clearance_m
            })
            .collect()
    }
}
