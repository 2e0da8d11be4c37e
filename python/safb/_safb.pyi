"""Type stubs of the Rust extension `safb._safb` (re-exported by `safb`).

Arrays are float64 numpy arrays. States are in the paper's order x1…x12 =
(φ, φ̇, θ, θ̇, ψ, ψ̇, z, ż, x, ẋ, y, ẏ); inputs U1…U4 = (thrust [N],
roll force [N], pitch force [N], yaw moment [N·m]); estimates φ̂1…φ̂10.
"""

from __future__ import annotations

import os
from typing import Any, Sequence, Union, final

import numpy as np
import numpy.typing as npt

__version__: str
__all__ = [
    "Actuation",
    "AdaptiveBackstepping",
    "BatchResult",
    "Command",
    "Gains",
    "PaperFigure",
    "Params",
    "Quadrotor",
    "SafbError",
    "Scenario",
    "Setpoint",
    "SimulationResult",
    "State",
    "__version__",
    "paper_figures",
    "simulate",
    "simulate_batch",
]

_F64 = npt.NDArray[np.float64]
#: A float64 array (any strides) or a sequence of floats of the stated length.
_VectorLike = Union[npt.NDArray[np.float64], Sequence[float]]
#: A `State`, or a 12-vector in the paper's order.
_StateLike = Union["State", _VectorLike]
_PathLike = Union[str, "os.PathLike[str]"]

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
    def actuate(self, u: _VectorLike) -> Actuation:
        """Command → squared speeds → clip → what the plant really gets."""
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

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
    def update(self, x: _StateLike, omega_r: float = 0.0) -> _F64:
        """U_k from x_k and Ωr_k, then the estimates advanced with U_k; U1…U4."""
    def command(self, x: _StateLike, omega_r: float = 0.0) -> Command:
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

@final
class Scenario:
    """A closed-loop run described; validated on construction."""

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
    ) -> Scenario: ...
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
        """"roll", "pitch" or "yaw"."""
    @property
    def angle_name(self) -> str:
        """"phi", "theta" or "psi"."""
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

def paper_figures() -> list[PaperFigure]:
    """The paper's figures 2–10, in order."""

@final
class SimulationResult:
    """One run's recorded rows (R = N + 1 with every tick recorded)."""

    def __new__(
        cls,
        *,
        t: _F64,
        k: npt.NDArray[np.int64],
        x: _F64,
        u: _F64,
        estimates: _F64,
        omega_r: _F64,
        saturated: npt.NDArray[np.bool_],
    ) -> SimulationResult: ...
    @property
    def t(self) -> _F64:
        """t_k [s], shape (R,)."""
    @property
    def k(self) -> npt.NDArray[np.int64]:
        """Tick indices, shape (R,)."""
    @property
    def x(self) -> _F64:
        """x_k in the paper's order, shape (R, 12)."""
    @property
    def u(self) -> _F64:
        """Ū_k applied over [t_k, t_k + dt), shape (R, 4)."""
    @property
    def estimates(self) -> _F64:
        """φ̂_k that U_k was computed with, shape (R, 10)."""
    @property
    def omega_r(self) -> _F64:
        """Ωr_k [rad/s], shape (R,)."""
    @property
    def saturated(self) -> npt.NDArray[np.bool_]:
        """Whether the rotors clipped U_k, shape (R,)."""
    @property
    def final_state(self) -> State: ...
    def to_csv(self, path: _PathLike | None = None) -> str | None:
        """The reproduction CSV: to `path`, or returned when `path` is None."""
    def __len__(self) -> int: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

@final
class BatchResult:
    """M runs stacked: `t`, `k` (R,); `x` (M, R, 12); `u` (M, R, 4);
    `estimates` (M, R, 10); `omega_r`, `saturated` (M, R)."""

    def __new__(
        cls,
        *,
        t: _F64,
        k: npt.NDArray[np.int64],
        x: _F64,
        u: _F64,
        estimates: _F64,
        omega_r: _F64,
        saturated: npt.NDArray[np.bool_],
    ) -> BatchResult: ...
    @property
    def t(self) -> _F64: ...
    @property
    def k(self) -> npt.NDArray[np.int64]: ...
    @property
    def x(self) -> _F64: ...
    @property
    def u(self) -> _F64: ...
    @property
    def estimates(self) -> _F64: ...
    @property
    def omega_r(self) -> _F64: ...
    @property
    def saturated(self) -> npt.NDArray[np.bool_]: ...
    def __len__(self) -> int: ...
    def __getitem__(self, i: int, /) -> SimulationResult: ...
    def __getnewargs_ex__(self) -> tuple[tuple[()], dict[str, Any]]: ...

def simulate(scenario: Scenario, *, every: int = 1) -> SimulationResult:
    """Run a scenario in Rust (GIL released). Records ticks 0, every, 2·every, …
    and always the final tick N."""

def simulate_batch(
    scenarios: Scenario | Sequence[Scenario],
    *,
    initial_states: _F64 | Sequence[Sequence[float]] | None = None,
    params: Sequence[Params] | None = None,
    every: int = 1,
    threads: int | None = None,
) -> BatchResult:
    """Run M scenarios in parallel (rayon, GIL released): one scenario with
    M `initial_states` (M, 12) and/or M `params`, or a sequence of M
    scenarios (sharing dt and duration). `threads=None` uses every core."""
