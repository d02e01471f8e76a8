//! The wrist F/T board's image: the cell-bus node only (heartbeats at 10 Hz, the parameter service,
//! emergency stop, host liveness: `cell-firmware`'s `NodeCore`), on CAN2 of a board with the RoboMaster
//! Development Board Type A layout (`board-stm32f4`: 180 MHz from the 12 MHz HSE, IWDG, LEDs).
//!
//! Not yet the wrist F/T logic: `cell-firmware`'s `wrist::WristBoard` reads the six strain-gauge
//! channels through its `GaugeAdc` trait, and no converter (part, bus, pins) is specified for this
//! board, so there is nothing to drive it with; until there is, commands for it get no acknowledgement.
//! CAN1 is not started (no motor bus on this board).
#![no_std]
#![no_main]

use board_stm32f4::pins::ROBOMASTER_A;
use board_stm32f4::{run, BoardSetup, Buses};
use board_support::board::NodeOnly;
use board_support::config;
use cell_firmware::node::NodeConfig;
use cell_protocol::id::NodeId;
use cell_protocol::msg::BoardKind;
use cortex_m_rt::entry;

#[entry]
fn main() -> ! {
    let node = config::node(config::WRIST_NODE);
    run(
        NodeOnly::new(NodeConfig {
            node,
            host: NodeId::HOST,
            board: BoardKind::WristFt,
        }),
        BoardSetup {
            pins: ROBOMASTER_A,
            node,
            buses: Buses::CellOnly,
        },
    )
}

/// No panic is reachable by design; if one ever is, the core resets.
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    cortex_m::peripheral::SCB::sys_reset()
}
