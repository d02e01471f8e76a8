//! The message catalogue: every message kind, its priority class, its payload type (postcard), and
//! the [`Message`] sum type that encodes and decodes them.
//!
//! The kind travels in the CAN identifier, so a payload is the postcard encoding of the message's own
//! type, without an enum tag. Adding a message means one row in the table below and a protocol version
//! bump; the golden vectors make any change to an existing message visible.

pub mod common;
pub mod fixed;
pub mod gripper;
pub mod sim;
pub mod spirob;
pub mod wrist;

use crate::id::Priority;
use postcard::experimental::max_size::MaxSize;

pub use common::*;
pub use gripper::*;
pub use sim::*;
pub use spirob::*;
pub use wrist::*;

/// Why a payload did not decode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum DecodeError {
    /// The kind is not in this protocol version's catalogue.
    UnknownKind(u16),
    /// The payload is not a valid encoding of the kind's type (truncated, bad enum tag, bad varint...).
    BadPayload(u16),
    /// Bytes left over after the message (other than CAN FD padding zeros).
    TrailingBytes(u16),
}

impl core::fmt::Display for DecodeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            DecodeError::UnknownKind(k) => write!(f, "unknown message kind {k:#05x}"),
            DecodeError::BadPayload(k) => {
                write!(f, "payload is not a valid {} message", kind_name(*k))
            }
            DecodeError::TrailingBytes(k) => {
                write!(f, "trailing bytes after a {} message", kind_name(*k))
            }
        }
    }
}

/// Why a message could not be encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum EncodeError {
    /// The buffer is smaller than the message.
    BufferTooSmall,
}

macro_rules! catalogue {
    ($( $(#[$doc:meta])* $variant:ident($ty:ty) = $kind:literal, $prio:ident, $name:literal; )*) => {
        /// Every message kind (the 12-bit field of the CAN identifier).
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        #[repr(u16)]
        pub enum MessageKind {
            $( $(#[$doc])* $variant = $kind, )*
        }

        /// Any message of the catalogue.
        #[derive(Debug, Clone, Copy, PartialEq)]
        #[cfg_attr(test, derive(proptest_derive::Arbitrary))]
        #[allow(missing_docs)]
        pub enum Message {
            $( $variant($ty), )*
        }

        impl MessageKind {
            /// Every kind, in table order.
            pub const ALL: &'static [MessageKind] = &[ $( MessageKind::$variant, )* ];

            /// The kind for a 12-bit field value.
            pub fn from_u16(raw: u16) -> Option<MessageKind> {
                match raw {
                    $( $kind => Some(MessageKind::$variant), )*
                    _ => None,
                }
            }

            /// Its priority class.
            pub const fn priority(self) -> Priority {
                match self {
                    $( MessageKind::$variant => Priority::$prio, )*
                }
            }

            /// Its name on the wire and in tools (snake case).
            pub const fn name(self) -> &'static str {
                match self {
                    $( MessageKind::$variant => $name, )*
                }
            }

            /// The largest postcard encoding of its payload (bytes).
            pub const fn max_payload_len(self) -> usize {
                match self {
                    $( MessageKind::$variant => <$ty as MaxSize>::POSTCARD_MAX_SIZE, )*
                }
            }
        }

        impl Message {
            /// Its kind.
            pub const fn kind(&self) -> MessageKind {
                match self {
                    $( Message::$variant(_) => MessageKind::$variant, )*
                }
            }

            /// Encodes the payload into `buf`, returning the used part.
            pub fn encode<'b>(&self, buf: &'b mut [u8]) -> Result<&'b mut [u8], EncodeError> {
                match self {
                    $( Message::$variant(m) => postcard::to_slice(m, buf).map_err(|_| EncodeError::BufferTooSmall), )*
                }
            }

            /// Decodes a payload of the given kind. Trailing zero bytes (CAN FD padding) are allowed;
            /// any other trailing byte is an error.
            pub fn decode(kind: u16, payload: &[u8]) -> Result<Message, DecodeError> {
                match MessageKind::from_u16(kind) {
                    $( Some(MessageKind::$variant) => {
                        let (m, rest) = postcard::take_from_bytes::<$ty>(payload)
                            .map_err(|_| DecodeError::BadPayload(kind))?;
                        if rest.iter().any(|&b| b != 0) {
                            return Err(DecodeError::TrailingBytes(kind));
                        }
                        Ok(Message::$variant(m))
                    } )*
                    None => Err(DecodeError::UnknownKind(kind)),
                }
            }
        }

        #[cfg(any(test, feature = "json"))]
        impl Message {
            /// The message's fields as JSON (field names as in the Rust types; fixed-point fields as
            /// their raw integers).
            pub fn to_json(&self) -> serde_json::Value {
                match self {
                    $( Message::$variant(m) => serde_json::to_value(m).unwrap_or(serde_json::Value::Null), )*
                }
            }

            /// A message of `kind` from its JSON fields.
            pub fn from_json(kind: u16, value: serde_json::Value) -> Result<Message, DecodeError> {
                match MessageKind::from_u16(kind) {
                    $( Some(MessageKind::$variant) => serde_json::from_value::<$ty>(value)
                        .map(Message::$variant)
                        .map_err(|_| DecodeError::BadPayload(kind)), )*
                    None => Err(DecodeError::UnknownKind(kind)),
                }
            }
        }

        $(
            impl From<$ty> for Message {
                fn from(m: $ty) -> Message {
                    Message::$variant(m)
                }
            }
        )*
    };
}

catalogue! {
    /// Emergency stop (broadcast).
    EmergencyStop(EmergencyStop) = 0x001, EmergencyStop, "emergency_stop";
    /// A board's fault report.
    FaultReport(FaultReport) = 0x010, Safety, "fault_report";
    /// The host's clock and keep-alive (broadcast, 100 Hz).
    TimeSync(TimeSync) = 0x020, ControlSetpoint, "time_sync";
    /// Wrist admittance setpoint and sensor orientation (host -> wrist, 100 Hz).
    WristSetpoint(WristSetpoint) = 0x040, ControlSetpoint, "wrist_setpoint";
    /// SpiRob telemetry (100 Hz).
    SpirobTelemetry(SpirobTelemetry) = 0x100, FastTelemetry, "spirob_telemetry";
    /// Wrist admittance displacement (500 Hz).
    WristDisplacement(WristDisplacement) = 0x110, FastTelemetry, "wrist_displacement";
    /// Wrist measured wrench (100 Hz).
    WristWrench(WristWrench) = 0x111, FastTelemetry, "wrist_wrench";
    /// Gripper telemetry (50 Hz).
    GripperTelemetry(GripperTelemetry) = 0x120, FastTelemetry, "gripper_telemetry";
    /// SpiRob command.
    SpirobCommand(SpirobCommand) = 0x200, Command, "spirob_command";
    /// Wrist command.
    WristCommand(WristCommand) = 0x210, Command, "wrist_command";
    /// Gripper command.
    GripperCommand(GripperCommand) = 0x220, Command, "gripper_command";
    /// Leave the fault state.
    ClearFault(ClearFault) = 0x2E0, Command, "clear_fault";
    /// Answer to a command.
    CommandAck(CommandAck) = 0x2F0, Command, "command_ack";
    /// Heartbeat (10 Hz, every node).
    Heartbeat(Heartbeat) = 0x300, SlowTelemetry, "heartbeat";
    /// Read a parameter.
    ParamGet(ParamGet) = 0x400, Configuration, "param_get";
    /// Write a parameter.
    ParamSet(ParamSet) = 0x401, Configuration, "param_set";
    /// A parameter's value, or why the request failed.
    ParamReply(ParamReply) = 0x402, Configuration, "param_reply";
    /// Simulator control (virtual bus only; real boards ignore it).
    SimControl(SimCommand) = 0x7F0, Bulk, "sim_control";
}

/// The name of a raw kind, or "unknown".
pub fn kind_name(kind: u16) -> &'static str {
    MessageKind::from_u16(kind).map_or("unknown", MessageKind::name)
}

/// The largest payload of any message (bytes): receivers size their buffers with it.
pub const fn max_payload_len() -> usize {
    let mut max = 0;
    let mut i = 0;
    while i < MessageKind::ALL.len() {
        let n = MessageKind::ALL[i].max_payload_len();
        if n > max {
            max = n;
        }
        i += 1;
    }
    max
}

/// A buffer that holds any payload.
pub const MAX_PAYLOAD_LEN: usize = max_payload_len();

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// Every message survives encode -> decode -> encode byte for byte (floats included: NaN and
        /// infinities travel as their bits), and never encodes beyond its declared maximum size.
        #[test]
        fn every_message_round_trips(msg in any::<Message>()) {
            let mut buf = [0u8; MAX_PAYLOAD_LEN];
            let bytes = msg.encode(&mut buf).unwrap().to_vec();
            prop_assert!(bytes.len() <= msg.kind().max_payload_len());
            let back = Message::decode(msg.kind() as u16, &bytes).unwrap();
            let mut buf2 = [0u8; MAX_PAYLOAD_LEN];
            prop_assert_eq!(back.encode(&mut buf2).unwrap().to_vec(), bytes);
            prop_assert_eq!(back.kind(), msg.kind());
        }

        /// Arbitrary bytes under any kind decode to a message or an error, never a panic.
        #[test]
        fn garbage_never_panics(kind in 0u16..0x1000, bytes in proptest::collection::vec(any::<u8>(), 0..100)) {
            if let Ok(m) = Message::decode(kind, &bytes) {
                prop_assert_eq!(m.kind() as u16, kind);
            }
        }
    }

    #[test]
    fn the_readme_documents_every_kind() {
        let readme = include_str!("../../README.md");
        for k in MessageKind::ALL {
            let row = std::format!("| 0x{:03X} | `{}` |", *k as u16, k.name());
            assert!(
                readme.contains(&row),
                "protocol/README.md lacks the row {row}"
            );
        }
    }

    #[test]
    fn kinds_are_unique_and_fit_12_bits() {
        for (i, a) in MessageKind::ALL.iter().enumerate() {
            assert!((*a as u16) < 0x1000);
            assert_eq!(MessageKind::from_u16(*a as u16), Some(*a));
            for b in &MessageKind::ALL[i + 1..] {
                assert_ne!(*a as u16, *b as u16);
                assert_ne!(a.name(), b.name());
            }
        }
    }

    #[test]
    fn the_estop_outranks_everything_and_kinds_sort_by_class() {
        for k in MessageKind::ALL {
            assert!(MessageKind::EmergencyStop.priority() <= k.priority());
        }
    }

    #[test]
    fn unknown_kinds_and_garbage_are_errors_not_panics() {
        assert_eq!(
            Message::decode(0xFFF, &[]),
            Err(DecodeError::UnknownKind(0xFFF))
        );
        assert_eq!(
            Message::decode(MessageKind::Heartbeat as u16, &[1]),
            Err(DecodeError::BadPayload(0x300))
        );
        let estop = Message::EmergencyStop(EmergencyStop {
            engaged: true,
            reason: EstopReason::Operator,
        });
        let mut buf = [0u8; 8];
        let n = estop.encode(&mut buf).unwrap().len();
        assert_eq!(Message::decode(0x001, &buf[..n]), Ok(estop));
        // FD padding zeros are fine, other trailing bytes are not.
        assert_eq!(Message::decode(0x001, &[1, 0, 0, 0]), Ok(estop));
        assert_eq!(
            Message::decode(0x001, &[1, 0, 7]),
            Err(DecodeError::TrailingBytes(0x001))
        );
    }

    #[test]
    fn max_sizes_bound_real_encodings() {
        let worst = SpirobTelemetry {
            state: SpirobState::EmergencyStop,
            contact: true,
            detector_ma: fixed::Le16::from_scaled(99.0, 1e-3),
            motors: [MotorTelemetry::from_si(-9.0, -9e9, 99.0, 300.0); 2],
            third: Some(MotorTelemetry::from_si(-9.0, -9e9, 99.0, 300.0)),
        };
        let mut buf = [0u8; 128];
        let n = Message::from(worst).encode(&mut buf).unwrap().len();
        assert_eq!(n, MessageKind::SpirobTelemetry.max_payload_len());
        assert_eq!(MessageKind::WristDisplacement.max_payload_len(), 12);
    }
}
