"""The MAVLink bridge seen by pymavlink: identity, streams, parameters,
missions, commands, offboard and its failsafe, security.

Every test starts its own bridge on its own free ports (no shared state, no order
dependence). Rates and timeouts are measured in simulated time, from the
time_boot_ms stamps of the bridge's own telemetry, with the bridge at `--speed`
> 1 to keep the suite short; wall-clock figures (ACK latency, loop jitter) are
benchmarks (benches/bridge_jitter.py), not asserted here."""

import math
import struct
import time

import pytest

from bridge_helper import (
    MODE_HOLD,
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

RESULT_ACCEPTED, RESULT_DENIED, RESULT_UNSUPPORTED = 0, 2, 3


def _bridge(request, default_speed):
    """A fresh bridge per test; `@pytest.mark.bridge_speed(x)` overrides the speed."""
    mark = request.node.get_closest_marker("bridge_speed")
    return Bridge(speed=mark.args[0] if mark else default_speed)


@pytest.fixture
def bridge(request):
    with _bridge(request, 4.0) as b:
        yield b


@pytest.fixture
def gcs(bridge):
    m = bridge.connect()
    yield m
    m.close()


def sim_time(msg):
    """Simulated seconds of a stamped telemetry message, else None."""
    if hasattr(msg, "time_boot_ms"):
        return msg.time_boot_ms * 1e-3
    if hasattr(msg, "time_usec") and msg.get_type() != "HOME_POSITION":
        return msg.time_usec * 1e-6
    return None


def wait_sim(m, seconds, timeout=30.0):
    """Read (and drop) telemetry until `seconds` of simulated time have passed."""
    t_start = None
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        x = m.recv_match(type="ATTITUDE", blocking=True, timeout=0.5)
        if x is None:
            continue
        t_start = sim_time(x) if t_start is None else t_start
        if sim_time(x) - t_start >= seconds:
            return sim_time(x)
    raise TimeoutError(f"{seconds} s of simulated time did not pass")


def test_heartbeat_identity(gcs):
    hb = wait_msg(gcs, "HEARTBEAT")
    src = hb.get_srcSystem(), hb.get_srcComponent()
    assert src == (1, 1)
    assert hb.type == mavlink.MAV_TYPE_QUADROTOR
    assert hb.autopilot == mavlink.MAV_AUTOPILOT_PX4
    assert hb.base_mode & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    assert not hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    assert hb.custom_mode == MODE_HOLD
    # honest identity: AUTOPILOT_VERSION on request says rotorsim
    a = command(gcs, mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    assert a.result == RESULT_ACCEPTED
    av = wait_msg(gcs, "AUTOPILOT_VERSION")
    assert bytes(av.flight_custom_version) == b"rotorsim"
    assert av.vendor_id == 0x5253
    caps = av.capabilities
    for c in ("MISSION_INT", "COMMAND_INT", "PARAM_ENCODE_BYTEWISE", "MAVLINK2",
              "SET_ATTITUDE_TARGET", "SET_POSITION_TARGET_LOCAL_NED"):
        assert caps & getattr(mavlink, "MAV_PROTOCOL_CAPABILITY_" + c), c


# a part of PX4's normal-mode (GCS link) table; every stream of both links is
# checked in test_bridge_telemetry.py
RATES = {
    "HEARTBEAT": 1.0, "SYS_STATUS": 1.0, "EXTENDED_SYS_STATE": 1.0, "GPS_RAW_INT": 5.0,
    "MISSION_CURRENT": 1.0, "HOME_POSITION": 0.5, "BATTERY_STATUS": 0.5,
    "GLOBAL_POSITION_INT": 5.0, "LOCAL_POSITION_NED": 1.0, "VFR_HUD": 4.0,
    "ATTITUDE": 15.0, "ATTITUDE_QUATERNION": 10.0,
}


def test_stream_rates(gcs):
    """Counts over 20 s of simulated time (bridge at 4x): each stream gives its
    rate x 20 messages, within one message (the window edges are placed by the
    15 Hz ATTITUDE stamps, so a message of an edge tick may fall either side)."""
    window = 20.0
    window_ms = 20_000
    counts = {k: 0 for k in RATES}
    t_start = t_now = None  # ms
    t0 = time.monotonic()
    while time.monotonic() - t0 < 30.0:
        m = gcs.recv_match(type=list(RATES), blocking=True, timeout=0.5)
        if m is None:
            continue
        if m.get_type() == "ATTITUDE":
            t_now = m.time_boot_ms
            if t_start is None:
                t_start = t_now
        if t_start is None:
            continue
        # (stamps are truncated to whole ms: half an ATTITUDE period of slack)
        if t_now - t_start >= window_ms - 50:
            break
        counts[m.get_type()] += 1
    assert t_start is not None and t_now - t_start >= window_ms - 50, "window not covered"
    print(f"counts over {window} s simulated: {counts}")
    for name, hz in RATES.items():
        assert abs(counts[name] - hz * window) <= 1, f"{name}: {counts[name]} in {window} s, expected {hz * window:.0f}"
    sys_status = wait_msg(gcs, "SYS_STATUS")
    for bit in ("SENSOR_3D_GYRO", "SENSOR_3D_ACCEL", "SENSOR_3D_MAG", "SENSOR_GPS", "PREARM_CHECK", "GEOFENCE"):
        f = getattr(mavlink, "MAV_SYS_STATUS_" + bit)
        assert sys_status.onboard_control_sensors_health & f, bit
    assert 0 < sys_status.battery_remaining <= 100


def _f2i(v):
    return struct.unpack("<i", struct.pack("<f", v))[0]


def _i2f(i):
    return struct.unpack("<f", struct.pack("<i", i))[0]


def test_param_list_and_set_with_echo(gcs):
    gcs.mav.param_request_list_send(1, 1)
    got = {}
    count = None
    t0 = time.monotonic()
    while time.monotonic() - t0 < 10 and (count is None or len(got) < count):
        p = gcs.recv_match(type="PARAM_VALUE", blocking=True, timeout=1)
        if p is not None:
            count = p.param_count
            got[p.param_index] = p
    assert count and len(got) == count, f"{len(got)} of {count}"
    names = {p.param_id for p in got.values()}
    for n in ("MIS_TAKEOFF_ALT", "COM_OF_LOSS_T", "RTL_RETURN_ALT", "NAV_DLL_ACT", "RC_FK_X", "RP_MASS", "RC_K_GAMMA_THETA"):
        assert n in names, n
    assert all(len(n) <= 16 for n in names)

    # REAL32 set and echo
    gcs.mav.param_set_send(1, 1, b"MIS_TAKEOFF_ALT", 3.0, mavlink.MAV_PARAM_TYPE_REAL32)
    e = wait_msg(gcs, "PARAM_VALUE", lambda p: p.param_id == "MIS_TAKEOFF_ALT")
    assert e.param_value == pytest.approx(3.0) and e.param_type == mavlink.MAV_PARAM_TYPE_REAL32
    # INT32, byte-wise encoding
    gcs.mav.param_set_send(1, 1, b"COM_DL_LOSS_T", _i2f(12), mavlink.MAV_PARAM_TYPE_INT32)
    e = wait_msg(gcs, "PARAM_VALUE", lambda p: p.param_id == "COM_DL_LOSS_T")
    assert e.param_type == mavlink.MAV_PARAM_TYPE_INT32 and _f2i(e.param_value) == 12
    # a controller gain from the variable table, applied live and read back
    gcs.mav.param_set_send(1, 1, b"RC_FK_X", 120.0, mavlink.MAV_PARAM_TYPE_REAL32)
    e = wait_msg(gcs, "PARAM_VALUE", lambda p: p.param_id == "RC_FK_X")
    assert e.param_value == pytest.approx(120.0)
    assert param_value(gcs, "RC_FK_X").param_value == pytest.approx(120.0)
    # out of range: refused, the echo carries the unchanged value
    gcs.mav.param_set_send(1, 1, b"RP_MASS", -1.0, mavlink.MAV_PARAM_TYPE_REAL32)
    e = wait_msg(gcs, "PARAM_VALUE", lambda p: p.param_id == "RP_MASS")
    assert e.param_value == pytest.approx(0.486)


def test_refused_param_set_tells_the_ground_station_why(bridge, gcs):
    """A refused PARAM_SET echoes the unchanged value and says why in a STATUSTEXT
    (severity ERROR), as the bridge's log does."""
    before = bridge.stats()["counters"]["rejected_values"]
    gcs.mav.param_set_send(1, 1, b"RP_MASS", -2.0, mavlink.MAV_PARAM_TYPE_REAL32)
    st = wait_msg(gcs, "STATUSTEXT", lambda t: t.text.startswith("RP_MASS"), timeout=5)
    assert st is not None, "no STATUSTEXT for the refused PARAM_SET"
    assert st.text == "RP_MASS=-2 refused: range [0.001, 1000]", st.text
    assert st.severity == mavlink.MAV_SEVERITY_ERROR
    e = wait_msg(gcs, "PARAM_VALUE", lambda p: p.param_id == "RP_MASS", timeout=5)
    assert e is not None and e.param_value == pytest.approx(0.486)
    # NaN, and a name the vehicle does not have
    gcs.mav.param_set_send(1, 1, b"RC_FK_X", math.nan, mavlink.MAV_PARAM_TYPE_REAL32)
    st = wait_msg(gcs, "STATUSTEXT", lambda t: t.text.startswith("RC_FK_X"), timeout=5)
    assert st is not None and "not a number" in st.text, st
    gcs.mav.param_set_send(1, 1, b"RP_MASX", 1.0, mavlink.MAV_PARAM_TYPE_REAL32)
    st = wait_msg(gcs, "STATUSTEXT", lambda t: "RP_MASX" in t.text, timeout=5)
    assert st is not None and st.text == "PARAM_SET: no parameter RP_MASX", st
    # an accepted value sends no complaint
    gcs.mav.param_set_send(1, 1, b"RP_MASS", 0.5, mavlink.MAV_PARAM_TYPE_REAL32)
    e = wait_msg(gcs, "PARAM_VALUE", lambda p: p.param_id == "RP_MASS", timeout=5)
    assert e is not None and e.param_value == pytest.approx(0.5)
    # the counters reach --stats within its once-a-second rewrite
    t0 = time.monotonic()
    while bridge.stats()["counters"]["rejected_values"] < before + 3 and time.monotonic() - t0 < 5:
        time.sleep(0.2)
    assert bridge.stats()["counters"]["rejected_values"] == before + 3


def _item(seq, cmd, lat, lon, alt, mission_type=0):
    return mavlink.MAVLink_mission_item_int_message(
        1, 1, seq, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, cmd, 0, 1,
        0, 0, 0, math.nan, int(lat * 1e7), int(lon * 1e7), alt, mission_type)


def upload(m, items, mission_type=0):
    m.mav.mission_count_send(1, 1, len(items), mission_type)
    while True:
        r = wait_msg(m, ["MISSION_REQUEST_INT", "MISSION_ACK"], timeout=3)
        assert r is not None, "no request"
        if r.get_type() == "MISSION_ACK":
            return r
        assert r.mission_type == mission_type
        m.mav.send(items[r.seq])


def download(m, mission_type=0):
    m.mav.mission_request_list_send(1, 1, mission_type)
    c = wait_msg(m, "MISSION_COUNT", lambda c: c.mission_type == mission_type, timeout=3)
    assert c is not None
    out = []
    for seq in range(c.count):
        m.mav.mission_request_int_send(1, 1, seq, mission_type)
        it = wait_msg(m, "MISSION_ITEM_INT", lambda i: i.seq == seq, timeout=3)
        assert it is not None
        out.append(it)
    m.mav.mission_ack_send(1, 1, 0, mission_type)
    return out


def test_mission_round_trip(gcs):
    lat, lon = 47.397742, 8.545594
    items = [
        _item(0, mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 3.0),
        _item(1, mavlink.MAV_CMD_NAV_WAYPOINT, lat + 2e-5, lon, 3.0),
        _item(2, mavlink.MAV_CMD_NAV_WAYPOINT, lat + 2e-5, lon + 3e-5, 4.0),
    ]
    ack = upload(gcs, items)
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED
    back = download(gcs)
    assert [(i.seq, i.command, i.x, i.y, i.z, i.frame) for i in back] == [
        (i.seq, i.command, i.x, i.y, i.z, i.frame) for i in items]
    # mission types are kept apart: the fence list is still empty
    assert download(gcs, mission_type=1) == []


def test_unknown_command_unsupported(gcs):
    a = command(gcs, 31999, 1, 2, 3)
    assert a is not None and a.result == RESULT_UNSUPPORTED
    # every duplicate is acknowledged too
    for _ in range(3):
        a = command(gcs, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, mavlink.MAVLINK_MSG_ID_ATTITUDE, 0)
        assert a is not None and a.result == RESULT_ACCEPTED


def test_offboard_refused_without_setpoints(gcs):
    # PX4 answers a mode it cannot switch to TEMPORARILY_REJECTED
    a = command(gcs, mavlink.MAV_CMD_DO_SET_MODE, 1, 6, 0)
    assert a is not None and a.result == mavlink.MAV_RESULT_TEMPORARILY_REJECTED
    assert wait_msg(gcs, "HEARTBEAT").custom_mode != MODE_OFFBOARD


def test_allow_list_refuses_unknown_ids(bridge, gcs):
    gcs.mav.srcSystem, gcs.mav.srcComponent = 42, 42
    try:
        a = command(gcs, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    finally:
        gcs.mav.srcSystem, gcs.mav.srcComponent = 255, 190
    assert a is not None and a.result == RESULT_DENIED
    assert not wait_msg(gcs, "HEARTBEAT").base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    assert bridge.counter("refused_not_allowed", 1) >= 1


def test_takeoff_with_nan_altitude(gcs):
    alt = param_value(gcs, "MIS_TAKEOFF_ALT").param_value
    assert alt == pytest.approx(2.5), "the default, whatever ran before"
    arm_and_takeoff(gcs)
    wait_sim(gcs, 3.0)
    p = local_position(gcs)
    assert -p.z == pytest.approx(alt, abs=0.1), p
    assert math.hypot(p.x, p.y) < 0.1
    es = wait_msg(gcs, "EXTENDED_SYS_STATE")
    assert es.landed_state == mavlink.MAV_LANDED_STATE_IN_AIR


def _hold_setpoint(m, n, e, d):
    mask = 0b110111111000  # position only
    m.mav.set_position_target_local_ned_send(0, 1, 1, mavlink.MAV_FRAME_LOCAL_NED, mask,
                                             n, e, d, 0, 0, 0, 0, 0, 0, 0, 0)


def _offboard_holding(m):
    """Arm, take off, stream position set-points, switch to OFFBOARD; the target."""
    arm_and_takeoff(m)
    p = local_position(m)
    target = (p.x, p.y, p.z)
    t0 = time.monotonic()
    while time.monotonic() - t0 < 0.5:
        _hold_setpoint(m, *target)
        time.sleep(0.02)
    a = command(m, mavlink.MAV_CMD_DO_SET_MODE, 1, 6, 0)
    assert a is not None and a.result == RESULT_ACCEPTED
    t0 = time.monotonic()
    seen = False
    while time.monotonic() - t0 < 1.5 and not seen:
        _hold_setpoint(m, *target)
        hb = m.recv_match(type="HEARTBEAT", blocking=True, timeout=0.02)
        seen = hb is not None and hb.custom_mode == MODE_OFFBOARD
    assert seen, "never in OFFBOARD"
    return target


def _drain(m):
    """Every message already received; the latest ATTITUDE among them (or None)."""
    last = None
    while True:
        x = m.recv_match(blocking=False)
        if x is None:
            return last
        if x.get_type() == "ATTITUDE":
            last = x


@pytest.mark.bridge_speed(2.0)
def test_offboard_loss_failsafe(gcs):
    """HOLD follows the last set-point after COM_OF_LOSS_T = 1 s of simulated time.

    The clock is the bridge's ATTITUDE stream, raised to 100 Hz. The last set-point
    is sent right after the newest ATTITUDE (stamp t_last), so the bridge receives it
    at or after t_last; HOLD is stamped by the ATTITUDE that follows its heartbeat.
    Measured 1.01-1.02 s (one 10 ms ATTITUDE period above the timeout)."""
    a = command(gcs, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, mavlink.MAVLINK_MSG_ID_ATTITUDE, 10_000)
    assert a is not None and a.result == RESULT_ACCEPTED
    target = _offboard_holding(gcs)
    timeout = param_value(gcs, "COM_OF_LOSS_T").param_value
    assert timeout == pytest.approx(1.0)
    for attempt in range(10):
        # keep the stream alive, then send the last set-point just after a fresh stamp
        _hold_setpoint(gcs, *target)
        att = wait_msg(gcs, "ATTITUDE", timeout=2)
        last = _drain(gcs) or att
        w0 = time.monotonic()
        _hold_setpoint(gcs, *target)
        if time.monotonic() - w0 < 0.002:  # no stall between the stamp and the send
            break
    t_last = sim_time(last)
    hold_seen = False
    t_hold = None
    t0 = time.monotonic()
    while time.monotonic() - t0 < 5.0:
        x = gcs.recv_match(type=["HEARTBEAT", "ATTITUDE"], blocking=True, timeout=0.5)
        if x is None:
            continue
        if x.get_type() == "HEARTBEAT" and x.custom_mode == MODE_HOLD:
            hold_seen = True
        elif x.get_type() == "ATTITUDE" and hold_seen:
            t_hold = sim_time(x)
            break
    assert hold_seen and t_hold is not None, "no failsafe"
    dt = t_hold - t_last
    print(f"failsafe after {dt:.3f} s simulated (COM_OF_LOSS_T {timeout} s)")
    assert timeout <= dt <= timeout + 0.05, f"failsafe after {dt:.3f} s simulated"


def test_geofence_rejects_far_setpoint(bridge, gcs):
    arm_and_takeoff(gcs)
    before = bridge.stats()["counters"]["rejected_fence"]
    _hold_setpoint(gcs, 500.0, 0.0, -3.0)  # 500 m North: outside GF_MAX_HOR_DIST (200 m)
    st = wait_msg(gcs, "STATUSTEXT", lambda t: "Geofence" in t.text, timeout=3)
    assert st is not None
    time.sleep(1.2)
    assert bridge.stats()["counters"]["rejected_fence"] == before + 1


@pytest.mark.bridge_speed(2.0)
def test_attitude_target_offboard(gcs):
    """SET_ATTITUDE_TARGET counts as a live set-point stream; level attitude, altitude held."""
    arm_and_takeoff(gcs)
    z0 = local_position(gcs).z
    mask = 0b01000111  # ignore body rates and throttle: the altitude loop keeps the thrust

    def send():
        gcs.mav.set_attitude_target_send(0, 1, 1, mask, [1, 0, 0, 0], 0, 0, 0, 0.5)

    t0 = time.monotonic()
    while time.monotonic() - t0 < 0.5:
        send()
        time.sleep(0.02)
    a = command(gcs, mavlink.MAV_CMD_DO_SET_MODE, 1, 6, 0)
    assert a is not None and a.result == RESULT_ACCEPTED
    t0 = time.monotonic()
    while time.monotonic() - t0 < 1.0:  # 2 s simulated at 2x
        send()
        time.sleep(0.02)
    att = wait_msg(gcs, "ATTITUDE")
    assert abs(att.roll) < 0.05 and abs(att.pitch) < 0.05
    assert abs(local_position(gcs).z - z0) < 0.2
    assert wait_mode(gcs, MODE_HOLD, timeout=3.0) is not None  # stream stopped: failsafe


def test_every_command_is_acknowledged_in_order(gcs):
    """400 COMMAND_LONGs while hovering, each answered by its COMMAND_ACK before the
    next is sent. (The latency is a wall-clock figure: benches/bridge_jitter.py.)"""
    arm_and_takeoff(gcs)
    lat = []
    for i in range(400):
        t0 = time.perf_counter()
        gcs.mav.command_long_send(1, 1, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, i & 0xff,
                                  mavlink.MAVLINK_MSG_ID_ATTITUDE, 0, 0, 0, 0, 0, 0)
        a = wait_msg(gcs, "COMMAND_ACK", lambda a: a.command == mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, timeout=3)
        assert a is not None, f"command {i} not acknowledged"
        assert a.result == RESULT_ACCEPTED
        lat.append((time.perf_counter() - t0) * 1e3)
    lat.sort()
    print(f"COMMAND_ACK (information only): p50 {lat[200]:.3f} ms, max {lat[-1]:.3f} ms")
    p = local_position(gcs)
    assert math.hypot(p.x, p.y) < 0.1, "still hovering"


def test_rtl_lands_and_disarms(gcs):
    arm_and_takeoff(gcs)
    gcs.mav.param_set_send(1, 1, b"RTL_RETURN_ALT", 3.5, mavlink.MAV_PARAM_TYPE_REAL32)
    assert wait_msg(gcs, "PARAM_VALUE", lambda p: p.param_id == "RTL_RETURN_ALT") is not None
    a = command(gcs, mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH)
    assert a is not None and a.result == RESULT_ACCEPTED
    assert wait_mode(gcs, (4 << 16) | (5 << 24), timeout=3) is not None
    es = wait_msg(gcs, "EXTENDED_SYS_STATE", lambda e: e.landed_state == mavlink.MAV_LANDED_STATE_ON_GROUND, timeout=30)
    assert es is not None
    hb = wait_msg(gcs, "HEARTBEAT", lambda h: not h.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED, timeout=10)
    assert hb is not None, "no automatic disarm after landing"
    p = local_position(gcs)
    assert math.hypot(p.x, p.y) < 0.3 and abs(p.z) < 0.05


def test_gcs_link_loss_lands():
    with Bridge("--gcs-loss", "land", speed=4.0) as b:
        m = b.connect()
        t0 = time.monotonic()
        while time.monotonic() - t0 < 0.5:
            m.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            time.sleep(0.1)
        arm_and_takeoff(m)
        # no more GCS heartbeats: after COM_DL_LOSS_T (10 s simulated) it lands
        st = wait_msg(m, "STATUSTEXT", lambda t: "GCS link lost" in t.text, timeout=10)
        assert st is not None and "landing" in st.text
        assert wait_mode(m, (4 << 16) | (6 << 24), timeout=3) is not None
        m.close()


KEY = bytes(range(32))


@pytest.mark.parametrize("source", ["env", "file"])
def test_signing_unsigned_arm_refused_signed_accepted(source, tmp_path):
    args, env = [], {}
    state = tmp_path / "signing-state"
    if source == "env":
        env = {"ROTORSIM_SIGNING_KEY": KEY.hex()}
    else:
        (tmp_path / "key").write_text(KEY.hex() + "\n")
        args = ["--signing-key-file", str(tmp_path / "key"), "--signing-state", str(state)]
    with Bridge(*args, env=env, speed=4.0) as b:
        m = b.connect()
        a = command(m, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        assert a is not None and a.result == RESULT_DENIED
        # a wrong key is not even answered (dropped, counted)
        m.setup_signing(bytes(32), sign_outgoing=True)
        assert command(m, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1, timeout=1.5) is None
        m.setup_signing(KEY, sign_outgoing=True)
        a = command(m, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        assert a is not None and a.result == RESULT_ACCEPTED
        hb = wait_msg(m, "HEARTBEAT", lambda h: h.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
        assert hb is not None
        b.counter("signed_ok", 1)
        c = b.stats()["counters"]
        assert c["refused_unsigned"] >= 1 and c["drop_bad_signature"] >= 1 and c["signed_ok"] >= 1
        m.close()
        b.stop()
        log = b.log_text()
        assert KEY.hex() not in log and "signing on" in log
    if source == "file":
        # the newest accepted signature timestamp survives the restart (replay protection)
        assert int(state.read_text()) > 0


def test_non_default_controller_flies():
    """`--controller pd`: its gains are the RC_* parameters, and it takes off and hovers."""
    with Bridge("--controller", "pd", speed=4.0) as b:
        m = b.connect()
        try:
            kp = param_value(m, "RC_KP_ATT")
            assert kp is not None and kp.param_value == pytest.approx(400.0), "PD's attitude gain"
            assert param_value(m, "RC_FK_X", timeout=1.5) is None, "no dual-NN SMC gain"
            arm_and_takeoff(m)
            wait_sim(m, 2.0)
            p = local_position(m)
            alt = param_value(m, "MIS_TAKEOFF_ALT").param_value
            assert abs(-p.z - alt) < 0.1 and math.hypot(p.x, p.y) < 0.1, p
        finally:
            m.close()
