//! The pipeline: discrete-event simulation ([`sim`]) and the report with its figures ([`report`]).

pub mod report;
pub mod sim;

pub use sim::{simulate, Outcome, PipelineError, PipelineParams, PipelineResult};

/// The paper's figures (Table I and Table II of Wan et al.).
pub mod paper {
    /// Mean picks per hour, whole system (bin to aligned in the tray).
    pub const MPPH_SYSTEM: f64 = 351.0;
    /// Mean picks per hour, bin picking (isolation) only.
    pub const MPPH_ISOLATION: f64 = 1116.0;
    /// Success rate, whole system.
    pub const SUCCESS_SYSTEM: f64 = 0.906;
    /// Success rate, bin picking only.
    pub const SUCCESS_ISOLATION: f64 = 0.969;
    /// Cycle time, s.
    pub const CYCLE_TIME_S: f64 = 3.7;
}
