"""A python-can host for one board on the virtual cell bus: sends messages as multi-frame transfers
(its own transfer ids per kind), reassembles what the board sends, and optionally keeps the board's
host-liveness alive with a 100 Hz time sync. The payload codec is `postcard.py` (independent of the
Rust code)."""

import time

import can

from postcard import Reassembler, cell_id, frames, varint

ME, BROADCAST = 5, 0x7F
KIND_TIME_SYNC = 0x020
PRIO_CONTROL = 2


class BoardLink:
    """Subclasses implement `handle(kind, payload)` for the board's complete transfers."""

    def __init__(self, port: int, board: int, keep_alive: bool = False):
        self.bus = can.Bus(interface="socketcand", host="127.0.0.1", port=port, channel="cell0")
        self.board = board
        self.keep_alive = keep_alive
        self.rx = Reassembler()
        self.tid = {}
        self.t0 = time.time()
        self.next_sync = 0.0

    def send(self, kind: int, priority: int, payload: bytes, dest=None):
        """One message to `dest` (the board by default) as a transfer."""
        tid = self.tid.get(kind, 0)
        self.tid[kind] = (tid + 1) % 32
        dest = self.board if dest is None else dest
        for data in frames(payload, tid):
            self.bus.send(can.Message(arbitration_id=cell_id(priority, kind, dest, ME),
                                      is_extended_id=True, data=data))

    def poll(self, seconds: float):
        """Reads for `seconds`, handing every complete transfer from the board to `handle`; with
        `keep_alive`, broadcasts the time sync every 10 ms meanwhile."""
        end = time.time() + seconds
        while time.time() < end:
            now = time.time()
            if self.keep_alive and now >= self.next_sync:
                self.next_sync = now + 0.01
                us = int((now - self.t0) * 1e6) & 0xFFFFFFFF
                self.send(KIND_TIME_SYNC, PRIO_CONTROL, varint(us), dest=BROADCAST)
            m = self.bus.recv(timeout=0.005 if self.keep_alive else 0.05)
            if m is None or m.is_error_frame or not m.is_extended_id:
                continue
            kind, src = (m.arbitration_id >> 14) & 0xFFF, m.arbitration_id & 0x7F
            if src != self.board:
                continue
            try:
                payload = self.rx.accept(m.arbitration_id, bytes(m.data))
            except ValueError:
                continue
            if payload is not None:
                self.handle(kind, payload)

    def handle(self, kind: int, payload: bytes):
        raise NotImplementedError

    def close(self):
        self.bus.shutdown()
