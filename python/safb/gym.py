"""Gymnasium environments over the Rust closed loop (``pip install 'safb[gym]'``).

Importing ``safb.gym`` registers two environment ids::

    import gymnasium as gym
    import safb.gym

    env = gym.make("safb/Quadrotor-v0", residual=True)                    # one vehicle
    envs = gym.make_vec("safb/QuadrotorVector-v0", num_envs=1024)        # N in one Rust call

Everything numeric (action mapping, rotor map and clip, the law in residual
mode, RK4, reward, termination) runs in Rust (``safb._safb.VecQuadrotor``);
this module only wraps it in Gymnasium's classes.

**The vehicle** is a ``safb.Scenario`` (default: :func:`default_scenario`,
the tracking law holding hover at (0, 0, 1) m). A scenario without a rotor
limit gets thrust-to-weight 2 (MODEL.md §3). One env step is ``frame_skip``
ticks of the scenario's ``dt``; an episode is truncated after the scenario's
``duration``.

**Observation** (``float32`` ``Box``, unbounded): the 12-state in the paper's
order (φ, φ̇, θ, θ̇, ψ, ψ̇, z, ż, x, ẋ, y, ẏ), measured with the scenario's
noise levels (an observation stream of its own, seeded per episode), then,
with ``observe_error=True`` (default), the tracking error against the
scenario's unshaped reference at t: p − p_d (3) and v − v_d (3), 18 in all.

**Action** (``float32`` ``Box`` [-1, 1]⁴, clipped to it). With
``action="thrust"`` (default), with Ωmax the plant's rotor limit:
U1 = 2bΩmax²·(1 + a1) (a1 = 0 is half the maximum thrust, hover at
thrust-to-weight 2), U2 = bΩmax²·a2, U3 = bΩmax²·a3, U4 = 2dΩmax²·a4. With
``action="rotor_speeds"``: Ωi = Ωmax·(1 + ai)/2. Either goes through the
core's rotor map and clip (the plant flies what the clipped rotors give).

**Residual mode** (``residual=True``): the scenario's law (``"paper"``,
``"tracking"`` or ``"pid"``) flies, and the action adds to its command
before the rotor map: ΔU = residual_scale·(2bΩmax²·a1, bΩmax²·a2, bΩmax²·a3,
2dΩmax²·a4), or with ``action="rotor_speeds"`` ΔΩi² = residual_scale·Ωmax²/2·ai.
The law adapts on what the rotors deliver. A zero action is the plain law:
the same states as ``safb.simulate`` of the scenario.

**Reward** per step, at the state after it, with e_p = p − p_d, e_v = v − v_d
(true state, unshaped reference) and the clipped action a::

    r = alive_bonus − position_weight·‖e_p‖ − velocity_weight·‖e_v‖
        − effort_weight·‖a‖²/4 − crash_penalty·[terminated]

(defaults 1, 1, 0.1, 0.01, 100).

**Termination** (``info["termination"]`` says which): ``"tilt"`` —
cos φ cos θ below ``MIN_COS_TILT`` = 0.01, the floor below which every law
refuses; ``"ground"`` — z ≤ 0; ``"out_of_bounds"`` — |x| > bx, |y| > by or
z > bz for ``bounds=(bx, by, bz)`` (default 5 m each); ``"refused"`` — the
core refused a tick (a non-finite state, or the law cannot command).
**Truncation**: t reaches the scenario's duration.

**Domain randomisation** (``randomize={...}``, per episode, from the episode's
seed; each key a half-width of a uniform draw): ``mass``, ``arm_length``,
``inertia`` (Ix, Iy, Iz each), ``rotor_inertia``, ``thrust_factor``,
``drag_factor`` — relative (value·(1 + f·u), f < 1, the plant only: the law
keeps the nominal values; the rotor limit Ωmax stays, unless the scenario sets
``plant.thrust_to_weight``, which then holds the maximum thrust instead); ``force`` [N] and
``torque`` [N·m] added to the scenario's constant disturbance per axis; ``noise`` — the noise levels scaled
by (1 + f·u), f ≤ 1; ``attitude`` [rad], ``position`` [m], ``velocity``
[m/s] added to the initial state. With ``randomize`` given, the seeds of the
scenario's noise and gust are drawn per episode too; without it the scenario
flies exactly as written.

**Seeding**: ``reset(seed=s)`` seeds ``np_random``, which draws the episode's
seed for Rust. The vector env's sub-env i draws from ``seed + i`` like
Gymnasium's ``SyncVectorEnv`` (its first episodes equal N single envs
reset with those seeds); later episodes are seeded from each vehicle's own
stream in Rust.

**The vector env** steps N vehicles in one Rust call with the GIL released
(rayon from ``parallel_threshold`` vehicles up, default 512: below it the
serial loop is faster on a shared 2-core machine). Auto-reset follows
Gymnasium 1.x's default ``AutoresetMode.NEXT_STEP``: after a sub-env
terminates or truncates, the next ``step`` ignores its action, resets it and
returns the new episode's first observation with reward 0 and both flags
False. ``copy=True`` (default) returns fresh arrays; ``copy=False`` returns
the engine's buffers, overwritten by the next step.

**Rendering**: ``render_mode="rgb_array"`` draws a top view (x–y, the
vehicle's arms rotated by ψ, its trail, the reference, altitude in the
title) with matplotlib (``pip install 'safb[plot]'``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

try:
    import gymnasium
    from gymnasium import spaces
    from gymnasium.vector import AutoresetMode, VectorEnv
    from gymnasium.vector.utils import batch_space
except ImportError:  # pragma: no cover - exercised only without the extra
    raise ImportError("safb.gym needs gymnasium: install the extra with pip install 'safb[gym]'") from None

from safb._safb import Scenario, VecQuadrotor

__all__ = ["QuadrotorEnv", "QuadrotorVectorEnv", "default_scenario"]

_SEED_BOUND = 2**63


def default_scenario() -> Scenario:
    """The tracking law holding hover at (0, 0, 1) m for 10 s at 1 kHz (thrust-to-weight 2)."""
    x0 = np.zeros(12)
    x0[6] = 1.0
    return Scenario(controller="tracking", initial_state=x0)


def _episode_seed(rng: np.random.Generator) -> int:
    return int(rng.integers(0, _SEED_BOUND))


def _spaces(obs_dim: int) -> tuple[spaces.Box, spaces.Box]:
    observation = spaces.Box(-np.inf, np.inf, shape=(obs_dim,), dtype=np.float32)
    action = spaces.Box(-1.0, 1.0, shape=(4,), dtype=np.float32)
    return observation, action


def _check_options(options: dict | None) -> None:
    if options:
        raise ValueError(f"reset options are not supported; got {sorted(options)}")


class _TopView:
    """The rgb_array renderer: one matplotlib figure, reused."""

    def __init__(self, bounds: Sequence[float]) -> None:
        try:
            import matplotlib

            matplotlib.use("Agg", force=False)
            from matplotlib.backends.backend_agg import FigureCanvasAgg
            from matplotlib.figure import Figure
        except ImportError as e:
            raise ImportError("render_mode='rgb_array' needs matplotlib: pip install 'safb[plot]'") from e
        self.fig = Figure(figsize=(4, 4), dpi=80)
        self.canvas = FigureCanvasAgg(self.fig)
        self.ax = self.fig.add_subplot(1, 1, 1)
        self.bounds = bounds

    def draw(self, x: np.ndarray, target: np.ndarray, trail: np.ndarray, arm: float) -> np.ndarray:
        ax = self.ax
        ax.clear()
        bx, by = self.bounds[0], self.bounds[1]
        ax.set_xlim(-bx, bx)
        ax.set_ylim(-by, by)
        ax.set_aspect("equal")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        px, py, psi = x[8], x[10], x[4]
        if len(trail):
            ax.plot(trail[:, 0], trail[:, 1], color="0.6", lw=1)
        ax.plot([target[0]], [target[1]], "x", color="tab:red", ms=8)
        c, s = np.cos(psi), np.sin(psi)
        scale = max(arm * 4.0, 0.02 * max(bx, by))
        for (dx, dy), color in (((1, 0), "tab:blue"), ((0, 1), "tab:blue"), ((-1, 0), "k"), ((0, -1), "k")):
            ax.plot([px, px + scale * (c * dx - s * dy)], [py, py + scale * (s * dx + c * dy)], color=color, lw=2)
        ax.set_title(f"z = {x[6]:.2f} m (target {target[2]:.2f} m)")
        self.canvas.draw()
        return np.asarray(self.canvas.buffer_rgba())[..., :3].copy()


class QuadrotorEnv(gymnasium.Env):
    """``safb/Quadrotor-v0``: one vehicle (see the module docs for the spaces, reward and options).

    Args:
        scenario: the vehicle, law, reference, disturbance and noise (default: :func:`default_scenario`).
        render_mode: None or ``"rgb_array"``.
        **options: keyword options of ``safb._safb.VecQuadrotor`` — ``action``, ``residual``,
            ``residual_scale``, ``observe_error``, ``frame_skip``, ``alive_bonus``, ``position_weight``,
            ``velocity_weight``, ``effort_weight``, ``crash_penalty``, ``bounds``, ``randomize``.
            An unknown option is a ``TypeError`` naming it; a bad value a ``ValueError`` naming it.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(self, scenario: Scenario | None = None, render_mode: str | None = None, **options: Any) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode is {render_mode!r}: it must be None or 'rgb_array'")
        if "parallel_threshold" in options or "num_envs" in options:
            raise TypeError("QuadrotorEnv takes no num_envs or parallel_threshold (one vehicle)")
        self.scenario = default_scenario() if scenario is None else scenario
        self._core = VecQuadrotor(self.scenario, 1, **options)
        self.observation_space, self.action_space = _spaces(self._core.obs_dim)
        self.render_mode = render_mode
        self._bounds = options.get("bounds", (5.0, 5.0, 5.0))
        self._view: _TopView | None = None
        self._trail: list = []
        self._step = self._core.step_one

    @property
    def core(self) -> VecQuadrotor:
        """The Rust engine (one vehicle)."""
        return self._core

    @property
    def state(self) -> np.ndarray:
        """The true state x (12,), float64, paper order."""
        return self._core.states()[0]

    @property
    def dt(self) -> float:
        """The time one step advances [s]."""
        return self._core.step_dt

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        _check_options(options)
        obs = self._core.reset_one(_episode_seed(self.np_random))
        self._trail = []
        return obs, {}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict]:
        obs, reward, terminated, truncated = self._step(action)
        if self.render_mode is not None:
            x = self._core.states()[0]
            self._trail.append((x[8], x[10]))
        if terminated:
            return obs, reward, terminated, truncated, {"termination": self._core.statuses()[0]}
        return obs, reward, terminated, truncated, {}

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gymnasium.logger.warn("render() called without a render_mode; make the env with render_mode='rgb_array'")
            return None
        if self._view is None:
            self._view = _TopView(self._bounds)
        arm = self._core.plant_params(0).arm_length
        return self._view.draw(self.state, self._core.targets()[0], np.asarray(self._trail).reshape(-1, 2), arm)

    def close(self) -> None:
        self._view = None


class QuadrotorVectorEnv(VectorEnv):
    """``safb/QuadrotorVector-v0``: N vehicles stepped in one Rust call (see the module docs).

    Args:
        num_envs: N.
        scenario: one scenario for all, or a sequence of N (default: :func:`default_scenario`).
        copy: return fresh arrays from ``step`` (default) or the engine's reused buffers.
        render_mode: None or ``"rgb_array"`` (a top view of vehicle 0).
        parallel_threshold: rayon from this many vehicles up (serial below).
        **options: as :class:`QuadrotorEnv`.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50, "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        num_envs: int = 1,
        scenario: Scenario | Sequence[Scenario] | None = None,
        *,
        copy: bool = True,
        render_mode: str | None = None,
        parallel_threshold: int = 512,
        **options: Any,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode is {render_mode!r}: it must be None or 'rgb_array'")
        options.pop("max_episode_steps", None)  # gymnasium.make_vec passes the spec's; the scenario's duration rules
        self.scenario = default_scenario() if scenario is None else scenario
        self._core = VecQuadrotor(self.scenario, num_envs, parallel_threshold=parallel_threshold, **options)
        self.num_envs = self._core.num_envs
        self.single_observation_space, self.single_action_space = _spaces(self._core.obs_dim)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.render_mode = render_mode
        self.copy = copy
        self._bounds = options.get("bounds", (5.0, 5.0, 5.0))
        self._view: _TopView | None = None

    @property
    def core(self) -> VecQuadrotor:
        """The Rust engine."""
        return self._core

    @property
    def states(self) -> np.ndarray:
        """The true states (N, 12), float64, paper order."""
        return self._core.states()

    def reset(self, *, seed: int | Sequence[int] | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        _check_options(options)
        if seed is None or isinstance(seed, (int, np.integer)):
            super().reset(seed=None if seed is None else int(seed))
            if seed is None:
                seeds = [_episode_seed(self.np_random) for _ in range(self.num_envs)]
            else:
                seeds = [
                    _episode_seed(gymnasium.utils.seeding.np_random(int(seed) + i)[0]) for i in range(self.num_envs)
                ]
        else:
            seed = list(seed)
            if len(seed) != self.num_envs:
                raise ValueError(f"seed has {len(seed)} entries: expected num_envs = {self.num_envs}")
            seeds = [_episode_seed(gymnasium.utils.seeding.np_random(int(s))[0]) for s in seed]
        return self._core.reset(seeds), {}

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
        obs, reward, terminated, truncated = self._core.step(actions)
        if self.copy:
            return obs.copy(), reward.copy(), terminated.copy(), truncated.copy(), {}
        return obs, reward, terminated, truncated, {}

    def render(self) -> tuple | None:
        if self.render_mode is None:
            return None
        if self._view is None:
            self._view = _TopView(self._bounds)
        arm = self._core.plant_params(0).arm_length
        frame = self._view.draw(self._core.states()[0], self._core.targets()[0], np.zeros((0, 2)), arm)
        return (frame,)

    def close_extras(self, **kwargs: Any) -> None:
        self._view = None


gymnasium.register(
    id="safb/Quadrotor-v0", entry_point="safb.gym:QuadrotorEnv", vector_entry_point="safb.gym:QuadrotorVectorEnv"
)
gymnasium.register(id="safb/QuadrotorVector-v0", vector_entry_point="safb.gym:QuadrotorVectorEnv")
