//! Messages every node speaks: heartbeat, emergency stop, time sync, parameters, faults, command
//! acknowledgements.

use postcard::experimental::max_size::MaxSize;
use serde::{Deserialize, Serialize};

/// What a board is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, MaxSize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
#[non_exhaustive]
pub enum BoardKind {
    /// The cell's Linux host.
    Host,
    /// SpiRob motor controller (RoboMaster Development Board Type A, 2 or 3 GM6020).
    SpirobController,
    /// Wrist force/torque board with the admittance law.
    WristFt,
    /// Parallel two-finger gripper board.
    Gripper,
}

/// A board's coarse state, as its heartbeat reports it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, MaxSize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
#[non_exhaustive]
pub enum BoardState {
    /// Starting up; not accepting commands yet.
    Booting,
    /// Ready, outputs idle.
    Idle,
    /// Running a task (outputs active).
    Active,
    /// A fault put the board in its safe state; it needs a `ClearFault` command.
    Fault,
    /// Emergency stop engaged.
    EmergencyStop,
}

/// Firmware version (semantic).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, MaxSize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct FirmwareVersion {
    /// Major.
    pub major: u8,
    /// Minor.
    pub minor: u8,
    /// Patch.
    pub patch: u8,
}

/// Error counters a board reports in its heartbeat.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash, Serialize, Deserialize, MaxSize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct ErrorCounters {
    /// CAN controller transmit error counter (TEC), cell bus.
    pub can_tx_errors: u8,
    /// CAN controller receive error counter (REC), cell bus.
    pub can_rx_errors: u8,
    /// Bus-off events since boot.
    pub bus_off: u16,
    /// Rejected frames and transfers (all `RxError` kinds) since boot.
    pub transfer_errors: u16,
    /// Payloads that did not decode since boot.
    pub decode_errors: u16,
    /// Faults raised since boot.
    pub faults: u16,
}

/// Sent by every node at 10 Hz.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, MaxSize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct Heartbeat {
    /// The sender's node id (also in the CAN id; repeated so a payload stands on its own in logs).
    pub node: u8,
    /// What the sender is.
    pub board: BoardKind,
    /// Its state.
    pub state: BoardState,
    /// Time since boot, ms (wraps after 49.7 days).
    pub uptime_ms: u32,
    /// The protocol version it speaks ([`crate::PROTOCOL_VERSION`]).
    pub protocol_version: u16,
    /// Its firmware version.
    pub firmware: FirmwareVersion,
    /// Its error counters.
    pub errors: ErrorCounters,
}

/// Why an emergency stop was raised.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, MaxSize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
#[non_exhaustive]
pub enum EstopReason {
    /// An operator pressed the button or ran `cell estop`.
    Operator,
    /// The host's supervisor decided (e.g. a board went silent).
    Supervisor,
    /// A board raised it.
    Board,
}

/// Emergency stop, broadcast at the highest priority. `engaged: false` releases it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, MaxSize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct EmergencyStop {
    /// Engage (true) or release (false).
    pub engaged: bool,
    /// Why.
    pub reason: EstopReason,
}

/// The host's clock, broadcast at 100 Hz; it is also the host's keep-alive for the boards.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, MaxSize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct TimeSync {
    /// Host time, µs, wrapping every 2^32 µs (71.6 min): compare with wrapping arithmetic.
    pub host_time_us: u32,
}

/// A typed parameter value.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, MaxSize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub enum ParamValue {
    /// A switch.
    Bool(bool),
    /// An unsigned integer.
    U32(u32),
    /// A signed integer.
    I32(i32),
    /// A real number (SI units as the parameter's spec gives).
    F32(f32),
}

/// Read a parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, MaxSize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct ParamGet {
    /// Parameter id (see [`crate::params`]).
    pub id: u16,
}

/// Write a parameter; the board checks type and range and answers with [`ParamReply`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, MaxSize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct ParamSet {
    /// Parameter id.
    pub id: u16,
    /// New value.
    pub value: ParamValue,
}

/// Why a parameter request failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, MaxSize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
#[non_exhaustive]
pub enum ParamError {
    /// No parameter with that id on this board.
    Unknown,
    /// Value of the wrong type.
    WrongType,
    /// Value outside the parameter's range (or not finite).
    OutOfRange,
    /// The parameter cannot be written.
    ReadOnly,
    /// Not writable in the board's current state (e.g. while grasping).
    Busy,
}

/// The answer to [`ParamGet`] and [`ParamSet`]: the value now in force, or why not.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, MaxSize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct ParamReply {
    /// Parameter id.
    pub id: u16,
    /// The value in force, or the error.
    pub result: Result<ParamValue, ParamError>,
}

/// What went wrong, in a fault report.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, MaxSize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
#[non_exhaustive]
pub enum FaultCode {
    /// A motor's feedback stopped (index: motor).
    MotorFeedbackLost,
    /// A motor is too hot (index: motor; value: °C).
    OverTemperature,
    /// A motor draws too much current (index: motor; value: mA).
    OverCurrent,
    /// No frame from the host within the liveness timeout.
    HostHeartbeatLost,
    /// Emergency stop received.
    EmergencyStop,
    /// Force above its limit (index: axis 0-2; value: mN).
    ForceLimit,
    /// Torque above its limit (index: axis 0-2; value: mN m).
    TorqueLimit,
    /// Admittance displacement or its rate at its limit (index: axis 0-5).
    DisplacementLimit,
    /// A strain-gauge channel saturated (index: channel).
    GaugeSaturated,
    /// A strain-gauge channel stuck (index: channel).
    GaugeStuck,
    /// A control-loop deadline was missed (value: µs late).
    Overrun,
}

/// A fault raised (or cleared) by a board, at safety priority.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, MaxSize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct FaultReport {
    /// What.
    pub code: FaultCode,
    /// Which motor / axis / channel, where it applies.
    pub index: u8,
    /// The offending value, in the unit the code names.
    pub value: i32,
    /// The state the board went to.
    pub state: BoardState,
}

/// Why a command was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, MaxSize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
#[non_exhaustive]
pub enum Rejection {
    /// Not possible in the current state.
    WrongState,
    /// The board is in fault or emergency stop.
    Faulted,
    /// An argument is out of range or not finite.
    InvalidArgument,
    /// Needs a calibration first.
    NotCalibrated,
    /// A motor this board drives has not reported yet, or has gone silent: nothing can move.
    NoMotorFeedback,
}

/// The answer to every command message.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, MaxSize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct CommandAck {
    /// The message kind of the command answered.
    pub kind: u16,
    /// Its transfer id.
    pub transfer_id: u8,
    /// Accepted, or why not.
    pub result: Result<(), Rejection>,
}

/// Leave the fault state (the board re-checks its fault conditions first and answers with a
/// [`CommandAck`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, MaxSize)]
#[cfg_attr(test, derive(proptest_derive::Arbitrary))]
pub struct ClearFault {
    /// Reserved, 0.
    pub reserved: u8,
}
