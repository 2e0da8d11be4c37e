"""The studies of MODEL.md §8, run and written: ``safb study``.

Every scenario, the Monte Carlo draw, the scores and the success test are
the Rust core's (``safb_core::study``, ``Scenario::run_loop``); this module
runs them and writes the files, the scores under ``SimulationResult.metrics``'
names in SI units (``safb.METRIC_FIELDS``)::

    import safb.study
    s = safb.study.scenario("S3", controller="pid")       # a safb.Scenario
    r = safb.simulate(s)
    r.metrics["settling_time_band"]                        # s
    records = safb.study.run(out="study", quick=True)      # what study.json holds

The outputs (``run``; an airframe's under ``out/<airframe>/``): ``S1.csv`` … ``S8.csv`` (and ``S3b.csv``): per
controller, t, the state, the reference position, the applied U (S5 every
10th tick); ``S1.png`` …: position error against time for all controllers,
and the path's top view for S2 and S3b; ``study.json``: a list of records
``{"scenario", "controller", "airframe", "plant", "metrics", "note"}``; ``STUDY.md``: the tables.
Every file is written under a temporary name and renamed; the summaries last.
"""

from __future__ import annotations

import datetime
import json
import math
import os
import platform
import sys
import time
from collections.abc import Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any, Union

import numpy as np

import safb
from safb._files import atomic_write, check_out_dir, write_text
from safb._metrics import flat, json_value
from safb._safb import study_cases, study_monte_carlo, study_scenario, study_success, wilson_lower

__all__ = [
    "AIRFRAMES",
    "AIRFRAME_CONTROLLERS",
    "CASES",
    "CONTROLLERS",
    "DESCRIPTIONS",
    "HOPELESS_LATE_RMS",
    "monte_carlo",
    "monte_carlo_table",
    "run",
    "scenario",
    "single_table",
    "study_metrics",
    "success",
    "wilson_lower",
]

#: The single-run studies, in order (the core's ``study::CASES``).
CASES: tuple[str, ...] = tuple(study_cases())
#: The laws every study is flown by.
CONTROLLERS: tuple[str, ...] = ("tracking", "pid", "paper")
#: The laws the studies fly on an airframe's rigid body (the paper's law holds no position: MODEL.md §4).
AIRFRAME_CONTROLLERS: tuple[str, ...] = ("tracking", "pid")
#: The core's study scenarios and success test, under short names.
scenario = study_scenario
monte_carlo = study_monte_carlo
success = study_success

#: What each case is (MODEL.md §8), for the tables and figures.
DESCRIPTIONS: dict[str, str] = {
    "S1": "hover at (0, 0, 1) m for 20 s, the plant 30 % heavier than the controller believes",
    "S2": "figure-8, A = 1 m, ω = 1/√2 rad/s (1 m/s peak), z = 1 m, 30 s",
    "S3": "step to (2, 0, 3) m at t = 0, 15 s",
    "S3b": "step to (10, 10, 1) m at t = 0, 15 s",
    "S4": "wind 0.3 N along x and a body roll torque 0.005 N·m, 60 s",
    "S5": "hover with the design measurement noise (angles 0.5°, rates 0.05 rad/s, position 0.01 m, "
    "velocity 0.05 m/s), seeded; 600 s (60 s with --quick)",
    "S6": "Monte Carlo: m, Ix, Iy, Iz, Jr ±30 %, initial roll, pitch, yaw ±0.3 rad, hover, 10 s",
    "S7": "payload pick-up: hover at (0, 0, 1) m; at 10 s the true mass steps to 1.3 × (inertia 1.15 ×), 30 s; "
    "RMS after 10 s, settle into 2 cm",
    "S8": "battery sag: the figure-8 of S2 for 60 s while the true thrust factor falls linearly to 0.8 × "
    "(the drag factor with it); RMS after 10 s is over the last 10 s",
}
#: The airframes of MODEL.md §9.2 the studies fly on the rigid-body plant (``airframe=``).
AIRFRAMES: tuple[str, ...] = ("paper", "crazyflie", "quadx_1kg")
#: The position's columns (x, y, z) in a paper-order state.
_POSITION = [safb.STATE_NAMES.index(name) for name in ("x", "y", "z")]
#: The cases that are steps (their overshoot means something).
_STEPS = ("S3", "S3b")
#: The cases whose path is drawn from above too.
_TOP_VIEW = ("S2", "S3b")
#: A run is called hopeless when it blew up or its position error after 10 s stays above this [m].
HOPELESS_LATE_RMS = 0.5
_REQUIRED = (
    "position_rms",
    "position_max",
    "last_window_mean_z",
    "last_window_mean_x",
    "overshoot_percent_x",
    "overshoot_percent_z",
    "settling_time_band",
    "min_altitude",
    "max_tilt",
    "attitude_effort",
    "estimate_excursion",
    "bound_hits",
    "finite",
)

_PathLike = Union[str, "os.PathLike[str]"]


def study_metrics(metrics: Mapping[str, Any], *, estimate_names: Sequence[str] = ()) -> dict[str, Any]:
    """A run's metrics dict (``SimulationResult.metrics``) as study.json's record: the same
    names and SI units (m, rad, s; ``safb.METRIC_FIELDS``), laid flat as a sweep's row
    (``overshoot_percent_x`` …, ``estimate_excursion_name``); non-finite values become
    None (JSON has no NaN)."""
    return {k: json_value(v) for k, v in flat(metrics, estimate_names).items()}


def _stopped_metrics(message: str) -> dict[str, Any]:
    """The record of a run the core stopped (no scores): the required names, None."""
    out: dict[str, Any] = {k: None for k in _REQUIRED}
    out.update(finite=False, bound_hits=0, stopped=message)
    return out


def _hopeless(m: Mapping[str, Any]) -> str | None:
    if not m.get("finite", False):
        return "hopeless: " + str(m.get("stopped", "not finite"))
    late = m.get("position_rms_late")
    if late is not None and late > HOPELESS_LATE_RMS:
        return f"hopeless: error after 10 s {_fmt(100 * late, 1)} cm"
    return None


# ---------------------------------------------------------------------------------------------
# Progress


class _Progress:
    """A plain stderr bar: redrawn in place on a terminal, one line per step otherwise."""

    def __init__(self, total: int, enabled: bool) -> None:
        self.total, self.done, self.enabled = total, 0, enabled
        self.tty = enabled and sys.stderr.isatty()
        self.start = time.perf_counter()

    def step(self, label: str, n: int = 1) -> None:
        self.done = min(self.total, self.done + n)
        if not self.enabled:
            return
        width = 30
        filled = round(width * self.done / self.total) if self.total else width
        bar = "#" * filled + "-" * (width - filled)
        text = f"[{bar}] {self.done:3d}/{self.total} {time.perf_counter() - self.start:6.1f} s  {label}"
        if self.tty:
            sys.stderr.write("\r" + text.ljust(78))
        else:
            sys.stderr.write(text + "\n")
        sys.stderr.flush()

    def close(self) -> None:
        if self.tty:
            sys.stderr.write("\n")
            sys.stderr.flush()


# ---------------------------------------------------------------------------------------------
# Files


_check_out = check_out_dir
_atomic = atomic_write
_write_text = write_text


def _write_csv(path: Path, results: Mapping[str, safb.SimulationResult | None], reference: np.ndarray) -> None:
    columns = ["controller", "t", *safb.STATE_NAMES, "ref_x", "ref_y", "ref_z", "U1", "U2", "U3", "U4"]

    def write(p: Path) -> None:
        with p.open("w", encoding="utf-8", newline="") as fh:
            fh.write(",".join(columns) + "\n")
            for controller, r in results.items():
                if r is None:
                    continue
                ref = r.reference if r.reference is not None else reference[: len(r)]
                block = np.column_stack([r.t, r.x, ref, r.u])
                fmt = controller + "," + ",".join(["%.10g"] * block.shape[1])
                np.savetxt(fh, block, fmt=fmt)

    _atomic(path, write)


def _position_error(r: safb.SimulationResult, reference: np.ndarray) -> np.ndarray:
    ref = r.reference if r.reference is not None else reference[: len(r)]
    return np.linalg.norm(r.x[:, _POSITION] - ref, axis=1)


#: The smallest position error drawn on the log axis [m]; an axis with a curve below it says "floored".
_ERROR_FLOOR = 1e-4
#: (line style, width) per controller, the later ones thinner and on top: coinciding curves all stay visible.
_STYLES = (("-", 2.6), ("--", 1.6), (":", 1.3))


def _plot(
    plt: Any, case: str, results: Mapping[str, safb.SimulationResult | None], reference: np.ndarray, path: Path
) -> None:
    top = case in _TOP_VIEW
    f, axes = plt.subplots(1, 2 if top else 1, figsize=(12.0 if top else 8.0, 4.6), dpi=100, squeeze=False)
    ax = axes[0, 0]
    floored = False
    for i, (controller, r) in enumerate(results.items()):
        if r is None:
            continue
        error = _position_error(r, reference)
        floored = floored or bool(np.any(error < _ERROR_FLOOR))
        ls, lw = _STYLES[i % len(_STYLES)]
        ax.semilogy(r.t, np.maximum(error, _ERROR_FLOOR), lw=lw, ls=ls, color=f"C{i}", label=controller, zorder=2 + i)
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("position error |p − p_ref| [m]" + (f", floored at {_ERROR_FLOOR:g} m" if floored else ""))
    ax.axhline(0.05, color="0.5", lw=0.8, ls=":", label="5 cm")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    if top:
        ax2 = axes[0, 1]
        for i, (controller, r) in enumerate(results.items()):
            if r is not None:
                ls, lw = _STYLES[i % len(_STYLES)]
                ax2.plot(
                    r.x[:, _POSITION[0]],
                    r.x[:, _POSITION[1]],
                    lw=lw,
                    ls=ls,
                    color=f"C{i}",
                    label=controller,
                    zorder=2 + i,
                )
        ax2.plot(reference[:, 0], reference[:, 1], lw=1.0, ls="--", color="k", label="reference")
        ax2.set_xlabel("x [m]")
        ax2.set_ylabel("y [m]")
        ax2.set_aspect("equal", adjustable="datalim")
        ax2.set_title("top view")
        ax2.grid(True, alpha=0.3)
        ax2.legend(fontsize=8)
    f.suptitle(f"{case}: {DESCRIPTIONS[case]}", fontsize=10)
    f.tight_layout()
    _atomic(path, lambda p: f.savefig(p, format="png"))
    plt.close(f)


# ---------------------------------------------------------------------------------------------
# Tables


def _fmt(v: float | None, digits: int = 2) -> str:
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, int):
        return str(v)
    if abs(v) >= 1e5:
        return f"{v:.3g}"
    return f"{v:.{digits}f}"


def _cm(v: float | None) -> float | None:
    return None if v is None else 100.0 * v


def _deg(v: float | None) -> float | None:
    return None if v is None else math.degrees(v)


def single_table(records: Sequence[Mapping[str, Any]]) -> str:
    """The S1–S5, S3b table (Markdown) from study.json's records."""
    lines = [
        "| scenario | controller | position_rms [cm] | position_max [cm] | position_rms_late [cm] | "
        "last_window_mean x, z [cm] | overshoot_percent x, z [%] | settling_time_band [s] | min_altitude [m] | "
        "max_tilt [°] | attitude_effort | estimate_excursion | φ̂1, φ̂10 final/true | bound_hits | "
        "finite | note |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for rec in records:
        if rec["scenario"] == "S6":
            continue
        m = rec["metrics"]
        step = rec["scenario"] in _STEPS
        overshoot = f"{_fmt(m['overshoot_percent_x'])}, {_fmt(m['overshoot_percent_z'])}" if step else "—"
        excursion = m["estimate_excursion"]
        name = m.get("estimate_excursion_name")
        exc = "—" if name is None else f"{_fmt(excursion, 4)} ({name})"
        lines.append(
            f"| {rec['scenario']} | {rec['controller']} | {_fmt(_cm(m['position_rms']))} | "
            f"{_fmt(_cm(m['position_max']))} | {_fmt(_cm(m.get('position_rms_late')))} | "
            f"{_fmt(_cm(m['last_window_mean_x']), 3)}, {_fmt(_cm(m['last_window_mean_z']), 3)} | "
            f"{overshoot} | {_fmt(m['settling_time_band'])} | {_fmt(m['min_altitude'], 3)} | "
            f"{_fmt(_deg(m['max_tilt']), 1)} | "
            f"{_fmt(m['attitude_effort'], 3)} | {exc} | {_ratios(m.get('estimate_final_over_true'))} | "
            f"{_fmt(m.get('bound_hits'))} | {_fmt(m['finite'])} | "
            f"{rec.get('note') or ''} |"
        )
    return "\n".join(lines)


def _ratios(ratios: Mapping[str, float] | None) -> str:
    """φ̂1/φ1 and φ̂10/φ10 (roll effectiveness and 1/m), "—" for a law without estimates."""
    if not ratios:
        return "—"
    return ", ".join(_fmt(ratios.get(name), 3) for name in ("phi1", "phi10"))


def monte_carlo_table(records: Sequence[Mapping[str, Any]]) -> str:
    """The S6 table (Markdown) from study.json's records."""
    lines = [
        "| controller | runs | successes | success_rate | success_lower95 (Wilson) | "
        "median position_mean_late, 8–10 s [cm] | wall_time [s] | note |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for rec in records:
        if rec["scenario"] != "S6":
            continue
        m = rec["metrics"]
        lines.append(
            f"| {rec['controller']} | {m['runs']} | {_fmt(m.get('successes'))} | {_fmt(m.get('success_rate'), 4)} | "
            f"{_fmt(m.get('success_lower95'), 4)} | {_fmt(_cm(m.get('position_mean_late_median')), 3)} | "
            f"{_fmt(m.get('wall_time'))} | {rec.get('note') or ''} |"
        )
    return "\n".join(lines)


def _machine() -> dict[str, Any]:
    try:
        cores = len(os.sched_getaffinity(0))  # what `nproc` prints
    except AttributeError:  # not Linux
        cores = os.cpu_count() or 1
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text(encoding="utf-8", errors="replace").splitlines():
            if line.lower().startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {
        "nproc": cores,
        "cpu": model,
        "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "load": os.getloadavg()[0] if hasattr(os, "getloadavg") else None,
        "python": platform.python_version(),
        "safb": safb.__version__,
    }


# ---------------------------------------------------------------------------------------------
# The study


def _single(
    case: str, controller: str, s5_duration: float, airframe: str | None = None
) -> tuple[safb.SimulationResult | None, dict[str, Any]]:
    s = study_scenario(case, controller=controller, s5_duration=s5_duration, airframe=airframe)
    every = 10 if case == "S5" else 1
    try:
        r = safb.simulate(s, every=every)
    except safb.SafbError as e:
        return None, _stopped_metrics(str(e))
    m = study_metrics(r.metrics, estimate_names=r.estimate_names)
    m["estimate_final_over_true"] = _final_over_true(r, s.true_estimates)
    return r, m


def _final_over_true(r: safb.SimulationResult, truth: Sequence[float]) -> dict[str, float]:
    """Each estimate's value at the end of the run over its true value (those of φ1…φ10 whose true
    value is not 0): what the adaptation carried (MODEL.md §9.5)."""
    if len(r) == 0:
        return {}
    final = r.estimates[-1]
    return {
        name: float(final[i] / t)
        for i, (name, t) in enumerate(zip(r.estimate_names, truth))
        if t != 0 and math.isfinite(final[i] / t)
    }


def _monte_carlo(
    controller: str, runs: int, seed: int, chunks: int, progress: _Progress, airframe: str | None = None
) -> dict[str, Any]:
    scenarios = study_monte_carlo(controller=controller, runs=runs, seed=seed, airframe=airframe)
    size = max(1, -(-runs // chunks))
    flags: list[bool] = []
    late: list[float] = []
    start = time.perf_counter()
    stopped = None
    for i in range(0, runs, size):
        try:
            batch = safb.simulate_batch(scenarios[i : i + size], record=False)
        except safb.SafbError as e:
            stopped = str(e)
            break
        flags.extend(study_success(batch))
        late.extend(m["position_mean_late"] for m in batch.metrics if m is not None)
        progress.step(f"S6 {controller}{_on(airframe)}: {min(i + size, runs)}/{runs} runs")
    wall = time.perf_counter() - start
    if stopped is not None:
        progress.step(f"S6 {controller}{_on(airframe)}: stopped", n=chunks)
        return {
            "runs": runs,
            "successes": None,
            "success_rate": None,
            "success_lower95": None,
            "position_mean_late_median": None,
            "wall_time": wall,
            "stopped": stopped,
        }
    k = sum(flags)
    return {
        "runs": runs,
        "successes": k,
        "success_rate": k / runs,
        "success_lower95": wilson_lower(k, runs),
        "position_mean_late_median": float(np.median(late)),
        "wall_time": wall,
    }


def _plants(airframe: str | None) -> list[str | None]:
    """The plants ``airframe`` names: None the paper's plant, a name its rigid body, "all" every one."""
    if airframe is None:
        return [None]
    if not isinstance(airframe, str):
        raise TypeError(f"airframe must be a str or None, got {type(airframe).__name__}")
    if airframe == "all":
        return [None, *AIRFRAMES]
    if airframe not in AIRFRAMES:
        raise ValueError(f"airframe is {airframe!r}: it must be one of {', '.join(AIRFRAMES)} or 'all'")
    return [airframe]


def _on(airframe: str | None) -> str:
    return "" if airframe is None else f" on {airframe}"


def _plant_title(airframe: str | None) -> str:
    if airframe is None:
        return "The paper's plant (MODEL.md §2, plus frame, small-rate model)"
    return f"{airframe}: the rigid body of MODEL.md §9.1 (its thrust limit, motor lag and §9.4 gains)"


def run(
    *,
    out: _PathLike = "study",
    quick: bool = False,
    progress: bool = True,
    plots: bool = True,
    seed: int = 6,
    airframe: str | None = None,
) -> list[dict[str, Any]]:
    """Runs MODEL.md §8's studies S1–S8 and S3b for the tracking law, the
    PID and the paper's law and writes ``out``'s files (see the module);
    returns study.json's records. ``quick``: S5 lasts 60 s (600 in full)
    and S6 has 100 runs (1 000). ``progress`` draws a bar on stderr;
    ``plots`` False (or matplotlib missing) skips the PNGs. ``airframe``:
    None flies the paper's plant; ``"paper"``, ``"crazyflie"`` or
    ``"quadx_1kg"`` that airframe's rigid body (MODEL.md §9), its files
    under ``out/<airframe>/``; ``"all"`` every one of them, a table each."""
    if not isinstance(quick, bool):
        raise TypeError(f"quick must be a bool, got {type(quick).__name__}")
    plants = _plants(airframe)
    out = Path(out)
    _check_out(out)
    out.mkdir(parents=True, exist_ok=True)
    plt = None
    if plots:
        from safb.cli import _pyplot

        plt = _pyplot()
    s5_duration = 60.0 if quick else 600.0
    mc_runs = 100 if quick else 1000
    chunks = 10
    laws = {plant: CONTROLLERS if plant is None else AIRFRAME_CONTROLLERS for plant in plants}
    total_steps = sum(len(CASES) * len(laws[p]) + len(laws[p]) * chunks + len(CASES) for p in plants)
    progress_bar = _Progress(total_steps, progress)
    machine = _machine()  # before the runs: the load average is the other programs'
    started = time.perf_counter()

    # The single runs: every (plant, case, law) on its own core (the GIL is released), S5 first.
    jobs = [(plant, case, c) for plant in plants for case in CASES for c in laws[plant]]
    order = sorted(jobs, key=lambda j: j[1] != "S5")
    done: dict[tuple[str | None, str, str], tuple[safb.SimulationResult | None, dict[str, Any]]] = {}
    workers = machine["nproc"]
    with ThreadPoolExecutor(max_workers=max(1, min(workers, len(order)))) as pool:
        futures = {job: pool.submit(_single, job[1], job[2], s5_duration, job[0]) for job in order}
        for job in order:
            done[job] = futures[job].result()
            progress_bar.step(f"{job[1]} {job[2]}{_on(job[0])}")
    singles_time = time.perf_counter() - started

    # S6 through the batch path, in chunks so the bar moves.
    mc: dict[tuple[str | None, str], dict[str, Any]] = {}
    for plant in plants:
        for c in laws[plant]:
            mc[(plant, c)] = _monte_carlo(c, mc_runs, seed, chunks, progress_bar, plant)

    records: list[dict[str, Any]] = []
    for plant in plants:
        where = out if plant is None else out / plant
        where.mkdir(parents=True, exist_ok=True)
        tag = {"airframe": plant, "plant": "paper" if plant is None else "rigid_body"}
        for case in CASES:
            results = {c: done[(plant, case, c)][0] for c in laws[plant]}
            reference = next((r.reference for r in results.values() if r is not None and r.reference is not None), None)
            if reference is None:
                rows = max((len(r) for r in results.values() if r is not None), default=0)
                reference = np.full((rows, 3), np.nan)
            _write_csv(where / f"{case}.csv", results, reference)
            if plt is not None:
                _plot(plt, case, results, reference, where / f"{case}.png")
            progress_bar.step(f"wrote {case}.csv" + (f", {case}.png" if plt is not None else "") + _on(plant))
            for c in laws[plant]:
                m = done[(plant, case, c)][1]
                records.append({"scenario": case, "controller": c, **tag, "metrics": m, "note": _hopeless(m)})
        for c in laws[plant]:
            m = mc[(plant, c)]
            note = None
            if m.get("stopped"):
                note = "hopeless: " + m["stopped"]
            elif m["successes"] == 0:
                note = "hopeless: no run succeeded"
            metrics = {k: json_value(v) for k, v in m.items()}
            records.append({"scenario": "S6", "controller": c, **tag, "metrics": metrics, "note": note})
    progress_bar.close()
    total = time.perf_counter() - started

    sections = []
    for plant in plants:
        mine = [r for r in records if r["airframe"] == plant]
        table = single_table(mine) + "\n\n" + monte_carlo_table(mine)
        sections.append(table if len(plants) == 1 else f"## {_plant_title(plant)}\n\n{table}")
    tables = "\n\n".join(sections)
    command = (
        "safb study"
        + (" --quick" if quick else "")
        + ("" if airframe is None else f" --airframe {airframe}")
        + f" --out {out}"
    )
    mc_times = ", ".join(
        f"{c}{_on(plant)} {mc[(plant, c)]['wall_time']:.2f} s" for plant in plants for c in laws[plant]
    )
    text = _study_md(
        command, machine, quick, s5_duration, mc_runs, total, singles_time, mc_times, tables, plt is not None
    )
    # The summaries last: study.json, then STUDY.md.
    _write_text(out / "study.json", json.dumps(records, indent=1, allow_nan=False) + "\n")
    _write_text(out / "STUDY.md", text)
    print(tables)
    print(f"\nwall time {total:.1f} s (single runs {singles_time:.1f} s; Monte Carlo of {mc_runs} runs: {mc_times})")
    places = ", ".join(str(out if p is None else out / p) for p in plants)
    print(f"wrote the CSVs{', the PNGs' if plt is not None else ''} to {places}; study.json and STUDY.md to {out}")
    return records


def _study_md(
    command: str,
    machine: Mapping[str, Any],
    quick: bool,
    s5_duration: float,
    mc_runs: int,
    total: float,
    singles_time: float,
    mc_times: str,
    tables: str,
    plotted: bool,
) -> str:
    cases = "\n".join(f"- **{c}**: {DESCRIPTIONS[c]}" for c in (*CASES, "S6"))
    load = "" if machine.get("load") is None else f", 1-minute load average {machine['load']:.2f} at the start"
    pngs = ", `S1.png` … (position error against time, all controllers; the top view for S2 and S3b)" if plotted else ""
    return f"""# safb: the studies of MODEL.md §8

`{command}` ({"quick: " if quick else ""}S5 {s5_duration:g} s, {mc_runs} Monte Carlo runs per law), on
{machine["nproc"]} cores (`nproc`), {machine["cpu"]}, {machine["date"]}, \
Python {machine["python"]}, safb {machine["safb"]}{load}.
Wall time {total:.1f} s: the single runs {singles_time:.1f} s (one per core at a time), the Monte
Carlo through `simulate_batch(record=False)` (rayon, nothing recorded): {mc_times}.

Each run at dt = 1 ms, from rest in hover at (0, 0, 1) m; the position error is taken against the
unshaped reference on every tick. On the paper's plant the rotors are limited at thrust-to-weight 2
of the nominal vehicle; on an airframe's rigid body (MODEL.md §9) the thrust limit, the motor lag
and the default gains (§9.4's rule, for the tracking law and the PID alike) are the airframe's,
S1's and S7's masses are of its mass, and S4's force and torque are scaled by its weight and its
weight × arm against the paper vehicle's (0.3 N is more than a Crazyflie weighs).
The laws: the tracking law (MODEL.md §6, safb's defaults), the PX4-style PID (§7) on the same
shaped references, and the paper's law with c = 2 in every channel, which holds attitude and
altitude only (it is scored against the same reference all the same).

{cases}

{tables}

How to read it: the columns are the names of a run's metrics (`SimulationResult.metrics`,
`safb.METRIC_FIELDS`, a sweep's columns); shown here lengths in cm and angles in degrees (study.json
holds them in SI units: m, rad, s). `settling_time_band` is the last time the error was above 5 cm
(0: never); for S7, above 2 cm (the payload is picked up at 10 s, so S7's settle − 10 s is the time
back inside 2 cm). The overshoot is shown for
the steps only (S3, S3b; in % of the step per axis, negative when never reached). The attitude
effort is ∫(U2² + U3² + U4²) dt [N²·s, U4 in N·m]. The estimate excursion is max |φ̂k/φk − 1| over the
estimates with a nonzero true value, and which one (the PID has none); "final/true" is φ̂1's and
φ̂10's last value over the true vehicle's (study.json has every estimate's, as
`estimate_final_over_true`): in S1 and S7 φ̂10/φ10 near 1 means the adaptation, not the
integrator, carries the payload. A row is "hopeless"
when the run did not stay finite or its error after 10 s stayed above \
{100 * HOPELESS_LATE_RMS:g} cm; an S6 row when
no run succeeded. S6's success: finite, position error < 5 cm and every angle < 1° over
8–10 s; the Wilson bound is the 95 % score interval's lower end.

Files (an airframe's under its own folder): `S1.csv` … `S8.csv`, `S3b.csv` (per controller: t,
the state in the paper's order, the reference position, the applied U; S5 every 10th
tick){pngs}, and `study.json` (every score, in SI units: metres, radians, seconds; its records name
their `airframe`, null on the paper's plant). On an airframe the paper's law does not fly: it
holds no position (MODEL.md §4).
"""
