"""Three vehicles in one `rotorsim bridge --count 3`, PX4's multi-vehicle scheme:
three MAVSDK-Python Systems on 14540-14542 each find their own vehicle
(system ids 1-3, distinct AUTOPILOT_VERSION uids), arm, take off and fly an
offboard position leg at the same time. Runs at 2x real time (--speed 2)."""

import asyncio
import math
import select
import socket
import subprocess
import tempfile
import time
from pathlib import Path

from bridge_helper import BIN, destroy, until
from pymavlink.dialects.v20 import common as mavlink2
from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
from mavsdk.asyncio.plugins.action import ActionAsync
from mavsdk.asyncio.plugins.info import InfoAsync
from mavsdk.asyncio.plugins.offboard import OffboardAsync
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
from mavsdk.plugins.offboard import PositionNedYaw

COUNT = 3


async def ned(tel):
    p = (await tel.position_velocity_ned()).position
    return p.north_m, p.east_m, p.down_m


async def fly(n, seen):
    mavsdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    try:
        await mavsdk.add_any_connection(f"udpin://127.0.0.1:{14540 + n}")
        drone = await mavsdk.first_autopilot(timeout_s=15)
        assert drone is not None, f"no autopilot on {14540 + n}"
        sysid = await drone.get_system_id()
        ident = await InfoAsync(drone).get_identification()
        seen[n] = (sysid, ident.legacy_uid)
        action, off, tel = ActionAsync(drone), OffboardAsync(drone), TelemetryAsync(drone)

        async def healthy():
            return await tel.health_all_ok()

        await until(healthy, 20, f"vehicle {n} health")
        await action.arm()
        await action.takeoff()

        async def up():
            return -(await ned(tel))[2] > 2.0

        await until(up, 30, f"vehicle {n} take-off")
        # each vehicle its own leg: n + 1 m North, 1 m East
        target = (n + 1.0, 1.0, -2.5)
        await off.set_position_ned(PositionNedYaw(*target, 0.0))
        await off.start()

        async def reached():
            return math.dist(await ned(tel), target) < 0.3

        await until(reached, 30, f"vehicle {n} offboard leg")
        return await ned(tel)
    finally:
        await destroy(mavsdk)


def heartbeats(socks, want, timeout=10.0, extra=0.6):
    """For each socket, {system id: source port} of the HEARTBEATs it received:
    until every socket has `want[i]` systems, then `extra` seconds more for a
    stray one to show."""
    mav = mavlink2.MAVLink(None)
    found = [{} for _ in socks]
    t0 = time.monotonic()
    t_end = t0 + timeout
    while (left := t_end - time.monotonic()) > 0:
        ready, _, _ = select.select(socks, [], [], left)
        for u in ready:
            data, (_, port) = u.recvfrom(65536)
            for m in mav.parse_buffer(data) or []:
                if m.get_type() == "HEARTBEAT":
                    found[socks.index(u)][m.get_srcSystem()] = port
        if all(len(f) >= w for f, w in zip(found, want)):
            t_end = min(t_end, time.monotonic() + extra)
    return found


def test_three_vehicles_fly_offboard_at_once():
    with tempfile.TemporaryDirectory() as d:
        stats = Path(d) / "stats.json"
        log = open(Path(d) / "bridge.log", "w")
        def listen(port):
            u = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            u.bind(("127.0.0.1", port))
            return u

        # PX4's GCS port, shared by the fleet (QGroundControl would listen here),
        # and each vehicle's API port
        gcs = listen(14550)
        api = [listen(14540 + n) for n in range(COUNT)]
        proc = subprocess.Popen([str(BIN), "bridge", "--count", str(COUNT), "--speed", "2",
                                 "--no-realtime", "--stats", str(stats)],
                                stdout=log, stderr=subprocess.STDOUT)
        try:
            # every vehicle on the shared GCS port, each from its own 18570 + N
            got = heartbeats([gcs, *api], [COUNT] + [1] * COUNT)
            assert got[0] == {n + 1: 18570 + n for n in range(COUNT)}
            # the API link of vehicle N goes only to 14540 + N, from 14580 + N
            assert got[1:] == [{n + 1: 14580 + n} for n in range(COUNT)]
            for u in [gcs, *api]:
                u.close()
            seen = {}

            async def all_of_them():
                return await asyncio.gather(*(fly(n, seen) for n in range(COUNT)))

            ends = asyncio.run(asyncio.wait_for(all_of_them(), 120))
            # each System found its own vehicle: system id N + 1, distinct uids
            assert sorted(seen) == list(range(COUNT))
            assert [seen[n][0] for n in range(COUNT)] == [1, 2, 3]
            assert len({seen[n][1] for n in range(COUNT)}) == COUNT
            for n, p in enumerate(ends):
                assert abs(p[0] - (n + 1.0)) < 0.3 and abs(p[1] - 1.0) < 0.3, (n, p)
            # one stats file per vehicle
            assert all((Path(f"{stats}.{n}")).exists() for n in range(COUNT))
        finally:
            proc.terminate()
            proc.wait(timeout=15)
            log.close()
        assert proc.returncode == 0, (Path(d) / "bridge.log").read_text()[-3000:]
