//! no_std board logic of the cell: SpiRob controller, wrist F/T with admittance, gripper.
