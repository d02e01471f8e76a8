#![doc = include_str!("../README.md")]
#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod design;
pub mod geometry;
pub mod spiral;

pub use design::{DesignError, DesignParams, Joint, Side, SpiralDesign, Unit};
pub use spiral::LogSpiral;
