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
    ``--plot`` saves (or, without FILE, shows) position against the
    reference (x, y, z against t and a top view), attitude, rotor speeds
    with their limit Ωmax, and the estimates relative to their true values.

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


def plot_run(plt: Any, scenario: safb.Scenario, result: safb.SimulationResult, title: str, path: Path | None) -> None:
    """Position against the reference (x, y, z against t, and y against x),
    attitude, rotor speeds with their limit Ωmax, and the estimates over
    their true values; saved to `path`, or shown when `path` is None."""
    t, x = result.t, result.x
    ref = result.reference
    tracking = scenario.controller == "tracking"
    plant = safb.Quadrotor(scenario.plant_params)
    f, axes = plt.subplots(3, 2, figsize=(11.0, 10.0), dpi=100)
    (ax_pos, ax_top), (ax_att, ax_rot), (ax_est, ax_dist) = axes
    for i, name in enumerate(("x", "y", "z")):
        ax_pos.plot(t, x[:, _COLUMN[name]], lw=1.4, color=f"C{i}", label=name)
        if ref is not None:
            ax_pos.plot(t, ref[:, i], lw=1.0, ls="--", color=f"C{i}", label=f"{name} reference")
    if not tracking:
        ax_pos.axhline(scenario.setpoint.altitude, color="0.5", lw=0.8, ls=":", label="z set-point")
    ax_pos.set_xlabel("time t [s]")
    ax_pos.set_ylabel("position [m]")
    ax_pos.legend(fontsize=7, ncol=2)
    ax_top.plot(x[:, _COLUMN["x"]], x[:, _COLUMN["y"]], lw=1.4, label="flown")
    if ref is not None:
        ax_top.plot(ref[:, 0], ref[:, 1], lw=1.0, ls="--", color="k", label="reference")
    ax_top.set_xlabel("x [m]")
    ax_top.set_ylabel("y [m]")
    ax_top.set_aspect("equal", adjustable="datalim")
    ax_top.set_title("top view")
    ax_top.legend(fontsize=7)
    setpoints = (scenario.setpoint.roll, scenario.setpoint.pitch, scenario.setpoint.yaw)
    for i, (angle, (symbol, channel)) in enumerate(_ATTITUDE.items()):
        ax_att.plot(t, x[:, _COLUMN[angle]], lw=1.4, color=f"C{i}", label=f"{symbol} {channel}")
        if not tracking:
            ax_att.axhline(setpoints[i], color=f"C{i}", lw=0.8, ls=":")
    ax_att.set_xlabel("time t [s]")
    ax_att.set_ylabel("angle [rad]")
    ax_att.legend(fontsize=7)
    omega = plant.rotor_speeds(result.u)
    for i in range(4):
        ax_rot.plot(t, omega[:, i], lw=1.0, label=f"Ω{i + 1}")
    limit = scenario.plant_params.max_rotor_speed
    if limit is not None:
        ax_rot.axhline(limit, color="r", lw=1.0, ls="--", label="Ωmax")
    ax_rot.set_xlabel("time t [s]")
    ax_rot.set_ylabel("rotor speed [rad/s]")
    ax_rot.legend(fontsize=7, ncol=3)
    truth = plant.true_estimates()
    names = result.estimate_names
    for k, value in enumerate(truth):
        if value != 0.0:
            ax_est.plot(t, result.estimates[:, k] / value, lw=1.0, label=f"{names[k]} / true")
    ax_est.axhline(1.0, color="0.5", lw=0.8, ls=":")
    ax_est.set_xlabel("time t [s]")
    ax_est.set_ylabel("estimate / true value")
    ax_est.legend(fontsize=6, ncol=3)
    extra = [k for k, n in enumerate(names) if k >= len(truth)]
    if extra:
        for k in extra:
            ax_dist.plot(t, result.estimates[:, k], lw=1.0, label=names[k])
        ax_dist.set_ylabel("disturbance estimates [rad/s²]")
        ax_dist.legend(fontsize=7)
    else:
        ax_dist.plot(t, result.omega_r, lw=1.0, label="Ωr")
        ax_dist.set_ylabel("residual rotor speed Ωr [rad/s]")
        ax_dist.legend(fontsize=7)
    ax_dist.set_xlabel("time t [s]")
    for ax in axes.flat:
        ax.grid(True, alpha=0.3)
    f.suptitle(title, fontsize=10)
    f.tight_layout()
    if path is None:
        plt.show()
    else:
        fmt = path.suffix.lstrip(".").lower() or "png"
        atomic_write(path, lambda p: f.savefig(p, format=fmt))
    plt.close(f)


def simulate_file(config: Path, csv: Path | None, plot: str | None, every: int) -> int:
    outputs = [("--csv", csv), ("--plot", Path(plot) if plot else None)]
    for option, path in outputs:
        if path is not None and same_file(path, config):
            raise ValueError(
                f"{option} {path} is the scenario file itself: it would be overwritten; choose another name"
            )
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
    if scenario.controller == "tracking":
        print(f"law: tracking, reference: {scenario.reference!r}")
    else:
        print(f"gains: {gains_label(scenario.gains)}")
    print(f"final attitude (φ, θ, ψ) [rad]: {np.array2string(final.attitude, precision=6)}")
    print(f"final position (x, y, z) [m]:   {np.array2string(final.position, precision=6)}")
    if result.reference is not None:
        position = [_COLUMN[name] for name in ("x", "y", "z")]
        error = np.linalg.norm(result.x[:, position] - result.reference, axis=1)
        print(f"position error to the reference [m]: final {error[-1]:.6f}, max {error.max():.6f}")
    print(f"rows with clipped rotors: {int(result.saturated.sum())}")
    print(metrics_summary(result.metrics, result.estimate_names, scenario.metrics["late_from"]))
    if csv is not None:
        atomic_write(csv, result.to_csv)
        print(f"wrote {csv}")
    if plot is not None and plt is not None:
        law = "tracking law" if scenario.controller == "tracking" else gains_label(scenario.gains)
        plot_run(plt, scenario, result, f"{config.name}: {law}", Path(plot) if plot else None)
        if plot:
            print(f"wrote {plot}")
    return 0


def metrics_summary(m: Any, estimate_names: Sequence[str] = (), late_from: float = 10.0) -> str:
    """A run's scores (``SimulationResult.metrics``) as a few lines of text; `late_from` [s] is
    where the scenario's late scores start (``Scenario.metrics["late_from"]``)."""
    deg = np.degrees
    ox, oy, oz = m["overshoot_percent"]
    lx, ly, lz = m["last_window_mean"]
    k = m["estimate_excursion_index"]
    which = f" ({estimate_names[k]})" if k is not None and k < len(estimate_names) else ""
    return "\n".join(
        [
            "scores (every tick, against the unshaped reference):",
            f"  position error [m]: RMS {m['position_rms']:.6f}, max {m['position_max']:.6f}, "
            f"RMS from {_num(late_from)} s {m['position_rms_late']:.6f}",
            f"  mean error over the last window (x, y, z) [m]: {lx:+.6f}, {ly:+.6f}, {lz:+.6f}",
            f"  settling [s]: into 5 cm {m['settling_time_band']:.3f}, into 2 % of the step "
            f"{m['settling_time_fraction']:.3f}; overshoot (x, y, z) [%]: {ox:.2f}, {oy:.2f}, {oz:.2f}",
            f"  attitude error [deg]: RMS {deg(m['attitude_rms']):.3f}, max {deg(m['attitude_max']):.3f}; "
            f"max tilt {deg(m['max_tilt']):.2f}; min altitude {m['min_altitude']:.4f} m",
            f"  effort ∫ΣU² dt {m['effort']:.4g}, attitude effort ∫(U2²+U3²+U4²) dt {m['attitude_effort']:.4g}",
            f"  clipped rotors on {100 * m['saturated_fraction']:.2f} % of ticks, peak Ω/Ωmax "
            f"{m['peak_rotor_fraction']:.3f}",
            f"  estimate excursion max|φ̂/φ − 1| {m['estimate_excursion']:.4g}{which}, bound hits "
            f"{m['bound_hits']}, finite: {'yes' if m['finite'] else 'no'}",
        ]
    )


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
        help="save a PNG of position against the reference, attitude, rotor speeds and estimates; "
        "without FILE, show it (needs matplotlib)",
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
    from safb.sweep import add_arguments as sweep_arguments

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
            from safb.sweep import run_args

            return run_args(args)
        if args.command == "study":
            from safb import study

            study.run(out=args.out, quick=args.quick, progress=not args.no_progress, airframe=args.airframe)
            if _pyplot() is None:
                print(f"PNG figures skipped: {_PLOT_HINT}", file=sys.stderr)
            return 0
        return simulate_file(args.config, args.csv, args.plot, args.every)
    except (ValueError, TypeError, OSError) as e:
        print(f"safb: error: {e}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    raise SystemExit(main())
