"""The Rust closed loop against an independent continuous-time integration.

MODEL.md §2 (plant, rotor map) and §4 (the paper's law and its ten
adaptation laws) are written out again here, in numpy, as one continuous
closed loop — 12 plant states plus the 10 estimates — and integrated by
scipy's DOP853 at rtol 1e-10. Nothing of safb is used but the scenario's
numbers.

Why the two agree only to ~2e-4 of the initial angle, and why that is the
right bound: the Rust loop holds U over each dt = 1 ms (zero-order hold),
which to first order is a delay τ = dt/2 of the feedback. For an excited
channel of the paper's law, q̈ = −q − c q̇ with c = 2 (a double pole at −1),
q(t) = q0 (1 + t) e^{−t}. A delay τ perturbs the input by −τ·d/dt(q̈) =
−τ q0 (2 − t) e^{−t}; filtered by the channel's impulse response t e^{−t}
that gives the first-order deviation

    δq(t) = −τ q0 e^{−t} (t² − t³/6),   max |δq| = 0.379 τ q0 ≈ 1.9e-4 q0,

MODEL.md §4.1's "about 2e-4 of the initial angle". The test checks the
difference discrete − continuous against this prediction, to 2 % of its
peak. What is left over is second order: O(τ²) terms of the hold (relative
size ~τ = 5e-4 of the peak), the one-tick delay of Ωr in the discrete law
and the cross-couplings (both ~1e-10 here), RK4's O(dt⁴) and the solver's
1e-10 — observed 0.03 % of the peak, so 2 % leaves a wide margin and still
fails if the hold, a gain or a sign is wrong; the loops must also agree
overall to 1.05 × the hold's peak effect (≈ 2.0e-4 of the initial angle).
"""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import safb

DT = 1e-3
TAU = DT / 2  # first-order delay of a zero-order hold


def rotor_map(U, b, d, w_max):
    """MODEL.md §2: U → squared speeds → clip to [0, Ωmax²] → (Ū, Ωr)."""
    U1, U2, U3, U4 = U
    w = np.array(
        [
            U1 / (4 * b) - U3 / (2 * b) - U4 / (4 * d),
            U1 / (4 * b) - U2 / (2 * b) + U4 / (4 * d),
            U1 / (4 * b) + U3 / (2 * b) - U4 / (4 * d),
            U1 / (4 * b) + U2 / (2 * b) + U4 / (4 * d),
        ]
    )
    w = np.clip(w, 0.0, np.inf if w_max is None else w_max**2)
    applied = np.array([b * w.sum(), b * (w[3] - w[1]), b * (w[2] - w[0]), d * (w[1] + w[3] - w[0] - w[2])])
    s = np.sqrt(w)
    return applied, s[1] + s[3] - s[0] - s[2]


def continuous_closed_loop(p: dict, c: np.ndarray, gamma: np.ndarray, setpoint: np.ndarray):
    """ẏ = F(y) for y = (x1…x12, φ̂1…φ̂10), MODEL.md §2 and §4 in continuous time."""
    g, m, L = p["gravity"], p["mass"], p["arm_length"]
    Ix, Iy, Iz, Jr = p["inertia_x"], p["inertia_y"], p["inertia_z"], p["rotor_inertia"]
    b, d, w_max = p["thrust_factor"], p["drag_factor"], p["max_rotor_speed"]
    a1, a2, a3, a4, a5 = (Iy - Iz) / Ix, Jr / Ix, (Iz - Ix) / Iy, Jr / Iy, (Ix - Iy) / Iz
    b1, b2, b3 = L / Ix, L / Iy, 1 / Iz
    c2, c4, c6, c8 = c[1], c[3], c[5], c[7]
    phi_d, theta_d, psi_d, z_d = setpoint

    def rhs(_t, y):
        phi, dphi, th, dth, psi, dpsi, z, dz, _x, dx, _y, dy = y[:12]
        e = y[12:]
        cc = np.cos(phi) * np.cos(th)

        def law(omega_r):
            return np.array(
                [
                    (e[8] - (z - z_d) - c8 * dz) / (e[9] * cc),
                    (e[1] * dth * omega_r - e[2] * dth * dpsi - (phi - phi_d) - c2 * dphi) / e[0],
                    (e[4] * dphi * omega_r - e[5] * dphi * dpsi - (th - theta_d) - c4 * dth) / e[3],
                    (-e[7] * dphi * dth - (psi - psi_d) - c6 * dpsi) / e[6],
                ]
            )

        # The law needs Ωr, which the rotors give from the law's U: in
        # continuous time an algebraic loop, solved by fixed-point iteration
        # (its gain is φ̂2·θ̇/φ̂1 ≈ 3e-4·θ̇, so four rounds are exact to rounding).
        omega_r = 0.0
        for _ in range(4):
            U, omega_r = rotor_map(law(omega_r), b, d, w_max)
        U1, U2, U3, U4 = U
        sphi, cphi, sth, cth, spsi, cpsi = np.sin(phi), np.cos(phi), np.sin(th), np.cos(th), np.sin(psi), np.cos(psi)
        plant = [
            dphi,
            a1 * dth * dpsi - a2 * dth * omega_r + b1 * U2,
            dth,
            a3 * dphi * dpsi + a4 * dphi * omega_r + b2 * U3,
            dpsi,
            a5 * dphi * dth + b3 * U4,
            dz,
            -g + cphi * cth * U1 / m,
            dx,
            (cphi * sth * cpsi + sphi * spsi) * U1 / m,
            dy,
            (cphi * sth * spsi - sphi * cpsi) * U1 / m,
        ]
        adapt = [
            gamma[0] * dphi * U2,
            -gamma[1] * dphi * dth * omega_r,
            gamma[2] * dphi * dth * dpsi,
            gamma[3] * dth * U3,
            -gamma[4] * dphi * dth * omega_r,
            gamma[5] * dphi * dth * dpsi,
            gamma[6] * dpsi * U4,
            gamma[7] * dphi * dth * dpsi,
            -gamma[8] * dz,
            gamma[9] * dz * cc * U1,
        ]
        return np.concatenate([plant, adapt])

    return rhs


def true_estimates(p: dict) -> np.ndarray:
    """MODEL.md §4's table, from the parameters (independent of safb)."""
    Ix, Iy, Iz, Jr, L = p["inertia_x"], p["inertia_y"], p["inertia_z"], p["rotor_inertia"], p["arm_length"]
    return np.array(
        [
            L / Ix,
            Jr / Ix,
            (Iy - Iz) / Ix,
            L / Iy,
            -Jr / Iy,
            (Iz - Ix) / Iy,
            1 / Iz,
            (Ix - Iy) / Iz,
            p["gravity"],
            1 / p["mass"],
        ]
    )


def first_order_hold_deviation(t: np.ndarray, q0: float) -> np.ndarray:
    """δq(t) = −τ q0 e^{−t} (t² − t³/6): the ZOH's first-order effect on a c = 2 channel."""
    return -TAU * q0 * np.exp(-t) * (t**2 - t**3 / 6)


def continuous_solution(scenario: safb.Scenario, t: np.ndarray) -> np.ndarray:
    p = scenario.params.to_dict()
    sp = scenario.setpoint
    rhs = continuous_closed_loop(p, scenario.gains.c, scenario.gains.gamma, [sp.roll, sp.pitch, sp.yaw, sp.altitude])
    y0 = np.concatenate([scenario.initial_state.to_paper(), true_estimates(p)])
    sol = solve_ivp(rhs, (0.0, scenario.duration), y0, method="DOP853", rtol=1e-10, atol=1e-14, t_eval=t)
    assert sol.success, sol.message
    return sol.y.T


def test_prediction_matches_model_md():
    """The derivation above gives MODEL.md §4.1's 2e-4 of the initial angle."""
    t = np.linspace(0, 10, 100_001)
    peak = np.abs(first_order_hold_deviation(t, 1.0)).max()
    assert peak == pytest.approx(0.379 * TAU, rel=1e-3)
    assert 1.5e-4 < peak < 2.5e-4


@pytest.mark.parametrize("figure", [f.figure for f in safb.paper_figures()])
def test_paper_scenario_matches_continuous_loop(figure):
    fig = safb.PaperFigure(figure)
    scenario = fig.scenario()
    assert scenario.dt == DT
    result = safb.simulate(scenario, every=10)
    cont = continuous_solution(scenario, result.t)

    i = fig.state_index
    q0 = fig.initial_angle
    predicted = first_order_hold_deviation(result.t, q0)
    peak = np.abs(predicted).max()
    diff = result.x[:, i] - cont[:, i]

    # The excited angle: discrete − continuous is the hold's first-order effect.
    assert np.abs(diff - predicted).max() <= 0.02 * peak, np.abs(diff - predicted).max() / peak
    # So, overall, within the bound the hold explains (1.05 × 1.9e-4 of q0).
    assert np.abs(diff).max() <= 1.05 * peak
    # Every angle (the two not excited stay near zero in both).
    angles = [0, 2, 4]
    assert np.abs(result.x[:, angles] - cont[:, angles]).max() <= 1.05 * peak
    # Both regulate to zero, as in the paper's figure.
    assert abs(cont[-1, i]) < 1e-3 * q0 and abs(result.x[-1, i]) < 1e-3 * q0
    # The excited channel's effectiveness estimate (φ̂1, φ̂4 or φ̂7) moves by
    # γ∫q̇·U dt, ~1e-7..1e-6 with γ = 0.01: its change agrees to 1 % (the
    # hold makes it 0.2 %, an O(τ) effect on q̇ and U).
    j = {"roll": 0, "pitch": 3, "yaw": 6}[fig.channel]
    moved_d = result.estimates[:, j] - result.estimates[0, j]
    moved_c = cont[:, 12 + j] - cont[0, 12 + j]
    assert np.abs(moved_c).max() > 0
    assert np.abs(moved_d - moved_c).max() <= 0.01 * np.abs(moved_c).max()
    # Every estimate agrees to 1e-5 of its size (φ̂9, φ̂10 move only in the
    # discrete loop, through the ż that holding cφcθ over a tick produces).
    est_err = np.abs(result.estimates - cont[:, 12:]).max(axis=0)
    assert np.all(est_err <= 1e-5 * np.abs(cont[:, 12:]).max(axis=0) + 1e-12), est_err


def test_bound_can_fail():
    """The comparison sees a wrong gain: c2 = 2.1 instead of 2 breaks it."""
    scenario = safb.Scenario.paper(2)
    c = scenario.gains.c.copy()
    c[1] = 2.1
    wrong = scenario.replace(gains=safb.Gains(c=c, gamma=scenario.gains.gamma))
    result = safb.simulate(wrong, every=10)
    cont = continuous_solution(scenario, result.t)
    diff = result.x[:, 0] - cont[:, 0]
    predicted = first_order_hold_deviation(result.t, 0.1)
    assert np.abs(diff - predicted).max() > 0.02 * np.abs(predicted).max()
    assert np.abs(diff).max() > 1.05 * np.abs(predicted).max()
