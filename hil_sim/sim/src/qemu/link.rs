//! One UART of the image, seen from the bridge: SLCAN over the TCP socket QEMU connected. The bridge
//! is the CAN adapter: it answers the image's set-up commands (`C`, `S8`, `O`) with OK and carries
//! frames both ways.

use board_support::slcan::{self, Decoder, Line};
use cell_protocol::frame::CanFrame;
use std::io::{Read, Write};
use std::net::TcpStream;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// How often a blocked read looks at the stop flag.
const POLL: Duration = Duration::from_millis(50);

/// SLCAN on a socket; clones share the writer, so lines from two threads never interleave.
pub(super) struct SlcanSocket {
    reader: TcpStream,
    writer: Arc<Mutex<TcpStream>>,
    decoder: Decoder,
    bad_lines: u64,
}

impl SlcanSocket {
    pub(super) fn new(stream: TcpStream) -> std::io::Result<SlcanSocket> {
        stream.set_read_timeout(Some(POLL))?;
        Ok(SlcanSocket {
            writer: Arc::new(Mutex::new(stream.try_clone()?)),
            reader: stream,
            decoder: Decoder::default(),
            bad_lines: 0,
        })
    }

    pub(super) fn try_clone(&self) -> std::io::Result<SlcanSocket> {
        Ok(SlcanSocket {
            reader: self.reader.try_clone()?,
            writer: self.writer.clone(),
            decoder: Decoder::default(),
            bad_lines: 0,
        })
    }

    fn write(&self, bytes: &[u8]) -> std::io::Result<()> {
        self.writer
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .write_all(bytes)
    }

    /// Sends frames as SLCAN lines, in one write.
    pub(super) fn send(&self, frames: &[CanFrame]) -> std::io::Result<()> {
        let mut out = Vec::with_capacity(frames.len() * slcan::MAX_LINE);
        let mut line = [0u8; slcan::MAX_LINE];
        for f in frames {
            let n = slcan::encode(f, &mut line);
            out.extend_from_slice(&line[..n]);
        }
        self.write(&out)
    }

    /// Lines that were not SLCAN.
    pub(super) fn bad_lines(&self) -> u64 {
        self.bad_lines
    }

    /// Reads until the peer closes or `stop` is set, answering commands and handing frames to
    /// `on_frame`. `Ok` on a clean end (peer closed, stop).
    pub(super) fn run(
        &mut self,
        stop: &AtomicBool,
        mut on_frame: impl FnMut(CanFrame, &SlcanSocket) -> Result<(), String>,
    ) -> Result<(), String> {
        let mut buf = [0u8; 4096];
        while !stop.load(Ordering::SeqCst) {
            let n = match self.reader.read(&mut buf) {
                Ok(0) => return Ok(()),
                Ok(n) => n,
                Err(e)
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                    ) =>
                {
                    continue
                }
                Err(e) => return Err(e.to_string()),
            };
            for &b in &buf[..n] {
                let reply: &[u8] = match self.decoder.push(b) {
                    None | Some(Ok(Line::Ok)) | Some(Ok(Line::Error)) => continue,
                    Some(Ok(Line::Frame(f))) => {
                        on_frame(f, self)?;
                        continue;
                    }
                    Some(Ok(Line::Open | Line::Close | Line::Bitrate(_))) => b"\r",
                    // Hardware 1.0, software 1.0 (Lawicel form `Vhhss`).
                    Some(Ok(Line::Version)) => b"V1010\r",
                    Some(Err(_)) => {
                        self.bad_lines += 1;
                        &[slcan::BELL]
                    }
                };
                self.write(reply).map_err(|e| e.to_string())?;
            }
        }
        Ok(())
    }
}
