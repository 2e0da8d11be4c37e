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

from safb import reference
from safb._safb import (
    METRIC_FIELDS,
    Actuation,
    AdaptiveBackstepping,
    Airframe,
    BatchResult,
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
    SimulationResult,
    State,
    Tracking,
    TrackingCommand,
    TrackingGains,
    __version__,
    paper_figures,
    resolve_reference,
    simulate,
    simulate_batch,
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
    "sweeps",
]

# After the names above: safb.study and safb.sweeps use them.
# safb.sweep(scenario, grid=...) is the function of the module safb.sweeps (needs the dask extra to run).
from safb import study, sweeps  # noqa: E402
from safb.sweeps import sweep  # noqa: E402
