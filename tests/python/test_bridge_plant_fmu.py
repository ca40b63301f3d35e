"""`rotorsim bridge --plant-fmu`: the MAVLink vehicle flies a co-simulation plant
FMU (our own QuadrotorPlant, FMI 2.0, through the map of docs/plant-fmu.md)
instead of the native plant, seen by pymavlink: arm, take off, hold, land. The
plant's parameters live inside the FMU, so the RP_* parameters are refused; a
plant FMU that fails disarms the vehicle, which stays up and is restored by a
reboot."""
import math

import pytest

from bridge_helper import (
    MODE_HOLD,
    Bridge,
    arm_and_takeoff,
    command,
    param_value,
    wait_mode,
    wait_msg,
)
from fmu_helpers import ROOT, fmu
from pymavlink import mavutil
from test_plant_fmu import edited_map

mavlink = mavutil.mavlink
MAP = ROOT / "examples" / "plant-fmu" / "quadrotor-plant.toml"


def drain(m):
    while m.recv_match(blocking=False) is not None:
        pass


def statustext(m, needle, timeout=10.0):
    return wait_msg(m, "STATUSTEXT", lambda s: needle in s.text, timeout)


def hold_error(m, target_alt, seconds):
    """Worst 3-D distance [m] from (0, 0, -target_alt) NED over `seconds` of
    simulated time, from LOCAL_POSITION_NED, and the HIGHRES_IMU z readings."""
    worst, t_start, zacc = 0.0, None, []
    while True:
        x = m.recv_match(type=["LOCAL_POSITION_NED", "HIGHRES_IMU"], blocking=True, timeout=2.0)
        assert x is not None, "telemetry stopped"
        if x.get_type() == "HIGHRES_IMU":
            zacc.append(x.zacc)
            continue
        t = x.time_boot_ms * 1e-3
        t_start = t if t_start is None else t_start
        worst = max(worst, math.sqrt(x.x ** 2 + x.y ** 2 + (x.z + target_alt) ** 2))
        if t - t_start >= seconds:
            return worst, zacc


def test_bridge_flies_the_plant_fmu_arm_take_off_hold_land():
    plant = fmu("fmi2", "QuadrotorPlant")
    with Bridge("--plant-fmu", plant, "--map", str(MAP), speed=4.0) as b:
        m = b.connect()
        try:
            assert "plant FMU " in b.log_text(), b.log_text()
            alt = param_value(m, "MIS_TAKEOFF_ALT").param_value
            # HIGHRES_IMU at 50 Hz on this (GCS) link, where it is off by default
            a = command(m, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, mavlink.MAVLINK_MSG_ID_HIGHRES_IMU, 20_000)
            assert a is not None and a.result == 0, a
            arm_and_takeoff(m)
            drain(m)
            worst, zacc = hold_error(m, alt, 10.0)
            print(f"--plant-fmu hold at {alt} m: worst distance {worst * 100:.2f} cm over 10 s")
            assert worst < 0.1, worst
            # the accelerometer from the FMU's velocity states: -g on z in a hover
            assert zacc and all(abs(z + 9.81) < 0.2 for z in zacc[-20:]), zacc[-20:]
            # the plant's parameters are the FMU's own: RP_* is refused, and why
            old = param_value(m, "RP_MASS").param_value
            m.mav.param_set_send(1, 1, b"RP_MASS", old * 2, mavlink.MAV_PARAM_TYPE_REAL32)
            assert statustext(m, "RP_MASS") is not None
            assert param_value(m, "RP_MASS").param_value == pytest.approx(old)
            # land and disarm
            a = command(m, mavlink.MAV_CMD_NAV_LAND, 0, 0, 0, math.nan, math.nan, math.nan, math.nan)
            assert a is not None and a.result == 0, a
            hb = wait_msg(m, "HEARTBEAT", lambda h: not h.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED, 60.0)
            assert hb is not None, "never disarmed after landing"
            p = wait_msg(m, "LOCAL_POSITION_NED")
            assert -p.z < 0.05 and math.hypot(p.x, p.y) < 0.1, p
        finally:
            m.close()
    assert b.proc.returncode in (0, -15), b.log_text()


def test_a_failing_plant_fmu_disarms_the_vehicle_and_a_reboot_restores_it(tmp_path):
    # the FMU refuses a command beyond its input range: fmi2Error on the first
    # step with the rotors turning, i.e. at arming (idle speed)
    bad = edited_map(tmp_path, "bad", "omega1 = ", 'omega1 = { var = "omega1", scale = 1e6 }')
    plant = fmu("fmi2", "QuadrotorPlant")
    with Bridge("--plant-fmu", plant, "--map", str(bad), speed=4.0) as b:
        m = b.connect()
        try:
            for _ in range(2):
                a = command(m, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
                assert a is not None and a.result == 0, a
                s = statustext(m, "Plant fault")
                assert s is not None, b.log_text()
                assert "fmi2SetReal" in s.text or "fmi2DoStep" in s.text, s.text
                hb = wait_msg(m, "HEARTBEAT", lambda h: not h.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
                assert hb is not None, "still armed after the plant fault"
                # the vehicle stays up; a reboot resets the plant FMU
                a = command(m, mavlink.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 1)
                assert a is not None and a.result == 0, a
                assert wait_msg(m, "HEARTBEAT", timeout=5.0) is not None
                assert statustext(m, "Plant reset failed", timeout=1.0) is None
        finally:
            m.close()
        assert b.proc.poll() is None, "the bridge exited:\n" + b.log_text()
    assert "plant fault" in b.log_text()


@pytest.mark.parametrize("old, new, message", [
    ("theta = ", 'theta = { var = "thetaa" }', "map outputs.theta: the FMU has no variable `thetaa`"),
    ("z = ", None, "map outputs.z: missing"),
])
def test_a_bad_map_stops_the_bridge_before_it_binds_naming_the_variable(tmp_path, old, new, message):
    bad = edited_map(tmp_path, "bad", old, new)
    plant = fmu("fmi2", "QuadrotorPlant")
    with Bridge("--plant-fmu", plant, "--map", str(bad)) as b:
        rc = b.proc.wait(timeout=20)
        log = b.log_text()
    assert rc != 0 and message in log, log
    assert "link 0 -> udp" not in log, "sockets were bound before the map was checked"
