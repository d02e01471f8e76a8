//! Physics models of the cell for the simulator, in SI units, stepped with an explicit time step.
//!
//! Modules are independent models; each documents its equations, parameters and their sources.

#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod gm6020;
pub mod spirob_body;
pub mod spirob_station;
pub mod spool;
