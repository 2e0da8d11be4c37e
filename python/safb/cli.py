"""The ``safb`` command line.

``safb reproduce [--out DIR]``
    Runs the paper's nine scenarios (figures 2–10) and writes, per figure,
    ``figNN.csv`` (the format of the Rust ``reproduce`` example) and
    ``figNN.png`` (with matplotlib, ``pip install safb[plot]``), then
    ``summary.md``, the table of residuals beside the paper's claims, which
    it also prints.

``safb simulate CONFIG [--csv FILE] [--plot [FILE]] [--every K]``
    Runs a scenario file (TOML or JSON; see ``safb.Scenario.load``), any
    law. ``--csv`` writes ``t,x1…x12,U1…U4``, then ``ref_x,ref_y,ref_z``
    when the law tracks a reference, then the estimates by name.
    It prints the law (with its gains or its reference) and the scores that
    apply to the reference: settling and overshoot for a step, the lag for
    a trajectory (circle, figure-8, Lissajous, samples). ``--plot`` saves
    (or, without FILE, shows) 4 × 3 panels: position against the reference,
    the top view, the position error on a log axis, attitude, velocities,
    angular rates, thrust U1, U2…U4, rotor speeds with their limit Ωmax,
    the estimates over their true values, the disturbance estimates (or
    Ωr), and the ticks whose rotors clipped. Every output path is checked
    before the run.

``safb study [--out DIR] [--quick] [--airframe NAME|all]``
    Runs the studies S1–S8 and S3b of MODEL.md §8 for the tracking law,
    the PID and the paper's law (``safb.study``): prints the table and
    writes ``DIR/STUDY.md``, ``DIR/study.json``, ``DIR/S1.csv`` … and one
    PNG per scenario. ``--quick``: S5 lasts 60 s and S6 has 100 runs.
    ``--airframe``: on that airframe's rigid body (MODEL.md §9), or
    ``all``: the paper's plant and every airframe, a table each.

``safb sweep SWEEP.toml --out FILE [--scheduler ADDRESS]``
    A parameter grid and Monte Carlo (``safb.sweep``), locally or on a Dask
    cluster, one row of inputs and scores per run, to ``.parquet`` or ``.csv``.

Every file is written under a temporary name in its directory and renamed
into place when complete (``safb._files``), summaries last: an interrupted
run (Ctrl-C, SIGTERM) leaves no cut-short file under a final name.

Everything numeric runs in the Rust core; this module only arranges files.
"""

from __future__ import annotations

import argparse
import math
import os
import signal
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

import safb
from safb._files import atomic_write, check_out_dir, same_file, write_text

#: A state's column in the paper's order, by name (``safb.STATE_NAMES``).
_COLUMN = {name: i for i, name in enumerate(safb.STATE_NAMES)}
#: The attitude's angles, the channels the paper's figures excite (the core's spelling):
#: name -> (symbol, channel), in the state's order.
_ATTITUDE = {f.angle_name: (f.symbol, f.channel) for f in sorted(safb.paper_figures(), key=lambda f: f.state_index)}
_PLOT_HINT = (
    "matplotlib is not installed: install it with `pip install 'safb[plot]'` (from a clone: `pip install '.[plot]'`)"
)


def _pyplot(interactive: bool = False) -> Any | None:
    """matplotlib.pyplot (on the Agg backend unless `interactive`), or None when matplotlib is missing."""
    try:
        import matplotlib
    except ImportError:
        return None
    if not interactive:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _num(v: float) -> str:
    return f"{v:g}"


def gains_label(gains: safb.Gains) -> str:
    """The gains the paper's law uses (c2, c4, c6, c8 and γ1…γ10), as text."""
    c = gains.c
    rate = ", ".join(f"c{i} = {_num(c[i - 1])}" for i in (2, 4, 6, 8))
    gamma = gains.gamma
    if np.all(gamma == gamma[0]):
        adapt = f"γ1…γ10 = {_num(gamma[0])}"
    else:
        adapt = "γ = [" + ", ".join(_num(g) for g in gamma) + "]"
    return f"{rate}; {adapt}"


def plot_figure(plt: Any, fig: safb.PaperFigure, result: safb.SimulationResult, path: Path) -> None:
    """The excited angle against time, like the paper's figure."""
    symbol = fig.symbol
    scenario = fig.scenario()
    f, ax = plt.subplots(figsize=(7.0, 4.2), dpi=110)
    ax.plot(result.t, result.x[:, fig.state_index], color="C0", lw=1.8, label=f"{symbol}(t)")
    ax.axhline(0.0, color="0.5", lw=0.8, ls="--", label="set-point")
    ax.set_xlabel("time t [s]")
    ax.set_ylabel(f"{fig.channel} angle {symbol} [rad]")
    ax.set_xlim(result.t[0], result.t[-1])
    ax.set_title(f"Figure {fig.figure}: {fig.channel} regulation from {symbol}(0) = {_num(fig.initial_angle)} rad")
    residual = fig.residual_percent(result.final_state)
    ax.text(
        0.98,
        0.95,
        f"{gains_label(scenario.gains)}\ndt = {_num(scenario.dt * 1e3)} ms, residual at "
        f"{_num(result.t[-1])} s: {residual:.3f} % (paper: {_num(fig.claimed_residual_percent)} %)",
        transform=ax.transAxes,
        ha="right",
        va="top",
        fontsize=8,
        bbox={"boxstyle": "round", "fc": "white", "ec": "0.8"},
    )
    ax.grid(True, alpha=0.3)
    ax.legend(loc="center right", fontsize=8)
    f.tight_layout()
    atomic_write(path, lambda p: f.savefig(p, format="png"))
    plt.close(f)


def summary_table(rows: Sequence[tuple]) -> str:
    """The residual table, in the Rust ``reproduce`` example's layout."""
    lines = [
        "| figure | initial condition | residual at 10 s [% of initial] | paper's claim [%] |",
        "|---|---|---|---|",
    ]
    for fig, residual in rows:
        symbol = fig.symbol
        lines.append(
            f"| {fig.figure} | {symbol}(0) = {fig.initial_angle!r} rad | {residual:.4f} | "
            f"{_num(fig.claimed_residual_percent)} |"
        )
    return "\n".join(lines)


def reproduce(out: Path) -> int:
    check_out_dir(out)
    out.mkdir(parents=True, exist_ok=True)
    plt = _pyplot()
    rows = []
    for fig in safb.paper_figures():
        result = safb.simulate(fig.scenario())
        atomic_write(out / f"fig{fig.figure:02d}.csv", result.to_csv)
        if plt is not None:
            plot_figure(plt, fig, result, out / f"fig{fig.figure:02d}.png")
        rows.append((fig, fig.residual_percent(result.final_state)))
    table = summary_table(rows)
    summary = (
        "# safb: the paper's figures 2–10, reproduced\n\n"
        "Each run: the paper's Table 1, all estimates starting at their true values, "
        "γ1…γ10 = 0.01, set-points zero, 10 s at dt = 1 ms (MODEL.md §5). The residual is "
        "|angle(10 s)| as a percentage of the initial angle.\n\n"
        f"{table}\n\n"
        "Every excited channel has c = 2 with unit position gain, so the law as printed gives the "
        "same residual for all nine figures; the paper's 0.4 % / 0.1 % split does not follow "
        "from its own law (MODEL.md §5). The numbers are what the law gives, not tuned to the paper's.\n"
    )
    write_text(out / "summary.md", summary)
    print(table)
    what = "fig02.csv … fig10.csv" + (", fig02.png … fig10.png" if plt is not None else "")
    print(f"\nwrote {what} and summary.md to {out}")
    if plt is None:
        print(f"PNG figures skipped: {_PLOT_HINT}", file=sys.stderr)
    return 0


#: The reference kinds that are trajectories (scored by tracking error and lag); the others are steps.
TRAJECTORY_KINDS = frozenset({"circle", "figure8", "lissajous", "samples"})
#: The smallest position error drawn on the log axis [m]: below it the curve is floored, and the axis says so.
ERROR_FLOOR = 1e-6


def reference_kind(scenario: safb.Scenario) -> str:
    """What a run is scored against: ``"trajectory"`` for a circle, figure-8,
    Lissajous or sampled reference, else ``"step"`` (set-points, waypoints,
    the paper law's set-points)."""
    if scenario.controller == "paper":
        return "step"
    return "trajectory" if scenario.reference.kind in TRAJECTORY_KINDS else "step"


def law_label(scenario: safb.Scenario) -> str:
    """The law a scenario flies, with its gains (the paper law's) or its reference."""
    if scenario.controller == "paper":
        return f"paper law, gains: {gains_label(scenario.gains)}"
    if scenario.controller == "tracking":
        return f"tracking law, reference: {scenario.reference!r}"
    return f"PID (MODEL.md §7), gains: {pid_gains_label(scenario.pid_gains)}; reference: {scenario.reference!r}"


#: The PID's gains shown in a summary, in the cascade's order (``Scenario.pid_gains`` holds the limits too).
_PID_GAINS = ("position_p", "velocity_p", "velocity_i", "velocity_d", "attitude_p", "rate_p", "rate_i", "rate_d")


def pid_gains_label(gains: dict[str, Any]) -> str:
    """The PID's gains per stage (x, y, z or roll, pitch, yaw), as text."""
    return ", ".join(f"{k} {'/'.join(_num(v) for v in gains[k])}" for k in _PID_GAINS if k in gains)


def position_error(result: safb.SimulationResult) -> np.ndarray | None:
    """|p − p_ref| per recorded row [m], None without a reference."""
    if result.reference is None:
        return None
    position = [_COLUMN[name] for name in ("x", "y", "z")]
    return np.linalg.norm(result.x[:, position] - result.reference, axis=1)


def _zoom(ax: Any, values: np.ndarray) -> None:
    """The y range of the middle 98 % of `values` (so a start-up transient does not flatten
    the rest), the title saying so, with the full range, when the range cuts peaks off."""
    if values.size == 0 or not np.all(np.isfinite(values)):
        return
    low, high = np.percentile(values, [1.0, 99.0])
    pad = 0.15 * (high - low) or 0.1 * max(abs(low), abs(high), 1e-9)
    low, high = low - pad, high + pad
    if values.min() < low or values.max() > high:
        ax.set_ylim(low, high)
        ax.set_title(
            f"{ax.get_title()} (y: 98 % of rows; full range {values.min():.3g} … {values.max():.3g})", fontsize=9
        )


def run_figure(plt: Any, scenario: safb.Scenario, result: safb.SimulationResult, title: str) -> Any:
    """The figure of one run, 4 × 3 panels, each titled: position against the
    reference, top view, position error (log), attitude φ, θ, ψ (with
    the commanded φ_d, θ_d dashed), velocities, angular rates, thrust U1, U2…U4, rotor speeds
    with their limit Ωmax, the estimates over their true values (or a note
    when the law has none), the disturbance estimates or Ωr, and the
    clipped-rotor ticks."""
    t, x = result.t, result.x
    ref = result.reference
    plant = safb.Quadrotor(scenario.plant_params)
    # A trajectory's rates and inputs zoom past the start from rest; a step's transient is the point.
    zoom = reference_kind(scenario) == "trajectory"
    f, axes = plt.subplots(4, 3, figsize=(15.0, 13.0), dpi=100, sharex=False)
    panels = {
        name: ax
        for name, ax in zip(
            (
                "position",
                "top view",
                "position error",
                "attitude",
                "velocity",
                "angular rates",
                "thrust",
                "roll, pitch, yaw inputs",
                "rotor speeds",
                "estimates",
                "disturbance",
                "clipping",
            ),
            axes.flat,
        )
    }
    for name, ax in panels.items():
        ax.set_title(name, fontsize=9)
    ax = panels["position"]
    for i, name in enumerate(("x", "y", "z")):
        ax.plot(t, x[:, _COLUMN[name]], lw=1.4, color=f"C{i}", label=name)
        if ref is not None:
            ax.plot(t, ref[:, i], lw=1.0, ls="--", color=f"C{i}", label=f"{name} reference")
    if scenario.controller == "paper":
        ax.axhline(scenario.setpoint.altitude, color="0.5", lw=0.8, ls=":", label="z set-point")
    ax.set_ylabel("position [m]")
    ax.legend(loc="upper right", fontsize=7, ncol=2)
    ax = panels["top view"]
    ax.plot(x[:, _COLUMN["x"]], x[:, _COLUMN["y"]], lw=1.4, label="flown")
    if ref is not None:
        ax.plot(ref[:, 0], ref[:, 1], lw=1.0, ls="--", color="k", label="reference")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(loc="upper right", fontsize=7)
    ax = panels["position error"]
    error = position_error(result)
    if error is None:
        level = [_COLUMN[a] for a in ("phi", "theta")]
        error_label, error = "tilt √(φ² + θ²) [rad]", np.linalg.norm(x[:, level], axis=1)
    else:
        error_label = "|p − p_ref| [m]"
    floor = max(ERROR_FLOOR, 1e-4 * float(np.max(error, initial=0.0)))
    floored = bool(np.any(error < floor))
    ax.semilogy(t, np.maximum(error, floor), lw=1.0, color="C3", label=error_label)
    ax.set_ylabel(error_label + (f", floored at {floor:.2g}" if floored else ""))
    ax.legend(loc="upper right", fontsize=7)
    ax = panels["attitude"]
    # φ_d, θ_d: what the law's attitude channels tracked, tick by tick (the paper law's constant set-points).
    commanded = result.attitude_setpoint
    for i, (angle, (symbol, channel)) in enumerate(_ATTITUDE.items()):
        # Where the flown angle sits on its command, the dashes on top of a lighter, wider line stay visible.
        under = commanded is not None and i < 2
        ax.plot(
            t,
            x[:, _COLUMN[angle]],
            lw=2.0 if under else 1.2,
            alpha=0.45 if under else 1.0,
            color=f"C{i}",
            label=f"{symbol} {channel}",
        )
        if under and commanded is not None:
            ax.plot(t, commanded[:, i], lw=1.0, ls="--", color=f"C{i}", zorder=3, label=f"{symbol}_d commanded")
    if scenario.controller == "paper":
        ax.axhline(scenario.setpoint.yaw, color="C2", lw=0.8, ls=":", label=f"{_ATTITUDE['psi'][0]} set-point")
    ax.set_ylabel("angle [rad]")
    ax.legend(loc="upper right", fontsize=7, ncol=2)
    for panel, names, unit in (
        ("velocity", ("x_dot", "y_dot", "z_dot"), "velocity [m/s]"),
        ("angular rates", ("phi_dot", "theta_dot", "psi_dot"), "Euler rates [rad/s]"),
    ):
        ax = panels[panel]
        for i, name in enumerate(names):
            ax.plot(t, x[:, _COLUMN[name]], lw=1.0, color=f"C{i}", label=name)
        ax.set_ylabel(unit)
        ax.legend(loc="upper right", fontsize=7, ncol=3)
        if zoom:
            _zoom(ax, x[:, [_COLUMN[name] for name in names]])
    ax = panels["thrust"]
    ax.plot(t, result.u[:, 0], lw=1.0, color="C0", label="U1")
    ax.axhline(scenario.plant_params.mass * scenario.plant_params.gravity, color="0.5", lw=0.8, ls=":", label="m g")
    ax.set_ylabel("thrust U1 [N]")
    ax.legend(loc="upper right", fontsize=7)
    ax = panels["roll, pitch, yaw inputs"]
    for i, unit in zip((1, 2, 3), ("N", "N", "N·m")):
        ax.plot(t, result.u[:, i], lw=0.8, color=f"C{i}", label=f"U{i + 1} [{unit}]")
    ax.set_ylabel("U2, U3 [N], U4 [N·m]")
    if zoom:
        _zoom(ax, result.u[:, 1:])
    ax.legend(loc="upper right", fontsize=7, ncol=3)
    ax = panels["rotor speeds"]
    omega = plant.rotor_speeds(result.u)
    for i in range(4):
        ax.plot(t, omega[:, i], lw=0.8, label=f"Ω{i + 1}")
    limit = scenario.plant_params.max_rotor_speed
    if limit is not None:
        ax.axhline(limit, color="r", lw=1.0, ls="--", label="Ωmax")
    ax.set_ylabel("rotor speed [rad/s]")
    ax.legend(loc="center right", fontsize=7, ncol=3)
    ax = panels["estimates"]
    truth = plant.true_estimates()
    estimate_names = result.estimate_names
    known = min(len(truth), result.estimates.shape[1])
    for k in range(known):
        if truth[k] != 0.0:
            ax.plot(t, result.estimates[:, k] / truth[k], lw=1.0, label=f"{estimate_names[k]} / true")
    if known:
        ax.axhline(1.0, color="0.5", lw=0.8, ls=":")
        ax.set_ylabel("estimate / true value")
        ax.legend(loc="upper right", fontsize=6, ncol=3)
    else:
        ax.text(
            0.5,
            0.5,
            "the PID estimates nothing" if scenario.controller == "pid" else "no estimates",
            ha="center",
            va="center",
            transform=ax.transAxes,
            fontsize=9,
            color="0.4",
        )
    ax = panels["disturbance"]
    extra = range(len(truth), result.estimates.shape[1])
    if len(extra):
        for k in extra:
            ax.plot(t, result.estimates[:, k], lw=1.0, label=estimate_names[k])
        ax.set_ylabel("disturbance estimates [rad/s²]")
    else:
        ax.plot(t, result.omega_r, lw=1.0, label="Ωr")
        ax.set_ylabel("residual rotor speed Ωr [rad/s]")
    ax.legend(loc="upper right", fontsize=7)
    ax = panels["clipping"]
    clipped = np.flatnonzero(result.saturated)
    ax.plot(t[clipped], np.ones(len(clipped)), "|", ms=12, color="C3", label=f"rotors clipped ({len(clipped)} rows)")
    ax.set_ylim(-0.05, 1.05)
    ax.set_yticks([0, 1], ["no", "yes"])
    ax.set_ylabel("a rotor clipped")
    ax.legend(loc="upper right", fontsize=7)
    for name, ax in panels.items():
        ax.grid(True, alpha=0.3)
        if name != "top view":
            ax.set_xlim(t[0], t[-1])
            ax.set_xlabel("time t [s]")
    f.suptitle(title, fontsize=10)
    f.tight_layout()
    return f


def plot_run(plt: Any, scenario: safb.Scenario, result: safb.SimulationResult, title: str, path: Path | None) -> None:
    """The figure of `run_figure`, saved to `path`, or shown when `path` is None."""
    f = run_figure(plt, scenario, result, title)
    if path is None:
        plt.show()
    else:
        fmt = path.suffix.lstrip(".").lower() or "png"
        atomic_write(path, lambda p: f.savefig(p, format=fmt))
    plt.close(f)


def check_output(option: str, path: Path) -> None:
    """`path` can be written: its directory exists and it is not a directory
    itself; the error names the option and the path as the user gave them."""
    if path.is_dir():
        raise ValueError(f"{option} {path}: is a directory, not a file")
    parent = path.parent
    if not parent.is_dir():
        what = "is a file, not a directory" if parent.exists() else "does not exist"
        raise ValueError(f"{option} {path}: its directory {parent} {what}")
    if not os.access(parent, os.W_OK):
        raise ValueError(f"{option} {path}: its directory {parent} is not writable")


def simulate_file(config: Path, csv: Path | None, plot: str | None, every: int) -> int:
    outputs = [("--csv", csv), ("--plot", Path(plot) if plot else None)]
    for option, path in outputs:
        if path is not None and same_file(path, config):
            raise ValueError(
                f"{option} {path} is the scenario file itself: it would be overwritten; choose another name"
            )
        if path is not None:
            check_output(option, path)
    if csv is not None and plot and same_file(csv, Path(plot)):
        raise ValueError(f"--csv and --plot both name {csv}: choose two files")
    plt = None
    if plot is not None:
        plt = _pyplot(interactive=plot == "")
        if plt is None:
            print(f"safb: error: --plot needs matplotlib; {_PLOT_HINT}", file=sys.stderr)
            return 1
    scenario = safb.Scenario.load(config)
    result = safb.simulate(scenario, every=every)
    final = result.final_state
    print(
        f"{config}: {scenario.steps} ticks of {_num(scenario.dt)} s ({_num(scenario.duration)} s), {len(result)} rows"
    )
    print(f"law: {law_label(scenario)}")
    print(f"final attitude (φ, θ, ψ) [rad]: {np.array2string(final.attitude, precision=6)}")
    print(f"final position (x, y, z) [m]:   {np.array2string(final.position, precision=6)}")
    error = position_error(result)
    if error is not None:
        print(f"position error to the reference [m]: final {error[-1]:.6f}, max {error.max():.6f}")
    print(f"rows with clipped rotors: {int(result.saturated.sum())}")
    print(
        metrics_summary(result.metrics, result.estimate_names, scenario.metrics["late_from"], reference_kind(scenario))
    )
    if csv is not None:
        atomic_write(csv, result.to_csv)
        print(f"wrote {csv}")
    if plot is not None and plt is not None:
        law = {"paper": "the paper's law", "tracking": "the tracking law", "pid": "the PID"}[scenario.controller]
        what = "set-points" if scenario.controller == "paper" else f"{scenario.reference.kind} reference"
        plot_run(plt, scenario, result, f"{config.name}: {law}, {what}", Path(plot) if plot else None)
        if plot:
            print(f"wrote {plot}")
    return 0


def metrics_summary(m: Any, estimate_names: Sequence[str] = (), late_from: float = 10.0, kind: str = "step") -> str:
    """A run's scores (``SimulationResult.metrics``) as a few lines of text, each under its
    key and in its SI unit (``safb.METRIC_FIELDS``; angles also in degrees); `late_from` [s]
    is where the scenario's late scores start (``Scenario.metrics["late_from"]``). `kind` is
    ``"step"`` (set-points: settling and overshoot apply) or ``"trajectory"`` (a moving
    reference: no step, so neither is printed; its lag behind the reference is)."""
    if kind not in ("step", "trajectory"):
        raise ValueError(f"kind must be 'step' or 'trajectory', got {kind!r}")

    def angle(key: str) -> str:
        return f"{key} {m[key]:.5f} rad ({math.degrees(m[key]):.3f}°)"

    ox, oy, oz = m["overshoot_percent"]
    lx, ly, lz = m["last_window_mean"]
    k = m["estimate_excursion_index"]
    which = f" ({estimate_names[k]})" if k is not None and k < len(estimate_names) else ""
    finite = f"finite {'yes' if m['finite'] else 'no'}"
    lines = [
        "scores (result.metrics, every tick, against the unshaped reference):",
        f"  position_rms {m['position_rms']:.6f} m, position_max {m['position_max']:.6f} m; "
        f"from {_num(late_from)} s: position_rms_late {m['position_rms_late']:.6f} m, "
        f"position_max_late {m['position_max_late']:.6f} m",
        f"  last_window_mean (x, y, z) {lx:+.6f}, {ly:+.6f}, {lz:+.6f} m",
    ]
    if kind == "step":
        lines.append(
            f"  settling_time_band (5 cm) {m['settling_time_band']:.3f} s, settling_time_fraction (2 % of the step) "
            f"{m['settling_time_fraction']:.3f} s; overshoot_percent (x, y, z) {ox:.2f}, {oy:.2f}, {oz:.2f} %"
        )
    else:
        lag = m["reference_lag"]
        if lag is not None:
            lines.append(f"  reference_lag (behind the reference, from {_num(late_from)} s) {lag:.4f} s")
    lines += [
        f"  {angle('attitude_rms')}, {angle('attitude_max')}, {angle('max_tilt')}; "
        f"min_altitude {m['min_altitude']:.4f} m",
        f"  effort (∫ΣU² dt) {m['effort']:.4g}, attitude_effort (∫(U2²+U3²+U4²) dt) {m['attitude_effort']:.4g} N²·s",
        f"  saturated_fraction {m['saturated_fraction']:.4f} (of ticks with clipped rotors), "
        f"peak_rotor_fraction (Ω/Ωmax) {m['peak_rotor_fraction']:.3f}",
        f"  estimate_excursion (max|φ̂/φ − 1|) {m['estimate_excursion']:.4g}{which}, "
        f"bound_hits {m['bound_hits']}, {finite}"
        if estimate_names
        else f"  no estimates; {finite}",
    ]
    return "\n".join(lines)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="safb", description="Adaptive backstepping control of quadrotor UAVs (Rust core, Python face)."
    )
    parser.add_argument("--version", action="version", version=f"safb {safb.__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    rep = sub.add_parser("reproduce", help="run the paper's figures 2-10 and write CSVs, PNGs and summary.md")
    rep.add_argument(
        "--out", type=Path, default=Path("figures"), metavar="DIR", help="output directory (default: figures)"
    )
    sim = sub.add_parser("simulate", help="run a scenario file (TOML or JSON)")
    sim.add_argument("config", type=Path, metavar="CONFIG", help="scenario file, .toml or .json")
    sim.add_argument("--csv", type=Path, metavar="FILE", help="write the rows in the reproduction CSV format")
    sim.add_argument(
        "--plot",
        nargs="?",
        const="",
        metavar="FILE",
        help="save a PNG of position and its error, attitude, velocities, rates, the inputs U1-U4, rotor speeds "
        "and estimates; without FILE, show it (needs matplotlib)",
    )
    sim.add_argument("--every", type=int, default=1, metavar="K", help="record every K-th tick (default 1)")
    st = sub.add_parser(
        "study",
        help="run MODEL.md §8's studies S1-S6 for the tracking law, the PID and the paper's law; "
        "write STUDY.md, study.json, CSVs and PNGs",
    )
    st.add_argument("--out", type=Path, default=Path("study"), metavar="DIR", help="output directory (default: study)")
    st.add_argument(
        "--airframe",
        choices=("paper", "crazyflie", "quadx_1kg", "all"),
        default=None,
        help="fly the studies on that airframe's rigid body (MODEL.md §9); all: the paper's plant and every airframe",
    )
    st.add_argument("--quick", action="store_true", help="S5 60 s instead of 600, 100 Monte Carlo runs instead of 1000")
    st.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    from safb.sweeps import add_arguments as sweep_arguments

    sweep_arguments(
        sub.add_parser(
            "sweep",
            help="run a parameter sweep / Monte Carlo (SWEEP.toml), locally or on Dask; write .parquet or .csv",
        )
    )
    return parser


def _terminate(signum: int, frame: Any) -> None:
    """SIGTERM as SystemExit, so a file being written is removed, not left half done."""
    raise SystemExit(128 + signum)


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        previous = signal.signal(signal.SIGTERM, _terminate)
    except ValueError:  # not the main thread: leave signals alone
        previous = None
    try:
        return _run(args)
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def _run(args: argparse.Namespace) -> int:
    try:
        if args.command == "reproduce":
            return reproduce(args.out)
        if args.command == "sweep":
            from safb.sweeps import run_args

            return run_args(args)
        if args.command == "study":
            from safb import study

            study.run(out=args.out, quick=args.quick, progress=not args.no_progress, airframe=args.airframe)
            if _pyplot() is None:
                print(f"PNG figures skipped: {_PLOT_HINT}", file=sys.stderr)
            return 0
        return simulate_file(args.config, args.csv, args.plot, args.every)
    except KeyboardInterrupt:
        print("safb: interrupted; no file written under its final name", file=sys.stderr)
        return 130
    except (ValueError, TypeError, OSError) as e:
        print(f"safb: error: {e}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    raise SystemExit(main())
