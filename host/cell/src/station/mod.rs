//! Station drivers: what the host does with a station's board, over any bus.

pub mod spirob;
pub mod wrist;
