//! Whole messages on the bus: a [`Sender`] that numbers transfers per message kind and cuts them into
//! frames, and a [`Receiver`] that reassembles and decodes. Both live in fixed memory, on boards and on
//! the host alike.

use crate::frame::CanId;
use crate::id::{CellId, Destination, NodeId};
use crate::msg::{DecodeError, EncodeError, Message, MessageKind, MAX_PAYLOAD_LEN};
use crate::transfer::rx::{Reassembler, RxError, RxStats};
use crate::transfer::tx::Splitter;
use crate::transfer::{Mtu, TransferId};

/// A buffer for one encoded payload.
pub type PayloadBuf = [u8; MAX_PAYLOAD_LEN];

/// Default time a multi-frame transfer may take from its first to its last frame (µs). Also the window
/// in which a repeated transfer id counts as a duplicate.
pub const DEFAULT_TRANSFER_TIMEOUT_US: u64 = 100_000;

/// Numbers transfers per message kind (mod 32) and cuts messages into frames.
///
/// The counter is per kind, not per (kind, destination), so consecutive transfers of one kind from one
/// source always differ in transfer id at every receiver — unicast and broadcast alike.
#[derive(Debug, Clone)]
pub struct Sender {
    source: NodeId,
    mtu: Mtu,
    next: [TransferId; MessageKind::ALL.len()],
}

impl Sender {
    /// A sender for node `source`, cutting frames for `mtu`.
    pub fn new(source: NodeId, mtu: Mtu) -> Sender {
        Sender {
            source,
            mtu,
            next: [TransferId::new(0); MessageKind::ALL.len()],
        }
    }

    /// This node's id.
    pub fn source(&self) -> NodeId {
        self.source
    }

    /// Encodes `msg` into `buf` and returns the frames, to be sent in order (FIFO).
    pub fn send<'b>(
        &mut self,
        msg: &Message,
        destination: Destination,
        buf: &'b mut PayloadBuf,
    ) -> Result<Splitter<'b>, EncodeError> {
        let kind = msg.kind();
        let slot = MessageKind::ALL
            .iter()
            .position(|k| *k == kind)
            .unwrap_or(0);
        let tid = self.next[slot];
        self.next[slot] = tid.next();
        let len = msg.encode(buf)?.len();
        let id = cell_id(kind, destination, self.source);
        Splitter::new(CanId::Extended(id.to_raw()), &buf[..len], self.mtu, tid)
            .map_err(|_| EncodeError::BufferTooSmall)
    }
}

/// The identifier of `kind` from `source` to `destination`, with the kind's priority.
pub fn cell_id(kind: MessageKind, destination: Destination, source: NodeId) -> CellId {
    CellId {
        priority: kind.priority(),
        kind: kind as u16,
        destination,
        source,
    }
}

/// A message received whole.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Received {
    /// Its identifier (source, destination, kind, priority).
    pub id: CellId,
    /// Its transfer id.
    pub transfer_id: TransferId,
    /// The message.
    pub message: Message,
}

/// Why a frame did not yield a message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum ReceiveError {
    /// Transfer layer.
    Transfer(RxError),
    /// Payload decoding.
    Decode(DecodeError),
}

impl core::fmt::Display for ReceiveError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ReceiveError::Transfer(e) => write!(f, "{e}"),
            ReceiveError::Decode(e) => write!(f, "{e}"),
        }
    }
}

/// Reassembles and decodes messages, with `SLOTS` concurrent transfers.
pub struct Receiver<const SLOTS: usize> {
    reassembler: Reassembler<SLOTS, MAX_PAYLOAD_LEN>,
    /// Only accept frames for this node (and broadcasts); `None` accepts everything (monitors).
    me: Option<NodeId>,
    decode_errors: u32,
}

impl<const SLOTS: usize> Receiver<SLOTS> {
    /// A receiver for node `me` (or every frame, for a monitor).
    pub const fn new(me: Option<NodeId>, timeout_us: u64) -> Self {
        Receiver {
            reassembler: Reassembler::new(timeout_us),
            me,
            decode_errors: 0,
        }
    }

    /// Transfer-layer counts.
    pub fn transfer_stats(&self) -> RxStats {
        self.reassembler.stats()
    }

    /// Payloads that did not decode.
    pub fn decode_errors(&self) -> u32 {
        self.decode_errors
    }

    /// Drops timed-out transfers.
    pub fn expire(&mut self, now_us: u64) {
        self.reassembler.expire(now_us);
    }

    /// Takes one frame; `Ok(None)` while a transfer is incomplete or the frame is for another node.
    pub fn accept(
        &mut self,
        frame: &crate::frame::CanFrame,
        now_us: u64,
    ) -> Result<Option<Received>, ReceiveError> {
        if let (Some(me), CanId::Extended(raw)) = (self.me, frame.id()) {
            if let Ok(id) = CellId::from_raw(raw) {
                if !id.destination.accepts(me) {
                    return Ok(None);
                }
            }
        }
        let transfer = match self.reassembler.accept(frame, now_us) {
            Ok(Some(t)) => t,
            Ok(None) => return Ok(None),
            Err(e) => return Err(ReceiveError::Transfer(e)),
        };
        let id = transfer.id;
        let transfer_id = transfer.transfer_id;
        match Message::decode(id.kind, transfer.payload) {
            Ok(message) => Ok(Some(Received {
                id,
                transfer_id,
                message,
            })),
            Err(e) => {
                self.decode_errors = self.decode_errors.saturating_add(1);
                Err(ReceiveError::Decode(e))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msg::*;

    #[test]
    fn send_then_receive_every_kind_of_size() {
        let host = NodeId::new(1).unwrap();
        let board = NodeId::new(10).unwrap();
        let mut tx = Sender::new(host, Mtu::Classic);
        let mut rx: Receiver<4> = Receiver::new(Some(board), DEFAULT_TRANSFER_TIMEOUT_US);
        let gains = Message::WristCommand(WristCommand::SetAdmittanceGains(AdmittanceGains {
            mass: [2000.0; 6],
            damping: [1600.0; 6],
            stiffness: [20.0; 6],
        }));
        let estop = Message::EmergencyStop(EmergencyStop {
            engaged: true,
            reason: EstopReason::Operator,
        });
        for msg in [gains, estop, gains] {
            let mut buf = [0u8; MAX_PAYLOAD_LEN];
            let frames: std::vec::Vec<_> = tx
                .send(&msg, Destination::Node(board), &mut buf)
                .unwrap()
                .collect();
            let mut got = None;
            for f in &frames {
                got = rx.accept(f, 0).unwrap();
            }
            let got = got.unwrap();
            assert_eq!(got.message, msg);
            assert_eq!(got.id.source, host);
        }
        assert_eq!(rx.transfer_stats().transfers, 3);
        assert_eq!(rx.transfer_stats().errors(), 0);
    }

    #[test]
    fn frames_for_other_nodes_are_ignored() {
        let host = NodeId::new(1).unwrap();
        let mut tx = Sender::new(host, Mtu::Classic);
        let mut rx: Receiver<2> =
            Receiver::new(Some(NodeId::new(11).unwrap()), DEFAULT_TRANSFER_TIMEOUT_US);
        let msg = Message::ClearFault(ClearFault { reserved: 0 });
        let mut buf = [0u8; MAX_PAYLOAD_LEN];
        let dest = Destination::Node(NodeId::new(12).unwrap());
        for f in tx.send(&msg, dest, &mut buf).unwrap() {
            assert_eq!(rx.accept(&f, 0), Ok(None));
        }
    }
}
