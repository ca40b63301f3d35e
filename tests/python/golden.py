"""Committed golden results of the FMUs (tests/golden/*.csv) and the one command that
regenerates them.

The FMU tests compare fmpy runs of the packaged FMUs against these files, which are
committed, so a change of model behaviour fails the tests instead of being copied
into a freshly packaged reference. A deliberate change of behaviour regenerates them
in the same commit, with the reason in the commit message:

    scripts/package-fmus.sh && .venv/bin/python tests/python/golden.py --write

Each case is a short fmpy simulation of the FMI 3.0 archive, recorded every
`every` communication steps (decimated: the files stay small)."""
import argparse
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from fmu_helpers import ROOT, fmu  # noqa: E402

GOLDEN_DIR = ROOT / "tests" / "golden"

STATES = ["x", "y", "z", "phi", "theta", "psi", "x_dot", "y_dot", "z_dot", "phi_dot", "theta_dot", "psi_dot"]
# Relative tolerance of the comparison: far below any change of behaviour, above the
# last-bit differences another libm could give. A run here reproduces the file exactly.
RTOL, ATOL = 1e-12, 1e-12

CASES = {
    # closed loop, default controller: step in all four references, a constant force
    "Quadrotor": dict(model="Quadrotor", stop=10.0, step=1e-3, every=50,
                      start={"x_ref": 0.5, "y_ref": -0.3, "z_ref": 1.5, "yaw_ref": 0.3, "d_x": 0.2,
                             "use_reference_derivatives": False},
                      outputs=STATES + ["U1", "U2", "U3", "U4", "omega1", "omega2", "omega3", "omega4",
                                        "dual_nn_smc.sliding_surface_z", "dual_nn_smc.corrective_gain_x",
                                        "dual_nn_smc.norm_W_trans"]),
    # the same with the PD baseline through the `controller` parameter
    "Quadrotor_pd": dict(model="Quadrotor", stop=10.0, step=1e-3, every=50, controller="pd",
                         start={"x_ref": 0.5, "y_ref": -0.3, "z_ref": 1.5, "yaw_ref": 0.3, "d_x": 0.2,
                             "use_reference_derivatives": False},
                         outputs=STATES + ["U1", "U2", "U3", "U4", "omega1", "omega2", "omega3", "omega4"]),
    # the plant alone, rotor speeds 1 % above hover (200 rad/s) and unbalanced: climbs, tilts, yaws
    "QuadrotorPlant": dict(model="QuadrotorPlant", stop=2.0, step=1e-3, every=20,
                           start={"omega1": 202.2, "omega2": 202.0, "omega3": 202.1, "omega4": 202.0},
                           outputs=STATES + ["rotor_speed1", "rotor_speed2", "rotor_speed3", "rotor_speed4"]),
    # the controller alone, fed a fixed measured state below its reference
    "DualNnSmc": dict(model="DualNnSmc", stop=2.0, step=1e-3, every=20,
                      start={"z": 0.5, "x": 0.1, "z_ref": 1.0},
                      outputs=["omega1", "omega2", "omega3", "omega4", "U1", "U2", "U3", "U4",
                               "dual_nn_smc.sliding_surface_z", "dual_nn_smc.corrective_gain_z"]),
    # the TRMS default experiment (20 s, u1 = 0.5 V, u2 = 0 V)
    "Trms": dict(model="Trms", stop=20.0, step=0.1, every=1, start={},
                 outputs=["pitch", "pitch_rate", "yaw", "yaw_rate", "tau1", "tau2", "M_R"]),
}


def controller_index(path, name):
    """The `controller` parameter's value for a registry name (its description lists them)."""
    from fmpy import read_model_description
    md = read_model_description(path)
    v = next(v for v in md.modelVariables if v.name == "controller")
    import re
    pairs = dict((n, int(i)) for i, n in re.findall(r"(\d+)\s*=\s*([a-z0-9-]+)", v.description))
    assert name in pairs, f"'{name}' not in the controller parameter's description: {v.description}"
    return pairs[name]


def simulate(name, version="fmi3"):
    """The case `name` as fmpy runs it: a structured array, decimated."""
    from fmpy import simulate_fmu
    c = CASES[name]
    path = fmu(version, c["model"])
    start = dict(c["start"])
    if "controller" in c:
        start["controller"] = controller_index(path, c["controller"])
    res = simulate_fmu(path, start_time=0.0, stop_time=c["stop"], output_interval=c["step"],
                       start_values=start, output=c["outputs"], validate=True)
    n = int(round(c["stop"] / c["step"]))
    assert len(res) == n + 1, (name, len(res))
    return res[::c["every"]]


def path_of(name):
    return GOLDEN_DIR / f"{name}.csv"


def write(name, res):
    cols = res.dtype.names
    lines = [",".join(cols)]
    for row in res:
        lines.append(",".join(repr(float(v)) for v in row))
    path_of(name).write_text("\n".join(lines) + "\n")


def read(name):
    return np.genfromtxt(path_of(name), delimiter=",", names=True, dtype=float, deletechars="")


def compare(name, res):
    """(worst relative difference, column) of a run against the golden file; asserts."""
    ref = read(name)
    assert ref.dtype.names == res.dtype.names, (ref.dtype.names, res.dtype.names)
    assert len(ref) == len(res), (len(ref), len(res))
    worst, where = 0.0, None
    for col in ref.dtype.names:
        a, b = np.asarray(res[col], float), np.asarray(ref[col], float)
        d = np.abs(a - b) / np.maximum(1.0, np.abs(b))
        if d.max() > worst:
            worst, where = float(d.max()), col
        bad = ~np.isclose(a, b, rtol=RTOL, atol=ATOL)
        assert not bad.any(), (
            f"{name}: {col} differs from tests/golden/{name}.csv at t = {res['time'][bad][0]:.3f} s "
            f"({a[bad][0]!r} vs {b[bad][0]!r}). If the model changed on purpose, regenerate with "
            f"`.venv/bin/python tests/python/golden.py --write` and give the reason in the commit.")
    return worst, where


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--write", action="store_true", help="overwrite tests/golden/*.csv")
    ap.add_argument("cases", nargs="*", help=f"subset of {', '.join(CASES)}")
    a = ap.parse_args()
    GOLDEN_DIR.mkdir(parents=True, exist_ok=True)
    for name in a.cases or CASES:
        res = simulate(name)
        if a.write:
            write(name, res)
            print(f"wrote {path_of(name).relative_to(ROOT)} ({len(res)} rows)")
        else:
            worst, col = compare(name, res)
            print(f"{name}: matches (worst relative difference {worst:.3g} in {col})")


if __name__ == "__main__":
    main()
