//! One client connection: the socketcand handshake, commands in, frames out.

use super::arbiter::{ClientId, CLIENT_QUEUE};
use super::Shared;
use cell_transport::socketcand::{format_error, Element, ErrorCode, TokenError, Tokenizer};
use std::io::{Read, Write};
use std::net::{Shutdown, TcpListener, TcpStream};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;

/// Errors a client may cause before it is disconnected.
const MAX_ERRORS: u32 = 1000;

/// How long after the rawmode `< ok >` frames start: python-can reads each handshake reply with one
/// `recv` and compares it exactly, so a frame must not ride in the same read as the `< ok >`.
const RAWMODE_SETTLE: Duration = Duration::from_millis(20);

static NEXT_ID: AtomicU64 = AtomicU64::new(1);

pub(crate) fn accept_loop(listener: TcpListener, shared: Arc<Shared>) {
    while !shared.shutdown.load(Ordering::SeqCst) {
        match listener.accept() {
            Ok((stream, peer)) => {
                let s = shared.clone();
                let id = NEXT_ID.fetch_add(1, Ordering::Relaxed);
                let spawned = std::thread::Builder::new()
                    .name(format!("vbus-client-{id}"))
                    .spawn(move || {
                        if let Err(e) = serve(stream, id, &s) {
                            if !s.shutdown.load(Ordering::SeqCst) {
                                eprintln!("virtual bus: client {id} ({peer}): {e}");
                            }
                        }
                    });
                if let Err(e) = spawned {
                    eprintln!("virtual bus: cannot serve {peer}: {e}");
                }
            }
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                std::thread::sleep(Duration::from_millis(5))
            }
            Err(e) => {
                eprintln!("virtual bus: accept failed: {e}");
                std::thread::sleep(Duration::from_millis(50));
            }
        }
    }
}

enum Phase {
    AwaitOpen,
    AwaitRaw(String),
    Raw(Arc<super::arbiter::BusHandle>),
}

fn serve(mut stream: TcpStream, id: ClientId, shared: &Arc<Shared>) -> std::io::Result<()> {
    stream.set_nodelay(true)?;
    stream.set_nonblocking(false)?;
    stream.set_read_timeout(Some(Duration::from_millis(100)))?;
    stream.write_all(b"< hi >")?;
    let mut tokens = Tokenizer::default();
    let mut phase = Phase::AwaitOpen;
    let mut errors = 0u32;
    let mut buf = [0u8; 4096];
    let result = loop {
        if shared.shutdown.load(Ordering::SeqCst) {
            break Ok(());
        }
        let n = match stream.read(&mut buf) {
            Ok(0) => break Ok(()),
            Ok(n) => n,
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) =>
            {
                continue
            }
            Err(e) => break Err(e),
        };
        tokens.push(&buf[..n]);
        while let Some(tok) = tokens.next_element() {
            let reply = match tok {
                Err(e) => Some(token_error(e)),
                Ok(text) => match Element::parse(&text) {
                    Err(e) => Some((ErrorCode::BadFrame, format!("{e} in < {text} >"))),
                    Ok(el) => handle(el, &mut phase, id, shared, &mut stream)?,
                },
            };
            if let Some((code, text)) = reply {
                errors += 1;
                stream.write_all(
                    format_error(code, cell_transport::unix_time_s(), &text).as_bytes(),
                )?;
                if errors >= MAX_ERRORS {
                    let _ = stream.write_all(
                        format_error(
                            ErrorCode::Syntax,
                            cell_transport::unix_time_s(),
                            "too many errors, closing",
                        )
                        .as_bytes(),
                    );
                    if let Phase::Raw(bus) = &phase {
                        bus.leave(id);
                    }
                    let _ = stream.shutdown(Shutdown::Both);
                    return Ok(());
                }
            }
        }
    };
    if let Phase::Raw(bus) = &phase {
        bus.leave(id);
    }
    let _ = stream.shutdown(Shutdown::Both);
    result
}

fn token_error(e: TokenError) -> (ErrorCode, String) {
    let code = match e {
        TokenError::TooLong => ErrorCode::TooLong,
        _ => ErrorCode::Syntax,
    };
    (code, e.to_string())
}

/// Acts on one element; returns an error reply for the client, if any.
fn handle(
    el: Element,
    phase: &mut Phase,
    id: ClientId,
    shared: &Arc<Shared>,
    stream: &mut TcpStream,
) -> std::io::Result<Option<(ErrorCode, String)>> {
    let state_error = |what: &str| Some((ErrorCode::BadState, what.to_string()));
    Ok(match (&*phase, el) {
        (Phase::AwaitOpen, Element::Open(name)) => {
            if name.len() > 32
                || !name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
            {
                Some((
                    ErrorCode::BadState,
                    format!("bus name {name:?}: use 1-32 letters, digits, _ or -"),
                ))
            } else {
                stream.write_all(b"< ok >")?;
                *phase = Phase::AwaitRaw(name);
                None
            }
        }
        (Phase::AwaitRaw(name), Element::RawMode) => {
            let bus = shared.bus(name);
            let (tx, rx) = std::sync::mpsc::sync_channel::<String>(CLIENT_QUEUE);
            let mut out = stream.try_clone()?;
            std::thread::Builder::new()
                .name(format!("vbus-writer-{id}"))
                .spawn(move || {
                    // Frames queue from the moment of joining, but the first is written only after the
                    // settle time, so that it cannot share a read with the `< ok >`.
                    std::thread::sleep(RAWMODE_SETTLE);
                    // Batch whatever is queued into one write.
                    while let Ok(first) = rx.recv() {
                        let mut chunk = first;
                        while let Ok(more) = rx.try_recv() {
                            chunk.push_str(&more);
                            if chunk.len() > 64 * 1024 {
                                break;
                            }
                        }
                        if out.write_all(chunk.as_bytes()).is_err() {
                            break;
                        }
                    }
                    // Dropped by the bus (too slow) or the client left: close so its reader sees it.
                    let _ = out.shutdown(Shutdown::Both);
                })?;
            // Join before the `< ok >`: a client may send the moment it reads it, and the others must
            // already be listening.
            bus.join(id, tx);
            stream.write_all(b"< ok >")?;
            *phase = Phase::Raw(bus);
            None
        }
        (Phase::Raw(bus), Element::Send(frame)) => {
            bus.submit(id, &frame, &shared.config.faults);
            None
        }
        (_, Element::Other(cmd)) => Some((
            ErrorCode::UnknownCommand,
            format!("unknown command {cmd:?} (this server speaks open, rawmode, send)"),
        )),
        (Phase::AwaitOpen, _) => state_error("expected < open BUS > first"),
        (Phase::AwaitRaw(_), _) => state_error("expected < rawmode > after < open >"),
        (Phase::Raw(_), other) => Some((
            ErrorCode::BadState,
            format!("{other:?} is not valid in raw mode"),
        )),
    })
}
