"""Robustness: 100,000 random and mutated frames sent to the bridge while it
hovers. Afterwards it still answers a command, its position error is under
0.1 m, its counters account for every dropped frame, and, when the control thread
got SCHED_FIFO, the control loop kept its deadline (a wall-clock figure, skipped with
a printed reason otherwise)."""

import math
import random
import socket
import struct
import time

from bridge_helper import Bridge, arm_and_takeoff, command, local_position, param_value
from pymavlink import mavutil

mavlink = mavutil.mavlink

N_FRAMES = 100_000
MAX_SECONDS = 60.0
RATE = 8000  # datagrams per second (paced: the kernel buffer must not overflow)


def templates():
    """Valid MAVLink 2 frames from a fuzzer id (77/1, not in the allow-list)."""
    mav = mavlink.MAVLink(None, srcSystem=77, srcComponent=1)
    mav.robust_parsing = True
    msgs = [
        mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3),
        mavlink.MAVLink_param_request_read_message(1, 1, b"MIS_TAKEOFF_ALT", -1),
        mavlink.MAVLink_command_long_message(1, 1, 400, 0, 0, 21196, 0, 0, 0, 0, 0),
        mavlink.MAVLink_set_position_target_local_ned_message(0, 1, 1, 1, 0b110111111000, 5, 5, -5, 0, 0, 0, 0, 0, 0, 0, 0),
        mavlink.MAVLink_mission_count_message(1, 1, 5, 0),
        mavlink.MAVLink_param_set_message(1, 1, b"RP_MASS", 9.0, 9),
        mavlink.MAVLink_set_attitude_target_message(0, 1, 1, 0, [1, 0, 0, 0], 0, 0, 0, 0.9),
        mavlink.MAVLink_mission_request_list_message(1, 1, 0),
    ]
    return [bytes(m.pack(mav)) for m in msgs]


def nan_setpoint():
    """A well-formed SET_POSITION_TARGET_LOCAL_NED from the GCS id with NaN position."""
    mav = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    m = mavlink.MAVLink_set_position_target_local_ned_message(
        0, 1, 1, 1, 0b110111111000, math.nan, 0, -3, 0, 0, 0, 0, 0, 0, 0, 0)
    return bytes(m.pack(mav))


def corrupt(rng, base):
    kind = rng.random()
    b = bytearray(base)
    if kind < 0.45:  # flip one byte after the STX
        i = rng.randrange(1, len(b))
        b[i] ^= rng.randrange(1, 256)
    elif kind < 0.7:  # truncate
        b = b[: rng.randrange(1, len(b))]
    elif kind < 0.85:  # wrong CRC
        b[-1] ^= 0xA5
    else:  # unknown message id with a plausible header
        b[7:10] = struct.pack("<I", rng.randrange(20000, 60000))[:3]
    return bytes(b)


def test_fuzz_while_hovering():
    rng = random.Random(1234)
    with Bridge(speed=2.0) as b:
        gcs = b.connect()
        arm_and_takeoff(gcs)
        alt = param_value(gcs, "MIS_TAKEOFF_ALT").param_value
        time.sleep(2.0)
        before = b.stats()["counters"]
        target = b.link_address(1)  # the bridge's GCS-link socket
        tpl = templates()
        nan = nan_setpoint()
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 16)
        sent = {"random": 0, "v1junk": 0, "mutated": 0, "nan": 0}
        t0 = time.monotonic()
        for i in range(N_FRAMES):
            r = rng.random()
            if r < 0.25:
                d = bytes(rng.randrange(256) for _ in range(rng.randrange(1, 280)))
                d = bytes([0x00]) + d if d[0] in (0xFD, 0xFE) else d  # keep "random" frame-free at the start
                sent["random"] += 1
            elif r < 0.35:
                d = bytes([0xFE]) + bytes(rng.randrange(256) for _ in range(rng.randrange(1, 40)))
                sent["v1junk"] += 1
            elif r < 0.90:
                d = corrupt(rng, rng.choice(tpl))
                sent["mutated"] += 1
            else:
                d = nan
                sent["nan"] += 1
            sock.sendto(d, target)
            if i % 200 == 199:
                # pace, and keep the GCS socket drained
                while gcs.recv_match(blocking=False) is not None:
                    pass
                ahead = (i + 1) / RATE - (time.monotonic() - t0)
                if ahead > 0:
                    time.sleep(ahead)
            assert time.monotonic() - t0 < MAX_SECONDS, "fuzzing took too long"
        fuzz_s = time.monotonic() - t0
        sock.close()
        time.sleep(1.5)

        # still answers a command
        a = command(gcs, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, mavlink.MAVLINK_MSG_ID_ATTITUDE, 0)
        assert a is not None and a.result == 0
        # still hovering where it was told to
        p = local_position(gcs)
        err = math.sqrt(p.x ** 2 + p.y ** 2 + (p.z + alt) ** 2)
        assert err < 0.1, f"position error {err:.3f} m"
        hb = gcs.recv_match(type="HEARTBEAT", blocking=True, timeout=3)
        assert hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED

        s = b.stats()
        after = s["counters"]
        d = {k: after[k] - before[k] for k in after}
        invalid = sent["random"] + sent["v1junk"] + sent["mutated"]
        print(f"{N_FRAMES} frames in {fuzz_s:.1f} s; sent {sent}; counters delta {d}")
        # every datagram arrived and was classified
        assert d["datagrams"] >= N_FRAMES, d
        # each invalid datagram was dropped (a CRC collision could let a handful through)
        assert d["datagrams_dropped"] >= invalid - 5, d
        assert d["datagrams_dropped"] <= invalid + 5, d
        reasons = ("drop_bad_crc", "drop_truncated", "drop_unknown_msg", "drop_bad_payload", "drop_incompat_flags")
        assert sum(d[k] for k in reasons) >= sent["mutated"] - 5, d
        assert all(d[k] > 0 for k in ("drop_bad_crc", "drop_truncated", "drop_unknown_msg")), d
        assert d["junk_bytes"] > 0
        # every NaN set-point decoded and was rejected, none applied
        assert d["rejected_values"] == sent["nan"], d
        assert d["drop_queue_full"] == 0, d
        # The control loop's deadline is a wall-clock figure: it is asserted only when
        # the control thread got SCHED_FIFO (its log says so). Without it the p99 jitter
        # on 2 shared cores is about 2 ms (README); the benchmark is benches/bridge_jitter.py.
        t = s["timing"]
        print(f"loop timing: {t}")
        if "at SCHED_FIFO priority" in b.log_text():
            assert t["jitter_p99_us"] < 1000, t
            # (this shared VM stalls every process for ~100 ms now and then: late ticks, not a miss per frame)
            assert t["late_ticks"] < 0.01 * t["ticks"], t
        else:
            print("jitter and late-tick asserts skipped: SCHED_FIFO was not granted to the control thread")
        gcs.close()
