"""`rotorsim simulate --plant-fmu`: our controllers fly a co-simulation plant FMU
(here our own QuadrotorPlant, FMI 2.0) through a map TOML (docs/plant-fmu.md).
The FMU holds each control period's command over one doStep of control_dt,
exactly as the native stepper holds it, so the traces agree with the native
runs; a bad map is refused naming the entry, and a plant that fails mid-run
stops it with the trace written and the reason in metrics.json."""
import json
import subprocess
from pathlib import Path

import numpy as np
import pytest

from fmu_helpers import ROOT, TARGET, fmu, read_csv

EXE = TARGET / "release" / "rotorsim"
MAP = ROOT / "examples" / "plant-fmu" / "quadrotor-plant.toml"


def simulate(out: Path, *args, plant=None, map_path=MAP):
    cmd = [str(EXE), "simulate", "--out", str(out), *args]
    if plant:
        cmd += ["--plant-fmu", plant, "--map", str(map_path)]
    return subprocess.run(cmd, capture_output=True, text=True)


def read_parquet(path: Path) -> np.ndarray:
    import pyarrow.parquet as pq
    t = pq.read_table(path)
    return np.rec.fromarrays([c.to_numpy() for c in t.columns], names=t.column_names)


def max_rel(a: np.ndarray, b: np.ndarray) -> float:
    assert a.dtype.names == b.dtype.names and len(a) == len(b)
    worst = 0.0
    for n in a.dtype.names:
        x, y = a[n], b[n]
        both_nan = np.isnan(x) & np.isnan(y)
        assert not np.any(np.isnan(x) ^ np.isnan(y)), n
        d = np.abs(x - y)[~both_nan] / np.maximum(1.0, np.abs(y[~both_nan]))
        worst = max(worst, float(d.max(initial=0.0)))
    return worst


def test_seed000_through_the_plant_fmu_reproduces_the_native_run(tmp_path):
    # seed000: eq. 33 disturbances on d_*, the +50 % event on the scale inputs
    plant = fmu("fmi2", "QuadrotorPlant")
    args = ["--scenario", "seed000", "--format", "parquet"]
    native = simulate(tmp_path / "native", *args)
    viafmu = simulate(tmp_path / "fmu", *args, plant=plant)
    assert native.returncode == 0, native.stderr
    assert viafmu.returncode == 0, viafmu.stderr
    a = read_parquet(tmp_path / "fmu" / "trace.parquet")
    b = read_parquet(tmp_path / "native" / "trace.parquet")
    assert len(a) == 40_000
    rel = max_rel(a, b)
    print(f"seed000 --plant-fmu vs native: max relative difference {rel:.3e}")
    assert rel <= 1e-9
    ma = json.loads((tmp_path / "fmu" / "metrics.json").read_text())
    mb = json.loads((tmp_path / "native" / "metrics.json").read_text())
    assert ma["status"] == "ok"
    assert ma["metrics"]["position_rmse"] == pytest.approx(mb["metrics"]["position_rmse"], rel=1e-9)


def controllers() -> list:
    r = subprocess.run([str(EXE), "controllers"], check=True, capture_output=True, text=True)
    return [line.split()[1] for line in r.stdout.splitlines() if line.strip()]


SCENARIOS = ["hover", "circle", "figure8", "seed001-circle", "seed002-position", "seed000"]


def test_every_registry_controller_flies_the_plant_fmu(tmp_path):
    # each controller on another scenario (model uncertainty, thrust lag,
    # quantizer among them), 1.5 s each: the same trace as the native plant
    plant = fmu("fmi2", "QuadrotorPlant")
    names = controllers()
    assert len(names) >= 10
    for i, c in enumerate(names):
        sc = SCENARIOS[i % len(SCENARIOS)]
        args = ["--scenario", sc, "--controller", c, "--duration", "1.5"]
        n = simulate(tmp_path / f"{c}-native", *args)
        f = simulate(tmp_path / f"{c}-fmu", *args, plant=plant)
        assert n.returncode == f.returncode, (c, sc, f.stderr)
        rel = max_rel(read_csv(tmp_path / f"{c}-fmu" / "trace.csv"),
                      read_csv(tmp_path / f"{c}-native" / "trace.csv"))
        assert rel <= 1e-9, (c, sc, rel)


def edited_map(tmp_path: Path, name: str, old_prefix: str, new_line) -> Path:
    lines = MAP.read_text().splitlines()
    hit = [i for i, l in enumerate(lines) if l.startswith(old_prefix)]
    assert len(hit) == 1, old_prefix
    if new_line is None:
        del lines[hit[0]]
    else:
        lines[hit[0]] = new_line
    p = tmp_path / f"{name}.toml"
    p.write_text("\n".join(lines) + "\n")
    return p


@pytest.mark.parametrize("old, new, message", [
    ("z = ", None, "map outputs.z: missing"),
    ("theta = ", 'theta = { var = "thetaa" }', "map outputs.theta: the FMU has no variable `thetaa`"),
    ("phi = ", 'phi = { var = "phi", unit = "deg", scale = 57.29577951308232 }',
     "map outputs.phi: unit mismatch: FMU variable `phi` is in `rad`, the map expects `deg`"),
    ("d_x = ", 'dx = { var = "d_x" }', "map inputs.dx: unknown input `dx`"),
    ("d_x = ", None, "map inputs.d_x: missing, and scenario `seed000` has a disturbance"),
    ("mass_scale = ", None, "map inputs.mass_scale: missing, and scenario `seed000` has a parameter-change event"),
    ("omega2 = ", 'omega2 = { var = "x" }', "map inputs.omega2: FMU variable `x` is Output, not Input"),
    ("omega2 = ", 'omega2 = { var = "omega1" }', "map inputs.omega2: FMU variable `omega1` is already the input of inputs.omega1"),
    ("mass = ", 'mass = "plant.massa"', "map parameters.mass: unknown scenario quantity `plant.massa`"),
    ("x_0 = ", 'x_0 = "sim.control_dt"', "map parameters.x_0: unit mismatch: FMU variable `x_0` is in `m`"),
])
def test_a_bad_map_is_refused_naming_the_variable(tmp_path, old, new, message):
    p = edited_map(tmp_path, "bad", old, new)
    r = simulate(tmp_path / "out", "--scenario", "seed000", "--duration", "0.1",
                 plant=fmu("fmi2", "QuadrotorPlant"), map_path=p)
    assert r.returncode == 1
    assert message in r.stderr, r.stderr


def test_a_wrench_map_needs_the_wrench_inputs(tmp_path):
    # our QuadrotorPlant takes rotor speeds: a wrench map of it lacks U1..U4
    p = edited_map(tmp_path, "wrench", "command = ", 'command = "wrench"')
    r = simulate(tmp_path / "out", "--scenario", "hover", "--duration", "0.1",
                 plant=fmu("fmi2", "QuadrotorPlant"), map_path=p)
    assert r.returncode == 1
    assert "map inputs.omega1: not a command input with command = Wrench" in r.stderr, r.stderr


@pytest.mark.parametrize("old, new, reason, rows", [
    # the FMU refuses a command beyond its input range: fmi2Error on the first step
    ("omega1 = ", 'omega1 = { var = "omega1", scale = 1e6 }',
     "plant FMU failed: fmi2SetReal of the inputs at t = 0.000000 s returned Error", 1),
    # the event makes the vehicle 150 times heavier: it falls, hits the ground
    # and the FMU returns fmi2Discard, terminated
    ("mass_scale = ", 'mass_scale = { var = "mass_scale", scale = 100.0 }',
     "returned Discard (the FMU terminated the simulation)", None),
])
def test_a_plant_fmu_that_fails_stops_the_run_cleanly(tmp_path, old, new, reason, rows):
    p = edited_map(tmp_path, "fails", old, new)
    out = tmp_path / "out"
    r = simulate(out, "--scenario", "seed000", "--duration", "12", plant=fmu("fmi2", "QuadrotorPlant"), map_path=p)
    assert r.returncode == 2, r.stderr
    m = json.loads((out / "metrics.json").read_text())
    assert m["status"].startswith("plant fault at t = ")
    assert reason in m["stopped_reason"]
    trace = np.atleast_1d(read_csv(out / "trace.csv"))
    if rows is not None:
        assert len(trace) == rows
    else:
        assert 10.0 < trace["t"][-1] < 12.0  # flew until the crash after the event at 10 s
    assert m["last_row_t"] == trace["t"][-1]
    assert (out / "report.html").exists()
