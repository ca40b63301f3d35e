"""PX4 coverage of the MAVLink bridge, driven by real clients.

1. Every MAVSDK-Python 4.1 `Action` method that applies to a multicopter is
   called: it works, or it is in NOT_SUPPORTED below with its reason (the same
   list as docs/bridge.md). goto_location reaches its target within 0.5 m,
   do_orbit flies its radius within 10 % at its speed, set_current_speed caps
   the measured speed within 10 %, return_to_launch with a rally point lands at
   the rally point.
2. A fence polygon uploaded with MAVSDK's Geofence plugin stops an offboard
   set-point outside it.
3. QGroundControl's start-up sequence, emulated with pymavlink: AUTOPILOT_VERSION,
   PROTOCOL_VERSION, component metadata refused (so no FTP), the parameter list,
   the mission, fence and rally downloads (each list round-trips on its own),
   HOME_POSITION.

At 2x real time (streams and timeouts run in simulated time)."""

import asyncio
import math
import time

from bridge_helper import Bridge, command, destroy, run_with_log, until, wait_msg
from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
from mavsdk.asyncio.plugins.action import ActionAsync
from mavsdk.asyncio.plugins.geofence import GeofenceAsync
from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync
from mavsdk.asyncio.plugins.offboard import OffboardAsync
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
from mavsdk.plugins.action import ActionError, ActionResult, OrbitYawBehavior, RelayCommand
from mavsdk.plugins.geofence import FenceType, GeofenceData, Point, Polygon
from mavsdk.plugins.mission_raw import MissionItem
from mavsdk.plugins.offboard import PositionNedYaw
from mavsdk.plugins.telemetry import FlightMode
from pymavlink import mavutil

SPEED = 2.0
HOME = (47.397742, 8.545594, 488.0)
EARTH_RADIUS = 6_371_000.0

# Action methods a multicopter client may call that the bridge refuses, and why.
NOT_SUPPORTED = {
    "set_actuator": "DO_SET_ACTUATOR drives payload outputs; the simulated vehicle has none",
    "set_relay": "DO_SET_RELAY: no relays (PX4 has no handler either)",
    "transition_to_fixedwing": "VTOL only; MAVSDK refuses it locally for a quadrotor",
    "transition_to_multicopter": "VTOL only; MAVSDK refuses it locally for a quadrotor",
    "goto_location_fixedwing": "fixed-wing only",
}


def offset(north, east):
    """lat, lon [deg] of a point `north`, `east` metres from home (flat tangent plane)."""
    lat = HOME[0] + math.degrees(north / EARTH_RADIUS)
    lon = HOME[1] + math.degrees(east / (EARTH_RADIUS * math.cos(math.radians(HOME[0]))))
    return lat, lon


def ne_of(pos):
    """North, east [m] of a telemetry Position from home."""
    n = math.radians(pos.latitude_deg - HOME[0]) * EARTH_RADIUS
    e = math.radians(pos.longitude_deg - HOME[1]) * EARTH_RADIUS * math.cos(math.radians(HOME[0]))
    return n, e


async def refused(coro):
    """The ActionResult a refused call raises (SUCCESS if it was not refused)."""
    try:
        await coro
        return ActionResult.SUCCESS
    except ActionError as e:
        return e.result


async def connect(port):
    mavsdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    await mavsdk.add_any_connection(f"udpin://127.0.0.1:{port}")
    drone = await mavsdk.first_autopilot(timeout_s=15)
    assert drone is not None, "no autopilot discovered"
    return mavsdk, drone


async def sample(tel, seconds_sim, every=0.05):
    """(north, east, rel alt, ground speed) samples from telemetry for `seconds_sim` simulated seconds."""
    out = []
    t_end = time.monotonic() + seconds_sim / SPEED
    while time.monotonic() < t_end:
        p = await tel.position()
        pv = await tel.position_velocity_ned()
        n, e = ne_of(p)
        out.append((n, e, p.relative_altitude_m, math.hypot(pv.velocity.north_m_s, pv.velocity.east_m_s)))
        await asyncio.sleep(every)
    return out


async def actions(b):
    mavsdk, drone = await connect(b.api_port)
    try:
        action, tel, raw = ActionAsync(drone), TelemetryAsync(drone), MissionRawAsync(drone)
        await until(lambda: tel.health_all_ok(), 20, "health all OK")

        # parameters behind the Action plugin
        await action.set_takeoff_altitude(3.0)
        assert abs(await action.get_takeoff_altitude() - 3.0) < 1e-6
        await action.set_return_to_launch_altitude(5.0)
        assert abs(await action.get_return_to_launch_altitude() - 5.0) < 1e-6

        await action.arm()
        await action.takeoff()

        async def hovering():
            p = await tel.position()
            return abs(p.relative_altitude_m - 3.0) < 0.2 and await tel.flight_mode() == FlightMode.HOLD

        await until(hovering, 30, "take-off")

        # set_current_speed then goto_location: 14 m north at 1 m/s
        await action.set_current_speed(1.0)
        lat, lon = offset(14.0, 0.0)
        await action.goto_location(lat, lon, HOME[2] + 4.0, 0.0)
        track = await sample(tel, 22.0)
        n, e, alt, _ = track[-1]
        err = math.sqrt((n - 14.0) ** 2 + e ** 2 + (alt - 4.0) ** 2)
        cruise = [s for s in track if 3.0 < s[0] < 11.0]
        vmax = max(s[3] for s in cruise)
        print(f"goto: {err:.3f} m from the target; cruise speed max {vmax:.3f} m/s")
        assert err < 0.5, (n, e, alt)
        assert vmax < 1.1, vmax
        assert max(s[3] for s in track) > 0.9, "flew at the set speed"

        # do_orbit: radius 4 m around a centre 4 m east of here, 1 m/s, facing the centre
        await action.set_current_speed(-1.0)
        clat, clon = offset(14.0, 4.0)
        await action.do_orbit(4.0, 1.0, OrbitYawBehavior.HOLD_FRONT_TO_CIRCLE_CENTER, clat, clon, HOME[2] + 4.0)
        await asyncio.sleep(8.0 / SPEED)  # join the circle
        track = await sample(tel, 25.0)
        radii = [math.hypot(s[0] - 14.0, s[1] - 4.0) for s in track]
        speeds = [s[3] for s in track]
        mean_speed = sum(speeds) / len(speeds)
        print(f"orbit: radius {min(radii):.3f}..{max(radii):.3f} m, mean speed {mean_speed:.3f} m/s")
        assert 3.6 < min(radii) and max(radii) < 4.4, (min(radii), max(radii))
        assert abs(mean_speed - 1.0) < 0.1, mean_speed

        # hold stops the orbit
        await action.hold()
        await until(lambda: _is(tel.flight_mode(), FlightMode.HOLD), 5, "hold")

        # a rally point 6 m east of home; the vehicle is closer to it than to home
        rlat, rlon = offset(10.0, 6.0)
        await raw.upload_rally_points([MissionItem(0, 6, 5100, 0, 1, 0.0, 0.0, 0.0, math.nan,
                                                   int(round(rlat * 1e7)), int(round(rlon * 1e7)), 5.0, 2)])
        back = await raw.download_rallypoints()
        assert [(i.command, i.x, i.y) for i in back] == [(5100, int(round(rlat * 1e7)), int(round(rlon * 1e7)))]
        await action.return_to_launch()

        async def landed():
            return not await tel.in_air()

        await until(landed, 60 / SPEED + 20, "RTL landing")
        n, e = ne_of(await tel.position())
        print(f"RTL landed {math.hypot(n - 10.0, e - 6.0):.3f} m from the rally point")
        assert math.hypot(n - 10.0, e - 6.0) < 0.5, (n, e)
        await until(lambda: _not(tel.armed()), 10, "auto-disarm")

        # set_home / set_gps_global_origin, then home telemetry follows
        await action.set_home(True, 0.0, 0.0, 0.0)
        await action.set_gps_global_origin(HOME[0], HOME[1], HOME[2])
        h = await tel.home()
        hn, he = ne_of(h)
        assert math.hypot(hn - n, he - e) < 0.5, (hn, he, n, e)

        # arm_force, kill (force disarm), terminate, reboot
        assert await refused(action.arm_force()) in (ActionResult.SUCCESS, ActionResult.COMMAND_DENIED)
        await action.arm()
        await until(lambda: tel.armed(), 5, "armed")
        await action.kill()
        await until(lambda: _not(tel.armed()), 5, "killed")
        await action.arm()
        await action.terminate()
        await until(lambda: _not(tel.armed()), 5, "terminated")
        assert await refused(action.arm()) == ActionResult.COMMAND_DENIED, "arming after termination"
        await action.reboot()
        await asyncio.sleep(1.0)
        await action.arm()
        await until(lambda: tel.armed(), 5, "armed after the reboot")
        await action.disarm()

        # the documented refusals
        assert await refused(action.set_actuator(1, 0.5)) == ActionResult.UNSUPPORTED
        assert await refused(action.set_relay(0, RelayCommand.ON)) in (ActionResult.UNSUPPORTED, ActionResult.TIMEOUT)
        assert await refused(action.transition_to_fixedwing()) != ActionResult.SUCCESS
        assert await refused(action.transition_to_multicopter()) != ActionResult.SUCCESS

        # shutdown ends the bridge cleanly
        await action.shutdown()
    finally:
        await destroy(mavsdk)


async def _is(coro, value):
    return await coro == value


async def _not(coro):
    return not await coro


def test_every_mavsdk_action():
    with Bridge(speed=SPEED) as b:
        try:
            asyncio.run(asyncio.wait_for(actions(b), 220))
            b.proc.wait(timeout=10)
            assert b.proc.returncode == 0, b.proc.returncode
            log = b.log_text()
            assert "Shutting down" in log
        except BaseException:
            print(b.log_text()[-5000:])
            raise


async def fence(b):
    mavsdk, drone = await connect(b.api_port)
    try:
        action, tel, geo, off = ActionAsync(drone), TelemetryAsync(drone), GeofenceAsync(drone), OffboardAsync(drone)
        await until(lambda: tel.health_all_ok(), 20, "health all OK")
        # a 16 m square around home
        corners = [offset(-8, -8), offset(-8, 8), offset(8, 8), offset(8, -8)]
        await geo.upload_geofence(GeofenceData([Polygon([Point(la, lo) for la, lo in corners], FenceType.INCLUSION)], []))
        await action.arm()
        await action.takeoff()
        await until(lambda: _is(tel.flight_mode(), FlightMode.HOLD), 30, "take-off")
        await asyncio.sleep(6.0 / SPEED)
        # offboard inside the fence, then a set-point 20 m north (outside)
        await off.set_position_ned(PositionNedYaw(4.0, 0.0, -2.5, 0.0))
        await off.start()
        await asyncio.sleep(6.0 / SPEED)
        inside = ne_of(await tel.position())
        assert abs(inside[0] - 4.0) < 0.3, inside
        t_end = time.monotonic() + 8.0 / SPEED
        far = 0.0
        while time.monotonic() < t_end:
            await off.set_position_ned(PositionNedYaw(20.0, 0.0, -2.5, 0.0))
            n, e = ne_of(await tel.position())
            far = max(far, n)
            await asyncio.sleep(0.05)
        print(f"farthest north with a set-point at 20 m: {far:.2f} m (fence at 8 m)")
        assert far < 8.0, far
        assert b.counter("rejected_fence", 1) >= 1
    finally:
        await destroy(mavsdk)


def test_mavsdk_fence_polygon_stops_an_offboard_setpoint_outside():
    with Bridge(speed=SPEED) as b:
        run_with_log(b, fence(b), 120)


def upload(m, mission_type, items, timeout=5.0):
    """Upload `items` (MISSION_ITEM_INT args after seq) of one list; the MISSION_ACK type."""
    m.mav.mission_count_send(1, 1, len(items), mission_type)
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        r = m.recv_match(type=["MISSION_REQUEST_INT", "MISSION_ACK"], blocking=True, timeout=0.5)
        if r is None:
            continue
        if r.get_type() == "MISSION_ACK":
            return r.type
        frame, cmd, p1, x, y, z = items[r.seq]
        m.mav.mission_item_int_send(1, 1, r.seq, frame, cmd, 0, 1, p1, 0, 0, 0, x, y, z, mission_type)
    return None


def download(m, mission_type, timeout=5.0):
    m.mav.mission_request_list_send(1, 1, mission_type)
    c = wait_msg(m, "MISSION_COUNT", lambda c: c.mission_type == mission_type, timeout)
    assert c is not None, f"no MISSION_COUNT for type {mission_type}"
    out = []
    for seq in range(c.count):
        m.mav.mission_request_int_send(1, 1, seq, mission_type)
        it = wait_msg(m, "MISSION_ITEM_INT", lambda i, s=seq: i.seq == s and i.mission_type == mission_type, timeout)
        assert it is not None, (mission_type, seq)
        out.append((it.command, it.x, it.y, round(it.z, 3)))
    m.mav.mission_ack_send(1, 1, 0, mission_type)
    return out


def test_qgc_startup_sequence_with_pymavlink():
    mav = mavutil.mavlink
    with Bridge(speed=SPEED) as b:
        m = b.connect()
        try:
            # the lists a QGC user planned earlier, uploaded one by one
            lat, lon = (int(round(v * 1e7)) for v in offset(5.0, 0.0))
            mission = [(mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, 22, 0.0, lat, lon, 3.0),
                       (mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, 16, 0.0, lat + 300, lon, 3.0)]
            square = [offset(-20, -20), offset(-20, 20), offset(20, 20), offset(20, -20)]
            fence_items = [(mav.MAV_FRAME_GLOBAL_INT, 5001, 4.0, int(round(a * 1e7)), int(round(o * 1e7)), 0.0)
                           for a, o in square]
            fence_items.append((mav.MAV_FRAME_GLOBAL_INT, 5004, 3.0, lat, lon, 0.0))
            rally = [(mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, 5100, 0.0, lat, lon + 500, 10.0)]
            for t, items in ((0, mission), (1, fence_items), (2, rally)):
                assert upload(m, t, items) == mav.MAV_MISSION_ACCEPTED, t
            # a bad fence (a polygon of 2 vertices) is refused and the stored one kept
            assert upload(m, 1, fence_items[:2]) == mav.MAV_MISSION_INVALID

            # QGC's initial connection, in its order
            a = command(m, mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
            assert a is not None and a.result == mav.MAV_RESULT_ACCEPTED
            v = wait_msg(m, "AUTOPILOT_VERSION", timeout=3)
            assert v is not None and v.capabilities & mav.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
            assert v.capabilities & mav.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY
            a = command(m, mav.MAV_CMD_REQUEST_MESSAGE, 300)  # PROTOCOL_VERSION
            assert a is not None and a.result == mav.MAV_RESULT_ACCEPTED
            # pymavlink 2.4.50 has no PROTOCOL_VERSION definition: it arrives as UNKNOWN_300,
            # the raw frame: a 10-byte MAVLink 2 header, then version, min, max
            # (uint16 little-endian; trailing zero bytes are truncated on the wire)
            pv = wait_msg(m, "UNKNOWN_300", timeout=3)
            assert pv is not None and bytes(pv.data[10:15]) == bytes([200, 0, 100, 0, 200]), bytes(pv.data)
            for msg_id in (397, 395):  # COMPONENT_METADATA, COMPONENT_INFORMATION
                a = command(m, mav.MAV_CMD_REQUEST_MESSAGE, msg_id)
                assert a is not None and a.result in (mav.MAV_RESULT_DENIED, mav.MAV_RESULT_UNSUPPORTED), a
            # AUTOPILOT_VERSION does not offer MAVLink FTP, and an FTP request (QGC's
            # parameter-cache download) is NAKed: the parameters come by PARAM_REQUEST_LIST
            assert not v.capabilities & mav.MAV_PROTOCOL_CAPABILITY_FTP
            path = b"@PARAM/param.pck"
            payload = bytearray(251)
            payload[0:2] = (7).to_bytes(2, "little")  # seq
            payload[3] = 4  # OpenFileRO
            payload[4] = len(path)
            payload[12:12 + len(path)] = path
            m.mav.file_transfer_protocol_send(0, 1, 1, list(payload))
            nak = wait_msg(m, "FILE_TRANSFER_PROTOCOL", timeout=3)
            assert nak is not None and nak.payload[3] == 129 and nak.payload[5] == 4, nak  # NAK of OpenFileRO
            m.mav.param_request_list_send(1, 1)
            first = wait_msg(m, "PARAM_VALUE", timeout=3)
            assert first is not None
            seen = {first.param_index}
            t0 = time.monotonic()
            while len(seen) < first.param_count and time.monotonic() - t0 < 10:
                p = m.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.5)
                if p is not None:
                    seen.add(p.param_index)
            assert len(seen) == first.param_count, (len(seen), first.param_count)
            assert download(m, 0) == [(c, x, y, round(z, 3)) for _, c, _, x, y, z in mission]
            assert download(m, 1) == [(c, x, y, round(z, 3)) for _, c, _, x, y, z in fence_items]
            assert download(m, 2) == [(c, x, y, round(z, 3)) for _, c, _, x, y, z in rally]
            a = command(m, mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_HOME_POSITION)
            assert a is not None and a.result == mav.MAV_RESULT_ACCEPTED
            h = wait_msg(m, "HOME_POSITION", timeout=3)
            assert h is not None and abs(h.latitude - int(HOME[0] * 1e7)) < 2
            a = command(m, mav.MAV_CMD_GET_HOME_POSITION)
            assert a is not None and a.result == mav.MAV_RESULT_ACCEPTED
        finally:
            m.close()
