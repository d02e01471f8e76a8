//! Belt shape detection from RGB-D: point cloud, voxel filter, HSV segmentation, Coherent Point Drift, grasp points.
#![doc = include_str!("../README.md")]
#![deny(missing_docs)]

pub mod camera;
pub mod cloud;
pub mod io;
pub mod cpd;
pub mod model;
pub mod segment;
pub mod scene;
pub mod grasp;
pub mod accuracy;
pub mod detect;
