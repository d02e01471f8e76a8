//! The host's supervisor against boards on an in-memory bus: registry, protocol refusal, silence,
//! emergency stop reaching a real (software) board.

use cell::link::{Incoming, Link};
use cell::supervisor::BoardEvent;
use cell_protocol::id::{Destination, NodeId};
use cell_protocol::msg::{BoardKind, BoardState, FirmwareVersion, Heartbeat, Message, SpirobState};
use cell_protocol::node::Sender;
use cell_protocol::transfer::Mtu;
use cell_sim::boards::runner::{run_realtime, SimBoard};
use cell_sim::boards::spirob::SpirobSimBoard;
use cell_transport::memory::{MemoryBus, MemoryPort};
use cell_transport::Bus;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

fn heartbeat(node: u8, version: u16) -> Message {
    Message::Heartbeat(Heartbeat {
        node,
        board: BoardKind::Gripper,
        state: BoardState::Idle,
        uptime_ms: 1,
        protocol_version: version,
        firmware: FirmwareVersion {
            major: 9,
            minor: 9,
            patch: 9,
        },
        errors: Default::default(),
    })
}

fn send(port: &mut MemoryPort, tx: &mut Sender, m: &Message) {
    let mut buf = [0u8; cell_protocol::msg::MAX_PAYLOAD_LEN];
    for f in tx.send(m, Destination::Broadcast, &mut buf).unwrap() {
        port.send(&f).unwrap();
    }
}

#[test]
fn a_board_with_another_protocol_version_is_refused_by_name() {
    let hub = MemoryBus::new();
    let mut board = hub.port();
    let mut link = Link::with_bus(Box::new(hub.port()), NodeId::HOST, "mem").unwrap();
    let mut tx = Sender::new(NodeId::new(30).unwrap(), Mtu::Classic);
    send(
        &mut board,
        &mut tx,
        &heartbeat(30, cell_protocol::PROTOCOL_VERSION + 1),
    );
    let err = link
        .wait_for_board(BoardKind::Gripper, None, Duration::from_secs(2))
        .unwrap_err()
        .to_string();
    let other = cell_protocol::PROTOCOL_VERSION + 1;
    assert!(
        err.contains(&format!("node 30 speaks protocol version {other}"))
            && err.contains("refused"),
        "{err}"
    );
    assert!(link.registry().is_refused(NodeId::new(30).unwrap()));
}

#[test]
fn a_silent_board_is_reported_about_50_ms_after_its_last_frame() {
    let hub = MemoryBus::new();
    let mut board = hub.port();
    let mut link = Link::with_bus(Box::new(hub.port()), NodeId::HOST, "mem").unwrap();
    let mut tx = Sender::new(NodeId::new(31).unwrap(), Mtu::Classic);
    // 300 ms of heartbeats at 100 Hz (a board streaming telemetry), then nothing.
    let mut last = Instant::now();
    for _ in 0..30 {
        send(
            &mut board,
            &mut tx,
            &heartbeat(31, cell_protocol::PROTOCOL_VERSION),
        );
        last = Instant::now();
        std::thread::sleep(Duration::from_millis(10));
    }
    let deadline = Instant::now() + Duration::from_secs(2);
    let mut silent_after = None;
    while Instant::now() < deadline && silent_after.is_none() {
        if let Some(Incoming::Board(BoardEvent::Silent { node, .. })) =
            link.next(Duration::from_millis(5)).unwrap()
        {
            assert_eq!(node.get(), 31);
            silent_after = Some(last.elapsed());
        }
    }
    let after = silent_after.expect("no silence reported");
    // The rule is > 50 ms of silence; the check runs every millisecond. The upper bound leaves room
    // for a loaded machine.
    assert!(
        after >= Duration::from_millis(50),
        "reported after {after:?}"
    );
    assert!(
        after < Duration::from_millis(250),
        "reported after {after:?}"
    );
    eprintln!(
        "silence reported {:.1} ms after the last frame",
        after.as_secs_f64() * 1e3
    );
}

#[test]
fn estop_puts_a_software_spirob_board_in_its_safe_state_and_release_brings_it_back() {
    let hub = MemoryBus::new();
    let mut board_port = hub.port();
    let mut link = Link::with_bus(Box::new(hub.port()), NodeId::HOST, "mem").unwrap();
    let stop = Arc::new(AtomicBool::new(false));
    let s = stop.clone();
    let runner = std::thread::spawn(move || {
        let b = SpirobSimBoard::new(NodeId::new(10).unwrap(), NodeId::HOST, Default::default())
            .unwrap();
        let mut boards: Vec<Box<dyn SimBoard>> = vec![Box::new(b)];
        run_realtime(&mut boards, &mut board_port, &s, false).unwrap();
    });
    let (node, _) = link
        .wait_for_board(BoardKind::SpirobController, None, Duration::from_secs(5))
        .unwrap();
    link.estop(true).unwrap();
    let state_of = |link: &mut Link, want: SpirobState| {
        let deadline = Instant::now() + Duration::from_secs(2);
        while Instant::now() < deadline {
            if let Some(Incoming::Message(r, _)) = link.next(Duration::from_millis(10)).unwrap() {
                if let Message::SpirobTelemetry(t) = r.message {
                    if r.id.source == node && t.state == want {
                        return true;
                    }
                }
            }
        }
        false
    };
    assert!(state_of(&mut link, SpirobState::EmergencyStop));
    // Commands are refused while stopped.
    let r = link
        .command(
            node,
            Message::SpirobCommand(cell_protocol::msg::SpirobCommand::Pack),
        )
        .unwrap();
    assert_eq!(r, Err(cell_protocol::msg::Rejection::Faulted));
    link.estop(false).unwrap();
    assert!(state_of(&mut link, SpirobState::Idle));
    stop.store(true, Ordering::SeqCst);
    runner.join().unwrap();
}
