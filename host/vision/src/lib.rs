//! Belt shape detection from RGB-D: point cloud, voxel filter, HSV segmentation, Coherent Point Drift, grasp points.
#![doc = include_str!("../README.md")]
#![deny(missing_docs)]

pub mod accuracy;
pub mod camera;
pub mod cloud;
pub mod cpd;
pub mod detect;
pub mod grasp;
pub mod io;
pub mod model;
pub mod output;
pub mod overlay;
pub mod scene;
pub mod segment;
