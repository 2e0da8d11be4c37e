"""Type stubs of the Rust extension `safb._safb` (re-exported by `safb`).

Arrays are float64 numpy arrays. States are in the paper's order x1…x12 =
(φ, φ̇, θ, θ̇, ψ, ψ̇, z, ż, x, ẋ, y, ẏ); inputs U1…U4 = (thrust [N],
roll force [N], pitch force [N], yaw moment [N·m]); estimates φ̂1…φ̂10.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from typing import Any, ClassVar, Literal, Union, final, overload

import numpy as np
import numpy.typing as npt

from safb._results import BatchResult

__version__: str
#: Every score of a run's ``metrics`` dict, the core's table (``MetricsSummary::FIELDS``):
#: (name, SI unit, kind), kind "score", "maybe_nan", "optional"
#: (a float or None), "xyz", "count", "index" or "flag".
METRIC_FIELDS: tuple[tuple[str, str, str], ...]
__all__ = [
    "METRIC_FIELDS",
    "Actuation",
    "AdaptiveBackstepping",
    "Airframe",
    "Command",
    "Gains",
    "Mix",
    "PaperFigure",
    "Params",
    "Pid",
    "PidCommand",
    "Quadrotor",
    "SafbError",
    "Scenario",
    "Setpoint",
    "State",
    "Tracking",
    "TrackingCommand",
    "TrackingGains",
    "VecQuadrotor",
    "__version__",
    "paper_figures",
    "resolve_reference",
    "state_from_body",
    "study_cases",
    "study_monte_carlo",
    "study_scenario",
    "study_success",
    "wilson_lower",
]

_F64 = npt.NDArray[np.float64]
#: A float64 array (any strides) or a sequence of floats of the stated length.
_VectorLike = npt.NDArray[np.float64] | Sequence[float]
#: A `State`, or a 12-vector in the paper's order.
_StateLike = Union["State", _VectorLike]
_PathLike = Union[str, "os.PathLike[str]"]
#: A `safb.reference` object (anything with ``to_dict()``) or a ``[reference]`` dict with ``kind``.
_ReferenceLike = Any

class SafbError(ValueError):
    """A value safb refuses: a parameter outside its domain, a non-finite
    measurement, a degenerate thrust axis, or a bad configuration file."""

@final
class Params:
    """Physical parameters (SI units); every keyword defaults to the paper's Table 1."""

    def __new__(
        cls,
        *,
        gravity: float = 9.81,
        mass: float = 0.65,
        arm_length: float = 0.23,
        inertia_x: float = 7.5e-3,
        inertia_y: float = 7.5e-3,
        inertia_z: float = 1.3e-3,
        rotor_inertia: float = 6.5e-5,
        thrust_factor: float = 3.13e-5,
        drag_factor: float = 7.5e-7,
        max_rotor_speed: float | None = None,
    ) -> Params: ...
    @staticmethod
    def paper() -> Params:
        """The paper's Table 1 as printed (Iz = 1.3e-3 kg·m²), no rotor limit."""
    @staticmethod
    def os4() -> Params:
        """The OS4 values of the paper's ref. [13] (Iz = 1.3e-2 kg·m²)."""
    def with_thrust_to_weight(self, ratio: float) -> Params:
        """A copy with max_rotor_speed set for a thrust-to-weight ratio."""
    def replace(self, **changes: float | None) -> Params:
        """A copy with the given fields replaced."""
    def to_dict(self) -> dict[str, float | None]: ...
    @property
    def hover_rotor_speed(self) -> float:
        """√(m g / 4b) [rad/s]."""
    @property
    def gravity(self) -> float: ...
    @property
    def mass(self) -> float: ...
    @property
    def arm_length(self) -> float: ...
    @property
    def inertia_x(self) -> float: ...
    @property
    def inertia_y(self) -> float: ...
    @property
    def inertia_z(self) -> float: ...
    @property
    def rotor_inertia(self) -> float: ...
    @property
    def thrust_factor(self) -> float: ...
    @property
    def drag_factor(self) -> float: ...
    @property
    def max_rotor_speed(self) -> float | None: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...
    def __eq__(self, other: object, /) -> bool: ...

@final
class Gains:
    """Rate gains c1…c8 (`c[0]` is c1) and adaptation gains γ1…γ10.
    Defaults: `Gains.paper_pitch_yaw()`."""

    def __new__(cls, *, c: _VectorLike | None = None, gamma: _VectorLike | None = None) -> Gains: ...
    @staticmethod
    def paper_roll() -> Gains:
        """Figures 2–4: c2 = 2, c4 = c6 = c8 = 0.01, all γ = 0.01."""
    @staticmethod
    def paper_pitch_yaw() -> Gains:
        """Figures 5–10: c2 = c4 = c6 = 2, c8 = 0.01, all γ = 0.01."""
    @property
    def c(self) -> _F64:
        """c1…c8, shape (8,)."""
    @property
    def gamma(self) -> _F64:
        """γ1…γ10, shape (10,)."""
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...
    def __eq__(self, other: object, /) -> bool: ...

@final
class Setpoint:
    """Constant set-points φ_d, θ_d, ψ_d [rad] and z_d [m]."""

    def __new__(cls, *, roll: float = 0.0, pitch: float = 0.0, yaw: float = 0.0, altitude: float = 0.0) -> Setpoint: ...
    @property
    def roll(self) -> float: ...
    @property
    def pitch(self) -> float: ...
    @property
    def yaw(self) -> float: ...
    @property
    def altitude(self) -> float: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...
    def __eq__(self, other: object, /) -> bool: ...

@final
class State:
    """The vehicle's state by name; `numpy.asarray(state)` is `to_paper()`."""

    def __new__(
        cls,
        *,
        attitude: _VectorLike | None = None,
        rates: _VectorLike | None = None,
        position: _VectorLike | None = None,
        velocity: _VectorLike | None = None,
    ) -> State: ...
    @staticmethod
    def from_paper(x: _VectorLike) -> State:
        """From the paper's 12-vector x1…x12."""
    @staticmethod
    def zeros() -> State: ...
    def to_paper(self) -> _F64:
        """The paper's 12-vector x1…x12."""
    def __array__(self, dtype: Any = None, copy: bool | None = None) -> np.ndarray: ...
    @property
    def attitude(self) -> _F64:
        """(φ, θ, ψ) [rad]."""
    @property
    def rates(self) -> _F64:
        """(φ̇, θ̇, ψ̇) [rad/s]."""
    @property
    def position(self) -> _F64:
        """(x, y, z) [m], z up."""
    @property
    def velocity(self) -> _F64:
        """(ẋ, ẏ, ż) [m/s]."""
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...
    def __eq__(self, other: object, /) -> bool: ...

@final
class Actuation:
    """What the rotors deliver for a command."""

    @property
    def speeds_squared(self) -> _F64:
        """Ω1²…Ω4² after clipping [rad²/s²]."""
    @property
    def input(self) -> _F64:
        """Ū = U1…U4 the clipped speeds give."""
    @property
    def omega_r(self) -> float:
        """Ωr of the clipped speeds [rad/s]."""
    @property
    def saturated(self) -> bool: ...
    @property
    def saturation(self) -> dict[str, bool]:
        """Which channels saturated: thrust, roll (rotors 2, 4), pitch (1, 3), yaw."""

@final
class Quadrotor:
    """The validated model ẋ = f(x, U, Ωr), its RK4 step and the rotor map."""

    def __new__(cls, params: Params | None = None) -> Quadrotor: ...
    @property
    def params(self) -> Params: ...
    @property
    def coefficients(self) -> dict[str, float]:
        """a1…a5, b1…b3."""
    def true_estimates(self) -> _F64:
        """The true values of φ1…φ10 for this plant, shape (10,)."""
    def derivative(self, x: _StateLike, u: _VectorLike, *, omega_r: float = 0.0) -> _F64:
        """dx/dt in the paper's order, shape (12,)."""
    def step(self, x: _StateLike, u: _VectorLike, *, omega_r: float = 0.0, dt: float = 1e-3) -> _F64:
        """One RK4 step with u and omega_r held; the next state, shape (12,)."""
    def rotor_speeds_squared(self, u: _VectorLike) -> _F64:
        """Ω1²…Ω4² that give u exactly (unclipped)."""
    def clip_speeds_squared(self, speeds_squared: _VectorLike) -> tuple[_F64, bool]:
        """(clipped to [0, Ωmax²], whether anything was clipped)."""
    def rotor_output(self, speeds_squared: _VectorLike) -> tuple[_F64, float]:
        """(U1…U4, Ωr) produced by non-negative squared speeds."""
    def rotor_speeds(self, u: _VectorLike | _F64 | Sequence[Sequence[float]]) -> _F64:
        """Ω1…Ω4 [rad/s] giving U1…U4 (shape (4,) or (N, 4)): the rotor map, clipped, square-rooted."""
    def actuate(self, u: _VectorLike) -> Actuation:
        """Command → squared speeds → clip → what the plant really gets."""
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...
    def __eq__(self, other: object, /) -> bool: ...

@final
class Command:
    """One tick's command, for `AdaptiveBackstepping.adapt`."""

    @property
    def input(self) -> _F64:
        """U1…U4 as commanded."""

@final
class AdaptiveBackstepping:
    """The paper's adaptive backstepping law (MODEL.md §4). `estimates`
    default to the true values of `params` (default: the paper's Table 1)."""

    def __new__(
        cls,
        *,
        gains: Gains | None = None,
        params: Params | None = None,
        estimates: Params | Quadrotor | _VectorLike | None = None,
        setpoint: Setpoint | None = None,
        dt: float = 1e-3,
    ) -> AdaptiveBackstepping: ...
    def update(self, x: _StateLike, *, omega_r: float = 0.0) -> _F64:
        """U_k from x_k and Ωr_k, then the estimates advanced with U_k; U1…U4."""
    def command(self, x: _StateLike, *, omega_r: float = 0.0) -> Command:
        """U_k, changing nothing."""
    def adapt(self, command: Command, applied: _VectorLike | None = None) -> None:
        """Advance the estimates with the inputs the plant really got."""
    @property
    def estimates(self) -> _F64:
        """φ̂1…φ̂10, shape (10,)."""
    @estimates.setter
    def estimates(self, value: _VectorLike) -> None: ...
    @property
    def setpoint(self) -> Setpoint: ...
    @setpoint.setter
    def setpoint(self, value: Setpoint) -> None: ...
    @property
    def gains(self) -> Gains: ...
    @property
    def dt(self) -> float: ...
    def lyapunov(self, x: _StateLike, *, truth: Params | Quadrotor | _VectorLike) -> _F64:
        """V per channel (roll, pitch, yaw, altitude) against the true estimates."""
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...
    def __copy__(self) -> AdaptiveBackstepping: ...
    def __deepcopy__(self, memo: Any) -> AdaptiveBackstepping: ...
    def __eq__(self, other: object, /) -> bool: ...

@final
class Scenario:
    """A closed-loop run described; validated on construction."""

    FIELDS: ClassVar[tuple[str, ...]]
    """The scenario's fields, its keywords in order."""

    def __new__(
        cls,
        *,
        params: Params | None = None,
        gains: Gains | None = None,
        initial_state: _StateLike | None = None,
        setpoint: Setpoint | None = None,
        initial_estimates: _VectorLike | None = None,
        duration: float = 10.0,
        dt: float = 1e-3,
        controller: str | None = None,
        tracking_gains: TrackingGains | Mapping[str, Any] | None = None,
        pid_gains: Mapping[str, Any] | None = None,
        reference: _ReferenceLike | None = None,
        plant: Mapping[str, Any] | None = None,
        disturbance: Mapping[str, Any] | None = None,
        noise: Mapping[str, Any] | None = None,
        metrics: Mapping[str, Any] | None = None,
        airframe: Mapping[str, Any] | None = None,
        gain_rule: str | None = None,
    ) -> Scenario:
        """`controller` "paper" (default), "tracking" or "pid"; `tracking_gains` a
        TrackingGains or dict; `pid_gains` a dict of the PID's gains (MODEL.md §7);
        `metrics` how runs are scored (settle_band_fraction, settle_band,
        last_window, late_from); `reference` a safb.reference object or dict;
        `plant` (mass, arm_length, inertia_x/y/z, rotor_inertia,
        thrust_factor, drag_factor, thrust_to_weight > 1,
        motor_time_constant), `disturbance` (force, torque, start_time,
        gust) and `noise` (angle, rate, position, velocity, seed) dicts in
        the scenario file's layout. `plant={"model": "rigid_body"}` flies the
        rigid body of MODEL.md §9 on `airframe` (a dict: `preset` "paper",
        "crazyflie" or "quadx_1kg", any Airframe field laid over it, `rotor` a
        list of four {"position", "spin"}); `plant["schedule"]` changes the
        true vehicle in flight; `gain_rule` "auto", "given" or "airframe"."""
    @staticmethod
    def paper(figure: int) -> Scenario:
        """The scenario of the paper's figure 2…10."""
    @staticmethod
    def from_toml(text: str) -> Scenario: ...
    @staticmethod
    def from_json(text: str) -> Scenario: ...
    @staticmethod
    def load(path: _PathLike) -> Scenario:
        """From a .toml or .json file; unknown keys are refused by name."""
    def to_toml(self) -> str: ...
    def to_json(self) -> str: ...
    def replace(self, **changes: Any) -> Scenario: ...
    @property
    def params(self) -> Params: ...
    @property
    def gains(self) -> Gains: ...
    @property
    def initial_state(self) -> State: ...
    @property
    def setpoint(self) -> Setpoint: ...
    @property
    def initial_estimates(self) -> _F64 | None: ...
    @property
    def duration(self) -> float: ...
    @property
    def dt(self) -> float: ...
    @property
    def controller(self) -> str:
        """The law: "paper", "tracking" or "pid"."""
    @property
    def tracking_gains(self) -> TrackingGains: ...
    @property
    def pid_gains(self) -> dict[str, Any]:
        """The PID's gains (MODEL.md §7)."""
    @property
    def metrics(self) -> dict[str, Any]:
        """How runs are scored: settle_band_fraction, settle_band [m], last_window [s], late_from [s]."""
    @property
    def reference(self) -> Any:
        """A safb.reference object."""
    @property
    def plant(self) -> dict[str, Any]: ...
    @property
    def plant_params(self) -> Params:
        """The true vehicle: params with plant laid over (its max_rotor_speed is the real limit)."""
    @property
    def disturbance(self) -> dict[str, Any]: ...
    @property
    def noise(self) -> dict[str, Any]: ...
    @property
    def airframe(self) -> dict[str, Any]:
        """The nominal airframe of a rigid-body scenario (MODEL.md §9.2)."""
    @property
    def gain_rule(self) -> str:
        """Where the tracking and PID gains come from: "auto", "given" or "airframe"."""
    @property
    def true_estimates(self) -> list[float]:
        """φ1…φ10 of the vehicle the scenario flies, then 0, 0, 0 (d_phi, d_theta, d_psi): what the
        estimates are scored against."""
    @property
    def steps(self) -> int:
        """N = round(duration/dt); a full recording has N + 1 rows."""
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...
    def __eq__(self, other: object, /) -> bool: ...

@final
class PaperFigure:
    """One of the paper's figures 2–10."""

    def __new__(cls, figure: int) -> PaperFigure: ...
    @property
    def figure(self) -> int: ...
    @property
    def channel(self) -> str:
        """ "roll", "pitch" or "yaw"."""
    @property
    def angle_name(self) -> str:
        """ "phi", "theta" or "psi"."""
    @property
    def symbol(self) -> str:
        """ "φ", "θ" or "ψ"."""
    @property
    def state_index(self) -> int:
        """The excited angle's column in a paper-order state (0, 2 or 4)."""
    @property
    def initial_angle(self) -> float: ...
    @property
    def claimed_residual_percent(self) -> float: ...
    def scenario(self) -> Scenario: ...
    def residual_percent(self, x: _StateLike) -> float:
        """|excited angle| as a percentage of the initial angle."""
    def __getnewargs__(self) -> tuple[int]: ...
    def __eq__(self, other: object, /) -> bool: ...

def paper_figures() -> list[PaperFigure]:
    """The paper's figures 2–10, in order."""

# The run functions and the CSV writer behind ``safb.simulate``, ``safb.simulate_batch``
# and ``SimulationResult.to_csv`` (``safb._results``): a run's fields as a dict.
def _simulate(scenario: Scenario, every: int, truncate: bool, max_values: int) -> dict[str, Any]: ...
def _simulate_batch(
    scenarios: Scenario | Sequence[Scenario],
    initial_states: _F64 | Sequence[Sequence[float]] | None,
    params: Sequence[Params] | None,
    every: int,
    threads: int | None,
    record: bool,
    max_values: int,
) -> dict[str, Any]: ...
def _csv(t: _F64, x: _F64, u: _F64, reference: _F64 | None, estimates: _F64, names: Sequence[str]) -> str: ...
def study_cases() -> list[str]:
    """MODEL.md §8's single-run studies, in order: S1, S2, S3, S3b, S4, S5."""

def study_scenario(case: str, *, controller: str, s5_duration: float = 600.0, airframe: str | None = None) -> Scenario:
    """Study `case` flown by `controller` ("tracking", "pid" or "paper"), on the paper's plant or on
    the rigid body of `airframe` ("paper", "crazyflie", "quadx_1kg")."""

def study_monte_carlo(
    *, controller: str, runs: int = 1000, seed: int = 6, airframe: str | None = None
) -> list[Scenario]:
    """S6: `runs` randomised hover scenarios of 10 s, scored from 8 s (on `airframe`'s rigid body if given)."""

@overload
def study_success(metrics: Mapping[str, Any]) -> bool: ...
@overload
def study_success(metrics: BatchResult | Sequence[Mapping[str, Any]]) -> list[bool]: ...
def wilson_lower(successes: int, n: int) -> float:
    """The Wilson score interval's lower bound at 95 %."""

def resolve_reference(reference: _ReferenceLike, *, initial_position: _VectorLike | None = None) -> dict[str, Any]:
    """The reference validated by the core and returned as a complete ``[reference]`` dict."""

@final
class TrackingGains:
    """The tracking law's gains (MODEL.md §6.4 by default); keywords as the
    core's fields (roll, pitch, yaw, altitude, horizontal: dicts of c1, c2,
    k_i, k_s, epsilon; adaptation_rate (10), disturbance_gamma (3), leakage,
    design_noise (4), dead_zone_factor, parameter_uncertainty,
    gravity_uncertainty, disturbance_fraction, tilt_max, thrust_to_weight,
    thrust_cap, thrust_floor, feedback_cutoff, command_filter_omega,
    command_filter_zeta). Fields read as attributes."""

    def __new__(cls, **fields: Any) -> TrackingGains: ...
    def to_dict(self) -> dict[str, Any]: ...
    def replace(self, **changes: Any) -> TrackingGains: ...
    @property
    def roll(self) -> dict[str, float]:
        """Roll: c1 10, c2 12, kI 20, ks 1, ε 0.2 (a dict of c1, c2, k_i, k_s, epsilon)."""
    @property
    def pitch(self) -> dict[str, float]:
        """Pitch: as roll."""
    @property
    def yaw(self) -> dict[str, float]:
        """Yaw: c1 4, c2 5, kI 4, ks 0.5, ε 0.2."""
    @property
    def altitude(self) -> dict[str, float]:
        """Altitude: c1 2, c2 2, kI 1, ks 0.2, ε 0.1."""
    @property
    def horizontal(self) -> dict[str, float]:
        """x and y, the outer loop (ks unused): c1 1.5, c2 1, kI 0.8."""
    @property
    def adaptation_rate(self) -> _F64:
        """r in γk = r·nk² for φ̂1…φ̂10 (10)."""
    @property
    def disturbance_gamma(self) -> _F64:
        """γ of d̂φ, d̂θ, d̂ψ (3)."""
    @property
    def design_noise(self) -> _F64:
        """The design noise σ of angle [rad], rate [rad/s], position [m], velocity [m/s] (4)."""
    @property
    def leakage(self) -> float:
        """σ [1/s], the leakage toward the nominal values."""
    @property
    def dead_zone_factor(self) -> float:
        """e2₀ = factor·√(σ_q̇² + (c1 σ_q)²)."""
    @property
    def parameter_uncertainty(self) -> float:
        """Relative uncertainty of m, Ix, Iy, Iz, Jr behind the bounds."""
    @property
    def gravity_uncertainty(self) -> float:
        """Relative uncertainty of g (bounds of φ̂9)."""
    @property
    def disturbance_fraction(self) -> float:
        """|d̂| ≤ this × the channel's authority at hover."""
    @property
    def tilt_max(self) -> float:
        """The tilt cone's half-angle [rad]."""
    @property
    def thrust_to_weight(self) -> float:
        """The thrust-to-weight ratio the law designs for (> 1)."""
    @property
    def thrust_cap(self) -> float:
        """U1 ≤ this × the maximum thrust."""
    @property
    def thrust_floor(self) -> float:
        """F_z ≥ this × m g."""
    @property
    def feedback_cutoff(self) -> float:
        """The outer loop's feedback low-pass cut-off [Hz] (0: none)."""
    @property
    def command_filter_omega(self) -> float:
        """The command filters' ωn [rad/s]."""
    @property
    def command_filter_zeta(self) -> float:
        """The command filters' damping ζ."""
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...
    def __eq__(self, other: object, /) -> bool: ...

#: A per-tick set-point: ``position`` (3) and optional ``velocity``, ``acceleration`` (3),
#: ``yaw``, ``yaw_rate``, ``yaw_accel``; or rotorpy's flat output (``x``, ``x_dot``, ``x_ddot``,
#: ``yaw``, ``yaw_dot``; other keys ignored).
_PointLike = Mapping[str, Any]

def state_from_body(
    position: _VectorLike,
    velocity: _VectorLike,
    quaternion: _VectorLike,
    body_rates: _VectorLike,
    *,
    quaternion_order: Literal["wxyz", "xyzw"] = "wxyz",
) -> _F64:
    """The 12-state (paper order, Euler-angle rates) from position, velocity, a unit quaternion, body rates."""

@final
class TrackingCommand:
    """One tick's command of the tracking law."""

    @property
    def input(self) -> _F64:
        """U1…U4."""
    @property
    def tilt_limited(self) -> bool: ...
    @property
    def thrust_capped(self) -> bool: ...
    @property
    def wrench(self) -> _F64:
        """(T [N], τx, τy, τz [N·m]) = (U1, L·U2, L·U3, U4)."""
    @property
    def collective_thrust(self) -> float:
        """U1 [N]."""
    @property
    def attitude_setpoint(self) -> _F64:
        """(φ_d, θ_d, ψ_d) [rad], Z-Y-X."""
    @property
    def attitude_setpoint_quaternion(self) -> _F64:
        """The attitude set-point as a unit quaternion (w, x, y, z), body → inertial."""
    @property
    def attitude_setpoint_quaternion_xyzw(self) -> _F64:
        """The same quaternion, (x, y, z, w)."""
    @property
    def body_rate_setpoint(self) -> _F64:
        """ω_d [rad/s]."""
    @property
    def body_acceleration_setpoint(self) -> _F64:
        """ω̇_d [rad/s²]."""

@final
class Tracking:
    """The tracking law of MODEL.md §6: 13 estimates φ̂1…φ̂10, d̂φ, d̂θ, d̂ψ."""

    def __new__(
        cls,
        *,
        params: Params | None = None,
        gains: TrackingGains | Mapping[str, Any] | None = None,
        reference: _ReferenceLike | None = None,
        dt: float = 1e-3,
        initial_position: _VectorLike | None = None,
        kinematics: Literal["small_rate", "body_rates"] = "small_rate",
    ) -> Tracking: ...
    def command(
        self, t: float, x: _StateLike, *, omega_r: float = 0.0, reference: _PointLike | None = None
    ) -> TrackingCommand:
        """U_k at t; advances the filters and reference (not the estimates); `reference` overrides this tick's."""
    def adapt(
        self,
        command: TrackingCommand,
        applied: _VectorLike | None = None,
        saturation: Actuation | bool | Mapping[str, bool] | None = None,
    ) -> None:
        """Advances the estimates with what the plant got and which channels saturated."""
    def adapt_outer_loop(
        self,
        command: TrackingCommand,
        applied_thrust: float | None = None,
        saturation: Actuation | bool | Mapping[str, bool] | None = None,
    ) -> None:
        """The altitude channel and x, y integrals alone (the attitude loop is someone else's)."""
    def update(self, t: float, x: _StateLike, *, omega_r: float = 0.0, reference: _PointLike | None = None) -> _F64:
        """command + adapt with U_k, no saturation; returns U1…U4."""
    @property
    def estimates(self) -> _F64:
        """φ̂1…φ̂10, d̂φ, d̂θ, d̂ψ (13)."""
    @estimates.setter
    def estimates(self, value: _VectorLike) -> None: ...
    @property
    def estimate_names(self) -> tuple[str, ...]: ...
    @property
    def bounds(self) -> tuple[_F64, _F64]:
        """(lower, upper) projection bounds of the 13 estimates."""
    @property
    def dead_zones(self) -> _F64:
        """e2₀ of roll, pitch, yaw, altitude."""
    @property
    def diagnostics(self) -> dict[str, Any]:
        """Errors, sliding surfaces, integrals, per-channel flags after the last tick."""
    def reference_position(self, t: float) -> _F64:
        """The unshaped reference position at t [m]."""
    def lyapunov(self, x: _StateLike, *, truth: Params | Quadrotor | _VectorLike) -> _F64:
        """V per channel (roll, pitch, yaw, altitude) against the true estimates."""
    @property
    def params(self) -> Params: ...
    @property
    def gains(self) -> TrackingGains: ...
    @property
    def reference(self) -> Any: ...
    @property
    def dt(self) -> float: ...
    @property
    def kinematics(self) -> Literal["small_rate", "body_rates"]: ...
    def __copy__(self) -> Tracking: ...
    def __deepcopy__(self, memo: Any) -> Tracking: ...
    def __reduce__(self) -> tuple[Any, ...]:
        """Refused: raises TypeError (copy.deepcopy works)."""

@final
class PidCommand:
    """One tick's command of the PX4-style cascade."""

    @property
    def input(self) -> _F64:
        """U1…U4."""
    @property
    def tilt_limited(self) -> bool: ...
    @property
    def thrust_capped(self) -> bool: ...
    @property
    def wrench(self) -> _F64:
        """(T [N], τx, τy, τz [N·m])."""
    @property
    def collective_thrust(self) -> float: ...
    @property
    def attitude_setpoint(self) -> _F64:
        """(φ_d, θ_d, ψ_d) [rad]."""
    @property
    def attitude_setpoint_quaternion(self) -> _F64:
        """(w, x, y, z)."""
    @property
    def attitude_setpoint_quaternion_xyzw(self) -> _F64:
        """(x, y, z, w)."""
    @property
    def body_rate_setpoint(self) -> _F64:
        """ω_sp [rad/s]."""
    @property
    def body_acceleration_setpoint(self) -> _F64:
        """α [rad/s²]."""

@final
class Pid:
    """The PX4-style cascaded PID of MODEL.md §7, tick by tick."""

    def __new__(
        cls,
        *,
        params: Params | None = None,
        gains: Mapping[str, Any] | None = None,
        reference: _ReferenceLike | None = None,
        dt: float = 1e-3,
        initial_position: _VectorLike | None = None,
        kinematics: Literal["small_rate", "body_rates"] = "small_rate",
    ) -> Pid: ...
    def command(
        self, t: float, x: _StateLike, *, omega_r: float = 0.0, reference: _PointLike | None = None
    ) -> PidCommand: ...
    def adapt(
        self,
        command: PidCommand,
        applied: _VectorLike | None = None,
        saturation: Actuation | bool | Mapping[str, bool] | None = None,
    ) -> None: ...
    def update(self, t: float, x: _StateLike, *, omega_r: float = 0.0, reference: _PointLike | None = None) -> _F64: ...
    @property
    def diagnostics(self) -> dict[str, Any]: ...
    def reference_position(self, t: float) -> _F64: ...
    @property
    def velocity_integral(self) -> _F64: ...
    @property
    def rate_integral(self) -> _F64: ...
    @property
    def params(self) -> Params: ...
    @property
    def gains(self) -> dict[str, Any]: ...
    @property
    def reference(self) -> Any: ...
    @property
    def dt(self) -> float: ...
    @property
    def kinematics(self) -> Literal["small_rate", "body_rates"]: ...
    def __copy__(self) -> Pid: ...
    def __deepcopy__(self, memo: Any) -> Pid: ...

# ---------------------------------------------------------------------------------------------
# Gymnasium engine (safb.gym)

_F32 = npt.NDArray[np.float32]

@final
class VecQuadrotor:
    """N scenario closed loops stepped together for one (N, 4) action array, GIL released;
    the engine of ``safb.gym`` (see its docs for spaces, reward and termination)."""

    def __new__(
        cls,
        scenarios: Scenario | Sequence[Scenario],
        num_envs: int | None = None,
        *,
        action: str = "thrust",
        residual: bool = False,
        residual_scale: float = 0.25,
        observe_error: bool = True,
        frame_skip: int = 1,
        alive_bonus: float = 1.0,
        position_weight: float = 1.0,
        velocity_weight: float = 0.1,
        effort_weight: float = 0.01,
        crash_penalty: float = 100.0,
        bounds: tuple[float, float, float] = (5.0, 5.0, 5.0),
        randomize: Mapping[str, float] | None = None,
        parallel_threshold: int = 512,
    ) -> VecQuadrotor: ...
    @property
    def num_envs(self) -> int: ...
    @property
    def obs_dim(self) -> int:
        """12, or 18 with the tracking error."""
    @property
    def step_dt(self) -> float:
        """frame_skip · dt [s]."""
    @property
    def max_episode_steps(self) -> int: ...
    def reset(self, seeds: Sequence[int]) -> _F32:
        """Starts every episode, vehicle i from seeds[i]; (N, obs_dim) float32."""
    def reset_one(self, seed: int) -> _F32:
        """Starts vehicle 0's episode; its observation."""
    def step_one(self, action: Any) -> tuple[_F32, float, bool, bool]:
        """One step of vehicle 0, no auto-reset: (obs, reward, terminated, truncated)."""
    def step(self, actions: Any) -> tuple[_F32, _F64, npt.NDArray[np.bool_], npt.NDArray[np.bool_]]:
        """One step of all N with NEXT_STEP auto-reset; the same four buffers every call."""
    def states(self) -> _F64:
        """True states (N, 12), paper order."""
    def times(self) -> _F64: ...
    def targets(self) -> _F64:
        """Unshaped reference positions (N, 3) [m]."""
    def statuses(self) -> list[str]:
        """ "running", "tilt", "ground", "out_of_bounds" or "refused" per vehicle."""
    def plant_params(self, index: int) -> Params:
        """The episode's true plant parameters of vehicle `index`."""

# ---------------------------------------------------------------------------------------------
# Real airframes (MODEL.md §9.2, §9.4)

@final
class Mix:
    """What the mixer gives for a wrench (`Airframe.mix`)."""

    @property
    def speeds_squared(self) -> _F64:
        """Ω1²…Ω4² commanded, each in [Ω²min, Ω²max] [rad²/s²]."""
    @property
    def rotor_speeds(self) -> _F64:
        """Ω1…Ω4 commanded [rad/s]."""
    @property
    def wrench(self) -> _F64:
        """The wrench those speeds deliver (T [N], τx, τy, τz [N·m])."""
    @property
    def saturation(self) -> dict[str, bool]:
        """Which axes saturated (thrust, roll, pitch, yaw)."""

@final
class Airframe:
    """A quadrotor airframe (MODEL.md §9.2): keywords as a scenario's `[airframe]` section
    (`preset` "paper", "crazyflie" or "quadx_1kg", then any field laid over it)."""

    def __new__(cls, **fields: Any) -> Airframe: ...
    def to_dict(self) -> dict[str, Any]:
        """Every field: ``Airframe(**a.to_dict()) == a``."""
    @property
    def params(self) -> Params:
        """What the paper's laws take (the arm is the largest roll lever)."""
    def tracking_gains(self) -> TrackingGains:
        """MODEL.md §9.4's tracking gains for this airframe."""
    def pid_gains(self) -> dict[str, Any]:
        """MODEL.md §9.4's PID gains for this airframe."""
    @property
    def allocation(self) -> _F64:
        """A (4, 4): (T, τx, τy, τz) = A·(Ω1², …, Ω4²)."""
    @property
    def max_thrust(self) -> float: ...
    @property
    def thrust_to_weight(self) -> float: ...
    @property
    def hover_rotor_speed(self) -> float: ...
    def mix(self, wrench: _VectorLike) -> Mix:
        """The wrench through the desaturating mixer."""
    def wrench_of(self, rotor_speeds: _VectorLike) -> _F64:
        """A·Ω² of rotor speeds Ω1…Ω4 [rad/s]."""
    def residual_speed(self, rotor_speeds: _VectorLike) -> float:
        """Ωr = Σ s_i Ω_i [rad/s]."""
    def __eq__(self, other: object, /) -> bool: ...
