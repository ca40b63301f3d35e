"""Endurance of the bridge's default controller (the dual-NN SMC): at --speed 5,
alternate offboard circles (r = 2 m, 1 m/s, position set-points) and a mission,
and check that the vehicle never crashes and keeps following.

CI flies ROTORSIM_ENDURANCE_S simulated seconds (default 120). The long run is

    ROTORSIM_ENDURANCE_S=1800 .venv/bin/pytest tests/python/test_bridge_endurance.py

(figure in docs/bridge.md)."""

import math
import os
import time

from bridge_helper import (
    MODE_OFFBOARD,
    Bridge,
    arm_and_takeoff,
    command,
    local_position,
    param_value,
    wait_mode,
    wait_msg,
)
from pymavlink import mavutil

mavlink = mavutil.mavlink

# 5x here: on a loaded 2-core machine pymavlink did not keep up with the 10x
# streams and missed the arming COMMAND_ACK; ROTORSIM_ENDURANCE_SPEED=10 for more
SPEED = float(os.environ.get("ROTORSIM_ENDURANCE_SPEED", "5"))
SIM_SECONDS = float(os.environ.get("ROTORSIM_ENDURANCE_S", "120"))
HOME = (47.397742, 8.545594)
CIRCLE_R, CIRCLE_V = 2.0, 1.0
LEG_S = 60.0  # simulated seconds per circle / mission leg


def _position_setpoint(m, n, e, d):
    mask = 0b110111111000  # position only
    m.mav.set_position_target_local_ned_send(0, 1, 1, mavlink.MAV_FRAME_LOCAL_NED, mask,
                                             n, e, d, 0, 0, 0, 0, 0, 0, 0, 0)


def _upload_mission(m, alt):
    dlat = 3.0 / 111_111.0  # ≈ 3 m
    dlon = 3.0 / (111_111.0 * math.cos(math.radians(HOME[0])))
    pts = [(HOME[0] + dlat, HOME[1]), (HOME[0] + dlat, HOME[1] + dlon),
           (HOME[0], HOME[1] + dlon), HOME]
    items = [mavlink.MAVLink_mission_item_int_message(
        1, 1, i, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, mavlink.MAV_CMD_NAV_WAYPOINT,
        0, 1, 0, 0, 0, math.nan, int(la * 1e7), int(lo * 1e7), alt, 0)
        for i, (la, lo) in enumerate(pts)]
    m.mav.mission_count_send(1, 1, len(items), 0)
    while True:
        r = wait_msg(m, ["MISSION_REQUEST_INT", "MISSION_ACK"], timeout=3)
        assert r is not None, "no mission request"
        if r.get_type() == "MISSION_ACK":
            assert r.type == mavlink.MAV_MISSION_ACCEPTED, r
            return
        m.mav.send(items[r.seq])


def _drain(m):
    """Drop the telemetry queued while set-points were streamed (else an ACK waits behind it)."""
    while m.recv_match(blocking=False) is not None:
        pass


def _param(m, name):
    """A parameter's value, re-requested as a ground station does when the answer is
    lost in the telemetry of a fast run (at 10x the streams are 10x denser)."""
    for _ in range(5):
        _drain(m)
        p = param_value(m, name)
        if p is not None:
            return p.param_value
    raise AssertionError(f"no PARAM_VALUE for {name}")


def _check(bridge):
    v = bridge.stats()["vehicle"]
    assert not v["crashed"], v
    assert v["flying"], v
    return v


def test_default_controller_flies_circles_and_missions():
    with Bridge(speed=SPEED) as b:
        m = b.connect()
        assert b.stats()["controller"] == "dual-nn-smc"
        alt = _param(m, "MIS_TAKEOFF_ALT")
        _drain(m)
        arm_and_takeoff(m)
        t0 = time.monotonic()
        while time.monotonic() - t0 < 30.0:  # HOLD may be reported before the climb
            v = b.stats()["vehicle"]
            if v["flying"] and abs(v["position_ned"][2] + alt) < 0.2:
                break
            time.sleep(0.2)
        _upload_mission(m, alt)
        worst = 0.0
        failsafes = 0
        t_start = _check(b)["t_sim"]
        leg = 0
        while _check(b)["t_sim"] - t_start < SIM_SECONDS:
            v0 = _check(b)["t_sim"]
            if leg % 2 == 0:
                # offboard circle centred so that it starts at the current position
                p = local_position(m)
                cn, ce = p.x - CIRCLE_R, p.y
                w = CIRCLE_V / CIRCLE_R
                t0 = time.monotonic()
                for _ in range(10):  # set-points before switching (PX4 rule)
                    _position_setpoint(m, p.x, p.y, p.z)
                    time.sleep(0.02)
                _drain(m)
                a = command(m, mavlink.MAV_CMD_DO_SET_MODE, 1, 6, 0)
                assert a is not None and a.result == 0, a
                t0 = time.monotonic()
                while True:
                    ts = (time.monotonic() - t0) * SPEED
                    if ts > LEG_S:
                        break
                    _position_setpoint(m, cn + CIRCLE_R * math.cos(w * ts),
                                       ce + CIRCLE_R * math.sin(w * ts), p.z)
                    time.sleep(0.01)  # 100 Hz wall = 20 Hz simulated at 5x (offboard loss: 1 s)
                _drain(m)
                # a late client (a loaded machine) may trip the offboard-loss failsafe
                # (HOLD): counted, it is not a controller failure; a crash is
                if wait_mode(m, MODE_OFFBOARD, 2.0) is None:
                    failsafes += 1
            else:
                _drain(m)
                a = command(m, mavlink.MAV_CMD_DO_SET_MODE, 1, 4, 4)
                assert a is not None and a.result == 0, a
                while _check(b)["t_sim"] - v0 < LEG_S:
                    time.sleep(0.2)
            v = _check(b)
            worst = max(worst, v["reference_error_m"])
            leg += 1
        v = _check(b)
        print(f"flew {v['t_sim'] - t_start:.0f} s simulated in {leg} legs, "
              f"last reference error {v['reference_error_m']:.3f} m, worst at leg ends {worst:.3f} m, "
              f"offboard-loss failsafes {failsafes}")
        assert worst < 1.0
        m.close()
