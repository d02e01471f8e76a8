//! The parallel two-finger gripper with flat plate jaws: geometry and width limits.
//!
//! Tool (TCP) frame: origin between the jaw pads at the contact centre, y the closing axis (jaws at
//! y = +-opening/2), z the approach direction (from the palm towards the finger tips), x = y x z.

use nalgebra::{Isometry3, Point3, Translation3, Vector3};
use parry3d_f64::math::{Pose, Vector};
use parry3d_f64::shape::Cuboid;

/// Gripper geometry and limits (metres, dimensionless probability).
#[derive(Debug, Clone, PartialEq)]
pub struct Gripper {
    /// Smallest part width the closed jaws still grip, m.
    pub min_width_m: f64,
    /// Largest opening of the jaws, m.
    pub max_opening_m: f64,
    /// Free space left on each side when the open jaws come down around the part, m.
    pub clearance_m: f64,
    /// Finger plate thickness (along y), m.
    pub finger_thickness_m: f64,
    /// Finger plate width (along x), m.
    pub finger_width_m: f64,
    /// Finger length from the palm to the tip (along z), m.
    pub finger_length_m: f64,
    /// How far the finger tips reach beyond the contact centre (along +z), m.
    pub tip_beyond_contact_m: f64,
    /// Palm half extents (x, y, z), m.
    pub palm_half_m: Vector3<f64>,
    /// Smallest pad contact extent that blocks a rotation of the part in the jaws, m.
    pub min_patch_m: f64,
}

impl Default for Gripper {
    /// Our flat-jaw gripper: 50 mm stroke, 12 mm wide plates 4 mm thick and 40 mm long.
    fn default() -> Self {
        Gripper {
            min_width_m: 0.002,
            max_opening_m: 0.05,
            clearance_m: 0.003,
            finger_thickness_m: 0.004,
            finger_width_m: 0.012,
            finger_length_m: 0.04,
            tip_beyond_contact_m: 0.001,
            palm_half_m: Vector3::new(0.02, 0.04, 0.015),
            min_patch_m: 0.002,
        }
    }
}

/// A box of the gripper: pose in the TCP frame and half extents, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GripperBox {
    /// Box centre and axes in the TCP frame.
    pub pose_tcp_box: Isometry3<f64>,
    /// Half extents, m.
    pub half_m: Vector3<f64>,
}

impl GripperBox {
    /// parry shape of the box.
    pub fn cuboid(&self) -> Cuboid {
        Cuboid::new(Vector::new(self.half_m.x, self.half_m.y, self.half_m.z))
    }

    /// Its eight corners in the TCP frame.
    pub fn corners_tcp(&self) -> [Point3<f64>; 8] {
        std::array::from_fn(|i| {
            let s = |b: usize| if i >> b & 1 == 1 { 1.0 } else { -1.0 };
            self.pose_tcp_box
                * Point3::new(
                    s(0) * self.half_m.x,
                    s(1) * self.half_m.y,
                    s(2) * self.half_m.z,
                )
        })
    }
}

/// nalgebra isometry to parry pose.
pub fn to_pose(iso: &Isometry3<f64>) -> Pose {
    let t = iso.translation.vector;
    let q = iso.rotation.quaternion();
    Pose::from_parts(
        Vector::new(t.x, t.y, t.z),
        parry3d_f64::math::Rotation::from_xyzw(q.i, q.j, q.k, q.w),
    )
}

impl Gripper {
    /// Jaw opening used while approaching a part `width_m` wide: width + 2 clearance, capped.
    pub fn approach_opening_m(&self, width_m: f64) -> f64 {
        (width_m + 2.0 * self.clearance_m).min(self.max_opening_m)
    }

    /// True when a part `width_m` wide fits between the jaws with clearance and is gripped closed.
    pub fn fits(&self, width_m: f64) -> bool {
        width_m >= self.min_width_m && width_m + 2.0 * self.clearance_m <= self.max_opening_m
    }

    /// The two finger plates and the palm at jaw opening `opening_m`, in the TCP frame.
    pub fn boxes(&self, opening_m: f64) -> [GripperBox; 3] {
        let zc = self.tip_beyond_contact_m - self.finger_length_m / 2.0;
        let finger = |side: f64| GripperBox {
            pose_tcp_box: Isometry3::from_parts(
                Translation3::new(0.0, side * (opening_m + self.finger_thickness_m) / 2.0, zc),
                nalgebra::UnitQuaternion::identity(),
            ),
            half_m: Vector3::new(
                self.finger_width_m / 2.0,
                self.finger_thickness_m / 2.0,
                self.finger_length_m / 2.0,
            ),
        };
        let palm_z = self.tip_beyond_contact_m - self.finger_length_m - self.palm_half_m.z;
        [
            finger(1.0),
            finger(-1.0),
            GripperBox {
                pose_tcp_box: Isometry3::translation(0.0, 0.0, palm_z),
                half_m: self.palm_half_m,
            },
        ]
    }

    /// Radius of a sphere about the TCP enclosing the gripper at full opening, m (collision pre-test).
    pub fn bounding_radius_m(&self) -> f64 {
        self.boxes(self.max_opening_m)
            .iter()
            .flat_map(|b| b.corners_tcp())
            .map(|p| p.coords.norm())
            .fold(0.0, f64::max)
    }
}

/// True when two grippers, at TCP poses `a` and `b` (same frame) and openings, overlap.
pub fn grippers_collide(
    gripper: &Gripper,
    pose_a: &Isometry3<f64>,
    opening_a_m: f64,
    pose_b: &Isometry3<f64>,
    opening_b_m: f64,
) -> bool {
    let r = gripper.bounding_radius_m();
    if (pose_a.translation.vector - pose_b.translation.vector).norm() > 2.0 * r {
        return false;
    }
    let ba = gripper.boxes(opening_a_m);
    let bb = gripper.boxes(opening_b_m);
    ba.iter().any(|x| {
        let px = to_pose(&(pose_a * x.pose_tcp_box));
        bb.iter().any(|y| {
            let py = to_pose(&(pose_b * y.pose_tcp_box));
            parry3d_f64::query::intersection_test(&px, &x.cuboid(), &py, &y.cuboid())
                .map_or(true, |i| i.intersecting)
        })
    })
}
