"""Gymnasium environments on the rotorsim quadrotor (seed 000 eq. 1).

    import gymnasium as gym
    import rotorsim.gym  # registers the environments

    env = gym.make("rotorsim/Hover-v0")                  # one vehicle
    envs = gym.make_vec("rotorsim/Hover-v0", num_envs=1024,
                        vectorization_mode="vector_entry_point")  # N in one Rust call

``rotorsim/Hover-v0``: hold (0, 0, 1) m, yaw 0, for 10 s, starting within
``init_noise`` of it, no disturbance (the ``hover`` preset's vehicle).
``rotorsim/Track-v0``: the ``circle`` preset: take off, then a 1 m / 0.5 rad/s
circle at 1 m with the seed-000 wind and noise disturbances, 40 s (the preset's duration).

Spaces and rules (one step = one control period, ``control_dt``, 1 ms):

* action ``"rotor"`` (default): four normalized rotor speeds in [-1, 1],
  ``omega = (a + 1) / 2 * omega_max`` (0 is near hover); ``"wrench"``: U1 [N] and
  U2..U4 [N m] of seed 000 eq. 2, through the simulator's saturating mixer.
* observation (20, float64): x, y, z [m], phi, theta, psi [rad], their rates,
  then the reference error: position (3), yaw (wrapped), velocity (3), yaw rate.
* reward: ``-(|e_pos| + 0.1 |e_vel| + 0.1 |e_yaw|)`` per step; -100 on the step
  that terminates.
* terminated: ground impact above the crash speed, a non-finite state, a
  position error above ``max_position_error`` (5 m) or a roll or pitch above
  ``max_tilt`` (1.2 rad). truncated: the scenario's duration reached.
* domain randomization: ``campaign=`` a built-in campaign or campaign file; each
  reset draws one of its samples (mass, inertia, drag, lags, disturbances ...)
  on this environment's scenario, from the environment's seed.
* the vector form steps every vehicle in one native call (on every core from 64
  vehicles on) and resets an ended vehicle on its next step (next-step autoreset);
  a step before ``reset()`` raises ``gymnasium.error.ResetNeeded``, and so does a
  single environment's step after its episode has ended.

Any scenario can be an environment: ``RotorsimEnv(scenario=..., overrides=...)``.
"""

from __future__ import annotations

from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.utils import seeding
from gymnasium.vector.utils import batch_space

from . import _array, _mapping, _native, _path, _real, _source, _type, _whole

__all__ = ["RotorsimEnv", "RotorsimVecEnv", "HOVER", "TRACK", "OBS_DIM"]

OBS_DIM = _native.OBS_DIM

#: The scenario of ``rotorsim/Hover-v0`` (a dict over the ``hover`` preset).
HOVER: Dict[str, Any] = {
    "preset": "hover",
    "name": "hover-v0",
    "description": "Hold (0, 0, 1) m from a perturbed start, no disturbance",
    "controller": {"name": "pd"},
    "reference": {"kind": "hover", "position": [0.0, 0.0, 1.0], "yaw": 0.0},
    "sim": {"duration": 10.0, "metrics_start": 0.0, "initial_position": [0.0, 0.0, 1.0]},
}
#: The scenario of ``rotorsim/Track-v0`` (the ``circle`` preset).
TRACK: Dict[str, Any] = {"preset": "circle", "name": "track-v0", "controller": {"name": "pd"}}

_NOISE = {"hover": (0.02, 0.02, 0.0, 0.0), "track": (0.0, 0.0, 0.0, 0.0)}


def _core(n: int, scenario: Any, overrides: Optional[Mapping[str, Any]], action: str,
          campaign: Optional[str], init_noise: Sequence[float], max_position_error: float,
          max_tilt: float, render_mode: Optional[str]) -> Any:
    if render_mode is not None:
        raise ValueError("render_mode: rotorsim environments do not render")
    if not isinstance(action, str):
        raise TypeError(f"action: expected 'rotor' or 'wrench', got {_type(action)}")
    if not isinstance(init_noise, (list, tuple, np.ndarray)):
        raise TypeError(f"init_noise: expected 4 numbers, got {_type(init_noise)}")
    if len(init_noise) != 4:
        raise ValueError(
            f"init_noise: expected 4 half-widths (position, attitude, velocity, rates), "
            f"got {len(init_noise)}"
        )
    return _native.EnvCore(
        HOVER if scenario is None else _source(scenario),
        _mapping(overrides, "overrides"),
        n,
        action,
        None if campaign is None else _path(campaign, "campaign", "a campaign name or file"),
        [_real(v, f"init_noise[{i}]") for i, v in enumerate(init_noise)],
        _real(max_position_error, "max_position_error"),
        _real(max_tilt, "max_tilt"),
        0,
    )


def _num_envs(num_envs: Any) -> int:
    n = _whole(num_envs, "num_envs")
    if n < 1:
        raise ValueError(f"num_envs: must be >= 1, got {n}")
    if n > _native.MAX_ENVS:
        raise ValueError(
            f"num_envs: at most {_native.MAX_ENVS} (each environment holds a whole "
            f"simulation, about 4 kB), got {n}"
        )
    return n


def _seed_list(seed: Any, n: int) -> List[Optional[int]]:
    """A vector's list of seeds: one per vehicle, each an int or None."""
    if isinstance(seed, (str, bytes)) or not isinstance(seed, (Sequence, np.ndarray)):
        raise TypeError(f"seed: expected an int, a list of {n} ints or None, got {_type(seed)}")
    seeds = list(seed)
    if len(seeds) != n:
        raise ValueError(f"seed: {len(seeds)} seeds for {n} environments")
    for i, s in enumerate(seeds):
        if s is not None and (isinstance(s, (bool, np.bool_)) or not isinstance(s, (int, np.integer))):
            raise TypeError(f"seed[{i}]: expected an int or None, got {_type(s)}")
    return [None if s is None else int(s) for s in seeds]


def _spaces(core: Any) -> Tuple[spaces.Box, spaces.Box]:
    low, high = core.action_bounds()
    action = spaces.Box(np.array(low), np.array(high), dtype=np.float64)
    obs = spaces.Box(-np.inf, np.inf, shape=(OBS_DIM,), dtype=np.float64)
    return action, obs


class RotorsimEnv(gymnasium.Env):
    """One vehicle on a scenario (see the module text for spaces and rules).

    Args:
        scenario: a preset name, a scenario TOML path or a dict (default HOVER).
        overrides: values merged into the scenario (``{"sim.duration": 5}``).
        action: ``"rotor"`` or ``"wrench"``.
        campaign: a campaign whose samples randomize each reset.
        init_noise: half-widths of the uniform initial-state draw: position [m],
            attitude [rad], velocity [m/s], rates [rad/s]; each at least 0,
            attitude at most pi, the others at most 1e6.
        max_position_error, max_tilt: termination bounds [m], [rad].
    """

    metadata: Dict[str, Any] = {"render_modes": []}

    def __init__(
        self,
        scenario: Any = None,
        overrides: Optional[Mapping[str, Any]] = None,
        action: str = "rotor",
        campaign: Optional[str] = None,
        init_noise: Sequence[float] = _NOISE["hover"],
        max_position_error: float = 5.0,
        max_tilt: float = 1.2,
        render_mode: Optional[str] = None,
    ) -> None:
        self._core = _core(1, scenario, overrides, action, campaign, init_noise,
                           max_position_error, max_tilt, render_mode)
        self.action_space, self.observation_space = _spaces(self._core)
        self.control_dt: float = self._core.control_dt
        self.scenario_toml: str = self._core.scenario_toml
        # no episode yet: a step before reset(), or after the episode ended,
        # raises (it began a new episode silently, from seed 0 before any reset)
        self._episode = False

    def reset(
        self, *, seed: Optional[int] = None, options: Optional[Dict[str, Any]] = None
    ) -> Tuple[np.ndarray, Dict[str, Any]]:
        super().reset(seed=seed)
        self._core.seed(int(self.np_random.integers(0, 2**63)))
        self._episode = True
        return self._core.reset()[0], {}

    def step(self, action: Any) -> Tuple[np.ndarray, float, bool, bool, Dict[str, Any]]:
        if not self._episode:
            raise gymnasium.error.ResetNeeded(
                "call reset() first: no episode has started, or the last one has ended"
            )
        a = _array(action, (4,), "action")
        bad = np.flatnonzero(~np.isfinite(a))
        if bad.size:
            raise ValueError(f"action[{bad[0]}]: must be finite, got {a[bad[0]]}")
        obs, reward, terminated, truncated = self._core.step(a.reshape(1, 4))
        ended = bool(terminated[0]) or bool(truncated[0])
        self._episode = not ended
        return obs[0], float(reward[0]), bool(terminated[0]), bool(truncated[0]), {}

    @property
    def time(self) -> float:
        """Simulated time of the episode [s]."""
        return self._core.time(0)

    def setpoint(self) -> np.ndarray:
        """The reference now: x, y, z, yaw, their rates and accelerations (12)."""
        return self._core.setpoint(0)

    def rotor_speeds(self) -> np.ndarray:
        """Actual rotor speeds [rad/s]."""
        return self._core.rotor_speeds(0)


def _in_use(e: RuntimeError) -> RuntimeError:
    """PyO3's "Already borrowed" (a call while another thread's call is in the
    native core, whose vector step runs without the GIL), said in words."""
    if "borrowed" not in str(e):
        return e
    return RuntimeError(
        "this vector environment is in use by another thread (its step releases "
        "the GIL from 64 vehicles on): call it from one thread at a time, or give "
        "each thread its own environment"
    )


class RotorsimVecEnv(VectorEnv):
    """``num_envs`` vehicles stepped in one native call (same arguments as
    :class:`RotorsimEnv`). Next-step autoreset: a vehicle that terminated or was
    truncated is reset by the following ``step``, which ignores its action."""

    metadata: Dict[str, Any] = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(
        self,
        num_envs: int,
        scenario: Any = None,
        overrides: Optional[Mapping[str, Any]] = None,
        action: str = "rotor",
        campaign: Optional[str] = None,
        init_noise: Sequence[float] = _NOISE["hover"],
        max_position_error: float = 5.0,
        max_tilt: float = 1.2,
        render_mode: Optional[str] = None,
    ) -> None:
        n = _num_envs(num_envs)
        self._core = _core(n, scenario, overrides, action, campaign, init_noise,
                           max_position_error, max_tilt, render_mode)
        self.num_envs = n
        self.single_action_space, self.single_observation_space = _spaces(self._core)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.control_dt: float = self._core.control_dt
        # no reset yet: a step raises, as a single environment's does (it began
        # every vehicle's episode silently, from one fixed seed)
        self._started = False

    def reset(
        self,
        *,
        seed: Union[int, Sequence[Optional[int]], None] = None,
        options: Optional[Dict[str, Any]] = None,
    ) -> Tuple[np.ndarray, Dict[str, Any]]:
        """``seed``: an int seeds the vector (vehicle i draws from stream i of
        it); a list gives each vehicle its own, as ``RotorsimEnv.reset(seed=)``
        seeds a single vehicle (``None`` in it: a fresh seed for that one)."""
        try:
            if seed is None or isinstance(seed, (int, np.integer)):
                super().reset(seed=None if seed is None else int(seed))
                self._core.seed(int(self.np_random.integers(0, 2**63)))
            else:
                seeds = _seed_list(seed, self.num_envs)
                super().reset(seed=None)
                self._core.seed_each([
                    int((self.np_random if s is None else seeding.np_random(s)[0]).integers(0, 2**63))
                    for s in seeds
                ])
            self._started = True
            return self._core.reset(), {}
        except RuntimeError as e:
            raise _in_use(e) from None

    def step(self, actions: Any) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, Dict[str, Any]]:
        if not self._started:
            raise gymnasium.error.ResetNeeded("call reset() first: no episode has started")
        a = _array(actions, (self.num_envs, 4), "actions")
        try:
            obs, reward, terminated, truncated = self._core.step(a)
        except RuntimeError as e:
            raise _in_use(e) from None
        return obs, reward, terminated, truncated, {}


class HoverEnv(RotorsimEnv):
    """``rotorsim/Hover-v0``."""

    def __init__(self, **kw: Any) -> None:
        kw.setdefault("init_noise", _NOISE["hover"])
        super().__init__(scenario=HOVER, **kw)


class TrackEnv(RotorsimEnv):
    """``rotorsim/Track-v0``."""

    def __init__(self, **kw: Any) -> None:
        kw.setdefault("init_noise", _NOISE["track"])
        super().__init__(scenario=TRACK, **kw)


class HoverVecEnv(RotorsimVecEnv):
    def __init__(self, num_envs: int = 1, **kw: Any) -> None:
        kw.setdefault("init_noise", _NOISE["hover"])
        super().__init__(num_envs, scenario=HOVER, **kw)


class TrackVecEnv(RotorsimVecEnv):
    def __init__(self, num_envs: int = 1, **kw: Any) -> None:
        kw.setdefault("init_noise", _NOISE["track"])
        super().__init__(num_envs, scenario=TRACK, **kw)


for _name, _cls in (("Hover", "Hover"), ("Track", "Track")):
    _id = f"rotorsim/{_name}-v0"
    if _id not in gymnasium.registry:
        gymnasium.register(
            id=_id,
            entry_point=f"rotorsim.gym:{_cls}Env",
            vector_entry_point=f"rotorsim.gym:{_cls}VecEnv",
            disable_env_checker=False,
        )
