"""Driving the tracking law from someone else's loop (issue 26): a set-point
each tick (safb's point or rotorpy's flat output), the measurement from an
autopilot's sensors, and the command's outputs for its inner loops."""

import numpy as np
import pytest

import safb


def hover_state(z=1.0):
    x = np.zeros(12)
    x[6] = z
    return x


def rotation(eta):
    """R = Rz(ψ) Ry(θ) Rx(φ), written out."""
    (sp, cp), (st, ct), (sy, cy) = ((np.sin(a), np.cos(a)) for a in eta)
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    ry = np.array([[ct, 0, st], [0, 1, 0], [-st, 0, ct]])
    rx = np.array([[1, 0, 0], [0, cp, -sp], [0, sp, cp]])
    return rz @ ry @ rx


def quaternion_matrix(q):
    """R of a unit quaternion (w, x, y, z), written out."""
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def test_reference_point_overrides_the_tick_and_is_scored():
    law = safb.Tracking()
    point = {"position": [0.5, -0.2, 1.5], "velocity": [0.1, 0.0, 0.0], "yaw": 0.3}
    cmd = law.command(0.0, hover_state(), reference=point)
    np.testing.assert_array_equal(law.reference_position(0.0), [0.5, -0.2, 1.5])
    assert cmd.collective_thrust > 0
    # The tick's tracking error is against the point: z − z_d = 1 − 1.5.
    law.adapt(cmd)
    assert law.diagnostics["tracking_error"][3] == pytest.approx(-0.5)
    assert law.diagnostics["tracking_error"][2] == pytest.approx(-0.3)  # ψ − ψ_d


def test_rotorpy_flat_output_is_the_same_point():
    a, b = safb.Tracking(), safb.Tracking()
    flat = {
        "x": np.array([0.5, -0.2, 1.5]),
        "x_dot": np.array([0.1, 0.2, 0.0]),
        "x_ddot": np.array([0.0, 0.1, 0.0]),
        "x_dddot": np.zeros(3),
        "x_ddddot": np.zeros(3),
        "yaw": 0.3,
        "yaw_dot": 0.05,
        "yaw_ddot": 0.0,
    }
    ours = {
        "position": flat["x"],
        "velocity": flat["x_dot"],
        "acceleration": flat["x_ddot"],
        "yaw": 0.3,
        "yaw_rate": 0.05,
    }
    # Each item counts: the same point less any one of them flies differently.
    partial = [{k: v for k, v in ours.items() if k != drop} for drop in ("velocity", "acceleration", "yaw_rate")]
    others = [safb.Tracking() for _ in partial]
    for k in range(20):
        ua = a.update(k * 1e-3, hover_state(), reference=flat)
        ub = b.update(k * 1e-3, hover_state(), reference=ours)
        np.testing.assert_array_equal(ua, ub)
        np.testing.assert_array_equal(a.reference_position(k * 1e-3), flat["x"])
        for law, point in zip(others, partial, strict=True):
            assert not np.array_equal(law.update(k * 1e-3, hover_state(), reference=point), ua) or k == 0
    np.testing.assert_array_equal(a.estimates, b.estimates)


def test_bad_reference_points_are_refused_by_name_and_change_nothing():
    law = safb.Tracking()
    law.update(0.0, hover_state(), reference={"position": [0.0, 0.0, 1.2]})
    twin = __import__("copy").deepcopy(law)
    with pytest.raises(ValueError, match=r"reference\.velocity\[1\] is NaN"):
        law.command(1e-3, hover_state(), reference={"position": [0, 0, 1], "velocity": [0, np.nan, 0]})
    with pytest.raises(ValueError, match=r"reference\.yaw is inf"):
        law.command(1e-3, hover_state(), reference={"position": [0, 0, 1], "yaw": np.inf})
    with pytest.raises(ValueError, match=r"reference\['x'\]\[0\] is NaN"):
        law.command(1e-3, hover_state(), reference={"x": [np.nan, 0, 1]})
    with pytest.raises(ValueError, match=r"reference\.position must have shape \(3,\)"):
        law.command(1e-3, hover_state(), reference={"position": [0, 1]})
    with pytest.raises(TypeError, match="no 'position'"):
        law.command(1e-3, hover_state(), reference={"velocity": [0, 0, 0]})
    with pytest.raises(TypeError, match='no field "speed"'):
        law.command(1e-3, hover_state(), reference={"position": [0, 0, 1], "speed": 1.0})
    with pytest.raises(TypeError, match="reference must be a mapping"):
        law.command(1e-3, hover_state(), reference=[0, 0, 1])
    bad_state = hover_state()
    bad_state[3] = np.nan
    with pytest.raises(safb.SafbError, match="x4"):
        law.command(1e-3, bad_state, reference={"position": [0, 0, 1]})
    cmd = law.command(1e-3, hover_state(), reference={"position": [0.0, 0.0, 1.2]})
    with pytest.raises(ValueError):
        law.adapt(cmd, [np.nan, 0, 0, 0])
    law.adapt(cmd)
    twin.update(1e-3, hover_state(), reference={"position": [0.0, 0.0, 1.2]})
    np.testing.assert_array_equal(law.estimates, twin.estimates)
    assert law.diagnostics == twin.diagnostics
    np.testing.assert_array_equal(
        law.update(2e-3, hover_state(), reference={"position": [0.0, 0.0, 1.2]}),
        twin.update(2e-3, hover_state(), reference={"position": [0.0, 0.0, 1.2]}),
    )


def test_an_overflowing_adaptation_is_refused_and_undone():
    law = safb.Tracking()
    cmd = law.command(0.0, hover_state())
    before = law.estimates
    x = hover_state()
    x[7] = 1e300
    cmd = law.command(1e-3, x)
    with pytest.raises(safb.SafbError, match="adaptation overflowed"):
        law.adapt(cmd, [1.7e308, 1.7e308, 1.7e308, 1.7e308])
    np.testing.assert_array_equal(law.estimates, before)


def test_state_from_body_is_the_core_measurement():
    eta = np.array([0.2, -0.3, 1.1])
    (sp, cp), (st, ct), (sy, cy) = ((np.sin(a / 2), np.cos(a / 2)) for a in eta)
    q = np.array(
        [
            cp * ct * cy + sp * st * sy,
            sp * ct * cy - cp * st * sy,
            cp * st * cy + sp * ct * sy,
            cp * ct * sy - sp * st * cy,
        ]
    )
    omega = np.array([0.3, -0.1, 0.2])
    x = safb.state_from_body([1, 2, 3], [0.1, 0.2, 0.3], q, omega)
    np.testing.assert_allclose(x[[0, 2, 4]], eta, atol=1e-12)
    np.testing.assert_allclose(x[[8, 10, 6]], [1, 2, 3])
    np.testing.assert_allclose(x[[9, 11, 7]], [0.1, 0.2, 0.3])
    # η̇ = W(η) ω, written out.
    phi, theta = eta[0], eta[1]
    w = np.array(
        [
            [1, np.sin(phi) * np.tan(theta), np.cos(phi) * np.tan(theta)],
            [0, np.cos(phi), -np.sin(phi)],
            [0, np.sin(phi) / np.cos(theta), np.cos(phi) / np.cos(theta)],
        ]
    )
    np.testing.assert_allclose(x[[1, 3, 5]], w @ omega, atol=1e-12)
    xyzw = np.roll(q, -1)
    np.testing.assert_array_equal(
        safb.state_from_body([1, 2, 3], [0.1, 0.2, 0.3], xyzw, omega, quaternion_order="xyzw"), x
    )
    with pytest.raises(safb.SafbError, match="attitude.*unit quaternion"):
        safb.state_from_body([0, 0, 0], [0, 0, 0], 2 * q, omega)
    with pytest.raises(ValueError, match=r"quaternion\[2\] is NaN"):
        safb.state_from_body([0, 0, 0], [0, 0, 0], [1, 0, np.nan, 0], omega)
    with pytest.raises(ValueError, match="quaternion_order"):
        safb.state_from_body([0, 0, 0], [0, 0, 0], q, omega, quaternion_order="zyxw")


def test_kinematics_keyword():
    assert safb.Tracking().kinematics == "small_rate"
    law = safb.Tracking(kinematics="body_rates")
    assert law.kinematics == "body_rates"
    assert "kinematics='body_rates'" in repr(law) or 'kinematics="body_rates"' in repr(law)
    with pytest.raises(ValueError, match="kinematics"):
        safb.Tracking(kinematics="euler")
    # Tilted and turning, the two laws differ.
    x = hover_state()
    x[[0, 1, 2, 3, 5]] = [0.4, 0.3, -0.3, 0.2, 0.5]
    a = safb.Tracking().command(0.0, x).input
    b = safb.Tracking(kinematics="body_rates").command(0.0, x).input
    assert not np.array_equal(a, b)


def test_command_outputs_agree_with_each_other():
    law = safb.Tracking(reference=safb.reference.Circle(centre=[0.0, 0.0, 1.0], radius=1.0, omega=2.0))
    dt = 1e-3
    x = hover_state()
    x[8] = 1.0
    cmds = []
    quad = safb.Quadrotor(safb.Params().with_thrust_to_weight(2.0))
    for k in range(1500):
        cmd = law.command(k * dt, x)
        law.adapt(cmd)
        cmds.append(cmd)
        x = quad.step(x, cmd.input, dt=dt)
    params = law.params
    rates, accels = [], []
    for k in range(800, 1498):
        prev, here, nxt = cmds[k - 1], cmds[k], cmds[k + 1]
        w = here.wrench
        assert w[0] == here.collective_thrust == here.input[0]
        np.testing.assert_allclose(w[1:3], here.input[1:3] * params.arm_length, rtol=1e-15)
        assert w[3] == here.input[3]
        r = rotation(here.attitude_setpoint)
        np.testing.assert_allclose(quaternion_matrix(here.attitude_setpoint_quaternion), r, atol=1e-12)
        np.testing.assert_array_equal(
            here.attitude_setpoint_quaternion_xyzw, np.roll(here.attitude_setpoint_quaternion, -1)
        )
        r_dot = (rotation(nxt.attitude_setpoint) - rotation(prev.attitude_setpoint)) / (2 * dt)
        skew = r.T @ r_dot
        rates.append((np.array([skew[2, 1], skew[0, 2], skew[1, 0]]), here.body_rate_setpoint))
        accels.append(((nxt.body_rate_setpoint - prev.body_rate_setpoint) / (2 * dt), here.body_acceleration_setpoint))
    fd, got = map(np.array, zip(*rates, strict=True))
    assert np.abs(got).max() > 0.1
    assert np.abs(fd - got).max() < 1e-2 * np.abs(got).max()
    fd, got = map(np.array, zip(*accels, strict=True))
    assert np.abs(got).max() > 0.2
    assert np.abs(fd - got).max() < 2e-2 * np.abs(got).max()


def test_outer_loop_alone_leaves_the_attitude_estimates():
    law = safb.Tracking(kinematics="body_rates")
    before = law.estimates
    x = hover_state()
    for k in range(200):
        cmd = law.command(k * 1e-3, x, reference={"position": [0.5, 0.0, 1.3]})
        law.adapt_outer_loop(cmd, cmd.collective_thrust)
    after = law.estimates
    np.testing.assert_array_equal(after[:8], before[:8])
    np.testing.assert_array_equal(after[10:], before[10:])
    assert after[9] != before[9]
    with pytest.raises(safb.SafbError, match="applied thrust"):
        law.adapt_outer_loop(cmd, float("nan"))


def test_pid_takes_the_same_points_and_gives_the_same_outputs():
    pid = safb.Pid(kinematics="body_rates")
    assert pid.kinematics == "body_rates" and safb.Pid().kinematics == "small_rate"
    flat = {"x": np.array([0.3, 0.0, 1.2]), "x_dot": np.array([0.1, 0.0, 0.0]), "yaw": 0.2, "x_dddot": np.zeros(3)}
    other = safb.Pid(kinematics="body_rates")
    for k in range(50):
        cmd = pid.command(k * 1e-3, hover_state(), reference=flat)
        pid.adapt(cmd)
        ours = other.update(
            k * 1e-3, hover_state(), reference={"position": flat["x"], "velocity": flat["x_dot"], "yaw": 0.2}
        )
        np.testing.assert_array_equal(cmd.input, ours)
    np.testing.assert_array_equal(pid.reference_position(49e-3), flat["x"])
    assert pid.diagnostics["tracking_error"][3] == pytest.approx(1.0 - 1.2)
    w = cmd.wrench
    np.testing.assert_allclose(w[1:3], cmd.input[1:3] * pid.params.arm_length, rtol=1e-15)
    assert w[0] == cmd.collective_thrust
    assert cmd.attitude_setpoint[2] == pytest.approx(0.2)
    np.testing.assert_allclose(
        quaternion_matrix(cmd.attitude_setpoint_quaternion), rotation(cmd.attitude_setpoint), atol=1e-12
    )
    # The rate loop's demand is what U2…U4 carry: U2 = Ix α_x / L, U4 = Iz α_z.
    p = pid.params
    np.testing.assert_allclose(cmd.input[1], p.inertia_x * cmd.body_acceleration_setpoint[0] / p.arm_length, rtol=1e-12)
    np.testing.assert_allclose(cmd.input[3], p.inertia_z * cmd.body_acceleration_setpoint[2], rtol=1e-12)
    with pytest.raises(ValueError, match=r"reference\.yaw is NaN"):
        pid.command(0.05, hover_state(), reference={"position": [0, 0, 1], "yaw": float("nan")})
    with pytest.raises(TypeError, match="gains must be a dict"):
        safb.Pid(gains=3)
    assert safb.Pid(gains={"position_p": [2.0, 2.0, 1.0]}).gains["position_p"] == [2.0, 2.0, 1.0]
