//! Point clouds: the coloured cloud type, the voxel-grid filter, and PLY / PCD files.

mod pcd;
mod ply;
mod voxel;

use std::path::{Path, PathBuf};

use nalgebra::Point3;

pub use pcd::{read_pcd, write_pcd};
pub use ply::{read_ply, write_ply};
pub use voxel::{voxel_filter, voxel_filter_colored, VoxelGrid};

/// A point cloud in metres, in one frame (the camera frame unless said otherwise), with optional
/// per-point 8-bit RGB colour.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PointCloud {
    /// Points, metres.
    pub points_m: Vec<Point3<f64>>,
    /// Colours, one per point, when the source has them.
    pub colors: Option<Vec<[u8; 3]>>,
}

/// Errors of point-cloud processing and files. File errors name the file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CloudError {
    /// The file could not be opened, read or written.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's message.
        message: String,
    },
    /// The file's content is not a valid cloud of the expected format.
    #[error("{path}: {message}")]
    Format {
        /// The file.
        path: PathBuf,
        /// What was wrong.
        message: String,
    },
    /// The file name's extension says neither PLY nor PCD.
    #[error("{path}: unknown point-cloud extension (expected .ply or .pcd)")]
    UnknownExtension {
        /// The file.
        path: PathBuf,
    },
    /// The voxel leaf size is not a finite positive length.
    #[error("voxel leaf size {leaf_m} m is invalid (must be finite and > 0)")]
    BadLeaf {
        /// The leaf size given.
        leaf_m: f64,
    },
    /// A point has a non-finite coordinate.
    #[error("point {index} has a non-finite coordinate ({point:?})")]
    NonFinite {
        /// Index of the point.
        index: usize,
        /// The point.
        point: [f64; 3],
    },
}

pub(crate) fn format_err(path: &Path, message: impl Into<String>) -> CloudError {
    CloudError::Format {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

pub(crate) fn io_err(path: &Path, e: impl std::fmt::Display) -> CloudError {
    CloudError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// Reads a PLY or PCD cloud, by extension.
pub fn read_cloud(path: &Path) -> Result<PointCloud, CloudError> {
    match extension(path).as_deref() {
        Some("ply") => read_ply(path).map(|(cloud, _)| cloud),
        Some("pcd") => read_pcd(path),
        _ => Err(CloudError::UnknownExtension {
            path: path.to_path_buf(),
        }),
    }
}

/// Writes a PLY or PCD cloud, by extension.
pub fn write_cloud(path: &Path, cloud: &PointCloud) -> Result<(), CloudError> {
    match extension(path).as_deref() {
        Some("ply") => write_ply(path, cloud, &[]),
        Some("pcd") => write_pcd(path, cloud),
        _ => Err(CloudError::UnknownExtension {
            path: path.to_path_buf(),
        }),
    }
}

fn extension(path: &Path) -> Option<String> {
    path.extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
}

#[cfg(test)]
pub(crate) mod test_support {
    use super::*;

    /// A small deterministic coloured cloud.
    pub fn sample_cloud(n: usize) -> PointCloud {
        let points_m = (0..n)
            .map(|i| {
                let t = i as f64;
                Point3::new(
                    (0.37 * t).sin(),
                    0.01 * t - 0.3,
                    1.0 + 0.25 * (0.11 * t).cos(),
                )
            })
            .collect();
        let colors = (0..n)
            .map(|i| {
                [
                    (i * 7 % 256) as u8,
                    (i * 13 % 256) as u8,
                    255 - (i % 256) as u8,
                ]
            })
            .collect();
        PointCloud {
            points_m,
            colors: Some(colors),
        }
    }

    pub fn tmp(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("belt-vision-cloud-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir.join(name)
    }
}
