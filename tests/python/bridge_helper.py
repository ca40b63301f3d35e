"""Shared helpers of the MAVLink bridge tests: start `rotorsim bridge` on free
loopback ports, connect pymavlink, wait for things with bounded timeouts, stop
the bridge afterwards."""

import asyncio
import json
import math
import os
import re
import socket
import subprocess
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MAVLINK20", "1")  # before pymavlink is imported
from pymavlink import mavutil  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("ROTORSIM_BIN", REPO / "target" / "release" / "rotorsim"))

# PX4 custom modes: main << 16 | sub << 24
MODE_HOLD = (4 << 16) | (3 << 24)
MODE_TAKEOFF = (4 << 16) | (2 << 24)
MODE_MISSION = (4 << 16) | (4 << 24)
MODE_LAND = (4 << 16) | (6 << 24)
MODE_OFFBOARD = 6 << 16


def free_udp_port():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]



def stop_process(proc, timeout):
    """Terminate `proc` if it still runs; kill it if it has not exited after `timeout` s."""
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=5)


def run_with_log(bridge, coroutine, timeout):
    """Run `coroutine` to its end within `timeout` s; on any failure print the
    bridge's log tail first."""
    try:
        return asyncio.run(asyncio.wait_for(coroutine, timeout))
    except BaseException:
        print(bridge.log_text()[-4000:])
        raise

class Bridge:
    """`rotorsim bridge` on two free UDP ports; a context manager."""

    def __init__(self, *args, speed=1.0, env=None):
        self.api_port = free_udp_port()
        self.gcs_port = free_udp_port()
        self.tmp = tempfile.TemporaryDirectory(prefix="rotorsim-bridge-")
        self.stats_path = Path(self.tmp.name) / "stats.json"
        self.log_path = Path(self.tmp.name) / "bridge.log"
        self.cmd = [
            str(BIN), "bridge",
            "--api", f"127.0.0.1:{self.api_port}",
            "--gcs", f"127.0.0.1:{self.gcs_port}",
            "--speed", str(speed),
            "--stats", str(self.stats_path),
            *args,
        ]
        self.env = dict(os.environ, **(env or {}))
        self.proc = None

    def __enter__(self):
        assert BIN.exists(), f"{BIN} not built (cargo build --release)"
        self.log = open(self.log_path, "w")
        self.proc = subprocess.Popen(self.cmd, stdout=self.log, stderr=subprocess.STDOUT, env=self.env)
        return self

    def __exit__(self, *exc):
        self.stop()

    def stop(self):
        if self.proc:
            stop_process(self.proc, 10)
        if getattr(self, "log", None):
            self.log.close()

    def stats(self, timeout=5.0):
        """The latest --stats JSON (written every second)."""
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout:
            try:
                return json.loads(self.stats_path.read_text())
            except (FileNotFoundError, json.JSONDecodeError):
                time.sleep(0.1)
        raise TimeoutError("no stats file")

    def link_address(self, link, timeout=5.0):
        """The bridge's own socket address of link `link` (0 = API, 1 = GCS), from its log."""
        pat = re.compile(rf"link {link} -> udp \S+ \(local ([\d.]+):(\d+)\)")
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout:
            m = pat.search(self.log_text())
            if m:
                return m.group(1), int(m.group(2))
            time.sleep(0.05)
        raise TimeoutError("link address not logged")

    def counter(self, name, at_least, timeout=3.0):
        """Counter `name` once it reaches `at_least` (the stats file is rewritten every second)."""
        t0 = time.monotonic()
        while True:
            v = self.stats()["counters"][name]
            if v >= at_least or time.monotonic() - t0 > timeout:
                return v
            time.sleep(0.2)

    def log_text(self):
        return self.log_path.read_text() if self.log_path.exists() else ""

    def connect(self, port=None, source_system=255, source_component=190, **kw):
        """pymavlink GCS connection (udpin on the GCS port), after the first heartbeat."""
        m = mavutil.mavlink_connection(
            f"udpin:127.0.0.1:{port or self.gcs_port}",
            source_system=source_system, source_component=source_component, **kw)
        hb = m.recv_match(type="HEARTBEAT", blocking=True, timeout=10)
        assert hb is not None, "no heartbeat from the bridge:\n" + self.log_text()
        m.target_system, m.target_component = 1, 1
        return m


def command(m, cmd, *params, timeout=3.0):
    """COMMAND_LONG and its COMMAND_ACK (None on timeout)."""
    p = list(params) + [0.0] * (7 - len(params))
    m.mav.command_long_send(1, 1, cmd, 0, *p)
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        a = m.recv_match(type="COMMAND_ACK", blocking=True, timeout=0.5)
        if a is not None and a.command == cmd:
            return a
    return None


def wait_msg(m, type_, pred=lambda x: True, timeout=10.0):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        x = m.recv_match(type=type_, blocking=True, timeout=0.5)
        if x is not None and pred(x):
            return x
    return None


def wait_mode(m, custom_mode, timeout=10.0):
    return wait_msg(m, "HEARTBEAT", lambda h: h.custom_mode == custom_mode, timeout)


def arm_and_takeoff(m, alt_timeout=30.0):
    """Arm, take off with NaN altitude (MIS_TAKEOFF_ALT), wait for HOLD at altitude."""
    a = command(m, 400, 1)
    assert a is not None and a.result == 0, a
    a = command(m, 22, 0, 0, 0, math.nan, math.nan, math.nan, math.nan)
    assert a is not None and a.result == 0, a
    assert wait_mode(m, MODE_HOLD, alt_timeout) is not None, "take-off did not complete"


def local_position(m, timeout=3.0):
    return wait_msg(m, "LOCAL_POSITION_NED", timeout=timeout)


def param_value(m, name, timeout=3.0):
    m.mav.param_request_read_send(1, 1, name.encode(), -1)
    return wait_msg(m, "PARAM_VALUE", lambda p: p.param_id == name, timeout)


async def until(pred, timeout, what):
    """Await `pred()` every 0.1 s until it is true; AssertionError after `timeout` s."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if await pred():
            return
        await asyncio.sleep(0.1)
    raise AssertionError(f"timed out: {what}")


async def destroy(mavsdk):
    """Release MAVSDK on the event loop: left to the garbage collector, its destructor
    aborts the interpreter later, in another test (seen with libcosimpy)."""
    d = getattr(mavsdk, "destroy", None)
    r = d() if d is not None else None
    if asyncio.iscoroutine(r):
        await r
