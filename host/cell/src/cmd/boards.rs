//! `cell boards`: the boards on the bus, from their heartbeats.

use crate::cmd::bus::DEFAULT_BUS;
use cell::link::{Incoming, Link};
use std::time::{Duration, Instant};

/// Arguments of `cell boards`.
#[derive(clap::Args)]
pub struct Args {
    /// The bus.
    #[arg(long, default_value = DEFAULT_BUS)]
    bus: String,
    /// How long to listen, s (heartbeats come at 10 Hz).
    #[arg(long, default_value_t = 0.5)]
    listen_s: f64,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

/// Runs `cell boards`.
pub fn run(a: Args) -> anyhow::Result<()> {
    if !(a.listen_s.is_finite() && a.listen_s > 0.0) {
        anyhow::bail!("--listen-s {} must be positive", a.listen_s);
    }
    let mut link = Link::open(&a.bus)?;
    let end = Instant::now() + Duration::from_secs_f64(a.listen_s);
    let mut alarms = Vec::new();
    while Instant::now() < end {
        if let Some(Incoming::Board(e)) = link.next(Duration::from_millis(20))? {
            alarms.push(e.to_string());
        }
    }
    let reg = link.registry();
    let now = link.elapsed_s();
    let boards: Vec<_> = reg
        .boards()
        .filter(|b| {
            b.heartbeat.board != cell_protocol::msg::BoardKind::Host || b.node != link.host()
        })
        .collect();
    if a.json {
        let rows: Vec<_> = boards
            .iter()
            .map(|b| {
                serde_json::json!({
                    "node": b.node.get(),
                    "kind": format!("{:?}", b.heartbeat.board),
                    "state": format!("{:?}", b.heartbeat.state),
                    "protocol_version": b.heartbeat.protocol_version,
                    "accepted": b.accepted(),
                    "firmware": format!("{}.{}.{}", b.heartbeat.firmware.major, b.heartbeat.firmware.minor, b.heartbeat.firmware.patch),
                    "uptime_s": f64::from(b.heartbeat.uptime_ms) * 1e-3,
                    "errors": serde_json::to_value(b.heartbeat.errors).unwrap_or_default(),
                    "last_seen_ms_ago": (now - b.last_seen_s) * 1e3,
                    "silent": b.silent,
                })
            })
            .collect();
        println!("{}", serde_json::to_string_pretty(&rows)?);
        return Ok(());
    }
    if boards.is_empty() {
        println!("no boards on {} (listened {:.1} s)", a.bus, a.listen_s);
        return Ok(());
    }
    println!(
        "{:>4}  {:<17} {:<14} {:>8} {:>8} {:>9}  {:<28} {:>10}",
        "node",
        "kind",
        "state",
        "protocol",
        "firmware",
        "uptime s",
        "errors (tec rec boff xfer dec flt)",
        "last seen"
    );
    for b in boards {
        let e = b.heartbeat.errors;
        let proto = if b.accepted() {
            format!("{}", b.heartbeat.protocol_version)
        } else {
            format!("{} REFUSED", b.heartbeat.protocol_version)
        };
        println!(
            "{:>4}  {:<17} {:<14} {:>8} {:>8} {:>9.1}  {:<28} {:>7.0} ms{}",
            b.node,
            format!("{:?}", b.heartbeat.board),
            format!("{:?}", b.heartbeat.state),
            proto,
            format!(
                "{}.{}.{}",
                b.heartbeat.firmware.major, b.heartbeat.firmware.minor, b.heartbeat.firmware.patch
            ),
            f64::from(b.heartbeat.uptime_ms) * 1e-3,
            format!(
                "{} {} {} {} {} {}",
                e.can_tx_errors,
                e.can_rx_errors,
                e.bus_off,
                e.transfer_errors,
                e.decode_errors,
                e.faults
            ),
            (now - b.last_seen_s) * 1e3,
            if b.silent { "  SILENT" } else { "" }
        );
    }
    for a in alarms.iter().filter(|a| !a.contains("is on the bus")) {
        println!("!! {a}");
    }
    Ok(())
}
