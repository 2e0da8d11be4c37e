"""The Python quick start sent for the README, run verbatim (so it cannot rot)."""

import textwrap

import numpy as np

QUICK_START = textwrap.dedent(
    '''
    import numpy as np
    import safb

    # The paper's figure 2: φ(0) = 0.1 rad, 10 s at 1 kHz, run in Rust.
    result = safb.simulate(safb.Scenario.paper(2))
    print(result.t.shape, result.x.shape, result.u.shape, result.estimates.shape)
    # (10001,) (10001, 12) (10001, 4) (10001, 10)     x in the paper's order x1…x12
    phi = result.x[:, 0]                               # x1 = φ [rad]
    print(safb.PaperFigure(2).residual_percent(result.final_state))   # ≈ 0.05 (%)

    # Your own scenario: keyword-only, validated on construction, picklable.
    scenario = safb.Scenario(
        params=safb.Params(mass=0.8).with_thrust_to_weight(2.0),      # heavier, rotor limit
        gains=safb.Gains(c=[0, 2, 0, 2, 0, 2, 0, 2]),                 # c2, c4, c6, c8 = 2
        initial_state=safb.State(attitude=[0.1, -0.1, 0.2]),
        setpoint=safb.Setpoint(altitude=0.5),
        duration=5.0,
    )

    # 1000 initial conditions in parallel (rayon, GIL released), every 10th tick kept.
    x0 = np.zeros((1000, 12))
    x0[:, 0] = np.linspace(-0.3, 0.3, 1000)            # φ(0)
    batch = safb.simulate_batch(scenario, initial_states=x0, every=10, threads=2)
    print(batch.x.shape)                               # (1000, 501, 12)

    # The controller in your own loop, with the plant's rotor map in between.
    quad = safb.Quadrotor(safb.Params())
    ctrl = safb.AdaptiveBackstepping(gains=safb.Gains.paper_roll(), dt=1e-3)
    x = np.zeros(12)
    x[0] = 0.1
    omega_r = 0.0
    for _ in range(5000):
        cmd = ctrl.command(x, omega_r)                 # U_k from x_k and the estimates
        applied = quad.actuate(cmd.input)              # rotor speeds, clipped
        ctrl.adapt(cmd, applied.input)                 # estimates, with what the rotors gave
        x = quad.step(x, applied.input, omega_r=applied.omega_r, dt=1e-3)   # RK4 over dt
        omega_r = applied.omega_r
    print(x[0], ctrl.estimates[:3])                    # φ(5 s) ≈ 0.1·6·e⁻⁵ = 0.0040; φ̂1…φ̂3
    # Without a mixer, one call does both: u = ctrl.update(x, omega_r)
    '''
)


def test_quick_start_runs(capsys):
    ns: dict = {}
    exec(compile(QUICK_START, "README quick start", "exec"), ns)  # noqa: S102
    out = capsys.readouterr().out.splitlines()
    assert out[0] == "(10001,) (10001, 12) (10001, 4) (10001, 10)"
    assert abs(float(out[1]) - 0.05) < 0.001
    assert out[2] == "(1000, 501, 12)"
    assert abs(ns["x"][0] - 0.1 * 6 * np.exp(-5.0)) < 1e-5
    assert ns["batch"].saturated.shape == (1000, 501)
