//! Belt shape detection from RGB-D: point cloud, voxel filter, HSV segmentation, Coherent Point Drift, grasp points.
