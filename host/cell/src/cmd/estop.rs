//! `cell estop`: broadcast the emergency stop (or release it) and check that every board obeyed.

use crate::cmd::bus::DEFAULT_BUS;
use cell::link::{Incoming, Link};
use cell_protocol::msg::BoardState;
use std::time::{Duration, Instant};

/// Arguments of `cell estop`.
#[derive(clap::Args)]
pub struct Args {
    /// The bus.
    #[arg(long, default_value = DEFAULT_BUS)]
    bus: String,
    /// Release the emergency stop instead of engaging it.
    #[arg(long)]
    release: bool,
}

/// Runs `cell estop`.
pub fn run(a: Args) -> anyhow::Result<()> {
    let mut link = Link::open(&a.bus)?;
    // Learn who is on the bus (heartbeats at 10 Hz), then stop them.
    let listen = Instant::now() + Duration::from_millis(250);
    while Instant::now() < listen {
        link.next(Duration::from_millis(10))?;
    }
    link.estop(!a.release)?;
    let t_sent = link.elapsed_s();
    println!(
        "emergency stop {} broadcast on {}",
        if a.release { "release" } else { "ENGAGE" },
        a.bus
    );
    // Each board's next heartbeat shows its state.
    let deadline = Instant::now() + Duration::from_millis(400);
    while Instant::now() < deadline {
        let _: Option<Incoming> = link.next(Duration::from_millis(10))?;
    }
    let reg = link.registry();
    let mut disobeyed = Vec::new();
    for b in reg
        .boards()
        .filter(|b| b.heartbeat.board != cell_protocol::msg::BoardKind::Host)
    {
        let fresh = b.heartbeat_s > t_sent;
        let ok = fresh && ((b.heartbeat.state == BoardState::EmergencyStop) != a.release);
        println!(
            "  board {:>3} {:<17} {:?}{}",
            b.node,
            format!("{:?}", b.heartbeat.board),
            b.heartbeat.state,
            if !fresh {
                " (no heartbeat since)"
            } else if ok {
                ""
            } else {
                "  <- did not obey"
            }
        );
        if !ok {
            disobeyed.push(b.node);
        }
    }
    if disobeyed.is_empty() {
        Ok(())
    } else {
        anyhow::bail!(
            "boards {disobeyed:?} did not confirm the emergency stop {}",
            if a.release { "release" } else { "" }
        )
    }
}
