"""The tracking law and the scenario sections beyond the paper's, from
Python: files, validation, results with named estimates and the
reference, the `Tracking` controller tick by tick, and the CLI."""

import copy
import pickle
import subprocess
import sys

import numpy as np
import pytest

import safb
from safb.reference import Circle, Figure8, Lissajous, Samples, Setpoint, Waypoints

CONTRACT = """
duration = 3.0
[initial_state]
position = [0.0, 0.0, 1.0]
[controller]
law = "tracking"
[reference]
kind = "figure8"
amplitude = 1.0
omega = 0.7071
altitude = 1.0
[plant]
mass = 0.845
thrust_to_weight = 2.0
motor_time_constant = 0.0
[disturbance]
force = [0.3, 0.0, 0.0]
torque = [0.005, 0.0, 0.0]
[noise]
angle = 0.0087
rate = 0.05
position = 0.01
velocity = 0.05
seed = 5
"""

TRACKING_NAMES = tuple(f"phi{i}" for i in range(1, 11)) + ("d_phi", "d_theta", "d_psi")


@pytest.fixture
def contract() -> safb.Scenario:
    return safb.Scenario.from_toml(CONTRACT)


def test_contract_file_loads(contract, tmp_path):
    s = contract
    assert s.controller == "tracking"
    assert s.reference == Figure8(amplitude=1.0, omega=0.7071, altitude=1.0)
    assert s.plant["mass"] == 0.845 and s.plant["thrust_to_weight"] == 2.0 and s.plant["inertia_x"] is None
    assert s.disturbance["force"] == [0.3, 0.0, 0.0] and s.disturbance["torque"] == [0.005, 0.0, 0.0]
    assert s.noise == {"angle": 0.0087, "rate": 0.05, "position": 0.01, "velocity": 0.05, "seed": 5}
    assert s.plant_params.mass == 0.845
    assert s.plant_params.max_rotor_speed == pytest.approx(safb.Params().with_thrust_to_weight(2.0).max_rotor_speed)
    (tmp_path / "c.toml").write_text(CONTRACT)
    assert safb.Scenario.load(tmp_path / "c.toml") == s
    assert safb.Scenario.from_toml(s.to_toml()) == s
    assert safb.Scenario.from_json(s.to_json()) == s


def test_contract_simulates_and_writes_named_csv(contract, tmp_path):
    r = safb.simulate(contract)
    n = contract.steps + 1
    assert r.estimates.shape == (n, 13) and r.estimate_names == TRACKING_NAMES
    assert r.reference.shape == (n, 3)
    # The reference is the unshaped figure-8 at t_k.
    w = 0.7071
    np.testing.assert_allclose(r.reference[:, 0], np.sin(w * r.t), atol=1e-12)
    np.testing.assert_allclose(r.reference[:, 1], 0.5 * np.sin(2 * w * r.t), atol=1e-12)
    np.testing.assert_array_equal(r.reference[:, 2], 1.0)
    assert np.all(np.isfinite(r.x))
    text = r.to_csv()
    header = text.splitlines()[0].split(",")
    state = [f"x{i}" for i in range(1, 13)]
    inputs = [f"U{i}" for i in range(1, 5)]
    assert header == ["t", *state, *inputs, "ref_x", "ref_y", "ref_z", *TRACKING_NAMES]
    data = np.loadtxt(text.splitlines()[1:], delimiter=",")
    np.testing.assert_array_equal(data, np.column_stack([r.t, r.x, r.u, r.reference, r.estimates]))
    r.to_csv(tmp_path / "run.csv")
    assert (tmp_path / "run.csv").read_text() == text


def test_paper_law_results_have_no_reference(fig2):
    r = safb.simulate(fig2.replace(duration=0.1))
    assert r.reference is None and r.estimate_names == TRACKING_NAMES[:10]
    assert "ref_x" not in r.to_csv().splitlines()[0]


def test_unknown_keys_are_refused_by_dotted_path():
    with pytest.raises(ValueError, match=r"unknown key `reference\.amplitud` \(expected one of: .*amplitude"):
        safb.Scenario.from_toml('[reference]\nkind = "figure8"\namplitud = 1.0\n')
    with pytest.raises(ValueError, match=r"`noise\.sed`"):
        safb.Scenario.from_toml("[noise]\nsed = 1\n")
    with pytest.raises(ValueError, match=r"`controller\.tracking\.roll\.cc`"):
        safb.Scenario.from_toml("[controller.tracking.roll]\ncc = 1.0\n")
    with pytest.raises(ValueError, match=r"`plant\.weight`"):
        safb.Scenario.from_json('{"plant": {"weight": 1.0}}')
    with pytest.raises(ValueError, match=r"reference\.kind.*spiral"):
        safb.Scenario.from_toml('[reference]\nkind = "spiral"\n')
    with pytest.raises(TypeError, match=r"`plant\.mas`"):
        safb.Scenario(plant={"mas": 1.0})
    with pytest.raises(TypeError, match=r"disturbance.*`sigma`"):
        safb.Scenario(disturbance={"gust": {"sigma": 1.0}})
    with pytest.raises(TypeError, match=r"`reference\.radiu`"):
        safb.Scenario(reference={"kind": "circle", "radiu": 1.0})
    with pytest.raises(TypeError, match=r"`tilt_maxx`"):
        safb.TrackingGains(tilt_maxx=0.5)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"plant": {"thrust_to_weight": 1.0}}, "plant.thrust_to_weight"),
        ({"plant": {"thrust_to_weight": 0.5}}, "plant.thrust_to_weight"),
        ({"plant": {"mass": -1.0}}, "plant.mass"),
        ({"plant": {"motor_time_constant": -0.1}}, "motor_time_constant"),
        ({"disturbance": {"force": [float("nan"), 0.0, 0.0]}}, r"disturbance\.force\[0\]"),
        ({"disturbance": {"torque": [0.0, float("inf"), 0.0]}}, r"disturbance\.torque\[1\]"),
        ({"noise": {"angle": -0.1}}, "noise.angle"),
        ({"controller": "px4"}, "controller"),
        ({"tracking_gains": {"roll": {"c1": -1.0}}}, r"roll\.c1"),
        ({"tracking_gains": {"tilt_max": 2.0}}, "tilt_max"),
        ({"controller": "tracking", "reference": Circle(radius=1.0).to_dict() | {"radius": -1.0}}, "radius"),
        ({"reference": {"kind": "circle", "radius": -1.0}}, "radius"),  # checked under the paper law too
    ],
)
def test_bad_sections_name_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        safb.Scenario(**kwargs)


def test_bad_types_are_type_errors():
    with pytest.raises(TypeError, match="plant must be a dict"):
        safb.Scenario(plant=2.0)
    with pytest.raises(TypeError, match="controller"):
        safb.Scenario(controller=1)
    with pytest.raises(TypeError, match="tracking_gains"):
        safb.Scenario(tracking_gains=[1.0])
    with pytest.raises(TypeError, match="reference"):
        safb.Scenario(reference=3.0)
    with pytest.raises(TypeError, match="in `noise`"):
        safb.Scenario(noise={"seed": "five"})


def test_files_refuse_bad_values_by_name():
    with pytest.raises(ValueError, match=r"`disturbance\.force\[0\]` is NaN"):
        safb.Scenario.from_toml("[disturbance]\nforce = [nan, 0.0, 0.0]\n")
    with pytest.raises(ValueError, match="plant.thrust_to_weight"):
        safb.Scenario.from_toml("[plant]\nthrust_to_weight = 1.0\n")
    with pytest.raises(ValueError, match="radius"):  # the paper law flies, the reference is still checked
        safb.Scenario.from_toml('[reference]\nkind = "circle"\nradius = -1.0\n')


def test_samples_are_validated():
    t = np.array([0.0, 1.0, 2.0])
    p = np.zeros((3, 3))
    with pytest.raises(ValueError, match=r"reference\.samples\.time.*strictly increasing"):
        Samples(t=[0.0, 1.0, 0.5], position=p)
    with pytest.raises(ValueError, match=r"Samples\.position must have shape \(3, 3\)"):
        Samples(t=t, position=np.zeros((2, 3)))
    with pytest.raises(ValueError, match=r"Samples\.velocity"):
        Samples(t=t, position=p, velocity=np.zeros((3, 2)))
    with pytest.raises(ValueError, match=r"Samples\.yaw"):
        Samples(t=t, position=p, yaw=np.zeros(4))
    with pytest.raises(ValueError, match=r"reference\.samples\[1\]\.position\[2\] is NaN"):
        Samples(t=t, position=[[0, 0, 0], [0, 0, np.nan], [0, 0, 0]])
    with pytest.raises(ValueError, match="samples"):
        Samples(t=[0.0], position=np.zeros((1, 3)))  # at least two
    s = Samples(t=t, position=np.column_stack([t, 0 * t, 1 + 0 * t]))
    assert s.velocity.shape == (3, 3) and s.yaw.shape == (3,)


def test_references_fill_the_cores_defaults_and_round_trip():
    c = Circle()
    assert c.radius is not None and c.centre is not None  # from the core
    assert c == Circle(centre=c.centre, radius=c.radius, omega=c.omega, yaw=c.yaw)
    assert Circle(radius=2.0) != c
    refs = [
        Setpoint(position=[1.0, 2.0, 3.0], yaw=0.3),
        Setpoint(),
        Waypoints(points=[(0.0, [0, 0, 1]), (2.0, [1, 0, 1], 0.5)]),
        Circle(centre=[0, 0, 2], radius=0.5, omega=1.0),
        Figure8(amplitude=2.0),
        Lissajous(amplitude=[1.0, 1.0], omega=[1.0, 2.0]),
        Samples(t=[0.0, 1.0], position=[[0, 0, 0], [0, 0, 1]]),
    ]
    for ref in refs:
        s = safb.Scenario(controller="tracking", reference=ref, duration=0.05)
        assert s.reference == ref
        assert safb.Scenario.from_toml(s.to_toml()) == s
        assert pickle.loads(pickle.dumps(s)) == s
        assert eval(repr(s), vars(safb) | {"np": np}) == s  # noqa: S307 - the repr is the constructor call
        assert safb.reference.from_dict(ref.to_dict()) == ref
        assert np.all(np.isfinite(safb.simulate(s).x))
    with pytest.raises(ValueError, match="strictly increasing"):
        Waypoints(points=[(1.0, [0, 0, 1]), (0.5, [0, 0, 1])])


def test_scenario_replace_and_equality_cover_the_new_fields(contract):
    s = contract.replace(noise={"seed": 6})
    assert s != contract and s.noise["seed"] == 6 and s.noise["angle"] == 0.0  # a section is replaced whole
    assert contract.replace(noise=contract.noise) == contract
    assert contract.replace(controller="paper").controller == "paper"
    assert contract.replace(plant=None).plant_params == contract.params
    g = safb.TrackingGains(roll={"c1": 12.0})
    assert g.roll["c1"] == 12.0 and g.roll["c2"] == safb.TrackingGains().roll["c2"]
    assert contract.replace(tracking_gains=g).tracking_gains == g
    assert contract.replace(tracking_gains={"roll": {"c1": 12.0}}) == contract.replace(tracking_gains=g)
    assert pickle.loads(pickle.dumps(g)) == g and eval(repr(g), vars(safb)) == g  # noqa: S307
    assert g.replace(tilt_max=0.4).tilt_max == 0.4 and g.replace(tilt_max=0.4).roll["c1"] == 12.0
    assert pickle.loads(pickle.dumps(contract)) == contract
    assert eval(repr(contract), vars(safb)) == contract  # noqa: S307
    with pytest.raises(TypeError, match="no field"):
        contract.replace(nois={})


def tick_by_tick(s: safb.Scenario, steps: int):
    """The closed loop of MODEL.md §4.1 from the public pieces: Tracking,
    the plant's rotor map (`Quadrotor.actuate`) and its RK4 step."""
    quad = safb.Quadrotor(s.plant_params)
    ctrl = safb.Tracking(
        params=s.params,
        gains=s.tracking_gains,
        reference=s.reference,
        dt=s.dt,
        initial_position=s.initial_state.position,
    )
    x, omega_r = s.initial_state.to_paper(), 0.0
    rows = []
    for k in range(steps):
        t = k * s.dt
        estimates = ctrl.estimates
        cmd = ctrl.command(t, x, omega_r=omega_r)
        act = quad.actuate(cmd.input)
        ctrl.adapt(cmd, act.input, saturation=act)
        rows.append((x, act.input, estimates, ctrl.reference_position(t), act.saturated))
        x = quad.step(x, act.input, omega_r=act.omega_r, dt=s.dt)
        omega_r = act.omega_r
    return rows, x, ctrl


def test_tracking_from_python_is_the_cores_closed_loop_bit_for_bit():
    s = safb.Scenario(
        controller="tracking",
        reference=Circle(centre=[0, 0, 1], radius=1.0, omega=1.5),
        plant={"mass": 0.8, "thrust_to_weight": 1.6},  # heavier, and the rotors clip
        tracking_gains={"roll": {"c1": 14.0}},
        duration=1.5,
    )
    r = safb.simulate(s)
    rows, x_final, ctrl = tick_by_tick(s, s.steps)
    assert any(sat for *_, sat in rows), "the test should exercise saturation"
    for k, (x, u, est, ref, sat) in enumerate(rows):
        np.testing.assert_array_equal(r.x[k], x, err_msg=f"x at tick {k}")
        np.testing.assert_array_equal(r.u[k], u, err_msg=f"u at tick {k}")
        np.testing.assert_array_equal(r.estimates[k], est, err_msg=f"estimates at tick {k}")
        np.testing.assert_array_equal(r.reference[k], ref)
        assert r.saturated[k] == sat
    np.testing.assert_array_equal(r.x[-1], x_final)
    np.testing.assert_array_equal(r.estimates[-1], ctrl.estimates)


def test_tracking_controller_api():
    ctrl = safb.Tracking(reference=Setpoint(position=[0, 0, 1]))
    assert ctrl.estimate_names == TRACKING_NAMES
    est = ctrl.estimates
    assert est.shape == (13,) and est.dtype == np.float64
    np.testing.assert_array_equal(est[:10], safb.Quadrotor().true_estimates())
    np.testing.assert_array_equal(est[10:], 0.0)
    lo, hi = ctrl.bounds
    assert lo.shape == hi.shape == (13,) and np.all(lo <= est) and np.all(est <= hi)
    assert ctrl.dead_zones.shape == (4,) and np.all(ctrl.dead_zones > 0)
    x = np.zeros(12)
    u = ctrl.update(0.0, x)
    assert u.shape == (4,) and u[0] > 0  # climbing to 1 m
    d = ctrl.diagnostics
    assert len(d["tracking_error"]) == 6 and np.all(np.isfinite(d["sliding_surface"]))
    assert len(d["channels"]) == 4 and {"frozen", "on_bound", "in_dead_zone"} <= set(d["channels"][0])
    assert isinstance(d["tilt_limited"], bool) and isinstance(d["frozen"], bool)
    v = ctrl.lyapunov(x, truth=safb.Params())
    assert v.shape == (4,) and v[3] == 0.0  # the shaped set-point starts where the vehicle is
    x_low = x.copy()
    x_low[6] = -0.5
    assert ctrl.lyapunov(x_low, truth=safb.Params())[3] > 0
    np.testing.assert_array_equal(
        ctrl.lyapunov(x, truth=np.concatenate([safb.Quadrotor().true_estimates(), [0, 0, 0]])), v
    )
    np.testing.assert_array_equal(ctrl.reference_position(5.0), [0, 0, 1])
    c2 = copy.deepcopy(ctrl)
    np.testing.assert_array_equal(c2.update(0.001, x), ctrl.update(0.001, x))
    np.testing.assert_array_equal(c2.estimates, ctrl.estimates)
    with pytest.raises(TypeError, match="pickle"):
        pickle.dumps(ctrl)
    ctrl.estimates = lo - 1.0  # clamped into the bounds
    np.testing.assert_array_equal(ctrl.estimates, lo)
    assert "Tracking(params=Params(" in repr(ctrl) and "reference.Setpoint(" in repr(ctrl)
    assert "TrackingCommand(input=[" in repr(ctrl.command(0.002, x))


def test_tracking_bad_inputs():
    with pytest.raises(ValueError, match="dt"):
        safb.Tracking(dt=0.0)
    with pytest.raises(ValueError, match="estimates"):
        safb.Tracking().estimates = np.ones(10)
    ctrl = safb.Tracking()
    with pytest.raises(ValueError, match="x1"):
        ctrl.command(0.0, np.full(12, np.nan))
    with pytest.raises(ValueError, match="t is NaN"):
        ctrl.command(float("nan"), np.zeros(12))
    cmd = ctrl.command(0.0, np.zeros(12))
    with pytest.raises(ValueError, match="applied"):
        ctrl.adapt(cmd, [np.nan, 0, 0, 0])
    with pytest.raises(TypeError, match="no channel"):
        ctrl.adapt(cmd, saturation={"thrustt": True})
    ctrl.adapt(cmd, saturation={"thrust": True, "roll": False})
    with pytest.raises(ValueError, match="truth"):
        ctrl.lyapunov(np.zeros(12), truth=np.ones(10))


def test_hover_with_a_heavier_plant_holds_one_metre():
    s = safb.Scenario(
        controller="tracking",
        initial_state=safb.State(position=[0.0, 0.0, 1.0]),
        reference=Setpoint(position=[0.0, 0.0, 1.0]),
        plant={"mass": 1.3 * safb.Params().mass, "thrust_to_weight": 2.0},
        duration=20.0,
    )
    final = safb.simulate(s, every=1000).final_state
    assert abs(final.position[2] - 1.0) < 1e-3
    assert np.all(np.abs(final.position[:2]) < 1e-3)


def test_the_paper_law_sags_as_model_4_says():
    """MODEL.md §4: with wrong estimates the paper's altitude channel settles
    at e = φ̂9 − φ9·φ̂10/φ10. The plant 30 % heavier than the law believes
    (φ10 = 1/(1.3 m), φ̂10 = 1/m): with the adaptation off it sags by
    0.3 g = 2.94 m; with the paper's γ = 0.01 the estimates move only while
    the vehicle does (φ̂9' = −γ9 ż: φ̂9 ends at g − γ9·Δz, to O(dt)) and it
    settles where the formula puts it for the estimates it ends with."""
    m, g = safb.Params().mass, safb.Params().gravity
    for gamma in (0.0, 0.01):
        s = safb.Scenario(
            controller="paper",
            gains=safb.Gains(c=[0, 2, 0, 2, 0, 2, 0, 2], gamma=[gamma] * 10),
            initial_state=safb.State(position=[0.0, 0.0, 1.0]),
            setpoint=safb.Setpoint(altitude=1.0),
            plant={"mass": 1.3 * m, "thrust_to_weight": 2.0},
            duration=30.0,
        )
        r = safb.simulate(s, every=100)
        z, phi9_hat, phi10_hat = r.x[-1, 6], r.estimates[-1, 8], r.estimates[-1, 9]
        assert phi9_hat == pytest.approx(g - gamma * (z - 1.0), abs=1e-4)
        sag = phi9_hat - g * phi10_hat * (1.3 * m)
        assert z - 1.0 == pytest.approx(sag, abs=1e-3), gamma
        if gamma == 0.0:
            assert sag == pytest.approx(-0.3 * g, rel=1e-12)
        assert abs(r.x[-1, 7]) < 1e-3


def test_seeded_noise_is_reproducible(contract):
    a = safb.simulate(contract, every=10)
    b = safb.simulate(contract, every=10)
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.estimates, b.estimates)
    c = safb.simulate(contract.replace(noise=contract.noise | {"seed": 6}), every=10)
    assert not np.array_equal(a.x, c.x)


def test_batches_of_the_tracking_law(contract):
    runs = [contract, contract.replace(noise=contract.noise | {"seed": 7})]
    b = safb.simulate_batch(runs, every=100)
    assert b.estimates.shape == (2, len(b.t), 13) and b.reference.shape == (2, len(b.t), 3)
    assert b.estimate_names == TRACKING_NAMES
    for i, s in enumerate(runs):
        one = safb.simulate(s, every=100)
        np.testing.assert_array_equal(b[i].x, one.x)
        np.testing.assert_array_equal(b[i].reference, one.reference)
        assert b[i].estimate_names == TRACKING_NAMES
    b2 = pickle.loads(pickle.dumps(b))
    np.testing.assert_array_equal(b2.reference, b.reference)
    assert "reference: (2," in repr(b)
    r2 = pickle.loads(pickle.dumps(b[0]))
    assert r2.estimate_names == TRACKING_NAMES and r2.to_csv() == b[0].to_csv()
    with pytest.raises(ValueError, match="one law"):
        safb.simulate_batch([contract, contract.replace(controller="paper")])


def test_rotor_speeds_and_saturation():
    quad = safb.Quadrotor(safb.Params().with_thrust_to_weight(2.0))
    u = np.array([6.5, 0.1, -0.05, 0.001])
    np.testing.assert_allclose(quad.rotor_speeds(u) ** 2, quad.rotor_speeds_squared(u), rtol=1e-12)
    assert quad.rotor_speeds(np.tile(u, (5, 1))).shape == (5, 4)
    big = quad.actuate([6.5, 4.0, 0.0, 0.0])  # rotor 4 above its limit, rotor 2 below 0
    assert big.saturated and big.saturation == {"thrust": True, "roll": True, "pitch": False, "yaw": True}
    assert quad.actuate(u).saturation == {"thrust": False, "roll": False, "pitch": False, "yaw": False}
    assert np.all(quad.rotor_speeds([100.0, 0, 0, 0]) == quad.params.max_rotor_speed)


def test_cli_simulates_the_contract(tmp_path):
    pytest.importorskip("matplotlib")
    (tmp_path / "c.toml").write_text(CONTRACT)
    cmd = [sys.executable, "-m", "safb", "simulate", "c.toml", "--csv", "run.csv", "--plot", "run.png"]
    proc = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stderr
    assert "law: tracking" in proc.stdout and "position error to the reference" in proc.stdout
    header = (tmp_path / "run.csv").read_text().splitlines()[0]
    assert header.endswith(
        ",U4,ref_x,ref_y,ref_z,phi1,phi2,phi3,phi4,phi5,phi6,phi7,phi8,phi9,phi10,d_phi,d_theta,d_psi"
    )
    assert (tmp_path / "run.png").stat().st_size > 10_000


def test_argument_types_are_named():
    with pytest.raises(TypeError, match="params must be a safb.Params, got float"):
        safb.Scenario(params=1.0)
    with pytest.raises(TypeError, match="setpoint must be a safb.Setpoint"):
        safb.Scenario(setpoint=Setpoint())  # a position reference is not the paper law's set-point
    assert safb.Scenario(noise={"angle": 0.01, "seed": np.int64(3)}).noise["seed"] == 3


def test_sections_read_numpy_values_as_python_ones():
    listed = safb.Scenario(disturbance={"force": [0.5, 0.0, 1.0]}, plant={"mass": 0.7}, noise={"seed": 3})
    given = safb.Scenario(
        disturbance={"force": np.array([0.5, 0, 1.0])},
        plant={"mass": np.float32(0.7)},
        noise={"seed": np.int64(3)},
    )
    assert given.disturbance == listed.disturbance and given.noise == listed.noise
    assert given.plant["mass"] == float(np.float32(0.7))
    assert safb.Scenario(disturbance={"torque": (np.int64(1), 0, 0)}).disturbance["torque"] == [1.0, 0.0, 0.0]
    with pytest.raises(ValueError, match=r"disturbance\.force\[2\] is NaN"):
        safb.Scenario(disturbance={"force": np.array([0.0, 0.0, np.nan])})
    with pytest.raises(TypeError, match="float32"):
        safb.Scenario(disturbance={"force": np.zeros(3, dtype=np.float32)})
    with pytest.raises(ValueError, match=r"noise\.seed is 1180591620717411303424: it does not fit in 64 bits"):
        safb.Scenario(noise={"seed": 2**70})
