"""The `Trms` FMU, FMI 2.0 and 3.0: `fmpy validate`, a fmpy simulation,
and the comparison with the native simulation: the noise-free TRMS identification
experiments that `rotorsim identify --records` writes (plant started at the operating
point u1 = 0.5 V, u2 = 0 V, multisine input, Ts = 0.1 s, 10 RK4 sub-steps), and the
packaged reference.csv of the default experiment."""
import subprocess
import sys
import zipfile

import numpy as np
import pytest
from fmpy import simulate_fmu

from fmu_helpers import TARGET, VERSIONS, Slave, fmu, read_csv

OUTPUTS = ["pitch", "pitch_rate", "yaw", "yaw_rate", "tau1", "tau2", "M_R"]


@pytest.mark.parametrize("version", VERSIONS)
def test_fmpy_validate_reports_no_problems(version):
    r = subprocess.run([sys.executable, "-m", "fmpy", "validate", fmu(version, "Trms")],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "No problems found" in r.stdout


@pytest.mark.parametrize("version", VERSIONS)
def test_interface(version):
    from fmpy import read_model_description
    md = read_model_description(fmu(version, "Trms"))
    by = {v.name: v for v in md.modelVariables}
    assert [v.name for v in md.modelVariables if v.causality == "input"] == ["u1", "u2"]
    assert [v.name for v in md.modelVariables if v.causality == "output"] == OUTPUTS
    # parameters from TrmsParams (docs/model.md#trms manual values), with units and descriptions
    for name, start, unit in [("I1", 6.8e-2, "kg.m2"), ("Mg", 0.32, "N.m"), ("kc", -0.2, "N.m"),
                              ("B1_phi", 0.1, "N.m.s/rad"), ("Tp", 2.0, "s"), ("u_max", 2.5, "V")]:
        v = by[name]
        assert v.causality == "parameter"
        assert float(v.start) == start, name
        assert (v.unit or (v.declaredType.unit if v.declaredType else None)) == unit, name
        assert v.description
    for name in ["pitch", "yaw"]:
        assert (by[name].unit or by[name].declaredType.unit) == "rad"
    # the voltages are volts (kg m2 s-3 A-1), for a host that checks or converts units
    for name in ["u1", "u2", "op_u1", "op_u2", "u_max"]:
        assert (by[name].unit or by[name].declaredType.unit) == "V", name
    volt = {u.name: u for u in md.unitDefinitions}["V"].baseUnit
    assert (volt.kg, volt.m, volt.s, volt.A) == (1, 2, -3, -1)


@pytest.fixture(scope="module")
def records(tmp_path_factory):
    """`rotorsim identify --records`: the native noise-free experiment records."""
    d = tmp_path_factory.mktemp("trms")
    exe = TARGET / "release" / "rotorsim"
    subprocess.run([str(exe), "identify", "--out", str(d), "--records"], check=True, capture_output=True)
    return {name: read_csv(d / f"trms_record_{name}.csv")
            for name in ["A_estimation", "A_validation", "B_estimation", "B_validation"]}


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("name", ["A_estimation", "B_validation"])
def test_stepped_fmu_replays_native_records_bit_identically(version, name, records):
    rec = records[name]
    s = Slave(version, "Trms")
    try:
        s.fmu.setBoolean([s.vr["start_at_operating_point"]], [True])
        s.init(0.0)
        ts = 0.1
        worst = 0.0
        for k in range(len(rec)):
            # y(k) at t = k Ts, before u(k) acts
            assert s.get("pitch") == rec["psi"][k], (k, s.get("pitch"), rec["psi"][k])
            assert s.get("yaw") == rec["phi"][k], (k, s.get("yaw"), rec["phi"][k])
            s.set("u1", rec["u1"][k])
            s.set("u2", rec["u2"][k])
            s.step(k * ts, ts)
            worst = max(worst, abs(s.get("pitch")))
        assert worst > 0.05, "the record moves the beam"
    finally:
        s.close()


@pytest.mark.parametrize("version", VERSIONS)
def test_fmpy_simulate_matches_native_record(version, records):
    """fmpy's own driver, the multisine given as an input signal."""
    rec = records["A_validation"]
    n = len(rec)
    ts = 0.1
    # Step-wise input: u(k) held over [t_k, t_k+1) (repeated time = discontinuity).
    t = np.repeat(np.arange(n + 1) * ts, 2)[1:-1]
    u1 = np.repeat(rec["u1"], 2)
    u2 = np.repeat(rec["u2"], 2)
    sig = np.array(list(zip(t, u1, u2)), dtype=[("time", float), ("u1", float), ("u2", float)])
    res = simulate_fmu(fmu(version, "Trms"), start_time=0.0, stop_time=(n - 1) * ts + 1e-9, output_interval=ts,
                       input=sig, output=OUTPUTS, start_values={"start_at_operating_point": True}, validate=True)
    assert len(res) >= n
    assert np.allclose(res["time"][:n], rec["t"], atol=1e-9)
    for ours, theirs in [("pitch", "psi"), ("yaw", "phi")]:
        err = np.max(np.abs(res[ours][:n] - rec[theirs]))
        span = np.ptp(rec[theirs])
        print(f"\n{version}: {ours} max |FMU - native| = {err:.3g} (range {span:.3g})")
        assert err <= 1e-9 * max(1.0, span), (ours, err)


@pytest.mark.parametrize("version", VERSIONS)
def test_default_experiment_matches_committed_golden(version):
    """tests/golden/Trms.csv is committed, not made at packaging: a change of the
    TRMS model fails here (regenerate deliberately: tests/python/golden.py --write)."""
    import golden
    worst, col = golden.compare("Trms", golden.simulate("Trms", version))
    print(f"\n{version}: worst relative difference {worst:.3g} ({col})")


@pytest.mark.parametrize("version", VERSIONS)
def test_default_experiment_matches_packaged_reference(version, tmp_path):
    """The archive's documentation/reference.csv is what fmpy gets (the shipped file;
    the model's behaviour is guarded by the golden test above)."""
    path = fmu(version, "Trms")
    with zipfile.ZipFile(path) as z:
        (tmp_path / "reference.csv").write_bytes(z.read("documentation/reference.csv"))
    ref = read_csv(tmp_path / "reference.csv")
    res = simulate_fmu(path, output_interval=0.1, output=OUTPUTS)  # default: 20 s, u1 = 0.5 V, u2 = 0
    assert len(res) == len(ref) == 201
    for o in OUTPUTS:
        assert np.allclose(res[o], ref[o], rtol=1e-12, atol=1e-12), o
    # u1 = 0.5 V lifts the beam from rest; the cross reaction turns it in yaw (kc < 0 → yaw > 0)
    assert np.mean(res["pitch"][-100:]) > 0.1
    assert res["yaw_rate"][-1] > 0.0
