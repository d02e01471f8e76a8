//! Whole-body QP control of the humanoid: rigid-body dynamics, tasks, QP solver, balance monitor,
//! scenarios. See `README.md` for the equations, their sources and the measured figures.
#![forbid(unsafe_code)]

pub mod admittance;
pub mod balance;
pub mod controller;
pub mod dynamics;
pub mod error;
pub mod model;
pub mod qp;
pub mod report;
pub mod scenarios;
pub mod sim;
pub mod tasks;

pub use dynamics::Robot;
pub use error::WbcError;
pub use model::{Configuration, FrameId, Model};
