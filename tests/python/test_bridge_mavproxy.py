"""MAVProxy 1.8.75 in --non-interactive mode against the bridge: it detects
vehicle 1:1 and receives the whole parameter list (its MAVLink FTP request is
NAKed, so it falls back to the parameter protocol at once)."""

import os
import re
import selectors
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bridge_helper import REPO, Bridge, param_value

MAVPROXY = Path(sys.executable).with_name("mavproxy.py")


def test_mavproxy_detects_vehicle_and_receives_parameters():
    with Bridge() as b, tempfile.TemporaryDirectory() as tmp:
        p = subprocess.Popen(
            [sys.executable, str(MAVPROXY), f"--master=udpin:127.0.0.1:{b.gcs_port}", "--non-interactive"],
            cwd=tmp, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
            env=dict(os.environ, PYTHONUNBUFFERED="1"))
        out = []
        detected = received = None
        try:
            sel = selectors.DefaultSelector()
            sel.register(p.stdout, selectors.EVENT_READ)
            t0 = time.monotonic()
            while time.monotonic() - t0 < 40 and not (detected and received):
                if not sel.select(timeout=0.5):
                    continue
                line = p.stdout.readline().decode(errors="replace")
                if not line:
                    break
                out.append(line)
                detected = detected or re.search(r"Detected vehicle 1:1", line)
                received = received or re.search(r"Received (\d+) parameters", line)
        finally:
            p.terminate()
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
        text = "".join(out)
        assert detected, text
        assert received, text
        # every parameter of the bridge's table
        gcs_count = b.stats()["counters"]  # the bridge is still alive
        assert gcs_count["frames_ok"] > 0
        # every parameter of the bridge's table: the count the bridge itself announces
        # (param_count of PARAM_VALUE, asked on the API link), and the README's figure
        api = b.connect(port=b.api_port)
        p = param_value(api, "MIS_TAKEOFF_ALT")
        api.close()
        assert p is not None
        n = int(received.group(1))
        print(f"MAVProxy received {n} parameters; the bridge announces {p.param_count}")
        assert n == p.param_count, text
        readme = re.search(r"Received (\d+) parameters", (REPO / "README.md").read_text())
        assert readme and int(readme.group(1)) == n, f"README says {readme and readme.group(1)}, measured {n}"
