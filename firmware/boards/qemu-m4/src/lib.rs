//! The hardware of QEMU's `mps2-an386` (ARM MPS2 with the AN386 FPGA image: Cortex-M4F, 25 MHz
//! SYSCLK) that the images use, behind small traits:
//!
//! - [`uart`]: the CMSDK APB UARTs (UART0 at 0x4000_4000, UART1 at 0x4000_5000), as
//!   [`board_support::serial::Serial`] lines; QEMU connects them to TCP sockets (`-serial tcp:...`);
//! - [`clock`]: SysTick as the 1 kHz control tick, and as the instruction counter of the cost
//!   measurement under `-icount shift=0`.
//!
//! Every `unsafe` of the images is in this crate, each with its `// SAFETY:` reason.
#![no_std]
#![deny(missing_docs)]
#![deny(unsafe_op_in_unsafe_fn, clippy::undocumented_unsafe_blocks)]

pub mod clock;
pub mod uart;
