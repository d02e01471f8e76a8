//! Parts feeder: stable placements, grasps, arm kinematics, the regrasp graph and the MPPH pipeline simulation.
