"""safb: adaptive backstepping control of quadrotor UAVs.

A thin Python face over the Rust core (``safb-core``): every model
evaluation, control law and integration step runs in Rust. Arrays are
float64; states are in the paper's order x1…x12 =
(φ, φ̇, θ, θ̇, ψ, ψ̇, z, ż, x, ẋ, y, ẏ), inputs U1…U4, estimates φ̂1…φ̂10.
Inertial frame z up, Euler angles Z-Y-X, SI units.

Quick start::

    import safb
    result = safb.simulate(safb.Scenario.paper(2))   # φ(0) = 0.1 rad, 10 s at 1 kHz
    result.t.shape, result.x.shape                   # (10001,), (10001, 12)

The tracking law (MODEL.md §6) on a reference from ``safb.reference``::

    s = safb.Scenario(controller="tracking", reference=safb.reference.Figure8(), duration=20.0)
    r = safb.simulate(s)      # r.estimates (20001, 13), r.estimate_names, r.reference (20001, 3)
    r.metrics["position_rms"] # every run is scored in Rust as it goes (MODEL.md §8);
    safb.METRIC_FIELDS        # each score's (name, SI unit, kind), the core's table

Gymnasium environments (``pip install 'safb[gym]'``): ``import safb.gym`` registers
``safb/Quadrotor-v0`` and ``safb/QuadrotorVector-v0`` (see ``safb.gym``'s docs).

The studies of MODEL.md §8 (``safb study`` on the command line)::

    s = safb.study.scenario("S3", controller="pid")   # "tracking", "pid" or "paper"
    safb.study.run(out="study", quick=True)           # STUDY.md, study.json, CSVs, PNGs

Parameter sweeps and Monte Carlo, locally or on Dask (``pip install "safb[dask]"``)::

    df = safb.sweep(s, grid={"plant.mass": [0.6, 0.8]}, samples={"noise.angle": ("uniform", 0, 0.01)}, n_samples=50)
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import numpy as np
import numpy.typing as npt

from safb import reference
from safb._results import BatchResult, SimulationResult
from safb._safb import (
    METRIC_FIELDS,
    Actuation,
    AdaptiveBackstepping,
    Airframe,
    Command,
    Gains,
    Mix,
    PaperFigure,
    Params,
    Pid,
    PidCommand,
    Quadrotor,
    SafbError,
    Scenario,
    Setpoint,
    State,
    Tracking,
    TrackingCommand,
    TrackingGains,
    __version__,
    _simulate,
    _simulate_batch,
    paper_figures,
    resolve_reference,
    state_from_body,
)

#: The paper's state order, x1…x12, as names.
STATE_NAMES: tuple[str, ...] = (
    "phi",
    "phi_dot",
    "theta",
    "theta_dot",
    "psi",
    "psi_dot",
    "z",
    "z_dot",
    "x",
    "x_dot",
    "y",
    "y_dot",
)
#: The inputs U1…U4, as names.
INPUT_NAMES: tuple[str, ...] = ("thrust", "roll_force", "pitch_force", "yaw_moment")


def simulate(
    scenario: Scenario,
    *,
    every: int = 1,
    on_error: Literal["raise", "truncate"] = "raise",
    max_values: int = 200_000_000,
) -> SimulationResult:
    """Runs a scenario's closed loop in Rust (GIL released) and returns its recorded rows.

    Parameters
    ----------
    scenario : Scenario
        The run: parameters, law, initial state, set-points, duration, dt.
    every : int, default 1
        Record ticks 0, every, 2·every, … and always the final tick N.
    on_error : {"raise", "truncate"}, default "raise"
        What a tick that fails (the law tumbling, the state leaving the floats)
        does: "raise" raises `SafbError`; "truncate" returns the rows recorded
        before it, with `result.stopped` saying where and why.
    max_values : int, default 200000000
        The most values the recording may hold (2·10⁸ float64s, about 1.6 GB); a
        larger recording is refused before anything is allocated.

    Returns
    -------
    SimulationResult
        The recorded rows, time-major: row r of `t` (R,), `x` (R, 12), `u` (R, 4),
        `estimates` (R, E), `reference` (R, 3) or None, `quaternion` (R, 4) and
        `body_rates` (R, 3) or None (a rigid body only), `attitude_setpoint` (R, 3)
        or None, `omega_r` (R,) and `saturated` (R,) is tick `k[r]`; every run is
        scored (`metrics`).

    Raises
    ------
    SafbError
        A tick failed, with ``on_error="raise"``.
    ValueError
        `every` or `max_values` below 1, another `on_error`, or a recording over
        `max_values` values.
    MemoryError
        The recording does not fit in memory.
    KeyboardInterrupt
        Ctrl-C during the run (checked every few milliseconds).
    """
    if on_error not in ("raise", "truncate"):
        raise ValueError(f'on_error is {on_error!r}: it must be "raise" or "truncate"')
    return SimulationResult._of_run(_simulate(scenario, every, on_error == "truncate", max_values))


def simulate_batch(
    scenarios: Scenario | Sequence[Scenario],
    *,
    initial_states: npt.NDArray[np.float64] | Sequence[Sequence[float]] | None = None,
    params: Sequence[Params] | None = None,
    every: int = 1,
    threads: int | None = None,
    record: bool = True,
    max_values: int = 200_000_000,
) -> BatchResult:
    """Runs M scenarios in parallel in Rust (rayon, GIL released) and stacks their
    recorded rows.

    The M runs are one scenario with M `initial_states` and/or M `params`, or a
    sequence of M scenarios (or one, broadcast). They must share dt, duration and
    the law (a batch of one law has one estimate width); mixing laws is refused.
    Every run is scored (`metrics`, one dict per run).

    Parameters
    ----------
    scenarios : Scenario or sequence of Scenario
        One scenario (broadcast to M runs) or M of them.
    initial_states : array_like of shape (M, 12), optional
        Each run's x_0 in the paper's order, replacing the scenario's.
    params : sequence of Params, optional
        Each run's parameters, replacing the scenario's.
    every : int, default 1
        Record ticks 0, every, 2·every, … and always the final tick N.
    threads : int, optional
        The worker threads, at most 4 × the cores; None uses every core.
    record : bool, default True
        False keeps no rows (every array has 0 rows), only the scores: a Monte
        Carlo's path.
    max_values : int, default 200000000
        The most values the recording may hold; a larger one is refused before it
        is allocated.

    Returns
    -------
    BatchResult
        The runs stacked, run-major then time-major: `x[i, r]` is run i at tick
        `k[r]`; `t` and `k` (R,) are shared.

    Raises
    ------
    SafbError
        A run's tick failed (the message names the run).
    ValueError
        Lengths that disagree, runs that differ in dt, duration or law, an empty
        batch, more than 1048576 runs (`MAX_BATCH_RUNS`), `threads` out of range,
        or a recording over `max_values` values.
    TypeError
        `scenarios` or `params` of the wrong type.
    MemoryError
        The recording does not fit in memory.
    KeyboardInterrupt
        Ctrl-C: every run stops within milliseconds.
    """
    fields = _simulate_batch(scenarios, initial_states, params, every, threads, record, max_values)
    return BatchResult._of_run(fields)


__all__ = [
    "METRIC_FIELDS",
    "Actuation",
    "AdaptiveBackstepping",
    "Airframe",
    "BatchResult",
    "Command",
    "Gains",
    "INPUT_NAMES",
    "Mix",
    "PaperFigure",
    "Params",
    "Pid",
    "PidCommand",
    "Quadrotor",
    "STATE_NAMES",
    "SafbError",
    "Scenario",
    "Setpoint",
    "SimulationResult",
    "State",
    "Tracking",
    "TrackingCommand",
    "TrackingGains",
    "__version__",
    "paper_figures",
    "reference",
    "resolve_reference",
    "simulate",
    "simulate_batch",
    "state_from_body",
    "study",
    "sweep",
]

# After the names above: safb.study uses them.
# safb.sweep is a callable module: safb.sweep(scenario, grid=...) (needs the dask extra to run).
from safb import study, sweep  # noqa: E402
