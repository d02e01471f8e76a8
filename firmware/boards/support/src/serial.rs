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

#[cfg(test)]
mod tests {
    use super::*;
    use cell_protocol::frame::CanId;

    /// A loop-back line whose transmitter takes `room` bytes per pump.
    struct Wire {
        rx: Deque<u8, 256>,
        tx: heapless::Vec<u8, 256>,
        room: usize,
    }

    impl Serial for Wire {
        fn read(&mut self) -> Option<u8> {
            self.rx.pop_front()
        }
        fn write(&mut self, byte: u8) -> bool {
            if self.room == 0 {
                return false;
            }
            self.room -= 1;
            self.tx.push(byte).is_ok()
        }
    }

    #[test]
    fn frames_round_trip_and_bad_lines_are_counted() {
        let mut wire = Wire {
            rx: Deque::new(),
            tx: heapless::Vec::new(),
            room: 1000,
        };
        for b in b"\rt20580102030405060708\rtXYZ\r\x07T0000000A0\r" {
            wire.rx.push_back(*b).unwrap();
        }
        let mut p: SlcanPort<Wire, 64> = SlcanPort::new(wire);
        let f = p.try_recv().unwrap();
        assert_eq!(f.id(), CanId::Standard(0x205));
        assert_eq!(f.data(), [1, 2, 3, 4, 5, 6, 7, 8]);
        assert_eq!(p.try_recv().unwrap().id(), CanId::Extended(0xA));
        assert_eq!(p.try_recv(), None);
        let s = p.stats();
        assert_eq!((s.frames_in, s.bad_lines, s.refusals), (2, 1, 1));
        assert_eq!(s.last_error, Some(SlcanError::BadHex(1)));
        p.try_send(&f).unwrap();
        assert_eq!(p.serial.tx.as_slice(), b"C\rS8\rO\rt20580102030405060708\r");
    }

    #[test]
    fn a_slow_transmitter_backs_up_then_refuses() {
        let wire = Wire {
            rx: Deque::new(),
            tx: heapless::Vec::new(),
            room: 0,
        };
        let mut p: SlcanPort<Wire, 32> = SlcanPort::new(wire);
        let f = CanFrame::new(CanId::Standard(0x1FE), &[0; 8]).unwrap();
        // 7 set-up bytes + 22 = 29 fit in 32; the next 22 do not.
        assert!(p.try_send(&f).is_ok());
        assert_eq!(p.try_send(&f), Err(TxFull));
        p.serial.room = 100;
        p.pump();
        assert!(!p.sending());
        assert!(p.try_send(&f).is_ok());
    }
}
