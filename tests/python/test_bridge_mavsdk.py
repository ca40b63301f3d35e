"""The MAVLink bridge flown by MAVSDK-Python 4.1.0 (the libcmavsdk wheel).

1. The README's offboard example (examples/offboard.py) runs as it is: health,
   arm, take-off, offboard position leg and velocity leg (0.3 m / 0.3 m/s from
   telemetry), stop offboard and hold, land, automatic disarm.
2. Discovery as PX4, telemetry, parameters, mission upload/download, take-off
   to MIS_TAKEOFF_ALT, mission start with every item reached, land, disarm.

Both run at 2x real time (--speed 2)."""

import asyncio
import math
import subprocess
import sys
import time

from bridge_helper import REPO, Bridge, destroy, run_with_log, until
from mavsdk.asyncio import Autopilot, ComponentType, Configuration, Mavsdk
from mavsdk.asyncio.plugins.action import ActionAsync
from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync
from mavsdk.asyncio.plugins.param import ParamAsync
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
from mavsdk.plugins.mission_raw import MissionItem
from mavsdk.plugins.telemetry import FlightMode

SPEED = 2.0


def test_readme_offboard_example_runs():
    with Bridge(speed=SPEED) as b:
        r = subprocess.run(
            [sys.executable, str(REPO / "examples" / "offboard.py"), "--url", f"udpin://127.0.0.1:{b.api_port}"],
            capture_output=True, text=True, timeout=150)
        print(r.stdout)
        assert r.returncode == 0, r.stdout + r.stderr[-3000:] + b.log_text()[-3000:]
        assert "position leg reached" in r.stdout and "landed and disarmed" in r.stdout


def item(seq, cmd, lat, lon, alt):
    # MAV_FRAME_GLOBAL_RELATIVE_ALT_INT = 6, mission type 0
    return MissionItem(seq, 6, cmd, 1 if seq == 0 else 0, 1, 0.0, 0.0, 0.0, math.nan,
                       int(lat * 1e7), int(lon * 1e7), alt, 0)


async def flight(port):
    mavsdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    try:
        await _flight(mavsdk, port)
    finally:
        await destroy(mavsdk)


async def _flight(mavsdk, port):
    await mavsdk.add_any_connection(f"udpin://127.0.0.1:{port}")
    drone = await mavsdk.first_autopilot(timeout_s=15)
    assert drone is not None, "no autopilot discovered"
    assert await drone.autopilot_type() == Autopilot.PX4
    action, tel, param, mission = ActionAsync(drone), TelemetryAsync(drone), ParamAsync(drone), MissionRawAsync(drone)

    async def health_ok():
        return await tel.health_all_ok()

    await until(health_ok, 20, "health all OK")
    h = await tel.health()
    assert h.is_gyrometer_calibration_ok and h.is_global_position_ok and h.is_home_position_ok and h.is_armable

    # telemetry
    pos = await tel.position()
    assert abs(pos.latitude_deg - 47.397742) < 1e-4 and abs(pos.longitude_deg - 8.545594) < 1e-4
    assert abs(pos.relative_altitude_m) < 0.1
    att = await tel.attitude_euler()
    assert abs(att.roll_deg) < 1 and abs(att.pitch_deg) < 1
    bat = await tel.battery()
    assert 0.9 < bat.remaining_percent <= 100.0 and bat.voltage_v > 10.0
    assert await tel.in_air() is False and await tel.armed() is False
    assert await tel.flight_mode() == FlightMode.HOLD

    # parameters: read, write, read back
    assert abs(await param.get_param_float("MIS_TAKEOFF_ALT") - 2.5) < 1e-6
    await param.set_param_float("MIS_TAKEOFF_ALT", 3.0)
    assert abs(await param.get_param_float("MIS_TAKEOFF_ALT") - 3.0) < 1e-6
    await param.set_param_int("COM_DL_LOSS_T", 15)
    assert await param.get_param_int("COM_DL_LOSS_T") == 15

    # mission upload and download
    lat, lon = 47.397742, 8.545594
    items = [
        item(0, 22, lat, lon, 3.0),                # NAV_TAKEOFF
        item(1, 16, lat + 3e-5, lon, 3.0),         # NAV_WAYPOINT ~3.3 m North
        item(2, 16, lat + 3e-5, lon + 4e-5, 3.5),  # NAV_WAYPOINT ~3 m East
    ]
    await mission.upload_mission(items)
    back = await mission.download_mission()
    assert [(i.command, i.x, i.y, round(i.z, 3)) for i in back] == [(i.command, i.x, i.y, round(i.z, 3)) for i in items]

    # arm, take off to MIS_TAKEOFF_ALT
    await action.arm()
    await action.takeoff()

    async def at_alt():
        p = await tel.position()
        return abs(p.relative_altitude_m - 3.0) < 0.3 and await tel.flight_mode() == FlightMode.HOLD

    await until(at_alt, 40, "take-off to MIS_TAKEOFF_ALT")
    assert await tel.in_air() is True and await tel.armed() is True

    # mission: every item reached
    reached = []

    async def watch():
        async for p in mission.subscribe_mission_progress():
            reached.append((p.current, p.total))
            if p.total and p.current >= p.total:
                return

    watcher = asyncio.ensure_future(watch())
    await mission.start_mission()

    async def finished():
        return await mission.is_mission_finished()

    await until(finished, 60, "mission finished")
    await asyncio.wait_for(watcher, 10)
    assert reached[-1] == (3, 3), reached
    p = await tel.position()
    assert abs(p.relative_altitude_m - 3.5) < 0.3

    # land and disarm
    await action.land()

    async def landed():
        return not await tel.in_air()

    await until(landed, 40, "landed")

    async def disarmed():
        return not await tel.armed()

    await until(disarmed, 20, "auto-disarm")


def test_mavsdk_discovery_telemetry_params_mission_land():
    with Bridge(speed=SPEED) as b:
        run_with_log(b, flight(b.api_port), 200)


async def two_clients(b):
    """MAVSDK on the API link flies; pymavlink on the GCS link watches and talks."""
    from bridge_helper import MODE_HOLD, param_value, wait_msg
    from pymavlink import mavutil
    mav = mavutil.mavlink
    gcs = b.connect()  # pymavlink, GCS link
    mavsdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    try:
        await mavsdk.add_any_connection(f"udpin://127.0.0.1:{b.api_port}")
        drone = await mavsdk.first_autopilot(timeout_s=15)
        assert drone is not None, "no autopilot discovered"
        action, tel, param = ActionAsync(drone), TelemetryAsync(drone), ParamAsync(drone)

        async def health_ok():
            return await tel.health_all_ok()

        await until(health_ok, 20, "health all OK")
        # a parameter set by pymavlink on the GCS link is what MAVSDK reads on the API link
        gcs.mav.param_set_send(1, 1, b"MIS_TAKEOFF_ALT", 3.0, mav.MAV_PARAM_TYPE_REAL32)
        assert wait_msg(gcs, "PARAM_VALUE", lambda p: p.param_id == "MIS_TAKEOFF_ALT") is not None
        assert abs(await param.get_param_float("MIS_TAKEOFF_ALT") - 3.0) < 1e-6
        # and one set by MAVSDK is what pymavlink reads
        await param.set_param_int("COM_DL_LOSS_T", 14)
        assert param_value(gcs, "COM_DL_LOSS_T") is not None
        # MAVSDK arms and takes off; pymavlink sees it armed and at altitude
        await action.arm()
        await action.takeoff()
        loop = asyncio.get_running_loop()
        armed = await loop.run_in_executor(None, lambda: wait_msg(
            gcs, "HEARTBEAT", lambda h: h.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED, 10))
        assert armed is not None, "pymavlink never saw the vehicle armed"

        async def at_alt():
            p = await tel.position()
            return abs(p.relative_altitude_m - 3.0) < 0.2 and await tel.flight_mode() == FlightMode.HOLD

        await until(at_alt, 40, "take-off to 3 m (MAVSDK)")
        hold = await loop.run_in_executor(None, lambda: wait_msg(
            gcs, "HEARTBEAT", lambda h: h.custom_mode == MODE_HOLD, 5))
        assert hold is not None
        lp = await loop.run_in_executor(None, lambda: wait_msg(gcs, "LOCAL_POSITION_NED", timeout=5))
        assert lp is not None and abs(-lp.z - 3.0) < 0.2, lp
        # pymavlink lands it; MAVSDK sees the landing and the automatic disarm
        gcs.mav.command_long_send(1, 1, mav.MAV_CMD_NAV_LAND, 0, 0, 0, 0, math.nan, math.nan, math.nan, math.nan)

        async def disarmed():
            return not await tel.in_air() and not await tel.armed()

        await until(disarmed, 60, "landed and disarmed (seen by MAVSDK)")
    finally:
        gcs.close()
        await destroy(mavsdk)


def test_two_clients_at_once_mavsdk_api_and_pymavlink_gcs():
    with Bridge(speed=SPEED) as b:
        run_with_log(b, two_clients(b), 150)
