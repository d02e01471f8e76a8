//! The simulator side of the cell: the virtual CAN bus ([`vbus`]) that stands in for SocketCAN where
//! the kernel has none, and (as the stations come) the software boards that run the `cell-firmware`
//! logic against the physics of `cell-physics`.
#![deny(missing_docs)]

pub mod boards;
pub mod qemu;
pub mod scenario;
pub mod vbus;
