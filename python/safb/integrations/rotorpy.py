"""safb's tracking law and PID as rotorpy controllers (``pip install "safb[rotorpy]"``).

rotorpy (https://github.com/spencerfolk/rotorpy) calls a controller's
``update(t, state, flat_output)`` once a tick and flies what it returns.
:class:`TrackingController` is that controller for safb's tracking law
(docs/MODEL.md §6, on body rates, §9.3, with the airframe's own gains,
§9.4), :class:`PidController` for safb's PX4-style PID (§7)::

    from rotorpy.vehicles.crazyflie_params import quad_params
    from safb.integrations.rotorpy import TrackingController

    controller = TrackingController(quad_params, initial_position=[0.0, 0.0, 1.0], dt=1 / 500)

It only converts; every number comes from safb's core:

- ``quad_params`` → :class:`safb.Airframe` (:func:`airframe_from_quad_params`):
  rotor ``r1…r4`` in rotorpy's order, ``rotor_directions`` as the spin
  s_i (rotorpy's yaw moment is ``rotor_dir · k_m Ω²``, safb's s_i k_m Ω²),
  ``k_eta`` as k_f, ``k_d``, ``k_z``, ``k_h``, ``k_flap``, ``c_D*``, ``tau_m``
  and the rotor-speed limits as they are (both SI);
- rotorpy's state (``x``, ``v``, ``q`` as [i, j, k, w], ``w`` body rates,
  ``rotor_speeds``) → the law's measurement (``safb.state_from_body``);
- the tick's flat output (``x``, ``x_dot``, ``x_ddot``, ``yaw``, ``yaw_dot``)
  → the tick's set-point (``Tracking.command(..., reference=flat_output)``);
- the law's command → a wrench through safb's mixer (the airframe's
  allocation, PX4's desaturation order), returned as rotorpy's control dict:
  ``cmd_thrust``, ``cmd_moment`` (what the mixed rotor speeds deliver, so
  rotorpy's own allocation under ``control_abstraction="cmd_ctbm"`` gives
  back the same speeds), ``cmd_motor_speeds`` and ``cmd_motor_thrusts``
  (for ``"cmd_motor_speeds"`` / ``"cmd_motor_thrusts"``), ``cmd_q``
  ([i, j, k, w]), ``cmd_w``, ``cmd_v`` and ``cmd_acc``, the keys of
  rotorpy's ``SE3Control``.

One stop-gap remains (``_lag_weight``, marked ``STOP-GAP``): behind a motor
lag the law adapts on the wrench of the rotors' mean speed over the tick,
from rotorpy's measured ``rotor_speeds``, as safb's own rigid-body loop
does; it goes when the core takes measured rotor speeds.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

import safb

__all__ = ["STATE_KEYS", "PidController", "TrackingController", "airframe_from_quad_params", "measurement"]

#: The keys of rotorpy's state dict the controller reads (``rotor_speeds`` is optional).
STATE_KEYS: tuple[str, ...] = ("x", "v", "q", "w")

#: rotorpy's gravity (``Multirotor.g``), m/s².
GRAVITY = 9.81

_REQUIRED_PARAMS = (
    "mass",
    "Ixx",
    "Iyy",
    "Izz",
    "num_rotors",
    "rotor_pos",
    "rotor_directions",
    "k_eta",
    "k_m",
    "rotor_speed_min",
    "rotor_speed_max",
    "tau_m",
)


def airframe_from_quad_params(quad_params: Mapping[str, Any]) -> safb.Airframe:
    """The safb airframe of a rotorpy ``quad_params`` dict (rotorpy/vehicles/*_params.py).

    Units are both SI. Rotor i is rotorpy's i-th entry of ``rotor_pos``
    (rotorpy numbers rotors by that dict's order, as its allocation matrix
    does) with spin ``rotor_directions[i]``. The drag coefficients are
    rotorpy's, read with its defaults (0 when absent). Raises ValueError
    naming a missing key, a non-zero product of inertia (safb's J is
    diagonal) or a count of rotors other than 4, and SafbError (a
    ValueError) naming what the core refuses: a non-positive mass or
    inertia, a degenerate geometry, …
    """
    missing = [k for k in _REQUIRED_PARAMS if k not in quad_params]
    if missing:
        raise ValueError(f"quad_params is missing {', '.join(map(repr, missing))}")
    if int(quad_params["num_rotors"]) != 4 or len(quad_params["rotor_pos"]) != 4:
        raise ValueError(f"quad_params has {quad_params['num_rotors']} rotors: safb flies quadrotors (4)")
    for name in ("Ixy", "Ixz", "Iyz"):
        if float(quad_params.get(name, 0.0)) != 0.0:
            raise ValueError(f"quad_params[{name!r}] is {quad_params[name]}: safb's inertia is diagonal (body axes)")
    spins = np.asarray(quad_params["rotor_directions"], dtype=np.float64)
    rotors = [
        {"position": np.asarray(r, dtype=np.float64).tolist(), "spin": float(s)}
        for r, s in zip(quad_params["rotor_pos"].values(), spins)
    ]
    get = quad_params.get
    try:
        return _airframe(quad_params, rotors, get)
    except safb.SafbError as e:
        raise safb.SafbError(f"quad_params: {e}") from e


def _airframe(quad_params: Mapping[str, Any], rotors: list[dict[str, Any]], get: Any) -> safb.Airframe:
    return safb.Airframe(
        gravity=GRAVITY,
        mass=float(quad_params["mass"]),
        inertia=[float(quad_params["Ixx"]), float(quad_params["Iyy"]), float(quad_params["Izz"])],
        rotor_inertia=0.0,  # rotorpy has no gyroscopic term
        rotor=rotors,
        thrust_coefficient=float(quad_params["k_eta"]),
        moment_coefficient=float(quad_params["k_m"]),
        min_rotor_speed=float(quad_params["rotor_speed_min"]),
        max_rotor_speed=float(quad_params["rotor_speed_max"]),
        motor_time_constant=float(quad_params["tau_m"]),
        rotor_drag=float(get("k_d", 0.0)),
        induced_drag=float(get("k_z", 0.0)),
        translational_lift=float(get("k_h", 0.0)),
        flapping=float(get("k_flap", 0.0)),
        parasitic_drag=[float(get("c_Dx", 0.0)), float(get("c_Dy", 0.0)), float(get("c_Dz", 0.0))],
    )


def _vector(state: Mapping[str, Any], key: str, n: int) -> np.ndarray:
    value = np.asarray(state[key], dtype=np.float64)
    if value.shape != (n,):
        raise ValueError(f"rotorpy state[{key!r}] must have shape ({n},), got {value.shape}")
    return value


def measurement(state: Mapping[str, Any]) -> np.ndarray:
    """The law's 12-state (paper order) from rotorpy's state dict, by :func:`safb.state_from_body`
    (``q`` in rotorpy's [i, j, k, w] order, ``w`` the body rates).

    Refuses, with ValueError naming it, a missing key of :data:`STATE_KEYS`
    or a wrong shape; and, prefixed ``rotorpy state:``, what the core
    refuses: a non-finite value, a quaternion not of unit length (within 1e-3).
    """
    missing = [k for k in STATE_KEYS if k not in state]
    if missing:
        raise ValueError(f"rotorpy state is missing {', '.join(map(repr, missing))} (it needs {', '.join(STATE_KEYS)})")
    x, v, q, w = (_vector(state, k, n) for k, n in zip(STATE_KEYS, (3, 3, 4, 3)))
    try:
        return safb.state_from_body(x, v, q, w, quaternion_order="xyzw")
    except ValueError as e:
        raise type(e)(
            f"rotorpy state: {e} (the core's names: x position, v velocity, q quaternion, w body_rates)"
        ) from e


def _lag_weight(tau: float, dt: float) -> float:
    """STOP-GAP until the core takes the measured rotor speeds: behind a motor
    lag τ the rotors' mean speed over the tick is Ω_cmd + λ(Ω_k − Ω_cmd),
    λ = (τ/dt)(1 − e^(−dt/τ)) (MODEL.md, notes on §9); 0 without lag."""
    return tau / dt * (1.0 - math.exp(-dt / tau)) if tau > 0.0 else 0.0


class _LawController:
    """What both controllers share: the airframe from ``quad_params``, the
    measurement, the mixer and the control dict; ``_law`` is the safb law."""

    def __init__(self, quad_params: Mapping[str, Any], *, dt: float) -> None:
        self.airframe = airframe_from_quad_params(quad_params)
        self.dt = float(dt)
        params = self.airframe.params
        self._arm = params.arm_length
        self._mass = params.mass
        fields = self.airframe.to_dict()
        self._k_f = fields["thrust_coefficient"]
        self._lag = _lag_weight(fields["motor_time_constant"], self.dt)
        self._law: Any = None

    def __repr__(self) -> str:
        return f"{type(self).__name__}(airframe={self.airframe!r}, dt={self.dt!r})"

    def update(self, t: float, state: Mapping[str, Any], flat_output: Mapping[str, Any]) -> dict[str, Any]:
        """One tick: rotorpy's state and flat outputs in, its control dict out."""
        x = measurement(state)
        speeds = None if state.get("rotor_speeds") is None else _vector(state, "rotor_speeds", 4)
        omega_r = 0.0 if speeds is None else self.airframe.residual_speed(speeds)
        command = self._law.command(float(t), x, omega_r=omega_r, reference=flat_output)
        mix = self.airframe.mix(command.wrench)
        commanded = mix.rotor_speeds
        mean = commanded if speeds is None else commanded + self._lag * (speeds - commanded)
        delivered = self.airframe.wrench_of(mean)
        arm = self._arm
        self._law.adapt(command, [delivered[0], delivered[1] / arm, delivered[2] / arm, delivered[3]], mix.saturation)
        wrench = mix.wrench
        cmd_q = command.attitude_setpoint_quaternion_xyzw
        i, j, k, w = cmd_q
        b3 = np.array([2.0 * (i * k + w * j), 2.0 * (j * k - w * i), 1.0 - 2.0 * (i * i + j * j)])
        return {
            "cmd_motor_speeds": commanded,
            "cmd_motor_thrusts": self._k_f * mix.speeds_squared,
            "cmd_thrust": float(wrench[0]),
            "cmd_moment": wrench[1:].copy(),
            "cmd_q": cmd_q,
            "cmd_w": command.body_rate_setpoint,
            "cmd_v": np.asarray(flat_output.get("x_dot", np.zeros(3)), dtype=np.float64),
            "cmd_acc": b3 * wrench[0] / self._mass,  # the thrust vector per unit mass, world frame
        }


class TrackingController(_LawController):
    """safb's tracking law (MODEL.md §6, on body rates, §9.3) as a rotorpy controller.

    Parameters
    ----------
    quad_params : dict
        rotorpy's vehicle parameters: the airframe the law believes (its
        gains are MODEL.md §9.4's rule of it unless ``gains`` is given).
    initial_position : array-like (3,)
        Where the vehicle starts [m] (the law's filters start there, at rest).
    dt : float
        rotorpy's ``t_step`` [s], 1/500 by default.
    gains : safb.TrackingGains, optional
        Instead of the airframe's rule.

    ``update(t, state, flat_output)`` returns rotorpy's control dict, the
    tick's ``flat_output`` its set-point; it runs under
    ``control_abstraction`` ``"cmd_ctbm"``, ``"cmd_motor_speeds"`` and
    ``"cmd_motor_thrusts"``. ``tracking`` is the underlying
    :class:`safb.Tracking` (estimates, diagnostics), ``airframe`` the
    :class:`safb.Airframe`.
    """

    def __init__(
        self,
        quad_params: Mapping[str, Any],
        *,
        initial_position: Any,
        dt: float = 1.0 / 500.0,
        gains: safb.TrackingGains | None = None,
    ) -> None:
        super().__init__(quad_params, dt=dt)
        self.tracking = safb.Tracking(
            params=self.airframe.params,
            gains=self.airframe.tracking_gains() if gains is None else gains,
            dt=self.dt,
            initial_position=np.asarray(initial_position, dtype=np.float64),
            kinematics="body_rates",
        )
        self._law = self.tracking


class PidController(_LawController):
    """safb's PX4-style PID (MODEL.md §7, on body rates) as a rotorpy
    controller, through the same conversions as :class:`TrackingController`;
    its gains are MODEL.md §9.4's PID rule of the airframe unless ``gains``
    (a dict of the PID's gains) is given. ``pid`` is the :class:`safb.Pid`.
    """

    def __init__(
        self,
        quad_params: Mapping[str, Any],
        *,
        initial_position: Any,
        dt: float = 1.0 / 500.0,
        gains: Mapping[str, Any] | None = None,
    ) -> None:
        super().__init__(quad_params, dt=dt)
        self.pid = safb.Pid(
            params=self.airframe.params,
            gains=self.airframe.pid_gains() if gains is None else gains,
            dt=self.dt,
            initial_position=np.asarray(initial_position, dtype=np.float64),
            kinematics="body_rates",
        )
        self._law = self.pid
