"""`rotorsim px4-sim` under the PX4 stand-in (autopilot_standin.py): lockstep,
the protocol invariants, the sensors at rest, a 2 m hold from the sensor
messages, landing, and bad input. One flight carries every check (CI time)."""

import math

import autopilot_standin as s

HOME = (473977420, 85455940)


def test_px4_standin_takes_off_holds_2m_and_lands_in_lockstep():
    with s.Server("px4-sim", "--seed", "3") as srv:
        rec = s.fly_px4(srv.port, bad_input=True, lost_peer=True, first_reply_delay=0.05)
        summ = srv.summary()
    st = summ["stats"]
    times = rec["sensor_times"]
    # lockstep: every step 4000 us, one step per reply, never a sensor message ahead of its reply
    assert all(b - a == 4000 for a, b in zip(times, times[1:]))
    assert rec["ahead"] == 0 and rec["peeks"] >= 10
    # one step per sensor message; every reply frame (the cut-short one and its
    # successor at step 3001 included) either stepped or was a stale one
    assert st["steps"] == len(times) == rec["replies"] - rec["bad_sent"]["truncated"]
    assert st["lockstep_steps"] + st["stale_replies"] == rec["replies"]
    # the 50 ms first-reply delay queued free-running sensor messages: answered, none stepped twice
    assert st["stale_replies"] >= 5
    assert rec["groups_ok"]
    # PX4's SET_MESSAGE_INTERVAL for the ground truth: accepted, 200 Hz on the 4 ms grid
    assert (511, 0) in rec["acks"]
    # the summary counts it, and every frame sent (they read 0)
    assert summ["frames"]["commands"] == 1 and summ["frames"]["tx_frames"] >= len(times)
    hsq = rec["hsq_times"]
    rate = (len(hsq) - 1) / ((hsq[-1] - hsq[0]) * 1e-6)
    assert abs(rate - 200.0) < 1.0, rate
    # sensors at rest (noise on): accel (0, 0, -g) FRD, ISA pressure at 488 m, GPS at home, mag strength
    n = len(rec["rest_acc"])
    mean = [sum(a[i] for a in rec["rest_acc"]) / n for i in range(3)]
    assert abs(mean[2] + 9.81) < 0.02 and abs(mean[0]) < 0.02 and abs(mean[1]) < 0.02, mean
    baro = sum(rec["rest_baro"]) / len(rec["rest_baro"])
    assert abs(baro - 955.98) < 0.01, baro
    mag = [math.sqrt(sum(x * x for x in m)) for m in rec["rest_mag"]]
    assert abs(sum(mag) / len(mag) - 0.48) < 0.02
    _, lat, lon, alt = rec["gps"][0]
    assert abs(lat - HOME[0]) < 20 and abs(lon - HOME[1]) < 30 and abs(alt - 488000) < 300
    # the flight (ground truth): hold 2 m within 0.2 m for 20 s, then land without a crash
    t1, t2 = rec["phases"]
    t0 = rec["t_start"]
    hold = [a for (t, a, _, _) in rec["truth"] if t1 + 2.0 <= (t - t0) * 1e-6 <= t2]
    assert len(hold) >= 20 * 200
    assert max(abs(a - 2.0) for a in hold) < 0.2, (min(hold), max(hold))
    assert abs(rec["truth"][-1][1]) < 0.02 and st["crashes"] == 0
    # bad input, dropped and counted, lockstep going on: a reply with a bad CRC and one cut
    # short each answer their step with the previous outputs; a NaN control is rejected
    assert summ["frames"]["drop_bad_crc"] == 2 and st["actuator_malformed"] == 2
    assert st["actuator_rejected"] == rec["bad_sent"]["nan"] == 1
    # the 1.3 s silence was reported once and waited out
    assert st["lost_peer_reports"] == 1
    speedup = summ["lockstep_sim_s"] / rec["wall_s"]
    print(f"px4-sim lockstep: {summ['lockstep_sim_s']:.1f} s simulated in {summ['lockstep_wall_s']:.2f} s "
          f"(x{summ['speedup']:.1f} real time, including the stand-in and its 1.3 s pause; x{speedup:.1f} overall)")


def test_px4_sim_rejects_an_unknown_airframe_and_sensor_parameter():
    import subprocess
    r = subprocess.run([str(s.BIN), "px4-sim", "--airframe", "irs"], capture_output=True, text=True, timeout=10)
    assert r.returncode == 1 and "unknown airframe `irs` (did you mean `iris`?)" in r.stderr
    r = subprocess.run([str(s.BIN), "px4-sim", "--sensor", "gyro_noise_density=-1"],
                       capture_output=True, text=True, timeout=10)
    assert r.returncode == 1, r.stderr
    # named as the option was given, not as a config-file field
    assert "--sensor gyro_noise_density=-1: -1 is out of range" in r.stderr, r.stderr


def test_px4_tlog_is_a_tlog_pymavlink_reads():
    """A 2 s exchange recorded with --tlog. With ROTORSIM_WRITE_GOLDEN=1 it is
    written to tests/golden/px4_lockstep.tlog, the golden file the Rust replay
    test (autopilot/tests/golden_tlog.rs) checks the simulator against."""
    import os
    import tempfile
    from pathlib import Path

    from pymavlink import mavutil

    golden = s.REPO / "tests" / "golden" / "px4_lockstep.tlog"
    with tempfile.TemporaryDirectory() as d:
        path = golden if os.environ.get("ROTORSIM_WRITE_GOLDEN") == "1" else Path(d) / "run.tlog"
        with s.Server("px4-sim", "--seed", "3", "--duration", "2", "--tlog", str(path)) as srv:
            s.fly_px4(srv.port)
            summ = srv.summary()
        st = summ["stats"]
        if path == golden:
            # the replay needs lockstep from the first step
            assert st["lockstep_steps"] == st["steps"] and st["stale_replies"] == 0, st
        m = mavutil.mavlink_connection(str(path))
        kinds, stamps = {}, []
        while (x := m.recv_match()) is not None:
            kinds[x.get_type()] = kinds.get(x.get_type(), 0) + 1
            if x.get_type() == "HIL_SENSOR":
                # the .tlog stamp is the simulated time
                stamps.append((round(x._timestamp * 1e6), x.time_usec))
        assert kinds["HIL_SENSOR"] == st["steps"] == 500
        assert kinds["HIL_ACTUATOR_CONTROLS"] == st["actuator_msgs"]
        assert kinds["HIL_GPS"] == 10 and kinds["HEARTBEAT"] >= 3 and kinds["COMMAND_ACK"] == 1
        assert all(abs(a - b) <= 1 for a, b in stamps)


def test_px4_lockstep_survives_a_false_start_a_cut_off_reply_and_an_old_stamp():
    """Lockstep never stalls on a bad reply the client will not resend, with
    nothing behind it while the client waits for the next sensor message: a
    stray 0xFE before a reply (a false v1 start whose length never arrives), a
    reply cut off with nothing after it, and a reply stamped 1 us older than
    the sensor message it answers. Each once stalled px4-sim for good; each now
    costs one --lost-after wait."""
    with s.Server("px4-sim", "--lost-after", "0.3", "--duration", "0.24") as srv:
        px4 = s.Px4StandIn(srv.port)
        seen, cut = 0, False
        while True:
            m = px4.recv()
            if m is None:
                break
            if m.get_type() != "HIL_SENSOR":
                continue
            seen += 1
            stamp = m.time_usec - (1 if seen == 30 else 0)
            if seen == 10:
                px4.reply(stamp, [0.0] * 4, False, raw=lambda b: b"\xfe" + b)
            elif seen == 20:
                cut = True
                px4.reply(stamp, [0.0] * 4, False, raw=lambda b: b[:20])
            else:
                px4.reply(stamp, [0.0] * 4, False)
        px4.close()
        summ = srv.summary()
    st = summ["stats"]
    assert cut and seen == st["steps"] == 60, (seen, st)
    # the false start and the cut-off frame each dropped once they had waited
    assert summ["frames"]["drop_truncated"] == 2, summ["frames"]
    # the cut-off reply answered its step with the previous outputs; the old stamp counted
    assert st["actuator_malformed"] == 1 and st["stale_replies"] == 1, st


def test_px4_sim_serves_one_peer_and_a_short_duration_runs_a_step():
    # --duration under half a step ran no step at all; a second PX4 sat unanswered
    import socket
    with s.Server("px4-sim", "--duration", "0.001") as srv:
        px4 = s.Px4StandIn(srv.port)
        first = px4.recv()
        refused = False
        try:
            socket.create_connection(("127.0.0.1", srv.port), timeout=2.0).close()
        except ConnectionRefusedError:
            refused = True
        while first is not None:
            if first.get_type() == "HIL_SENSOR":
                px4.reply(first.time_usec, [0.0] * 4, False)
            first = px4.recv()
        px4.close()
        summ = srv.summary()
    assert refused
    assert summ["stats"]["steps"] == 1, summ["stats"]
