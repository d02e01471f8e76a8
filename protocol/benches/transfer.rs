//! `cargo bench -p cell-protocol`: split + CRC + reassembly time of the largest message, and the
//! nominal bus load of the cell.
//!
//! Time is the median over batches (the machines are shared; the median resists other load).

use cell_protocol::busload::{self, NOMINAL_CELL, NOMINAL_MOTOR_BUS};
use cell_protocol::frame::CanId;
use cell_protocol::msg::{Message, MessageKind, MAX_PAYLOAD_LEN};
use cell_protocol::node::{cell_id, DEFAULT_TRANSFER_TIMEOUT_US};
use cell_protocol::transfer::rx::Reassembler;
use cell_protocol::transfer::tx::Splitter;
use cell_protocol::transfer::{Mtu, TransferId};
use std::hint::black_box;
use std::time::Instant;

fn largest() -> Message {
    // The largest payload in the catalogue (by its declared worst-case size).
    let kind = *MessageKind::ALL
        .iter()
        .max_by_key(|k| k.max_payload_len())
        .unwrap();
    cell_protocol::golden::VECTORS
        .iter()
        .filter(|g| g.message.kind() == kind)
        .map(|g| g.message)
        .next()
        .expect("a golden vector of the largest kind")
}

fn median_ns(mut f: impl FnMut() -> usize, per_batch: usize, batches: usize) -> f64 {
    let mut samples = Vec::with_capacity(batches);
    for _ in 0..batches {
        let t = Instant::now();
        let mut sink = 0usize;
        for _ in 0..per_batch {
            sink = sink.wrapping_add(f());
        }
        black_box(sink);
        samples.push(t.elapsed().as_nanos() as f64 / per_batch as f64);
    }
    samples.sort_by(|a, b| a.total_cmp(b));
    samples[batches / 2]
}

fn main() {
    let msg = largest();
    let mut buf = [0u8; MAX_PAYLOAD_LEN];
    let len = msg.encode(&mut buf).unwrap().len();
    let payload = buf[..len].to_vec();
    let id = cell_id(
        msg.kind(),
        cell_protocol::id::Destination::Broadcast,
        cell_protocol::id::NodeId::HOST,
    );
    let can_id = CanId::Extended(id.to_raw());
    let frames = Splitter::new(can_id, &payload, Mtu::Classic, TransferId::new(0))
        .unwrap()
        .count();

    let mut tid = 0u8;
    let mut rx: Reassembler<4, MAX_PAYLOAD_LEN> = Reassembler::new(DEFAULT_TRANSFER_TIMEOUT_US);
    let mut now = 0u64;
    let ns = median_ns(
        || {
            tid = tid.wrapping_add(1);
            now += 1;
            let mut enc = [0u8; MAX_PAYLOAD_LEN];
            let n = black_box(&msg).encode(&mut enc).unwrap().len();
            let mut got = 0;
            for f in Splitter::new(can_id, &enc[..n], Mtu::Classic, TransferId::new(tid)).unwrap() {
                if let Ok(Some(t)) = rx.accept(&f, now) {
                    got = t.payload.len();
                }
            }
            let decoded = Message::decode(id.kind, &enc[..got]).unwrap();
            usize::from(decoded == msg)
        },
        2000,
        51,
    );
    assert_eq!(rx.stats().errors(), 0);
    let frame_time_ns = busload::transfer_bits(len) as f64 * 1000.0; // at 1 Mbit/s, 1 bit = 1000 ns
    println!(
        "largest message {} ({} bytes, {} classic frames): encode + split + CRC + reassembly + decode = {:.0} ns \
         per message ({:.2} % of its {:.0} µs on a 1 Mbit/s bus)",
        msg.kind().name(),
        len,
        frames,
        ns,
        100.0 * ns / frame_time_ns,
        frame_time_ns / 1000.0
    );

    println!("\nnominal cell bus traffic at 1 Mbit/s (worst-case payload sizes and bit stuffing):");
    println!(
        "{:<22} {:>7} {:>8} {:>8} {:>9} {:>7}",
        "message", "bytes", "rate Hz", "senders", "frames/s", "load %"
    );
    for t in NOMINAL_CELL {
        println!(
            "{:<22} {:>7} {:>8.0} {:>8} {:>9.0} {:>7.2}",
            t.name,
            t.payload_len,
            t.rate_hz,
            t.senders,
            t.frames_per_s(),
            100.0 * t.bits_per_s() / 1e6
        );
    }
    let load = busload::load(NOMINAL_CELL, 1e6);
    let best: f32 = NOMINAL_CELL
        .iter()
        .map(|t| t.bits_per_s_unstuffed())
        .sum::<f32>()
        / 1e6;
    println!(
        "cell bus load: {:.1} % worst case ({:.1} % without stuffing); budget 50 % -> ratio {:.2}",
        100.0 * load,
        100.0 * best,
        load / 0.5
    );
    println!(
        "motor bus load (3 x GM6020 feedback + 1 command frame, 1 kHz): {:.1} %",
        100.0 * busload::load(NOMINAL_MOTOR_BUS, 1e6)
    );
}
