"""Bad input is a ValueError or TypeError that says what is wrong — never a
crash, a panic or a NaN."""

import numpy as np
import pytest

import safb


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"mass": -1.0}, "mass"),
        ({"mass": 0.0}, "mass"),
        ({"mass": float("nan")}, "mass"),
        ({"inertia_x": 0.0}, "inertia_x"),
        ({"inertia_y": -7.5e-3}, "inertia_y"),
        ({"inertia_z": float("inf")}, "inertia_z"),
        ({"rotor_inertia": -1e-6}, "rotor_inertia"),
        ({"thrust_factor": -1.0}, "thrust_factor"),
        ({"max_rotor_speed": 0.0}, "max_rotor_speed"),
        ({"gravity": 0.0}, "gravity"),
    ],
)
def test_bad_params(kwargs, field):
    with pytest.raises(ValueError, match=field):
        safb.Params(**kwargs)
    with pytest.raises(ValueError, match=field):
        safb.Params().replace(**kwargs)


def test_bad_params_types():
    with pytest.raises(TypeError):
        safb.Params(mass="heavy")
    with pytest.raises(TypeError, match="mas"):
        safb.Params().replace(mas=1.0)
    with pytest.raises(TypeError):
        safb.Params(0.65)  # keyword-only
    with pytest.raises(TypeError):
        safb.Params(weight=1.0)
    with pytest.raises(ValueError, match="ratio"):
        safb.Params().with_thrust_to_weight(-2.0)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"dt": 0.0}, "dt"),
        ({"dt": -1e-3}, "dt"),
        ({"dt": float("nan")}, "dt"),
        ({"duration": 0.0}, "duration"),
        ({"duration": -10.0}, "duration"),
        ({"duration": float("inf")}, "duration"),
        ({"initial_estimates": np.zeros(10)}, "phi1"),
        ({"initial_estimates": np.full(10, np.nan)}, "phi1"),
        ({"initial_state": np.full(12, np.nan)}, "x1"),
    ],
)
def test_bad_scenario(kwargs, field):
    with pytest.raises(ValueError, match=field):
        safb.Scenario(**kwargs)


def test_bad_gains_and_setpoints():
    with pytest.raises(ValueError, match="c1"):
        safb.Gains(c=[-1, 2, 0, 2, 0, 2, 0, 0.01])
    with pytest.raises(ValueError, match="gamma10"):
        safb.Gains(gamma=[0.01] * 9 + [np.nan])
    with pytest.raises(ValueError, match=r"shape \(8,\)"):
        safb.Gains(c=[1.0, 2.0])
    with pytest.raises(ValueError, match="setpoint.yaw"):
        safb.Setpoint(yaw=np.inf)
    with pytest.raises(ValueError, match="dt"):
        safb.AdaptiveBackstepping(dt=0.0)
    with pytest.raises(ValueError, match="phi4"):
        safb.AdaptiveBackstepping(estimates=[1, 0, 0, -1, 0, 0, 1, 0, 9.81, 1.5])
    with pytest.raises(TypeError, match="not both"):
        safb.AdaptiveBackstepping(estimates=np.ones(10), params=safb.Params())


@pytest.mark.parametrize(
    "x, exc, msg",
    [
        (np.zeros(11), ValueError, r"shape \(12,\), got \(11,\)"),
        (np.zeros((12, 1)), ValueError, r"shape \(12,\)"),
        (np.zeros((1, 12)), ValueError, r"shape \(12,\)"),
        (np.zeros(12, dtype=np.float32), TypeError, "float64.*float32"),
        (np.zeros(12, dtype=np.int64), TypeError, "float64.*int64"),
        (np.zeros(12, dtype=complex), TypeError, "float64"),
        ("twelve numbers", TypeError, "float64"),
        ({"phi": 0.1}, TypeError, "float64"),
        (None, TypeError, "float64"),
        ([0.0] * 13, ValueError, r"shape \(12,\), got \(13,\)"),
        (np.array([np.nan] + [0.0] * 11), ValueError, "x1"),
        (np.array([0.0] * 5 + [np.inf] + [0.0] * 6), ValueError, "x6"),
    ],
)
def test_bad_state_vectors(x, exc, msg):
    ctrl = safb.AdaptiveBackstepping()
    before = ctrl.estimates
    with pytest.raises(exc, match=msg):
        ctrl.update(x)
    np.testing.assert_array_equal(ctrl.estimates, before)  # nothing changed
    quad = safb.Quadrotor()
    with pytest.raises(exc, match=msg):
        quad.derivative(x, [6.4, 0, 0, 0])
    with pytest.raises(exc, match=msg):
        quad.step(x, [6.4, 0, 0, 0])


def test_bad_scalars_and_inputs():
    ctrl = safb.AdaptiveBackstepping()
    with pytest.raises(ValueError, match="omega_r"):
        ctrl.update(np.zeros(12), omega_r=float("nan"))
    with pytest.raises(ValueError, match="thrust axis"):
        ctrl.update(np.array([np.pi, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]))  # upside down
    quad = safb.Quadrotor()
    with pytest.raises(ValueError, match=r"u must have shape \(4,\)"):
        quad.derivative(np.zeros(12), [1.0, 2.0])
    with pytest.raises(ValueError, match=r"u\[1\]"):
        quad.actuate([6.0, np.nan, 0, 0])
    with pytest.raises(ValueError, match="dt"):
        quad.step(np.zeros(12), [6.0, 0, 0, 0], dt=-1.0)
    with pytest.raises(ValueError, match="negative"):
        quad.rotor_output([-1.0, 0, 0, 0])
    with pytest.raises(ValueError, match="estimates"):
        ctrl.estimates = np.ones(3)
    with pytest.raises(ValueError, match="truth"):
        ctrl.lyapunov(np.zeros(12), truth=np.full(10, np.nan))


def test_bad_simulate_arguments(fig2):
    with pytest.raises(ValueError, match="every"):
        safb.simulate(fig2, every=0)
    with pytest.raises(ValueError, match="every"):
        safb.simulate(fig2, every=-3)
    with pytest.raises(TypeError):
        safb.simulate(fig2, 10)  # keyword-only
    with pytest.raises(TypeError):
        safb.simulate("figure 2")
    with pytest.raises(ValueError, match="figures 2 to 10"):
        safb.Scenario.paper(11)
    with pytest.raises(ValueError, match="figures 2 to 10"):
        safb.PaperFigure(1)


def test_integers_beyond_64_bits_are_value_errors(fig2):
    # pyo3's own int conversion would raise OverflowError.
    huge = 2**64
    with pytest.raises(ValueError, match=r"every is 18446744073709551616 \(beyond 64 bits\)"):
        safb.simulate(fig2, every=huge)
    with pytest.raises(ValueError, match="every is -18446744073709551616"):
        safb.simulate_batch(fig2, every=-huge)
    with pytest.raises(ValueError, match="threads is 18446744073709551616"):
        safb.simulate_batch(fig2, threads=huge)
    with pytest.raises(ValueError, match="figures 2 to 10, not 18446744073709551616"):
        safb.Scenario.paper(huge)
    with pytest.raises(ValueError, match="figures 2 to 10"):
        safb.PaperFigure(-huge)
    with pytest.raises(TypeError):
        safb.simulate(fig2, every=2.0)
    with pytest.raises(TypeError):
        safb.Scenario.paper("2")
    # In range, the same as before.
    assert safb.simulate(fig2, every=2**62).t.shape == (2,)


def test_a_run_that_fails_midway_says_where():
    flipped = safb.Scenario(initial_state=safb.State(attitude=[3.0, 0, 0]))
    with pytest.raises(safb.SafbError, match=r"tick 0 .*thrust axis degenerate"):
        safb.simulate(flipped)
    with pytest.raises(safb.SafbError, match=r"run 1: .*thrust axis"):
        safb.simulate_batch([safb.Scenario(), flipped])


def test_bad_batch_arguments(fig2):
    with pytest.raises(ValueError, match="at least one"):
        safb.simulate_batch([])
    with pytest.raises(ValueError, match="disagree"):
        safb.simulate_batch(fig2, initial_states=np.zeros((3, 12)), params=[safb.Params()] * 2)
    with pytest.raises(ValueError, match="disagree"):
        safb.simulate_batch([fig2, fig2], initial_states=np.zeros((3, 12)))
    with pytest.raises(ValueError, match=r"\(M, 12\)"):
        safb.simulate_batch(fig2, initial_states=np.zeros((3, 11)))
    with pytest.raises(ValueError, match=r"\(M, 12\)"):
        safb.simulate_batch(fig2, initial_states=np.zeros(12))
    with pytest.raises(TypeError, match="float64"):
        safb.simulate_batch(fig2, initial_states=np.zeros((3, 12), dtype=np.float32))
    with pytest.raises(ValueError, match="x1"):
        safb.simulate_batch(fig2, initial_states=np.full((2, 12), np.nan))
    with pytest.raises(TypeError, match="Params"):
        safb.simulate_batch(fig2, params=[1.0, 2.0])
    with pytest.raises(TypeError, match="Scenario"):
        safb.simulate_batch([1, 2])
    with pytest.raises(ValueError, match="threads"):
        safb.simulate_batch(fig2, threads=0)
    with pytest.raises(ValueError, match="share dt"):
        safb.simulate_batch([fig2, fig2.replace(dt=2e-3)])
    with pytest.raises(ValueError, match="share dt"):
        safb.simulate_batch([fig2, fig2.replace(duration=5.0)])


def test_result_constructor_checks_shapes():
    r = safb.simulate(safb.Scenario(duration=0.01))
    fields = {n: getattr(r, n) for n in ("t", "k", "x", "u", "estimates", "omega_r", "saturated")}
    with pytest.raises(ValueError, match="x must have shape"):
        safb.SimulationResult(**{**fields, "x": fields["x"][:-1]})
    with pytest.raises(TypeError):
        safb.SimulationResult(**{**fields, "x": fields["x"].astype(np.float32)})
