"""Parameter sweeps and Monte Carlo over scenarios, locally or on Dask: ``safb.sweep(scenario,
grid=..., samples=..., n_samples=..., seeds=..., seed=...)`` returns a pandas DataFrame, one
row per run; ``safb sweep SWEEP.toml --out runs.parquet`` writes one. docs/sweeps.md is the
guide (axes, seeds, columns, executors, SWEEP.toml).

An axis is a dotted path, as ``Scenario.with_overrides`` takes it; a bad one is refused with
a ValueError naming it before anything runs. Run i draws from the core's generator,
``NormalStream(run_seed(seed, i))`` (``sweep_draws``), so nothing depends on the chunking or
the executor. Each chunk is one ``simulate_batch(record=False, errors="return")``: a run that
fails is that row's ``error``. Needs the ``dask`` extra (pandas, pyarrow, tqdm, distributed).
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import importlib
import itertools
import json
import math
import os
import sys
import time
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any, Union

import numpy as np

import safb
from safb import _files, _metrics
from safb._safb import sweep_draws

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


def _need(module: str) -> Any:
    """Import an optional dependency of the dask extra, or a clear ImportError."""
    try:
        return importlib.import_module(module)
    except ImportError as e:
        raise ImportError(f"{EXTRA_HINT} ({module} is missing: {e})") from e


def _count(name: str, v: Any, hint: str = "") -> int:
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
        raise ValueError(f"{name} must be a positive integer{hint}, got {v!r}")
    return int(v)


def _dist(name: str, spec: Any) -> tuple[str, float, float, float | None, float | None]:
    """A sample distribution as ``sweep_draws`` takes it, ("uniform", low, high, None, None)
    or ("normal", mean, std, low, high), its domain checked by the core."""
    where = f"samples axis {name!r}"
    if isinstance(spec, (tuple, list)) and len(spec) == 3 and isinstance(spec[0], str):
        a, b = ("low", "high") if spec[0] == "uniform" else ("mean", "std")
        spec = {"dist": spec[0], a: spec[1], b: spec[2]}
    keys = {"uniform": ("low", "high"), "normal": ("mean", "std", "low", "high")}
    kind = spec.get("dist") if isinstance(spec, Mapping) else None
    if kind not in keys or set(spec) - {"dist", *keys[kind]} or any(k not in spec for k in keys[kind][:2]):
        raise ValueError(
            f"{where}: a distribution is {{'dist': 'uniform', 'low': a, 'high': b}} or "
            f"{{'dist': 'normal', 'mean': m, 'std': s}} (optionally clipped to 'low', 'high'), got {spec!r}"
        )
    if any(isinstance(spec[k], bool) for k in keys[kind] if k in spec):
        raise ValueError(f"{where}: its bounds must be numbers, got {spec!r}")
    dist: Any = (kind, *(spec.get(k) for k in keys[kind]), None, None)[:5]
    try:
        sweep_draws(0, 0, 0, [dist])
    except (ValueError, TypeError) as e:
        raise ValueError(f"{where}: {e}") from e
    return dist


class _Plan:
    """A validated sweep: the base scenario, the axes, the counts and the seed (picklable)."""

    def __init__(
        self, scenario: Any, grid: Any, samples: Any, n_samples: Any, seeds: Any, seed: Any, chunk: Any = 1
    ) -> None:
        _need("pandas")
        if _count("chunk", chunk) > MAX_CHUNK:
            raise ValueError(f"chunk is {chunk}: over the cap MAX_CHUNK = {MAX_CHUNK} (runs per batch)")
        if not isinstance(scenario, safb.Scenario):
            raise TypeError(f"scenario must be a safb.Scenario, got {type(scenario).__name__}")
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed < 2**64:
            raise ValueError(f"seed must be an integer in 0..2**64-1, got {seed!r}")
        self.seeds = _count("seeds", seeds, " (repetitions of each point)")
        grid, samples = dict(grid or {}), dict(samples or {})
        if samples and n_samples is None:
            raise ValueError("samples need n_samples (how many draws per grid point)")
        self.n_samples = 1 if n_samples is None else _count("n_samples", n_samples)
        both = set(grid) & set(samples)
        if both:
            raise ValueError(f"axis {sorted(both)[0]!r} is both in grid and samples")
        self.scenario, self.seed = scenario, int(seed)
        self.grid_names, self.sample_names = list(grid), list(samples)
        self.grid_values: list[list[Any]] = []
        for name, values in grid.items():
            if isinstance(values, (str, bytes)) or not isinstance(values, (Sequence, np.ndarray)):
                raise ValueError(f"grid axis {name!r}: its values must be a list, got {values!r}")
            if not len(values):
                raise ValueError(f"grid axis {name!r}: no values")
            # numpy scalars and arrays as Python values, so that rows and TOML agree
            self.grid_values.append([v.tolist() if isinstance(v, (np.ndarray, np.generic)) else v for v in values])
        self.dists = [_dist(name, spec) for name, spec in samples.items()]
        self.seed_axis = "noise.seed" in grid or "noise.seed" in samples
        self.grid_shape = [len(v) for v in self.grid_values]
        self.size = math.prod(self.grid_shape) * self.n_samples * self.seeds
        if self.size > MAX_SWEEP_RUNS:
            raise ValueError(
                f"the sweep has {self.size} runs (grid × n_samples × seeds): over MAX_SWEEP_RUNS = {MAX_SWEEP_RUNS}"
            )
        # Every grid value and each distribution's bounds tried on the base scenario.
        for name, values in zip(self.grid_names, self.grid_values):
            for v in values:
                self._try(f"grid axis {name!r} value {v!r}", {name: v})
        for name, (kind, a, b, lo, hi) in zip(self.sample_names, self.dists):
            for v in [a, b] if kind == "uniform" else [a, *(x for x in (lo, hi) if x is not None)]:
                self._try(f"samples axis {name!r} value {v!r}", {name: v})
        if self.size:
            self._try("run 0", self.changes(0)[1])

    def _try(self, what: str, changes: dict[str, Any]) -> None:
        try:
            self.build(changes)
        except (ValueError, TypeError, OverflowError) as e:
            raise ValueError(f"{what}: {e}") from e

    @property
    def axis_names(self) -> list[str]:
        return self.grid_names + self.sample_names

    def build(self, changes: Mapping[str, Any]) -> safb.Scenario:
        return self.scenario.with_overrides(dict(changes))

    def changes_many(self, start: int, stop: int) -> list[tuple[list[Any], dict[str, Any], int]]:
        """Runs start..stop: each one's axis values (grid, then samples), its changes to the
        base ({path: value}) and its seed."""
        seeds, draws = sweep_draws(self.seed, start, stop, self.dists)
        points = np.arange(start, stop, dtype=np.int64) // (self.n_samples * self.seeds)
        idx = np.unravel_index(points, self.grid_shape) if self.grid_shape else ()
        columns = [[vals[k] for k in ks.tolist()] for vals, ks in zip(self.grid_values, idx)]
        columns += draws.T.tolist()
        out = []
        for r, run_seed in enumerate(seeds.tolist()):
            values = [col[r] for col in columns]
            changes = {} if self.seed_axis else {"noise.seed": run_seed}
            changes.update(zip(self.axis_names, values))
            out.append((values, changes, run_seed))
        return out

    def changes(self, i: int) -> tuple[list[Any], dict[str, Any], int]:
        """Run i's axis values, its changes to the base and its seed."""
        return self.changes_many(i, i + 1)[0]


def plan_size(*, grid: Mapping[str, Sequence[Any]] | None = None, n_samples: int | None = None, seeds: int = 1) -> int:
    """How many runs a sweep has: the product of the grid's axes × n_samples × seeds."""
    return math.prod(len(v) for v in (grid or {}).values()) * (n_samples or 1) * seeds


def _metric_columns(ms: Sequence[Mapping[str, Any] | None], names: Sequence[Sequence[str]]) -> dict[str, Any]:
    """The runs' metrics dicts (None: refused or stopped) as the frame's columns: the
    names and values of ``safb._metrics.flat`` (non-finite floats and a missing run's
    floats NaN; its ints 0, flags False, names None)."""
    cols: dict[str, Any] = {}
    for col, key, axis in _metrics.SOURCES:
        kind = dict(METRIC_COLUMNS)[col]
        vals = [None if m is None else m[key] if axis is None else m[key][axis] for m in ms]
        if kind == "f":
            v = np.array([math.nan if x is None else x for x in vals], dtype=np.float64)
            v[~np.isfinite(v)] = math.nan
            cols[col] = v
        elif kind in ("i", "b"):
            cols[col] = np.array([0 if x is None else x for x in vals], dtype=np.int64 if kind == "i" else bool)
        else:
            cols[col] = vals
    index = cols["estimate_excursion_index"]
    cols["estimate_excursion_name"] = [
        n[i] if i is not None and 0 <= i < len(n) else None for i, n in zip(index, names)
    ]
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
    runs = plan.changes_many(start, stop)
    n = len(runs)
    scenarios: list[Any] = [None] * n
    errors: list[str | None] = [None] * n
    metrics: list[Mapping[str, Any] | None] = [None] * n
    est_names: list[Sequence[str]] = [()] * n
    for j, (_, changes, _) in enumerate(runs):
        try:
            scenarios[j] = plan.build(changes)
        except (ValueError, TypeError) as e:  # a sampled value outside the domain
            errors[j] = f"refused: {e}"
    # One batch per (law, dt, duration): the runs that stack.
    groups: dict[tuple[str, float, float], list[int]] = {}
    for j, s in enumerate(scenarios):
        if s is not None:
            groups.setdefault((s.controller, s.dt, s.duration), []).append(j)
    for members in groups.values():
        batch = [scenarios[j] for j in members]
        result = safb.simulate_batch(batch, record=False, threads=threads, errors="return")
        for j, m, err in zip(members, result.metrics, result.errors):
            metrics[j], errors[j], est_names[j] = m, err, result.estimate_names
    columns: dict[str, Any] = {"run": np.arange(start, stop, dtype=np.int64)}
    for k, name in enumerate(plan.axis_names):
        columns[name] = [values[k] for values, _, _ in runs]
    columns["seed"] = np.array([s for _, _, s in runs], dtype=np.uint64)
    columns["error"] = errors
    columns.update(_metric_columns(metrics, est_names))
    # A run flown without an error (a refused one has no scenario) again, recorded.
    trajectories = {i: safb.simulate(scenarios[i - start]) for i in keep if errors[i - start] is None}
    return start, columns, trajectories


def _chunks(plan: _Plan, executor: Any, chunk: int, keep: Sequence[int], threads: int | None) -> Iterator[Any]:
    """Each chunk's (start, columns, trajectories), in completion order, a bounded number in flight."""
    args = [(a, min(a + chunk, plan.size), [i for i in keep if a <= i < a + chunk]) for a in range(0, plan.size, chunk)]
    if executor is None:
        # On the calling thread, one chunk at a time: the batch runs on every core and, on the
        # main thread, answers Ctrl-C within milliseconds.
        yield from (_run_chunk(plan, a, b, k, threads) for a, b, k in args)
        return
    distributed = sys.modules.get("distributed")
    if distributed is not None and isinstance(executor, distributed.Client):
        window = max(2, 2 * (sum(executor.nthreads().values()) or 1))
        plan_f = executor.scatter(plan, broadcast=True, hash=False)
        todo = iter(args)
        first = list(itertools.islice(todo, window))
        task = -1 if threads is None else threads
        futures = executor.map(_run_chunk, [plan_f] * len(first), *zip(*first), [task] * len(first), pure=False)
        ac = distributed.as_completed(futures)
        try:
            for f in ac:
                yield f.result()
                f.release()
                nxt = next(todo, None)
                if nxt is not None:
                    ac.add(executor.submit(_run_chunk, plan_f, *nxt, task, pure=False))
        finally:
            executor.cancel([*ac.futures, *futures, plan_f], force=True)
        return
    if not isinstance(executor, concurrent.futures.Executor):
        raise TypeError(
            "executor must be None (local), a concurrent.futures.Executor or a dask.distributed.Client, "
            f"got {type(executor).__name__}"
        )
    # In run order; closing the generator (an error, Ctrl-C) cancels the chunks not started.
    yield from executor.map(_run_chunk, itertools.repeat(plan), *zip(*args), itertools.repeat(threads))


def _stream(
    plan: _Plan, *, executor: Any, chunk: int, keep: Sequence[int], threads: int | None, progress: bool | None
) -> Iterator[tuple[dict[str, Any], dict[int, Any]]]:
    """The chunks' columns and trajectories in run order, with a tqdm bar on stderr
    (``progress`` None: when stderr is a terminal; none without tqdm)."""
    try:
        tqdm = importlib.import_module("tqdm").tqdm
    except ImportError:
        tqdm = None
    if progress is None:
        progress = sys.stderr.isatty()
    desc = "sweep" if executor is None else f"sweep ({type(executor).__name__})"
    bar = tqdm(total=plan.size, unit="run", desc=desc, file=sys.stderr, smoothing=0.1) if progress and tqdm else None
    pending: dict[int, tuple[dict[str, Any], dict[int, Any]]] = {}
    next_start = 0
    try:
        for start, cols, traj in _chunks(plan, executor, chunk, keep, threads):
            if bar is not None:
                bar.update(len(cols["run"]))
            pending[start] = (cols, traj)
            while next_start in pending:
                cols, traj = pending.pop(next_start)
                next_start += len(cols["run"])
                yield cols, traj
    finally:
        if bar is not None:
            bar.close()


def _frame(plan: _Plan, cols: dict[str, Any]) -> Any:
    """A chunk's columns as a DataFrame: the text columns as
    pandas' string dtype, an int-or-None one as Int64, the same after a parquet round trip."""
    pd = _need("pandas")
    names = ["run", *plan.axis_names, "seed", "error", *(n for n, _ in METRIC_COLUMNS)]
    dtypes = {"error": "string", **{n: "string" if k == "s" else "Int64" for n, k in METRIC_COLUMNS if k in "so"}}
    return pd.DataFrame(cols, columns=names).astype(dtypes)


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
    """Runs a sweep (see ``safb.sweeps``) and returns a pandas DataFrame, one row per run
    in run order; with ``keep_trajectories`` (run indices), ``(frame, {run: SimulationResult})``.

    ``executor`` None runs locally (``threads`` rayon threads, default every core); a
    ``concurrent.futures`` executor or a ``dask.distributed.Client`` runs each chunk as a
    task (``threads`` per task, default the Dask worker's). ``progress``: a tqdm bar on
    stderr (default: when stderr is a terminal)."""
    plan = _Plan(scenario, grid, samples, n_samples, seeds, seed, chunk)
    if plan.size > MAX_FRAME_RUNS:
        raise ValueError(
            f"the sweep has {plan.size} runs: over MAX_FRAME_RUNS = {MAX_FRAME_RUNS} (sweep_to_file writes more)"
        )
    keep = sorted({int(i) for i in keep_trajectories or ()})
    if keep and not 0 <= keep[0] <= keep[-1] < plan.size:
        raise ValueError(f"keep_trajectories: runs {keep[0]}, …, {keep[-1]} are not all in 0..{plan.size - 1}")
    pd = _need("pandas")
    frames, trajectories = [], {}
    for cols, traj in _stream(plan, executor=executor, chunk=int(chunk), keep=keep, threads=threads, progress=progress):
        frames.append(_frame(plan, cols))
        trajectories.update(traj)
    frame = pd.concat(frames, ignore_index=True) if len(frames) > 1 else frames[0]  # a sweep has a run at least
    return (frame, trajectories) if keep_trajectories is not None else frame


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
    kind = {".parquet": "parquet", ".pq": "parquet", ".csv": "csv"}.get(out.suffix.lower())
    if kind is None:
        raise ValueError(f"--out {out}: the extension must be .parquet (or .pq) or .csv")
    plan = _Plan(scenario, grid, samples, n_samples, seeds, seed, chunk)
    if not out.parent.exists():
        raise ValueError(f"--out {out}: the directory {out.parent} does not exist")
    rows = 0

    def write(tmp: Path) -> None:
        nonlocal rows
        chunks = _stream(plan, executor=executor, chunk=int(chunk), keep=(), threads=threads, progress=progress)
        frames = (_frame(plan, cols) for cols, _ in chunks)
        if kind == "csv":
            with open(tmp, "wb") as fh:
                for frame in frames:
                    fh.write(frame.to_csv(index=False, header=rows == 0).encode("utf-8"))
                    rows += len(frame)
            return
        pa, pq = _need("pyarrow"), _need("pyarrow.parquet")
        first = next(frames)  # its types; a column all None in it (error, …) is strings
        schema = pa.Schema.from_pandas(first, preserve_index=False)
        fields = [pa.field(f.name, pa.string()) if pa.types.is_null(f.type) else f for f in schema]
        with pq.ParquetWriter(tmp, pa.schema(fields, metadata=schema.metadata)) as writer:
            for frame in itertools.chain([first], frames):
                writer.write_table(pa.Table.from_pandas(frame, schema=writer.schema, preserve_index=False))
                rows += len(frame)

    _files.atomic_write(out, write)
    return rows


_SWEEP_KEYS = {"scenario", "grid", "samples", "seed", "seeds", "chunk"}


def load_sweep(path: _PathLike) -> dict[str, Any]:
    """A SWEEP.toml (see the module) as the keywords of ``sweep``: scenario, grid,
    samples, n_samples, seeds, seed, chunk. Unknown keys are refused by name."""
    try:
        import tomllib  # type: ignore[import-not-found]
    except ImportError:  # Python < 3.11
        tomllib = _need("tomli")
    path = Path(path)
    data = tomllib.loads(path.read_text(encoding="utf-8"))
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
    counts = {"seeds": data.get("seeds", 1), "seed": data.get("seed", 0), "chunk": data.get("chunk", 1000)}
    return {"scenario": scenario, "grid": dict(grid), "samples": samples, "n_samples": n, **counts}


def add_arguments(parser: Any) -> Any:
    """The arguments of ``safb sweep`` on an argparse parser (or subparser)."""
    add = parser.add_argument
    add("config", type=Path, metavar="SWEEP.toml", help="the sweep: [scenario], [grid], [samples], seed, chunk")
    add("--out", type=Path, required=True, metavar="FILE", help="the runs' table: .parquet or .csv")
    add("--scheduler", metavar="ADDRESS", help="a Dask scheduler (e.g. tcp://host:8786); default: local")
    add("--chunk", type=int, metavar="N", help="runs per task (default: the file's chunk, else 1000)")
    add("--threads", type=int, metavar="N", help="threads per batch (default: every core, or the worker's)")
    add("--no-progress", action="store_true", help="no progress bar on stderr")
    return parser


def run_args(args: Any) -> int:
    """``safb sweep`` with parsed arguments (see add_arguments)."""
    try:
        spec = load_sweep(args.config)
        if args.chunk is not None:
            spec["chunk"] = args.chunk
        started = time.perf_counter()
        with _need("distributed").Client(args.scheduler) if args.scheduler else contextlib.nullcontext() as client:
            scenario, progress = spec.pop("scenario"), not args.no_progress
            n = sweep_to_file(scenario, args.out, executor=client, threads=args.threads, progress=progress, **spec)
        wall = time.perf_counter() - started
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
        prog="safb sweep", description="Run a parameter sweep (safb.sweep), write its runs."
    )
    return run_args(add_arguments(parser).parse_args(argv))


if __name__ == "__main__":  # python -m safb.sweeps: the package's module runs (its functions pickle by name)
    raise SystemExit(importlib.import_module("safb.sweeps").main())
