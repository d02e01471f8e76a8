//! no_std board logic of the cell: SpiRob controller, wrist F/T with admittance, gripper.
#![cfg_attr(not(test), no_std)]
#![forbid(unsafe_code)]
