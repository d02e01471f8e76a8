//! Simulator control, on the virtual bus only: the simulated station's physics take it (place an
//! object, clear the workspace); real boards, and the firmware in the simulator, ignore it. It lets the
//! host script a scenario ("grasp a 30 mm object") against a simulated station through the same bus.

use postcard::experimental::max_size::MaxSize;
use serde::{Deserialize, Serialize};

/// A command to the simulator of the destination node's station.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, MaxSize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
#[non_exhaustive]
pub enum SimCommand {
    /// Put a circular object (a cylinder lying on the table) where the station's reach meets it; the
    /// body returns to its packed state.
    PlaceObject {
        /// Diameter, µm.
        diameter_um: u32,
        /// Mass, mg.
        mass_mg: u32,
        /// Fixed (true) or free on the table.
        fixed: bool,
    },
    /// Take every object away (for the calibration reach); the body returns to its packed state.
    ClearObjects,
}
