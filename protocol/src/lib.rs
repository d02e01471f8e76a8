//! The cell bus wire, the one definition everybody uses: boards (`no_std`, no heap), the host and the
//! simulator.
//!
//! Layers, bottom up (as canadensis layers Cyphal):
//! - [`id`]: the 29-bit identifier (priority, message kind, destination, source) and validated parts;
//! - [`frame`]: CAN frames (classic and FD, 11- and 29-bit ids);
//! - [`msg`]: the message catalogue, postcard payloads;
//! - [`transfer`]: multi-frame transfers (tail byte, CRC-16/CCITT-FALSE), split and reassembly;
//! - [`node`]: sending and receiving whole messages (identifier + transfer ids + reassembly);
//! - [`gm6020`]: the DJI GM6020 codec for the motor bus (11-bit, its own protocol);
//! - [`busload`]: frame bit lengths with worst-case stuffing and the cell's nominal traffic;
//! - [`params`]: every board's parameters with their types, units and ranges;
//! - [`golden`]: the golden vectors (values whose bytes and frames are pinned in `golden/vectors.json`).
//!
//! The wire is documented in `protocol/README.md`.
#![cfg_attr(not(test), no_std)]
#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod busload;
pub mod frame;
#[doc(hidden)]
pub mod fuzzing;
pub mod gm6020;
pub mod golden;
pub mod id;
pub mod msg;
pub mod node;
pub mod params;
pub mod transfer;

/// The protocol version in every heartbeat. Bump it with any change to the message catalogue or to an
/// existing message's encoding (the golden vectors fail until you do and re-bless them).
pub const PROTOCOL_VERSION: u16 = 2;
