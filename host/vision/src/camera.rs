//! Pinhole camera: intrinsics, deprojection of depth pixels, projection of points, and the optional pose of
//! the camera in the world.
//!
//! Frames: the *camera* frame is the optical frame (x right, y down, z forward along the optical axis, metres);
//! the *world* frame is whatever frame `pose_world_camera` maps into (the synthetic scenes use z up with the
//! floor at z = 0). Pixel coordinates (u, v) have their origin at the centre of the top-left pixel.

use nalgebra::{Isometry3, Matrix3, Matrix4, Point3, Rotation3, Translation3, UnitQuaternion};

/// Errors in camera parameters.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CameraError {
    /// A focal length or principal point is not finite, or a focal length is not positive.
    #[error("intrinsics: {name} = {value} is invalid (focal lengths must be finite and > 0, principal point finite)")]
    BadIntrinsic {
        /// Which parameter.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// Width or height is zero.
    #[error("intrinsics: image size {width} x {height} is invalid (both must be > 0)")]
    BadImageSize {
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
    },
    /// The camera pose is not a rigid transform.
    #[error("camera_pose_world is not a rigid transform: {reason}")]
    NotRigid {
        /// What was wrong.
        reason: String,
    },
}

/// Pinhole intrinsics of a depth-registered RGB-D camera (colour and depth share them).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Intrinsics {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Focal length along u, pixels.
    pub fx: f64,
    /// Focal length along v, pixels.
    pub fy: f64,
    /// Principal point u, pixels.
    pub cx: f64,
    /// Principal point v, pixels.
    pub cy: f64,
}

impl Intrinsics {
    /// The OpenNI default intrinsics of the ASUS Xtion PRO Live at 640 x 480 (the paper's camera, section VI-A):
    /// fx = fy = 570.3 px, principal point at the image centre.
    pub fn xtion_vga() -> Self {
        Self {
            width: 640,
            height: 480,
            fx: 570.3,
            fy: 570.3,
            cx: 319.5,
            cy: 239.5,
        }
    }

    /// Checks that the parameters describe a camera.
    pub fn validate(&self) -> Result<(), CameraError> {
        if self.width == 0 || self.height == 0 {
            return Err(CameraError::BadImageSize {
                width: self.width,
                height: self.height,
            });
        }
        for (name, value) in [("fx", self.fx), ("fy", self.fy)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(CameraError::BadIntrinsic { name, value });
            }
        }
        for (name, value) in [("cx", self.cx), ("cy", self.cy)] {
            if !value.is_finite() {
                return Err(CameraError::BadIntrinsic { name, value });
            }
        }
        Ok(())
    }

    /// Pinhole deprojection: p_camera = (z (u - cx) / fx, z (v - cy) / fy, z), with z the depth along the
    /// optical axis in metres. Returns the point in the camera frame, metres.
    pub fn deproject(&self, u: f64, v: f64, depth_m: f64) -> Point3<f64> {
        Point3::new(
            depth_m * (u - self.cx) / self.fx,
            depth_m * (v - self.cy) / self.fy,
            depth_m,
        )
    }

    /// Pinhole projection (u, v) = (fx x / z + cx, fy y / z + cy) of a camera-frame point (metres).
    /// `None` when the point is not in front of the camera (z <= 0).
    pub fn project(&self, p_camera: &Point3<f64>) -> Option<(f64, f64)> {
        (p_camera.z > 0.0).then(|| {
            (
                self.fx * p_camera.x / p_camera.z + self.cx,
                self.fy * p_camera.y / p_camera.z + self.cy,
            )
        })
    }

    /// Unit direction (camera frame) of the ray through pixel (u, v).
    pub fn ray_direction(&self, u: f64, v: f64) -> nalgebra::Vector3<f64> {
        self.deproject(u, v, 1.0).coords.normalize()
    }
}

/// A camera: intrinsics and, when known, its pose in the world.
#[derive(Debug, Clone, PartialEq)]
pub struct Camera {
    /// Pinhole intrinsics.
    pub intrinsics: Intrinsics,
    /// Pose of the camera frame in the world frame: p_world = pose_world_camera * p_camera.
    pub pose_world_camera: Option<Isometry3<f64>>,
}

/// Builds a rigid transform from a 4 x 4 row-major homogeneous matrix, checking that it is one
/// (orthonormal rotation with determinant +1 within 1e-6, last row 0 0 0 1).
pub fn isometry_from_row_major(m: &[f64; 16]) -> Result<Isometry3<f64>, CameraError> {
    if let Some(bad) = m.iter().find(|x| !x.is_finite()) {
        return Err(CameraError::NotRigid {
            reason: format!("entry {bad} is not finite"),
        });
    }
    let h = Matrix4::from_row_slice(m);
    let last = h.row(3);
    if (last[0].abs() + last[1].abs() + last[2].abs() + (last[3] - 1.0).abs()) > 1e-9 {
        return Err(CameraError::NotRigid {
            reason: format!("last row is {last:?}, expected [0, 0, 0, 1]"),
        });
    }
    let r: Matrix3<f64> = h.fixed_view::<3, 3>(0, 0).into_owned();
    let orth_err = (r.transpose() * r - Matrix3::identity()).amax();
    if orth_err > 1e-6 || r.determinant() < 0.0 {
        return Err(CameraError::NotRigid {
            reason: format!(
                "rotation block is not orthonormal with det +1 (|R^T R - I| = {orth_err:.2e})"
            ),
        });
    }
    let rotation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
    Ok(Isometry3::from_parts(
        Translation3::new(h[(0, 3)], h[(1, 3)], h[(2, 3)]),
        rotation,
    ))
}

/// The 4 x 4 row-major homogeneous matrix of a rigid transform.
pub fn isometry_to_row_major(iso: &Isometry3<f64>) -> [f64; 16] {
    let h = iso.to_homogeneous();
    let mut out = [0.0; 16];
    for r in 0..4 {
        for c in 0..4 {
            out[4 * r + c] = h[(r, c)];
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::Vector3;

    #[test]
    fn projection_inverts_deprojection() {
        let k = Intrinsics::xtion_vga();
        let p = k.deproject(100.25, 400.5, 1.7);
        let (u, v) = k.project(&p).unwrap();
        assert_relative_eq!(u, 100.25, epsilon = 1e-9);
        assert_relative_eq!(v, 400.5, epsilon = 1e-9);
        assert_relative_eq!(p.z, 1.7);
        assert!(k.project(&Point3::new(0.0, 0.0, -1.0)).is_none());
    }

    #[test]
    fn bad_intrinsics_are_named() {
        let mut k = Intrinsics::xtion_vga();
        k.fy = f64::NAN;
        assert!(matches!(
            k.validate(),
            Err(CameraError::BadIntrinsic { name: "fy", .. })
        ));
        k = Intrinsics {
            width: 0,
            ..Intrinsics::xtion_vga()
        };
        assert!(k.validate().unwrap_err().to_string().contains("0 x 480"));
    }

    #[test]
    fn row_major_pose_round_trips_and_rejects_non_rigid() {
        let iso = Isometry3::new(Vector3::new(0.1, -0.2, 1.5), Vector3::new(0.3, -1.1, 0.4));
        let back = isometry_from_row_major(&isometry_to_row_major(&iso)).unwrap();
        assert_relative_eq!(back.to_homogeneous(), iso.to_homogeneous(), epsilon = 1e-12);
        let mut scaled = isometry_to_row_major(&iso);
        scaled[0] *= 2.0;
        assert!(isometry_from_row_major(&scaled).is_err());
        let mut bad_row = isometry_to_row_major(&iso);
        bad_row[12] = 1.0;
        assert!(isometry_from_row_major(&bad_row)
            .unwrap_err()
            .to_string()
            .contains("last row"));
    }
}
