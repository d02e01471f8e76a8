//! Reassembly of transfers in fixed memory: `SLOTS` sessions of `CAP` bytes each, one session per
//! (source node, message kind), with a timeout, and a counted, named error for every way a transfer can
//! go wrong.
//!
//! Rules (Cyphal/CAN, with the project's choices where Cyphal leaves room):
//! - A frame without a tail byte is [`RxError::EmptyFrame`].
//! - A start frame opens a session; if one was open with another transfer id, that one is
//!   [`RxError::Truncated`] (its end never came). A start frame whose transfer id equals the last completed
//!   one of that session within the timeout is [`RxError::DuplicateTransfer`] and is dropped.
//! - A continuation frame with no open session, another transfer id, or the wrong toggle is
//!   [`RxError::OutOfOrder`] (the open transfer is dropped) — except an exact repeat of the previous
//!   frame, which is [`RxError::DuplicateFrame`] and leaves the transfer intact.
//! - A transfer that outgrows `CAP` is [`RxError::OverLong`]; a non-last frame shorter than the MTU, or a
//!   single frame whose toggle is 0, is [`RxError::Malformed`]; a CRC that does not match is
//!   [`RxError::CrcMismatch`]; a session older than the timeout is [`RxError::Truncated`] on the next
//!   frame or on [`Reassembler::expire`].

use super::{crc::CRC16_CCITT_FALSE, TransferId, TAIL_EOT, TAIL_SOT, TAIL_TID_MASK, TAIL_TOGGLE};
use crate::frame::{CanFrame, CanId, MAX_DATA_LEN};
use crate::id::{CellId, CellIdError};

/// What went wrong with a frame or a transfer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum RxError {
    /// The frame has no data, so no tail byte.
    EmptyFrame,
    /// A standard (11-bit) frame on the cell bus, or an extended id that is not a cell bus id.
    BadId(Option<CellIdError>),
    /// A continuation frame that does not follow the open transfer (missing start, wrong transfer id,
    /// wrong toggle).
    OutOfOrder,
    /// An exact repeat of the previous frame (dropped; the transfer goes on).
    DuplicateFrame,
    /// A start frame repeating the last completed transfer (dropped).
    DuplicateTransfer,
    /// A transfer that never ended: superseded by a new start, or timed out.
    Truncated,
    /// A transfer longer than the receiver's buffer.
    OverLong,
    /// Frame-level nonsense: a short non-last frame, a single frame with toggle 0, a multi-frame
    /// transfer too short to hold its CRC.
    Malformed,
    /// The CRC over the reassembled payload does not match.
    CrcMismatch,
    /// Every session slot is busy with another (source, kind).
    NoFreeSlot,
}

impl core::fmt::Display for RxError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let s = match self {
            RxError::EmptyFrame => "frame without tail byte",
            RxError::BadId(_) => "identifier is not a cell bus identifier",
            RxError::OutOfOrder => {
                "frame out of order (missing start, wrong transfer id or toggle)"
            }
            RxError::DuplicateFrame => "duplicate frame",
            RxError::DuplicateTransfer => "duplicate transfer",
            RxError::Truncated => {
                "transfer truncated (no end frame before a new start or the timeout)"
            }
            RxError::OverLong => "transfer longer than the receive buffer",
            RxError::Malformed => "malformed transfer framing",
            RxError::CrcMismatch => "transfer CRC mismatch",
            RxError::NoFreeSlot => "no free reassembly slot",
        };
        f.write_str(s)
    }
}

/// Counts of every [`RxError`], and of good transfers.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RxStats {
    /// Transfers delivered.
    pub transfers: u32,
    /// [`RxError::EmptyFrame`].
    pub empty_frame: u32,
    /// [`RxError::BadId`].
    pub bad_id: u32,
    /// [`RxError::OutOfOrder`].
    pub out_of_order: u32,
    /// [`RxError::DuplicateFrame`].
    pub duplicate_frame: u32,
    /// [`RxError::DuplicateTransfer`].
    pub duplicate_transfer: u32,
    /// [`RxError::Truncated`].
    pub truncated: u32,
    /// [`RxError::OverLong`].
    pub over_long: u32,
    /// [`RxError::Malformed`].
    pub malformed: u32,
    /// [`RxError::CrcMismatch`].
    pub crc_mismatch: u32,
    /// [`RxError::NoFreeSlot`].
    pub no_free_slot: u32,
}

impl RxStats {
    fn count(&mut self, e: RxError) {
        let c = match e {
            RxError::EmptyFrame => &mut self.empty_frame,
            RxError::BadId(_) => &mut self.bad_id,
            RxError::OutOfOrder => &mut self.out_of_order,
            RxError::DuplicateFrame => &mut self.duplicate_frame,
            RxError::DuplicateTransfer => &mut self.duplicate_transfer,
            RxError::Truncated => &mut self.truncated,
            RxError::OverLong => &mut self.over_long,
            RxError::Malformed => &mut self.malformed,
            RxError::CrcMismatch => &mut self.crc_mismatch,
            RxError::NoFreeSlot => &mut self.no_free_slot,
        };
        *c = c.saturating_add(1);
    }

    /// All errors together.
    pub fn errors(&self) -> u32 {
        [
            self.empty_frame,
            self.bad_id,
            self.out_of_order,
            self.duplicate_frame,
            self.duplicate_transfer,
            self.truncated,
            self.over_long,
            self.malformed,
            self.crc_mismatch,
            self.no_free_slot,
        ]
        .iter()
        .fold(0u32, |a, &b| a.saturating_add(b))
    }
}

/// A reassembled transfer, borrowed from the receiver until the next call.
#[derive(Debug, PartialEq, Eq)]
pub struct Transfer<'a> {
    /// The identifier of its frames.
    pub id: CellId,
    /// Its transfer id.
    pub transfer_id: TransferId,
    /// The payload (on CAN FD it may end with padding zeros, which postcard ignores).
    pub payload: &'a [u8],
    /// When its first frame arrived (µs, the receiver's clock).
    pub started_us: u64,
}

#[derive(Clone, Copy)]
struct Session<const CAP: usize> {
    /// (source node, kind) this slot serves; `None` when free.
    key: Option<(u8, u16)>,
    /// An open transfer.
    open: bool,
    tid: u8,
    next_toggle: bool,
    /// Stream bytes received (payload, padding and CRC).
    len: usize,
    started_us: u64,
    /// The last two stream bytes: the CRC once the end frame is in (they may lie beyond `CAP`).
    last_two: [u8; 2],
    /// The last frame accepted, to tell a duplicate frame from an out-of-order one.
    last_frame: [u8; MAX_DATA_LEN],
    last_frame_len: u8,
    /// The last completed transfer id and when it completed, for duplicate detection.
    last_done: Option<(u8, u64)>,
    /// Last activity, to recycle idle slots.
    touched_us: u64,
    buf: [u8; CAP],
}

impl<const CAP: usize> Session<CAP> {
    const FREE: Self = Session {
        key: None,
        open: false,
        tid: 0,
        next_toggle: true,
        len: 0,
        started_us: 0,
        last_two: [0; 2],
        last_frame: [0; MAX_DATA_LEN],
        last_frame_len: 0,
        last_done: None,
        touched_us: 0,
        buf: [0; CAP],
    };

    fn is_repeat_of_last(&self, data: &[u8]) -> bool {
        usize::from(self.last_frame_len) == data.len() && &self.last_frame[..data.len()] == data
    }

    fn remember(&mut self, data: &[u8]) {
        self.last_frame[..data.len()].copy_from_slice(data);
        self.last_frame_len = data.len() as u8;
    }

    fn is_duplicate_of_done(&self, tid: u8, now_us: u64, timeout_us: u64) -> bool {
        matches!(self.last_done, Some((done, at)) if done == tid && now_us.saturating_sub(at) <= timeout_us)
    }

    /// Appends stream bytes; returns false (and closes the transfer) when the payload would outgrow
    /// `CAP` (the 2 CRC bytes may lie beyond it).
    fn extend(&mut self, bytes: &[u8]) -> bool {
        if self.len + bytes.len() > CAP + 2 {
            self.open = false;
            return false;
        }
        for &b in bytes {
            if let Some(slot) = self.buf.get_mut(self.len) {
                *slot = b;
            }
            self.last_two = [self.last_two[1], b];
            self.len += 1;
        }
        true
    }
}

/// The reassembler: `SLOTS` sessions of `CAP` payload bytes (plus CRC) each.
pub struct Reassembler<const SLOTS: usize, const CAP: usize> {
    sessions: [Session<CAP>; SLOTS],
    timeout_us: u64,
    stats: RxStats,
}

impl<const SLOTS: usize, const CAP: usize> Reassembler<SLOTS, CAP> {
    /// A receiver whose transfers time out `timeout_us` after their first frame.
    pub const fn new(timeout_us: u64) -> Self {
        Reassembler {
            sessions: [Session::FREE; SLOTS],
            timeout_us,
            stats: RxStats {
                transfers: 0,
                empty_frame: 0,
                bad_id: 0,
                out_of_order: 0,
                duplicate_frame: 0,
                duplicate_transfer: 0,
                truncated: 0,
                over_long: 0,
                malformed: 0,
                crc_mismatch: 0,
                no_free_slot: 0,
            },
        }
    }

    /// The error and transfer counts so far.
    pub fn stats(&self) -> RxStats {
        self.stats
    }

    /// Drops transfers that have been open longer than the timeout, counting each as truncated.
    pub fn expire(&mut self, now_us: u64) {
        for s in self.sessions.iter_mut() {
            if s.open && now_us.saturating_sub(s.started_us) > self.timeout_us {
                s.open = false;
                self.stats.count(RxError::Truncated);
            }
        }
    }

    /// Takes one frame received at `now_us`. Returns a transfer when this frame completes one.
    pub fn accept(
        &mut self,
        frame: &CanFrame,
        now_us: u64,
    ) -> Result<Option<Transfer<'_>>, RxError> {
        match self.accept_inner(frame, now_us) {
            Ok(Some(slot)) => {
                self.stats.transfers = self.stats.transfers.saturating_add(1);
                let s = &self.sessions[slot];
                let (src, kind) = s.key.unwrap_or((0, 0));
                let id = CellId::from_raw(match frame.id() {
                    CanId::Extended(raw) => raw,
                    CanId::Standard(_) => 0,
                })
                .map_err(|e| RxError::BadId(Some(e)))?;
                debug_assert_eq!((id.source.get(), id.kind), (src, kind));
                Ok(Some(Transfer {
                    id,
                    transfer_id: TransferId::new(s.tid),
                    payload: &s.buf[..s.len],
                    started_us: s.started_us,
                }))
            }
            Ok(None) => Ok(None),
            Err(e) => {
                self.stats.count(e);
                Err(e)
            }
        }
    }

    fn accept_inner(&mut self, frame: &CanFrame, now_us: u64) -> Result<Option<usize>, RxError> {
        let raw = match frame.id() {
            CanId::Extended(raw) => raw,
            CanId::Standard(_) => return Err(RxError::BadId(None)),
        };
        let id = CellId::from_raw(raw).map_err(|e| RxError::BadId(Some(e)))?;
        let data = frame.data();
        let Some((&tail, body)) = data.split_last() else {
            return Err(RxError::EmptyFrame);
        };
        let sot = tail & TAIL_SOT != 0;
        let eot = tail & TAIL_EOT != 0;
        let toggle = tail & TAIL_TOGGLE != 0;
        let tid = tail & TAIL_TID_MASK;
        let mtu = if frame.is_fd() { 64 } else { 8 };
        let timeout = self.timeout_us;

        if sot {
            if !toggle {
                return Err(RxError::Malformed);
            }
            if !eot && data.len() != mtu {
                return Err(RxError::Malformed);
            }
            if eot && body.len() > CAP {
                return Err(RxError::OverLong);
            }
            let slot = self.slot_for(id, now_us)?;
            let s = &mut self.sessions[slot];
            s.touched_us = now_us;
            if s.open && s.is_repeat_of_last(data) {
                return Err(RxError::DuplicateFrame);
            }
            if s.is_duplicate_of_done(tid, now_us, timeout) {
                return Err(RxError::DuplicateTransfer);
            }
            let superseded = s.open;
            s.tid = tid;
            s.started_us = now_us;
            s.len = 0;
            s.next_toggle = false;
            s.remember(data);
            s.open = !eot;
            // Cannot fail: body.len() <= 63 <= CAP + 2 for any CAP >= 61, and single frames were checked.
            if !s.extend(body) {
                return Err(RxError::OverLong);
            }
            if eot {
                // Single-frame transfer: no CRC.
                s.last_done = Some((tid, now_us));
                if superseded {
                    // The open transfer is lost: report it. The new single frame is dropped with it,
                    // so that no error goes uncounted; senders repeat state messages at their rate.
                    return Err(RxError::Truncated);
                }
                return Ok(Some(slot));
            }
            return if superseded {
                Err(RxError::Truncated)
            } else {
                Ok(None)
            };
        }

        // Continuation or end frame.
        let Some(slot) = self.find(id) else {
            return Err(RxError::OutOfOrder);
        };
        let s = &mut self.sessions[slot];
        s.touched_us = now_us;
        if !s.open {
            return Err(if s.is_repeat_of_last(data) {
                RxError::DuplicateFrame
            } else {
                RxError::OutOfOrder
            });
        }
        if now_us.saturating_sub(s.started_us) > timeout {
            s.open = false;
            return Err(RxError::Truncated);
        }
        if s.is_repeat_of_last(data) {
            return Err(RxError::DuplicateFrame);
        }
        if tid != s.tid || toggle != s.next_toggle {
            s.open = false;
            return Err(RxError::OutOfOrder);
        }
        if !eot && data.len() != mtu {
            s.open = false;
            return Err(RxError::Malformed);
        }
        if !s.extend(body) {
            return Err(RxError::OverLong);
        }
        s.next_toggle = !s.next_toggle;
        s.remember(data);
        if !eot {
            return Ok(None);
        }
        s.open = false;
        if s.len < 2 {
            return Err(RxError::Malformed);
        }
        let payload_len = s.len - 2;
        let expected = u16::from_be_bytes(s.last_two);
        if CRC16_CCITT_FALSE.checksum(&s.buf[..payload_len]) != expected {
            return Err(RxError::CrcMismatch);
        }
        s.len = payload_len;
        s.last_done = Some((tid, now_us));
        Ok(Some(slot))
    }

    fn find(&self, id: CellId) -> Option<usize> {
        let key = (id.source.get(), id.kind);
        self.sessions.iter().position(|s| s.key == Some(key))
    }

    /// The slot of (source, kind), or a free one, or the least recently used idle one.
    fn slot_for(&mut self, id: CellId, now_us: u64) -> Result<usize, RxError> {
        if let Some(i) = self.find(id) {
            return Ok(i);
        }
        let key = Some((id.source.get(), id.kind));
        let free = self
            .sessions
            .iter()
            .position(|s| s.key.is_none())
            .or_else(|| {
                // Recycle the least recently used slot that has no open transfer (or a timed-out one).
                let timeout = self.timeout_us;
                self.sessions
                    .iter()
                    .enumerate()
                    .filter(|(_, s)| !s.open || now_us.saturating_sub(s.started_us) > timeout)
                    .min_by_key(|(_, s)| s.touched_us)
                    .map(|(i, _)| i)
            });
        match free {
            Some(i) => {
                self.sessions[i] = Session::FREE;
                self.sessions[i].key = key;
                Ok(i)
            }
            None => Err(RxError::NoFreeSlot),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::CanFrame;
    use crate::id::{Destination, NodeId, Priority};
    use crate::transfer::tx::Splitter;
    use crate::transfer::Mtu;
    use proptest::prelude::*;

    const TIMEOUT: u64 = 100_000;
    type Rx = Reassembler<4, 128>;

    fn id(src: u8, kind: u16) -> CanId {
        let id = CellId::new(
            Priority::Command,
            kind,
            Destination::Broadcast,
            NodeId::new(src).unwrap(),
        )
        .unwrap();
        CanId::Extended(id.to_raw())
    }

    fn split(src: u8, kind: u16, payload: &[u8], tid: u8, mtu: Mtu) -> std::vec::Vec<CanFrame> {
        Splitter::new(id(src, kind), payload, mtu, TransferId::new(tid))
            .unwrap()
            .collect()
    }

    fn feed(
        rx: &mut Rx,
        frames: &[CanFrame],
        t: u64,
    ) -> std::vec::Vec<Result<Option<std::vec::Vec<u8>>, RxError>> {
        frames
            .iter()
            .map(|f| rx.accept(f, t).map(|o| o.map(|t| t.payload.to_vec())))
            .collect()
    }

    fn payload(n: usize) -> std::vec::Vec<u8> {
        (0..n).map(|i| (i * 7 + 3) as u8).collect()
    }

    #[test]
    fn single_and_multi_frame_transfers_reassemble() {
        for mtu in [Mtu::Classic, Mtu::Fd] {
            for n in [0, 1, 6, 7, 8, 13, 14, 62, 63, 64, 100, 128] {
                let mut rx = Rx::new(TIMEOUT);
                let p = payload(n);
                let out = feed(&mut rx, &split(5, 0x200, &p, 3, mtu), 0);
                let last = out.last().unwrap().clone().unwrap().unwrap();
                // FD padding zeros may follow the payload.
                assert_eq!(&last[..n], &p[..], "n={n} {mtu:?}");
                assert!(last[n..].iter().all(|&b| b == 0));
                assert!(out[..out.len() - 1].iter().all(|r| *r == Ok(None)));
                assert_eq!(rx.stats().transfers, 1);
                assert_eq!(rx.stats().errors(), 0);
            }
        }
    }

    #[test]
    fn bad_crc_is_counted() {
        let mut rx = Rx::new(TIMEOUT);
        let mut frames = split(5, 0x200, &payload(20), 0, Mtu::Classic);
        let mut data = frames[1].data().to_vec();
        data[0] ^= 0x01;
        frames[1] = CanFrame::new(frames[1].id(), &data).unwrap();
        assert_eq!(
            feed(&mut rx, &frames, 0).last().unwrap(),
            &Err(RxError::CrcMismatch)
        );
        assert_eq!(rx.stats().crc_mismatch, 1);
    }

    #[test]
    fn missing_middle_frame_is_out_of_order() {
        let mut rx = Rx::new(TIMEOUT);
        let frames = split(5, 0x200, &payload(30), 0, Mtu::Classic);
        assert_eq!(frames.len(), 5);
        let out = feed(&mut rx, &[frames[0], frames[2], frames[3], frames[4]], 0);
        assert_eq!(out[1], Err(RxError::OutOfOrder));
        // the rest has no open transfer
        assert_eq!(out[2], Err(RxError::OutOfOrder));
        assert_eq!(rx.stats().transfers, 0);
    }

    #[test]
    fn continuation_without_start_is_out_of_order() {
        let mut rx = Rx::new(TIMEOUT);
        let frames = split(5, 0x200, &payload(30), 0, Mtu::Classic);
        assert_eq!(feed(&mut rx, &frames[1..2], 0)[0], Err(RxError::OutOfOrder));
    }

    #[test]
    fn duplicated_frame_is_dropped_and_the_transfer_survives() {
        let mut rx = Rx::new(TIMEOUT);
        let f = split(5, 0x200, &payload(13), 0, Mtu::Classic);
        let out = feed(&mut rx, &[f[0], f[0], f[1], f[1], f[2]], 0);
        assert_eq!(out[1], Err(RxError::DuplicateFrame));
        assert_eq!(out[3], Err(RxError::DuplicateFrame));
        assert_eq!(out[4].clone().unwrap().unwrap(), payload(13));
        assert_eq!(rx.stats().duplicate_frame, 2);
    }

    #[test]
    fn repeated_transfer_is_a_duplicate_within_the_timeout_only() {
        let mut rx = Rx::new(TIMEOUT);
        let single = split(5, 0x200, &[1, 2], 9, Mtu::Classic);
        assert!(feed(&mut rx, &single, 0)[0].clone().unwrap().is_some());
        assert_eq!(
            feed(&mut rx, &single, 10)[0],
            Err(RxError::DuplicateTransfer)
        );
        assert!(feed(&mut rx, &single, TIMEOUT + 20)[0]
            .clone()
            .unwrap()
            .is_some());
        let multi = split(5, 0x201, &payload(20), 4, Mtu::Classic);
        assert!(feed(&mut rx, &multi, 0)
            .last()
            .unwrap()
            .clone()
            .unwrap()
            .is_some());
        assert_eq!(feed(&mut rx, &multi, 5)[0], Err(RxError::DuplicateTransfer));
        // the next transfer id is fine
        let next = split(5, 0x201, &payload(20), 5, Mtu::Classic);
        assert!(feed(&mut rx, &next, 6)
            .last()
            .unwrap()
            .clone()
            .unwrap()
            .is_some());
        assert_eq!(rx.stats().duplicate_transfer, 2);
    }

    #[test]
    fn a_new_start_truncates_the_open_transfer() {
        let mut rx = Rx::new(TIMEOUT);
        let a = split(5, 0x200, &payload(13), 1, Mtu::Classic);
        let b = split(5, 0x200, &payload(13), 2, Mtu::Classic);
        let out = feed(&mut rx, &[a[0], a[1], b[0], b[1], b[2]], 0);
        assert_eq!(out[2], Err(RxError::Truncated));
        assert_eq!(out[4].clone().unwrap().unwrap(), payload(13));
        assert_eq!(rx.stats().truncated, 1);
    }

    #[test]
    fn timeouts_truncate() {
        let mut rx = Rx::new(TIMEOUT);
        let a = split(5, 0x200, &payload(20), 1, Mtu::Classic);
        assert_eq!(rx.accept(&a[0], 0), Ok(None));
        assert_eq!(
            rx.accept(&a[1], TIMEOUT + 1).map(|_| ()),
            Err(RxError::Truncated)
        );
        assert_eq!(rx.accept(&a[0], 2 * TIMEOUT), Ok(None));
        rx.expire(4 * TIMEOUT);
        assert_eq!(rx.stats().truncated, 2);
    }

    #[test]
    fn over_long_transfers_are_rejected() {
        let mut rx = Rx::new(TIMEOUT);
        let f = split(5, 0x200, &payload(129), 0, Mtu::Classic);
        let out = feed(&mut rx, &f, 0);
        assert!(out.contains(&Err(RxError::OverLong)));
        assert_eq!(rx.stats().over_long, 1);
        assert_eq!(rx.stats().transfers, 0);
        // exactly CAP fits
        let ok = feed(&mut rx, &split(5, 0x200, &payload(128), 1, Mtu::Classic), 0);
        assert_eq!(ok.last().unwrap().clone().unwrap().unwrap(), payload(128));
        // FD single frame bigger than a small receiver
        let mut small: Reassembler<1, 16> = Reassembler::new(TIMEOUT);
        let fd = split(5, 0x200, &payload(40), 0, Mtu::Fd);
        assert_eq!(small.accept(&fd[0], 0).map(|_| ()), Err(RxError::OverLong));
    }

    #[test]
    fn framing_nonsense_is_malformed_or_empty() {
        let mut rx = Rx::new(TIMEOUT);
        let empty = CanFrame::new(id(5, 0x200), &[]).unwrap();
        assert_eq!(rx.accept(&empty, 0).map(|_| ()), Err(RxError::EmptyFrame));
        // single frame with toggle 0
        let t0 = CanFrame::new(id(5, 0x200), &[1, 0xC0]).unwrap();
        assert_eq!(rx.accept(&t0, 0).map(|_| ()), Err(RxError::Malformed));
        // a start frame that is not full
        let short_start = CanFrame::new(id(5, 0x200), &[1, 2, 0xA0]).unwrap();
        assert_eq!(
            rx.accept(&short_start, 0).map(|_| ()),
            Err(RxError::Malformed)
        );
        // a multi-frame transfer whose stream is shorter than its CRC: start (7 bytes) + end with no
        // bytes is fine framing, but then CRC fails; an end frame alone with 1 byte after a start is fine.
        let std_id = CanFrame::new(CanId::Standard(0x205), &[0xE0]).unwrap();
        assert_eq!(rx.accept(&std_id, 0).map(|_| ()), Err(RxError::BadId(None)));
        assert_eq!(rx.stats().malformed, 2);
        assert_eq!(rx.stats().empty_frame, 1);
        assert_eq!(rx.stats().bad_id, 1);
    }

    #[test]
    fn sessions_are_per_source_and_kind_and_interleave() {
        let mut rx = Rx::new(TIMEOUT);
        let a = split(5, 0x200, &payload(20), 0, Mtu::Classic);
        let b = split(6, 0x200, &payload(30), 0, Mtu::Classic);
        let c = split(5, 0x201, &payload(15), 0, Mtu::Classic);
        let mut done = 0;
        for i in 0..b.len() {
            for f in [a.get(i), b.get(i), c.get(i)].into_iter().flatten() {
                if rx.accept(f, 0).unwrap().is_some() {
                    done += 1;
                }
            }
        }
        assert_eq!(done, 3);
    }

    #[test]
    fn slots_run_out_only_with_that_many_open_transfers() {
        let mut rx: Reassembler<2, 64> = Reassembler::new(TIMEOUT);
        let starts: std::vec::Vec<_> = (1..=3)
            .map(|s| split(s, 0x200, &payload(20), 0, Mtu::Classic)[0])
            .collect();
        assert_eq!(rx.accept(&starts[0], 0), Ok(None));
        assert_eq!(rx.accept(&starts[1], 0), Ok(None));
        assert_eq!(
            rx.accept(&starts[2], 0).map(|_| ()),
            Err(RxError::NoFreeSlot)
        );
        // once one times out, its slot is reused
        assert_eq!(rx.accept(&starts[2], TIMEOUT + 1), Ok(None));
    }

    proptest! {
        /// Whatever happens to the frames (drops, duplicates, swaps, bit flips), the receiver never
        /// panics and never delivers a payload that was not sent.
        #[test]
        fn no_garbage_out(
            len in 0usize..200,
            ops in proptest::collection::vec((0u8..4, any::<usize>(), any::<u8>()), 0..6),
            fd in any::<bool>(),
        ) {
            let p = payload(len);
            let mtu = if fd { Mtu::Fd } else { Mtu::Classic };
            let mut frames = split(7, 0x300, &p, 1, mtu);
            let mut corrupted = false;
            for (op, at, bit) in ops {
                if frames.is_empty() { break; }
                let i = at % frames.len();
                match op {
                    0 => { frames.remove(i); corrupted = true; }
                    1 => { let f = frames[i]; frames.insert(i, f); }
                    2 => { let j = (i + 1) % frames.len(); frames.swap(i, j); corrupted |= i != j; }
                    _ => {
                        let mut d = frames[i].data().to_vec();
                        let k = usize::from(bit) % (d.len() * 8);
                        d[k / 8] ^= 1 << (k % 8);
                        frames[i] = if fd { CanFrame::new_fd(frames[i].id(), &d).unwrap() } else { CanFrame::new(frames[i].id(), &d).unwrap() };
                        corrupted = true;
                    }
                }
            }
            let mut rx: Reassembler<2, 256> = Reassembler::new(TIMEOUT);
            for f in &frames {
                if let Ok(Some(t)) = rx.accept(f, 0) {
                    let got = t.payload.to_vec();
                    let ok = got.len() >= p.len() && got[..p.len()] == p[..] && got[p.len()..].iter().all(|&b| b == 0);
                    // A single-frame transfer has no CRC: a flipped bit there is delivered (CAN's own
                    // frame CRC, the payload decoder and the application's range checks are the
                    // lines of defence). That includes the first frame of a longer transfer whose
                    // flipped tail bit made it a start-and-end frame.
                    let sot_eot = TAIL_SOT | TAIL_EOT;
                    let single = f.data().last().is_some_and(|t| t & sot_eot == sot_eot);
                    prop_assert!(ok || (corrupted && single), "delivered {:?} for {:?}", got, p);
                }
            }
        }
    }
}
