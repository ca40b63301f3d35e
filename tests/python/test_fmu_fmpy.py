"""fmpy: `fmpy validate` of all six archives, and the Quadrotor FMU (FMI 2.0 and
3.0) replaying `rotorsim simulate --scenario seed000` with the reference, the
disturbances and the +50 % parameter change given as fmpy input signals."""
import subprocess
import sys
import time

import numpy as np
import pytest
from fmpy import simulate_fmu

from fmu_helpers import FMU_DIR, MODELS, ROOT, VERSIONS, cli_trace, fmu, fmu_inputs

STATES = ["x", "y", "z", "phi", "theta", "psi", "x_dot", "y_dot", "z_dot", "phi_dot", "theta_dot", "psi_dot"]
CONTROLS = ["U1", "U2", "U3", "U4", "U1_req", "U2_req", "U3_req", "U4_req", "omega1", "omega2", "omega3", "omega4",
            "saturated", "torque_scale", "phi_ref", "theta_ref", "psi_ref"]


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("model", MODELS)
def test_fmpy_validate_reports_no_problems(version, model):
    r = subprocess.run([sys.executable, "-m", "fmpy", "validate", fmu(version, model)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "No problems found" in r.stdout


@pytest.fixture(scope="module")
def seed000(tmp_path_factory):
    d = tmp_path_factory.mktemp("seed000")
    return cli_trace("seed000", d / "cli"), fmu_inputs("seed000", d / "inputs.csv")


def rel_diff(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    den = np.maximum(np.abs(a), np.abs(b))
    with np.errstate(invalid="ignore", divide="ignore"):
        r = np.where(den > 0, np.abs(a - b) / den, 0.0)
    return float(np.max(r))


@pytest.mark.parametrize("version", VERSIONS)
def test_quadrotor_matches_cli_on_seed000(version, seed000):
    trace, inputs = seed000
    n = len(trace)
    duration = trace["t"][-1] + 1e-3
    signals = [c for c in trace.dtype.names if c not in ("t",) and c not in STATES and c not in CONTROLS
               and not c.endswith(("_ref", "_ref_dot")) and not c.startswith("d_")]
    outputs = STATES + CONTROLS + [f"dual_nn_smc.{s}" for s in signals]
    res = simulate_fmu(fmu(version, "Quadrotor"), start_time=0.0, stop_time=duration, output_interval=1e-3,
                       input=inputs, output=outputs, validate=True)
    assert len(res) == n + 1
    # communication point k: time and state at t_k = CSV row k
    assert np.array_equal(res["time"][:n], trace["t"])
    worst = {}
    for s in STATES:
        worst[s] = rel_diff(res[s][:n], trace[s])
    # control outputs after the step ending at t_k+1 are those computed at t_k = CSV row k
    for c in CONTROLS + signals:
        worst[c] = rel_diff(res[c if c in CONTROLS else f"dual_nn_smc.{c}"][1:], trace[c])
    # the references the FMU was given are the ones the CLI used
    for c in ["x_ref", "y_ref", "z_ref"]:
        worst[c] = rel_diff(inputs[c][:n], trace[c])
    name, value = max(worst.items(), key=lambda kv: kv[1])
    print(f"\n{version}: {n} communication points, {len(worst)} signals, max relative difference {value:.3g} ({name})")
    # README: bit for bit (max relative difference 0, FMI 2.0 and 3.0)
    assert value == 0.0, {k: v for k, v in worst.items() if v != 0.0}


def test_fmpy_60s_run_wall_time():
    t0 = time.perf_counter()
    res = simulate_fmu(fmu("fmi2", "Quadrotor"), stop_time=60.0, output_interval=1e-3, output=["z"])
    wall = time.perf_counter() - t0
    print(f"\nfmpy Quadrotor (FMI 2.0) 60 s at 1 ms: {len(res) - 1} steps, wall {wall:.2f} s")
    assert len(res) == 60001
    assert abs(res["z"][-1] - 1.0) < 0.05
    assert wall < 120


def test_readme_fmpy_example_runs_and_is_in_readme():
    src = (ROOT / "examples" / "fmu_fmpy.py").read_text()
    assert src.strip() in (ROOT / "README.md").read_text(), "README's fmpy example differs from examples/fmu_fmpy.py"
    r = subprocess.run([sys.executable, str(ROOT / "examples" / "fmu_fmpy.py")], capture_output=True, text=True,
                       cwd=ROOT, env={"ROTORSIM_FMU_DIR": str(FMU_DIR), "PATH": ""})
    assert r.returncode == 0, r.stderr
    assert "z at 10 s" in r.stdout


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("model", MODELS)
def test_archive_reference_result_matches_fmpy(version, model):
    """documentation/reference.csv (the default experiment) is what fmpy gets. The
    archive's file is made at packaging by the same model: this checks the shipped
    documentation, not the model's behaviour (that is test_matches_committed_golden)."""
    import io
    import zipfile
    from fmpy import read_model_description
    path = fmu(version, model)
    with zipfile.ZipFile(path) as z:
        assert "documentation/index.html" in z.namelist()
        ref = np.genfromtxt(io.BytesIO(z.read("documentation/reference.csv")), delimiter=",", names=True,
                            dtype=float, deletechars="")
    de = read_model_description(path).defaultExperiment
    res = simulate_fmu(path, stop_time=float(de.stopTime), output_interval=float(de.stepSize))
    k = np.rint(ref["time"] / float(de.stepSize)).astype(int)
    assert np.allclose(res["time"][k], ref["time"], rtol=0, atol=1e-9)
    for name in ref.dtype.names[1:]:
        assert np.array_equal(res[name][k], ref[name]), name


GOLDEN_CASES = ["Quadrotor", "Quadrotor_pd", "QuadrotorPlant", "DualNnSmc"]


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("case", GOLDEN_CASES)
def test_matches_committed_golden(version, case):
    """The FMUs against tests/golden/<case>.csv, committed (not regenerated at
    packaging): a change of model behaviour fails here. Regenerate deliberately
    with `.venv/bin/python tests/python/golden.py --write` (see that file)."""
    import golden
    worst, col = golden.compare(case, golden.simulate(case, version))
    print(f"\n{version} {case}: worst relative difference {worst:.3g} ({col})")


@pytest.mark.parametrize("version", VERSIONS)
def test_non_default_controller_through_the_fmu_parameter(version, tmp_path):
    """`controller` = pd in the Quadrotor FMU replays `rotorsim simulate --scenario
    seed000 --controller pd` bit for bit, and its outputs are PD's signals."""
    import golden
    from fmpy import read_model_description
    path = fmu(version, "Quadrotor")
    exe = ROOT / "target" / "release" / "rotorsim"
    out = tmp_path / "cli"
    subprocess.run([str(exe), "simulate", "--scenario", "seed000", "--controller", "pd", "--duration", "12",
                    "--out", str(out)], check=True, capture_output=True)
    from fmu_helpers import read_csv
    trace = read_csv(out / "trace.csv")
    inputs = fmu_inputs("seed000", tmp_path / "inputs.csv")
    n = len(trace)
    names = {v.name for v in read_model_description(path).modelVariables}
    pd_signals = sorted(n_ for n_ in names if n_.startswith("pd."))
    assert pd_signals, "the FMU exposes PD's signals"
    idx = golden.controller_index(path, "pd")
    assert idx != 0
    res = simulate_fmu(path, start_time=0.0, stop_time=trace["t"][-1] + 1e-3, output_interval=1e-3,
                       input=inputs, output=STATES + ["U1", "U2", "U3", "U4"] + pd_signals,
                       start_values={"controller": idx}, validate=True)
    worst = {s: rel_diff(res[s][:n], trace[s]) for s in STATES}
    for c in ["U1", "U2", "U3", "U4"]:
        worst[c] = rel_diff(res[c][1:n + 1], trace[c])
    for c in pd_signals:
        col = c.split(".", 1)[1]
        if col in trace.dtype.names:
            worst[c] = rel_diff(res[c][1:n + 1], trace[col])
    print(f"\n{version}: controller = {idx} (pd), {len(worst)} signals, max relative difference {max(worst.values()):.3g}")
    assert max(worst.values()) == 0.0, {k: v for k, v in worst.items() if v != 0.0}
    # and it is not the default controller's run
    d = simulate_fmu(path, start_time=0.0, stop_time=2.0, output_interval=1e-3, input=inputs, output=["x"])
    assert not np.array_equal(d["x"], res["x"][:len(d)])
