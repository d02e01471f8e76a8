//! SpiRob controller messages (RoboMaster Development Board Type A driving 2 or 3 GM6020 motors).

use super::fixed::Le16;
use postcard::experimental::max_size::MaxSize;
use serde::{Deserialize, Serialize};

/// The grasp strategy's stage (SpiRobs paper, Fig. 4B and Fig. 5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, MaxSize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
#[non_exhaustive]
pub enum SpirobState {
    /// Motors off (after boot, after a stop).
    Idle,
    /// Calibration reach without contact: records the largest current.
    Calibrating,
    /// Packed into the spiral (right cable slack, left cable holding).
    Packing,
    /// Stage 1: right cable pulled at constant speed, watching the right motor's current.
    Reaching,
    /// Stage 2: contact detected; left motor in torque mode, torque ramping to zero.
    Wrapping,
    /// Stage 3: right cable at constant speed until its current passes the grasp threshold.
    Grasping,
    /// Stage 4: both cables held at constant length.
    Holding,
    /// Letting go: right cable paid out, back towards packing.
    Releasing,
    /// Feather mode: contact detected, retracting to Packing.
    Retracting,
    /// Safe state after a fault (motors in zero-current mode).
    Fault,
    /// Emergency stop (motors in zero-current mode).
    EmergencyStop,
}

/// A command to the SpiRob controller. Every command is answered by a `CommandAck`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, MaxSize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
#[non_exhaustive]
pub enum SpirobCommand {
    /// Run the calibration reach (no object in the way) and set the contact threshold from its largest
    /// current plus the margin.
    Calibrate,
    /// Pack into the spiral.
    Pack,
    /// Stage 1 only: reach, and stop in Holding on contact.
    Reach,
    /// Stage 2 only (from Holding after contact).
    Wrap,
    /// Stage 3 only (from Holding after the wrap).
    Grasp,
    /// The whole strategy: Reaching -> Wrapping -> Grasping -> Holding, switching on motor current.
    AutoGrasp,
    /// Hold both cables at their current length.
    Hold,
    /// Release the object and go back to Packing.
    Release,
    /// Feather mode: when set, contact while reaching retracts to Packing instead of wrapping.
    RetractOnContact(bool),
    /// Contact margin above the calibrated current (fraction, e.g. 0.3 = +30 %) and the grasp threshold
    /// on the right motor's current (A).
    SetThresholds {
        /// Fraction above the calibration maximum.
        contact_margin: f32,
        /// Right-motor current that ends Grasping (A).
        grasp_current_a: f32,
    },
    /// Cable speeds (m/s at the spool) and the wrap torque ramp (N m/s).
    SetSpeeds {
        /// Right cable speed while reaching.
        reach_speed_m_s: f32,
        /// Right cable speed while grasping.
        grasp_speed_m_s: f32,
        /// How fast the left motor's torque ramps to zero while wrapping.
        wrap_ramp_nm_s: f32,
    },
    /// Stop: motors to zero current, state Idle.
    Stop,
}

/// Scale of the cable fields, m per count.
pub const CABLE_SCALE_M: f32 = 1e-4;

/// One motor's state in telemetry (fixed-width fields: 7 bytes).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize, MaxSize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct MotorTelemetry {
    /// Cable pulled in since the last calibration (spool radius x unwrapped spool angle), 0.1 mm.
    pub cable_100um: Le16,
    /// Rotor speed, rpm (as the GM6020 reports it).
    pub speed_rpm: Le16,
    /// Measured torque current, mA.
    pub current_ma: Le16,
    /// Motor temperature, °C.
    pub temperature_c: u8,
}

impl MotorTelemetry {
    /// From SI: cable (m), speed (rpm), current (A), temperature (°C); saturating.
    pub fn from_si(cable_m: f32, speed_rpm: f32, current_a: f32, temperature_c: f32) -> Self {
        MotorTelemetry {
            cable_100um: Le16::from_scaled(cable_m, CABLE_SCALE_M),
            speed_rpm: Le16::from_scaled(speed_rpm, 1.0),
            current_ma: Le16::from_scaled(current_a, 1e-3),
            temperature_c: if temperature_c.is_nan() || temperature_c < 0.0 {
                0
            } else if temperature_c > 255.0 {
                255
            } else {
                temperature_c as u8
            },
        }
    }

    /// Cable pulled in, m.
    pub fn cable_m(&self) -> f32 {
        self.cable_100um.scaled(CABLE_SCALE_M)
    }

    /// Current, A.
    pub fn current_a(&self) -> f32 {
        self.current_ma.scaled(1e-3)
    }
}

/// SpiRob controller telemetry at 100 Hz.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, MaxSize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct SpirobTelemetry {
    /// Strategy stage.
    pub state: SpirobState,
    /// Contact detected (filtered, debounced) on the right motor's current.
    pub contact: bool,
    /// The right motor's current as the contact detector sees it (low-passed at
    /// `current_filter_cutoff`): the value compared with the contact threshold, mA.
    pub detector_ma: Le16,
    /// Left and right cable motors.
    pub motors: [MotorTelemetry; 2],
    /// The third cable's motor on a 3-cable robot.
    pub third: Option<MotorTelemetry>,
}
