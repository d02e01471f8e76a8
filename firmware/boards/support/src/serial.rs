//! A CAN port made of a serial line speaking SLCAN: how the QEMU image reaches its buses (the
//! simulator's bridge is the CAN adapter at the other end of each UART).

use crate::board::CanPort;
use crate::slcan::{self, Decoder, Line, SlcanError};
use cell_firmware::io::TxFull;
use cell_protocol::frame::CanFrame;
use heapless::Deque;

/// A byte-wide serial line (a UART), without blocking.
pub trait Serial {
    /// The next received byte, if one is waiting.
    fn read(&mut self) -> Option<u8>;
    /// Sends one byte if the transmitter has room; `false` when it has none now.
    fn write(&mut self, byte: u8) -> bool;
}

/// What the link counted.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LinkStats {
    /// Frames received.
    pub frames_in: u32,
    /// Frames sent.
    pub frames_out: u32,
    /// Lines that were not SLCAN (the last error is kept).
    pub bad_lines: u32,
    /// The adapter's BEL replies.
    pub refusals: u32,
    /// The last line error.
    pub last_error: Option<SlcanError>,
}

/// SLCAN over a [`Serial`], with a transmit buffer of `TX` bytes.
pub struct SlcanPort<S, const TX: usize> {
    serial: S,
    decoder: Decoder,
    tx: Deque<u8, TX>,
    stats: LinkStats,
}

impl<S: Serial, const TX: usize> SlcanPort<S, TX> {
    /// A port on `serial`; queues the adapter set-up (close, 1 Mbit/s, open).
    pub fn new(serial: S) -> Self {
        let mut p = SlcanPort {
            serial,
            decoder: Decoder::default(),
            tx: Deque::new(),
            stats: LinkStats::default(),
        };
        for b in b"C\rS8\rO\r" {
            let _ = p.tx.push_back(*b);
        }
        p
    }

    /// Moves buffered bytes into the transmitter while it has room.
    pub fn pump(&mut self) {
        while let Some(&b) = self.tx.front() {
            if !self.serial.write(b) {
                return;
            }
            let _ = self.tx.pop_front();
        }
    }

    /// Whether bytes are still waiting to go out.
    pub fn sending(&self) -> bool {
        !self.tx.is_empty()
    }

    /// The serial line.
    pub fn serial(&self) -> &S {
        &self.serial
    }

    /// Counters.
    pub fn stats(&self) -> LinkStats {
        self.stats
    }
}

impl<S: Serial, const TX: usize> CanPort for SlcanPort<S, TX> {
    fn try_send(&mut self, frame: &CanFrame) -> Result<(), TxFull> {
        let mut line = [0u8; slcan::MAX_LINE];
        let n = slcan::encode(frame, &mut line);
        if self.tx.capacity() - self.tx.len() < n {
            self.pump();
            if self.tx.capacity() - self.tx.len() < n {
                return Err(TxFull);
            }
        }
        for b in line.iter().take(n) {
            let _ = self.tx.push_back(*b);
        }
        self.stats.frames_out = self.stats.frames_out.wrapping_add(1);
        self.pump();
        Ok(())
    }

    fn try_recv(&mut self) -> Option<CanFrame> {
        while let Some(b) = self.serial.read() {
            match self.decoder.push(b) {
                Some(Ok(Line::Frame(f))) => {
                    self.stats.frames_in = self.stats.frames_in.wrapping_add(1);
                    return Some(f);
                }
                Some(Ok(Line::Error)) => self.stats.refusals = self.stats.refusals.wrapping_add(1),
                Some(Ok(_)) | None => {}
                Some(Err(e)) => {
                    self.stats.bad_lines = self.stats.bad_lines.wrapping_add(1);
                    self.stats.last_error = Some(e);
                }
            }
        }
        None
    }
}

/// One CAN bus carried by two SLCAN links side by side (two UARTs to the same adapter): frames go out
/// on the first lane and come in on either. The QEMU image's motor bus uses it because QEMU moves at
/// most one received byte per UART per main-loop iteration: two lanes carry the two motors' feedback
/// in parallel, halving the time a tick waits for it (`firmware/boards/README.md`, "Throughput").
pub struct TwoLanes<A, B> {
    /// The lane frames are sent on (and received on).
    pub first: A,
    /// The second receive lane.
    pub second: B,
    /// Which lane the next receive looks at first, so that neither lane starves the other.
    second_next: bool,
}

impl<A: CanPort, B: CanPort> TwoLanes<A, B> {
    /// The bus over `first` (sending and receiving) and `second` (receiving).
    pub fn new(first: A, second: B) -> Self {
        TwoLanes {
            first,
            second,
            second_next: false,
        }
    }
}

impl<A: CanPort, B: CanPort> CanPort for TwoLanes<A, B> {
    fn try_send(&mut self, frame: &CanFrame) -> Result<(), TxFull> {
        self.first.try_send(frame)
    }

    fn try_recv(&mut self) -> Option<CanFrame> {
        let second_first = self.second_next;
        self.second_next = !self.second_next;
        if second_first {
            self.second.try_recv().or_else(|| self.first.try_recv())
        } else {
            self.first.try_recv().or_else(|| self.second.try_recv())
        }
    }
}
