//! Fuzz harnesses, shared by the cargo-fuzz targets (`protocol/fuzz`) and the bounded fuzz smoke test
//! that the test command runs where cargo-fuzz is not available.

use crate::frame::{CanFrame, CanId};
use crate::msg::Message;
use crate::node::{Receiver, DEFAULT_TRANSFER_TIMEOUT_US};

/// Interprets `data` as a stream of frames — per frame: 4 bytes of identifier (big-endian, the top bit
/// selects a standard id), 1 byte of flags (bit 7 FD, low 7 bits the length), a time step byte (ms),
/// then the data — and feeds them to a receiver. Every decoded message is re-encoded and decoded again,
/// and must be equal byte for byte. Panics only on a real bug.
pub fn frames(data: &[u8]) {
    let mut rx: Receiver<4> = Receiver::new(None, DEFAULT_TRANSFER_TIMEOUT_US);
    let mut now_us = 0u64;
    let mut rest = data;
    while rest.len() >= 6 {
        let raw = u32::from_be_bytes([rest[0], rest[1], rest[2], rest[3]]);
        let flags = rest[4];
        now_us += u64::from(rest[5]) * 1000;
        rest = &rest[6..];
        let len = usize::from(flags & 0x7F).min(rest.len());
        let (payload, tail) = rest.split_at(len);
        rest = tail;
        let id = if raw & 0x8000_0000 != 0 {
            CanId::standard((raw & 0x7FF) as u16)
        } else {
            CanId::extended(raw & 0x1FFF_FFFF)
        };
        let Ok(id) = id else { continue };
        let frame = if flags & 0x80 != 0 {
            CanFrame::new_fd(id, payload)
        } else {
            CanFrame::new(id, payload)
        };
        let Ok(frame) = frame else { continue };
        if let Ok(Some(got)) = rx.accept(&frame, now_us) {
            payload_round_trip(got.id.kind, &got.message);
        }
    }
    rx.expire(now_us + 10 * DEFAULT_TRANSFER_TIMEOUT_US);
}

/// Decodes `data` (first two bytes: the kind) and checks the round trip of whatever decodes.
pub fn payload(data: &[u8]) {
    if data.len() < 2 {
        return;
    }
    let kind = u16::from_be_bytes([data[0], data[1]]) & 0x0FFF;
    if let Ok(m) = Message::decode(kind, &data[2..]) {
        payload_round_trip(kind, &m);
    }
}

fn payload_round_trip(kind: u16, m: &Message) {
    let mut buf = [0u8; crate::msg::MAX_PAYLOAD_LEN];
    let Ok(bytes) = m.encode(&mut buf) else {
        panic!("a decoded {kind:#x} message does not re-encode");
    };
    let n = bytes.len();
    assert!(
        n <= m.kind().max_payload_len(),
        "encoding beyond the declared maximum size"
    );
    let again = Message::decode(kind, &buf[..n]).expect("re-encoded message decodes");
    let mut buf2 = [0u8; crate::msg::MAX_PAYLOAD_LEN];
    let Ok(bytes2) = again.encode(&mut buf2) else {
        panic!("round trip broke the encoding");
    };
    assert_eq!(bytes2, &buf[..n]);
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]
        /// The fuzz harnesses on random inputs: a bounded fuzz smoke that runs in every test run.
        #[test]
        fn fuzz_smoke(data in proptest::collection::vec(any::<u8>(), 0..400)) {
            super::frames(&data);
            super::payload(&data);
        }
    }
}
