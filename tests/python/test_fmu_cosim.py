"""libcosimpy (Open Simulation Platform's libcosim, FMI 2.0) and ecospy (Ecos,
FMI 3.0): the Quadrotor closed loop alone, and QuadrotorPlant + DualNnSmc as two
connected slaves (rotor-speed commands to the plant, the 12 states to the
controller). The pair tracks the reference; its difference from the closed-loop
FMU at the same communication step (1 ms, and 0.5 ms: half of control_dt) is
measured and bounded (the pair has one communication step of delay in the loop,
the closed loop none)."""
import numpy as np
import pytest
from fmpy import read_model_description

from fmu_helpers import fmu, vrs

STATES = ["x", "y", "z", "phi", "theta", "psi", "x_dot", "y_dot", "z_dot", "phi_dot", "theta_dot", "psi_dot"]
OMEGA = ["omega1", "omega2", "omega3", "omega4"]
STEP = 1e-3
DURATION = 10.0
# reference for every test: a step to (0.5, -0.3, 1.2) m, yaw 0.2 rad, smoothed by
# the FMUs' reference prefilter (use_reference_derivatives = false)
REF = {"x_ref": 0.5, "y_ref": -0.3, "z_ref": 1.2, "yaw_ref": 0.2}
FLAG = "use_reference_derivatives"
# m: max |position(pair) - position(closed loop)| over the run; measured 9.113e-4 m
# at a 1 ms step and 4.566e-4 m at 0.5 ms (libcosim, FMI 2.0, and ecos, FMI 3.0, alike)
PAIR_BOUND = 1e-3


def vr_of(version, model):
    return vrs(read_model_description(fmu(version, model)))


def check_tracking(pos, label):
    final = pos[-1]
    target = np.array([REF["x_ref"], REF["y_ref"], REF["z_ref"]])
    err = np.abs(final - target).max()
    print(f"\n{label}: final position {final}, error {err:.2e} m")
    assert err < 0.05, (label, final)


# ---------------------------------------------------------------- libcosimpy

def libcosim_run(with_pair: bool, step=STEP):
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    ex = CosimExecution.from_step_size(step_size=int(round(step * 1e9)))
    q = ex.add_local_slave(CosimLocalSlave(fmu_path=fmu("fmi2", "Quadrotor"), instance_name="quadrotor"))
    vq = vr_of("fmi2", "Quadrotor")
    for k, v in REF.items():
        ex.real_initial_value(q, vq[k], v)
    ex.boolean_initial_value(q, vq[FLAG], False)
    slaves = {"closed": (q, vq)}
    if with_pair:
        p = ex.add_local_slave(CosimLocalSlave(fmu_path=fmu("fmi2", "QuadrotorPlant"), instance_name="plant"))
        c = ex.add_local_slave(CosimLocalSlave(fmu_path=fmu("fmi2", "DualNnSmc"), instance_name="controller"))
        vp, vc = vr_of("fmi2", "QuadrotorPlant"), vr_of("fmi2", "DualNnSmc")
        for k, v in REF.items():
            ex.real_initial_value(c, vc[k], v)
        ex.boolean_initial_value(c, vc[FLAG], False)
        for s in STATES:
            assert ex.connect_real_variables(p, vp[s], c, vc[s]) == 0
        for o in OMEGA:
            assert ex.connect_real_variables(c, vc[o], p, vp[o]) == 0
        slaves["pair"] = (p, vp)
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    n = int(round(DURATION / step))
    out = {k: np.zeros((n, 3)) for k in slaves}
    for i in range(n):
        assert ex.step(1)
        for k, (idx, v) in slaves.items():
            out[k][i] = obs.last_real_values(idx, [v["x"], v["y"], v["z"]])
    return out


def check_pair(out, host, version, step):
    """The plant + controller pair tracks, and stays close to (but is not) the
    closed-loop FMU."""
    check_tracking(out["pair"], f"{host} QuadrotorPlant + DualNnSmc{version}, step {step * 1e3:g} ms")
    diff = np.abs(out["pair"] - out["closed"]).max()
    print(f"{host}, step {step * 1e3:g} ms: max |pair - closed loop| position difference over {DURATION} s: {diff:.3e} m")
    assert 0 < diff < PAIR_BOUND


def test_libcosim_runs_quadrotor_fmi2():
    out = libcosim_run(with_pair=False)
    check_tracking(out["closed"], "libcosim Quadrotor")


@pytest.mark.parametrize("step", [STEP, 0.5e-3])
def test_libcosim_plant_plus_controller_pair_tracks_and_matches_closed_loop(step):
    """At 0.5 ms (half of control_dt) the controller keeps its 1 ms clock and
    updates at every other communication point; the plant takes its command half a
    period after the update instead of a whole one, so the pair is closer."""
    check_pair(libcosim_run(with_pair=True, step=step), "libcosim", "", step)


# ---------------------------------------------------------------- ecospy

def ecos_run(with_pair: bool, version="fmi3", step=STEP):
    from ecospy import EcosSimulation, EcosSimulationStructure

    ss = EcosSimulationStructure()
    ss.add_model("q", fmu(version, "Quadrotor"))
    params = {f"q::{k}": v for k, v in REF.items()}
    params[f"q::{FLAG}"] = False
    if with_pair:
        ss.add_model("plant", fmu(version, "QuadrotorPlant"))
        ss.add_model("ctrl", fmu(version, "DualNnSmc"))
        for s in STATES:
            ss.make_real_connection(f"plant::{s}", f"ctrl::{s}")
        for o in OMEGA:
            ss.make_real_connection(f"ctrl::{o}", f"plant::{o}")
        params.update({f"ctrl::{k}": v for k, v in REF.items()})
        params[f"ctrl::{FLAG}"] = False
    ss.add_parameter_set("init", params)
    n = int(round(DURATION / step))
    out = {"closed": np.zeros((n, 3))}
    if with_pair:
        out["pair"] = np.zeros((n, 3))
    with EcosSimulation(structure=ss, step_size=step) as sim:
        sim.init(parameter_set="init")
        for i in range(n):
            sim.step()
            out["closed"][i] = [sim.get_real(f"q::{a}") for a in "xyz"]
            if with_pair:
                out["pair"][i] = [sim.get_real(f"plant::{a}") for a in "xyz"]
        sim.terminate()
    return out


def test_ecos_runs_quadrotor_fmi3():
    out = ecos_run(with_pair=False)
    check_tracking(out["closed"], "ecos Quadrotor (FMI 3.0)")


@pytest.mark.parametrize("step", [STEP, 0.5e-3])
def test_ecos_plant_plus_controller_pair_fmi3(step):
    check_pair(ecos_run(with_pair=True, step=step), "ecos", " (FMI 3.0)", step)


def test_readme_libcosimpy_example_runs_and_is_in_readme():
    import subprocess
    import sys
    from fmu_helpers import FMU_DIR, ROOT
    src = (ROOT / "examples" / "fmu_libcosimpy.py").read_text()
    assert src.strip() in (ROOT / "README.md").read_text(), "README's libcosimpy example differs from examples/fmu_libcosimpy.py"
    r = subprocess.run([sys.executable, str(ROOT / "examples" / "fmu_libcosimpy.py")], capture_output=True, text=True,
                       cwd=ROOT, env={"ROTORSIM_FMU_DIR": str(FMU_DIR), "PATH": ""})
    assert r.returncode == 0, r.stderr[-2000:]
    z = float(r.stdout.split("z at 10 s:")[1].split()[0])
    assert abs(z - 1.0) < 0.05, r.stdout
