#![doc = include_str!("../README.md")]
#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod gm6020;
pub mod spirob_body;
pub mod spirob_station;
pub mod spool;
