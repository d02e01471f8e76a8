//! Parallel two-finger gripper board messages.

use super::fixed::Le16;
use postcard::experimental::max_size::MaxSize;
use serde::{Deserialize, Serialize};

/// A command to the gripper, answered by a `CommandAck`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, MaxSize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
#[non_exhaustive]
pub enum GripperCommand {
    /// Open fully.
    Open,
    /// Move the jaws to a width (µm).
    CloseToWidth {
        /// Target jaw width.
        width_um: u32,
    },
    /// Close until the grip force (from motor current) reaches the target (mN), or the jaws close.
    CloseUntilForce {
        /// Target grip force.
        force_mn: u32,
    },
    /// Stop where it is (motor off).
    Stop,
}

/// The gripper's state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, MaxSize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
#[non_exhaustive]
pub enum GripperState {
    /// Motor off.
    Idle,
    /// Moving to a width.
    Moving,
    /// Closing until force.
    Closing,
    /// Holding a part (grasp detected).
    Holding,
    /// Safe state after a fault.
    Fault,
    /// Emergency stop.
    EmergencyStop,
}

/// Gripper telemetry at 50 Hz (one frame: 6 bytes).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, MaxSize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct GripperTelemetry {
    /// State.
    pub state: GripperState,
    /// Jaw width, 10 µm.
    pub width_10um: Le16,
    /// Motor current, mA.
    pub current_ma: Le16,
    /// A part is grasped (contact detected from current, jaws stopped short of closing).
    pub grasped: bool,
}

impl GripperTelemetry {
    /// Jaw width, m.
    pub fn width_m(&self) -> f32 {
        self.width_10um.scaled(1e-5)
    }
}
