//! The identities the images are built with. A board's node id is a build-time constant: change it
//! here (and in the host's station configuration) before flashing a second board of the same kind.

use cell_firmware::gripper::GripperConfig;
use cell_firmware::spirob::SpirobConfig;
use cell_protocol::gm6020::MotorId;
use cell_protocol::id::NodeId;

/// The SpiRob controller's node id (the host's `cell spirob` default, the simulator's default).
pub const SPIROB_NODE: u8 = 10;
/// The wrist F/T board's node id.
pub const WRIST_NODE: u8 = 20;
/// The gripper board's node id.
pub const GRIPPER_NODE: u8 = 30;

/// A node id from one of the constants above (all valid; the host id if one ever was not).
pub const fn node(raw: u8) -> NodeId {
    match NodeId::new(raw) {
        Ok(n) => n,
        Err(_) => NodeId::HOST,
    }
}

/// The SpiRob station: left cable on GM6020 id 1, right cable on id 2 (both in the 0x1FE command
/// frame), the same as the software board's.
pub const fn spirob() -> SpirobConfig {
    SpirobConfig {
        node: node(SPIROB_NODE),
        host: NodeId::HOST,
        left: MotorId::ONE,
        right: MotorId::TWO,
    }
}

/// The gripper board: its jaw motor on GM6020 id 1 (the 0x1FE command frame), the same as the software
/// board's.
pub const fn gripper() -> GripperConfig {
    GripperConfig {
        node: node(GRIPPER_NODE),
        host: NodeId::HOST,
        motor: MotorId::ONE,
    }
}
