"""The Python package `rotorsim` (PyO3 native module) against the CLI.

Python results must equal the CLI's bit for bit; bad input raises clear
exceptions and never crashes the interpreter.
"""

import contextlib
import json
import math
import os
import re
import signal
import subprocess
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

import rotorsim

ROOT = Path(__file__).resolve().parents[2]
CLI = ROOT / "target" / "release" / "rotorsim"


def cli(*args, cwd=None):
    r = subprocess.run([str(CLI), *args], capture_output=True, text=True, timeout=300, cwd=cwd)
    return r


def same_bits(a, b):
    a = np.ascontiguousarray(a, dtype=np.float64)
    b = np.ascontiguousarray(b, dtype=np.float64)
    return a.shape == b.shape and np.array_equal(a.view(np.int64), b.view(np.int64))


def cli_trace(tmp_path, *args):
    out = tmp_path / "cli"
    r = cli("simulate", *args, "--format", "parquet", "--out", str(out), "--json")
    assert r.returncode == 0, r.stderr
    table = pq.read_table(out / "trace.parquet")
    metrics = json.loads((out / "metrics.json").read_text())
    return {c: table.column(c).to_numpy() for c in table.column_names}, metrics


def assert_same_run(py, trace, metrics):
    assert list(py.trace) == list(trace), "column names and order"
    for c in trace:
        assert same_bits(py.trace[c], trace[c]), f"column {c} differs"
    assert py.metrics == metrics["metrics"]
    for k in ["scenario", "controller", "status", "t_end", "steps", "warnings"]:
        assert py.summary[k] == metrics[k], k


def test_seed000_equals_the_cli_bit_for_bit(tmp_path):
    trace, metrics = cli_trace(tmp_path, "--scenario", "seed000")
    r = rotorsim.simulate("seed000")
    assert r.status == "ok" and r.ok
    assert len(r.trace["t"]) == 40000
    assert_same_run(r, trace, metrics)
    assert r.units["t"] == "s" and r.units["z"] == "m"
    # the scenario that ran, as TOML, runs again to the same trace
    again = rotorsim.simulate(r.scenario_toml)
    assert same_bits(again.trace["x"], r.trace["x"])


def test_a_dict_with_overrides_equals_the_cli_config(tmp_path):
    cfg = tmp_path / "s.toml"
    cfg.write_text(
        'preset = "circle"\n[plant]\nmass = 0.6\n[sim]\nduration = 6.0\nmetrics_start = 1.0\n'
    )
    trace, metrics = cli_trace(tmp_path, "--config", str(cfg), "--controller", "backstepping-smc")
    r = rotorsim.simulate(
        {"preset": "circle", "plant": {"mass": 0.6}},
        controller="backstepping-smc",
        overrides={"sim.duration": 6.0, "sim": {"metrics_start": 1.0}},
    )
    # the CLI names a file's scenario "<preset>+file"
    assert r.summary["scenario"] == "circle+file"
    assert_same_run(r, trace, metrics)
    # the file path itself is a scenario source too
    p = rotorsim.simulate(cfg, controller="backstepping-smc")
    assert same_bits(p.trace["y"], trace["y"])


def test_an_override_into_an_array_equals_the_cli_config(tmp_path):
    # a path with an index, as a campaign's [set] takes it: seed000's parameter
    # change moved to 5 s, against the file that writes the whole event
    cfg = tmp_path / "s.toml"
    cfg.write_text(
        'preset = "seed000"\n[sim]\nduration = 8.0\n'
        "[[events.param_change]]\nt = 5.0\nmass = 1.5\ninertia = 1.5\ndrag = 1.5\n"
    )
    trace, metrics = cli_trace(tmp_path, "--config", str(cfg))
    r = rotorsim.simulate(
        {"preset": "seed000"}, overrides={"sim.duration": 8.0, "events.param_change[0].t": 5.0}
    )
    assert_same_run(r, trace, metrics)
    # merged tables first, then the indexed path: a sum's part set by index
    w = rotorsim.simulate("hover", duration=1.0, overrides={
        "disturbance": {"kind": "sum", "parts": [{"kind": "wind", "accel": 0.0}]},
        "disturbance.parts[0].accel": 0.7,
    })
    assert 'accel = 0.7' in w.scenario_toml
    with pytest.raises(ValueError, match=r"`events.param_change\[3\].t`: no such field"):
        rotorsim.simulate("seed000", duration=1.0, overrides={"events.param_change[3].t": 5.0})
    with pytest.raises(ValueError, match=r"`events.param_change\[0\].mass`: must be finite and positive"):
        rotorsim.simulate("seed000", duration=1.0, overrides={"events.param_change[0].mass": -1.0})
    with pytest.raises(ValueError, match=r"`events.param_change\[x\].t`: bad index `x`"):
        rotorsim.simulate("seed000", duration=1.0, overrides={"events.param_change[x].t": 1.0})


def test_numpy_values_in_overrides_are_the_plain_ones():
    # a numpy user passes arrays and numpy scalars; an np.int64 stays an integer
    # (sim.seed and sim.log_every take integers), an array becomes a list
    plain = rotorsim.simulate(
        "hover",
        duration=1.0,
        overrides={"reference.to": [0.5, -0.5, 1.5], "sim.seed": 3, "sim.log_every": 2},
    )
    arrays = rotorsim.simulate(
        "hover",
        duration=np.float64(1.0),
        overrides={
            "reference.to": np.array([0.5, -0.5, 1.5]),
            "sim": {"seed": np.int64(3), "log_every": np.uint8(2)},
        },
    )
    assert arrays.scenario_toml == plain.scenario_toml
    assert same_bits(arrays.trace["y"], plain.trace["y"])
    # a whole waypoint route as a 2-D array
    route = np.array([[0.0, 0.0, 1.0, 0.0], [1.0, 0.0, 1.0, 0.0]])
    r = rotorsim.simulate(
        "hover",
        duration=1.0,
        overrides={"reference": {"kind": "waypoints", "points": route, "segment_time": 2.0, "prefilter_omega": 2.0}},
    )
    assert r.status == "ok"


def test_an_integer_past_64_bits_is_refused_by_its_field():
    # a TOML integer is 64-bit; past it the field's own check names the value
    # (it was a TypeError "integer out of the 64-bit range")
    with pytest.raises(ValueError, match="plant.mass"):
        rotorsim.simulate("hover", duration=0.5, overrides={"plant.mass": 10**30})
    with pytest.raises(ValueError, match="sim.seed"):
        rotorsim.simulate("hover", duration=0.5, overrides={"sim.seed": np.uint64(2**64 - 1)})
    # an array of strings is still refused by the field, by name
    with pytest.raises(ValueError, match=r"reference\.to\[0\]"):
        rotorsim.simulate("hover", duration=1.0, overrides={"reference.to": np.array(["a", "b", "c"])})


def test_controller_and_duration_like_the_cli(tmp_path):
    trace, metrics = cli_trace(tmp_path, "--scenario", "hover", "--controller", "lqr", "--duration", "3")
    r = rotorsim.simulate("hover", controller="lqr", duration=3)
    assert_same_run(r, trace, metrics)
    assert r.trace["t"][-1] == pytest.approx(3.0 - 0.001)


def test_lists_equal_the_cli():
    names = [line.split()[0] for line in cli("scenarios").stdout.splitlines()]
    assert [s["name"] for s in rotorsim.scenarios()] == names
    ctrl = [line.split()[1] for line in cli("controllers").stdout.splitlines()]
    assert [c["name"] for c in rotorsim.controllers()] == ctrl
    assert rotorsim.scenario_toml("hover") == cli("scenarios", "--show", "hover").stdout.rstrip("\n") + "\n" or \
        rotorsim.scenario_toml("hover").strip() == cli("scenarios", "--show", "hover").stdout.strip()
    listed = cli("sweep", "--list").stdout
    for c in rotorsim.campaigns():
        assert c["name"] in listed


def test_compare_returns_the_cli_table(tmp_path):
    out = tmp_path / "py"
    res = rotorsim.compare(scenarios=["hover"], controllers=["pd", "lqr"], out=out)
    assert res["exit_code"] == 0
    assert [(r["scenario"], r["controller"]) for r in res["rows"]] == [("hover", "pd"), ("hover", "lqr")]
    assert all(r["status"] == "ok" for r in res["rows"])
    r = cli("compare", "--scenario", "hover", "--controllers", "pd,lqr", "--out", str(tmp_path / "cli"))
    assert r.returncode == 0, r.stderr
    assert (out / "compare.csv").read_text() == (tmp_path / "cli" / "compare.csv").read_text()


def test_identify_returns_identify_json(tmp_path):
    trace_dir = tmp_path / "run"
    r = cli("simulate", "--scenario", "hover", "--duration", "4", "--out", str(trace_dir))
    assert r.returncode == 0, r.stderr
    csv = trace_dir / "trace.csv"
    py = rotorsim.identify(out=tmp_path / "py", csv=csv, input="U1", output="z_dot", integrating=False)
    r = cli("identify", "--csv", str(csv), "--input", "U1", "--output", "z_dot", "--out", str(tmp_path / "cli"))
    assert r.returncode == 0, r.stderr
    assert py == json.loads((tmp_path / "cli" / "identify.json").read_text())


def test_identify_keeps_an_earlier_report_unless_forced(tmp_path, capfd):
    trace_dir = tmp_path / "run"
    r = cli("simulate", "--scenario", "hover", "--duration", "4", "--out", str(trace_dir))
    assert r.returncode == 0, r.stderr
    kw = dict(out=tmp_path / "id", csv=trace_dir / "trace.csv", input="U1", output="z_dot")
    capfd.readouterr()
    first = rotorsim.identify(**kw)
    # a library call prints nothing
    assert capfd.readouterr().out == ""
    with pytest.raises(ValueError, match="already holds identify.json .* pass force=True"):
        rotorsim.identify(**kw)
    assert rotorsim.identify(force=True, **kw) == first


def test_identify_names_an_input_delay_outside_its_search(tmp_path):
    # y(k) = 0.9 y(k-1) + 0.1 u(k): the output answers the input of its own row
    rng = np.random.default_rng(4)
    u = rng.choice([-1.0, 1.0], 2000)
    y = np.zeros_like(u)
    for k in range(len(u)):
        y[k] = 0.9 * (y[k - 1] if k else 0.0) + 0.1 * u[k]
    y += rng.normal(0.0, 0.005, len(u))
    csv = tmp_path / "log.csv"
    np.savetxt(csv, np.column_stack([np.arange(len(u)) * 0.01, u, y]), delimiter=",",
               header="t,u,y", comments="")
    plain = rotorsim.identify(out=tmp_path / "a", csv=csv, input="u", output="y")
    assert plain["delay_hint"].endswith("pass --nk-min 0"), plain.get("delay_hint")
    taken = rotorsim.identify(out=tmp_path / "b", csv=csv, input="u", output="y", nk_min=0)
    assert "delay_hint" not in taken
    arx = [m for m in taken["paths"][0]["methods"] if m["method"] == "arx"][0]
    assert arx["fit_val_pct"] > 90.0 and "nk=0" in arx["structure"], arx
    with pytest.raises(ValueError, match="nk_min: only with csv="):
        rotorsim.identify(out=tmp_path / "c", nk_min=0)


def test_linearize_is_the_cli_json_with_numpy_matrices():
    py = rotorsim.linearize("hover")
    r = cli("linearize", "--scenario", "hover", "--json")
    assert r.returncode == 0, r.stderr
    j = json.loads(r.stdout)
    assert py["states"] == j["states"] and py["inputs"] == j["inputs"]
    assert py["A"].shape == (12, 12) and py["B"].shape == (12, 4)
    assert np.array_equal(py["A"], np.array(j["A"])) and np.array_equal(py["B"], np.array(j["B"]))
    assert "with_actuator" not in py and py["warnings"] == []
    # a 50 ms motor lag: the 16-state model has the lag's pole four times
    lag = rotorsim.linearize("hover", overrides={"plant.motor_tau": 0.05})
    m = lag["with_actuator"]
    assert m["A"].shape == (16, 16) and m["states"][12:] == [f"omega{i}_act" for i in range(1, 5)]
    poles = np.linalg.eigvals(m["A"])
    assert np.sum(np.isclose(poles, -20.0)) == 4, poles
    heavy = rotorsim.linearize("hover", overrides={"plant.mass": 100.0})
    assert heavy["trim"]["feasible"] is False and "cannot hover" in heavy["warnings"][0]
    with pytest.raises(ValueError, match="plant.motor_taux"):
        rotorsim.linearize("hover", overrides={"plant.motor_taux": 0.05})


def test_a_crash_is_a_status_not_an_exception():
    # rotors too weak to carry the vehicle, released at 3 m: it falls and hits the ground
    r = rotorsim.simulate(
        "hover", overrides={"plant.omega_max": 100.0, "sim.initial_position": [0.0, 0.0, 3.0]}
    )
    assert r.status.startswith("crashed at t = "), r.status
    assert r.summary["stopped_reason"] == "vehicle crashed"
    assert len(r.trace["t"]) > 0 and r.trace["t"][-1] < 20.0
    # and the summary said before the flight that these rotors cannot lift it
    assert [w["kind"] for w in r.summary["warnings"]][:1] == ["cannot_hover"], r.summary["warnings"]


@pytest.mark.parametrize(
    "kwargs, exc, pattern",
    [
        ({"scenario": "no-such-preset"}, ValueError, r"neither a preset .*hover"),
        ({"scenario": "hover", "controller": "no-such"}, ValueError, r"controller.*no-such"),
        ({"scenario": "hover", "overrides": {"plant.mass": float("nan")}}, ValueError, r"plant\.mass"),
        ({"scenario": "hover", "overrides": {"plant.mass": -1.0}}, ValueError, r"plant\.mass"),
        ({"scenario": "hover", "overrides": {"plant.no_such_field": 1.0}}, ValueError, r"no_such_field"),
        ({"scenario": "hover", "overrides": {"sim.duration": "long"}}, ValueError, r"sim\.duration"),
        ({"scenario": "hover", "overrides": {"plant.mass": object()}}, TypeError, r"plant\.mass"),
        ({"scenario": "hover", "overrides": {1: 2}}, TypeError, r"key must be a string"),
        ({"scenario": 42}, TypeError, r"scenario"),
        ({"scenario": "hover", "duration": float("nan")}, ValueError, r"duration"),
        ({"scenario": "hover", "duration": "3"}, TypeError, r"duration"),
        ({"scenario": "[plant\nmass = ="}, ValueError, r"TOML"),
        # 10^6 s at 1 kHz: a 700 GB trace, refused before the flight (it grew until
        # an allocation failed and aborted the interpreter)
        ({"scenario": "hover", "duration": 1e6}, ValueError, r"sim\.log_every to \d+ or more"),
    ],
)
def test_bad_input_raises_a_clear_exception(kwargs, exc, pattern):
    with pytest.raises(exc, match=pattern):
        rotorsim.simulate(**kwargs)
    # the interpreter and the module still work
    assert rotorsim.simulate("hover", duration=0.5).ok


def test_bad_arguments_of_the_commands(tmp_path, monkeypatch):
    # without out=, each command makes a temporary folder; a refused call
    # leaves none behind (they piled up in /tmp, one per bad call)
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    with pytest.raises(ValueError, match="unknown campaign"):
        rotorsim.sweep("no-such-campaign")
    with pytest.raises(ValueError, match="backend"):
        rotorsim.sweep("robustness", backend="spark")
    with pytest.raises(ValueError, match="controller"):
        rotorsim.compare(scenarios=["hover"], controllers=["nope"])
    with pytest.raises(TypeError, match="seed: expected a whole number"):
        rotorsim.identify(seed="x")
    # the message names the keyword, not the flag it became; one line, without
    # the terminal's "error: " and "try '--help'"
    with pytest.raises(ValueError, match="unexpected argument 'bogus'") as e:
        rotorsim.identify(bogus=1)
    assert "\n" not in str(e.value) and "--" not in str(e.value), str(e.value)
    assert not str(e.value).startswith("error:"), str(e.value)
    with pytest.raises(ValueError, match="invalid value '-1' for 'seed'"):
        rotorsim.identify(seed=-1)
    # worker threads: 0 and counts in the billions are refused before any thread starts
    # (a negative one read "invalid digit found in string")
    for jobs in (0, -1, 10**11):
        with pytest.raises(ValueError, match="jobs: .* give 1 to 1024") as e:
            rotorsim.compare(scenarios=["hover"], controllers=["pd"], jobs=jobs)
        assert "--" not in str(e.value), str(e.value)
    for threads in (-1, 10**11):
        with pytest.raises(ValueError, match="threads: .* give 1 to 1024"):
            rotorsim.sweep("robustness", samples=1, threads=threads)
    # an empty list is not the default
    for kw in ({"controllers": []}, {"scenarios": []}):
        with pytest.raises(ValueError, match="an empty list"):
            rotorsim.compare(**kw)
    assert not list(tmp_path.iterdir()), sorted(p.name for p in tmp_path.iterdir())


def test_a_command_quoted_in_an_error_is_kept_as_written(tmp_path):
    # the flags of the call become keywords (--samples is samples); a command
    # the message tells you to run is kept (it read `rotorsim scenarios show <base>`)
    camp = tmp_path / "c.toml"
    camp.write_text('name = "c"\nbase = "hover"\ncontrollers = ["pd"]\nsamples = 2\n'
                    '[vary]\n"plant.mas" = { uniform = [1, 2] }\n')
    with pytest.raises(ValueError, match=re.escape("(see `rotorsim scenarios --show <base>`)")):
        rotorsim.sweep(camp, out=tmp_path / "s")


def test_a_rust_panic_becomes_an_exception():
    with pytest.raises(RuntimeError, match="Rust panic.*injected"):
        rotorsim._native._panic_guard_selftest("injected")
    assert rotorsim.simulate("hover", duration=0.5).ok


def test_the_readme_example_runs(tmp_path, monkeypatch):
    # its sweep writes to a new temporary folder, here one pytest removes
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    text = (ROOT / "README.md").read_text()
    m = re.search(r"<!-- python-example -->\s*```python\n(.*?)```", text, re.S)
    assert m, "README.md has a Python example marked <!-- python-example -->"
    exec(compile(m.group(1), "README.md", "exec"), {})


def test_the_type_stubs_cover_the_native_module():
    stub = (ROOT / "python" / "rotorsim" / "_native.pyi").read_text()
    for name in dir(rotorsim._native):
        if not name.startswith("__"):
            assert re.search(rf"\b{name}\b", stub), f"_native.pyi lacks {name}"


@contextlib.contextmanager
def _ctrl_c_after(seconds):
    """SIGINT to this process after `seconds`, under Python's own SIGINT handler,
    as a fresh interpreter has it (a client library loaded by an earlier test may
    have replaced it); yields the start time."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    timer = threading.Timer(seconds, lambda: os.kill(os.getpid(), signal.SIGINT))
    t = time.monotonic()
    timer.start()
    try:
        yield t
    finally:
        timer.cancel()
        signal.signal(signal.SIGINT, previous)


def test_ctrl_c_stops_a_long_run_with_keyboard_interrupt():
    with _ctrl_c_after(0.3) as t, pytest.raises(KeyboardInterrupt):
        # about 20 s of work uninterrupted; a row per second keeps the trace small
        rotorsim.simulate("hover", duration=3600.0, overrides={"sim.log_every": 1000})
    assert time.monotonic() - t < 5.0
    assert rotorsim.simulate("hover", duration=0.5).ok


def test_ctrl_c_stops_a_long_comparison_with_keyboard_interrupt(tmp_path):
    # it was seen only after every run had finished, and the tables were lost
    with _ctrl_c_after(0.3) as t, pytest.raises(KeyboardInterrupt):
        # 2 x 30,000 s of flight: about 10 s of work uninterrupted
        rotorsim.compare(configs=[_long_hover(tmp_path, 30000.0)], controllers="pd,lqr",
                         out=tmp_path / "c")
    assert time.monotonic() - t < 2.0
    assert not (tmp_path / "c" / "compare.csv").exists()
    # and the next comparison runs
    r = rotorsim.compare(configs=[_long_hover(tmp_path, 2.0)], controllers="pd", out=tmp_path / "d")
    assert len(r["rows"]) == 1


def test_ctrl_c_stops_a_sweep_and_resume_true_finishes_it(tmp_path, capfd):
    out = tmp_path / "s"
    # 20 samples x the campaign's controllers on one thread: a few seconds of work
    with _ctrl_c_after(0.3), pytest.raises(KeyboardInterrupt, match=r"resume=True") as e:
        rotorsim.sweep("robustness", samples=20, threads=1, out=out)
    assert str(out) in str(e.value)
    # the command line's flag is not what a Python caller passes
    assert "--resume" not in capfd.readouterr().err
    done = (out / "samples.csv").read_text().count("\n")
    # the call the message names continues the campaign, skipping the finished rows
    s = rotorsim.sweep("robustness", samples=20, threads=1, out=out, resume=True)
    rows = (out / "samples.csv").read_text().count("\n")
    assert rows > done and s["out"] == str(out)


def _long_hover(d, duration):
    f = d / f"hover{duration:.0f}.toml"
    f.write_text(f'preset = "hover"\nname = "hover{duration:.0f}"\n[sim]\nduration = {duration}\n'
                 'metrics_start = 1.0\nlog_every = 1000\n')
    return f


def test_a_dict_that_contains_itself_is_an_error_not_a_crash():
    """A scenario value nested past any scenario's depth (a dict or list that
    contains itself) raises; it overflowed the stack and killed the interpreter."""
    d = {}
    d["self"] = d
    with pytest.raises(ValueError, match="nested more than 32 levels"):
        rotorsim.simulate("hover", duration=0.5, overrides={"plant": d})
    loop = []
    loop.append(loop)
    with pytest.raises(ValueError, match="contains itself"):
        rotorsim.simulate({"preset": "hover", "sim": {"initial_position": loop}})
    deep = 0.0
    for _ in range(10_000):
        deep = [deep]
    with pytest.raises(ValueError, match="nested more than"):
        rotorsim.Controller("pd", overrides={"plant": {"mass": deep}})


def test_a_scenario_path_with_an_equals_sign_is_a_file(tmp_path):
    p = tmp_path / "mass=0.6.toml"
    p.write_text('preset = "hover"\n[sim]\nduration = 6.0\n')
    r = rotorsim.simulate(p)
    assert r.summary["status"] == "ok"
    assert r.summary["t_end"] == 6.0


@pytest.mark.parametrize(
    "call, exc, pattern",
    [
        (lambda: rotorsim.simulate("hover", overrides={5: 1.0}), TypeError, r"^overrides: every key must be a string, got 5 \(int\)"),
        (lambda: rotorsim.simulate({"preset": "hover", 5: 1.0}), TypeError, r"^scenario: every key must be a string"),
        (lambda: rotorsim.sweep("robustness", samples=1e308), ValueError, r"^samples: 1000.* is past the largest count \(2\^64 - 1\)"),
        (lambda: rotorsim.sweep("robustness", out=__file__), ValueError, r"^out: .* is a file, not a folder"),
        (lambda: rotorsim.Controller("pd").update(float("nan"), np.zeros(12), np.zeros(12)), ValueError, r"^t: must be finite, got NaN"),
        (lambda: rotorsim.Controller("pd").update(0.0, np.array([0.0] * 4 + [float("inf")] + [0.0] * 7), np.zeros(12)), ValueError, r"^state\[4\]: must be finite, got inf"),
        (lambda: rotorsim.Controller("pd").update(0.0, np.zeros(12), np.array([float("nan")] * 12)), ValueError, r"^setpoint\[0\]: must be finite, got NaN"),
        (lambda: rotorsim.simulate("hover", controller=5), TypeError, r"controller: expected a registry name \(str\), got int"),
        (lambda: rotorsim.simulate("hover", duration=True), TypeError, r"duration: expected a number, got bool"),
        (lambda: rotorsim.simulate("hover", overrides=[("plant.mass", 1.0)]), TypeError, r"overrides: expected a dict"),
        (lambda: rotorsim.scenario_toml(3), TypeError, r"name: expected a preset name"),
        (lambda: rotorsim.compare(scenarios=[3]), TypeError, r"scenarios\[0\]: expected a preset name"),
        (lambda: rotorsim.compare(scenarios=["hover"], controllers=["pd"], jobs=1.5), ValueError, r"jobs: must be a whole number"),
        (lambda: rotorsim.compare(configs=42), TypeError, r"configs: expected a scenario file"),
        (lambda: rotorsim.sweep("robustness", samples=2.5), ValueError, r"samples: must be a whole number"),
        (lambda: rotorsim.sweep("robustness", resume="yes"), TypeError, r"resume: expected True or False"),
        (lambda: rotorsim.sweep("robustness", threads=2, backend="ray"), ValueError, r"threads: only with backend='local'"),
        (lambda: rotorsim.sweep("robustness", chunk_size=2), ValueError, r"chunk_size: only with backend='ray'"),
        (lambda: rotorsim.identify(input="u"), ValueError, r"input: only with csv="),
        (lambda: rotorsim.identify(ts=0.01), ValueError, r"ts: only with csv="),
        (lambda: rotorsim.identify(csv="x.csv", seed=4), ValueError, r"seed: only without csv="),
        (lambda: rotorsim.identify(csv="x.csv", preset="manual"), ValueError, r"preset: only without csv="),
        (lambda: rotorsim.Controller(5), TypeError, r"name: expected a registry name"),
    ],
)
def test_an_argument_of_the_wrong_kind_is_named(call, exc, pattern):
    """Each argument is checked for what it is before anything runs, and the
    message names it; nothing is silently converted (a float count truncated, a
    bool taken for a number, a TRMS option dropped in the CSV mode)."""
    with pytest.raises(exc, match=pattern):
        call()


def test_one_name_is_a_list_of_one(tmp_path):
    # compare(scenarios="hover") compared every character of "hover" as a preset
    one = rotorsim.compare(scenarios="hover", controllers="pd", out=tmp_path / "one")
    assert one["exit_code"] == 0, one
    assert {(r["scenario"], r["controller"]) for r in one["rows"]} == {("hover", "pd")}
    # a comma-separated string, as --controllers takes it
    two = rotorsim.compare(scenarios=["hover"], controllers="pd,lqr", out=tmp_path / "two")
    assert sorted(r["controller"] for r in two["rows"]) == ["lqr", "pd"]


def test_a_sweep_results_file_is_checked_before_the_campaign_runs(tmp_path):
    plain = tmp_path / "plain"
    plain.write_text("x")
    with pytest.raises(ValueError, match="results: .* creating its folder"):
        rotorsim.sweep("robustness", samples=1, out=tmp_path / "s", results=plain / "r.md")
    with pytest.raises(ValueError, match="is a folder, not a file"):
        rotorsim.sweep("robustness", samples=1, out=tmp_path / "s", results=tmp_path)
    # nothing ran: no campaign folder was written
    assert not (tmp_path / "s").exists()


def test_duration_keeps_a_metrics_start_given_in_the_overrides():
    # hover's own metrics_start (5 s) is past a 3 s run: measured from 0, as the CLI's --duration
    r = rotorsim.simulate("hover", duration=3.0)
    assert r.ok and r.summary["metrics"] is not None
    # one the caller gives is kept ...
    kept = rotorsim.simulate("hover", duration=3.0, overrides={"sim.metrics_start": 1.0})
    assert kept.ok and kept.summary["metrics"] != r.summary["metrics"]
    # ... and one past the run's end is refused, not moved
    with pytest.raises(ValueError, match="metrics_start"):
        rotorsim.simulate("hover", duration=3.0, overrides={"sim": {"metrics_start": 4.0}})


def test_a_state_of_the_wrong_shape_names_its_shape():
    c = rotorsim.Controller("pd", scenario="hover")
    with pytest.raises(ValueError, match=r"state: expected shape \(12,\), got shape \(13,\)"):
        c.update(0.0, np.zeros(13), np.zeros(12))
    with pytest.raises(ValueError, match=r"setpoint: expected shape \(12,\), got shape \(3, 4\)"):
        c.update(0.0, np.zeros(12), np.zeros((3, 4)))
    with pytest.raises(TypeError, match="state: expected numbers"):
        c.update(0.0, ["a"] * 12, np.zeros(12))
    assert np.isfinite(c.update(0.0, np.zeros(12), np.zeros(12))).all()


def test_a_duration_override_moves_the_presets_metrics_start_as_duration_does():
    # {"sim.duration": 3} on a preset whose metrics_start is 5 s: as duration=3 (it was
    # refused, naming sim.metrics_start, a setting the caller never made); also in gym
    by_override = rotorsim.simulate("circle", overrides={"sim.duration": 3})
    by_argument = rotorsim.simulate("circle", duration=3.0)
    assert by_override.metrics == by_argument.metrics
    assert by_override.metrics["window_start"] == 0.0
    from rotorsim.gym import TrackEnv
    env = TrackEnv(overrides={"sim.duration": 3})
    env.reset(seed=1)
    env.close()
    # a metrics_start the caller gives is kept, and refused past the end
    with pytest.raises(ValueError, match="sim.metrics_start"):
        rotorsim.simulate("circle", overrides={"sim.duration": 3, "sim.metrics_start": 5})


def test_a_folder_whose_name_starts_with_a_dash_is_a_folder(tmp_path, monkeypatch):
    # out="-run1" was read as the command-line flag -r ("unexpected argument '-r'")
    monkeypatch.chdir(tmp_path)
    r = rotorsim.compare("hover", "pd", out="-run1")
    assert r["out"] == "-run1" and len(r["rows"]) == 1
    assert (tmp_path / "-run1" / "compare.csv").is_file()
    with pytest.raises(ValueError, match="unknown scenario"):
        rotorsim.compare("--help", "pd", out="-run2")


def test_a_refused_ray_sweep_leaves_no_campaign_behind(tmp_path):
    # chunk_size=0 was refused only after the plan had written samples.csv, and the
    # retry was told to pass --resume; the checks now come first and name keywords
    out = tmp_path / "r"
    with pytest.raises(ValueError, match="chunk_size"):
        rotorsim.sweep("robustness", backend="ray", samples=1, out=str(out), chunk_size=0)
    assert not (out / "samples.csv").exists()
    with pytest.raises(ValueError, match="samples"):
        rotorsim.sweep("robustness", backend="ray", samples=10**20, out=str(tmp_path / "r2"))


def test_identify_options_are_checked_by_kind(tmp_path):
    # integrating=np.True_ was passed on as the argument "True"; integrating=1 and
    # nk_min=True reached the command line; ts="0.01" (text) was taken as a number
    csv = tmp_path / "d.csv"
    csv.write_text("t,u,y\n" + "".join(f"{k * 0.01},{(k // 7) % 2},{0.1 * k}\n" for k in range(200)))
    for bad, kind in [({"integrating": 1}, TypeError), ({"nk_min": True}, TypeError),
                      ({"ts": "0.01"}, TypeError), ({"nk_max": 2.5}, ValueError)]:
        name = next(iter(bad))
        with pytest.raises(kind, match=name):
            rotorsim.identify(out=str(tmp_path / "o"), csv=str(csv), input="u", output="y", **bad)
    with pytest.raises(TypeError, match="records"):
        rotorsim.identify(out=str(tmp_path / "t"), records=1)
