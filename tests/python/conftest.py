"""Fixtures for the python-can host tests: the project's binaries and a virtual bus per test."""

import json
import os
import pathlib
import socket
import subprocess
import time

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN_DIR = pathlib.Path(os.environ.get("CELL_BIN_DIR", ROOT / "target" / "debug"))
GOLDEN = ROOT / "protocol" / "golden" / "vectors.json"


def protocol_version() -> int:
    """The protocol version the golden vectors were blessed with (the crate's PROTOCOL_VERSION)."""
    return json.loads(GOLDEN.read_text())["protocol_version"]


def binary(name: str) -> pathlib.Path:
    path = BIN_DIR / name
    if not path.exists():
        pytest.fail(f"{path} not found: build it first (cargo build --bins) or set CELL_BIN_DIR")
    return path


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for_port(port: int, proc: subprocess.Popen, timeout: float = 10.0) -> None:
    deadline = time.time() + timeout
    while time.time() < deadline:
        if proc.poll() is not None:
            raise RuntimeError(f"process exited early with {proc.returncode}: {proc.stderr.read()}")
        try:
            with socket.create_connection(("127.0.0.1", port), timeout=0.2):
                return
        except OSError:
            time.sleep(0.05)
    raise TimeoutError(f"nothing listening on {port} after {timeout} s")


@pytest.fixture
def vbus():
    """A `cell-sim bus` on a free port; yields the port."""
    port = free_port()
    proc = subprocess.Popen(
        [str(binary("cell-sim")), "bus", "--port", str(port), "--stats-every-s", "0"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        wait_for_port(port, proc)
        yield port
    finally:
        proc.terminate()
        proc.wait(timeout=5)


def vcan0_exists() -> bool:
    return pathlib.Path("/sys/class/net/vcan0").exists()


@pytest.fixture
def spirob_board(vbus):
    """A software SpiRob board (node 10) on the virtual bus; yields the bus port."""
    proc = subprocess.Popen(
        [str(binary("cell-sim")), "boards", "--spirob", "--quiet",
         "--bus", f"socketcand://127.0.0.1:{vbus}/cell0"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    try:
        yield vbus
    finally:
        proc.terminate()
        proc.wait(timeout=5)


@pytest.fixture
def wrist_board(vbus):
    """A software wrist F/T board (node 20) with its scraping station on the virtual bus; yields the
    bus port."""
    proc = subprocess.Popen(
        [str(binary("cell-sim")), "boards", "--wrist", "--quiet",
         "--bus", f"socketcand://127.0.0.1:{vbus}/cell0"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    try:
        yield vbus
    finally:
        proc.terminate()
        proc.wait(timeout=5)
