"""safb.gym: the Gymnasium environments over the Rust engine."""

import warnings

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402

import safb  # noqa: E402
import safb.gym as sg  # noqa: E402


def hover_scenario(**kw):
    x0 = np.zeros(12)
    x0[6] = 1.0
    kw.setdefault("controller", "tracking")
    return safb.Scenario(initial_state=x0, **kw)


def test_ids_registered():
    assert "safb/Quadrotor-v0" in gym.registry
    assert "safb/QuadrotorVector-v0" in gym.registry


@pytest.mark.parametrize("options", [{}, {"action": "rotor_speeds"}, {"residual": True, "observe_error": False}])
def test_check_env_passes(options):
    env = gym.make("safb/Quadrotor-v0", render_mode="rgb_array", **options)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*infinity.*")
        check_env(env.unwrapped)
    env.close()


def test_spaces():
    env = sg.QuadrotorEnv()
    assert env.observation_space.shape == (18,) and env.observation_space.dtype == np.float32
    assert env.action_space.shape == (4,) and env.action_space.dtype == np.float32
    assert float(env.action_space.low.min()) == -1.0 and float(env.action_space.high.max()) == 1.0
    obs, info = env.reset(seed=0)
    assert obs.dtype == np.float32 and obs.shape == (18,)
    np.testing.assert_array_equal(obs[:12], np.float32([0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0]))
    assert sg.QuadrotorEnv(observe_error=False).observation_space.shape == (12,)


def rollout(env, seed, steps=300, action_seed=7):
    rng = np.random.default_rng(action_seed)
    obs, _ = env.reset(seed=seed)
    out = [obs.copy()]
    rewards = []
    for _ in range(steps):
        obs, r, te, tr, _ = env.step(rng.uniform(-0.2, 0.2, 4).astype(np.float32))
        out.append(obs.copy())
        rewards.append(r)
        if te or tr:
            break
    return np.array(out), np.array(rewards)


RANDOMIZE = {"mass": 0.3, "inertia": 0.3, "force": 0.2, "torque": 0.002, "noise": 0.5, "attitude": 0.1, "position": 0.2}


def test_seeding_reproduces_episodes_exactly():
    s = hover_scenario(noise={"angle": 0.01, "rate": 0.05, "position": 0.01, "velocity": 0.05, "seed": 3})
    a = sg.QuadrotorEnv(s, randomize=RANDOMIZE, residual=True)
    b = sg.QuadrotorEnv(s, randomize=RANDOMIZE, residual=True)
    oa, ra = rollout(a, seed=42)
    ob, rb = rollout(b, seed=42)
    np.testing.assert_array_equal(oa, ob)
    np.testing.assert_array_equal(ra, rb)
    oc, _ = rollout(a, seed=43)
    assert not np.array_equal(oa[0], oc[0])  # another seed, another randomised vehicle
    # the randomisation really changes the plant per episode
    a.reset(seed=1)
    m1 = a.core.plant_params(0).mass
    a.reset(seed=2)
    assert a.core.plant_params(0).mass != m1


@pytest.mark.parametrize("law", ["tracking", "paper", "pid"])
def test_residual_zero_action_is_the_plain_law(law):
    ref = safb.reference.Figure8() if law != "paper" else None
    s = hover_scenario(
        controller=law,
        reference=ref,
        duration=0.5,
        noise={"angle": 0.005, "rate": 0.02, "position": 0.0, "velocity": 0.0, "seed": 9},
        disturbance={"force": [0.1, 0.0, 0.0]},
        plant={"thrust_to_weight": 2.0},
    )
    plain = safb.simulate(s)
    # (with a rotor limit of its own: the env gives a scenario without one thrust-to-weight 2)
    env = sg.QuadrotorEnv(s, residual=True, bounds=(50.0, 50.0, 50.0))
    env.reset(seed=0)
    np.testing.assert_array_equal(env.state, plain.x[0])
    zero = np.zeros(4, np.float32)
    for k in range(1, len(plain.t)):
        _, _, te, tr, _ = env.step(zero)
        np.testing.assert_array_equal(env.state, plain.x[k], err_msg=f"tick {k}")
        assert not te
    assert tr  # truncated exactly at the scenario's duration


def test_open_loop_hover_action():
    # a = 0 in thrust mode is half the maximum thrust: hover at thrust-to-weight 2.
    env = sg.QuadrotorEnv(hover_scenario(), observe_error=False)
    env.reset(seed=0)
    for _ in range(100):
        obs, r, te, tr, _ = env.step(np.zeros(4, np.float32))
    assert abs(env.state[6] - 1.0) < 1e-9 and not te
    # The documented reward at rest on the target with a = 0: the alive bonus (1.0) alone,
    # no position error, no speed, no effort.
    assert r == pytest.approx(1.0)


def test_terminations_and_reasons():
    env = sg.QuadrotorEnv(hover_scenario())
    env.reset(seed=0)
    for _ in range(5000):  # no thrust: falls to the ground
        _, r, te, tr, info = env.step(np.float32([-1, 0, 0, 0]))
        if te:
            break
    assert te and info == {"termination": "ground"} and r < -50
    with pytest.raises(ValueError, match="reset"):
        env.step(np.zeros(4, np.float32))
    env.reset(seed=0)
    for _ in range(5000):  # full roll force: tips over
        _, r, te, tr, info = env.step(np.float32([0, 1, 0, 0]))
        if te:
            break
    assert te and info["termination"] == "tilt"
    env = sg.QuadrotorEnv(hover_scenario(), bounds=(5.0, 5.0, 1.5))
    env.reset(seed=0)
    for _ in range(5000):  # full thrust: leaves the box through the top
        _, r, te, tr, info = env.step(np.float32([1, 0, 0, 0]))
        if te:
            break
    assert te and info["termination"] == "out_of_bounds"


def test_vector_env_matches_single_envs():
    n = 4
    s = hover_scenario(noise={"angle": 0.01, "rate": 0.05, "position": 0.01, "velocity": 0.05, "seed": 3})
    venv = gym.make_vec("safb/QuadrotorVector-v0", num_envs=n, scenario=s, randomize=RANDOMIZE, residual=True)
    assert isinstance(venv.unwrapped, gym.vector.VectorEnv)
    assert venv.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    assert venv.observation_space == gym.vector.utils.batch_space(venv.single_observation_space, n)
    assert venv.action_space == gym.vector.utils.batch_space(venv.single_action_space, n)
    sync = gym.vector.SyncVectorEnv([lambda: sg.QuadrotorEnv(s, randomize=RANDOMIZE, residual=True) for _ in range(n)])
    ov, _ = venv.reset(seed=5)
    os_, _ = sync.reset(seed=5)
    assert venv.observation_space.contains(ov)
    np.testing.assert_array_equal(ov, os_)
    venv.action_space.seed(0)
    for _ in range(50):
        a = venv.action_space.sample() * 0.2
        ov, rv, tev, trv, _ = venv.step(a)
        os_, rs, tes, trs, _ = sync.step(a)
        np.testing.assert_array_equal(ov, os_)
        np.testing.assert_array_equal(rv, rs)
        np.testing.assert_array_equal(tev, tes)
    # copy=True (default): arrays are fresh every step
    o1 = venv.step(venv.action_space.sample())[0]
    o2 = venv.step(venv.action_space.sample())[0]
    assert not np.shares_memory(o1, o2)


def test_vector_autoreset_next_step():
    s = hover_scenario(duration=0.01)  # 10 ticks per episode
    venv = sg.QuadrotorVectorEnv(3, s)
    obs0, _ = venv.reset(seed=0)
    a = np.zeros((3, 4), np.float32)
    a[1, 0] = 0.5  # vehicle 1 climbs
    for k in range(1, 10):
        _, r, te, tr, _ = venv.step(a)
        assert not tr.any() and not te.any(), k
    obs, r, te, tr, _ = venv.step(a)  # step 10: truncated at the time limit
    assert tr.all() and not te.any()
    assert obs[1, 6] > 1.0
    obs, r, te, tr, _ = venv.step(np.ones((3, 4), np.float32))  # step 11: reset, action ignored
    np.testing.assert_array_equal(obs, obs0)
    np.testing.assert_array_equal(r, 0.0)
    assert not te.any() and not tr.any()
    np.testing.assert_array_equal(venv.core.times(), 0.0)
    obs, r, te, tr, _ = venv.step(a)  # step 12: the new episode's first step
    np.testing.assert_allclose(venv.core.times(), 1e-3)


def test_vector_autoreset_after_termination_only_that_env():
    venv = sg.QuadrotorVectorEnv(2, hover_scenario())
    venv.reset(seed=0)
    a = np.zeros((2, 4), np.float32)
    a[0, 0] = -1.0  # vehicle 0 falls
    for _ in range(5000):
        obs, r, te, tr, _ = venv.step(a)
        if te[0]:
            break
    assert te[0] and not te[1] and r[0] < -50
    t1 = venv.core.times()[1]
    obs, r, te, tr, _ = venv.step(a)
    assert venv.core.times()[0] == 0.0 and r[0] == 0.0 and obs[0, 6] == 1.0
    assert venv.core.times()[1] == pytest.approx(t1 + 1e-3)


def test_render_rgb_array():
    env = sg.QuadrotorEnv(render_mode="rgb_array")
    env.reset(seed=0)
    env.step(env.action_space.sample())
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    venv = sg.QuadrotorVectorEnv(2, render_mode="rgb_array")
    venv.reset(seed=0)
    (f,) = venv.render()
    assert f.shape == frame.shape


@pytest.mark.parametrize(
    "options, exc, name",
    [
        ({"action": "torque"}, ValueError, "action"),
        ({"frame_skip": 0}, ValueError, "frame_skip"),
        ({"frame_skip": 1.5}, TypeError, "frame_skip"),
        ({"residual_scale": -1.0}, ValueError, "residual_scale"),
        ({"crash_penalty": float("nan")}, ValueError, "crash_penalty"),
        ({"alive_bonus": "x"}, TypeError, "alive_bonus"),
        ({"bounds": (1.0, 0.0, 1.0)}, ValueError, "bounds"),
        ({"bounds": 3}, TypeError, "bounds"),
        ({"randomize": {"mass": 1.5}}, ValueError, "mass"),
        ({"randomize": {"wind": 0.1}}, ValueError, "wind"),
        ({"randomize": {"force": "a"}}, TypeError, "force"),
        ({"randomize": [1]}, TypeError, "randomize"),
        ({"colour": "red"}, TypeError, "colour"),
        ({"render_mode": "human"}, ValueError, "render_mode"),
    ],
)
def test_bad_options_name_the_option(options, exc, name):
    with pytest.raises(exc, match=name):
        sg.QuadrotorEnv(**options)


def test_bad_actions_and_scenarios():
    env = sg.QuadrotorEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="finite"):
        env.step(np.float32([np.nan, 0, 0, 0]))
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(3, np.float32))
    with pytest.raises(ValueError, match="z"):
        sg.QuadrotorEnv(safb.Scenario())  # starts on the ground
    venv = sg.QuadrotorVectorEnv(2)
    venv.reset(seed=0)
    with pytest.raises(ValueError, match=r"\(2, 4\)"):
        venv.step(np.zeros((3, 4), np.float32))
    with pytest.raises(ValueError, match="options"):
        env.reset(options={"x": 1})


def test_make_vec_and_gymnasium_vector_wrappers():
    # safb/Quadrotor-v0 vectorises through its vector entry point: the Rust engine, not N Python envs.
    s = hover_scenario(duration=0.01)
    venv = gym.make_vec("safb/Quadrotor-v0", num_envs=4, scenario=s)
    assert isinstance(venv.unwrapped, sg.QuadrotorVectorEnv)
    venv = gym.wrappers.vector.RecordEpisodeStatistics(venv)  # NEXT_STEP-aware episode statistics
    venv.reset(seed=0)
    lengths = None
    for _ in range(12):
        _, _, _, _, info = venv.step(np.zeros((4, 4), np.float32))
        if "episode" in info:
            lengths = info["episode"]["l"]
            break
    np.testing.assert_array_equal(lengths, [10, 10, 10, 10])


def test_without_gymnasium_the_error_names_the_extra():
    import subprocess
    import sys

    code = "import sys; sys.modules['gymnasium'] = None\ntry:\n import safb.gym\nexcept ImportError as e:\n print(e)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert "safb[gym]" in out
    # and the rest of safb does not need it
    code = (
        "import sys; sys.modules['gymnasium'] = None\nimport safb; safb.simulate(safb.Scenario.paper(2)); print('ok')"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "ok"
