//! Golden vectors: one or more values of every message, whose payload bytes and CAN frames are pinned
//! in `protocol/golden/vectors.json`. The Rust tests (here), the Python tests (`tests/python`) and the
//! QEMU image (`firmware/boards/qemu-m4`) all check them, in both directions. A changed byte is a visible
//! diff and needs a protocol version bump; re-bless on purpose with
//! `BLESS_GOLDEN=1 cargo test -p cell-protocol golden`.

use crate::id::{Destination, NodeId};
use crate::msg::fixed::Le16;
use crate::msg::*;
use crate::transfer::TransferId;

/// A value and where it travels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Golden {
    /// Unique name.
    pub name: &'static str,
    /// Sending node.
    pub source: u8,
    /// Destination node, or 127 for broadcast.
    pub destination: u8,
    /// Transfer id of the transfer.
    pub transfer_id: u8,
    /// The value.
    pub message: Message,
}

impl Golden {
    /// The sending node (vectors only use valid ids).
    pub fn source_id(&self) -> NodeId {
        NodeId::new(self.source).unwrap_or(NodeId::HOST)
    }

    /// The destination.
    pub fn destination_id(&self) -> Destination {
        match NodeId::new(self.destination) {
            Ok(n) => Destination::Node(n),
            Err(_) => Destination::Broadcast,
        }
    }

    /// The transfer id.
    pub fn tid(&self) -> TransferId {
        TransferId::new(self.transfer_id)
    }
}

const fn le3(a: i16, b: i16, c: i16) -> [Le16; 3] {
    [Le16(a), Le16(b), Le16(c)]
}

const MOTOR_L: MotorTelemetry = MotorTelemetry {
    cable_100um: Le16(-120),
    speed_rpm: Le16(-31),
    current_ma: Le16(412),
    temperature_c: 38,
};

const MOTOR_R: MotorTelemetry = MotorTelemetry {
    cable_100um: Le16(2533),
    speed_rpm: Le16(32),
    current_ma: Le16(-1870),
    temperature_c: 41,
};

/// The vectors.
pub const VECTORS: &[Golden] = &[
    Golden {
        name: "heartbeat_spirob",
        source: 10,
        destination: 127,
        transfer_id: 7,
        message: Message::Heartbeat(Heartbeat {
            node: 10,
            board: BoardKind::SpirobController,
            state: BoardState::Active,
            uptime_ms: 123_456,
            protocol_version: crate::PROTOCOL_VERSION,
            firmware: FirmwareVersion {
                major: 0,
                minor: 1,
                patch: 0,
            },
            errors: ErrorCounters {
                can_tx_errors: 0,
                can_rx_errors: 3,
                bus_off: 0,
                transfer_errors: 300,
                decode_errors: 1,
                faults: 2,
            },
        }),
    },
    Golden {
        name: "emergency_stop",
        source: 1,
        destination: 127,
        transfer_id: 0,
        message: Message::EmergencyStop(EmergencyStop {
            engaged: true,
            reason: EstopReason::Operator,
        }),
    },
    Golden {
        name: "time_sync",
        source: 1,
        destination: 127,
        transfer_id: 31,
        message: Message::TimeSync(TimeSync {
            host_time_us: 4_000_000_000,
        }),
    },
    Golden {
        name: "param_set_reach_speed",
        source: 1,
        destination: 10,
        transfer_id: 2,
        message: Message::ParamSet(ParamSet {
            id: 0x0100,
            value: ParamValue::F32(0.05),
        }),
    },
    Golden {
        name: "param_get",
        source: 1,
        destination: 10,
        transfer_id: 3,
        message: Message::ParamGet(ParamGet { id: 0x0105 }),
    },
    Golden {
        name: "param_reply_out_of_range",
        source: 10,
        destination: 1,
        transfer_id: 2,
        message: Message::ParamReply(ParamReply {
            id: 0x0100,
            result: Err(ParamError::OutOfRange),
        }),
    },
    Golden {
        name: "param_reply_value",
        source: 10,
        destination: 1,
        transfer_id: 3,
        message: Message::ParamReply(ParamReply {
            id: 0x0106,
            result: Ok(ParamValue::U32(4)),
        }),
    },
    Golden {
        name: "fault_over_temperature",
        source: 10,
        destination: 127,
        transfer_id: 9,
        message: Message::FaultReport(FaultReport {
            code: FaultCode::OverTemperature,
            index: 1,
            value: 83,
            state: BoardState::Fault,
        }),
    },
    Golden {
        name: "command_ack_rejected",
        source: 10,
        destination: 1,
        transfer_id: 4,
        message: Message::CommandAck(CommandAck {
            kind: MessageKind::SpirobCommand as u16,
            transfer_id: 4,
            result: Err(Rejection::NotCalibrated),
        }),
    },
    Golden {
        name: "clear_fault",
        source: 1,
        destination: 10,
        transfer_id: 0,
        message: Message::ClearFault(ClearFault { reserved: 0 }),
    },
    Golden {
        name: "spirob_auto_grasp",
        source: 1,
        destination: 10,
        transfer_id: 4,
        message: Message::SpirobCommand(SpirobCommand::AutoGrasp),
    },
    Golden {
        name: "spirob_set_speeds",
        source: 1,
        destination: 10,
        transfer_id: 5,
        message: Message::SpirobCommand(SpirobCommand::SetSpeeds {
            reach_speed_m_s: 0.05,
            grasp_speed_m_s: 0.02,
            wrap_ramp_nm_s: 0.5,
        }),
    },
    Golden {
        name: "spirob_telemetry_wrapping",
        source: 10,
        destination: 127,
        transfer_id: 17,
        message: Message::SpirobTelemetry(SpirobTelemetry {
            state: SpirobState::Wrapping,
            contact: true,
            detector_ma: Le16(156),
            motors: [MOTOR_L, MOTOR_R],
            third: None,
        }),
    },
    Golden {
        name: "wrist_set_gains_paper",
        source: 1,
        destination: 20,
        transfer_id: 1,
        message: Message::WristCommand(WristCommand::SetAdmittanceGains(AdmittanceGains {
            mass: [2000.0, 2000.0, 2000.0, 50.0, 50.0, 50.0],
            damping: [1600.0, 1600.0, 1600.0, 40.0, 40.0, 40.0],
            stiffness: [20.0, 20.0, 20.0, 5.0, 5.0, 5.0],
        })),
    },
    Golden {
        name: "wrist_tare",
        source: 1,
        destination: 20,
        transfer_id: 0,
        message: Message::WristCommand(WristCommand::Tare),
    },
    Golden {
        name: "wrist_setpoint_scraping",
        source: 1,
        destination: 20,
        transfer_id: 12,
        message: Message::WristSetpoint(WristSetpoint {
            force_cn: le3(0, 0, -2000),
            torque_mnm: le3(0, 0, 0),
            orientation_world_sensor: [Le16(32767), Le16(0), Le16(0), Le16(0)],
        }),
    },
    Golden {
        name: "wrist_wrench",
        source: 20,
        destination: 127,
        transfer_id: 5,
        message: Message::WristWrench(WristWrench {
            force_cn: le3(12, -40, -1987),
            torque_mnm: le3(150, -3, 0),
        }),
    },
    Golden {
        name: "wrist_displacement",
        source: 20,
        destination: 127,
        transfer_id: 30,
        message: Message::WristDisplacement(WristDisplacement {
            translation_100um: le3(0, -5, 312),
            rotation_100urad: le3(1, 0, -2),
        }),
    },
    Golden {
        name: "gripper_close_until_force",
        source: 1,
        destination: 30,
        transfer_id: 6,
        message: Message::GripperCommand(GripperCommand::CloseUntilForce { force_mn: 15_000 }),
    },
    Golden {
        name: "gripper_telemetry_holding",
        source: 30,
        destination: 127,
        transfer_id: 11,
        message: Message::GripperTelemetry(GripperTelemetry {
            state: GripperState::Holding,
            width_10um: Le16(2150),
            current_ma: Le16(905),
            grasped: true,
        }),
    },
    Golden {
        name: "sim_place_object",
        source: 1,
        destination: 10,
        transfer_id: 0,
        message: Message::SimControl(SimCommand::PlaceObject {
            diameter_um: 30_000,
            mass_mg: 100_000,
            fixed: true,
        }),
    },
];

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::{CanFrame, CanId};
    use crate::node::{cell_id, Receiver, Sender, DEFAULT_TRANSFER_TIMEOUT_US};
    use crate::transfer::rx::Reassembler;
    use crate::transfer::tx::Splitter;
    use crate::transfer::Mtu;
    use serde_json::{json, Value};

    const FILE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/golden/vectors.json");

    fn frames_of(g: &Golden, payload: &[u8]) -> Vec<CanFrame> {
        let id = cell_id(g.message.kind(), g.destination_id(), g.source_id());
        Splitter::new(CanId::Extended(id.to_raw()), payload, Mtu::Classic, g.tid())
            .unwrap()
            .collect()
    }

    fn render(g: &Golden) -> Value {
        let mut buf = [0u8; MAX_PAYLOAD_LEN];
        let payload = g.message.encode(&mut buf).unwrap().to_vec();
        let frames: Vec<Value> = frames_of(g, &payload)
            .iter()
            .map(|f| json!({"id": format!("{:08X}", f.id().raw()), "data": hex::encode_upper(f.data())}))
            .collect();
        json!({
            "name": g.name,
            "kind": g.message.kind() as u16,
            "kind_name": g.message.kind().name(),
            "source": g.source,
            "destination": g.destination,
            "transfer_id": g.transfer_id,
            "value": g.message.to_json(),
            "payload": hex::encode_upper(&payload),
            "frames": frames,
        })
    }

    fn render_all() -> Value {
        json!({
            "protocol_version": crate::PROTOCOL_VERSION,
            "about": "Golden vectors of the cell bus: value -> postcard payload -> classic CAN frames \
                      (29-bit id, tail byte, CRC-16/CCITT-FALSE). Generated by the cell-protocol tests; \
                      re-bless with BLESS_GOLDEN=1 cargo test -p cell-protocol golden.",
            "vectors": VECTORS.iter().map(render).collect::<Vec<_>>(),
        })
    }

    fn load() -> Value {
        let text =
            std::fs::read_to_string(FILE).expect("golden/vectors.json (bless it: see module doc)");
        serde_json::from_str(&text).expect("golden/vectors.json is JSON")
    }

    #[test]
    fn golden_file_is_current() {
        let want = render_all();
        if std::env::var_os("BLESS_GOLDEN").is_some() {
            std::fs::create_dir_all(std::path::Path::new(FILE).parent().unwrap()).unwrap();
            std::fs::write(FILE, serde_json::to_string_pretty(&want).unwrap() + "\n").unwrap();
        }
        assert_eq!(
            load(),
            want,
            "golden vectors changed: bump PROTOCOL_VERSION and re-bless"
        );
    }

    #[test]
    fn golden_file_decodes_to_the_values() {
        // The other direction: from the file's bytes and frames back to the values.
        let file = load();
        let vectors = file["vectors"].as_array().unwrap();
        assert_eq!(vectors.len(), VECTORS.len());
        for (v, g) in vectors.iter().zip(VECTORS) {
            assert_eq!(v["name"], g.name);
            let kind = v["kind"].as_u64().unwrap() as u16;
            let payload = hex::decode(v["payload"].as_str().unwrap()).unwrap();
            assert_eq!(
                Message::decode(kind, &payload).unwrap(),
                g.message,
                "{}",
                g.name
            );
            assert_eq!(
                Message::from_json(kind, v["value"].clone()).unwrap(),
                g.message,
                "{}",
                g.name
            );
            // Frames -> reassembly -> the same payload and the same value.
            let mut rx: Reassembler<2, MAX_PAYLOAD_LEN> =
                Reassembler::new(DEFAULT_TRANSFER_TIMEOUT_US);
            let mut rx_msg: Receiver<2> = Receiver::new(None, DEFAULT_TRANSFER_TIMEOUT_US);
            let frames = v["frames"].as_array().unwrap();
            let mut out = None;
            let mut out_msg = None;
            for (i, f) in frames.iter().enumerate() {
                let id = u32::from_str_radix(f["id"].as_str().unwrap(), 16).unwrap();
                let data = hex::decode(f["data"].as_str().unwrap()).unwrap();
                let frame = CanFrame::new(CanId::Extended(id), &data).unwrap();
                let t = rx.accept(&frame, i as u64).unwrap();
                if let Some(t) = t {
                    out = Some(t.payload.to_vec());
                }
                out_msg = rx_msg.accept(&frame, i as u64).unwrap().or(out_msg);
            }
            assert_eq!(out.unwrap(), payload, "{}", g.name);
            assert_eq!(out_msg.unwrap().message, g.message);
        }
    }

    #[test]
    fn sender_reproduces_golden_frames() {
        for g in VECTORS {
            let mut tx = Sender::new(g.source_id(), Mtu::Classic);
            for _ in 0..g.transfer_id {
                let mut buf = [0u8; MAX_PAYLOAD_LEN];
                let _ = tx
                    .send(&g.message, g.destination_id(), &mut buf)
                    .unwrap()
                    .count();
            }
            let mut buf = [0u8; MAX_PAYLOAD_LEN];
            let via_sender: Vec<_> = tx
                .send(&g.message, g.destination_id(), &mut buf)
                .unwrap()
                .collect();
            let mut buf2 = [0u8; MAX_PAYLOAD_LEN];
            let payload = g.message.encode(&mut buf2).unwrap().to_vec();
            assert_eq!(via_sender, frames_of(g, &payload), "{}", g.name);
        }
    }

    #[test]
    fn every_kind_has_a_golden_vector() {
        for k in MessageKind::ALL {
            assert!(
                VECTORS.iter().any(|g| g.message.kind() == *k),
                "no golden vector for {}",
                k.name()
            );
        }
    }
}
