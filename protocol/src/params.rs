//! Every board's parameters: id, name, unit, type, range, default. The boards enforce these ranges on
//! `param_set` (answering `ParamError::OutOfRange`), and the host checks them before sending, so a bad
//! value is refused on both sides with the same rule.
//!
//! Ids: 0x00xx common to all boards, 0x01xx SpiRob controller, 0x02xx wrist F/T, 0x03xx gripper.

use crate::msg::{BoardKind, ParamError, ParamValue};

/// The type and range of a parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ParamRange {
    /// A switch.
    Bool,
    /// Unsigned, inclusive.
    U32 {
        /// Smallest value.
        min: u32,
        /// Largest value.
        max: u32,
    },
    /// Real, inclusive, finite.
    F32 {
        /// Smallest value.
        min: f32,
        /// Largest value.
        max: f32,
    },
}

/// One parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamSpec {
    /// Its id on the wire.
    pub id: u16,
    /// Its name in tools.
    pub name: &'static str,
    /// Its unit (SI), or "" for dimensionless.
    pub unit: &'static str,
    /// Type and range.
    pub range: ParamRange,
    /// Value after boot.
    pub default: ParamValue,
    /// Whether `param_set` may change it.
    pub writable: bool,
    /// What it does.
    pub doc: &'static str,
}

impl ParamSpec {
    /// Checks a value against type and range.
    pub fn check(&self, value: ParamValue) -> Result<ParamValue, ParamError> {
        match (self.range, value) {
            (ParamRange::Bool, ParamValue::Bool(_)) => Ok(value),
            (ParamRange::U32 { min, max }, ParamValue::U32(v)) => {
                if (min..=max).contains(&v) {
                    Ok(value)
                } else {
                    Err(ParamError::OutOfRange)
                }
            }
            (ParamRange::F32 { min, max }, ParamValue::F32(v)) => {
                if v.is_finite() && v >= min && v <= max {
                    Ok(value)
                } else {
                    Err(ParamError::OutOfRange)
                }
            }
            _ => Err(ParamError::WrongType),
        }
    }
}

macro_rules! f32p {
    ($id:expr, $name:expr, $unit:expr, $min:expr, $max:expr, $def:expr, $doc:expr) => {
        ParamSpec {
            id: $id,
            name: $name,
            unit: $unit,
            range: ParamRange::F32 {
                min: $min,
                max: $max,
            },
            default: ParamValue::F32($def),
            writable: true,
            doc: $doc,
        }
    };
}

macro_rules! u32p {
    ($id:expr, $name:expr, $unit:expr, $min:expr, $max:expr, $def:expr, $doc:expr) => {
        ParamSpec {
            id: $id,
            name: $name,
            unit: $unit,
            range: ParamRange::U32 {
                min: $min,
                max: $max,
            },
            default: ParamValue::U32($def),
            writable: true,
            doc: $doc,
        }
    };
}

/// Parameters of every board.
pub const COMMON: &[ParamSpec] = &[
    f32p!(
        0x0001,
        "host_timeout",
        "s",
        0.01,
        1.0,
        0.05,
        "no frame from the host for this long is a fault"
    ),
    u32p!(
        0x0002,
        "telemetry_divider",
        "",
        1,
        100,
        1,
        "send telemetry every Nth period of its nominal rate"
    ),
];

/// SpiRob controller parameters.
pub const SPIROB: &[ParamSpec] = &[
    f32p!(
        0x0100,
        "reach_speed",
        "m/s",
        0.001,
        0.3,
        0.05,
        "right cable speed while reaching (and calibrating)"
    ),
    f32p!(
        0x0101,
        "grasp_speed",
        "m/s",
        0.001,
        0.3,
        0.02,
        "right cable speed while grasping"
    ),
    f32p!(
        0x0102,
        "wrap_ramp",
        "N m/s",
        0.001,
        10.0,
        0.05,
        "rate at which the left torque ramps to zero while wrapping"
    ),
    f32p!(
        0x0103,
        "contact_margin",
        "",
        0.0,
        5.0,
        0.05,
        "contact threshold = calibrated maximum * (1 + margin) + floor"
    ),
    f32p!(
        0x0104,
        "grasp_current",
        "A",
        0.05,
        3.0,
        0.4,
        "right-motor current that ends grasping"
    ),
    f32p!(
        0x0105,
        "contact_threshold",
        "A",
        0.0,
        3.0,
        0.0,
        "contact threshold in force (set by calibration; 0 = not calibrated)"
    ),
    u32p!(
        0x0106,
        "contact_debounce",
        "ms",
        1,
        100,
        4,
        "samples above threshold in a row that make a contact"
    ),
    f32p!(
        0x0107,
        "current_filter_cutoff",
        "Hz",
        1.0,
        400.0,
        10.0,
        "low-pass cut-off of the measured current"
    ),
    f32p!(
        0x0108,
        "over_current",
        "A",
        0.1,
        3.0,
        2.6,
        "current above this for 20 ms is a fault"
    ),
    f32p!(
        0x0109,
        "over_temperature",
        "degC",
        30.0,
        125.0,
        80.0,
        "motor temperature above this is a fault"
    ),
    f32p!(
        0x010A,
        "speed_kp",
        "A s/rad",
        0.0,
        10.0,
        0.3,
        "speed loop proportional gain (motor side)"
    ),
    f32p!(
        0x010B,
        "speed_ki",
        "A/rad",
        0.0,
        1000.0,
        6.0,
        "speed loop integral gain (motor side)"
    ),
    u32p!(
        0x010C,
        "feedback_timeout",
        "ms",
        2,
        100,
        10,
        "no feedback frame from a motor for this long is a fault"
    ),
    f32p!(
        0x010D,
        "current_full_scale",
        "A",
        0.5,
        5.0,
        3.0,
        "GM6020 current at raw 16384"
    ),
    f32p!(
        0x010E,
        "spool_radius",
        "m",
        0.002,
        0.1,
        0.012,
        "cable spool radius on each motor"
    ),
    f32p!(
        0x010F,
        "contact_floor",
        "A",
        0.0,
        1.0,
        0.005,
        "absolute margin added to the contact threshold"
    ),
    f32p!(
        0x0110,
        "reach_travel",
        "m",
        0.005,
        0.5,
        0.12,
        "right cable travel of a full reach (calibration length; reaching stops there)"
    ),
    f32p!(
        0x0111,
        "hold_current",
        "A",
        0.0,
        1.0,
        0.0324,
        "left motor current while packed and reaching (2 N on a 12 mm spool)"
    ),
    f32p!(
        0x0112,
        "pretension_current",
        "A",
        0.0,
        0.5,
        0.0081,
        "right motor current while packed (keeps the cable taut)"
    ),
    f32p!(
        0x0113,
        "position_gain",
        "1/s",
        0.1,
        200.0,
        20.0,
        "position hold: speed command per position error"
    ),
    f32p!(
        0x0114,
        "cable_accel",
        "m/s^2",
        0.01,
        10.0,
        0.5,
        "speed-mode set points ramp at this acceleration (no start-up current spike)"
    ),
    f32p!(
        0x0115,
        "contact_blanking",
        "s",
        0.0,
        2.0,
        0.5,
        "contact detection (and the calibration record) starts this long after a reach starts"
    ),
];

/// Wrist F/T board parameters.
pub const WRIST: &[ParamSpec] = &[
    f32p!(
        0x0200,
        "filter_cutoff",
        "Hz",
        1.0,
        400.0,
        30.0,
        "low-pass cut-off of the wrench"
    ),
    f32p!(
        0x0201,
        "force_limit",
        "N",
        1.0,
        500.0,
        60.0,
        "force magnitude that stops the admittance and faults"
    ),
    f32p!(
        0x0202,
        "torque_limit",
        "N m",
        0.1,
        50.0,
        8.0,
        "torque magnitude that stops the admittance and faults"
    ),
    f32p!(
        0x0203,
        "max_translation",
        "m",
        0.001,
        1.0,
        0.15,
        "admittance translation limit per axis"
    ),
    f32p!(
        0x0204,
        "max_rotation",
        "rad",
        0.001,
        1.5,
        0.3,
        "admittance rotation limit per axis"
    ),
    f32p!(
        0x0205,
        "max_speed",
        "m/s",
        0.001,
        2.0,
        0.25,
        "admittance translation rate limit"
    ),
    f32p!(
        0x0206,
        "max_angular_speed",
        "rad/s",
        0.001,
        5.0,
        0.5,
        "admittance rotation rate limit"
    ),
    f32p!(
        0x0207,
        "decay_time",
        "s",
        0.01,
        10.0,
        0.5,
        "time constant of the decay to zero when the law is off (disabled, fault, host lost)"
    ),
    f32p!(
        0x0208,
        "stuck_time",
        "s",
        0.005,
        5.0,
        0.1,
        "a gauge channel repeating the same count this long is stuck (a fault)"
    ),
    f32p!(
        0x0209,
        "saturation_level",
        "",
        0.5,
        1.0,
        0.98,
        "a gauge count at this fraction of the converter's full scale is saturated (a fault)"
    ),
    f32p!(
        0x020A,
        "tare_time",
        "s",
        0.001,
        2.0,
        0.1,
        "tare averages the reading over this long"
    ),
];

/// Gripper board parameters.
pub const GRIPPER: &[ParamSpec] = &[
    f32p!(
        0x0300,
        "max_width",
        "m",
        0.005,
        0.2,
        0.08,
        "fully open jaw width"
    ),
    f32p!(
        0x0301,
        "jaw_speed",
        "m/s",
        0.001,
        0.5,
        0.05,
        "jaw speed in position moves and while closing"
    ),
    f32p!(
        0x0302,
        "grasp_margin",
        "",
        0.0,
        5.0,
        0.3,
        "grasp threshold = calibrated free-closing maximum * (1 + margin) + floor"
    ),
    f32p!(
        0x0303,
        "over_current",
        "A",
        0.1,
        10.0,
        2.5,
        "current above this for 20 ms is a fault"
    ),
    f32p!(
        0x0304,
        "over_temperature",
        "degC",
        30.0,
        125.0,
        80.0,
        "motor temperature above this is a fault"
    ),
    f32p!(
        0x0305,
        "pinion_radius",
        "m",
        0.002,
        0.05,
        0.01,
        "pinion radius on the motor: each jaw moves radius x rotor angle"
    ),
    f32p!(
        0x0306,
        "speed_kp",
        "A s/rad",
        0.0,
        10.0,
        0.3,
        "speed loop proportional gain (motor side)"
    ),
    f32p!(
        0x0307,
        "speed_ki",
        "A/rad",
        0.0,
        1000.0,
        6.0,
        "speed loop integral gain (motor side)"
    ),
    f32p!(
        0x0308,
        "position_gain",
        "1/s",
        0.1,
        200.0,
        30.0,
        "width hold: jaw speed command per jaw position error"
    ),
    f32p!(
        0x0309,
        "grasp_floor",
        "A",
        0.0,
        1.0,
        0.05,
        "absolute margin added to the grasp threshold"
    ),
    u32p!(
        0x030A,
        "grasp_debounce",
        "ms",
        1,
        100,
        5,
        "samples above the grasp threshold in a row that make a grasp"
    ),
    f32p!(
        0x030B,
        "current_filter_cutoff",
        "Hz",
        1.0,
        400.0,
        60.0,
        "low-pass cut-off of the measured current (grasp detection)"
    ),
    u32p!(
        0x030C,
        "feedback_timeout",
        "ms",
        2,
        100,
        10,
        "no feedback frame from the motor for this long is a fault"
    ),
    f32p!(
        0x030D,
        "current_full_scale",
        "A",
        0.5,
        5.0,
        3.0,
        "GM6020 current at raw 16384"
    ),
    f32p!(
        0x030E,
        "jaw_accel",
        "m/s^2",
        0.01,
        10.0,
        1.0,
        "jaw speed set points ramp at this acceleration"
    ),
    f32p!(
        0x030F,
        "grasp_threshold",
        "A",
        0.0,
        3.0,
        0.0,
        "grasp threshold in force (set by the free run of Open; 0 = not calibrated)"
    ),
    f32p!(
        0x0310,
        "closed_width",
        "m",
        0.0,
        0.02,
        0.002,
        "a grasp detected below this width closed on nothing"
    ),
];

/// The parameters a board of `kind` has: the common ones, then its own.
pub fn board_params(kind: BoardKind) -> (&'static [ParamSpec], &'static [ParamSpec]) {
    let own: &'static [ParamSpec] = match kind {
        BoardKind::SpirobController => SPIROB,
        BoardKind::WristFt => WRIST,
        BoardKind::Gripper => GRIPPER,
        BoardKind::Host => &[],
    };
    (COMMON, own)
}

/// Finds a parameter of a board by id.
pub fn find(kind: BoardKind, id: u16) -> Option<&'static ParamSpec> {
    let (common, own) = board_params(kind);
    common.iter().chain(own.iter()).find(|p| p.id == id)
}

/// Finds a parameter of a board by name.
pub fn find_by_name(kind: BoardKind, name: &str) -> Option<&'static ParamSpec> {
    let (common, own) = board_params(kind);
    common.iter().chain(own.iter()).find(|p| p.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_in_range_and_ids_unique() {
        for kind in [
            BoardKind::SpirobController,
            BoardKind::WristFt,
            BoardKind::Gripper,
        ] {
            let (c, o) = board_params(kind);
            let all: std::vec::Vec<_> = c.iter().chain(o.iter()).collect();
            for (i, p) in all.iter().enumerate() {
                assert_eq!(p.check(p.default), Ok(p.default), "{}", p.name);
                for q in &all[i + 1..] {
                    assert_ne!(p.id, q.id);
                    assert_ne!(p.name, q.name);
                }
            }
        }
    }

    #[test]
    fn checks_type_range_and_finiteness() {
        let p = find_by_name(BoardKind::SpirobController, "reach_speed").unwrap();
        assert_eq!(p.check(ParamValue::F32(0.5)), Err(ParamError::OutOfRange));
        assert_eq!(
            p.check(ParamValue::F32(f32::NAN)),
            Err(ParamError::OutOfRange)
        );
        assert_eq!(p.check(ParamValue::U32(1)), Err(ParamError::WrongType));
        assert_eq!(p.check(ParamValue::F32(0.1)), Ok(ParamValue::F32(0.1)));
        let d = find(BoardKind::SpirobController, 0x0106).unwrap();
        assert_eq!(d.check(ParamValue::U32(0)), Err(ParamError::OutOfRange));
        assert!(find(BoardKind::Gripper, 0x0100).is_none());
    }
}
