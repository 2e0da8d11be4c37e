"""safb.gym's reward, frame skip, terminations and randomisation against
the formulas in the module's docs."""

import numpy as np
import pytest

pytest.importorskip("gymnasium")

import safb  # noqa: E402
import safb.gym as sg  # noqa: E402

WEIGHTS = {"alive_bonus": 0.7, "position_weight": 1.3, "velocity_weight": 0.45, "effort_weight": 0.07}


def hover_scenario(x0=None, **kw):
    if x0 is None:
        x0 = np.zeros(12)
        x0[6] = 1.0
    kw.setdefault("controller", "tracking")
    return safb.Scenario(initial_state=x0, **kw)


def documented_reward(x, target, action, terminated, crash_penalty, w=WEIGHTS):
    """r = alive_bonus − position_weight·‖e_p‖ − velocity_weight·‖e_v‖ − effort_weight·‖a‖²/4
    − crash_penalty·[terminated], at the state after the step; the hover's v_d = 0."""
    e_p = x[[8, 10, 6]] - target
    e_v = x[[9, 11, 7]]
    a = np.clip(action, -1.0, 1.0)
    return (
        w["alive_bonus"]
        - w["position_weight"] * np.linalg.norm(e_p)
        - w["velocity_weight"] * np.linalg.norm(e_v)
        - w["effort_weight"] * float(a @ a) / 4.0
        - crash_penalty * float(terminated)
    )


@pytest.mark.parametrize("residual", [False, True])
def test_reward_is_the_documented_formula(residual):
    rng = np.random.default_rng(12)
    randomize = {"attitude": 0.3, "position": 0.5, "velocity": 0.5}
    env = sg.QuadrotorEnv(hover_scenario(), residual=residual, crash_penalty=37.0, randomize=randomize, **WEIGHTS)
    steps = 0
    for episode in range(6):
        env.reset(seed=episode)
        for _ in range(60):
            action = rng.uniform(-1.3, 1.3, 4).astype(np.float32)  # beyond the box too: clipped
            _, r, te, tr, _ = env.step(action)
            target = env.core.targets()[0]
            expected = documented_reward(env.state, target, action.astype(np.float64), te, 37.0)
            assert r == pytest.approx(expected, abs=1e-9, rel=0), (episode, steps)
            steps += 1
            if te or tr:
                break
    assert steps > 100


def test_frame_skip_k_is_k_ticks():
    k = 7
    x0 = np.zeros(12)
    x0[[0, 1, 6, 9]] = [0.2, -0.5, 1.0, 0.3]
    skip = sg.QuadrotorEnv(hover_scenario(x0), frame_skip=k, **WEIGHTS)
    single = sg.QuadrotorEnv(hover_scenario(x0), **WEIGHTS)
    skip.reset(seed=3)
    single.reset(seed=3)
    assert skip.dt == pytest.approx(k * single.dt, rel=1e-15)
    rng = np.random.default_rng(5)
    for step in range(20):
        action = rng.uniform(-0.5, 0.5, 4).astype(np.float32)
        _, r, te, _, _ = skip.step(action)
        for _ in range(k):
            _, r1, te1, _, _ = single.step(action)
        np.testing.assert_array_equal(skip.state, single.state, err_msg=f"step {step}")
        assert skip.core.times()[0] == pytest.approx((step + 1) * k * single.dt, rel=1e-12)
        assert r == r1 and te == te1


def _terminates(env, action, limit=3000):
    for _ in range(limit):
        _, r, te, tr, info = env.step(np.float32(action))
        if te or tr:
            return r, te, info
    raise AssertionError("no termination")


@pytest.mark.parametrize(
    ("cause", "x0", "action", "bounds"),
    [
        # Level at 5 cm, falling at 2 m/s with no thrust: the ground.
        ("ground", {6: 0.05, 7: -2.0}, [-1, 0, 0, 0], (5.0, 5.0, 5.0)),
        # Rolled 1.5 rad and rolling on at 5 rad/s: cos φ past 0.01 within a few ticks.
        ("tilt", {0: 1.5, 1: 5.0, 6: 1.0}, [0, 1, 0, 0], (5.0, 5.0, 5.0)),
        # 1 cm inside the box's x face, moving out at 5 m/s.
        ("out_of_bounds", {6: 1.0, 8: 2.99, 9: 5.0}, [0, 0, 0, 0], (3.0, 3.0, 3.0)),
    ],
)
def test_each_termination_costs_exactly_its_penalty(cause, x0, action, bounds):
    x = np.zeros(12)
    for i, v in x0.items():
        x[i] = v
    env = sg.QuadrotorEnv(hover_scenario(x), crash_penalty=55.0, bounds=bounds, **WEIGHTS)
    env.reset(seed=0)
    r, te, info = _terminates(env, action)
    assert te and info == {"termination": cause}
    free = documented_reward(env.state, env.core.targets()[0], np.asarray(action, float), False, 55.0)
    assert r - free == pytest.approx(-55.0, abs=1e-9)


def test_refused_when_the_law_cannot_command():
    # Residual mode flies the law; a state the law refuses (a non-finite
    # measurement from an overflowing velocity) ends the episode as "refused".
    x = np.zeros(12)
    x[[6, 9]] = [1.0, 1e308]
    env = sg.QuadrotorEnv(hover_scenario(x), residual=True, bounds=(1e308, 1e308, 1e308), crash_penalty=55.0, **WEIGHTS)
    env.reset(seed=0)
    _, r, te, _, info = env.step(np.zeros(4, np.float32))
    assert te and info == {"termination": "refused"}
    # The refused tick moved nothing; it costs the penalty alone.
    assert r == -55.0
    assert env.state[9] == 1e308


def test_randomisation_draws_in_range_with_the_right_mean():
    """Each key a half-width f of a uniform draw: mass·(1 + f·u), u ~ U(−1, 1),
    mean the nominal mass, standard error f·m/√(3n); positions p0 + f·u."""
    n = 10_000
    f_mass, f_pos = 0.3, 0.4
    envs = safb._safb.VecQuadrotor(hover_scenario(), n, randomize={"mass": f_mass, "position": f_pos})
    envs.reset(list(range(n)))
    m = safb.Params().mass
    masses = np.array([envs.plant_params(i).mass for i in range(n)])
    assert masses.min() >= m * (1 - f_mass) and masses.max() <= m * (1 + f_mass)
    assert abs(masses.mean() - m) < 4 * f_mass * m / np.sqrt(3 * n)
    assert masses.std() == pytest.approx(f_mass * m / np.sqrt(3), rel=0.05)
    p = envs.states()[:, [8, 10, 6]] - np.array([0.0, 0.0, 1.0])
    assert np.all(np.abs(p) <= f_pos)
    assert np.all(np.abs(p.mean(axis=0)) < 4 * f_pos / np.sqrt(3 * n))
    assert p.std(axis=0) == pytest.approx(np.full(3, f_pos / np.sqrt(3)), rel=0.05)
