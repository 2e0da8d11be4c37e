"""A run's scores as flat columns: the names of ``SimulationResult.metrics``, in SI units.

The names, units and kinds are the core's table (``safb_core::MetricsSummary::FIELDS``,
``safb.METRIC_FIELDS``); this module only lays them flat for a table row: a per-axis
field (``overshoot_percent``, ``last_window_mean``) as ``<name>_x``, ``<name>_y``,
``<name>_z``, and ``estimate_excursion_name`` beside ``estimate_excursion_index``
(the estimate's name, for a reader of the table). Sweeps' columns and study.json's
records are these.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from safb._safb import METRIC_FIELDS

__all__ = ["METRIC_COLUMNS", "METRIC_UNITS", "flat"]

_AXES = ("x", "y", "z")
#: A field's kind → its column's ("f" float, "i" int, "b" bool, "s" str, "o" int or None).
_DTYPE = {"score": "f", "maybe_nan": "f", "optional": "f", "xyz": "f", "count": "i", "index": "o", "flag": "b"}


def _columns() -> tuple[list[tuple[str, str]], dict[str, str], list[tuple[str, str, int | None]]]:
    columns: list[tuple[str, str]] = []
    units: dict[str, str] = {}
    sources: list[tuple[str, str, int | None]] = []  # (column, field, axis)
    for name, unit, kind in METRIC_FIELDS:
        if kind == "xyz":
            for k, axis in enumerate(_AXES):
                columns.append((f"{name}_{axis}", "f"))
                units[f"{name}_{axis}"] = unit
                sources.append((f"{name}_{axis}", name, k))
            continue
        columns.append((name, _DTYPE[kind]))
        units[name] = unit
        sources.append((name, name, None))
        if kind == "index":
            columns.append(("estimate_excursion_name", "s"))
            units["estimate_excursion_name"] = ""
    return columns, units, sources


_COLUMNS, _UNITS, _SOURCES = _columns()
#: The flat columns of a run's metrics, in the core's order: (name, kind), kind "f" float,
#: "i" int, "b" bool, "s" str, "o" an int or None.
METRIC_COLUMNS: tuple[tuple[str, str], ...] = tuple(_COLUMNS)
#: Each column's SI unit ("1" a ratio, "%" a percentage, "" a count, index, flag or name).
METRIC_UNITS: Mapping[str, str] = dict(_UNITS)
#: (column, the metrics key it comes from, its axis or None), in column order.
SOURCES: tuple[tuple[str, str, int | None], ...] = tuple(_SOURCES)


def flat(metrics: Mapping[str, Any], estimate_names: Sequence[str] = ()) -> dict[str, Any]:
    """A run's metrics dict (``SimulationResult.metrics``) as one flat row: the same
    names (per-axis fields as ``<name>_x`` …), the same values and units, plus
    ``estimate_excursion_name``."""
    if not isinstance(metrics, Mapping):
        raise TypeError(f"metrics must be a mapping of a run's metrics, got {type(metrics).__name__}")
    row: dict[str, Any] = {}
    for column, key, axis in SOURCES:
        v = metrics[key]
        row[column] = v if axis is None else v[axis]
        if key == "estimate_excursion_index":
            row["estimate_excursion_name"] = (
                estimate_names[v] if v is not None and 0 <= v < len(estimate_names) else None
            )
    return {name: row[name] for name, _ in METRIC_COLUMNS}


def json_value(v: Any) -> Any:
    """A value for JSON: a non-finite float as None."""
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v
