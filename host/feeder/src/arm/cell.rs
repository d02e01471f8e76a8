//! The cell: where the arms stand and where the bin, the isolation surface, the handover points and
//! the kitting tray are (world frame, z up, metres; surfaces at z = 0, the arms' base plane).
//!
//! The four-arm layout follows the paper's pipeline (Fig. 2, Fig. 6): arm 0 isolates parts from the
//! bin onto the isolation surface, arm 1 picks them up, arm 2 takes them over in the air, arm 3 takes
//! them from arm 2 and kits them into the tray. The arms are 0.6 m apart, so arm 1 reaches only the
//! surface and the first handover point, and only arm 3 reaches the tray: every plan needs at least
//! two handovers ("we arrange the robots carefully so that at least two times of regrasp are
//! needed").

use super::kinematics::{ArmParams, Joints};
use nalgebra::{Isometry3, Point3};
use std::f64::consts::FRAC_PI_2;

/// What a station is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum StationKind {
    /// The bulk bin (isolation picks, outside the regrasp graph).
    Bin,
    /// A flat surface where parts rest in stable placements.
    Surface,
    /// A point in the air where one arm hands the part to another.
    Handover,
    /// The kitting tray.
    Tray,
}

/// A place in the cell.
#[derive(Debug, Clone, PartialEq)]
pub struct Station {
    /// Name for reports.
    pub name: String,
    /// What it is.
    pub kind: StationKind,
    /// Its centre in the world frame, m.
    pub position_world_m: Point3<f64>,
    /// Arms that work there.
    pub arms: Vec<usize>,
}

/// One arm in the cell.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmMount {
    /// Name for reports.
    pub name: String,
    /// Base pose in the world frame.
    pub pose_world_base: Isometry3<f64>,
    /// Kinematics and limits.
    pub params: ArmParams,
    /// Rest configuration (upper arm up, forearm forward, tool down), rad.
    pub home: Joints,
}

impl ArmMount {
    /// Joint solution nearest to the home configuration turned towards `target`, for a world TCP pose.
    pub fn ik_world(&self, pose_world_tcp: &Isometry3<f64>) -> Option<Joints> {
        let local = self.pose_world_base.inverse() * pose_world_tcp;
        let t = local.translation.vector;
        let mut reference = self.home;
        reference[0] = t.y.atan2(t.x);
        self.params.ik_nearest(&local, &reference)
    }

    /// World TCP pose at `q`.
    pub fn fk_world(&self, q: &Joints) -> Isometry3<f64> {
        self.pose_world_base * self.params.fk_tcp(q)
    }
}

/// Arms and stations.
#[derive(Debug, Clone, PartialEq)]
pub struct CellLayout {
    /// The arms, pipeline order.
    pub arms: Vec<ArmMount>,
    /// The stations.
    pub stations: Vec<Station>,
    /// Ordered (giver, receiver) arm pairs per handover station index.
    pub handovers: Vec<(usize, usize, usize)>,
}

fn home() -> Joints {
    [0.0, 0.0, FRAC_PI_2, 0.0, FRAC_PI_2, 0.0]
}

fn arm(name: &str, x: f64, y: f64) -> ArmMount {
    ArmMount {
        name: name.to_string(),
        pose_world_base: Isometry3::translation(x, y, 0.0),
        params: ArmParams::default(),
        home: home(),
    }
}

fn station(name: &str, kind: StationKind, p: [f64; 3], arms: &[usize]) -> Station {
    Station {
        name: name.to_string(),
        kind,
        position_world_m: Point3::new(p[0], p[1], p[2]),
        arms: arms.to_vec(),
    }
}

impl CellLayout {
    /// The paper's four-arm pipeline (module doc).
    pub fn four_arm() -> Self {
        CellLayout {
            arms: vec![
                arm("isolation arm", 0.0, 0.0),
                arm("regrasp arm 1", 0.6, 0.0),
                arm("regrasp arm 2", 1.2, 0.0),
                arm("kitting arm", 1.8, 0.0),
            ],
            stations: vec![
                station("bin", StationKind::Bin, [0.0, 0.42, 0.0], &[0]),
                station(
                    "isolation surface",
                    StationKind::Surface,
                    [0.3, 0.38, 0.0],
                    &[0, 1],
                ),
                station(
                    "handover 1",
                    StationKind::Handover,
                    [0.9, 0.3, 0.35],
                    &[1, 2],
                ),
                station(
                    "handover 2",
                    StationKind::Handover,
                    [1.5, 0.3, 0.35],
                    &[2, 3],
                ),
                station("tray", StationKind::Tray, [2.1, 0.38, 0.0], &[3]),
            ],
            handovers: vec![(2, 1, 2), (3, 2, 3)],
        }
    }

    /// One arm that picks from the surface, regrasps on it and kits: the baseline without
    /// handovers (the paper notes the graph also yields such plans, but they cannot remove errors).
    pub fn single_arm() -> Self {
        CellLayout {
            arms: vec![arm("isolation arm", -0.6, 0.0), arm("single arm", 0.0, 0.0)],
            stations: vec![
                station("bin", StationKind::Bin, [-0.6, 0.42, 0.0], &[0]),
                station(
                    "isolation surface",
                    StationKind::Surface,
                    [-0.3, 0.38, 0.0],
                    &[0, 1],
                ),
                station("tray", StationKind::Tray, [0.3, 0.38, 0.0], &[1]),
            ],
            handovers: vec![],
        }
    }

    /// Index of the first station of `kind`.
    pub fn station_of(&self, kind: StationKind) -> Option<usize> {
        self.stations.iter().position(|s| s.kind == kind)
    }

    /// True when `arm` works at station `s`.
    pub fn serves(&self, arm: usize, s: usize) -> bool {
        self.stations[s].arms.contains(&arm)
    }

    /// The arm that picks parts off the isolation surface (the first regrasp arm).
    pub fn regrasp_arm(&self) -> Option<usize> {
        let s = self.station_of(StationKind::Surface)?;
        self.stations[s].arms.iter().copied().find(|&a| {
            self.station_of(StationKind::Bin)
                .is_none_or(|b| !self.serves(a, b))
        })
    }
}

/// Lowest point (world z, m) of `points_tcp` (TCP-frame points: gripper corners, held part) along a
/// move of `mount` from `q0` to `q1`, sampled at `samples` + 1 instants of the joint profile.
pub fn lowest_point_along(
    mount: &ArmMount,
    mv: &super::trajectory::JointMove,
    points_tcp: &[Point3<f64>],
    samples: usize,
) -> f64 {
    (0..=samples)
        .map(|k| {
            let t = mv.duration_s * k as f64 / samples.max(1) as f64;
            let tcp = mount.fk_world(&mv.at(t));
            points_tcp
                .iter()
                .map(|p| (tcp * p).z)
                .fold(f64::INFINITY, f64::min)
        })
        .fold(f64::INFINITY, f64::min)
}

/// The TCP pose of a top-down approach 'offset' metres back along the tool z axis.
pub fn retreat(pose_world_tcp: &Isometry3<f64>, offset_m: f64) -> Isometry3<f64> {
    pose_world_tcp * Isometry3::translation(0.0, 0.0, -offset_m)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn layout_forces_two_handovers() {
        let cell = CellLayout::four_arm();
        let surface = cell.station_of(StationKind::Surface).unwrap();
        let tray = cell.station_of(StationKind::Tray).unwrap();
        assert_eq!(cell.regrasp_arm(), Some(1));
        // A tool-down pose above the surface and the tray, tried by every arm.
        let down =
            nalgebra::UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
        let reach = |a: usize, s: usize| {
            let p = cell.stations[s].position_world_m + Vector3::new(0.0, 0.0, 0.01);
            cell.arms[a]
                .ik_world(&Isometry3::from_parts(p.coords.into(), down))
                .is_some()
        };
        assert!(reach(1, surface));
        assert!(!reach(2, surface) && !reach(3, surface));
        assert!(reach(3, tray));
        assert!(!reach(1, tray) && !reach(2, tray));
    }
}
