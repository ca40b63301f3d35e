"""Stand-ins for PX4 and ArduPilot SITL, for `rotorsim px4-sim` and
`rotorsim ardupilot-sim` (neither autopilot can be installed here).

They are stand-ins, not autopilots: each speaks its autopilot's simulator
protocol as the real one does (PX4: TCP client, HEARTBEAT, SET_MESSAGE_INTERVAL
for HIL_STATE_QUATERNION, HIL_ACTUATOR_CONTROLS replies with the lockstep flag;
ArduPilot: UDP servo packets, one JSON line back per frame) and closes the loop
with a small cascade controller fed from the *sensor* messages only:
- attitude by integrating the gyro from an alignment at rest (accelerometer and
  magnetometer; over a 30 s flight the gyro's noise and bias walk stay below 0.01 rad);
- altitude and climb rate from the barometer (PX4) or the JSON position (ArduPilot,
  which derives its own baro from it) fused with the vertical specific force;
- horizontal position and velocity from the GPS (PX4) or the JSON state.
The ground truth (HIL_STATE_QUATERNION) is only recorded, to judge the flight.

The airframe numbers below are the stand-in's configuration of the vehicle it
flies (as PX4's CA_ROTOR* / MPC_* parameters are PX4's): the Iris of
docs/autopilot-sim.md.
"""

import json
import math
import os
import select
import socket
import struct
import subprocess
import time
from pathlib import Path

import numpy as np

os.environ.setdefault("MAVLINK20", "1")  # before pymavlink is imported
from pymavlink.dialects.v20 import common as mavlink2  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("ROTORSIM_BIN", REPO / "target" / "release" / "rotorsim"))

G = 9.81
# the Iris the stand-ins fly (docs/autopilot-sim.md "Airframe")
MASS, IXX, IYY, IZZ = 1.5, 0.029125, 0.029125, 0.055225
KP, KD = 5.84e-6, 0.06 * 5.84e-6
POS = [(0.13, 0.22), (-0.13, -0.20), (0.13, -0.22), (-0.13, 0.20)]  # FRD, motors 1..4
SPIN = [1.0, 1.0, -1.0, -1.0]
OMEGA_IDLE, OMEGA_SCALE = 100.0, 1000.0
HOME_ALT = 488.0
# X mixer: [T, tau_x, tau_y, tau_z] = A @ rotor thrusts
A = np.array([
    [1.0] * 4,
    [-y for _, y in POS],
    [x for x, _ in POS],
    [s * KD / KP for s in SPIN],
])
A_INV = np.linalg.inv(A)

ACCEL, GYRO, MAG, BARO = 0x7, 0x38, 0x1C0, 0x1A00


def free_port(kind=socket.SOCK_STREAM):
    with socket.socket(socket.AF_INET, kind) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def isa_altitude(hpa):
    return (288.15 - 288.15 * (hpa * 100.0 / 101325.0) ** (1.0 / 5.25588)) / 0.0065


def rot(q):
    """Body FRD -> NED rotation matrix of a quaternion [w, x, y, z]."""
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def euler(q):
    w, x, y, z = q
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return roll, pitch, yaw


def quat_from_euler(r, p, y):
    cr, sr = math.cos(r / 2), math.sin(r / 2)
    cp, sp = math.cos(p / 2), math.sin(p / 2)
    cy, sy = math.cos(y / 2), math.sin(y / 2)
    return np.array([
        cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy,
    ])


def wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


class Cascade:
    """Estimator and cascade controller of the stand-ins (altitude PID, horizontal
    PD, attitude PD, X mixer). Profile: idle 1 s, climb to 2 m at 0.5 m/s, hold,
    descend at 0.5 m/s, disarm on the ground."""

    def __init__(self, hold_s=22.0, alt=2.0):
        self.q = None
        self.pos = np.zeros(3)  # NED estimate relative to the start
        self.vel = np.zeros(3)
        self.z_int = 0.0
        self.yaw0 = 0.0
        self.alt, self.hold_s = alt, hold_s
        self.t0 = None
        self.baro0 = None
        self.armed = True
        self.done = False
        self.gps0 = None

    # --- estimation -------------------------------------------------------
    def align(self, acc, mag):
        a = np.array(acc)
        roll = math.atan2(-a[1], -a[2])
        pitch = math.atan2(a[0], math.hypot(a[1], a[2]))
        m = np.array(mag)
        # de-rotate roll/pitch, heading from the horizontal field (declination ignored: yaw is held, not used absolutely)
        q = quat_from_euler(roll, pitch, 0.0)
        mh = rot(q) @ m
        yaw = math.atan2(-mh[1], mh[0])
        self.q = quat_from_euler(roll, pitch, yaw)
        self.yaw0 = yaw

    def predict(self, gyro, acc, dt):
        w = np.array(gyro)
        qw, qx, qy, qz = self.q
        dq = 0.5 * np.array([
            -qx * w[0] - qy * w[1] - qz * w[2],
            qw * w[0] + qy * w[2] - qz * w[1],
            qw * w[1] - qx * w[2] + qz * w[0],
            qw * w[2] + qx * w[1] - qy * w[0],
        ])
        self.q = self.q + dq * dt
        self.q /= np.linalg.norm(self.q)
        a_ned = rot(self.q) @ np.array(acc) + np.array([0.0, 0.0, G])
        self.pos += self.vel * dt + 0.5 * a_ned * dt * dt
        self.vel += a_ned * dt

    def correct_vertical(self, z_meas, dt_since, l1=1.6, l2=0.9):
        """Second-order complementary correction of the down position/velocity."""
        e = z_meas - self.pos[2]
        self.pos[2] += l1 * e * dt_since
        self.vel[2] += l2 * e * dt_since

    def correct_horizontal(self, pos, vel, k_p=0.3, k_v=0.5):
        for i in range(2):
            self.pos[i] += k_p * (pos[i] - self.pos[i])
            self.vel[i] += k_v * (vel[i] - self.vel[i])

    # --- control ----------------------------------------------------------
    def reference(self, t):
        """Down position set-point [m] and its rate at mission time t."""
        climb = self.alt / 0.5
        t1 = 1.0 + climb
        t2 = t1 + self.hold_s
        if t < 1.0:
            return 0.5, 0.0  # pressed onto the ground (idle)
        if t < t1:
            return -0.5 * (t - 1.0), -0.5
        if t < t2:
            return -self.alt, 0.0
        return min(-self.alt + 0.5 * (t - t2), 0.5), 0.5

    def phase_times(self):
        t1 = 1.0 + self.alt / 0.5
        return t1, t1 + self.hold_s

    def control(self, t, gyro):
        """Rotor speeds [rad/s] of motors 1..4."""
        zr, vzr = self.reference(t)
        if t > self.phase_times()[1] + self.alt / 0.5 + 1.0 and abs(self.vel[2]) < 0.1:
            self.armed = False
            self.done = True
        roll, pitch, yaw = euler(self.q)
        ez = zr - self.pos[2]
        if t > 1.0:
            self.z_int = max(-2.0, min(2.0, self.z_int + ez * 0.004))
        az = 4.0 * ez + 3.5 * (vzr - self.vel[2]) + 1.0 * self.z_int  # down
        # horizontal PD to the start point
        an = -0.6 * self.pos[0] - 1.2 * self.vel[0]
        ae = -0.6 * self.pos[1] - 1.2 * self.vel[1]
        cy, sy = math.cos(yaw), math.sin(yaw)
        fwd = an * cy + ae * sy
        right = -an * sy + ae * cy
        pitch_d = max(-0.3, min(0.3, -fwd / G))
        roll_d = max(-0.3, min(0.3, right / G))
        thrust = MASS * (G - az) / max(0.5, math.cos(roll) * math.cos(pitch))
        w = np.array(gyro)
        tau = np.array([
            IXX * (100.0 * (roll_d - roll) - 14.0 * w[0]),
            IYY * (100.0 * (pitch_d - pitch) - 14.0 * w[1]),
            IZZ * (16.0 * wrap(self.yaw0 - yaw) - 8.0 * w[2]),
        ])
        f = A_INV @ np.array([thrust, *tau])
        return [math.sqrt(max(x, 0.0) / KP) for x in f]


class Px4StandIn:
    """Speaks to `rotorsim px4-sim` as PX4's simulator_mavlink module does."""

    def __init__(self, port, timeout=10.0):
        t0 = time.monotonic()
        while True:
            try:
                self.sock = socket.create_connection(("127.0.0.1", port), timeout=2.0)
                break
            except OSError:
                if time.monotonic() - t0 > timeout:
                    raise
                time.sleep(0.05)
        self.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.sock.settimeout(5.0)
        self.mav = mavlink2.MAVLink(self, srcSystem=1, srcComponent=1)
        self.pending = []
        self.replies = 0

    # pymavlink's MAVLink writes through file.write
    def write(self, buf):
        self.sock.sendall(buf)

    def recv(self):
        """The next message (blocking)."""
        while not self.pending:
            data = self.sock.recv(65536)
            if not data:
                return None
            msgs = self.mav.parse_buffer(data)
            if msgs:
                self.pending.extend(msgs)
        return self.pending.pop(0)

    def peek(self, wait):
        """Queue whatever arrives within `wait` seconds (without handling it)."""
        t_end = time.monotonic() + wait
        while True:
            r, _, _ = select.select([self.sock], [], [], max(0.0, t_end - time.monotonic()))
            if not r:
                return
            data = self.sock.recv(65536)
            if not data:
                return
            self.pending.extend(self.mav.parse_buffer(data) or [])

    def start(self):
        # PX4: a HEARTBEAT, then ask for the ground truth every 5000 us
        self.mav.heartbeat_send(mavlink2.MAV_TYPE_QUADROTOR, mavlink2.MAV_AUTOPILOT_PX4, 0, 0, 0)
        self.mav.command_long_send(0, 0, mavlink2.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                                   mavlink2.MAVLINK_MSG_ID_HIL_STATE_QUATERNION, 5000, 0, 0, 0, 0, 0)

    def reply(self, time_usec, controls, armed, raw=None):
        c = list(controls) + [0.0] * (16 - len(controls))
        msg = self.mav.hil_actuator_controls_encode(time_usec, c, 128 if armed else 0, 1)
        if raw is None:
            self.mav.send(msg)
        else:
            self.sock.sendall(raw(msg.pack(self.mav)))
            self.mav.seq = (self.mav.seq + 1) % 256
        self.replies += 1

    def close(self):
        self.sock.close()


def fly_px4(port, bad_input=False, lost_peer=False, hold_s=22.0, first_reply_delay=0.0):
    """Fly the take-off / hold / land profile against px4-sim on `port`; returns
    a record of what was seen (checked by the tests)."""
    link = Px4StandIn(port)
    link.start()
    ctl = Cascade(hold_s=hold_s)
    rec = {
        "sensor_times": [], "groups_ok": True, "ahead": 0, "truth": [], "rest_acc": [],
        "rest_baro": [], "rest_mag": [], "gps": [], "hsq_times": [], "replies": 0,
        "bad_sent": {"crc": 0, "nan": 0, "truncated": 0}, "acks": [], "lost_wait": False,
    }
    t_start = None
    last_baro_t = None
    rest_n = 0
    step = 0
    t_wall = time.monotonic()
    while True:
        m = link.recv()
        if m is None:
            break
        kind = m.get_type()
        if kind == "HIL_STATE_QUATERNION":
            rec["hsq_times"].append(m.time_usec)
            rec["truth"].append((m.time_usec, (m.alt / 1000.0) - HOME_ALT, m.lat, m.lon))
            continue
        if kind == "HIL_GPS":
            rec["gps"].append((m.time_usec, m.lat, m.lon, m.alt))
            if ctl.gps0 is None:
                ctl.gps0 = (m.lat, m.lon, m.alt)
            if ctl.q is not None:
                lat0, lon0, _ = ctl.gps0
                n = (m.lat - lat0) * 1e-7 * math.pi / 180 * 6371000.0
                e = (m.lon - lon0) * 1e-7 * math.pi / 180 * 6371000.0 * math.cos(math.radians(lat0 * 1e-7))
                ctl.correct_horizontal((n, e), (m.vn / 100.0, m.ve / 100.0))
            continue
        if kind == "COMMAND_ACK":
            rec["acks"].append((m.command, m.result))
            continue
        if kind != "HIL_SENSOR":
            continue
        f = m.fields_updated
        for g in (ACCEL, GYRO, MAG, BARO):
            if f & g not in (0, g):
                rec["groups_ok"] = False
        if f & (ACCEL | GYRO) != ACCEL | GYRO:
            rec["groups_ok"] = False
        rec["sensor_times"].append(m.time_usec)
        acc = (m.xacc, m.yacc, m.zacc)
        gyro = (m.xgyro, m.ygyro, m.zgyro)
        if t_start is None:
            t_start = m.time_usec
        t = (m.time_usec - t_start) * 1e-6
        if t < 0.8:
            rest_n += 1
            rec["rest_acc"].append(acc)
            if f & BARO:
                rec["rest_baro"].append(m.abs_pressure)
            if f & MAG:
                rec["rest_mag"].append((m.xmag, m.ymag, m.zmag))
        if ctl.q is None:
            if first_reply_delay and link.replies == 0:
                time.sleep(first_reply_delay)  # the simulator free-runs meanwhile
            if f & MAG:
                ctl.align(acc, (m.xmag, m.ymag, m.zmag))
            link.reply(m.time_usec, [0.0] * 4, False)
            continue
        ctl.predict(gyro, acc, 0.004)
        if f & BARO:
            h = isa_altitude(m.abs_pressure)
            if ctl.baro0 is None:
                ctl.baro0 = h
            dt = (m.time_usec - last_baro_t) * 1e-6 if last_baro_t else 0.02
            last_baro_t = m.time_usec
            ctl.correct_vertical(-(h - ctl.baro0), dt)
        omega = ctl.control(t, gyro)
        u = [max(0.0, min(1.0, (w - OMEGA_IDLE) / OMEGA_SCALE)) for w in omega]
        step += 1
        # the protocol checks, mid-hold
        if step % 500 == 0 and not ctl.done:
            # the simulator must wait for this step's reply: nothing new may arrive
            link.peek(0.02)
            rec["ahead"] += sum(x.get_type() == "HIL_SENSOR" for x in link.pending)
            rec["peeks"] = rec.get("peeks", 0) + 1
        if bad_input and step in (3000, 3001, 3002):
            good = link.mav.hil_actuator_controls_encode(m.time_usec, u + [0.0] * 12, 128, 1).pack(link.mav)
            if step == 3000:  # the reply with a corrupt CRC, and nothing else
                link.sock.sendall(good[:-1] + bytes([good[-1] ^ 0xFF]))
                link.replies += 1
                rec["bad_sent"]["crc"] += 1
                continue
            elif step == 3001:  # a reply cut short, then a good one
                link.sock.sendall(good[: len(good) // 2])
                link.replies += 1
                rec["bad_sent"]["truncated"] += 1
            else:  # a NaN control as the reply itself: dropped, the previous outputs held
                link.reply(m.time_usec, [float("nan")] + u[1:], True)
                rec["bad_sent"]["nan"] += 1
                continue
        if lost_peer and step == 4000:
            time.sleep(1.3)  # longer than the simulator's 1 s: it must report and wait
            rec["lost_wait"] = True
        if ctl.done:
            link.reply(m.time_usec, [0.0] * 4, False)
            break
        link.reply(m.time_usec, u, ctl.armed)
    rec["replies"] = link.replies
    rec["wall_s"] = time.monotonic() - t_wall
    rec["phases"] = ctl.phase_times()
    rec["t_start"] = t_start
    link.close()
    return rec


class Server:
    """`rotorsim <sub> --port P ...` as a context manager; `summary()` is its JSON."""

    def __init__(self, sub, *args, kind=socket.SOCK_STREAM):
        self.port = free_port(kind)
        self.cmd = [str(BIN), sub, "--port", str(self.port), *args]
        self.proc = None

    def __enter__(self):
        assert BIN.exists(), f"{BIN} not built (cargo build --release)"
        self.proc = subprocess.Popen(self.cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        # wait for "listening on"
        t0 = time.monotonic()
        self.log = []
        while time.monotonic() - t0 < 10:
            line = self.proc.stderr.readline()
            if not line:
                break
            self.log.append(line)
            if "listening on" in line:
                return self
        raise RuntimeError("server did not start: " + "".join(self.log))

    def summary(self, timeout=20.0):
        out, err = self.proc.communicate(timeout=timeout)
        self.log.append(err)
        assert self.proc.returncode == 0, "".join(self.log)
        return json.loads(out.strip().splitlines()[-1])

    def __exit__(self, *exc):
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=5)


MAGIC_16, MAGIC_32 = 18458, 29569


def servo_packet(rate, count, pwm, magic=MAGIC_16):
    n = 16 if magic == MAGIC_16 else 32
    pwm = list(pwm) + [1000] * (n - len(pwm))
    return struct.pack(f"<HHI{n}H", magic, rate, count, *pwm)


def fly_ardupilot(port, rate=400, bad_input=False, fast_window=(12.0, 13.0), channels=16):
    """Fly the take-off / hold / land profile against ardupilot-sim on `port` as
    ArduPilot's SITL does (one servo packet per frame, resent when no reply comes);
    runs until the simulator stops answering (its --duration)."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    dest = ("127.0.0.1", port)
    ctl = Cascade(hold_s=22.0)
    magic = MAGIC_16 if channels == 16 else MAGIC_32
    rec = {"steps_ok": True, "truth": [], "rest_acc": [], "resent": 0, "bad": {}, "dup_same": None,
           "rates": set(), "landed_at": None}
    count = 0
    last_ts = None
    pwm = [1000] * 4
    t_wall = time.monotonic()

    def exchange(pkt, timeout=0.5, tries=10):
        for _ in range(tries):
            sock.sendto(pkt, dest)
            r, _, _ = select.select([sock], [], [], timeout)
            if r:
                return sock.recv(65536)
            rec["resent"] += 1  # ArduPilot resends the same frame when no reply comes
        return None

    def silent(pkt):
        sock.sendto(pkt, dest)
        r, _, _ = select.select([sock], [], [], 0.05)
        return not r

    while True:
        count += 1
        t = last_ts or 0.0
        fr = 1000 if fast_window[0] <= t < fast_window[1] else rate
        rec["rates"].add(fr)
        # the 32-channel layout (SERVO_32_ENABLE) in the fast window too
        mg = MAGIC_32 if fast_window[0] <= t < fast_window[1] else magic
        rec.setdefault("magics", set()).add(mg)
        pkt = servo_packet(fr, count, pwm, mg)
        if bad_input and count == 2000:
            rec["bad"]["magic_silent"] = silent(servo_packet(fr, count, pwm, magic=12345)[:40])
            rec["bad"]["truncated_silent"] = silent(pkt[:30])
            rec["bad"]["zero_rate_silent"] = silent(servo_packet(0, count, pwm, magic))
        data = exchange(pkt, tries=1 if ctl.done else 10)
        if data is None:
            break
        line = data.decode().strip().splitlines()[-1]
        j = json.loads(line)
        if bad_input and count == 3000:
            # a duplicate frame (ArduPilot's resend): answered again, time unchanged
            again = json.loads(exchange(pkt).decode())
            rec["dup_same"] = again == j
        ts = j["timestamp"]
        if last_ts is not None and round((ts - last_ts) * 1e6) != round(1e6 / fr):
            rec["steps_ok"] = False
        last_ts = ts
        gyro, acc = j["imu"]["gyro"], j["imu"]["accel_body"]
        pos, vel = j["position"], j["velocity"]
        rec["truth"].append((ts, -pos[2]))
        dt = 1.0 / fr
        if ts < 0.8:
            rec["rest_acc"].append(acc)
        if ctl.q is None:
            # ArduPilot's compass is derived from the attitude it is given: the yaw
            a = np.array(acc)
            roll = math.atan2(-a[1], -a[2])
            pitch = math.atan2(a[0], math.hypot(a[1], a[2]))
            ctl.q = quat_from_euler(roll, pitch, j["attitude"][2])
            ctl.yaw0 = j["attitude"][2]
            continue
        ctl.predict(gyro, acc, dt)
        # ArduPilot derives its baro from the position and its GPS (5 Hz) from position and velocity
        ctl.correct_vertical(pos[2], dt)
        if count % int(fr / 5) == 0:
            ctl.correct_horizontal(pos, vel)
        omega = ctl.control(ts, gyro)
        if ctl.done and rec["landed_at"] is None:
            rec["landed_at"] = ts
        if ctl.armed:
            pwm = [int(round(1000 + 1000 * max(0.0, min(1.0, w / (OMEGA_IDLE + OMEGA_SCALE))))) for w in omega]
        else:
            pwm = [1000] * 4
    rec["wall_s"] = time.monotonic() - t_wall
    rec["phases"] = ctl.phase_times()
    rec["frames"] = count
    sock.close()
    return rec


def main():
    """Measure the speed-up of both front ends under their stand-ins (the figures
    of docs/autopilot-sim.md): `.venv/bin/python tests/python/autopilot_standin.py`."""
    import resource

    cpu0 = 0.0
    for sub, fly, kind, extra in [
        ("px4-sim", fly_px4, socket.SOCK_STREAM, []),
        ("ardupilot-sim", fly_ardupilot, socket.SOCK_DGRAM, ["--duration", "36"]),
    ]:
        with Server(sub, "--seed", "3", *extra, kind=kind) as srv:
            rec = fly(srv.port)
            summ = srv.summary()
        ru = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = ru.ru_utime + ru.ru_stime
        sim_s = summ.get("lockstep_sim_s", summ["sim_time_s"])
        steps = summ["stats"].get("lockstep_steps", summ["stats"].get("frames"))
        print(f"{sub}: {sim_s:.1f} s simulated ({steps} steps) in {rec['wall_s']:.2f} s wall with the stand-in: "
              f"x{sim_s / rec['wall_s']:.1f} real time; simulator CPU {cpu - cpu0:.3f} s "
              f"({(cpu - cpu0) / steps * 1e6:.1f} us per step)")
        cpu0 = cpu


if __name__ == "__main__":
    main()
