"""`rotorsim ardupilot-sim` under the ArduPilot stand-in (autopilot_standin.py):
one frame per servo packet at the packet's frame rate, both packet layouts,
duplicates, bad packets, and the take-off / 2 m hold / landing flight."""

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
