"""Parameter sweeps and Monte Carlo over scenarios, locally or on Dask: ``safb sweep``.

``safb.sweep(scenario, grid=..., samples=..., n_samples=..., seeds=..., seed=...)``
returns a pandas DataFrame, one row per run::

    import safb
    base = safb.Scenario(controller="tracking", duration=10.0)
    df = safb.sweep(
        base,
        grid={"controller": ["tracking", "pid"], "plant.mass": [0.6, 0.65, 0.8]},
        samples={"initial_state.attitude[0]": {"dist": "uniform", "low": -0.3, "high": 0.3}},
        n_samples=100,
        seed=7,
    )                                   # 2 × 3 × 100 = 600 runs
    df.groupby(["controller", "plant.mass"]).position_rms.median()

    from dask.distributed import Client
    df = safb.sweep(base, grid=..., executor=Client("tcp://scheduler:8786"))   # same rows

Needs the ``dask`` extra: ``pip install "safb[dask]"`` (pandas, pyarrow, tqdm, dask,
distributed); the core package does not.

Axes
----
An axis is a dotted path into the scenario's sections, the keywords of
``safb.Scenario`` in the scenario file's layout, with ``[i]`` for an element of
a vector:

==============================  ==================================================
``controller``                  the law: "paper", "tracking" or "pid"
``duration``, ``dt``            [s]
``params.<field>``              the controller's model (``Params``): ``params.mass``,
                                ``params.inertia_x``, ``params.max_rotor_speed``, …
``plant.<field>``               the true vehicle laid over params: ``plant.mass``,
                                ``plant.thrust_to_weight``, ``plant.motor_time_constant``, …
``gains.c[i]``, ``gains.gamma[i]``   the paper law's c1…c8 (``gains.c[0]`` is c1), γ1…γ10
``tracking_gains.<...>``        ``tracking_gains.roll.c1``, ``tracking_gains.leakage``,
                                ``tracking_gains.adaptation_rate[0]``, …
``pid_gains.<...>``             ``pid_gains.rate_p[0]``, ``pid_gains.tilt_max``, …
``initial_state.<v>[i]``        v in attitude (φ, θ, ψ), rates, position (x, y, z), velocity
``initial_estimates[i]``        (only when the scenario has initial estimates)
``setpoint.<field>``            roll, pitch, yaw, altitude
``reference.<...>``             the ``[reference]`` table: ``reference.shaping.omega_n``, …
``disturbance.<...>``           ``disturbance.force[0]`` [N], ``disturbance.torque[2]``,
                                ``disturbance.start_time``
``noise.<field>``               angle, rate, position, velocity (the σ of each), seed
``metrics.<field>``             settle_band, late_from, …
==============================  ==================================================

A path must exist in the base scenario (its value may be None, e.g. ``plant.mass``);
a whole vector can be set too (``"disturbance.force": [[0.1, 0, 0], [0.3, 0, 0]]``).
A bad name or value is refused with a ValueError naming it before anything runs:
every grid value and each sample distribution's bounds are tried on the base scenario.

Runs
----
``grid`` maps axes to lists of values; its runs are the product of the axes, in the
given order, the last axis fastest. ``samples`` maps axes to distributions, drawn
``n_samples`` times per grid point: ``{"dist": "uniform", "low": a, "high": b}`` or
``{"dist": "normal", "mean": m, "std": s}`` (optionally clipped to ``low``/``high``),
or in short ``("uniform", a, b)``, ``("normal", m, s)``.
Each (grid point, sample) is flown ``seeds`` times. Run ``i`` (0-based, grid outer,
then sample, then repetition) gets its own random 64-bit words, a counter-based hash
of (sweep seed, i, k) alone (SplitMix64's mixer: ``w(i, k) = mix(mix(key + (i+1)γ) +
(k+1)γ)``, ``key = mix(seed + γ)``): word 0 is the run's seed (the ``seed`` column,
given to the scenario as ``noise.seed`` unless ``noise.seed`` is an axis), words
2j+1, 2j+2 draw sample axis j (uniform: the top 53 bits of the first; normal:
Box-Muller on both).
Nothing depends on the chunking, the number of workers or the executor.

The frame's columns: ``run``, the grid axes, the sample axes (named as given),
``seed``, ``error`` (None, or why the core refused the run: its metrics are then NaN
and ``finite`` False), then the run's metrics under ``SimulationResult.metrics``' names, in SI units
(m, rad, s; ``safb.METRIC_FIELDS`` gives each one's unit): ``position_rms``,
``position_max``, ``position_rms_late``, …, ``overshoot_percent_x`` … (a per-axis
score as three columns), ``max_tilt`` [rad], ``attitude_effort``, ``reference_lag``,
``estimate_excursion_name``, ``bound_hits``, ``finite``, ``ticks``
(``safb.sweep.METRIC_COLUMNS``). Non-finite scores are NaN.

Executors
---------
``executor=None`` (local): chunks of ``chunk`` runs through the Rust batch path
(``simulate_batch(record=False)``, rayon, GIL released); the runs of a chunk are
grouped by law, dt and duration so that they stack. Two chunks are in flight, so the
next one is built while the current one runs. ``executor=`` a
``dask.distributed.Client``: each chunk is one task on a worker (one batch call there,
``threads`` per task, default the worker's thread count); the metrics stream back
(``as_completed``) with at most a few chunks per worker thread outstanding. Nothing
keeps trajectories, except for the runs named in ``keep_trajectories``: then
``sweep`` returns ``(frame, {run: SimulationResult})``.

``sweep_to_file`` (and ``safb sweep SWEEP.toml --out runs.parquet``) writes the rows
chunk by chunk (memory O(chunk), not O(runs)) to a temporary file renamed at the end:
an interrupted sweep (Ctrl-C cancels the outstanding tasks) leaves nothing behind.
Parquet (pyarrow) or CSV, by the extension.

SWEEP.toml
----------
::

    seed = 7          # the sweep seed (default 0)
    chunk = 1000      # runs per task (default 1000)
    seeds = 1         # repetitions of each point (default 1)

    [scenario]        # a scenario file's tables (safb.Scenario.load), nested
    duration = 10.0
    [scenario.controller]
    law = "tracking"

    [grid]
    controller = ["tracking", "pid"]
    "plant.mass" = [0.6, 0.65, 0.8]

    [samples]
    n = 100
    "initial_state.attitude[0]" = { dist = "uniform", low = -0.3, high = 0.3 }

Instead of ``[scenario]``, ``scenario = "path/to/scenario.toml"`` (relative to the
sweep file) names a scenario file.
"""

from __future__ import annotations

import itertools
import json
import math
import os
import re
import sys
import time
import types
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any, Union

import numpy as np

import safb
from safb import _metrics

__all__ = [
    "EXTRA_HINT",
    "MAX_CHUNK",
    "MAX_FRAME_RUNS",
    "MAX_SWEEP_RUNS",
    "METRIC_COLUMNS",
    "add_arguments",
    "load_sweep",
    "main",
    "plan_size",
    "run_args",
    "sweep",
    "sweep_to_file",
]

#: The most runs a sweep has (10⁸): more are refused before anything runs.
MAX_SWEEP_RUNS = 100_000_000
#: The most runs ``sweep`` returns as one in-memory DataFrame (10⁷, a few GB):
#: more go to a file with ``sweep_to_file``, chunk by chunk.
MAX_FRAME_RUNS = 10_000_000
#: The most runs per chunk: one chunk is one ``simulate_batch`` (its ``MAX_BATCH_RUNS``, 2²⁰).
MAX_CHUNK = 1 << 20

EXTRA_HINT = 'safb sweeps need the dask extra: pip install "safb[dask]" (from a clone: pip install ".[dask]")'

_PathLike = Union[str, "os.PathLike[str]"]

#: The metric columns, in order, and their kinds ("f" float, "i" int, "b" bool, "s" str,
#: "o" int or None): ``SimulationResult.metrics``' names, laid flat (``safb._metrics``).
METRIC_COLUMNS: tuple[tuple[str, str], ...] = _metrics.METRIC_COLUMNS

# The sections of a scenario (keywords of safb.Scenario), as plain data.
_SCALARS = ("controller", "duration", "dt")
_SECTIONS = tuple(name for name in safb.Scenario.FIELDS if name not in _SCALARS)
_TOKEN = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)((?:\[\d+\])*)")
_INDEX = re.compile(r"\[(\d+)\]")


def _need(module: str) -> Any:
    """Import an optional dependency of the dask extra, or a clear ImportError."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError as e:
        raise ImportError(f"{EXTRA_HINT} ({module} is missing: {e})") from e


# ---------------------------------------------------------------------------------------------
# Scenario sections and axis paths


def _sections(s: safb.Scenario) -> dict[str, Any]:
    """The scenario as plain data: the keywords safb.Scenario takes."""
    g = s.gains
    st = s.initial_state
    sp = s.setpoint
    est = s.initial_estimates
    return {
        "controller": s.controller,
        "duration": s.duration,
        "dt": s.dt,
        "params": s.params.to_dict(),
        "gains": {"c": [float(v) for v in g.c], "gamma": [float(v) for v in g.gamma]},
        "initial_state": {
            "attitude": [float(v) for v in st.attitude],
            "rates": [float(v) for v in st.rates],
            "position": [float(v) for v in st.position],
            "velocity": [float(v) for v in st.velocity],
        },
        "setpoint": {"roll": sp.roll, "pitch": sp.pitch, "yaw": sp.yaw, "altitude": sp.altitude},
        "initial_estimates": None if est is None else [float(v) for v in est],
        "tracking_gains": s.tracking_gains.to_dict(),
        "pid_gains": s.pid_gains,
        "reference": s.reference.to_dict(),
        "plant": s.plant,
        "disturbance": s.disturbance,
        "noise": s.noise,
        "metrics": s.metrics,
    }


def _build(section: str, value: Any) -> Any:
    """A section's plain data as the keyword value safb.Scenario takes."""
    if section == "params":
        return safb.Params(**value)
    if section == "gains":
        return safb.Gains(c=value["c"], gamma=value["gamma"])
    if section == "initial_state":
        return safb.State(**value)
    if section == "setpoint":
        return safb.Setpoint(**value)
    return value


def _parse(name: Any) -> tuple[Any, ...]:
    """An axis name as its path: ("plant", "mass"), ("initial_state", "attitude", 0), ..."""
    if not isinstance(name, str) or not name:
        raise ValueError(f"axis {name!r}: an axis is a dotted path such as 'plant.mass' (see safb.sweep)")
    path: list[Any] = []
    for part in name.split("."):
        m = _TOKEN.fullmatch(part)
        if m is None:
            raise ValueError(f"axis {name!r}: {part!r} is not a name with optional [i] indices")
        path.append(m.group(1))
        path.extend(int(i) for i in _INDEX.findall(m.group(2)))
    head = path[0]
    if head in _SCALARS:
        if len(path) != 1:
            raise ValueError(f"axis {name!r}: {head!r} has no fields")
    elif head not in _SECTIONS:
        known = ", ".join((*_SCALARS, *_SECTIONS))
        raise ValueError(f"axis {name!r}: unknown section {head!r} (expected one of: {known})")
    elif len(path) == 1:
        raise ValueError(f"axis {name!r}: name a field of {head!r}, e.g. {head}.<field>")
    return tuple(path)


def _check_path(name: str, path: tuple[Any, ...], sections: Mapping[str, Any]) -> None:
    """The path must lead to an existing field of the base scenario."""
    node: Any = sections
    where = ""
    for i, key in enumerate(path):
        last = i == len(path) - 1
        if isinstance(key, int):
            if not isinstance(node, list):
                raise ValueError(f"axis {name!r}: {where or 'it'} is not a vector (cannot index [{key}])")
            if key >= len(node):
                raise ValueError(f"axis {name!r}: index [{key}] is out of range ({where} has {len(node)} elements)")
            where += f"[{key}]"
        else:
            if not isinstance(node, dict):
                what = "unset (None) in the base scenario" if node is None else "not a table"
                raise ValueError(f"axis {name!r}: {where} is {what}, it has no field {key!r}")
            if key not in node:
                known = ", ".join(sorted(str(k) for k in node))
                raise ValueError(
                    f"axis {name!r}: unknown field {key!r} in {where or 'the scenario'} (expected one of: {known})"
                )
            where = f"{where}.{key}" if where else key
        node = node[key]
        if last:
            return


def _plain(value: Any) -> Any:
    """numpy scalars and arrays as Python values (so that rows and TOML agree)."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    if isinstance(value, list):
        return [_plain(v) for v in value]
    return value


# ---------------------------------------------------------------------------------------------
# Distributions


_U53 = 2.0**-53
_GAMMA = np.uint64(0x9E3779B97F4A7C15)


def _mix(z: np.ndarray) -> np.ndarray:
    """SplitMix64's finaliser, on uint64 arrays (wrapping)."""
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


def _words(seed: int, runs: np.ndarray, n: int) -> np.ndarray:
    """Run i's n random words, a counter-based hash of (seed, i, k) alone:
    w(i, k) = mix(mix(key + (i + 1) γ) + (k + 1) γ), key = mix(seed + γ), mix SplitMix64's."""
    with np.errstate(over="ignore"):
        key = _mix(np.array([seed], dtype=np.uint64) + _GAMMA)
        row = _mix(key + (runs + np.uint64(1)) * _GAMMA)
        k = (np.arange(n, dtype=np.uint64) + np.uint64(1)) * _GAMMA
        return _mix(row[:, None] + k[None, :])


def _shallow(v: Any) -> Any:
    return dict(v) if isinstance(v, dict) else list(v) if isinstance(v, list) else v


def _dist(name: str, spec: Any) -> tuple[str, float, float, float | None, float | None]:
    """A sample distribution as (kind, a, b, low, high): uniform (low, high) or normal (mean, std)."""
    if isinstance(spec, (tuple, list)) and len(spec) == 3 and isinstance(spec[0], str):
        spec = {
            "dist": spec[0],
            ("low" if spec[0] == "uniform" else "mean"): spec[1],
            ("high" if spec[0] == "uniform" else "std"): spec[2],
        }
    if not isinstance(spec, Mapping):
        raise ValueError(
            f"samples axis {name!r}: a distribution is a dict such as "
            "{'dist': 'uniform', 'low': 0, 'high': 1} or {'dist': 'normal', 'mean': 0, 'std': 1}, "
            f"got {spec!r}"
        )
    kind = spec.get("dist")
    allowed = {"uniform": {"dist", "low", "high"}, "normal": {"dist", "mean", "std", "low", "high"}}
    if kind not in allowed:
        raise ValueError(f"samples axis {name!r}: dist must be 'uniform' or 'normal', got {kind!r}")
    extra = set(spec) - allowed[kind]
    if extra:
        raise ValueError(f"samples axis {name!r}: unknown key(s) {sorted(extra)} for a {kind} distribution")

    def num(key: str, required: bool) -> float | None:
        v = spec.get(key)
        if v is None:
            if required:
                raise ValueError(f"samples axis {name!r}: a {kind} distribution needs {key!r}")
            return None
        if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) or not math.isfinite(v):
            raise ValueError(f"samples axis {name!r}: {key} must be a finite number, got {v!r}")
        return float(v)

    if kind == "uniform":
        lo, hi = num("low", True), num("high", True)
        assert lo is not None and hi is not None
        if not lo <= hi:
            raise ValueError(f"samples axis {name!r}: low {lo} must not exceed high {hi}")
        return ("uniform", lo, hi, lo, hi)
    mean, std = num("mean", True), num("std", True)
    assert mean is not None and std is not None
    if std < 0:
        raise ValueError(f"samples axis {name!r}: std must be >= 0, got {std}")
    lo, hi = num("low", False), num("high", False)
    if lo is not None and hi is not None and not lo <= hi:
        raise ValueError(f"samples axis {name!r}: low {lo} must not exceed high {hi}")
    return ("normal", mean, std, lo, hi)


def _draw(dist: tuple[str, float, float, float | None, float | None], w1: int, w2: int) -> float:
    kind, a, b, lo, hi = dist
    if kind == "uniform":
        return a + (b - a) * ((w1 >> 11) * _U53)
    u1 = ((w1 >> 11) + 1) * _U53  # (0, 1]
    u2 = (w2 >> 11) * _U53
    v = a + b * math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)
    if lo is not None:
        v = max(lo, v)
    if hi is not None:
        v = min(hi, v)
    return v


# ---------------------------------------------------------------------------------------------
# The plan: everything a worker needs to build runs start..stop


class _Plan:
    """A validated sweep: the base scenario, the axes, the counts and the seed (picklable)."""

    def __init__(
        self,
        scenario: safb.Scenario,
        grid: Mapping[str, Sequence[Any]] | None,
        samples: Mapping[str, Any] | None,
        n_samples: int | None,
        seeds: int,
        seed: int,
    ) -> None:
        if not isinstance(scenario, safb.Scenario):
            raise TypeError(f"scenario must be a safb.Scenario, got {type(scenario).__name__}")
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed < 2**64:
            raise ValueError(f"seed must be an integer in 0..2**64-1, got {seed!r}")
        if isinstance(seeds, bool) or not isinstance(seeds, (int, np.integer)) or seeds < 1:
            raise ValueError(f"seeds must be a positive integer (repetitions of each point), got {seeds!r}")
        grid = dict(grid or {})
        samples = dict(samples or {})
        if samples and n_samples is None:
            raise ValueError("samples need n_samples (how many draws per grid point)")
        if n_samples is not None and (
            isinstance(n_samples, bool) or not isinstance(n_samples, (int, np.integer)) or n_samples < 1
        ):
            raise ValueError(f"n_samples must be a positive integer, got {n_samples!r}")
        both = set(grid) & set(samples)
        if both:
            raise ValueError(f"axis {sorted(both)[0]!r} is both in grid and samples")
        self.scenario = scenario
        self.base = _sections(scenario)
        self.grid_names = list(grid)
        self.grid_paths = []
        self.grid_values: list[list[Any]] = []
        for name in self.grid_names:
            path = _parse(name)
            _check_path(name, path, self.base)
            values = grid[name]
            if isinstance(values, (str, bytes)) or not isinstance(values, (Sequence, np.ndarray)):
                raise ValueError(f"grid axis {name!r}: its values must be a list, got {values!r}")
            values = [_plain(v) for v in values]
            if not values:
                raise ValueError(f"grid axis {name!r}: no values")
            self.grid_paths.append(path)
            self.grid_values.append(values)
        self.sample_names = list(samples)
        self.sample_paths = []
        self.sample_dists = []
        for name in self.sample_names:
            path = _parse(name)
            _check_path(name, path, self.base)
            self.sample_paths.append(path)
            self.sample_dists.append(_dist(name, samples[name]))
        self.n_samples = 1 if n_samples is None else int(n_samples)
        self.seeds = int(seeds)
        self.seed = int(seed)
        self.seed_axis = ("noise", "seed") in self.grid_paths or ("noise", "seed") in self.sample_paths
        self.grid_shape = [len(v) for v in self.grid_values]
        self.points = math.prod(self.grid_shape)
        self.size = self.points * self.n_samples * self.seeds
        self._validate()

    def _validate(self) -> None:
        """Every grid value and each distribution's bounds tried on the base scenario."""
        for name, path, values in zip(self.grid_names, self.grid_paths, self.grid_values):
            for v in values:
                self._try(f"grid axis {name!r} value {v!r}", [(path, v)])
        for name, path, dist in zip(self.sample_names, self.sample_paths, self.sample_dists):
            kind, a, b, lo, hi = dist
            probes = [a, b] if kind == "uniform" else [a] + [x for x in (lo, hi) if x is not None]
            for v in probes:
                self._try(f"samples axis {name!r} value {v!r}", [(path, v)])
        if self.size:
            self._try("run 0", self.changes(0)[1])

    def _try(self, what: str, changes: list[tuple[tuple[Any, ...], Any]]) -> None:
        try:
            self.build(changes)
        except (ValueError, TypeError, KeyError, OverflowError) as e:
            raise ValueError(f"{what}: {e}") from e

    def changes_many(self, start: int, stop: int) -> list[tuple[list[Any], list[tuple[tuple[Any, ...], Any]], int]]:
        """Runs start..stop: each one's axis values (grid, then samples), its changes to the
        base and its seed (the draws vectorised over the runs, element by element the same)."""
        runs = np.arange(start, stop, dtype=np.uint64)
        w = _words(self.seed, runs, 1 + 2 * len(self.sample_dists))
        points = np.arange(start, stop, dtype=np.int64) // (self.n_samples * self.seeds)
        idx = np.unravel_index(points, self.grid_shape) if self.grid_shape else ()
        columns: list[list[Any]] = [[vals[int(k)] for k in ks] for vals, ks in zip(self.grid_values, idx)]
        for j, dist in enumerate(self.sample_dists):
            kind, a, b, lo, hi = dist
            if kind == "uniform":
                columns.append((a + (b - a) * ((w[:, 1 + 2 * j] >> np.uint64(11)).astype(np.float64) * _U53)).tolist())
            else:
                columns.append(
                    [
                        _draw(dist, int(w1), int(w2))
                        for w1, w2 in zip(w[:, 1 + 2 * j].tolist(), w[:, 2 + 2 * j].tolist())
                    ]
                )
        paths = self.grid_paths + self.sample_paths
        out = []
        for r, run_seed in enumerate(w[:, 0].tolist()):
            values = [col[r] for col in columns]
            changes: list[tuple[tuple[Any, ...], Any]] = []
            if not self.seed_axis:
                changes.append((("noise", "seed"), run_seed))
            changes.extend(zip(paths, values))
            out.append((values, changes, run_seed))
        return out

    def changes(self, i: int) -> tuple[list[Any], list[tuple[tuple[Any, ...], Any]], int]:
        """Run i's axis values, its changes to the base and its seed."""
        return self.changes_many(i, i + 1)[0]

    def build(self, changes: list[tuple[tuple[Any, ...], Any]]) -> safb.Scenario:
        sec: dict[str, Any] = {}
        for path, v in changes:
            head = path[0]
            if len(path) == 1:
                sec[head] = v
                continue
            if head not in sec:
                sec[head] = _shallow(self.base[head])
            node = sec[head]
            for key in path[1:-1]:  # copy the containers along the path, not the whole section
                node[key] = _shallow(node[key])
                node = node[key]
            node[path[-1]] = v
        return self.scenario.replace(**{k: _build(k, v) for k, v in sec.items()})

    @property
    def axis_names(self) -> list[str]:
        return self.grid_names + self.sample_names


def plan_size(
    *,
    grid: Mapping[str, Sequence[Any]] | None = None,
    n_samples: int | None = None,
    seeds: int = 1,
) -> int:
    """How many runs a sweep has: the product of the grid's axes × n_samples × seeds."""
    return math.prod(len(v) for v in (grid or {}).values()) * (n_samples or 1) * seeds


# ---------------------------------------------------------------------------------------------
# One chunk (what a Dask task runs)


def _metric_columns(ms: Sequence[Mapping[str, Any] | None], names: Sequence[Sequence[str]]) -> dict[str, Any]:
    """The runs' metrics dicts (None: refused) as the frame's columns, vectorised: the
    same names and values as ``safb._metrics.flat`` (non-finite floats: NaN; a refused
    run: NaN, 0, None, False)."""
    kinds = dict(METRIC_COLUMNS)
    cols: dict[str, Any] = {}
    for col, key, axis in _metrics.SOURCES:
        kind = kinds[col]
        if kind == "f":
            if axis is None:
                v = np.array([m[key] if m is not None else math.nan for m in ms], dtype=np.float64)
            else:
                v = np.array([m[key][axis] if m is not None else math.nan for m in ms], dtype=np.float64)
            v[~np.isfinite(v)] = math.nan
            cols[col] = v
        elif kind == "i":
            cols[col] = np.array([m[key] if m is not None else 0 for m in ms], dtype=np.int64)
        elif kind == "b":
            cols[col] = np.array([bool(m[key]) if m is not None else False for m in ms], dtype=bool)
        else:
            cols[col] = [None if m is None else m[key] for m in ms]
    est: list[str | None] = []
    for m, n in zip(ms, names):
        i = None if m is None else m["estimate_excursion_index"]
        est.append(n[i] if i is not None and 0 <= i < len(n) else None)
    cols["estimate_excursion_name"] = est
    return {name: cols[name] for name, _ in METRIC_COLUMNS}


def _run_chunk(
    plan: _Plan, start: int, stop: int, keep: Sequence[int] = (), threads: int | None = None
) -> tuple[int, dict[str, Any], dict[int, Any]]:
    """Runs start..stop of the plan, metrics only: (start, columns, {run: SimulationResult} for `keep`)."""
    if threads == -1:  # on a Dask worker: as many threads as the worker has
        try:
            from distributed import get_worker

            threads = max(1, int(get_worker().state.nthreads))
        except Exception:  # pragma: no cover - not on a worker
            threads = None
    runs = range(start, stop)
    axis_values: list[list[Any]] = []
    seeds: list[int] = []
    scenarios: list[safb.Scenario | None] = []
    metrics: list[Mapping[str, Any] | None] = [None] * len(runs)
    est_names: list[Sequence[str]] = [()] * len(runs)
    errors: list[str | None] = [None] * len(runs)
    for j, (values, changes, run_seed) in enumerate(plan.changes_many(start, stop)):
        axis_values.append(values)
        seeds.append(run_seed)
        try:
            scenarios.append(plan.build(changes))
        except (ValueError, TypeError) as e:  # a sampled value outside the domain
            scenarios.append(None)
            errors[j] = f"refused: {e}"
    # Stack the runs that share law, dt and duration.
    groups: dict[tuple[str, float, float], list[int]] = {}
    for j, s in enumerate(scenarios):
        if s is not None:
            groups.setdefault((s.controller, s.dt, s.duration), []).append(j)
    for members in groups.values():
        batch = [s for s in (scenarios[j] for j in members) if s is not None]
        try:
            result = safb.simulate_batch(batch, record=False, threads=threads)
            names = result.estimate_names
            for j, m in zip(members, result.metrics):
                metrics[j], est_names[j] = m, names
        except safb.SafbError:
            for j, one in zip(members, batch):  # one run stopped the batch: run them one by one
                try:
                    r = safb.simulate_batch([one], record=False, threads=1)
                    metrics[j], est_names[j] = r.metrics[0], r.estimate_names
                except safb.SafbError as e:
                    errors[j] = re.sub(r"^run 0: ", "", str(e))  # the batch of one's index, not the sweep's
    columns: dict[str, Any] = {"run": np.arange(start, stop, dtype=np.int64)}
    for k, name in enumerate(plan.axis_names):
        columns[name] = [v[k] for v in axis_values]
    columns["seed"] = np.array(seeds, dtype=np.uint64)
    columns["error"] = errors
    columns.update(_metric_columns(metrics, est_names))
    trajectories: dict[int, Any] = {}
    for i in keep:
        s = scenarios[i - start] if start <= i < stop else None
        if s is not None:
            try:
                trajectories[i] = safb.simulate(s)
            except safb.SafbError:
                pass
    return start, columns, trajectories


# ---------------------------------------------------------------------------------------------
# Executors


def _chunks(size: int, chunk: int) -> list[tuple[int, int]]:
    return [(a, min(a + chunk, size)) for a in range(0, size, chunk)]


class _Bar:
    def __init__(self, total: int, enabled: bool | None, desc: str) -> None:
        if enabled is None:
            enabled = sys.stderr.isatty()
        self.bar = None
        if enabled:
            tqdm = _need("tqdm")
            self.bar = tqdm.tqdm(total=total, unit="run", desc=desc, file=sys.stderr, smoothing=0.1)

    def update(self, n: int) -> None:
        if self.bar is not None:
            self.bar.update(n)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _stream(
    plan: _Plan,
    *,
    executor: Any,
    chunk: int,
    keep: Sequence[int],
    threads: int | None,
    progress: bool | None,
) -> Iterator[tuple[dict[str, Any], dict[int, Any]]]:
    """The chunks' columns in run order, a bounded number in flight."""
    spans = _chunks(plan.size, chunk)
    keep_of = {span: [i for i in keep if span[0] <= i < span[1]] for span in spans}
    bar = _Bar(plan.size, progress, "sweep" if executor is None else "sweep (dask)")
    pending: dict[int, tuple[dict[str, Any], dict[int, Any]]] = {}
    next_start = 0

    def ready() -> Iterator[tuple[dict[str, Any], dict[int, Any]]]:
        nonlocal next_start
        while next_start in pending:
            cols, traj = pending.pop(next_start)
            next_start += len(cols["run"])
            yield cols, traj

    try:
        if executor is None:
            # On the calling thread, one chunk at a time: the batch runs on every core and, on the
            # main thread, answers Ctrl-C within milliseconds (a worker thread would finish its chunk).
            for span in spans:
                start, cols, traj = _run_chunk(plan, span[0], span[1], keep_of[span], threads)
                bar.update(len(cols["run"]))
                pending[start] = (cols, traj)
                yield from ready()
        else:
            distributed = _need("distributed")
            client = executor
            if not isinstance(client, distributed.Client):
                raise TypeError(
                    f"executor must be None (local) or a dask.distributed.Client, got {type(client).__name__}"
                )
            nthreads = sum(client.nthreads().values()) or 1
            window = max(2, 2 * nthreads)
            plan_f = client.scatter(plan, broadcast=True, hash=False)
            todo = iter(spans)
            futures = []
            task_threads = -1 if threads is None else threads
            for span in itertools.islice(todo, window):
                futures.append(
                    client.submit(_run_chunk, plan_f, span[0], span[1], keep_of[span], task_threads, pure=False)
                )
            ac = distributed.as_completed(futures)
            try:
                for f in ac:
                    start, cols, traj = f.result()
                    f.release()
                    bar.update(len(cols["run"]))
                    pending[start] = (cols, traj)
                    nxt = next(todo, None)
                    if nxt is not None:
                        ac.add(
                            client.submit(_run_chunk, plan_f, nxt[0], nxt[1], keep_of[nxt], task_threads, pure=False)
                        )
                    yield from ready()
            except BaseException:
                outstanding = [f for f in ac.futures] if hasattr(ac, "futures") else []
                client.cancel(outstanding + futures, force=True)
                raise
            finally:
                client.cancel([plan_f])
    finally:
        bar.close()


def _frame(plan: _Plan, cols_list: list[dict[str, Any]]) -> Any:
    pd = _need("pandas")
    names = ["run", *plan.axis_names, "seed", "error", *(n for n, _ in METRIC_COLUMNS)]
    # The text columns as pandas' string dtype (missing: <NA>), an int-or-None one as Int64:
    # the same after a parquet round trip.
    dtypes = {"error": "string"}
    dtypes.update({n: "string" if k == "s" else "Int64" for n, k in METRIC_COLUMNS if k in ("s", "o")})
    if not cols_list:
        return pd.DataFrame({n: [] for n in names}).astype(dtypes)
    out: dict[str, Any] = {}
    for n in names:
        parts = [c[n] for c in cols_list]
        if isinstance(parts[0], np.ndarray):
            out[n] = np.concatenate(parts)
        else:
            out[n] = [v for p in parts for v in p]
    frame = pd.DataFrame(out, columns=names)
    return frame.astype(dtypes)


def _setup(
    scenario: safb.Scenario,
    grid: Mapping[str, Sequence[Any]] | None,
    samples: Mapping[str, Any] | None,
    n_samples: int | None,
    seeds: int,
    seed: int,
    chunk: int,
    keep_trajectories: Sequence[int] | None,
    max_runs: int = MAX_SWEEP_RUNS,
) -> tuple[_Plan, list[int]]:
    _need("pandas")
    if isinstance(chunk, bool) or not isinstance(chunk, (int, np.integer)) or chunk < 1:
        raise ValueError(f"chunk must be a positive integer, got {chunk!r}")
    if chunk > MAX_CHUNK:
        raise ValueError(f"chunk is {chunk}: over the cap MAX_CHUNK = {MAX_CHUNK} (runs per batch)")
    plan = _Plan(scenario, grid, samples, n_samples, seeds, seed)
    if plan.size > max_runs:
        cap = "MAX_SWEEP_RUNS" if max_runs == MAX_SWEEP_RUNS else "MAX_FRAME_RUNS"
        hint = "" if max_runs == MAX_SWEEP_RUNS else " (sweep_to_file writes more, chunk by chunk)"
        raise ValueError(
            f"the sweep has {plan.size} runs (grid points × n_samples × seeds): over the cap {cap} = {max_runs}{hint}"
        )
    keep = sorted({int(i) for i in (keep_trajectories or ())})
    bad = [i for i in keep if not 0 <= i < plan.size]
    if bad:
        raise ValueError(f"keep_trajectories: run {bad[0]} is not in 0..{plan.size - 1}")
    return plan, keep


def sweep(
    scenario: safb.Scenario,
    *,
    grid: Mapping[str, Sequence[Any]] | None = None,
    samples: Mapping[str, Any] | None = None,
    n_samples: int | None = None,
    seeds: int = 1,
    seed: int = 0,
    executor: Any = None,
    chunk: int = 1000,
    threads: int | None = None,
    keep_trajectories: Sequence[int] | None = None,
    progress: bool | None = None,
) -> Any:
    """Runs a sweep (see the module) and returns a pandas DataFrame, one row per run in
    run order; with ``keep_trajectories`` (run indices), ``(frame, {run: SimulationResult})``.

    ``executor`` None runs locally (``threads`` rayon threads, default every core); a
    ``dask.distributed.Client`` runs each chunk as a task (``threads`` per task, default
    the worker's). ``progress``: a tqdm bar on stderr (default: when stderr is a terminal)."""
    plan, keep = _setup(scenario, grid, samples, n_samples, seeds, seed, chunk, keep_trajectories, MAX_FRAME_RUNS)
    pd = _need("pandas")
    frames: list[Any] = []  # each chunk as a frame at once: numpy columns, not Python lists
    trajectories: dict[int, Any] = {}
    for cols, traj in _stream(plan, executor=executor, chunk=int(chunk), keep=keep, threads=threads, progress=progress):
        frames.append(_frame(plan, [cols]))
        trajectories.update(traj)
    frame = pd.concat(frames, ignore_index=True) if len(frames) > 1 else frames[0] if frames else _frame(plan, [])
    if keep_trajectories is not None:
        return frame, trajectories
    return frame


# ---------------------------------------------------------------------------------------------
# Files


def _format(path: Path) -> str:
    ext = path.suffix.lower()
    if ext in (".parquet", ".pq"):
        return "parquet"
    if ext == ".csv":
        return "csv"
    raise ValueError(f"--out {path}: the extension must be .parquet (or .pq) or .csv")


def sweep_to_file(
    scenario: safb.Scenario,
    out: _PathLike,
    *,
    grid: Mapping[str, Sequence[Any]] | None = None,
    samples: Mapping[str, Any] | None = None,
    n_samples: int | None = None,
    seeds: int = 1,
    seed: int = 0,
    executor: Any = None,
    chunk: int = 1000,
    threads: int | None = None,
    progress: bool | None = None,
) -> int:
    """As ``sweep``, the rows written chunk by chunk to ``out`` (.parquet through pyarrow,
    or .csv) under a temporary name, renamed when complete; returns the number of rows.
    Memory stays O(chunk). On an error or Ctrl-C nothing is left behind."""
    out = Path(out)
    kind = _format(out)
    plan, _ = _setup(scenario, grid, samples, n_samples, seeds, seed, chunk, None)
    if kind == "parquet":
        pa = _need("pyarrow")
        pq = _need("pyarrow.parquet")
    if out.parent and not out.parent.exists():
        raise ValueError(f"--out {out}: the directory {out.parent} does not exist")
    tmp = out.with_name(f".{out.name}.tmp{os.getpid()}")
    rows = 0
    writer: Any = None
    schema: Any = None
    try:
        with open(tmp, "wb") as fh:
            for cols, _ in _stream(
                plan, executor=executor, chunk=int(chunk), keep=(), threads=threads, progress=progress
            ):
                frame = _frame(plan, [cols])
                if kind == "csv":
                    fh.write(frame.to_csv(index=False, header=rows == 0).encode("utf-8"))
                else:
                    if schema is None:
                        schema = _schema(pa, pa.Schema.from_pandas(frame, preserve_index=False))
                        writer = pq.ParquetWriter(fh, schema)
                    writer.write_table(pa.Table.from_pandas(frame, schema=schema, preserve_index=False))
                rows += len(frame)
            if kind == "parquet":
                if writer is None:  # no runs: an empty file with the columns
                    frame = _frame(plan, [])
                    pq.write_table(pa.Table.from_pandas(frame, preserve_index=False), fh)
                else:
                    writer.close()
                    writer = None
        os.replace(tmp, out)
    finally:
        if writer is not None:
            try:
                writer.close()
            except Exception:
                pass
        if tmp.exists():
            tmp.unlink()
    return rows


def _schema(pa: Any, schema: Any) -> Any:
    """Columns that are all None in the first chunk are strings (error, the excursion's estimate)."""
    fields = [pa.field(f.name, pa.string()) if pa.types.is_null(f.type) else f for f in schema]
    return pa.schema(fields, metadata=schema.metadata)


# ---------------------------------------------------------------------------------------------
# SWEEP.toml and the command line


def _toml_loads(text: str) -> dict[str, Any]:
    try:
        import tomllib  # type: ignore[import-not-found]
    except ImportError:  # Python < 3.11
        tomllib = _need("tomli")
    return tomllib.loads(text)


_SWEEP_KEYS = {"scenario", "grid", "samples", "seed", "seeds", "chunk"}


def load_sweep(path: _PathLike) -> dict[str, Any]:
    """A SWEEP.toml (see the module) as the keywords of ``sweep``: scenario, grid,
    samples, n_samples, seeds, seed, chunk. Unknown keys are refused by name."""
    path = Path(path)
    data = _toml_loads(path.read_text(encoding="utf-8"))
    unknown = set(data) - _SWEEP_KEYS
    if unknown:
        raise ValueError(f"{path}: unknown key(s) {sorted(unknown)} (expected: {', '.join(sorted(_SWEEP_KEYS))})")
    sc = data.get("scenario", {})
    if isinstance(sc, str):
        scenario = safb.Scenario.load(path.parent / sc)
    elif isinstance(sc, Mapping):
        try:
            scenario = safb.Scenario.from_json(json.dumps(sc))
        except (ValueError, TypeError) as e:
            raise ValueError(f"{path}: [scenario]: {e}") from e
    else:
        raise ValueError(f"{path}: scenario must be a table or a scenario file's path")
    samples = dict(data.get("samples", {}))
    n = samples.pop("n", None)
    if samples and n is None:
        raise ValueError(f"{path}: [samples] needs n (draws per grid point)")
    grid = data.get("grid", {})
    if not isinstance(grid, Mapping):
        raise ValueError(f"{path}: [grid] must be a table of axis = [values]")
    return {
        "scenario": scenario,
        "grid": dict(grid),
        "samples": samples,
        "n_samples": n,
        "seeds": data.get("seeds", 1),
        "seed": data.get("seed", 0),
        "chunk": data.get("chunk", 1000),
    }


def add_arguments(parser: Any) -> Any:
    """The arguments of ``safb sweep`` on an argparse parser (or subparser)."""
    parser.add_argument(
        "config", type=Path, metavar="SWEEP.toml", help="the sweep: [scenario], [grid], [samples], seed, chunk"
    )
    parser.add_argument("--out", type=Path, required=True, metavar="FILE", help="the runs' table: .parquet or .csv")
    parser.add_argument(
        "--scheduler", metavar="ADDRESS", help="a Dask scheduler (e.g. tcp://host:8786); default: local"
    )
    parser.add_argument("--chunk", type=int, metavar="N", help="runs per task (default: the file's chunk, else 1000)")
    parser.add_argument(
        "--threads", type=int, metavar="N", help="threads per batch (default: every core, or the worker's)"
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    return parser


def run_args(args: Any) -> int:
    """``safb sweep`` with parsed arguments (see add_arguments)."""
    try:
        spec = load_sweep(args.config)
        if args.chunk is not None:
            spec["chunk"] = args.chunk
        client = None
        if args.scheduler:
            distributed = _need("distributed")
            client = distributed.Client(args.scheduler)
        try:
            started = time.perf_counter()
            n = sweep_to_file(
                spec.pop("scenario"),
                args.out,
                executor=client,
                threads=args.threads,
                progress=not args.no_progress,
                **spec,
            )
            wall = time.perf_counter() - started
        finally:
            if client is not None:
                client.close()
    except KeyboardInterrupt:
        print("safb: interrupted; nothing written", file=sys.stderr)
        return 130
    except (ValueError, TypeError, OSError, ImportError) as e:
        print(f"safb: error: {e}", file=sys.stderr)
        return 1
    print(f"wrote {n} runs to {args.out} in {wall:.1f} s")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """``safb sweep SWEEP.toml --out runs.parquet [--scheduler ADDRESS]``."""
    import argparse

    parser = argparse.ArgumentParser(
        prog="safb sweep", description="Run a parameter sweep (safb.sweep) and write its runs."
    )
    add_arguments(parser)
    return run_args(parser.parse_args(argv))


class _CallableModule(types.ModuleType):
    """``safb.sweep(...)`` calls ``safb.sweep.sweep(...)``: the module is callable."""

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        return sweep(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule

if __name__ == "__main__":  # python -m safb.sweep: run the package's module (picklable for Dask)
    from safb.sweep import main as _main

    raise SystemExit(_main())
