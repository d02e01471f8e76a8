"""An independent, minimal postcard decoder and Cyphal-style reassembler, written from the formats'
descriptions (postcard: varints, zigzag; protocol/README.md: tail byte, CRC-16/CCITT-FALSE), so that the
Python tests do not trust the Rust code they check."""


class Reader:
    def __init__(self, data: bytes):
        self.data = data
        self.pos = 0

    def byte(self) -> int:
        if self.pos >= len(self.data):
            raise ValueError("truncated payload")
        b = self.data[self.pos]
        self.pos += 1
        return b

    def varint(self, max_bytes: int) -> int:
        value = 0
        for i in range(max_bytes):
            b = self.byte()
            value |= (b & 0x7F) << (7 * i)
            if b & 0x80 == 0:
                return value
        raise ValueError("varint too long")

    def u8(self) -> int:
        return self.byte()

    def u16(self) -> int:
        return self.varint(3)

    def u32(self) -> int:
        return self.varint(5)

    def i16(self) -> int:
        return zigzag(self.varint(3))

    def i32(self) -> int:
        return zigzag(self.varint(5))

    def le16(self) -> int:
        lo, hi = self.byte(), self.byte()
        v = lo | (hi << 8)
        return v - 0x10000 if v & 0x8000 else v

    def boolean(self) -> bool:
        b = self.byte()
        if b > 1:
            raise ValueError("bad bool")
        return b == 1

    def enum(self, names):
        i = self.varint(5)
        if i >= len(names):
            raise ValueError(f"bad enum index {i}")
        return names[i]

    def done(self) -> bool:
        return all(b == 0 for b in self.data[self.pos:])


def zigzag(n: int) -> int:
    return (n >> 1) ^ -(n & 1)


BOARD_KINDS = ["Host", "SpirobController", "WristFt", "Gripper"]
BOARD_STATES = ["Booting", "Idle", "Active", "Fault", "EmergencyStop"]
SPIROB_STATES = [
    "Idle", "Calibrating", "Packing", "Reaching", "Wrapping", "Grasping",
    "Holding", "Releasing", "Retracting", "Fault", "EmergencyStop",
]


def decode_heartbeat(payload: bytes) -> dict:
    r = Reader(payload)
    out = {
        "node": r.u8(),
        "board": r.enum(BOARD_KINDS),
        "state": r.enum(BOARD_STATES),
        "uptime_ms": r.u32(),
        "protocol_version": r.u16(),
        "firmware": {"major": r.u8(), "minor": r.u8(), "patch": r.u8()},
        "errors": {
            "can_tx_errors": r.u8(),
            "can_rx_errors": r.u8(),
            "bus_off": r.u16(),
            "transfer_errors": r.u16(),
            "decode_errors": r.u16(),
            "faults": r.u16(),
        },
    }
    if not r.done():
        raise ValueError("trailing bytes")
    return out


def decode_motor(r: Reader) -> dict:
    return {
        "cable_100um": r.le16(),
        "speed_rpm": r.le16(),
        "current_ma": r.le16(),
        "temperature_c": r.u8(),
    }


def decode_spirob_telemetry(payload: bytes) -> dict:
    r = Reader(payload)
    out = {
        "state": r.enum(SPIROB_STATES),
        "contact": r.boolean(),
        "detector_ma": r.le16(),
        "motors": [decode_motor(r), decode_motor(r)],
    }
    out["third"] = decode_motor(r) if r.boolean() else None
    if not r.done():
        raise ValueError("trailing bytes")
    return out


def crc16_ccitt_false(data: bytes) -> int:
    crc = 0xFFFF
    for b in data:
        crc ^= b << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) if crc & 0x8000 else (crc << 1)
            crc &= 0xFFFF
    return crc


class Reassembler:
    """Per (source, kind) reassembly of classic-CAN transfers (protocol/README.md, "Transfers")."""

    def __init__(self):
        self.sessions = {}

    def accept(self, can_id: int, data: bytes):
        if not data:
            raise ValueError("empty frame")
        tail = data[-1]
        sot, eot, toggle, tid = bool(tail & 0x80), bool(tail & 0x40), bool(tail & 0x20), tail & 0x1F
        key = (can_id & 0x7F, (can_id >> 14) & 0xFFF)
        if sot and eot:
            return data[:-1]
        if sot:
            self.sessions[key] = {"tid": tid, "toggle": False, "buf": bytearray(data[:-1])}
            return None
        s = self.sessions.get(key)
        if s is None or s["tid"] != tid or s["toggle"] != toggle:
            self.sessions.pop(key, None)
            raise ValueError("out of order")
        s["buf"] += data[:-1]
        s["toggle"] = not s["toggle"]
        if not eot:
            return None
        del self.sessions[key]
        payload, crc = bytes(s["buf"][:-2]), int.from_bytes(s["buf"][-2:], "big")
        if crc16_ccitt_false(payload) != crc:
            raise ValueError("bad CRC")
        return payload


def varint(n: int) -> bytes:
    out = bytearray()
    while True:
        b = n & 0x7F
        n >>= 7
        if n:
            out.append(b | 0x80)
        else:
            out.append(b)
            return bytes(out)


def cell_id(priority: int, kind: int, dest: int, src: int) -> int:
    """The 29-bit identifier (protocol/README.md): priority, kind, destination, source."""
    return (priority << 26) | (kind << 14) | (dest << 7) | src


def frames(payload: bytes, tid: int):
    """Splits a payload into classic-CAN frames with tail bytes (and CRC when multi-frame)."""
    if len(payload) <= 7:
        return [payload + bytes([0xE0 | (tid & 0x1F)])]
    crc = crc16_ccitt_false(payload)
    stream = payload + crc.to_bytes(2, "big")
    out, toggle = [], True
    for i in range(0, len(stream), 7):
        chunk = stream[i:i + 7]
        tail = (tid & 0x1F) | (0x20 if toggle else 0)
        if i == 0:
            tail |= 0x80
        if i + 7 >= len(stream):
            tail |= 0x40
        out.append(chunk + bytes([tail]))
        toggle = not toggle
    return out


SPIROB_COMMANDS = ["Calibrate", "Pack", "Reach", "Wrap", "Grasp", "AutoGrasp", "Hold", "Release",
                   "RetractOnContact", "SetThresholds", "SetSpeeds", "Stop"]
REJECTIONS = ["WrongState", "Faulted", "InvalidArgument", "NotCalibrated", "NoMotorFeedback"]


def decode_command_ack(payload: bytes) -> dict:
    r = Reader(payload)
    kind, tid = r.u16(), r.u8()
    ok = r.varint(5) == 0
    return {"kind": kind, "transfer_id": tid, "result": "Ok" if ok else r.enum(REJECTIONS)}


WRIST_COMMANDS = ["Tare", "SetAdmittanceGains", "SetToolMass", "EnableAdmittance",
                  "DisableAdmittance"]


def decode_wrist_wrench(payload: bytes) -> dict:
    """wrist_wrench: six Le16 (two little-endian bytes each): force 0.01 N, torque 0.001 N m."""
    r = Reader(payload)
    force = [r.le16() * 0.01 for _ in range(3)]
    torque = [r.le16() * 0.001 for _ in range(3)]
    if not r.done():
        raise ValueError("trailing bytes in wrist_wrench")
    return {"force_n": force, "torque_nm": torque}
