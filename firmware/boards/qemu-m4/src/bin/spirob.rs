//! The SpiRob controller on the emulated Cortex-M4F: the same `cell-firmware` controller and board
//! loop as the RoboMaster board A image, with its two CAN controllers replaced by SLCAN over two
//! CMSDK UARTs: UART0 is the motor bus (the GM6020s, standard frames), UART1 the cell bus (29-bit
//! frames). The simulator's bridge (`hil_sim/sim/src/qemu`) is the CAN adapter at the other end of each.
//!
//! SysTick's pending bit is the 1 kHz tick. The core sleeps in WFI with PRIMASK set (no handler ever
//! runs): a received byte or the tick wakes it, and the loop polls. Each tick's cost (the control step
//! and the SLCAN encoding of what it sends) is measured in SysTick counts, converted to instructions
//! with the boot-time calibration, and printed once a second over semihosting as a `tick-cost:` line.
#![no_std]
#![no_main]

use board_qemu_m4::clock;
use board_qemu_m4::uart::{CmsdkUart, Port};
use board_support::board::Board;
use board_support::config;
use board_support::cost::{counts_to_insn, TickCost};
use board_support::serial::SlcanPort;
use cell_firmware::spirob::SpirobController;
use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hprintln};

/// Nominal line rate (QEMU does not pace its UARTs; a real link would need at least ~500 kbaud for
/// the two 1 kHz feedback frames).
const BAUD: u32 = 921_600;

#[entry]
fn main() -> ! {
    cortex_m::interrupt::disable();
    let Some(mut cp) = cortex_m::Peripherals::take() else {
        fail("core peripherals already taken")
    };
    let motor_uart = CmsdkUart::new(Port::Uart0, BAUD);
    let cell_uart = CmsdkUart::new(Port::Uart1, BAUD);
    clock::start(&mut cp.SYST);
    let (calib_insn, calib_counts) = clock::calibrate();
    hprintln!(
        "spirob: node {} on mps2-an386; motor bus SLCAN on UART0, cell bus on UART1; calibration {} insn in {} SysTick counts",
        config::SPIROB_NODE,
        calib_insn,
        calib_counts
    );

    let mut board = Board::new(SpirobController::new(config::spirob()));
    let mut motor: SlcanPort<CmsdkUart, 256> = SlcanPort::new(motor_uart);
    let mut cell: SlcanPort<CmsdkUart, 2048> = SlcanPort::new(cell_uart);
    let mut cost = TickCost::default();
    let mut now_us: u64 = 0;
    loop {
        motor.serial().clear_rx_wake();
        cell.serial().clear_rx_wake();
        board.receive(&mut motor, &mut cell, now_us);
        if clock::take_tick() {
            let start = clock::now_counts();
            board.tick(now_us);
            board.flush(&mut motor, &mut cell);
            let counts = clock::elapsed_counts(start, clock::now_counts());
            cost.record(counts_to_insn(counts, calib_insn, calib_counts));
            now_us += 1000;
            if board.ticks() % 1000 == 0 {
                report(&cost);
            }
        }
        board.flush(&mut motor, &mut cell);
        motor.pump();
        cell.pump();
        let idle = !(motor.serial().rx_waiting()
            || cell.serial().rx_waiting()
            || cortex_m::peripheral::SCB::is_pendst_pending());
        if idle {
            // A byte or the tick arriving after the look above is pending, so WFI returns at once.
            cortex_m::asm::wfi();
        }
    }
}

fn report(cost: &TickCost) {
    let mut line = heapless::String::<96>::new();
    if cost.write_line(&mut line).is_ok() {
        hprintln!("{}", line.as_str());
    }
}

fn fail(why: &str) -> ! {
    hprintln!("spirob: {}", why);
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::wfi();
    }
}

#[panic_handler]
fn panic(info: &core::panic::PanicInfo) -> ! {
    hprintln!("spirob: panic: {}", info);
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::wfi();
    }
}
