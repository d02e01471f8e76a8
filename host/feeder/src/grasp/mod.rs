//! Grasps of the parallel flat-jaw gripper: geometry ([`gripper`]) and antipodal sampling with
//! gripper-part collision ([`antipodal`]). Gripper-table and gripper-gripper collisions are checked
//! per placement and per handover in the regrasp graph.

pub mod antipodal;
pub mod gripper;

pub use antipodal::{sample_grasps, Grasp, GraspError, GraspParams, PadConstraint};
pub use gripper::{grippers_collide, Gripper, GripperBox};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::parts::{catalog, catalog_part};
    use approx::assert_relative_eq;

    #[test]
    fn box_grasps_are_antipodal_fit_and_clear_the_part() {
        let part = catalog_part("box_notched").unwrap();
        let gripper = Gripper::default();
        let grasps = sample_grasps(&part, &gripper, &GraspParams::default()).unwrap();
        assert!(grasps.len() > 20, "{}", grasps.len());
        let solid = antipodal::solid_mesh(&part);
        for g in &grasps {
            assert!(gripper.fits(g.width_m));
            assert!(g.alignment >= 20f64.to_radians().cos());
            // The frame is orthonormal and right-handed.
            let r = g.pose_part_tcp.rotation.to_rotation_matrix();
            assert_relative_eq!(r.matrix().determinant(), 1.0, epsilon = 1e-9);
            assert!(!antipodal::gripper_hits_part(
                &gripper,
                &solid,
                &g.pose_part_tcp,
                g.opening_m
            ));
            // The jaws at the part's width would touch the contact points: closing further collides.
            assert!(antipodal::gripper_hits_part(
                &gripper,
                &solid,
                &g.pose_part_tcp,
                g.width_m * 0.9
            ));
        }
        // Across the 10 mm thickness between the two big faces the pads lie flat and block rotations.
        assert!(grasps.iter().any(|g| (g.width_m - 0.010).abs() < 1e-6
            && g.pads.blocks_rot_x
            && g.pads.blocks_rot_z));
    }

    #[test]
    fn parameters_out_of_range_are_named() {
        let part = catalog_part("l_bracket").unwrap();
        let p = GraspParams {
            friction_cone_rad: f64::NAN,
            ..GraspParams::default()
        };
        assert!(matches!(
            sample_grasps(&part, &Gripper::default(), &p),
            Err(GraspError::BadParameter(crate::param::ParamError {
                name: "friction_cone_rad",
                ..
            }))
        ));
        let tiny = Gripper {
            max_opening_m: 0.001,
            ..Gripper::default()
        };
        assert!(matches!(
            sample_grasps(&part, &tiny, &GraspParams::default()),
            Err(GraspError::NoGrasp(_))
        ));
    }

    #[test]
    fn every_catalogue_part_has_grasps() {
        for part in catalog().unwrap() {
            let g = sample_grasps(&part, &Gripper::default(), &GraspParams::default()).unwrap();
            assert!(g.len() >= 8, "{}: {}", part.name, g.len());
        }
    }

    #[test]
    fn grippers_collide_when_overlapping_only() {
        let g = Gripper::default();
        let a = nalgebra::Isometry3::identity();
        assert!(grippers_collide(&g, &a, 0.02, &a, 0.02));
        let far = nalgebra::Isometry3::translation(0.5, 0.0, 0.0);
        assert!(!grippers_collide(&g, &a, 0.02, &far, 0.02));
    }
}
