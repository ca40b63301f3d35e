"""`rotorsim ardupilot-sim` under the ArduPilot stand-in (autopilot_standin.py):
one frame per servo packet at the packet's frame rate, both packet layouts,
duplicates, bad packets, and the take-off / 2 m hold / landing flight."""

import json
import socket

import autopilot_standin as s


def test_ardupilot_standin_takes_off_holds_2m_and_lands():
    with s.Server("ardupilot-sim", "--seed", "3", "--duration", "36", kind=socket.SOCK_DGRAM) as srv:
        rec = s.fly_ardupilot(srv.port, bad_input=True)
        summ = srv.summary()
    st = summ["stats"]
    # each new frame advanced time by exactly 1/frame_rate, at 400 Hz and at 1000 Hz
    assert rec["steps_ok"] and rec["rates"] == {400, 1000}
    assert rec["magics"] == {s.MAGIC_16, s.MAGIC_32}
    # a resent frame is answered again without stepping
    assert rec["dup_same"] and st["duplicates"] == 1
    # wrong magic, truncated packet, frame rate 0: no answer, counted, and the flight went on
    assert all(rec["bad"].values()) and len(rec["bad"]) == 3
    assert (st["bad_magic"], st["bad_size"], st["bad_rate"]) == (1, 1, 1)
    assert st["missed"] == 0 and st["resets"] == 0 and st["crashes"] == 0
    # at rest the body accel reads (0, 0, -g) FRD
    n = len(rec["rest_acc"])
    mean = [sum(a[i] for a in rec["rest_acc"]) / n for i in range(3)]
    assert abs(mean[2] + 9.81) < 0.02 and abs(mean[0]) < 0.02 and abs(mean[1]) < 0.02, mean
    # the flight: hold 2 m within 0.2 m for 20 s, land
    t1, t2 = rec["phases"]
    hold = [a for (t, a) in rec["truth"] if t1 + 2.0 <= t <= t2]
    assert len(hold) >= 20 * 400
    assert max(abs(a - 2.0) for a in hold) < 0.2, (min(hold), max(hold))
    assert rec["landed_at"] is not None and abs(rec["truth"][-1][1]) < 0.02
    print(f"ardupilot-sim: {summ['sim_time_s']:.1f} s simulated in {summ['wall_s']:.2f} s "
          f"(x{summ['speedup']:.1f} real time, including the stand-in)")


def test_a_second_sender_is_reported_and_answered():
    """Servo packets from a second address (a second SITL on the port, or the first
    restarted on a new port) are answered to their sender; the change of sender is
    counted and logged, the first at once and then at most once per simulated second."""
    with s.Server("ardupilot-sim", "--duration", "5", kind=socket.SOCK_DGRAM) as srv:
        socks = []
        for _ in range(2):
            k = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            k.bind(("127.0.0.1", 0))
            k.settimeout(5.0)
            socks.append(k)
        dest = ("127.0.0.1", srv.port)
        answered = [0, 0]
        # 200 frames at 400 Hz, the sender alternating every frame: 199 changes in 0.5 s
        for count in range(1, 201):
            k = count % 2
            socks[k].sendto(s.servo_packet(400, count, [1000] * 4), dest)
            reply, _ = socks[k].recvfrom(65536)
            answered[k] += b"timestamp" in reply
        for k in socks:
            k.close()
        srv.proc.terminate()
        out, err = srv.proc.communicate(timeout=20)
    assert answered == [100, 100], answered
    lines = [l for l in err.splitlines() if "servo packets now come from" in l]
    # within one simulated second: only the first change is logged
    assert len(lines) == 1 and "(1 change of sender" in lines[0], err
    summary = json.loads(out.strip().splitlines()[-1])
    assert summary["stats"]["peer_changes"] == 199, summary["stats"]
