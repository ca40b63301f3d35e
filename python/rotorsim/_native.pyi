"""Type stubs of the native module `rotorsim._native` (Rust, PyO3).

Use the documented wrappers in `rotorsim` and `rotorsim.gym`; these are their
building blocks.
"""

from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np
import numpy.typing as npt

__version__: str
OBS_DIM: int
MAX_ENVS: int
CRASH_REWARD: float

def simulate(
    scenario: Optional[Any] = None,
    controller: Optional[str] = None,
    duration: Optional[float] = None,
    overrides: Optional[Dict[str, Any]] = None,
) -> Tuple[List[str], List[str], List[npt.NDArray[np.float64]], str, str]:
    """(columns, units, column arrays, summary JSON, scenario TOML)."""

def linearize(
    scenario: Optional[Any] = None,
    overrides: Optional[Dict[str, Any]] = None,
) -> str:
    """The JSON of ``rotorsim linearize --json`` for this scenario."""
def scenarios() -> List[Dict[str, str]]: ...
def scenario_toml(name: str) -> str: ...
def controllers() -> List[Dict[str, str]]: ...
def campaigns() -> List[Tuple[str, int, List[str], str]]: ...
def compare(argv: List[str]) -> int:
    """`rotorsim compare` with these arguments; its exit code."""

def identify(argv: List[str]) -> str:
    """`rotorsim identify` with these arguments (--out given); identify.json's text."""

def sweep_local(argv: List[str]) -> Tuple[int, str]:
    """`rotorsim sweep` (--out given); (exit code, summary.json's text)."""

def sweep_plan(
    campaign: str, out: str, samples: Optional[int] = None, resume: bool = False
) -> Tuple[str, Optional[str], List[str], List[Tuple[int, int]]]:
    """(campaign text, base scenario text or None, controllers, pending (sample, controller) pairs)."""

def sweep_run_pairs(
    source: str, text: str, base: Optional[str], samples: Optional[int], jobs: List[Tuple[int, int]]
) -> List[List[str]]:
    """samples.csv records of these pairs."""

def sweep_append(out: str, records: List[List[str]]) -> None: ...
def check_results_path(path: str) -> None:
    """Raise ValueError if a --results path cannot be written (as the CLI checks it)."""
def sweep_finish(
    campaign: str, out: str, samples: Optional[int] = None, results: Optional[str] = None
) -> str:
    """Sort samples.csv, write summary.json and report.html; summary.json's text."""

def _panic_guard_selftest(message: str) -> None:
    """Always raises RuntimeError (a caught Rust panic): the self-test of the panic guard."""

class EnvCore:
    num_envs: int
    control_dt: float
    max_steps: int
    scenario_toml: str
    def __init__(
        self,
        scenario: Optional[Any],
        overrides: Optional[Dict[str, Any]],
        n: int,
        action: str,
        campaign: Optional[str],
        init_noise: Sequence[float],
        max_position_error: float,
        max_tilt: float,
        seed: int,
    ) -> None: ...
    def action_bounds(self) -> Tuple[List[float], List[float]]: ...
    def seed(self, seed: int) -> None: ...
    def reset(self) -> npt.NDArray[np.float64]: ...
    def step(
        self, actions: npt.NDArray[np.float64]
    ) -> Tuple[
        npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.bool_], npt.NDArray[np.bool_]
    ]: ...
    def time(self, i: int) -> float: ...
    def setpoint(self, i: int) -> npt.NDArray[np.float64]: ...
    def rotor_speeds(self, i: int) -> npt.NDArray[np.float64]: ...

class ControllerCore:
    name: str
    def __init__(
        self, name: str, scenario: Optional[Any] = None, overrides: Optional[Dict[str, Any]] = None
    ) -> None: ...
    def update(
        self, t: float, state: npt.NDArray[np.float64], setpoint: npt.NDArray[np.float64]
    ) -> List[float]: ...
    def reset(self) -> None: ...
