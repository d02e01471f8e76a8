//! `cell bus monitor`: a live, decoded view of the cell bus (and of a GM6020 motor bus), and a
//! candump-compatible log.

use anyhow::Context;
use cell_protocol::frame::{CanFrame, CanId};
use cell_protocol::gm6020;
use cell_protocol::id::{CellId, Destination};
use cell_protocol::msg::kind_name;
use cell_protocol::node::{ReceiveError, Receiver, DEFAULT_TRANSFER_TIMEOUT_US};
use cell_transport::Bus;
use clap::Subcommand;
use std::io::Write;
use std::time::{Duration, Instant};

/// The default bus: the virtual bus of `cell-sim bus` on this machine.
pub const DEFAULT_BUS: &str = "socketcand://127.0.0.1:29536/cell0";

/// Arguments of `cell bus`.
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: BusCommand,
}

#[derive(Subcommand)]
enum BusCommand {
    /// Show the traffic live, decoded: time, source -> destination, message, fields. Multi-frame
    /// transfers are reassembled; transfer errors are shown and counted. Standard (11-bit) frames are
    /// decoded as GM6020 feedback and commands.
    Monitor(MonitorArgs),
    /// Send raw frames, like can-utils' cansend: `ID#DATA` with a 3-digit (standard) or 8-digit
    /// (extended) hex identifier and up to 8 hex data bytes, e.g. `cell bus send 14C03F8A#0A01`.
    Send(SendArgs),
}

#[derive(clap::Args)]
struct SendArgs {
    /// The bus.
    #[arg(long, default_value = DEFAULT_BUS)]
    bus: String,
    /// Frames as ID#DATA.
    #[arg(required = true)]
    frames: Vec<String>,
}

/// Parses `ID#DATA` (cansend's syntax, classic frames).
pub fn parse_cansend(text: &str) -> anyhow::Result<CanFrame> {
    let (id, data) = text
        .split_once('#')
        .with_context(|| format!("{text:?}: expected ID#DATA, e.g. 123#DEADBEEF"))?;
    let raw = u32::from_str_radix(id, 16)
        .with_context(|| format!("{text:?}: identifier {id:?} is not hex"))?;
    let can_id = match id.len() {
        1..=3 => CanId::standard(raw as u16),
        8 => CanId::extended(raw),
        _ => {
            anyhow::bail!("{text:?}: identifier must have 3 (standard) or 8 (extended) hex digits")
        }
    }
    .map_err(|e| anyhow::anyhow!("{text:?}: {e}"))?;
    let data = data.replace('.', "");
    if !data.len().is_multiple_of(2) || !data.chars().all(|c| c.is_ascii_hexdigit()) {
        anyhow::bail!("{text:?}: data must be pairs of hex digits");
    }
    let bytes: Vec<u8> = (0..data.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&data[i..i + 2], 16).unwrap_or(0))
        .collect();
    CanFrame::new(can_id, &bytes).map_err(|e| anyhow::anyhow!("{text:?}: {e}"))
}

fn send(a: SendArgs) -> anyhow::Result<()> {
    let frames = a
        .frames
        .iter()
        .map(|t| parse_cansend(t))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let mut bus = cell_transport::open(&a.bus)?;
    for f in &frames {
        bus.send(f)?;
    }
    // Give the transport time to flush before the connection closes.
    std::thread::sleep(Duration::from_millis(50));
    Ok(())
}

#[derive(clap::Args)]
struct MonitorArgs {
    /// The bus: socketcand://HOST:PORT/BUS (the virtual bus, or a socketcand daemon) or socketcan:IFACE.
    #[arg(long, default_value = DEFAULT_BUS)]
    bus: String,
    /// Also write every frame to this file in candump's log format (`candump -L`), replayable with
    /// `canplayer` or python-can's `can.LogReader`.
    #[arg(long)]
    log: Option<std::path::PathBuf>,
    /// Show every raw frame too, not only whole messages.
    #[arg(long)]
    raw: bool,
    /// Show only these messages (names as in protocol/README.md, comma-separated; e.g. heartbeat,fault_report).
    #[arg(long, value_delimiter = ',')]
    only: Vec<String>,
    /// Stop after this many seconds (default: run until interrupted).
    #[arg(long)]
    duration_s: Option<f64>,
    /// Stop after this many messages.
    #[arg(long)]
    count: Option<u64>,
    /// Print a summary (messages per kind, errors) at the end.
    #[arg(long)]
    summary: bool,
}

/// Runs `cell bus`.
pub fn run(args: Args) -> anyhow::Result<()> {
    match args.command {
        BusCommand::Monitor(a) => monitor(a),
        BusCommand::Send(a) => send(a),
    }
}

/// One line of the candump log format: `(SEC.USEC) IFACE ID#DATA`.
pub fn candump_line(frame: &CanFrame, timestamp_s: f64, iface: &str) -> String {
    let sec = timestamp_s.max(0.0).floor();
    let usec = ((timestamp_s - sec) * 1e6).round().min(999_999.0) as u64;
    let id = match frame.id() {
        CanId::Standard(v) => format!("{v:03X}"),
        CanId::Extended(v) => format!("{v:08X}"),
    };
    let data: String = frame.data().iter().map(|b| format!("{b:02X}")).collect();
    format!("({}.{:06}) {} {}#{}", sec as u64, usec, iface, id, data)
}

fn destination(d: Destination) -> String {
    match d {
        Destination::Broadcast => "all".into(),
        Destination::Node(n) => n.to_string(),
    }
}

/// The decoded text of a standard frame (motor bus).
fn describe_standard(frame: &CanFrame) -> String {
    if let Ok(fb) = gm6020::Feedback::decode(frame) {
        return format!(
            "gm6020 feedback motor {}: angle {} ({:.1} deg) speed {} rpm current {} raw temperature {} C",
            fb.motor.get(),
            fb.angle,
            fb.angle_rad().to_degrees(),
            fb.speed_rpm,
            fb.current_raw,
            fb.temperature_c
        );
    }
    if let Some(cmd) = gm6020::Command::decode(frame) {
        return format!(
            "gm6020 {:?} command group {}: {:?}",
            cmd.mode, cmd.group, cmd.slots
        );
    }
    format!("standard frame {frame:?}")
}

fn monitor(a: MonitorArgs) -> anyhow::Result<()> {
    for name in &a.only {
        if !cell_protocol::msg::MessageKind::ALL
            .iter()
            .any(|k| k.name() == name)
        {
            anyhow::bail!("--only {name:?} is not a message name (see protocol/README.md)");
        }
    }
    let mut bus = cell_transport::open(&a.bus)?;
    let iface = a
        .bus
        .rsplit(['/', ':'])
        .next()
        .unwrap_or("can0")
        .to_string();
    let mut log = match &a.log {
        Some(p) => Some(std::io::BufWriter::new(
            std::fs::File::create(p)
                .with_context(|| format!("cannot create log file {}", p.display()))?,
        )),
        None => None,
    };
    eprintln!("monitoring {} (Ctrl-C to stop)", bus.describe());
    let started = Instant::now();
    let mut rx: Receiver<32> = Receiver::new(None, DEFAULT_TRANSFER_TIMEOUT_US);
    let mut counts: std::collections::BTreeMap<String, u64> = Default::default();
    let mut messages = 0u64;
    let mut first_ts = None;
    let out = std::io::stdout();
    let mut out = out.lock();
    loop {
        if a.duration_s
            .is_some_and(|d| started.elapsed().as_secs_f64() >= d)
            || a.count.is_some_and(|c| messages >= c)
        {
            break;
        }
        let Some(tf) = bus.recv(Duration::from_millis(50))? else {
            continue;
        };
        let t0 = *first_ts.get_or_insert(tf.timestamp_s);
        let t = tf.timestamp_s - t0;
        let now_us = (t.max(0.0) * 1e6) as u64;
        if let Some(l) = log.as_mut() {
            writeln!(l, "{}", candump_line(&tf.frame, tf.timestamp_s, &iface))?;
        }
        if a.raw {
            writeln!(out, "{t:10.6}  raw {:?}", tf.frame)?;
        }
        let CanId::Extended(raw) = tf.frame.id() else {
            *counts.entry("gm6020/standard".into()).or_default() += 1;
            if a.only.is_empty() {
                writeln!(out, "{t:10.6}  {}", describe_standard(&tf.frame))?;
            }
            continue;
        };
        match rx.accept(&tf.frame, now_us) {
            Ok(Some(m)) => {
                messages += 1;
                let name = m.message.kind().name();
                *counts.entry(name.to_string()).or_default() += 1;
                if a.only.is_empty() || a.only.iter().any(|o| o == name) {
                    writeln!(
                        out,
                        "{t:10.6}  {:>3} -> {:<3} {:<18} {}",
                        m.id.source,
                        destination(m.id.destination),
                        name,
                        m.message.to_json()
                    )?;
                }
            }
            Ok(None) => {}
            Err(e) => {
                *counts.entry(format!("error: {e}")).or_default() += 1;
                let who = CellId::from_raw(raw)
                    .map(|id| {
                        format!(
                            "{:>3} -> {:<3} {:<18}",
                            id.source,
                            destination(id.destination),
                            kind_name(id.kind)
                        )
                    })
                    .unwrap_or_else(|_| format!("id {raw:08X}"));
                let what = match e {
                    ReceiveError::Decode(d) => format!("decode error: {d}"),
                    other => format!("transfer error: {other}"),
                };
                writeln!(out, "{t:10.6}  {who} !! {what} in {:?}", tf.frame)?;
            }
        }
    }
    if let Some(mut l) = log {
        l.flush()?;
    }
    if a.summary {
        writeln!(
            out,
            "summary after {:.1} s:",
            started.elapsed().as_secs_f64()
        )?;
        for (k, n) in &counts {
            writeln!(out, "  {n:>8}  {k}")?;
        }
        let s = rx.transfer_stats();
        writeln!(
            out,
            "  transfers {} errors {} decode errors {}",
            s.transfers,
            s.errors(),
            rx.decode_errors()
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cansend_syntax() {
        assert_eq!(
            parse_cansend("14C03F8A#0A01").unwrap(),
            CanFrame::new(CanId::Extended(0x14C03F8A), &[0x0A, 0x01]).unwrap()
        );
        assert_eq!(
            parse_cansend("205#").unwrap(),
            CanFrame::new(CanId::Standard(0x205), &[]).unwrap()
        );
        for bad in [
            "205",
            "2050#00",
            "ZZZ#00",
            "123#0",
            "123#00112233445566778899",
            "800#",
        ] {
            assert!(
                parse_cansend(bad).unwrap_err().to_string().contains(bad),
                "{bad}"
            );
        }
    }

    #[test]
    fn candump_lines_match_candump_l() {
        let f = CanFrame::new(CanId::Extended(0x14C03F8A), &[0x0A, 0x01]).unwrap();
        assert_eq!(
            candump_line(&f, 1700000000.5, "cell0"),
            "(1700000000.500000) cell0 14C03F8A#0A01"
        );
        let s = CanFrame::new(CanId::Standard(0x205), &[]).unwrap();
        assert_eq!(candump_line(&s, 1.0, "can0"), "(1.000000) can0 205#");
    }
}
