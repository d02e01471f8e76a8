//! The gripper board's image: `cell-firmware`'s gripper logic (homing, width and force-limited
//! closing, grasp detection, faults; its cell-bus node with heartbeats, parameters, emergency stop and
//! host liveness) on a board with the RoboMaster Development Board Type A layout (`board-stm32f4`:
//! 180 MHz from the 12 MHz HSE, IWDG, LEDs): CAN1 to the jaw's GM6020 (id 1), CAN2 to the cell bus.
#![no_std]
#![no_main]

use board_stm32f4::pins::ROBOMASTER_A;
use board_stm32f4::{run, BoardSetup, Buses};
use board_support::config;
use cell_firmware::gripper::GripperBoard;
use cortex_m_rt::entry;

#[entry]
fn main() -> ! {
    let gripper = config::gripper();
    run(
        GripperBoard::new(gripper),
        BoardSetup {
            pins: ROBOMASTER_A,
            node: gripper.node,
            buses: Buses::MotorsAndCell,
        },
    )
}

/// No panic is reachable by design; if one ever is, the core resets.
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    cortex_m::peripheral::SCB::sys_reset()
}
