"""Model Exchange (FMI 2.0 and 3.0) of `QuadrotorPlant` and `Trms`, in the same
archives as co-simulation: fmpy integrates the Model Exchange FMU with CVode
(rtol 1e-8) under a recorded, piecewise-constant input, and the states match
the co-simulation FMU (its internal RK4) driven by the same input; the
directional derivatives (fmi2GetDirectionalDerivative, fmi3GetDirectionalDerivative)
and the adjoint (fmi3GetAdjointDerivative) match central finite differences
of the derivatives at random states. docs/fmu.md, "Model Exchange and Jacobians"."""
import subprocess

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu

from fmu_helpers import TARGET, VERSIONS, Slave, fmu, read_csv, vrs

QUAD_STATES = ["x", "y", "z", "phi", "theta", "psi", "x_dot", "y_dot", "z_dot", "phi_dot", "theta_dot", "psi_dot"]
TRMS_STATES = ["pitch", "pitch_rate", "yaw", "yaw_rate", "tau1", "tau2", "x_R"]


@pytest.fixture(scope="module")
def recordings(tmp_path_factory):
    """Recorded inputs: the rotor-speed commands and disturbances of the native
    seed000 run (first 1.5 s, one value per 1 ms control period, started at its
    initial state), and the TRMS identification experiment A (multisine u1, 0.1 s)."""
    d = tmp_path_factory.mktemp("me")
    exe = TARGET / "release" / "rotorsim"
    subprocess.run([str(exe), "simulate", "--scenario", "seed000", "--out", str(d / "q")], check=True,
                   capture_output=True)
    subprocess.run([str(exe), "identify", "--out", str(d / "t"), "--records"], check=True, capture_output=True)
    q = read_csv(d / "q" / "trace.csv")[:1501]
    t = read_csv(d / "t" / "trms_record_A_estimation.csv")[:201]
    quad = dict(t=q["t"], inputs={n: q[n] for n in ["omega1", "omega2", "omega3", "omega4",
                                                   "d_x", "d_y", "d_z", "d_phi", "d_theta", "d_psi"]},
                start={f"{n}_0": float(q[n][0]) for n in QUAD_STATES})
    trms = dict(t=t["t"], inputs={"u1": t["u1"], "u2": t["u2"]},
                start={"start_at_operating_point": True, "op_u1": float(t["u1"][0])})
    return {"QuadrotorPlant": (quad, QUAD_STATES), "Trms": (trms, TRMS_STATES)}


def zoh_signal(rec):
    """The recorded samples held over each period, as fmpy input with a
    discontinuity (two rows at the same time) at every sample time."""
    t, names = rec["t"], list(rec["inputs"])
    rows = []
    for k in range(len(t) - 1):
        u = tuple(float(rec["inputs"][n][k]) for n in names)
        rows.append((t[k],) + u)
        rows.append((t[k + 1],) + u)
    return np.array(rows, dtype=[("time", float)] + [(n, float) for n in names])


def cosim(version, model, rec, states):
    """The co-simulation FMU stepped over the recorded periods."""
    s = Slave(version, model)
    try:
        for n, v in rec["start"].items():
            if isinstance(v, bool):
                s.fmu.setBoolean([s.vr[n]], [v])
            else:
                s.set(n, v)
        s.init(0.0)
        out = [[s.get(n) for n in states]]
        t = rec["t"]
        for k in range(len(t) - 1):
            for n, u in rec["inputs"].items():
                s.set(n, float(u[k]))
            s.step(float(t[k]), float(t[k + 1] - t[k]))
            out.append([s.get(n) for n in states])
        return np.array(out)
    finally:
        s.close()


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("model", ["QuadrotorPlant", "Trms"])
def test_cvode_model_exchange_matches_cosimulation(version, model, recordings):
    rec, states = recordings[model]
    cs = cosim(version, model, rec, states)
    t = rec["t"]
    me = simulate_fmu(fmu(version, model), fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-8,
                      start_values=rec["start"], input=zoh_signal(rec), stop_time=float(t[-1]),
                      output_interval=float(t[1] - t[0]), output=states)
    # fmpy records the output grid and every event time; compare at the grid
    me_t = me["time"]
    idx = [int(np.searchsorted(me_t, tk - 1e-12)) for tk in t]
    assert np.allclose(me_t[idx], t, atol=1e-9)
    me_x = np.array([[me[n][i] for n in states] for i in idx])
    rms = np.sqrt(np.mean((me_x - cs) ** 2, axis=0))
    print(model, version, "RMS state difference ME (CVode) vs CS (RK4):", dict(zip(states, rms)))
    assert np.all(rms <= 1e-4), dict(zip(states, rms))
    # and the flight moves: not a trivial agreement
    assert np.max(np.ptp(cs, axis=0)) > 0.05


class Me:
    """A low-level Model Exchange instance (fmpy FMU2Model / FMU3Model)."""

    def __init__(self, version, model, tmp):
        self.version = version
        self.md = read_model_description(fmu(version, model))
        d = extract(fmu(version, model), str(tmp))
        if version == "fmi2":
            from fmpy.fmi2 import FMU2Model
            self.fmu = FMU2Model(guid=self.md.guid, unzipDirectory=d,
                                 modelIdentifier=self.md.modelExchange.modelIdentifier, instanceName="me")
            self.fmu.instantiate()
            self.fmu.setupExperiment(startTime=0.0)
            self.fmu.enterInitializationMode()
            self.fmu.exitInitializationMode()
        else:
            from fmpy.fmi3 import FMU3Model
            self.fmu = FMU3Model(guid=self.md.guid, unzipDirectory=d,
                                 modelIdentifier=self.md.modelExchange.modelIdentifier, instanceName="me")
            self.fmu.instantiate()
            self.fmu.enterInitializationMode(startTime=0.0)
            self.fmu.exitInitializationMode()
        self.vr = vrs(self.md)
        self.fmu.enterContinuousTimeMode()
        self.n = len(self.md.derivatives)
        self.states = [d.variable.derivative.valueReference for d in self.md.derivatives]
        self.ders = [d.variable.valueReference for d in self.md.derivatives]

    def set(self, vr, v):
        (self.fmu.setReal if self.version == "fmi2" else self.fmu.setFloat64)(vr, v)

    def set_states(self, x):
        from ctypes import c_double
        self.fmu.setContinuousStates((c_double * len(x))(*x), len(x))

    def rhs(self):
        from ctypes import c_double
        out = (c_double * self.n)()
        if self.version == "fmi2":
            self.fmu.getDerivatives(out, self.n)
        else:
            self.fmu.getContinuousStateDerivatives(out, self.n)
        return np.array(out)

    def dd(self, unknowns, knowns, seed):
        if self.version == "fmi2":
            return np.array(self.fmu.getDirectionalDerivative(unknowns, knowns, list(seed)))
        return np.array(self.fmu.getDirectionalDerivative(unknowns, knowns, list(seed), len(unknowns)))

    def adjoint(self, unknowns, knowns, seed):
        return np.array(self.fmu.getAdjointDerivative(unknowns, knowns, list(seed), len(knowns)))

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("model", ["QuadrotorPlant", "Trms"])
def test_directional_derivatives_match_central_differences(version, model, tmp_path):
    m = Me(version, model, tmp_path)
    rng = np.random.default_rng(7)
    inputs = {"QuadrotorPlant": ["omega1", "omega2", "omega3", "omega4", "d_x", "d_psi"],
              "Trms": ["u1", "u2"]}[model]
    in_vr = [m.vr[n] for n in inputs]
    try:
        worst = 0.0
        for trial in range(5):
            if model == "QuadrotorPlant":
                x = np.concatenate([rng.uniform(0.5, 2, 3), rng.uniform(-0.4, 0.4, 3), rng.uniform(-1, 1, 6)])
                u = np.concatenate([rng.uniform(150, 250, 4), rng.uniform(-0.5, 0.5, 2)])
            else:
                x = np.concatenate([rng.uniform(-0.5, 0.5, 4), rng.uniform(0.2, 1.0, 3)])
                u = rng.uniform(-1.5, 1.5, 2)
            m.set(in_vr, list(u))
            m.set_states(list(x))
            knowns = m.states + in_vr
            z = np.concatenate([x, u])
            jac = np.array([m.dd(m.ders, knowns, np.eye(len(knowns))[j]) for j in range(len(knowns))]).T
            fd = np.zeros_like(jac)
            for j in range(len(knowns)):
                h = 1e-6 * max(1.0, abs(z[j]))
                for sgn in (1, -1):
                    zz = z.copy()
                    zz[j] += sgn * h
                    m.set(in_vr, list(zz[len(x):]))
                    m.set_states(list(zz[:len(x)]))
                    fd[:, j] += sgn * m.rhs() / (2 * h)
            m.set(in_vr, list(u))
            m.set_states(list(x))
            scale = np.maximum(np.abs(jac).max(axis=1, keepdims=True), 1e-12)
            err = np.abs(jac - fd) / scale
            worst = max(worst, err.max())
            assert err.max() <= 1e-6, (trial, np.unravel_index(err.argmax(), err.shape), err.max())
            # a random seed: J v in one call
            v = rng.normal(size=len(knowns))
            assert np.allclose(m.dd(m.ders, knowns, v), jac @ v, rtol=1e-12, atol=1e-12)
            if version == "fmi3":
                w = rng.normal(size=len(m.ders))
                assert np.allclose(m.adjoint(m.ders, knowns, w), jac.T @ w, rtol=1e-12, atol=1e-12)
        print(model, version, "worst relative error AD vs central FD:", worst)
    finally:
        m.close()


@pytest.mark.parametrize("version", VERSIONS)
def test_an_input_that_leaves_the_plant_unliftable_warns_at_the_next_integrator_step(version, tmp_path):
    """Model Exchange applies mass_scale at once; the integrator step that
    completes with it returns the warning status (once), as doStep does."""
    from ctypes import byref
    m = Me(version, "QuadrotorPlant", tmp_path)
    if version == "fmi2":
        from fmpy.fmi2 import fmi2Boolean as Bool
        raw = m.fmu.fmi2CompletedIntegratorStep
    else:
        from fmpy.fmi3 import fmi3Boolean as Bool
        raw = m.fmu.fmi3CompletedIntegratorStep

    def completed():
        event, terminate = Bool(), Bool()
        return raw(m.fmu.component, Bool(True), byref(event), byref(terminate))

    try:
        assert completed() == 0
        m.set([m.vr["mass_scale"]], [20.0])  # 20 x 0.486 kg needs 894 rad/s; omega_max is 400
        assert completed() == 1  # Warning
        assert completed() == 0  # said once
        m.set([m.vr["mass_scale"]], [1.0])
        assert completed() == 0
    finally:
        m.close()
