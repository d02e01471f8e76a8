//! The virtual bus against real socketcand clients (our `SocketcandBus`) and raw TCP.

use cell_protocol::frame::{CanFrame, CanId};
use cell_sim::vbus::{Babble, Config, Faults, VirtualBus};
use cell_transport::socketcand::SocketcandBus;
use cell_transport::Bus;
use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::time::{Duration, Instant};

fn start(bitrate: u32, faults: Faults) -> VirtualBus {
    VirtualBus::start(Config {
        addr: SocketAddr::from(([127, 0, 0, 1], 0)),
        bitrate,
        faults,
    })
    .unwrap()
}

fn client(v: &VirtualBus, bus: &str) -> SocketcandBus {
    SocketcandBus::connect("127.0.0.1", v.addr().port(), bus).unwrap()
}

fn ext(id: u32, data: &[u8]) -> CanFrame {
    CanFrame::new(CanId::Extended(id), data).unwrap()
}

fn recv_n(bus: &mut SocketcandBus, n: usize, within: Duration) -> Vec<CanFrame> {
    let deadline = Instant::now() + within;
    let mut out = Vec::new();
    while out.len() < n && Instant::now() < deadline {
        if let Some(f) = bus.recv(Duration::from_millis(20)).unwrap() {
            out.push(f.frame);
        }
    }
    out
}

#[test]
fn frames_reach_every_other_client_but_not_the_sender_and_buses_are_separate() {
    let v = start(1_000_000, Faults::default());
    let mut a = client(&v, "cell0");
    let mut b = client(&v, "cell0");
    let mut c = client(&v, "cell0");
    let mut m = client(&v, "motor0");
    let f = ext(0x14C03F8A, &[1, 2, 3]);
    a.send(&f).unwrap();
    assert_eq!(recv_n(&mut b, 1, Duration::from_secs(2)), vec![f]);
    assert_eq!(recv_n(&mut c, 1, Duration::from_secs(2)), vec![f]);
    assert!(a.recv(Duration::from_millis(100)).unwrap().is_none());
    assert!(m.recv(Duration::from_millis(100)).unwrap().is_none());
    let std = CanFrame::new(CanId::Standard(0x205), &[0; 8]).unwrap();
    m.send(&std).unwrap();
    assert!(b.recv(Duration::from_millis(100)).unwrap().is_none());
}

#[test]
fn waiting_frames_leave_in_arbitration_order_paced_at_the_bit_rate() {
    // At 10 kbit/s an 8-byte extended frame takes 16 ms: everything sent within that time waits.
    let v = start(10_000, Faults::default());
    let mut a = client(&v, "cell0");
    let mut b = client(&v, "cell0");
    let ids = [0x500u32, 0x300, 0x900, 0x100, 0x700, 0x100];
    let t0 = Instant::now();
    for (i, id) in ids.iter().enumerate() {
        a.send(&ext(*id, &[i as u8; 8])).unwrap();
    }
    let got = recv_n(&mut b, ids.len(), Duration::from_secs(5));
    let elapsed = t0.elapsed();
    let order: Vec<(u32, u8)> = got.iter().map(|f| (f.id().raw(), f.data()[0])).collect();
    // Lowest id first, FIFO among equal ids. The first arbitration takes what has reached the idle bus
    // by then, the first k frames sent for some k (the sends travel over TCP one by one); the 16 ms
    // that frame takes on the wire let all the others queue, and they leave sorted.
    let possible = |k: usize| {
        let first = (0..k).min_by_key(|&i| (ids[i], i)).expect("k >= 1");
        let mut rest: Vec<(u32, u8)> = (0..ids.len())
            .filter(|&i| i != first)
            .map(|i| (ids[i], i as u8))
            .collect();
        rest.sort();
        std::iter::once((ids[first], first as u8))
            .chain(rest)
            .collect::<Vec<_>>()
    };
    assert!((1..=ids.len()).any(|k| order == possible(k)), "{order:x?}");
    // Six frames of 160 bits at 10 kbit/s take at least 96 ms (less 1 ms of look-ahead).
    assert!(elapsed >= Duration::from_millis(90), "{elapsed:?}");
    let stats = v.stats();
    assert_eq!(stats[0].frames, 6);
    assert_eq!(stats[0].bits, 6 * 160);
}

#[test]
fn garbage_gets_error_replies_and_does_not_disturb_the_others() {
    let v = start(1_000_000, Faults::default());
    let mut a = client(&v, "cell0");
    let mut b = client(&v, "cell0");
    let mut raw = TcpStream::connect(v.addr()).unwrap();
    raw.set_read_timeout(Some(Duration::from_secs(2))).unwrap();
    let mut buf = [0u8; 4096];
    let n = raw.read(&mut buf).unwrap();
    assert_eq!(&buf[..n], b"< hi >");
    // before open
    raw.write_all(b"< send 123 0 >").unwrap();
    let n = raw.read(&mut buf).unwrap();
    assert!(String::from_utf8_lossy(&buf[..n]).starts_with("< error 00000004 "));
    raw.write_all(b"< open cell0 >").unwrap();
    assert_eq!(raw.read(&mut buf).unwrap(), 6);
    raw.write_all(b"< rawmode >").unwrap();
    assert_eq!(raw.read(&mut buf).unwrap(), 6);
    for garbage in [
        &b"hello"[..],
        b"< send 123 9 0 0 0 0 0 0 0 0 0 >",
        b"< send 12345 1 0 >",
        b"< bogus >",
        b"< send 123 2 zz 1 >",
        &[b'<', 0xC3, 0x28, b'>'],
    ] {
        raw.write_all(garbage).unwrap();
        let n = raw.read(&mut buf).unwrap();
        let reply = String::from_utf8_lossy(&buf[..n]).to_string();
        assert!(reply.starts_with("< error "), "{garbage:?} -> {reply}");
        assert!(reply.ends_with(" >"));
    }
    // A valid send from the same client still works, and the others talk as before.
    raw.write_all(b"< send 00000123 1 aa >").unwrap();
    assert_eq!(
        recv_n(&mut a, 1, Duration::from_secs(2)),
        vec![ext(0x123, &[0xAA])]
    );
    let f = ext(0x42, &[7]);
    b.send(&f).unwrap();
    assert_eq!(recv_n(&mut a, 1, Duration::from_secs(2)), vec![f]);
    // Flooding garbage ends in a closed connection, not a dead server.
    let flood = vec![b'x'; 100_000];
    let _ = raw.write_all(&flood);
    b.send(&f).unwrap();
    assert_eq!(recv_n(&mut a, 1, Duration::from_secs(2)), vec![f]);
}

#[test]
fn faults_drop_duplicate_and_corrupt() {
    for (faults, check) in [
        (
            Faults {
                drop: 1.0,
                ..Faults::default()
            },
            "drop",
        ),
        (
            Faults {
                duplicate: 1.0,
                ..Faults::default()
            },
            "dup",
        ),
        (
            Faults {
                corrupt: 1.0,
                ..Faults::default()
            },
            "corrupt",
        ),
        (
            Faults {
                delay: 1.0,
                delay_by: Duration::from_millis(150),
                ..Faults::default()
            },
            "delay",
        ),
    ] {
        let v = start(1_000_000, faults);
        let mut a = client(&v, "cell0");
        let mut b = client(&v, "cell0");
        let f = ext(0x77, &[0x0F; 8]);
        let t0 = Instant::now();
        a.send(&f).unwrap();
        let got = recv_n(&mut b, 2, Duration::from_millis(400));
        match check {
            "drop" => assert!(got.is_empty()),
            "dup" => assert_eq!(got, vec![f, f]),
            "corrupt" => {
                assert_eq!(got.len(), 1);
                let flipped: u32 = got[0]
                    .data()
                    .iter()
                    .zip(f.data())
                    .map(|(x, y)| (x ^ y).count_ones())
                    .sum();
                assert_eq!(flipped, 1);
            }
            _ => {
                assert_eq!(got, vec![f]);
                assert!(t0.elapsed() >= Duration::from_millis(150));
            }
        }
    }
}

#[test]
fn a_babbling_node_starves_lower_priorities_until_it_stops() {
    let faults = Faults {
        babble: Some(Babble {
            bus: "cell0".into(),
            start_after: Duration::ZERO,
            duration: Duration::from_millis(600),
        }),
        ..Faults::default()
    };
    let v = start(100_000, faults);
    let mut a = client(&v, "cell0");
    let mut b = client(&v, "cell0");
    let t0 = Instant::now();
    let f = ext(0x1234, &[1]);
    a.send(&f).unwrap();
    let deadline = Instant::now() + Duration::from_secs(5);
    let mut babble = 0;
    let arrived = loop {
        assert!(Instant::now() < deadline, "frame never arrived");
        if let Some(t) = b.recv(Duration::from_millis(50)).unwrap() {
            if t.frame.id() == CanId::Standard(0) {
                babble += 1;
            } else {
                assert_eq!(t.frame, f);
                break t0.elapsed();
            }
        }
    };
    assert!(
        arrived >= Duration::from_millis(450),
        "arrived after {arrived:?} during babble"
    );
    assert!(babble > 100, "only {babble} babble frames");
}
