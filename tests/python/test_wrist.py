"""python-can against the software wrist F/T board on the virtual bus: its heartbeat, the 100 Hz
wrench telemetry decoded here (independently of the Rust code, checked against the golden vector),
and the tare that takes the tool's weight and the gauge bias out of the reading."""

import json
import math
import time

import can

from conftest import GOLDEN
from postcard import (WRIST_COMMANDS, Reassembler, cell_id, decode_command_ack, decode_heartbeat,
                      decode_wrist_wrench, frames, varint)

BOARD, ME, BROADCAST = 20, 5, 0x7F
KIND_TIME_SYNC, KIND_WRENCH, KIND_COMMAND, KIND_ACK, KIND_HEARTBEAT = 0x020, 0x111, 0x210, 0x2F0, 0x300
PRIO_CONTROL, PRIO_COMMAND = 2, 4


def test_the_wrench_decoder_reads_the_golden_vector():
    vectors = json.loads(GOLDEN.read_text())
    vectors = vectors["vectors"] if isinstance(vectors, dict) else vectors
    v = next(x for x in vectors if x["name"] == "wrist_wrench")
    w = decode_wrist_wrench(bytes.fromhex(v["payload"]))
    assert [round(f * 100) for f in w["force_n"]] == v["value"]["force_cn"]
    assert [round(t * 1000) for t in w["torque_nm"]] == v["value"]["torque_mnm"]


class Wrist:
    def __init__(self, port: int):
        self.bus = can.Bus(interface="socketcand", host="127.0.0.1", port=port, channel="cell0")
        self.rx = Reassembler()
        self.tid = {}
        self.t0 = time.time()
        self.next_sync = 0.0
        self.wrenches, self.acks, self.heartbeats = [], [], []

    def send(self, kind: int, priority: int, dest: int, payload: bytes):
        tid = self.tid.get(kind, 0)
        self.tid[kind] = (tid + 1) % 32
        for data in frames(payload, tid):
            self.bus.send(can.Message(arbitration_id=cell_id(priority, kind, dest, ME),
                                      is_extended_id=True, data=data))

    def command(self, name: str, arg: bytes = b""):
        self.send(KIND_COMMAND, PRIO_COMMAND, BOARD, varint(WRIST_COMMANDS.index(name)) + arg)

    def poll(self, seconds: float):
        """Reads for `seconds`, keeping the board's host alive with a 100 Hz time sync."""
        end = time.time() + seconds
        while time.time() < end:
            now = time.time()
            if now >= self.next_sync:
                self.next_sync = now + 0.01
                us = int((now - self.t0) * 1e6) & 0xFFFFFFFF
                self.send(KIND_TIME_SYNC, PRIO_CONTROL, BROADCAST, varint(us))
            m = self.bus.recv(timeout=0.005)
            if m is None or m.is_error_frame or not m.is_extended_id:
                continue
            kind, src = (m.arbitration_id >> 14) & 0xFFF, m.arbitration_id & 0x7F
            if src != BOARD:
                continue
            try:
                payload = self.rx.accept(m.arbitration_id, bytes(m.data))
            except ValueError:
                continue
            if payload is None:
                continue
            if kind == KIND_WRENCH:
                self.wrenches.append((time.time(), decode_wrist_wrench(payload)))
            elif kind == KIND_HEARTBEAT:
                self.heartbeats.append(decode_heartbeat(payload))
            elif kind == KIND_ACK:
                self.acks.append(decode_command_ack(payload))


def norm(v):
    return math.sqrt(sum(x * x for x in v))


def test_tare_takes_the_tool_weight_and_bias_out_of_the_wrench_telemetry(wrist_board):
    w = Wrist(wrist_board)
    try:
        w.poll(1.5)
        assert w.heartbeats, "no heartbeat from the wrist board"
        hb = w.heartbeats[-1]
        assert hb["board"] == "WristFt" and hb["node"] == BOARD, hb
        assert hb["protocol_version"] == 1
        # 100 Hz wrench telemetry.
        start = len(w.wrenches)
        t0 = time.time()
        w.poll(1.0)
        rate = (len(w.wrenches) - start) / (time.time() - t0)
        assert 85 <= rate <= 115, f"{rate} Hz"
        # Untared: the 0.6 kg tool's weight (no tool mass set, so no compensation) and gauge bias.
        before = [norm(x["force_n"]) for _, x in w.wrenches[-50:]]
        assert min(before) > 2.0, before[-5:]
        w.command("Tare")
        w.poll(0.8)
        acks = [a for a in w.acks if a["kind"] == KIND_COMMAND]
        assert acks and acks[-1]["result"] == "Ok", w.acks
        after = w.wrenches[-30:]
        f = [norm(x["force_n"]) for _, x in after]
        t = [norm(x["torque_nm"]) for _, x in after]
        # What remains is the filtered sensor noise.
        assert max(f) < 0.3, f
        assert max(t) < 0.03, t
        assert sum(f) / len(f) < 0.15, f
    finally:
        w.bus.shutdown()
