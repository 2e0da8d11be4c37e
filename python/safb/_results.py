"""The result classes, ``SimulationResult`` and ``BatchResult``: frozen dataclasses over
the arrays a run records (``safb.simulate``, ``safb.simulate_batch``).

Every field is a keyword of the constructor and an attribute of the same name;
``to_dict`` gives them back (``SimulationResult(**r.to_dict()) == r``), and pickling
and copying go through the constructor. The arrays are held read-only, so a result
is a value: it compares by value (NaN equal to NaN, as pickling keeps it) and is
not hashable.
"""

from __future__ import annotations

import dataclasses
import numbers
import operator
import os
import sys
from collections.abc import Mapping, Sequence
from typing import Any, Callable, TypeVar, overload

import numpy as np
import numpy.typing as npt

from safb._safb import METRIC_FIELDS, State, _csv

__all__ = ["BatchResult", "SimulationResult"]

_F64 = npt.NDArray[np.float64]
_I64 = npt.NDArray[np.int64]
_Bool = npt.NDArray[np.bool_]
_R = TypeVar("_R", bound="_Result")

#: The widths of x, U, the reference, the quaternion, the body rates and the attitude set-point.
_NX, _NU, _NR, _NQ, _NW, _NA = 12, 4, 3, 4, 3, 3
#: The paper law's estimates, φ̂1…φ̂10: a result's names when none are given.
_PAPER_ESTIMATES = tuple(f"phi{i}" for i in range(1, 11))
#: The optional arrays and their widths.
_OPTIONAL = (
    ("reference", _NR),
    ("quaternion", _NQ),
    ("body_rates", _NW),
    ("attitude_setpoint", _NA),
    ("saturation", 4),
)
#: The arrays and their dtypes, in the fields' order.
_ARRAYS: tuple[tuple[str, Any], ...] = (
    ("t", np.float64),
    ("k", np.int64),
    ("x", np.float64),
    ("u", np.float64),
    ("estimates", np.float64),
    ("omega_r", np.float64),
    ("saturated", np.bool_),
    ("reference", np.float64),
    ("quaternion", np.float64),
    ("body_rates", np.float64),
    ("attitude_setpoint", np.float64),
    ("saturation", np.bool_),
)
#: The arrays every result has.
_REQUIRED = ("t", "k", "x", "u", "estimates", "omega_r", "saturated")


def _frozen(a: np.ndarray) -> np.ndarray:
    """A read-only view of `a`: its writeable flag cannot be turned back on while
    `a` itself is read-only."""
    view = a.view(np.ndarray)
    view.flags.writeable = False
    return view


def _copy(a: np.ndarray, runs: int | list[int]) -> np.ndarray:
    """The rows `runs` of `a` (along its first axis), a copy no one else holds, frozen."""
    rows = a.take(runs, axis=0)
    rows.flags.writeable = False
    return _frozen(rows)


def _array(name: str, value: Any, dtype: Any, shape: tuple[int, ...]) -> np.ndarray:
    """`value`, an array of `dtype` and `shape`, as a read-only view."""
    if not isinstance(value, np.ndarray) or value.dtype != dtype:
        got = f"an array of {value.dtype}" if isinstance(value, np.ndarray) else type(value).__name__
        raise TypeError(f"{name} must be a numpy array of {np.dtype(dtype).name}, got {got}")
    if value.shape != shape:
        raise ValueError(f"{name} must have shape {list(shape)}, got {list(value.shape)}")
    return _frozen(value)


def _names(names: Sequence[str] | None) -> tuple[str, ...]:
    if names is None:
        return _PAPER_ESTIMATES
    if isinstance(names, str) or not all(isinstance(n, str) for n in names):
        raise TypeError("estimate_names must be a sequence of str")
    return tuple(names)


def _real(v: Any) -> bool:
    return isinstance(v, numbers.Real)


def _count(v: Any) -> bool:
    return isinstance(v, numbers.Integral) and operator.index(v) >= 0


#: A metric's kind (``safb.METRIC_FIELDS``) → (whether a value is of that kind, the value as stored).
_KINDS: dict[str, tuple[Callable[[Any], bool], Callable[[Any], Any]]] = {
    "score": (_real, float),
    "maybe_nan": (_real, float),
    "optional": (lambda v: v is None or _real(v), lambda v: None if v is None else float(v)),
    "xyz": (
        lambda v: isinstance(v, Sequence) and not isinstance(v, str) and len(v) == 3 and all(map(_real, v)),
        lambda v: tuple(float(c) for c in v),
    ),
    "count": (_count, int),
    "index": (lambda v: v is None or _count(v), lambda v: None if v is None else int(v)),
    "flag": (lambda v: isinstance(v, (bool, np.bool_)), bool),
}


def _metrics(value: Any, what: str) -> dict[str, Any]:
    """A metrics dict as a run's own: every key of ``safb.METRIC_FIELDS`` and no other,
    each value of its kind (None or an empty dict: no scores)."""
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        raise TypeError(f"{what} must be a dict of a run's metrics")
    if not value:
        return {}
    names = [name for name, _, _ in METRIC_FIELDS]
    unknown = [k for k in value if k not in names]
    if unknown:
        raise ValueError(f"{what}: unknown metric {unknown[0]!r}; metrics: {', '.join(names)}")
    out = {}
    for name, _, kind in METRIC_FIELDS:
        if name not in value:
            raise ValueError(f"{what}: missing metric {name!r}")
        ok, stored = _KINDS[kind]
        if not ok(value[name]):
            raise TypeError(f"{what}: metric {name!r} has the wrong type")
        out[name] = stored(value[name])
    return out


def _stopped(value: Any) -> dict[str, Any] | None:
    if value is None:
        return None
    if not isinstance(value, Mapping):
        raise TypeError("stopped must be None or a dict of tick, t, error")
    for key in ("tick", "t", "error"):
        if key not in value:
            raise TypeError(f"stopped must have the key {key!r} (tick, t, error)")
    tick, t, error = value["tick"], value["t"], value["error"]
    if not _count(tick):
        raise TypeError('stopped["tick"] must be an int >= 0')
    if not _real(t):
        raise TypeError('stopped["t"] must be a float')
    if not isinstance(error, str):
        raise TypeError('stopped["error"] must be a str')
    return {"tick": int(tick), "t": float(t), "error": error}


def _same(a: Any, b: Any) -> bool:
    """Whether two field values are the same: arrays of one shape and dtype with equal
    items, floats equal (NaN to NaN: a run without a rotor limit scores
    ``peak_rotor_fraction`` NaN), dicts, lists and tuples item by item, anything else
    by ``==`` (None only to None)."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        if not (isinstance(a, np.ndarray) and isinstance(b, np.ndarray)):
            return False
        if a.shape != b.shape or a.dtype != b.dtype:
            return False
        return bool(np.array_equal(a, b, equal_nan=a.dtype.kind == "f"))
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (a != a and b != b)
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(v, b[k]) for k, v in a.items())
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(_same(p, q) for p, q in zip(a, b))
    return bool(a == b)


def _shapes(result: _Result) -> str:
    """``, x: (R, 12), u: (R, 4), …``: every array field of two or more dimensions."""
    return "".join(
        f", {name}: {a.shape}"
        for name, _ in _ARRAYS
        if isinstance(a := getattr(result, name), np.ndarray) and a.ndim >= 2
    )


def _hold_arrays(result: SimulationResult | BatchResult, *, per_run: bool) -> int:
    """Checks `result`'s arrays and holds them as read-only views, with its
    `estimate_names` as a tuple: `t` and `k` (R,), every other array (R, width), or
    (M, R, width) with `per_run`. Returns M (1 without `per_run`)."""
    names = _names(result.estimate_names)
    t, x = result.t, result.x
    if isinstance(t, np.ndarray) and t.ndim != 1:
        raise ValueError(f"t must have shape [R], got {list(t.shape)}")
    r = len(t) if isinstance(t, np.ndarray) else 0
    m = x.shape[0] if per_run and isinstance(x, np.ndarray) and x.ndim > 0 else 1
    if (result.quaternion is None) != (result.body_rates is None):
        raise ValueError("quaternion and body_rates come together (a rigid body's run) or not at all")
    widths = {"x": (_NX,), "u": (_NU,), "estimates": (len(names),), "omega_r": (), "saturated": ()}
    widths.update((name, (w,)) for name, w in _OPTIONAL)
    lead = (m, r) if per_run else (r,)
    for name, dtype in _ARRAYS:
        value = getattr(result, name)
        if name in ("t", "k"):
            object.__setattr__(result, name, _array(name, value, dtype, (r,)))
        elif value is not None or name in _REQUIRED:
            object.__setattr__(result, name, _array(name, value, dtype, (*lead, *widths[name])))
    object.__setattr__(result, "estimate_names", names)
    return m


def _rebuild(cls: type[_R], fields: dict[str, Any]) -> _R:
    """`cls(**fields)`: what pickling and copying make a result again with."""
    return cls(**fields)


class _Result:
    """What both classes share: `to_dict`, equality, pickling and copying."""

    def to_dict(self) -> dict[str, Any]:
        """The fields as a dict of the constructor's keywords (the arrays themselves,
        read-only, not copies): ``type(r)(**r.to_dict()) == r``."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}  # type: ignore[arg-type]

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        return all(_same(getattr(self, f.name), getattr(other, f.name)) for f in dataclasses.fields(self))  # type: ignore[arg-type]

    __hash__ = None  # type: ignore[assignment]

    def __reduce__(self) -> tuple[Any, ...]:
        return (_rebuild, (type(self), self.to_dict()))

    @classmethod
    def _of_run(cls: type[_R], fields: dict[str, Any]) -> _R:
        """A result of the arrays a run made for it (the extension's, or a batch's
        copies), frozen themselves, and the rest as the extension gives them:
        nothing checked or copied."""
        for name, _ in _ARRAYS:
            value = fields[name]
            if value is not None:
                value.setflags(write=False)
        result = cls.__new__(cls)
        result.__dict__.update(fields)
        return result


@dataclasses.dataclass(frozen=True, eq=False, repr=False)
class SimulationResult(_Result):
    """One run's recorded rows, time-major: row r of every array is tick ``k[r]``
    (with every tick recorded, R = N + 1 and row k is the CSV's row k). The arrays
    are read-only; the object is frozen, compares by value (``==``) and pickles.

    Parameters
    ----------
    t : numpy.ndarray of float64, shape (R,)
        t_k, seconds.
    k : numpy.ndarray of int64, shape (R,)
        The tick index of each row.
    x : numpy.ndarray of float64, shape (R, 12)
        x_k in the paper's order x1…x12.
    u : numpy.ndarray of float64, shape (R, 4)
        Ū_k = U1…U4 applied over t_k to t_k + dt (on the last row: what the law
        computes).
    estimates : numpy.ndarray of float64, shape (R, E)
        The estimates U_k was computed with, in the order of `estimate_names`.
    omega_r : numpy.ndarray of float64, shape (R,)
        Ωr_k, applied over the previous interval, rad/s.
    saturated : numpy.ndarray of bool, shape (R,)
        Whether the rotors clipped U_k.
    estimate_names : sequence of str, optional
        The names of the E estimate columns (default: the paper law's phi1…phi10;
        the tracking law adds d_phi, d_theta, d_psi); a tuple.
    reference : numpy.ndarray of float64, shape (R, 3), optional
        The unshaped reference position at t_k, metres (None: the law tracks none).
    quaternion : numpy.ndarray of float64, shape (R, 4), optional
        On a rigid body, its attitude q = (w, x, y, z), the unit quaternion of
        R = Rz(ψ)·Ry(θ)·Rx(φ), body → inertial (None: the paper's plant, which has
        none). Given with `body_rates`.
    body_rates : numpy.ndarray of float64, shape (R, 3), optional
        On a rigid body, ω = (p, q, r), rad/s, body axes: x's Euler-angle rates are
        W(η)·ω (None: the paper's plant).
    attitude_setpoint : numpy.ndarray of float64, shape (R, 3), optional
        η_d = (φ_d, θ_d, ψ_d), rad, the attitude U_k's channels tracked (the
        command's `attitude_setpoint`; the paper law's constant set-point) (None: a
        law without one).
    saturation : numpy.ndarray of bool, shape (R, 4), optional
        Which channels' actuators saturated over tick k, as the law adapted with
        them: thrust, roll, pitch, yaw (the rotors the clip touched; on a rigid body,
        the mixer's axes) (None: not recorded).
    metrics : dict, optional
        The run's scores over every tick (recorded or not), keyed by the core's
        ``MetricsSummary`` fields in SI units (m, rad, s; MODEL.md §8; each one's unit
        in ``safb.METRIC_FIELDS``): ``position_rms``, ``position_max``,
        ``settling_time_band``, ``overshoot_percent`` (x, y, z), ``effort``,
        ``estimate_excursion``, … Empty (None given) for a result without them.
    stopped : dict, optional
        None for a run that reached its end; for one kept with
        ``simulate(..., on_error="truncate")`` after a tick failed: ``tick`` (the
        tick that failed, k; the rows end at tick k − 1 or before), ``t`` (k·dt,
        seconds) and ``error`` (the core's message). A run whose rows are finite but
        whose scores overflowed keeps every row, ``tick`` = N, and no `metrics`.

    Raises
    ------
    ValueError
        An array of the wrong shape, `quaternion` without `body_rates` (or the other
        way round), or a metrics dict with a missing or unknown key.
    TypeError
        An array of the wrong dtype, or a value of the wrong type.
    """

    if sys.version_info >= (3, 10):
        _: dataclasses.KW_ONLY  # the constructors take keywords only (Python 3.10 and later)
    t: _F64
    k: _I64
    x: _F64
    u: _F64
    estimates: _F64
    omega_r: _F64
    saturated: _Bool
    estimate_names: tuple[str, ...] = _PAPER_ESTIMATES
    reference: _F64 | None = None
    quaternion: _F64 | None = None
    body_rates: _F64 | None = None
    attitude_setpoint: _F64 | None = None
    saturation: _Bool | None = None
    metrics: dict[str, Any] = dataclasses.field(default_factory=dict)
    stopped: dict[str, Any] | None = None

    def __post_init__(self) -> None:
        _hold_arrays(self, per_run=False)
        set_field = object.__setattr__
        set_field(self, "metrics", _metrics(self.metrics, "metrics"))
        set_field(self, "stopped", _stopped(self.stopped))

    def __len__(self) -> int:
        """The number of recorded rows, R."""
        return len(self.t)

    @property
    def final_state(self) -> State:
        """The state of the last recorded row (the final state x_N)."""
        if len(self.x) == 0:
            raise ValueError("the result has no rows")
        return State.from_paper(self.x[-1])

    def to_csv(self, path: str | os.PathLike[str] | None = None) -> str | None:
        """The rows as CSV (Rust ``{:?}`` floats).

        The columns: ``t,x1,…,x12,U1,…,U4``, then ``ref_x,ref_y,ref_z`` when the law
        tracks a reference, then the estimates by name (for the paper law exactly the
        reproduction CSV, ``safb_core::CSV_HEADER``).

        Parameters
        ----------
        path : str or os.PathLike, optional
            The file to write; None returns the text.

        Returns
        -------
        str or None
            The CSV text when `path` is None, else None.

        Raises
        ------
        OSError
            The file cannot be written.
        """
        text = _csv(self.t, self.x, self.u, self.reference, self.estimates, list(self.estimate_names))
        if path is None:
            return text
        with open(path, "w", encoding="utf-8", newline="") as f:
            f.write(text)
        return None

    def __repr__(self) -> str:
        r = len(self.t)
        span = f"{float(self.t[0])!r}..{float(self.t[-1])!r} s" if r else "empty"
        attitude = repr([float(v) for v in self.x[-1, [0, 2, 4]]]) if r else ""
        stopped = f", stopped at tick {self.stopped['tick']}" if self.stopped is not None else ""
        clipped = int(np.count_nonzero(self.saturated))
        return (
            f"SimulationResult(rows={r}, t={span}{_shapes(self)}, final attitude={attitude}, "
            f"saturated rows={clipped}{stopped})"
        )


@dataclasses.dataclass(frozen=True, eq=False, repr=False)
class BatchResult(_Result):
    """M runs of one law stacked, run-major then time-major: ``x[i, r]`` is run i at
    tick ``k[r]``. `t` and `k` are shared by every run. ``batch[i]`` (negative counts
    from the end) is run i as a `SimulationResult`, ``batch[i:j]`` (any slice) those
    runs as a `BatchResult`, each a copy. The arrays are read-only; the object is
    frozen, compares by value (``==``) and pickles.

    Parameters
    ----------
    t : numpy.ndarray of float64, shape (R,)
        t_k, seconds, shared by every run.
    k : numpy.ndarray of int64, shape (R,)
        The recorded tick indices.
    x : numpy.ndarray of float64, shape (M, R, 12)
        Each run's states in the paper's order.
    u : numpy.ndarray of float64, shape (M, R, 4)
        Each run's applied inputs U1…U4.
    estimates : numpy.ndarray of float64, shape (M, R, E)
        Each run's estimates, named by `estimate_names`.
    omega_r : numpy.ndarray of float64, shape (M, R)
        Each run's Ωr, rad/s.
    saturated : numpy.ndarray of bool, shape (M, R)
        Whether each run's rotors clipped.
    estimate_names : sequence of str, optional
        The names of the E estimate columns (default: phi1…phi10); a tuple.
    reference : numpy.ndarray of float64, shape (M, R, 3), optional
        Each run's unshaped reference position, metres (None: the law tracks none).
    quaternion : numpy.ndarray of float64, shape (M, R, 4), optional
        On a rigid body, each run's attitude q = (w, x, y, z), body → inertial (None:
        the paper's plant). Given with `body_rates`.
    body_rates : numpy.ndarray of float64, shape (M, R, 3), optional
        On a rigid body, each run's body rates (p, q, r), rad/s.
    attitude_setpoint : numpy.ndarray of float64, shape (M, R, 3), optional
        Each run's η_d = (φ_d, θ_d, ψ_d), rad (None: a law without one).
    saturation : numpy.ndarray of bool, shape (M, R, 4), optional
        Each run's saturated channels: thrust, roll, pitch, yaw (None: not recorded).
    metrics : sequence of dict, optional
        Each run's scores (as `SimulationResult.metrics`), M dicts (None, empty, or
        empty dicts, for none); a list.
    errors : sequence of str or None, optional
        Each run's error, None for a run that did not fail (default: none failed);
        a tuple of M.

    Raises
    ------
    ValueError
        An array of the wrong shape, `quaternion` without `body_rates` (or the other
        way round), or not M metrics dicts or errors.
    TypeError
        An array of the wrong dtype, or a value of the wrong type.
    """

    if sys.version_info >= (3, 10):
        _: dataclasses.KW_ONLY  # the constructors take keywords only (Python 3.10 and later)
    t: _F64
    k: _I64
    x: _F64
    u: _F64
    estimates: _F64
    omega_r: _F64
    saturated: _Bool
    estimate_names: tuple[str, ...] = _PAPER_ESTIMATES
    reference: _F64 | None = None
    quaternion: _F64 | None = None
    body_rates: _F64 | None = None
    attitude_setpoint: _F64 | None = None
    saturation: _Bool | None = None
    metrics: list[dict[str, Any]] = dataclasses.field(default_factory=list)
    errors: tuple[str | None, ...] = ()

    #: The fields every run shares: kept whole by ``batch[...]``.
    _SHARED = ("t", "k", "estimate_names")

    def __post_init__(self) -> None:
        m = _hold_arrays(self, per_run=True)
        set_field = object.__setattr__
        metrics = self.metrics if self.metrics else [{} for _ in range(m)]
        if isinstance(metrics, (str, Mapping)) or not isinstance(metrics, Sequence):
            raise TypeError("metrics must be a sequence of metrics dicts, one per run")
        if len(metrics) != m:
            raise ValueError(f"metrics must have {m} dicts (one per run), got {len(metrics)}")
        set_field(self, "metrics", [_metrics(d, f"metrics[{i}]") for i, d in enumerate(metrics)])
        errors = self.errors if self.errors else (None,) * m
        if isinstance(errors, str) or not all(e is None or isinstance(e, str) for e in errors):
            raise TypeError("errors must be a sequence of str or None, one per run")
        if len(errors) != m:
            raise ValueError(f"errors must have {m} items (one per run), got {len(errors)}")
        set_field(self, "errors", tuple(errors))

    @classmethod
    def _of_run(cls, fields: dict[str, Any]) -> BatchResult:
        fields.setdefault("errors", (None,) * len(fields["metrics"]))
        return super()._of_run(fields)

    def __len__(self) -> int:
        """M, the number of runs."""
        return len(self.x)

    @overload
    def __getitem__(self, key: int) -> SimulationResult: ...
    @overload
    def __getitem__(self, key: slice) -> BatchResult: ...
    def __getitem__(self, key: int | slice) -> SimulationResult | BatchResult:
        """``batch[i]``: run i (negative counts from the end) as a `SimulationResult`;
        ``batch[i:j:step]``: those runs as a `BatchResult`. The runs' rows are copies;
        `t` and `k` are shared, read-only. An index out of range is an `IndexError`,
        anything but an int or a slice a `TypeError`."""
        m = len(self)
        if isinstance(key, slice):
            runs: int | list[int] = list(range(m)[key])
        else:
            try:
                i = operator.index(key)
            except TypeError:
                raise TypeError(f"BatchResult indices must be integers or slices, not {type(key).__name__}") from None
            if not -m <= i < m:
                raise IndexError(f"run {i} out of range for {m} runs")
            runs = i % m
        fields: dict[str, Any] = {}
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if f.name in self._SHARED or value is None:
                fields[f.name] = value
            elif isinstance(value, np.ndarray):
                fields[f.name] = _copy(value, runs)
            elif f.name == "metrics":
                fields[f.name] = dict(value[runs]) if isinstance(runs, int) else [dict(value[j]) for j in runs]
            else:
                fields[f.name] = value[runs] if isinstance(runs, int) else tuple(value[j] for j in runs)
        if isinstance(runs, int):
            del fields["errors"]
            return SimulationResult._of_run(fields)
        return BatchResult._of_run(fields)

    def __repr__(self) -> str:
        r = len(self.t)
        end = f"{float(self.t[-1])!r}" if r else "?"
        failed = sum(e is not None for e in self.errors)
        errors = f", failed runs={failed}" if failed else ""
        return f"BatchResult(runs={len(self)}, rows={r}, t=0.0..{end} s{_shapes(self)}{errors})"
