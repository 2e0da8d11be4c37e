"""What the tracking law follows: reference trajectories for a `Scenario`
(``Scenario(controller="tracking", reference=...)``) or a `Tracking`
controller.

Each class is a declarative description of one kind of the core's
``[reference]`` section (``kind = "setpoint" | "waypoints" | "circle" |
"figure8" | "lissajous" | "samples"``); the core validates it and fills
every field left as None with its default, so a constructed object is a
valid reference and its fields hold the values the core will fly.
Positions in metres (inertial frame, z up), yaw in radians, times in
seconds.

``Setpoint`` here is a *position* set-point (shaped by a pre-filter); the
paper law's attitude/altitude set-points are ``safb.Setpoint``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np

from safb import _safb

#: The most samples a `Samples` reference takes (10⁶, 1000 s at 1 kHz): each becomes a
#: section of the scenario, hundreds of bytes, before the core reads it.
MAX_SAMPLES = 1_000_000

__all__ = [
    "MAX_SAMPLES",
    "Circle",
    "Figure8",
    "Lissajous",
    "Reference",
    "Samples",
    "Setpoint",
    "Waypoints",
    "from_dict",
]


def _vec(value: Any, n: int) -> tuple[float, ...] | None:
    if value is None:
        return None
    return tuple(float(v) for v in value)


@dataclasses.dataclass(frozen=True, eq=False, repr=False)
class Reference:
    """The base of the reference kinds: ``to_dict()`` is the scenario
    file's ``[reference]`` section; ``==`` compares what the core flies."""

    kind: ClassVar[str] = ""

    def _fields(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}

    def to_dict(self) -> dict[str, Any]:
        """The ``[reference]`` section: ``kind`` and the given fields."""
        d: dict[str, Any] = {"kind": self.kind}
        d.update({k: v for k, v in self._fields().items() if v is not None})
        return d

    def _resolve(self) -> None:
        # The core validates (errors name the field) and fills the defaults.
        resolved = _safb.resolve_reference(self)
        object.__setattr__(self, "_resolved", resolved)
        for k, v in self._from_resolved(resolved).items():
            if getattr(self, k) is None and v is not None:
                object.__setattr__(self, k, v)

    def _from_resolved(self, d: dict[str, Any]) -> dict[str, Any]:
        return {k: (tuple(v) if isinstance(v, list) else v) for k, v in d.items() if k != "kind"}

    def __post_init__(self) -> None:
        self._resolve()

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Reference):
            return NotImplemented
        return bool(self._resolved == other._resolved)  # type: ignore[attr-defined]

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self._fields().items())
        return f"reference.{type(self).__name__}({args})"


@dataclasses.dataclass(frozen=True, eq=False, repr=False)
class Setpoint(Reference):
    """Hold `position` [m] (None: where the vehicle starts) at `yaw` [rad],
    reached through the second-order pre-filter `shaping` (a dict of
    ``omega_n``, ``zeta``, ``max_speed_horizontal``, ``max_speed_vertical``,
    ``max_accel``, ``yaw_omega_n``; None: the core's defaults)."""

    kind: ClassVar[str] = "setpoint"
    position: Sequence[float] | None = None
    yaw: float | None = None
    shaping: dict[str, float] | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", _vec(self.position, 3))
        self._resolve()


@dataclasses.dataclass(frozen=True, eq=False, repr=False)
class Waypoints(Reference):
    """Timed set-points, each ``(time, position)`` or ``(time, position,
    yaw)`` (or a dict with those keys), times strictly increasing; the last
    one due is in force, shaped by `shaping` (as `Setpoint`)."""

    kind: ClassVar[str] = "waypoints"
    points: Sequence[Any] = ()
    shaping: dict[str, float] | None = None

    def __post_init__(self) -> None:
        pts = []
        for i, p in enumerate(self.points):
            if isinstance(p, dict):
                p = (p.get("time"), p.get("position"), p.get("yaw", 0.0))
            if not 2 <= len(p) <= 3:
                raise ValueError(f"Waypoints.points[{i}] must be (time, position) or (time, position, yaw)")
            pts.append((float(p[0]), _vec(p[1], 3), float(p[2]) if len(p) == 3 else 0.0))
        object.__setattr__(self, "points", tuple(pts))
        self._resolve()

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {
            "kind": self.kind,
            "points": [{"time": t, "position": list(p), "yaw": y} for t, p, y in self.points],
        }
        if self.shaping is not None:
            d["shaping"] = self.shaping
        return d

    def _from_resolved(self, d: dict[str, Any]) -> dict[str, Any]:
        return {"shaping": d.get("shaping")}


@dataclasses.dataclass(frozen=True, eq=False, repr=False)
class Circle(Reference):
    """x = cx + r cos ωt, y = cy + r sin ωt, z = cz: `centre` [m] (its z is
    the altitude), `radius` r [m], `omega` ω [rad/s] (sign: direction), `yaw` [rad]."""

    kind: ClassVar[str] = "circle"
    centre: Sequence[float] | None = None
    radius: float | None = None
    omega: float | None = None
    yaw: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "centre", _vec(self.centre, 3))
        self._resolve()


@dataclasses.dataclass(frozen=True, eq=False, repr=False)
class Figure8(Reference):
    """x = A sin ωt, y = (A/2) sin 2ωt, z = `altitude`: `amplitude` A [m], `omega` ω [rad/s]."""

    kind: ClassVar[str] = "figure8"
    amplitude: float | None = None
    omega: float | None = None
    altitude: float | None = None


@dataclasses.dataclass(frozen=True, eq=False, repr=False)
class Lissajous(Reference):
    """x = cx + ax sin(ωx t + δx), y = cy + ay sin(ωy t + δy), z = cz:
    `centre` [m], `amplitude` (ax, ay) [m], `omega` (ωx, ωy) [rad/s],
    `phase` (δx, δy) [rad], `yaw` [rad]."""

    kind: ClassVar[str] = "lissajous"
    centre: Sequence[float] | None = None
    amplitude: Sequence[float] | None = None
    omega: Sequence[float] | None = None
    phase: Sequence[float] | None = None
    yaw: float | None = None

    def __post_init__(self) -> None:
        for name, n in (("centre", 3), ("amplitude", 2), ("omega", 2), ("phase", 2)):
            object.__setattr__(self, name, _vec(getattr(self, name), n))
        self._resolve()


def _array(name: str, value: Any, shape: tuple[int, ...]) -> np.ndarray:
    a = np.asarray(value, dtype=np.float64)
    if a.shape != shape:
        want = "(" + ", ".join(str(s) for s in shape) + ("," if len(shape) == 1 else "") + ")"
        raise ValueError(f"Samples.{name} must have shape {want} (N = len(t) = {shape[0]}), got {a.shape}")
    return a


@dataclasses.dataclass(frozen=True, eq=False, repr=False)
class Samples(Reference):
    """A user-sampled trajectory, linearly interpolated: times `t` (N,)
    strictly increasing, `position` (N, 3) [m], and optionally `velocity`
    and `acceleration` (N, 3) and `yaw` (N,) (None: zeros). At least two
    samples, at most `MAX_SAMPLES`, every value finite (float64 arrays)."""

    kind: ClassVar[str] = "samples"
    t: Any = None
    position: Any = None
    velocity: Any = None
    acceleration: Any = None
    yaw: Any = None

    def __post_init__(self) -> None:
        if self.t is None or self.position is None:
            raise TypeError("Samples needs t and position")
        t = np.asarray(self.t, dtype=np.float64)
        if t.ndim != 1:
            raise ValueError(f"Samples.t must have shape (N,), got {t.shape}")
        n = t.shape[0]
        if n > MAX_SAMPLES:
            raise ValueError(f"Samples has {n} samples: over the cap MAX_SAMPLES = {MAX_SAMPLES} (resample it coarser)")
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "position", _array("position", self.position, (n, 3)))
        for name, shape in (("velocity", (n, 3)), ("acceleration", (n, 3)), ("yaw", (n,))):
            v = getattr(self, name)
            object.__setattr__(self, name, np.zeros(shape) if v is None else _array(name, v, shape))
        self._resolve()

    def to_dict(self) -> dict[str, Any]:
        rows = zip(
            self.t.tolist(),
            self.position.tolist(),
            self.velocity.tolist(),
            self.acceleration.tolist(),
            self.yaw.tolist(),
        )
        samples = [{"time": t, "position": p, "velocity": v, "acceleration": a, "yaw": y} for t, p, v, a, y in rows]
        return {"kind": self.kind, "samples": samples}

    def _from_resolved(self, d: dict[str, Any]) -> dict[str, Any]:
        return {}

    def __repr__(self) -> str:
        args = ", ".join(f"{k}=np.{np.array_repr(v)}" for k, v in self._fields().items())
        return f"reference.Samples({args})"


_KINDS: dict[str, type[Reference]] = {c.kind: c for c in (Setpoint, Waypoints, Circle, Figure8, Lissajous, Samples)}


def from_dict(d: dict[str, Any]) -> Reference:
    """The reference of a ``[reference]`` section (a dict with ``kind``)."""
    d = dict(d)
    kind = d.pop("kind", "setpoint")
    cls = _KINDS.get(kind)
    if cls is None:
        raise ValueError(f"reference kind {kind!r}: it must be one of {', '.join(_KINDS)}")
    if cls is Samples:
        s = d.get("samples", [])
        return Samples(
            t=[r["time"] for r in s],
            position=[r["position"] for r in s],
            velocity=[r["velocity"] for r in s],
            acceleration=[r["acceleration"] for r in s],
            yaw=[r["yaw"] for r in s],
        )
    if cls is Waypoints:
        return Waypoints(
            points=[(p["time"], p["position"], p["yaw"]) for p in d.get("points", [])], shaping=d.get("shaping")
        )
    return cls(**d)
