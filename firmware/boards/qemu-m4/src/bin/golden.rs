//! The golden vectors on the Cortex-M4F: every value of `cell_protocol::golden::VECTORS` is encoded,
//! split into frames and compared with the bytes and frames of protocol/golden/vectors.json (baked in by
//! build.rs); the file's payloads are decoded and compared with the values; the file's frames are
//! reassembled. Pass / fail goes out through semihosting, with the exit code.
#![no_std]
#![no_main]

use cell_protocol::frame::{CanFrame, CanId};
use cell_protocol::golden::VECTORS;
use cell_protocol::msg::{Message, MAX_PAYLOAD_LEN};
use cell_protocol::node::{cell_id, DEFAULT_TRANSFER_TIMEOUT_US};
use cell_protocol::transfer::rx::Reassembler;
use cell_protocol::transfer::tx::Splitter;
use cell_protocol::transfer::Mtu;
use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hprintln};

// The generated table's type is spelled out in full (build.rs writes it).
#[allow(clippy::type_complexity)]
mod expected {
    include!(concat!(env!("OUT_DIR"), "/golden_expected.rs"));
}
use expected::EXPECTED;

fn check(i: usize) -> Result<(), &'static str> {
    let g = VECTORS.get(i).ok_or("fewer values than file vectors")?;
    let (name, payload, frames) = EXPECTED[i];
    if name != g.name {
        return Err("vector order differs");
    }
    // value -> bytes
    let mut buf = [0u8; MAX_PAYLOAD_LEN];
    let n = g
        .message
        .encode(&mut buf)
        .map_err(|_| "encode failed")?
        .len();
    if &buf[..n] != payload {
        return Err("payload differs");
    }
    // bytes -> value
    let decoded = Message::decode(g.message.kind() as u16, payload).map_err(|_| "decode failed")?;
    if decoded != g.message {
        return Err("decoded value differs");
    }
    // bytes -> frames
    let id = cell_id(g.message.kind(), g.destination_id(), g.source_id());
    let splitter = Splitter::new(CanId::Extended(id.to_raw()), payload, Mtu::Classic, g.tid())
        .map_err(|_| "split failed")?;
    let mut count = 0;
    for (f, (want_id, want_data)) in splitter.zip(frames.iter()) {
        if f.id() != CanId::Extended(*want_id) || f.data() != *want_data {
            return Err("frame differs");
        }
        count += 1;
    }
    if count != frames.len() {
        return Err("frame count differs");
    }
    // frames -> bytes
    let mut rx: Reassembler<1, MAX_PAYLOAD_LEN> = Reassembler::new(DEFAULT_TRANSFER_TIMEOUT_US);
    let mut done = false;
    for (t, (fid, data)) in frames.iter().enumerate() {
        let frame = CanFrame::new(CanId::Extended(*fid), data).map_err(|_| "bad frame in file")?;
        if let Some(tr) = rx
            .accept(&frame, t as u64)
            .map_err(|_| "reassembly error")?
        {
            if tr.payload != payload {
                return Err("reassembled payload differs");
            }
            done = true;
        }
    }
    if done {
        Ok(())
    } else {
        Err("transfer did not complete")
    }
}

#[entry]
fn main() -> ! {
    let mut failed = 0;
    if EXPECTED.len() != VECTORS.len() {
        hprintln!(
            "golden: file has {} vectors, firmware {}",
            EXPECTED.len(),
            VECTORS.len()
        );
        failed += 1;
    }
    for (i, expected) in EXPECTED.iter().enumerate() {
        match check(i) {
            Ok(()) => hprintln!("golden: ok   {}", expected.0),
            Err(why) => {
                hprintln!("golden: FAIL {}: {}", expected.0, why);
                failed += 1;
            }
        }
    }
    hprintln!(
        "golden: {} of {} vectors pass on the Cortex-M4F",
        EXPECTED.len() - failed.min(EXPECTED.len()),
        EXPECTED.len()
    );
    debug::exit(if failed == 0 {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    loop {
        cortex_m::asm::wfi();
    }
}

#[panic_handler]
fn panic(info: &core::panic::PanicInfo) -> ! {
    hprintln!("golden: panic: {}", info);
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::wfi();
    }
}
