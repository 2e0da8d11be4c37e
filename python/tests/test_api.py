"""Shapes, dtypes, row semantics, pickling, repr, and batch = M single runs."""

import copy
import math
import pickle

import numpy as np
import pytest

import safb

PROTOCOLS = range(2, pickle.HIGHEST_PROTOCOL + 1)


def test_import_surface():
    for name in safb.__all__:
        assert hasattr(safb, name), name
    assert isinstance(safb.__version__, str)
    assert issubclass(safb.SafbError, ValueError)


def test_params_defaults_are_the_paper_table():
    p = safb.Params()
    assert p == safb.Params.paper()
    assert (p.mass, p.inertia_z, p.max_rotor_speed) == (0.65, 1.3e-3, None)
    assert safb.Params.os4().inertia_z == 1.3e-2
    # MODEL.md §2: four rotors carry mg at Ω² = mg/(4b) (225.7 rad/s); thrust-to-weight 2
    # doubles the thrust, so Ωmax = √2·Ω_hover.
    hover = math.sqrt(p.mass * p.gravity / (4.0 * p.thrust_factor))
    assert p.hover_rotor_speed == pytest.approx(hover, rel=1e-12) and round(hover, 1) == 225.7
    assert p.with_thrust_to_weight(2.0).max_rotor_speed == pytest.approx(math.sqrt(2.0) * hover, rel=1e-12)
    assert p.replace(mass=0.8).mass == 0.8 and p.mass == 0.65
    assert safb.Params(**p.to_dict()) == p


def test_gains_presets():
    roll = safb.Gains.paper_roll()
    assert roll.c.dtype == np.float64 and roll.c.shape == (8,) and roll.gamma.shape == (10,)
    assert list(roll.c) == [0, 2, 0, 0.01, 0, 0.01, 0, 0.01]
    assert list(safb.Gains.paper_pitch_yaw().c) == [0, 2, 0, 2, 0, 2, 0, 0.01]
    assert safb.Gains() == safb.Gains.paper_pitch_yaw()
    assert np.all(roll.gamma == 0.01)


def test_state_paper_order():
    x = np.arange(1.0, 13.0)
    s = safb.State.from_paper(x)
    np.testing.assert_array_equal(s.to_paper(), x)
    np.testing.assert_array_equal(np.asarray(s), x)
    np.testing.assert_array_equal(s.attitude, [1, 3, 5])  # φ θ ψ = x1 x3 x5
    np.testing.assert_array_equal(s.rates, [2, 4, 6])
    np.testing.assert_array_equal(s.position, [9, 11, 7])  # x y z = x9 x11 x7
    np.testing.assert_array_equal(s.velocity, [10, 12, 8])
    named = safb.State(attitude=[1, 3, 5], rates=[2, 4, 6], position=[9, 11, 7], velocity=[10, 12, 8])
    assert named == s
    assert safb.State() == safb.State.zeros()


def test_nine_paper_figures():
    figs = safb.paper_figures()
    assert [f.figure for f in figs] == list(range(2, 11))
    assert [f.channel for f in figs] == ["roll"] * 3 + ["pitch"] * 3 + ["yaw"] * 3
    assert [f.initial_angle for f in figs] == [0.1, 0.2, 0.3] * 3
    for f in figs:
        s = f.scenario()
        assert s == safb.Scenario.paper(f.figure)
        x0 = s.initial_state.to_paper()
        assert x0[f.state_index] == f.initial_angle
        assert np.count_nonzero(x0) == 1
        assert (s.duration, s.dt, s.steps) == (10.0, 1e-3, 10_000)


def test_simulate_shapes_and_dtypes(fig2):
    r = safb.simulate(fig2)
    n = fig2.steps
    assert len(r) == n + 1
    for name, shape in [
        ("t", (n + 1,)),
        ("x", (n + 1, 12)),
        ("u", (n + 1, 4)),
        ("estimates", (n + 1, 10)),
        ("omega_r", (n + 1,)),
    ]:
        a = getattr(r, name)
        assert isinstance(a, np.ndarray) and a.dtype == np.float64 and a.shape == shape, name
    assert r.saturated.dtype == np.bool_ and r.saturated.shape == (n + 1,)
    assert r.k.dtype == np.int64
    np.testing.assert_array_equal(r.k, np.arange(n + 1))
    np.testing.assert_array_equal(r.t, np.arange(n + 1) * fig2.dt)
    np.testing.assert_array_equal(r.x[0], fig2.initial_state.to_paper())
    np.testing.assert_array_equal(r.estimates[0], safb.Quadrotor(fig2.params).true_estimates())
    assert r.final_state == safb.State.from_paper(r.x[-1])
    assert safb.PaperFigure(2).residual_percent(r.final_state) < 1.0  # the paper's claim


def test_row_semantics_equal_a_users_own_loop(fig2):
    """Row k of simulate is x_k, the applied Ū_k and the φ̂_k it was computed
    with (MODEL.md §4.1); the last row is what the law computes at x_N.
    Rebuilt here from the public pieces, bit for bit."""
    r = safb.simulate(fig2.replace(duration=0.5))
    quad = safb.Quadrotor(fig2.params)
    ctrl = safb.AdaptiveBackstepping(gains=fig2.gains, params=fig2.params, dt=fig2.dt)
    x, omega_r = fig2.initial_state.to_paper(), 0.0
    for k in range(len(r)):
        np.testing.assert_array_equal(r.x[k], x)
        np.testing.assert_array_equal(r.estimates[k], ctrl.estimates)
        assert r.omega_r[k] == omega_r
        cmd = ctrl.command(x, omega_r=omega_r)
        applied = quad.actuate(cmd.input)
        np.testing.assert_array_equal(r.u[k], applied.input)
        if k == len(r) - 1:
            break
        ctrl.adapt(cmd, applied.input)
        x = quad.step(x, applied.input, omega_r=applied.omega_r, dt=fig2.dt)
        omega_r = applied.omega_r


def test_update_is_command_then_adapt(x_roll):
    a = safb.AdaptiveBackstepping(gains=safb.Gains.paper_roll())
    b = copy.deepcopy(a)
    u = a.update(x_roll, omega_r=3.0)
    cmd = b.command(x_roll, omega_r=3.0)
    b.adapt(cmd)
    np.testing.assert_array_equal(u, cmd.input)
    np.testing.assert_array_equal(a.estimates, b.estimates)
    assert u.dtype == np.float64 and u.shape == (4,)
    # named fields and the 12-vector give the same command
    c = safb.AdaptiveBackstepping(gains=safb.Gains.paper_roll())
    np.testing.assert_array_equal(c.update(safb.State(attitude=[0.1, 0, 0])), u)
    # lists are accepted too
    d = safb.AdaptiveBackstepping(gains=safb.Gains.paper_roll())
    np.testing.assert_array_equal(d.update(list(x_roll), omega_r=3.0), u)


def test_controller_estimates_lyapunov_and_setpoint(x_roll):
    quad = safb.Quadrotor()
    ctrl = safb.AdaptiveBackstepping()
    truth = quad.true_estimates()
    np.testing.assert_array_equal(ctrl.estimates, truth)
    v = ctrl.lyapunov(x_roll, truth=quad)
    assert v.shape == (4,)
    assert v[0] == pytest.approx(0.5 * 0.1**2)  # ½e², estimates exact
    np.testing.assert_array_equal(ctrl.lyapunov(x_roll, truth=truth), v)
    ctrl.estimates = truth * 1.1
    np.testing.assert_allclose(ctrl.estimates, truth * 1.1)
    assert ctrl.lyapunov(x_roll, truth=safb.Params()).sum() > v.sum()
    ctrl.setpoint = safb.Setpoint(altitude=1.0)
    assert ctrl.setpoint.altitude == 1.0
    assert ctrl.dt == 1e-3 and ctrl.gains == safb.Gains()


def test_lyapunov_does_not_increase_along_a_run(fig2):
    """V̇ = −c q̇² ≤ 0 along the paper's loop (up to the hold's O(dt²))."""
    r = safb.simulate(fig2.replace(duration=2.0))
    ctrl = safb.AdaptiveBackstepping(gains=fig2.gains, dt=fig2.dt)
    v = []
    for k in range(len(r)):
        ctrl.estimates = r.estimates[k]
        v.append(ctrl.lyapunov(r.x[k], truth=safb.Params())[0])
    dv = np.diff(v)
    assert dv.max() <= 1e-9 * v[0]
    assert v[-1] < 0.5 * v[0]


def test_plant(x_roll):
    quad = safb.Quadrotor()
    p = quad.params
    hover = np.array([p.mass * p.gravity, 0, 0, 0])
    dx = quad.derivative(np.zeros(12), hover)
    assert dx.shape == (12,) and np.abs(dx).max() < 1e-12
    assert np.abs(quad.step(np.zeros(12), hover)).max() < 1e-12
    w = quad.rotor_speeds_squared(hover)
    np.testing.assert_allclose(w, p.hover_rotor_speed**2)
    u, omega_r = quad.rotor_output(w)
    np.testing.assert_allclose(u, hover, atol=1e-12)
    assert omega_r == pytest.approx(0.0, abs=1e-9)
    limited = safb.Quadrotor(p.with_thrust_to_weight(2.0))
    clipped, sat = limited.clip_speeds_squared(np.array([-1.0, 1e9, 1.0, 2.0]))
    assert sat and clipped[0] == 0 and clipped[1] == pytest.approx(limited.params.max_rotor_speed**2)
    a = limited.actuate([100.0, 0, 0, 0])
    assert a.saturated and a.input[0] < 100.0
    assert set(quad.coefficients) == {"a1", "a2", "a3", "a4", "a5", "b1", "b2", "b3"}


def test_every_kth_tick(fig2):
    full = safb.simulate(fig2)
    for every in (1, 7, 10, 10_000, 20_000):
        r = safb.simulate(fig2, every=every)
        ks = np.arange(0, fig2.steps + 1, every)
        if ks[-1] != fig2.steps:
            ks = np.append(ks, fig2.steps)  # the final row is always recorded
        np.testing.assert_array_equal(r.k, ks)
        for name in ("t", "x", "u", "estimates", "omega_r", "saturated"):
            np.testing.assert_array_equal(getattr(r, name), getattr(full, name)[ks], err_msg=name)


def test_batch_equals_single_runs():
    base = safb.Scenario.paper(2)
    rng = np.random.default_rng(1)
    x0 = np.zeros((5, 12))
    x0[:, [0, 2, 4]] = rng.uniform(-0.3, 0.3, size=(5, 3))
    params = [safb.Params(mass=m) for m in (0.5, 0.6, 0.65, 0.7, 0.8)]
    for kwargs in ({"initial_states": x0}, {"params": params}, {"initial_states": x0, "params": params}):
        for threads in (None, 1, 2):
            b = safb.simulate_batch(base, every=10, threads=threads, **kwargs)
            assert len(b) == 5 and b.x.shape == (5, 1001, 12) and b.u.shape == (5, 1001, 4)
            assert b.estimates.shape == (5, 1001, 10) and b.t.shape == (1001,) and b.omega_r.shape == (5, 1001)
            for i in range(5):
                s = base
                if "initial_states" in kwargs:
                    s = s.replace(initial_state=x0[i])
                if "params" in kwargs:
                    s = s.replace(params=params[i])
                single = safb.simulate(s, every=10)
                for name in ("x", "u", "estimates", "omega_r", "saturated"):
                    np.testing.assert_array_equal(getattr(b, name)[i], getattr(single, name), err_msg=name)
                np.testing.assert_array_equal(b.t, single.t)
                np.testing.assert_array_equal(b[i].x, single.x)
    # a list of scenarios: the nine figures at once
    nine = safb.simulate_batch([f.scenario() for f in safb.paper_figures()])
    for i, f in enumerate(safb.paper_figures()):
        np.testing.assert_array_equal(nine.x[i], safb.simulate(f.scenario()).x)
    np.testing.assert_array_equal(nine[-1].x, nine.x[8])


@pytest.mark.parametrize("protocol", PROTOCOLS)
def test_pickle_round_trips(protocol, fig2, x_roll):
    ctrl = safb.AdaptiveBackstepping(gains=safb.Gains.paper_roll())
    for _ in range(3):
        ctrl.update(x_roll, omega_r=1.0)
    values = [
        safb.Params(mass=0.7, max_rotor_speed=300.0),
        safb.Gains.paper_roll(),
        safb.Setpoint(roll=0.1, altitude=2.0),
        safb.State.from_paper(np.arange(12.0)),
        fig2.replace(initial_estimates=np.ones(10)),
        safb.Quadrotor(safb.Params.os4()),
        safb.PaperFigure(7),
    ]
    for v in values:
        w = pickle.loads(pickle.dumps(v, protocol=protocol))
        assert type(w) is type(v) and repr(w) == repr(v)
    assert pickle.loads(pickle.dumps(fig2, protocol=protocol)) == fig2
    c2 = pickle.loads(pickle.dumps(ctrl, protocol=protocol))
    np.testing.assert_array_equal(c2.estimates, ctrl.estimates)
    assert (c2.gains, c2.setpoint, c2.dt) == (ctrl.gains, ctrl.setpoint, ctrl.dt)
    # An unpickled controller is the same controller: U and the adapted
    # estimates agree bit for bit (f64 adapts with plain sums: no hidden carry).
    np.testing.assert_array_equal(c2.update(x_roll, omega_r=1.0), ctrl.update(x_roll, omega_r=1.0))
    np.testing.assert_array_equal(c2.estimates, ctrl.estimates)
    c3 = copy.deepcopy(ctrl)  # a copy keeps everything
    np.testing.assert_array_equal(c3.update(x_roll, omega_r=1.0), ctrl.update(x_roll, omega_r=1.0))
    np.testing.assert_array_equal(c3.estimates, ctrl.estimates)
    r = safb.simulate(fig2, every=100)
    r2 = pickle.loads(pickle.dumps(r, protocol=protocol))
    for name in ("t", "k", "x", "u", "estimates", "omega_r", "saturated"):
        np.testing.assert_array_equal(getattr(r2, name), getattr(r, name))
        assert getattr(r2, name).dtype == getattr(r, name).dtype
    b = safb.simulate_batch(fig2, initial_states=np.zeros((2, 12)), every=1000)
    b2 = pickle.loads(pickle.dumps(b, protocol=protocol))
    np.testing.assert_array_equal(b2.x, b.x)
    assert repr(b2) == repr(b)


def test_reprs_show_what_they_hold(fig2):
    ns = vars(safb)
    for v in (
        safb.Params(mass=0.7),
        safb.Gains.paper_roll(),
        safb.Setpoint(yaw=0.3),
        safb.State(attitude=[0.1, 0, 0]),
        fig2,
    ):
        assert eval(repr(v), ns) == v, repr(v)  # noqa: S307 - the repr is the constructor call
    assert "mass=0.7" in repr(safb.Params(mass=0.7))
    r = safb.simulate(fig2)
    assert "rows=10001" in repr(r) and "(10001, 12)" in repr(r)
    assert "runs=2" in repr(safb.simulate_batch(fig2, initial_states=np.zeros((2, 12)), every=100))
    assert "AdaptiveBackstepping(gains=Gains(" in repr(safb.AdaptiveBackstepping())
    assert "Quadrotor(params=Params(" in repr(safb.Quadrotor())
    assert "figure=3" in repr(safb.PaperFigure(3))
    assert "saturated=False" in repr(safb.Quadrotor().actuate([6.0, 0, 0, 0]))
    assert "Command(input=[" in repr(safb.AdaptiveBackstepping().command(np.zeros(12)))


def test_to_csv_format(fig2, tmp_path):
    r = safb.simulate(fig2)
    text = r.to_csv()
    lines = text.splitlines()
    header = (
        ["t"] + [f"x{i}" for i in range(1, 13)] + [f"U{i}" for i in range(1, 5)] + [f"phi{i}" for i in range(1, 11)]
    )
    assert lines[0] == ",".join(header)
    assert len(lines) == fig2.steps + 2
    assert lines[1].startswith("0.0,0.1,0.0,")
    data = np.loadtxt(text.splitlines()[1:], delimiter=",")
    np.testing.assert_array_equal(data, np.column_stack([r.t, r.x, r.u, r.estimates]))  # lossless
    r.to_csv(tmp_path / "run.csv")
    assert (tmp_path / "run.csv").read_text() == text
