//! Splitting a payload into frames, in fixed memory: [`Splitter`] is an iterator over the borrowed payload
//! that yields one [`CanFrame`] at a time, computing the CRC once up front.

use super::{crc::CRC16_CCITT_FALSE, Mtu, TransferId, TAIL_EOT, TAIL_SOT, TAIL_TOGGLE};
use crate::frame::{fd_length_for, CanFrame, CanId, MAX_DATA_LEN};

/// Why a payload cannot be sent.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum TxError {
    /// Longer than the largest transfer (`MAX_TRANSFER_LEN`).
    PayloadTooLong(usize),
}

impl core::fmt::Display for TxError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            TxError::PayloadTooLong(n) => {
                write!(
                    f,
                    "payload of {n} bytes exceeds the {MAX_TRANSFER_LEN}-byte transfer limit"
                )
            }
        }
    }
}

/// The largest payload a transfer may carry (bytes). Receivers may accept less ([`super::rx`]).
pub const MAX_TRANSFER_LEN: usize = 4096;

/// An iterator over the frames of one transfer.
#[derive(Debug, Clone)]
pub struct Splitter<'a> {
    id: CanId,
    mtu: Mtu,
    tail_tid: u8,
    payload: &'a [u8],
    /// Zero bytes between payload and CRC (CAN FD only).
    padding: usize,
    /// CRC bytes, big-endian; `None` for a single-frame transfer.
    crc: Option<[u8; 2]>,
    /// Position in the virtual stream payload ‖ padding ‖ CRC.
    pos: usize,
    /// Stream length.
    total: usize,
    toggle: bool,
}

impl<'a> Splitter<'a> {
    /// Prepares the frames of `payload` sent under `id` with transfer id `tid`, cut for `mtu`.
    pub fn new(id: CanId, payload: &'a [u8], mtu: Mtu, tid: TransferId) -> Result<Self, TxError> {
        if payload.len() > MAX_TRANSFER_LEN {
            return Err(TxError::PayloadTooLong(payload.len()));
        }
        let per_frame = mtu.bytes() - 1;
        let (padding, crc) = if payload.len() <= per_frame {
            // Single frame: on FD, pad to the next DLC length (the tail byte stays last).
            let padding = match mtu {
                Mtu::Classic => 0,
                Mtu::Fd => {
                    fd_length_for(payload.len() + 1).unwrap_or(MAX_DATA_LEN) - 1 - payload.len()
                }
            };
            (padding, None)
        } else {
            let unpadded = payload.len() + 2;
            let frames = unpadded.div_ceil(per_frame);
            let last = unpadded - per_frame * (frames - 1);
            let padding = match mtu {
                Mtu::Classic => 0,
                Mtu::Fd => fd_length_for(last + 1).unwrap_or(MAX_DATA_LEN) - 1 - last,
            };
            let mut digest = CRC16_CCITT_FALSE.digest();
            digest.update(payload);
            for _ in 0..padding {
                digest.update(&[0]);
            }
            (padding, Some(digest.finalize().to_be_bytes()))
        };
        let total = payload.len() + padding + if crc.is_some() { 2 } else { 0 };
        Ok(Splitter {
            id,
            mtu,
            tail_tid: tid.get(),
            payload,
            padding,
            crc,
            pos: 0,
            total,
            toggle: true,
        })
    }

    /// How many frames the transfer takes.
    pub fn frame_count(&self) -> usize {
        self.total.div_ceil(self.mtu.bytes() - 1).max(1)
    }

    fn stream_byte(&self, p: usize) -> u8 {
        let n = self.payload.len();
        if p < n {
            self.payload[p]
        } else if p < n + self.padding {
            0
        } else {
            match self.crc {
                Some(crc) => crc[p - n - self.padding],
                None => 0,
            }
        }
    }
}

impl Iterator for Splitter<'_> {
    type Item = CanFrame;

    fn next(&mut self) -> Option<CanFrame> {
        let per_frame = self.mtu.bytes() - 1;
        let first = self.pos == 0;
        if !first && self.pos >= self.total {
            return None;
        }
        let take = (self.total - self.pos).min(per_frame);
        let mut buf = [0u8; MAX_DATA_LEN];
        for (i, slot) in buf.iter_mut().take(take).enumerate() {
            *slot = self.stream_byte(self.pos + i);
        }
        self.pos += take;
        let last = self.pos >= self.total;
        let mut tail = self.tail_tid;
        if first {
            tail |= TAIL_SOT;
        }
        if last {
            tail |= TAIL_EOT;
        }
        if self.toggle {
            tail |= TAIL_TOGGLE;
        }
        self.toggle = !self.toggle;
        buf[take] = tail;
        if last {
            // Past the end: mark exhausted even for an empty single-frame payload.
            self.pos = self.total.max(1);
            self.total = self.pos;
        }
        let frame = match self.mtu {
            Mtu::Classic => CanFrame::new(self.id, &buf[..take + 1]),
            Mtu::Fd => CanFrame::new_fd(self.id, &buf[..take + 1]),
        };
        // Lengths are valid by construction (take + 1 <= MTU, FD lengths padded to a DLC).
        frame.ok()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn id() -> CanId {
        CanId::Extended(0x1234567)
    }

    fn frames(payload: &[u8], mtu: Mtu, tid: u8) -> std::vec::Vec<CanFrame> {
        Splitter::new(id(), payload, mtu, TransferId::new(tid))
            .unwrap()
            .collect()
    }

    #[test]
    fn single_frame_has_tail_e0_and_no_crc() {
        let f = frames(&[1, 2, 3], Mtu::Classic, 5);
        assert_eq!(f.len(), 1);
        assert_eq!(f[0].data(), &[1, 2, 3, 0xE5]);
        let empty = frames(&[], Mtu::Classic, 31);
        assert_eq!(empty.len(), 1);
        assert_eq!(empty[0].data(), &[0xFF]);
        let seven = frames(&[9; 7], Mtu::Classic, 0);
        assert_eq!(seven.len(), 1);
        assert_eq!(seven[0].data().len(), 8);
    }

    #[test]
    fn multi_frame_classic_matches_the_cyphal_layout() {
        // 8 bytes of payload + 2 CRC = 10 stream bytes -> 7 + 3.
        let payload = [0u8, 1, 2, 3, 4, 5, 6, 7];
        let crc = crate::transfer::crc::crc16(&payload).to_be_bytes();
        let f = frames(&payload, Mtu::Classic, 3);
        assert_eq!(f.len(), 2);
        assert_eq!(f[0].data(), &[0, 1, 2, 3, 4, 5, 6, 0xA3]);
        assert_eq!(f[1].data(), &[7, crc[0], crc[1], 0x43]);
    }

    #[test]
    fn crc_may_split_across_the_last_two_frames() {
        // 13 bytes + 2 CRC = 15 -> 7 + 7 + 1: the CRC's low byte travels alone in the last frame.
        let payload: std::vec::Vec<u8> = (0..13).collect();
        let crc = crate::transfer::crc::crc16(&payload).to_be_bytes();
        let f = frames(&payload, Mtu::Classic, 0);
        assert_eq!(f.len(), 3);
        assert_eq!(f[1].data()[6], crc[0]);
        assert_eq!(f[2].data(), &[crc[1], 0x60]);
        // toggles 1, 0, 1
        let toggles: std::vec::Vec<bool> = f
            .iter()
            .map(|fr| fr.data()[fr.data().len() - 1] & TAIL_TOGGLE != 0)
            .collect();
        assert_eq!(toggles, [true, false, true]);
    }

    #[test]
    fn fd_pads_the_last_frame_to_a_dlc_length_before_the_crc() {
        // 70 bytes + 2 CRC = 72 -> 63 + 9; 9 + tail = 10 -> padded to 12: 2 zero bytes before the CRC.
        let payload = [0xAAu8; 70];
        let f = frames(&payload, Mtu::Fd, 1);
        assert_eq!(f.len(), 2);
        assert_eq!(f[0].data().len(), 64);
        assert_eq!(f[1].data().len(), 12);
        let mut covered = payload.to_vec();
        covered.extend_from_slice(&[0, 0]);
        let crc = crate::transfer::crc::crc16(&covered).to_be_bytes();
        assert_eq!(&f[1].data()[7..11], &[0, 0, crc[0], crc[1]]);
        // single FD frame: 10 bytes + tail = 11 -> 12
        let s = frames(&[1; 10], Mtu::Fd, 2);
        assert_eq!(s[0].data().len(), 12);
        assert_eq!(s[0].data()[11], 0xE2);
    }

    #[test]
    fn rejects_oversized_payloads() {
        let big = [0u8; MAX_TRANSFER_LEN + 1];
        assert_eq!(
            Splitter::new(id(), &big, Mtu::Classic, TransferId::new(0)).unwrap_err(),
            TxError::PayloadTooLong(MAX_TRANSFER_LEN + 1)
        );
    }
}
