"""rotorsim in Python: the Rust simulator's native module.

Quadrotor and Twin Rotor MIMO System plants, neural-network adaptive sliding-mode
controllers from the literature next to classic baselines, scenario presets,
comparisons, TRMS identification and Monte Carlo campaigns, locally or on Ray.

    >>> import rotorsim
    >>> r = rotorsim.simulate("hover", duration=2.0)
    >>> r.status
    'ok'
    >>> r.trace["z"][-1]            # numpy array per trace column  # doctest: +SKIP
    1.0000...

Every function returns the data the `rotorsim` command-line program writes
(its JSON and CSV files), computed by the same Rust code. Bad input raises
``ValueError`` naming the field (``TypeError`` for a value of the wrong type);
a vehicle that crashes or diverges is a status, not an exception; an internal
error (a Rust panic) raises ``RuntimeError`` and leaves the interpreter running.
"""

from __future__ import annotations

import csv
import json
import numbers
import os
import contextlib
import re
import tempfile
from dataclasses import dataclass, field
from typing import Any, Dict, Iterator, List, Mapping, Optional, Sequence, Union

import numpy as np

from . import _native

__version__ = _native.__version__

__all__ = [
    "Result",
    "simulate",
    "linearize",
    "scenarios",
    "scenario_toml",
    "controllers",
    "compare",
    "identify",
    "sweep",
    "campaigns",
    "Controller",
]

ScenarioSource = Union[str, "os.PathLike[str]", Mapping[str, Any], None]


@dataclass
class Result:
    """One run: the trace as named numpy columns, its metrics and status.

    Attributes:
        trace: column name -> float64 array (``t`` first), as trace.csv holds it.
        units: column name -> unit (SI; ``rad``, ``m/s`` ...).
        summary: what ``metrics.json`` of ``rotorsim simulate`` holds.
        metrics: ``summary["metrics"]`` (None when the run ended before the
            metrics window).
        status: ``"ok"``, or why the run ended early (``"crashed at t = ..."``,
            ``"diverged ..."``, ``"panicked"``).
        scenario_toml: the complete scenario that ran, as TOML
            (``rotorsim simulate --config`` reproduces it).
    """

    trace: Dict[str, np.ndarray]
    units: Dict[str, str]
    summary: Dict[str, Any]
    scenario_toml: str
    metrics: Optional[Dict[str, Any]] = field(init=False)
    status: str = field(init=False)

    def __post_init__(self) -> None:
        self.metrics = self.summary.get("metrics")
        self.status = self.summary["status"]

    @property
    def ok(self) -> bool:
        """True when the whole duration ran."""
        return self.status == "ok"

    def to_pandas(self):
        """The trace as a pandas DataFrame (pandas must be installed)."""
        import pandas as pd

        return pd.DataFrame(self.trace, copy=False)

    def __repr__(self) -> str:
        rows = len(next(iter(self.trace.values()))) if self.trace else 0
        return (
            f"Result(scenario={self.summary.get('scenario')!r}, "
            f"controller={self.summary.get('controller')!r}, status={self.status!r}, "
            f"rows={rows})"
        )


def _source(scenario: ScenarioSource) -> Any:
    if isinstance(scenario, os.PathLike):
        return os.fspath(scenario)
    if scenario is None or isinstance(scenario, (str, dict)):
        return scenario
    if isinstance(scenario, Mapping):
        return dict(scenario)
    raise TypeError(
        f"scenario: expected a preset name, a TOML path or a dict, got {type(scenario).__name__}"
    )


def _type(value: Any) -> str:
    return type(value).__name__


def _real(value: Any, name: str) -> float:
    """A number argument as a float (a bool or a numeric string is no number)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name}: expected a number, got {_type(value)}")
    try:
        return float(value)
    except OverflowError:
        raise ValueError(f"{name}: {value} is beyond the float range") from None


def _whole(value: Any, name: str) -> int:
    """A count argument: an int, a numpy integer or a float without a fraction."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name}: expected a whole number, got {_type(value)}")
    if isinstance(value, numbers.Integral):
        return int(value)
    if not float(value).is_integer():
        raise ValueError(f"{name}: must be a whole number, got {value!r}")
    return int(value)


def _workers(value: Any, name: str) -> int:
    """A worker-thread count; a negative one is refused here, with the words the
    native check gives 0 (the command line's parser read "-1" as a bad digit)."""
    n = _whole(value, name)
    if n < 0:
        raise ValueError(f"{name}: {n} worker threads; give 1 to 1024, or leave it out for one per core")
    return n


def _flag(value: Any, name: str) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name}: expected True or False, got {_type(value)}")
    return bool(value)


def _name(value: Any, name: str, what: str) -> str:
    """A name argument (``what`` says of what, for the message)."""
    if not isinstance(value, str):
        raise TypeError(f"{name}: expected {what} (str), got {_type(value)}")
    return value


def _path(value: Any, name: str, what: str = "a path") -> str:
    if not isinstance(value, (str, os.PathLike)):
        raise TypeError(f"{name}: expected {what} (str or os.PathLike), got {_type(value)}")
    path = os.fspath(value)
    if not isinstance(path, str):
        raise TypeError(f"{name}: expected {what} (str or os.PathLike), got {_type(path)}")
    return path


def _mapping(value: Any, name: str) -> Optional[Dict[str, Any]]:
    if value is None:
        return None
    if not isinstance(value, Mapping):
        raise TypeError(f"{name}: expected a dict, got {_type(value)}")
    return dict(value)


def _array(value: Any, shape: tuple, name: str) -> np.ndarray:
    """Numbers of exactly this shape as a contiguous float64 array: nothing is
    reshaped, broadcast or truncated."""
    try:
        a = np.asarray(value)
    except (TypeError, ValueError):  # a ragged list
        a = None
    if a is None or a.dtype.kind not in "iuf":
        raise TypeError(f"{name}: expected numbers of shape {shape}, got {_type(value)}")
    if a.shape != shape:
        raise ValueError(f"{name}: expected shape {shape}, got shape {a.shape}")
    return np.ascontiguousarray(a, dtype=np.float64)


def simulate(
    scenario: ScenarioSource = None,
    controller: Optional[str] = None,
    duration: Optional[float] = None,
    overrides: Optional[Mapping[str, Any]] = None,
) -> Result:
    """Run one scenario, as ``rotorsim simulate`` does, and keep its trace in memory.

    Args:
        scenario: a preset name (see :func:`scenarios`), a path to a scenario TOML
            file, or a dict with a scenario file's tables (``{"preset": "hover",
            "sim": {"duration": 10.0}}``). Default ``seed000``.
        controller: a registry name (see :func:`controllers`); default the
            scenario's.
        duration: simulated seconds; default the scenario's. A duration that
            ends before the scenario's ``metrics_start`` measures the whole run,
            as ``rotorsim simulate --duration`` does; a ``metrics_start`` given
            in ``overrides`` is kept (and one at or past the duration raises
            ValueError).
        overrides: values merged into the scenario, nested
            (``{"plant": {"mass": 2.0}}``) or dotted (``{"plant.mass": 2.0}``,
            ``{"events.param_change[0].t": 5.0}`` into an array, set after the
            merge); numpy arrays and scalars are taken as lists and numbers.

    Returns:
        A :class:`Result`. The trace columns are bit for bit those of the CLI's
        trace for the same scenario.

    Raises:
        ValueError: an unknown preset, controller or field, or a bad value
            (the message names the field).
        TypeError: a value of a type no scenario field takes.
        KeyboardInterrupt: Ctrl-C during the run.
    """
    if controller is not None:
        _name(controller, "controller", "a registry name")
    cols, units, arrays, summary, toml = _native.simulate(
        _source(scenario),
        controller,
        None if duration is None else _real(duration, "duration"),
        _mapping(overrides, "overrides"),
    )
    return Result(
        trace=dict(zip(cols, arrays)),
        units=dict(zip(cols, units)),
        summary=json.loads(summary),
        scenario_toml=toml,
    )


def linearize(
    scenario: ScenarioSource = None,
    overrides: Optional[Mapping[str, Any]] = None,
) -> Dict[str, Any]:
    """The plant's hover linearisation, as ``rotorsim linearize --json``, with
    ``A`` and ``B`` as numpy arrays.

    The trim is the reference's position and yaw at t = 0 with U1 = m g; the
    states are the 12 of the trace (``states``), the inputs the wrench deviation
    [U1 - m g, U2, U3, U4] (``inputs``), from the exact Jacobians of the model
    (the LQR baseline is designed on them). These have the ideal actuator: for a
    plant with a motor or thrust lag, ``with_actuator`` holds the 16-state model
    with the actuator's states after the rigid body's (``with_actuator["states"]``),
    driven by the commanded wrench. ``trim["feasible"]`` is false, with a line in
    ``warnings``, for a trim beyond the rotors' limit.

    Args:
        scenario: as for :func:`simulate`; default ``seed000``.
        overrides: as for :func:`simulate` (``{"plant.motor_tau": 0.05}``).

    Raises:
        ValueError: an unknown preset or field, or a bad value (named).
    """
    j = json.loads(_native.linearize(_source(scenario), _mapping(overrides, "overrides")))
    for m in [j] + ([j["with_actuator"]] if "with_actuator" in j else []):
        m["A"], m["B"] = np.array(m["A"], dtype=float), np.array(m["B"], dtype=float)
    return j


def scenarios() -> List[Dict[str, str]]:
    """The built-in scenario presets: ``[{"name", "summary"}]``."""
    return _native.scenarios()


def scenario_toml(name: str) -> str:
    """A preset as a complete scenario file (``rotorsim scenarios --show NAME``)."""
    return _native.scenario_toml(_name(name, "name", "a preset name"))


def controllers() -> List[Dict[str, str]]:
    """The controller registry, in order: ``[{"name", "summary", "source"}]``."""
    return _native.controllers()


def campaigns() -> List[Dict[str, Any]]:
    """The built-in sweep campaigns: ``[{"name", "samples", "controllers", "description"}]``."""
    return [
        {"name": n, "samples": s, "controllers": c, "description": d}
        for n, s, c, d in _native.campaigns()
    ]


@contextlib.contextmanager
def _out_dir(out: Optional[Union[str, "os.PathLike[str]"]], prefix: str) -> Iterator[str]:
    """The folder a command writes to: ``out``, or a new temporary folder. A
    call that fails before writing anything there removes the temporary folder
    it made; one that wrote something (an interrupted sweep's rows) keeps it."""
    if out is not None:
        path = _path(out, "out", "a folder")
        if os.path.exists(path) and not os.path.isdir(path):
            raise ValueError(f"out: {path} is a file, not a folder")
        yield path
        return
    made = tempfile.mkdtemp(prefix=f"rotorsim-{prefix}-")
    try:
        yield made
    except BaseException:
        try:
            os.rmdir(made)  # only an empty folder
        except OSError:
            pass
        raise


def _list(value: Any, name: str, what: str, paths: bool = False) -> List[str]:
    """A list argument; a single string (or path) is a list of one."""
    if value is None:
        return []
    if isinstance(value, (str, os.PathLike)):
        value = [value]
    elif not isinstance(value, (list, tuple)):
        raise TypeError(f"{name}: expected {what} or a list of them, got {_type(value)}")
    if paths:
        return [_path(v, f"{name}[{i}]", what) for i, v in enumerate(value)]
    return [_name(v, f"{name}[{i}]", what) for i, v in enumerate(value)]


def _number(text: str) -> Any:
    if text == "":
        return None
    try:
        return float(text)
    except ValueError:
        return text


def _read_csv(path: str) -> List[Dict[str, Any]]:
    with open(path, newline="") as f:
        return [{k: _number(v) for k, v in row.items()} for row in csv.DictReader(f)]


def compare(
    scenarios: Optional[Sequence[str]] = None,
    controllers: Optional[Sequence[str]] = None,
    configs: Optional[Sequence[Union[str, "os.PathLike[str]"]]] = None,
    out: Optional[Union[str, "os.PathLike[str]"]] = None,
    jobs: Optional[int] = None,
) -> Dict[str, Any]:
    """Controllers x scenarios in parallel, as ``rotorsim compare``.

    Args:
        scenarios: preset names, or one name (default: hover and every seed
            preset, unless ``configs`` is given).
        controllers: registry names, or one string of comma-separated names as
            ``--controllers`` takes them (``"pd,lqr"``); default: the whole
            registry.
        configs: scenario TOML files, or one file, next to the presets.
        out: folder for compare.md, compare.csv, compare.html and timing.md
            (default: a new temporary folder).
        jobs: worker threads (default: one per core).

    Returns:
        ``{"out": folder, "rows": [...]}``: the rows of compare.csv, numbers as
        floats (an empty cell as None). Ctrl-C stops every run within 1000
        steps and raises KeyboardInterrupt; no table is written.
    """
    with _out_dir(out, "compare") as out:
        argv = [_opt("--out", out)]
        for s in _list(scenarios, "scenarios", "a preset name"):
            argv.append(_opt("--scenario", s))
        for c in _list(configs, "configs", "a scenario file", paths=True):
            argv.append(_opt("--config", c))
        names = _list(controllers, "controllers", "a registry name")
        for name, given in (("scenarios", scenarios), ("controllers", controllers)):
            if isinstance(given, (list, tuple)) and not given:
                raise ValueError(f"{name}: an empty list; None takes the default")
        if names:
            argv.append(_opt("--controllers", ",".join(names)))
        if jobs is not None:
            argv.append(_opt("--jobs", _workers(jobs, "jobs")))
        code = _cli(_native.compare, argv)
        if code == 130:
            raise KeyboardInterrupt("compare interrupted; no table written")
        return {"out": out, "exit_code": code, "rows": _read_csv(os.path.join(out, "compare.csv"))}


def identify(
    out: Optional[Union[str, "os.PathLike[str]"]] = None,
    csv: Optional[Union[str, "os.PathLike[str]"]] = None,
    input: Optional[str] = None,
    output: Optional[str] = None,
    seed: Optional[int] = None,
    snr_db: Optional[float] = None,
    force: bool = False,
    **options: Any,
) -> Dict[str, Any]:
    """TRMS identification (ARX and NN-NARX) or a CSV column pair, as
    ``rotorsim identify``; the content of identify.json.

    The report goes to ``out`` (default: a new temporary folder). A folder that
    holds an earlier run's report raises ``ValueError`` unless ``force=True``, as
    ``rotorsim identify`` refuses it without ``--force``.

    Other ``rotorsim identify`` options are keywords with ``_`` for ``-``
    (``ts=0.01``, ``val_fraction=0.3``, ``integrating=True``, ``nk_min=0``,
    ``nk_max=15``, ``preset="manual"``, ``snr_reference="0dBW"``). ``input``,
    ``output``, ``ts``, ``val_fraction``, ``integrating``, ``nk_min`` and
    ``nk_max`` are options of ``csv=``; ``seed`` (default 3),
    ``snr_db`` (default 25), ``snr_reference``, ``preset`` and ``records`` of the
    TRMS mode (no ``csv``). An option of the other mode raises ValueError.
    """
    if seed is not None:
        seed = _whole(seed, "seed")
    if snr_db is not None:
        snr_db = _real(snr_db, "snr_db")
    force = _flag(force, "force")
    given = dict(options, input=input, output=output, seed=seed, snr_db=snr_db)
    # None (and False for a switch) is an option not given
    given = {k: v for k, v in given.items() if v is not None and v is not False}
    if csv is None:
        wrong = [k for k in _CSV_ONLY if k in given]
        if wrong:
            raise ValueError(f"{wrong[0]}: only with csv= (the TRMS mode does not use it)")
    else:
        wrong = [k for k in _TRMS_ONLY if k in given]
        if wrong:
            raise ValueError(f"{wrong[0]}: only without csv= (an option of the TRMS mode)")
    with _out_dir(out, "identify") as out:
        argv = [_opt("--out", out), "--quiet"] + (["--force"] if force else [])
        if seed is not None:
            argv.append(_opt("--seed", seed))
        if snr_db is not None:
            argv.append(_opt("--snr-db", snr_db))
        if csv is not None:
            argv.append(_opt("--csv", _path(csv, "csv", "a CSV file")))
        if input is not None:
            argv.append(_opt("--input", _name(input, "input", "a column name")))
        if output is not None:
            argv.append(_opt("--output", _name(output, "output", "a column name")))
        argv += _options(options)
        summary = json.loads(_cli(_native.identify, argv))
        return summary


#: Options of ``identify(csv=...)`` and of its TRMS mode.
_CSV_ONLY = ("input", "output", "ts", "val_fraction", "integrating", "nk_min", "nk_max")
_TRMS_ONLY = ("seed", "snr_db", "snr_reference", "preset", "records")


#: The switches among the keywords that become command-line flags: their flag
#: in a message is the keyword set to True.
_SWITCHES = ("force", "integrating", "records", "resume")


def _keyword(m: "re.Match[str]") -> str:
    name = m.group(1).replace("-", "_")
    return f"{name}=True" if m.group(2) is None and name in _SWITCHES else name


def _cli(native: Any, argv: List[str]) -> Any:
    """Call a command of the native module with ``argv``; a ValueError names the
    keywords, not the command-line flags they became (``--snr-db <SNR_DB>`` is
    ``snr_db``, ``--force`` is ``force=True``)."""
    try:
        return native(argv)
    except ValueError as e:
        raise ValueError(_keywords(str(e))) from None


def _keywords(text: str) -> str:
    """``text`` with the command-line flags it names as the keywords they are;
    a command it quotes (``see `rotorsim scenarios --show <base>` ``) is kept."""
    parts = re.split(r"(`rotorsim [^`]*`)", text)
    return "".join(
        p if p.startswith("`rotorsim ") else re.sub(r"--([a-z][a-z0-9-]*)( <[A-Z_]+>| [A-Z]+\b)?", _keyword, p)
        for p in parts
    )


def _opt(flag: str, value: Any) -> str:
    """``--flag=value``: a value that starts with ``-`` (a folder named ``-run1``)
    is the value, not read as another flag as ``--flag value`` would be."""
    return f"{flag}={value}"


# identify's other options by kind: a switch takes True or False, a number a
# number (not its text), a count a whole number, a name a string
_REALS = ("ts", "val_fraction")
_COUNTS = ("nk_min", "nk_max")


def _options(options: Mapping[str, Any]) -> List[str]:
    argv: List[str] = []
    for k, v in options.items():
        flag = "--" + k.replace("_", "-")
        if v is None:
            continue
        if k in _SWITCHES:
            if _flag(v, k):
                argv.append(flag)
            continue
        if isinstance(v, (bool, np.bool_)):
            raise TypeError(f"{k}: expected a value, got {_type(v)} (a switch is one of {', '.join(_SWITCHES)})")
        if k in _REALS:
            v = _real(v, k)
        elif k in _COUNTS:
            v = _whole(v, k)
        argv.append(_opt(flag, v))
    return argv


def sweep(
    campaign: Union[str, "os.PathLike[str]"],
    backend: str = "local",
    samples: Optional[int] = None,
    out: Optional[Union[str, "os.PathLike[str]"]] = None,
    resume: bool = False,
    threads: Optional[int] = None,
    chunk_size: Optional[int] = None,
    results: Optional[Union[str, "os.PathLike[str]"]] = None,
) -> Dict[str, Any]:
    """A Monte Carlo campaign, as ``rotorsim sweep``: samples x controllers.

    Args:
        campaign: a built-in campaign name (see :func:`campaigns`) or a campaign
            TOML file.
        backend: ``"local"`` (a thread pool in this process) or ``"ray"`` (Ray
            tasks, on the cluster of ``ray.init()``; initialised locally when
            Ray is not yet).
        samples: overrides the campaign's sample count.
        out: the campaign folder (default: a new temporary folder). It receives
            samples.csv, summary.json and report.html, the same files for both
            backends.
        resume: continue an interrupted campaign in ``out``, skipping its
            finished (sample, controller) pairs (a folder without one starts
            the campaign, as ``rotorsim sweep --resume`` does).
        threads: local backend: worker threads (default every core).
        chunk_size: Ray backend: (sample, controller) pairs per task (default:
            about four tasks per CPU of the cluster, at most 64 pairs each). A
            chunk's rows reach samples.csv when it finishes: Ctrl-C loses the
            running chunks' work.
        results: also write (or replace) the campaign's section of this results file. It
            is checked before the campaign runs: not a folder, its folder
            created, an existing file writable.

    Returns:
        summary.json's content, with ``"out"`` the campaign folder. A campaign
        interrupted by Ctrl-C raises KeyboardInterrupt; its finished rows stay
        in samples.csv for ``resume=True``.
    """
    campaign = _path(campaign, "campaign", "a campaign name or file")
    if samples is not None:
        samples = _whole(samples, "samples")
        if samples > 2**64 - 1:
            raise ValueError(f"samples: {samples} is past the largest count (2^64 - 1)")
    resume = _flag(resume, "resume")
    if resume and out is None:
        raise ValueError("resume: needs out=, the folder of the campaign to continue")
    results = _results_file(results)
    if threads is not None and backend != "local":
        raise ValueError("threads: only with backend='local' (chunk_size= divides a Ray sweep)")
    if chunk_size is not None and backend != "ray":
        raise ValueError("chunk_size: only with backend='ray' (threads= sets the local pool)")
    with _out_dir(out, "sweep") as out:
        if backend == "local":
            argv = [_opt("--campaign", campaign), _opt("--out", out), "--quiet"]
            if samples is not None:
                argv.append(_opt("--samples", samples))
            if resume:
                argv.append("--resume")
            if threads is not None:
                argv.append(_opt("--threads", _workers(threads, "threads")))
            if results is not None:
                argv.append(_opt("--results", results))
            code, summary = _cli(_native.sweep_local, argv)
            if code == 130:
                raise KeyboardInterrupt(
                    f"sweep interrupted; the finished rows are in {out}/samples.csv: "
                    f"continue with the same call, out={out!r} and resume=True"
                )
            if code != 0:
                raise RuntimeError(f"sweep ended with exit code {code}")
        elif backend == "ray":
            try:
                from . import _ray
            except ImportError as e:
                raise ImportError(f"backend='ray' needs the ray package (pip install ray): {e}") from e

            if chunk_size is not None:
                chunk_size = _whole(chunk_size, "chunk_size")
                # before the plan writes samples.csv (a refused call left one behind,
                # and the retry was then told to resume)
                if chunk_size < 1:
                    raise ValueError(f"chunk_size: must be >= 1, got {chunk_size}")
            if samples is not None:
                samples = _whole(samples, "samples")
            try:
                summary = _ray.sweep(campaign, out, samples, resume, chunk_size, results)
            except KeyboardInterrupt:
                raise KeyboardInterrupt(
                    f"sweep interrupted; the finished chunks' rows are in {out}/samples.csv: "
                    f"continue with the same call, out={out!r} and resume=True"
                ) from None
            except OverflowError:
                raise ValueError(f"samples: {samples} is past the largest count") from None
            except ValueError as e:
                # the errors of the shared sweep code name its flags (--samples, --resume)
                raise ValueError(_keywords(str(e))) from None
        else:
            raise ValueError(f"backend: expected 'local' or 'ray', got {backend!r}")
        s = json.loads(summary)
        s["out"] = out
        return s


def _results_file(results: Any) -> Optional[str]:
    """The results file of a sweep, checked before the campaign runs by the
    same code as ``rotorsim sweep --results``."""
    if results is None:
        return None
    path = _path(results, "results", "a results file")
    try:
        _native.check_results_path(path)
    except ValueError as e:  # the CLI's message, named as the argument here
        raise ValueError(str(e).replace("--results ", "results: ", 1)) from None
    return path


class Controller:
    """A registry controller on its own, for scripted policies and tests.

    ``Controller("pd", scenario=env.scenario_toml)`` builds it for that
    scenario's vehicle and control period; ``update(t, state, setpoint)`` gives
    the U1..U4 it requests (``env.setpoint()`` is the 12-value reference).
    ``state`` and ``setpoint`` are 12 values each (shape ``(12,)``: pass
    ``obs[:12]`` of an environment's observation).
    A command that is not finite (a state far beyond what the law can act on)
    raises ``ValueError``; ``reset()`` then starts the controller afresh.
    """

    def __init__(self, name: str, scenario: ScenarioSource = None, overrides: Optional[Mapping[str, Any]] = None):
        self._core = _native.ControllerCore(
            _name(name, "name", "a registry name"), _source(scenario), _mapping(overrides, "overrides")
        )
        self.name: str = self._core.name

    def update(self, t: float, state: Any, setpoint: Any) -> np.ndarray:
        u = self._core.update(
            _real(t, "t"),
            _array(state, (12,), "state"),
            _array(setpoint, (12,), "setpoint"),
        )
        return np.asarray(u)

    def reset(self) -> None:
        self._core.reset()
