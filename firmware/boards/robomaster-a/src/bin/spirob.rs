//! The SpiRob controller on the RoboMaster Development Board Type A: the `cell-firmware` controller
//! (calibration, contact detection, grasp) in the same board loop as the QEMU image, over bxCAN: CAN1
//! to the two GM6020s (ids 1 and 2, feedback 0x205/0x206, commands 0x1FE), CAN2 to the cell bus as
//! node 10 (heartbeats at 10 Hz, parameters, emergency stop). Clocks, pins, watchdog and LEDs:
//! `board-stm32f4`.
#![no_std]
#![no_main]

use board_stm32f4::pins::ROBOMASTER_A;
use board_stm32f4::{run, BoardSetup, Buses};
use board_support::config;
use cell_firmware::spirob::SpirobController;
use cortex_m_rt::entry;

#[entry]
fn main() -> ! {
    let spirob = config::spirob();
    run(
        SpirobController::new(spirob),
        BoardSetup {
            pins: ROBOMASTER_A,
            node: spirob.node,
            buses: Buses::MotorsAndCell,
        },
    )
}

/// No panic is reachable by design (the crates deny unwrap/expect/indexing); if one ever is, the core
/// resets at once rather than driving the motors with a stale command.
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    cortex_m::peripheral::SCB::sys_reset()
}
