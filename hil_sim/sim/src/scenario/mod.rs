//! Lockstep scenarios: a software board and a scripted host exchanging real frames in simulated time,
//! deterministic for a seed. Tests, benchmarks and the firmware-in-the-loop comparison use them.

pub mod scrape;
pub mod spirob;
