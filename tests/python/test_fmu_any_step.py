"""Any communication step (docs/fmu.md, "Timing"), FMI 2.0 and 3.0 through fmpy.

The controller of `Quadrotor` and `DualNnSmc` is a sampled-data system on its own
clock (updates at t0 + k·control_dt whatever the communication points are, outputs
held in between); the plants integrate to the exact communication point. So:
- steps that are whole multiples of control_dt replay the 1 ms run bit for bit;
- steps of 0.25, 0.5, 1.5 and 7.3 ms (× the default step for every model) agree with
  the default-step run at every common point to 1e-6 relative with an absolute floor
  of 1e-9, i.e. |a - b| <= max(1e-6 |b|, 1e-9): only the RK4 split points differ;
- a host whose step changes at every call (random in [0.1, 20] ms) agrees likewise.
The largest differences are printed (`pytest -s`) and quoted in docs/fmu.md."""
import numpy as np
import pytest
from fmpy import simulate_fmu

from fmu_helpers import VERSIONS, Slave, fmu

RTOL, ATOL = 1e-6, 1e-9
FACTORS = [0.25, 0.5, 1.5, 7.3]

# per model: default step [s], duration [s], start values that make it move
SETUPS = {
    # a lateral step through the reference prefilter, a constant wind force
    "Quadrotor": (1e-3, 10.0, {"x_ref": 0.5, "y_ref": -0.3, "z_ref": 1.2, "yaw_ref": 0.2,
                               "use_reference_derivatives": False, "d_x": 0.05}),
    # open loop: unequal rotor speeds tumble the vehicle
    "QuadrotorPlant": (1e-3, 2.0, {"omega1": 330.0, "omega2": 325.0, "omega3": 322.0, "omega4": 326.0,
                                   "z_0": 50.0, "d_z": 0.1}),
    # the controller against a held measured state
    "DualNnSmc": (1e-3, 2.0, {"z": 0.2, "x": 0.1, "z_ref": 1.0, "x_ref": 0.3,
                              "use_reference_derivatives": False}),
    "Trms": (1e-2, 20.0, {"u1": 0.6, "u2": 0.2, "integration_dt": 1e-3}),
}


def simulate(version, model, h, stop=None):
    _, duration, start = SETUPS[model]
    return simulate_fmu(fmu(version, model), start_time=0.0, stop_time=stop or duration,
                        output_interval=h, start_values=start)


def common(a_time, b_time):
    """Indices (i, j) with a_time[i] == b_time[j] to 1e-9 s."""
    j = np.searchsorted(b_time, a_time - 1e-9)
    j = np.minimum(j, len(b_time) - 1)
    ok = np.abs(b_time[j] - a_time) <= 1e-9
    return np.nonzero(ok)[0], j[ok]


def worst_difference(a, b, names):
    """max over names and points of |a - b| / max(|b|, ATOL / RTOL) (<= RTOL is the
    bound), with the variable and time where it occurs."""
    worst = (0.0, "-", 0)
    for n in names:
        x, y = np.asarray(a[n], float), np.asarray(b[n], float)
        d = np.abs(x - y) / np.maximum(np.abs(y), ATOL / RTOL)
        k = int(np.argmax(d))
        if d[k] > worst[0]:
            worst = (float(d[k]), n, k)
    return worst


def outputs(res):
    return [n for n in res.dtype.names if n != "time"]


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("model", list(SETUPS))
def test_coarse_and_fine_steps_agree_with_the_default_step(version, model):
    h0 = SETUPS[model][0]
    base = simulate(version, model, h0)
    names = outputs(base)
    for f in FACTORS:
        res = simulate(version, model, f * h0)
        i, j = common(res["time"], base["time"])
        assert len(i) >= 20, (f, len(i))
        d, name, k = worst_difference(res[i], base[j], names)
        print(f"\n{version} {model}: step {f * h0 * 1e3:g} ms vs {h0 * 1e3:g} ms, {len(i)} common points, "
              f"max |a-b|/max(|b|,1e-3) = {d:.3g} ({name} at t = {res['time'][i][k]:.4f} s)")
        assert d <= RTOL, (f, name, d)
        if model == "DualNnSmc":
            # its inputs are held constant, so only its clock matters: bit for bit
            assert all(np.array_equal(res[n][i], base[n][j]) for n in names), f


@pytest.mark.parametrize("version", VERSIONS)
def test_whole_multiples_of_control_dt_replay_the_1ms_run_bit_for_bit(version):
    base = simulate(version, "Quadrotor", 1e-3)
    for h in [2e-3, 10e-3]:
        res = simulate(version, "Quadrotor", h)
        i, j = common(res["time"], base["time"])
        assert len(i) == len(res) == round(10.0 / h) + 1
        for n in outputs(base):
            assert np.array_equal(res[n][i], base[n][j]), (h, n)


def run_points(version, model, points, record, t0=0.0):
    """Step a low-level slave from `t0` through `points`; the outputs at the
    points in `record`."""
    _, _, start = SETUPS[model]
    s = Slave(version, model)
    try:
        for k, v in start.items():
            if isinstance(v, bool):
                s.fmu.setBoolean([s.vr[k]], [v])
            else:
                s.set(k, v)
        s.init(t0, points[-1])
        rows, t = {}, t0
        for p in points:
            s.step(t, p - t)
            t = p
            if p in record:
                rows[p] = s.outputs()
        return rows
    finally:
        s.close()


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("model", ["Quadrotor", "QuadrotorPlant", "DualNnSmc"])
def test_a_host_whose_step_changes_at_every_call(version, model):
    """Steps drawn uniformly in [0.1, 20] ms (seed 20), each new, the host's time
    summed (t + h); every 50 ms a step is cut (or stretched by < 0.1 ms) to land on
    the mark, where the result is compared with the 1 ms run."""
    h0, duration, _ = SETUPS[model]
    duration = min(duration, 5.0)
    rng = np.random.default_rng(20)
    points, marks, hs = [], [], []
    t, mark = 0.0, 0.05
    while mark <= duration + 1e-9:
        h = rng.uniform(1e-4, 2e-2)
        if t + h + 1e-4 > mark:
            h = mark - t
            marks.append(t + h)
            mark = round(mark + 0.05, 10)
        hs.append(h)
        t = t + h
        points.append(t)
    assert len(set(hs)) == len(hs) and min(hs) >= 1e-4 - 1e-15 and max(hs) <= 2.01e-2
    vary = run_points(version, model, points, set(marks))
    grid = [k * h0 for k in range(1, int(round(duration / h0)) + 1)]
    base = run_points(version, model, grid, {grid[int(round(m / h0)) - 1] for m in marks})
    by_index = {int(round(g / h0)): r for g, r in base.items()}
    names = list(next(iter(vary.values())).keys())
    a = {n: [vary[m][n] for m in marks] for n in names}
    b = {n: [by_index[int(round(m / h0))][n] for m in marks] for n in names}
    d, name, k = worst_difference(a, b, names)
    print(f"\n{version} {model}: {len(hs)} steps in [{min(hs) * 1e3:.3f}, {max(hs) * 1e3:.3f}] ms, "
          f"{len(marks)} common points, max |a-b|/max(|b|,1e-3) = {d:.3g} ({name} at t = {marks[int(k)]:.2f} s)")
    assert d <= RTOL, (name, d)


@pytest.mark.parametrize("version", VERSIONS)
def test_a_host_clock_at_unix_time_flies_as_from_0(version):
    """A host whose clock starts at a Unix time (1.7e9 s) and steps on fmpy's grid
    (start + n·h) flies the loop as from 0 (docs/fmu.md, "Snapping"). fmpy's own
    `simulate_fmu` cannot show it: it ends once the time is `math.isclose` to the
    stop time (a relative 1e-9, 1.7 s there), so the steps are driven here."""
    h, n = 1e-3, 2000
    ends = []
    for t0 in (0.0, 1.7e9):
        points = [t0 + k * h for k in range(1, n + 1)]
        ends.append(run_points(version, "Quadrotor", points, {points[-1]}, t0=t0)[points[-1]])
    at0, late = ends
    for name, v in at0.items():
        assert abs(late[name] - v) <= max(RTOL * abs(v), ATOL), (name, late[name], v)
    # fmpy's loop at that time (the documented host limit, fmpy 0.3.32)
    res = simulate_fmu(fmu(version, "Quadrotor"), start_time=1.7e9, stop_time=1.7e9 + 2.0,
                       output_interval=h)
    assert res["time"][-1] - 1.7e9 < 0.5
