"""The Gymnasium environments: the env checker, a scripted PD hover through
the module, determinism, domain randomization and bad actions."""

import numpy as np
import pytest
import gymnasium as gym
from gymnasium.utils.env_checker import check_env

import rotorsim
import rotorsim.gym


@pytest.mark.parametrize("env_id", ["rotorsim/Hover-v0", "rotorsim/Track-v0"])
@pytest.mark.parametrize("action", ["rotor", "wrench"])
def test_check_env_passes(env_id, action):
    env = gym.make(env_id, action=action)
    check_env(env.unwrapped, skip_render_check=True)
    obs, _ = env.reset(seed=3)
    assert obs.shape == (20,) and env.observation_space.contains(obs)
    env.close()


def test_a_scripted_pd_keeps_hover_within_5_cm_for_10_s():
    env = gym.make("rotorsim/Hover-v0", action="wrench")
    u = env.unwrapped
    pd = rotorsim.Controller("pd", scenario=u.scenario_toml)
    obs, _ = env.reset(seed=11)
    worst, steps, total = 0.0, 0, 0.0
    while True:
        a = pd.update(u.time, obs[:12], u.setpoint())
        obs, r, terminated, truncated, _ = env.step(a)
        worst = max(worst, float(np.linalg.norm(obs[12:15])))
        total += r
        steps += 1
        assert not terminated
        if truncated:
            break
    assert steps == 10000 and u.time == pytest.approx(10.0)
    assert worst < 0.05, worst
    assert total < 0  # the reward is a cost


def test_zero_rotor_action_is_about_hover_and_falls_when_cut():
    env = rotorsim.gym.HoverEnv()
    obs, _ = env.reset(seed=0)
    for _ in range(200):
        obs, *_ = env.step(np.zeros(4))
    assert abs(obs[8]) < 0.5  # near hover speed: small vertical velocity after 0.2 s
    env.reset(seed=0)
    for k in range(5000):
        obs, r, terminated, truncated, _ = env.step(-np.ones(4))
        if terminated:
            break
    assert terminated and r == rotorsim._native.CRASH_REWARD


def test_same_seed_same_episode():
    def run(seed):
        env = rotorsim.gym.HoverEnv(campaign="seed000-uncertainty")
        obs, _ = env.reset(seed=seed)
        out = [obs]
        for k in range(300):
            obs, *_ = env.step(np.full(4, 0.01 * np.sin(k)))
            out.append(obs)
        return np.array(out)

    a, b, c = run(5), run(5), run(6)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_domain_randomization_draws_the_campaign():
    env = rotorsim.gym.HoverEnv(campaign="seed000-uncertainty", init_noise=(0, 0, 0, 0))
    falls = []
    for seed in range(4):
        env.reset(seed=seed)
        for _ in range(100):
            obs, *_ = env.step(np.zeros(4))
        falls.append(obs[8])
    # the mass differs per reset, so the same rotor speeds climb or sink differently
    assert len(set(np.round(falls, 9))) == 4


@pytest.mark.parametrize("samples", [1, 2])
def test_domain_randomization_draws_only_the_campaigns_samples(tmp_path, samples):
    """A campaign of N samples is N plants: every reset is one of them."""
    camp = tmp_path / "few.toml"
    camp.write_text(f"""name = "few"
base = "hover"
controllers = ["pd"]
samples = {samples}
seed = 1
[vary]
"plant.mass" = {{ uniform = [0.3, 0.9] }}
""")
    env = rotorsim.gym.HoverEnv(campaign=str(camp), init_noise=(0, 0, 0, 0))
    falls = set()
    for seed in range(8):
        env.reset(seed=seed)
        for _ in range(50):
            obs, *_ = env.step(np.zeros(4))
        falls.add(round(float(obs[8]), 12))
    assert len(falls) == samples, falls


def test_an_invalid_campaign_sample_is_drawn_again(tmp_path):
    """A draw the scenario refuses (a negative mass from a normal draw) is not
    flown, as a sweep does not fly it: the reset draws another sample, and a
    vector environment's autoresets go on (they raised in mid-episode)."""
    camp = tmp_path / "neg.toml"
    camp.write_text("""name = "neg"
base = "hover"
controllers = ["pd"]
samples = 6
seed = 3
[set]
"sim.duration" = 0.005
"sim.metrics_start" = 0.0
[vary]
"plant.mass" = { normal = [0.5, 0.5] }
""")
    env = rotorsim.gym.HoverEnv(campaign=str(camp), init_noise=(0, 0, 0, 0))
    for seed in range(40):
        env.reset(seed=seed)
    vec = rotorsim.gym.HoverVecEnv(num_envs=2, campaign=str(camp))
    vec.reset(seed=[0, 1])
    for _ in range(300):
        obs, *_ = vec.step(np.zeros((2, 4)))
    assert np.isfinite(obs).all()
    # a campaign of invalid samples only is refused at once, as a sweep refuses it
    camp.write_text(camp.read_text().replace("normal = [0.5, 0.5]", "uniform = [-2.0, -1.0]"))
    with pytest.raises(ValueError, match=r"plant\.mass.*each of the first 6 samples is invalid"):
        rotorsim.gym.HoverEnv(campaign=str(camp))


def test_vector_env_matches_its_single_vehicles_and_autoresets():
    n = 8
    envs = gym.make_vec("rotorsim/Hover-v0", num_envs=n, vectorization_mode="vector_entry_point")
    obs, _ = envs.reset(seed=2)
    assert obs.shape == (n, 20)
    assert envs.action_space.shape == (n, 4)
    for _ in range(50):
        obs, r, te, tr, _ = envs.step(np.zeros((n, 4)))
    assert r.shape == (n,) and te.dtype == bool
    # cut the rotors of vehicle 0: it terminates, and the next step resets it
    a = np.zeros((n, 4))
    a[0] = -1
    for _ in range(5000):
        obs, r, te, tr, _ = envs.step(a)
        if te[0]:
            break
    assert te[0] and not te[1:].any()
    obs, r, te, tr, _ = envs.step(a)
    assert r[0] == 0.0 and not te[0]
    assert np.linalg.norm(obs[0, 12:15]) < 0.1  # back near the hover point


def test_a_vector_env_seeds_each_vehicle_as_a_single_env_is_seeded():
    n = 3
    vec = rotorsim.gym.HoverVecEnv(num_envs=n)
    first, _ = vec.reset(seed=[5, 6, 7])
    singles = [rotorsim.gym.HoverEnv() for _ in range(n)]
    obs = [e.reset(seed=s)[0] for e, s in zip(singles, [5, 6, 7])]
    np.testing.assert_array_equal(first, np.stack(obs))
    for _ in range(20):
        o, r, *_ = vec.step(np.full((n, 4), 0.01))
        for i, e in enumerate(singles):
            oi, ri, *_ = e.step(np.full(4, 0.01))
            np.testing.assert_array_equal(o[i], oi)
            assert r[i] == ri
    # a vehicle's draw depends on its own seed only; None draws a fresh one
    again, _ = vec.reset(seed=[5, 99, None])
    np.testing.assert_array_equal(again[0], first[0])
    assert not np.array_equal(again[1], first[1])
    # one int: vehicle 0 as a single env with that seed, the others their own
    by_int, _ = vec.reset(seed=5)
    np.testing.assert_array_equal(by_int[0], first[0])
    assert len({tuple(row) for row in by_int}) == n
    np.testing.assert_array_equal(vec.reset(seed=5)[0], by_int)
    with pytest.raises(ValueError, match="seed: 2 seeds for 3 environments"):
        vec.reset(seed=[1, 2])
    with pytest.raises(TypeError, match=r"seed\[0\]: expected an int or None"):
        vec.reset(seed=[1.5, 2, 3])
    with pytest.raises(TypeError, match="seed: expected an int, a list of 3 ints or None"):
        vec.reset(seed="123")


def test_bad_actions_raise():
    env = rotorsim.gym.HoverEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([0.0, np.nan, 0.0, 0.0]))
    with pytest.raises(ValueError):
        env.step(np.zeros(3))
    with pytest.raises(ValueError, match="action"):
        rotorsim.gym.HoverEnv(action="thrust")
    with pytest.raises(ValueError, match="campaign"):
        rotorsim.gym.HoverEnv(campaign="no-such")
    with pytest.raises(ValueError, match="init_noise"):
        rotorsim.gym.HoverEnv(init_noise=(-1, 0, 0, 0))
    # a half-width so large that the draw's range overflows was a caught
    # Rust panic; past half a turn an attitude offset only wraps round
    with pytest.raises(ValueError, match=r"init_noise.velocity: must be in \[0, 1000000\] m/s"):
        rotorsim.gym.HoverEnv(init_noise=(0, 0, 1e308, 0))
    with pytest.raises(ValueError, match="init_noise.attitude"):
        rotorsim.gym.HoverEnv(init_noise=(0, 4.0, 0, 0))
    # a billion vehicles would not fit in memory: refused before allocating
    # (the allocation failure would abort the interpreter)
    with pytest.raises(ValueError, match="num_envs: at most 1048576"):
        rotorsim.gym.HoverVecEnv(num_envs=10**9)
    obs, *_ = env.step(np.zeros(4))
    assert np.isfinite(obs).all()


def test_the_widest_initial_draw_resets_and_steps():
    env = rotorsim.gym.HoverEnv(init_noise=(1e6, np.pi, 1e6, 1e6))
    for seed in range(5):
        obs, _ = env.reset(seed=seed)
        assert np.isfinite(obs).all()
        obs, reward, terminated, truncated, _ = env.step(np.zeros(4))
        assert np.isfinite(obs).all() and np.isfinite(reward)
        assert terminated  # millions of metres off the set point


def test_a_controller_never_hands_over_a_non_finite_command():
    setpoint = np.zeros(12)
    setpoint[2] = 1.0
    for name in ["dual-nn-smc", "pd"]:
        c = rotorsim.Controller(name, scenario="hover")
        hover = c.update(0.0, np.zeros(12), setpoint)
        # a finite but absurd state: the PD command overflows at once; the dual-NN
        # SMC's adaptation takes in non-finite weights and fails on the next call
        with pytest.raises(ValueError, match="not finite.*reset"):
            for k in range(3):
                c.update(0.001 * (k + 1), np.full(12, 1e300), setpoint)
        if name == "dual-nn-smc":
            # its weights stay non-finite until reset
            with pytest.raises(ValueError, match="not finite"):
                c.update(0.01, np.zeros(12), setpoint)
        c.reset()
        np.testing.assert_array_equal(c.update(0.0, np.zeros(12), setpoint), hover)


def test_an_attitude_task_is_refused_not_flown_as_a_position_hold():
    # the observation and reward hold position and yaw errors only: on
    # seed001-attitude-tracking the env held phi within 0.03 rad of 0 while the
    # task asks for +-0.2 rad, and said nothing
    for name in ("seed001-attitude-tracking", "seed002-attitude"):
        with pytest.raises(ValueError, match="is an attitude task"):
            rotorsim.gym.RotorsimEnv(scenario=name)
        with pytest.raises(ValueError, match="is an attitude task"):
            rotorsim.gym.RotorsimVecEnv(2, scenario=name)
    rotorsim.gym.RotorsimEnv(scenario="seed001-circle").close()


def test_arguments_of_the_wrong_kind_are_named():
    with pytest.raises(ValueError, match="num_envs: must be >= 1, got -2"):
        rotorsim.gym.HoverVecEnv(num_envs=-2)
    with pytest.raises(ValueError, match="num_envs: must be a whole number, got 2.5"):
        rotorsim.gym.HoverVecEnv(num_envs=2.5)
    assert rotorsim.gym.HoverVecEnv(num_envs=2.0).num_envs == 2
    with pytest.raises(TypeError, match="max_position_error: expected a number, got NoneType"):
        rotorsim.gym.HoverEnv(max_position_error=None)
    with pytest.raises(TypeError, match="init_noise: expected 4 numbers"):
        rotorsim.gym.HoverEnv(init_noise=0.1)
    with pytest.raises(ValueError, match="init_noise: expected 4 half-widths"):
        rotorsim.gym.HoverEnv(init_noise=(0.1, 0.1))
    env = rotorsim.gym.HoverEnv()
    env.reset(seed=0)
    # an action is exactly 4 numbers: nothing reshaped or broadcast
    with pytest.raises(TypeError, match="action: expected numbers of shape"):
        env.step(None)
    with pytest.raises(ValueError, match=r"action: expected shape \(4,\), got shape \(2, 2\)"):
        env.step(np.zeros((2, 2)))
    vec = rotorsim.gym.HoverVecEnv(num_envs=2)
    vec.reset(seed=0)
    with pytest.raises(ValueError, match=r"actions: expected shape \(2, 4\), got shape \(8,\)"):
        vec.step(np.zeros(8))
    obs, *_ = vec.step(np.zeros((2, 4)))
    assert obs.shape[0] == 2 and np.isfinite(obs).all()


def test_a_single_env_steps_only_inside_an_episode():
    # a step before reset() ran from the seed-0 state, and one after truncation
    # began a new episode silently; the vector form keeps its next-step autoreset
    import gymnasium
    from rotorsim.gym import HoverEnv
    env = HoverEnv(overrides={"sim.duration": 0.01})
    with pytest.raises(gymnasium.error.ResetNeeded):
        env.step(env.action_space.sample())
    env.reset(seed=3)
    hover = np.full(4, env.action_space.high[0] / 2)
    truncated = False
    while not truncated:
        _, _, terminated, truncated, _ = env.step(hover)
        assert not terminated
    with pytest.raises(gymnasium.error.ResetNeeded):
        env.step(hover)
    env.reset()
    env.step(hover)
    # a non-finite action is named as the single environment's argument
    bad = hover.copy()
    bad[2] = np.nan
    with pytest.raises(ValueError, match=r"^action\[2\]: must be finite, got nan"):
        env.step(bad)


def test_a_vector_env_steps_only_after_a_reset():
    # its first step began every vehicle's episode silently, from one fixed seed
    import gymnasium
    from rotorsim.gym import HoverVecEnv
    vec = HoverVecEnv(num_envs=2)
    with pytest.raises(gymnasium.error.ResetNeeded):
        vec.step(np.zeros((2, 4)))
    vec.reset(seed=1)
    obs, *_ = vec.step(np.zeros((2, 4)))
    assert np.isfinite(obs).all()


def test_a_forked_child_steps_a_large_vector_env():
    """From 64 vehicles on, a step runs them on a thread pool. A child of
    os.fork() (multiprocessing's default start on Linux) has none of its
    parent's threads: stepping there hung for ever on workers that were not
    there. The env now builds a pool of its own in the child."""
    import os
    import time

    n = 64
    v = rotorsim.gym.HoverVecEnv(n)
    v.reset(seed=0)
    v.step(np.zeros((n, 4)))
    pid = os.fork()
    if pid == 0:  # the child: the parent's env and a new one, then out
        code = 1
        try:
            v.step(np.zeros((n, 4)))
            w = rotorsim.gym.HoverVecEnv(n)
            w.reset(seed=1)
            w.step(np.zeros((n, 4)))
            code = 0
        finally:
            os._exit(code)
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            assert os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0, status
            break
        time.sleep(0.05)
    else:
        os.kill(pid, 9)
        os.waitpid(pid, 0)
        pytest.fail("the forked child did not finish its steps within 30 s")
    # and the parent's env still steps
    v.step(np.zeros((n, 4)))


def test_a_vector_env_stepped_from_two_threads_says_so():
    """A large vector env's step releases the GIL; a second thread's call then met
    PyO3's bare "Already borrowed"."""
    import threading

    env = rotorsim.gym.HoverVecEnv(128)
    env.reset(seed=0)
    errors = []

    def worker():
        for _ in range(100):
            try:
                env.step(np.zeros((128, 4)))
            except RuntimeError as e:
                errors.append(str(e))

    threads = [threading.Thread(target=worker) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    # the two threads meet in most of their steps (a step of 128 vehicles is
    # about 0.2 ms, mostly without the GIL)
    assert errors and all("in use by another thread" in e for e in errors), errors[:1]
    # and it steps on from one thread
    obs, *_ = env.step(np.zeros((128, 4)))
    assert obs.shape[0] == 128 and np.isfinite(obs).all()
