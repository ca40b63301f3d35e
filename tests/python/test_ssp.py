"""The SSP 1.0 package target/fmu/QuadrotorPair.ssp (`fmu-tool ssp`, from
rotorsim_model::cosim::SYSTEMS): QuadrotorPlant + DualNnSmc (FMI 2.0
co-simulation) connected states -> controller and rotor commands -> plant, with
the seed000 parameter set. It runs in fmpy (fmpy.ssp.simulation.simulate_ssp),
libcosimpy (CosimExecution.from_ssp_file) and ecospy (EcosSimulation(ssp_path=...)),
and in each the plant's position stays within the connected pair's bound of the
closed-loop Quadrotor FMU (test_fmu_cosim.py) with the same set-point."""
import subprocess
import sys

import numpy as np
import pytest

from fmu_helpers import FMU_DIR
from test_fmu_cosim import DURATION, FLAG, PAIR_BOUND, REF, STEP, check_tracking, libcosim_run

SSP = str(FMU_DIR / "QuadrotorPair.ssp")
XYZ = ["x", "y", "z"]


@pytest.fixture(scope="module")
def closed_loop():
    """The closed-loop Quadrotor FMU (FMI 2.0, libcosim) under the set-point."""
    return libcosim_run(with_pair=False)["closed"]


def read_sets():
    """The package's parameter sets, per component (fmpy's reader)."""
    from fmpy.ssp.ssd import read_ssd, read_ssv
    ssd = read_ssd(SSP)  # validates against the SSP 1.0 schema
    sets = {}
    for c in ssd.system.elements:
        (binding,) = c.parameterBindings
        sets[c.name] = read_ssv(SSP, binding.source)
    return ssd, sets


def test_package_is_valid_ssp_and_carries_the_set_point():
    ssd, sets = read_sets()
    assert {c.name: c.source for c in ssd.system.elements} == {
        "plant": "resources/QuadrotorPlant.fmu", "controller": "resources/DualNnSmc.fmu"}
    conns = {(c.startElement, c.startConnector, c.endElement, c.endConnector) for c in ssd.system.connections}
    assert len(conns) == 16
    assert ("controller", "omega3", "plant", "omega3") in conns and ("plant", "psi_dot", "controller", "psi_dot") in conns
    ctrl = {p.name: p.value for p in sets["controller"].parameters}
    assert {k: float(ctrl[k]) for k in REF} == REF
    assert ctrl[FLAG] == "false"
    assert sets["plant"].name == sets["controller"].name == "seed000"


def test_fmpy_simulate_ssp(closed_loop):
    """fmpy's simulate_ssp takes the parameter set as an argument (it does not
    read the package's bindings): the bound sets, with the component names as
    prefix, as the SSP binding applies them. fmpy starts every connector at 0
    (the plant's first step is without thrust) and records after each step."""
    from fmpy.ssp.ssd import Parameter, ParameterSet
    from fmpy.ssp.simulation import simulate_ssp
    _, sets = read_sets()
    ps = ParameterSet(name="seed000")
    for comp, s in sets.items():
        for p in s.parameters:
            # fmpy's set_value compares a Boolean with 0.0: give it a bool, not the literal
            value = (p.value == "true") if p.type == "Boolean" else p.value
            ps.parameters.append(Parameter(name=f"{comp}.{p.name}", type=p.type, value=value))
    r = simulate_ssp(SSP, stop_time=DURATION, step_size=STEP, parameter_set=ps)
    pos = np.column_stack([r[f"plant.{a}"] for a in XYZ])
    n = min(len(pos), len(closed_loop))
    check_tracking(pos, "fmpy SSP QuadrotorPair")
    diff = np.abs(pos[:n] - closed_loop[:n]).max()
    print(f"fmpy SSP: max |pair - closed loop| position difference over {DURATION} s: {diff:.3e} m")
    assert 0 < diff < PAIR_BOUND


def test_libcosim_from_ssp_file(closed_loop):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    ex = CosimExecution.from_ssp_file(ssp_path=SSP, step_size=int(round(STEP * 1e9)))
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    plant = ex.slave_index_from_instance_name("plant")
    refs = {v.name.decode(): v.reference for v in ex.slave_variables(plant)}
    n = int(round(DURATION / STEP))
    pos = np.zeros((n, 3))
    for i in range(n):
        assert ex.step(1)
        pos[i] = obs.last_real_values(plant, [refs[a] for a in XYZ])
    check_tracking(pos, "libcosim SSP QuadrotorPair")
    diff = np.abs(pos - closed_loop).max()
    print(f"libcosim SSP: max |pair - closed loop| position difference over {DURATION} s: {diff:.3e} m")
    assert 0 < diff < PAIR_BOUND


def test_ecos_from_ssp(closed_loop, tmp_path, monkeypatch):
    from ecospy import EcosSimulation

    # ecos unpacks the SSP below $TMPDIR (ecos_ssp_<uuid>) and leaves it there
    monkeypatch.setenv("TMPDIR", str(tmp_path))
    n = int(round(DURATION / STEP))
    pos = np.zeros((n, 3))
    with EcosSimulation(ssp_path=SSP, step_size=STEP) as sim:
        sim.init(parameter_set="seed000")
        for i in range(n):
            sim.step()
            pos[i] = [sim.get_real(f"plant::{a}") for a in XYZ]
        sim.terminate()
    check_tracking(pos, "ecos SSP QuadrotorPair")
    diff = np.abs(pos - closed_loop).max()
    print(f"ecos SSP: max |pair - closed loop| position difference over {DURATION} s: {diff:.3e} m")
    assert 0 < diff < PAIR_BOUND
