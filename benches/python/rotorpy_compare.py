"""safb's tracking law against rotorpy's own SE3Control, on rotorpy's own Crazyflie in its own simulator.

Every vehicle is rotorpy 3's ``crazyflie_params`` (aero on, its default
motors, 500 Hz) flown by ``rotorpy.simulate.simulate`` under
``control_abstraction="cmd_motor_speeds"``; every controller takes its
defaults (safb's gains are MODEL.md §9.4's rule of the airframe, no
per-scenario tuning). safb's PID (MODEL.md §7, §9.4's PID rule) flies too,
for reference; the targets are the tracking law's. Scenarios (issue 26): the hover step
(0, 0, 0.5) → (0, 0, 1), a 1 m circle at 0.2 Hz, rotorpy's MinSnap through
five waypoints over 15 s, the circle on a vehicle 30 % heavier (mass and
inertia) than the controllers believe, and the circle in a constant 1.5 m/s
wind along x. Each starts at rest at the trajectory's first point.

    python benches/python/rotorpy_compare.py            # the whole comparison; writes docs/ROTORPY.md's table
    python benches/python/rotorpy_compare.py --short    # CI: 2 s of the step and the circle, prints only
"""

from __future__ import annotations

import argparse
import copy
import math
import pathlib
import platform
import re
import sys
import time

import numpy as np
from rotorpy.controllers.quadrotor_control import SE3Control
from rotorpy.estimators.nullestimator import NullEstimator
from rotorpy.sensors.external_mocap import MotionCapture
from rotorpy.sensors.imu import Imu
from rotorpy.simulate import simulate
from rotorpy.trajectories.circular_traj import ThreeDCircularTraj
from rotorpy.trajectories.hover_traj import HoverTraj
from rotorpy.trajectories.minsnap import MinSnap
from rotorpy.vehicles.crazyflie_params import quad_params
from rotorpy.vehicles.multirotor import Multirotor
from rotorpy.wind.default_winds import ConstantWind, NoWind
from rotorpy.world import World

from safb.integrations.rotorpy import PidController, TrackingController

RATE = 500.0
DOCS = pathlib.Path(__file__).resolve().parents[2] / "docs" / "ROTORPY.md"
BEGIN, END = "<!-- rotorpy_compare:begin -->", "<!-- rotorpy_compare:end -->"
SETTLE_BAND = 0.05


class Step:
    """Hold (0, 0, 1) from (0, 0, 0.5): a raw set-point step for both controllers."""

    def __init__(self) -> None:
        self._hold = HoverTraj(x0=np.array([0.0, 0.0, 1.0]))

    def update(self, t: float) -> dict:
        return self._hold.update(t)


def circle() -> ThreeDCircularTraj:
    return ThreeDCircularTraj(
        center=np.array([0.0, 0.0, 1.0]), radius=np.array([1.0, 1.0, 0.0]), freq=np.array([0.2, 0.2, 0.0])
    )


def minsnap() -> MinSnap:
    points = np.array([[0, 0, 1], [2, 0, 1.5], [2, 2, 1], [0, 2, 1.5], [0, 0, 1]], dtype=float)
    length = float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())
    return MinSnap(points, v_avg=length / 15.0, verbose=False)


def heavy(params: dict) -> dict:
    p = copy.deepcopy(params)
    for k in ("mass", "Ixx", "Iyy", "Izz"):
        p[k] = 1.3 * p[k]
    return p


# name, trajectory factory, duration [s], start, true vehicle, wind
SCENARIOS = [
    ("hover step", Step, 10.0, np.array([0.0, 0.0, 0.5]), lambda p: p, None),
    ("circle", circle, 20.0, None, lambda p: p, None),
    ("minsnap", minsnap, 15.0, None, lambda p: p, None),
    ("heavy", circle, 20.0, None, heavy, None),
    ("wind", circle, 20.0, None, lambda p: p, (1.5, 0.0, 0.0)),
]


def fly(controller_name: str, make_traj, duration: float, start, truth, wind, abstraction="cmd_motor_speeds"):
    trajectory = make_traj()
    x0 = np.asarray(trajectory.update(0.0)["x"], dtype=float) if start is None else start
    true_params = truth(quad_params)
    hover = math.sqrt(true_params["mass"] * 9.81 / (4 * true_params["k_eta"]))
    initial = {
        "x": x0.copy(),
        "v": np.zeros(3),
        "q": np.array([0.0, 0.0, 0.0, 1.0]),
        "w": np.zeros(3),
        "wind": np.zeros(3),
        "rotor_speeds": np.full(4, hover),
    }
    vehicle = Multirotor(true_params, initial_state=initial, control_abstraction=abstraction, aero=True)
    if controller_name == "SE3":
        controller = SE3Control(quad_params)
    elif controller_name == "safb PID":
        controller = PidController(quad_params, initial_position=x0, dt=1 / RATE)
    else:
        controller = TrackingController(quad_params, initial_position=x0, dt=1 / RATE)
    wind_profile = NoWind() if wind is None else ConstantWind(*wind)
    world = World.empty((-10, 10, -10, 10, -10, 10))
    mocap = MotionCapture(sampling_rate=RATE, with_artifacts=False)
    imu = Imu(p_BS=np.zeros(3), R_BS=np.eye(3), sampling_rate=RATE)
    t0 = time.perf_counter()
    out = simulate(
        world,
        initial,
        vehicle,
        controller,
        trajectory,
        wind_profile,
        imu,
        mocap,
        NullEstimator(),
        duration,
        1 / RATE,
        0.25,
        False,
        terminate=False,
    )
    wall = time.perf_counter() - t0
    t, state, flat, exit_status = out[0], out[1], out[3], out[8]
    return score(t, state, flat, vehicle, exit_status, wall)


def score(t, state, flat, vehicle, exit_status, wall) -> dict:
    err = np.linalg.norm(state["x"] - flat["x"], axis=1)
    q = state["q"]  # [i, j, k, w]: body z's vertical component is 1 − 2(i² + j²)
    tilt = np.degrees(np.arccos(np.clip(1.0 - 2.0 * (q[:, 0] ** 2 + q[:, 1] ** 2), -1.0, 1.0)))
    # The moment the rotors really deliver (their speeds through rotorpy's own allocation).
    tm = (vehicle.f_to_TM @ (vehicle.k_eta * state["rotor_speeds"].T ** 2)).T
    outside = np.nonzero(err > SETTLE_BAND)[0]
    settle = 0.0 if outside.size == 0 else (float(t[outside[-1] + 1]) if outside[-1] + 1 < t.size else math.inf)
    return {
        "rms": float(np.sqrt(np.mean(err**2))),
        "max": float(err.max()),
        "settle": settle,
        "tilt": float(tilt.max()),
        "moment": float(np.linalg.norm(tm[:, 1:], axis=1).mean()),
        "exit": exit_status.name,
        "wall": wall,
    }


def cpu_model() -> str:
    try:
        for line in pathlib.Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def table(rows: list[tuple[str, str, dict]]) -> str:
    lines = [
        "| scenario | controller | RMS [cm] | max [cm] | settle into 5 cm [s] | max tilt [°] "
        "| mean ‖τ‖ [µN·m] | exit |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, ctrl, r in rows:
        settle = f"{r['settle']:.2f}" if name == "hover step" else "—"
        lines.append(
            f"| {name} | {ctrl} | {100 * r['rms']:.2f} | {100 * r['max']:.2f} | {settle} | {r['tilt']:.1f} "
            f"| {1e6 * r['moment']:.1f} | {r['exit']} |"
        )
    return "\n".join(lines)


def verdicts(results: dict) -> list[str]:
    """Issue 26's targets for safb's tracking law, each with what was measured."""
    s, e = results.get, lambda n: (results[(n, "safb")], results[(n, "SE3")])
    out = []
    for n in ("circle", "minsnap", "wind"):
        if s((n, "safb")):
            a, b = e(n)
            out.append(
                f"{n}: RMS {100 * a['rms']:.2f} ≤ 0.9 × SE3's {100 * b['rms']:.2f} = {90 * b['rms']:.2f} cm: "
                f"{'holds' if a['rms'] <= 0.9 * b['rms'] else 'MISSED'}"
            )
    if s(("heavy", "safb")):
        a = results[("heavy", "safb")]
        out.append(f"heavy: RMS {100 * a['rms']:.2f} ≤ 5 cm: {'holds' if a['rms'] <= 0.05 else 'MISSED'}")
    if s(("hover step", "safb")):
        a, b = e("hover step")
        out.append(
            f"hover step: settles at {a['settle']:.2f} s ≤ SE3's {b['settle']:.2f} + 0.5 s: "
            f"{'holds' if a['settle'] <= b['settle'] + 0.5 else 'MISSED'}"
        )
    tilt = max(r["tilt"] for (_, c), r in results.items() if c == "safb")
    out.append(f"max tilt {tilt:.1f}° ≤ 40° (every scenario): {'holds' if tilt <= 40 else 'MISSED'}")
    # A pure vertical step needs no moment: both read rounding there, and it is left out.
    ratios = {
        n: results[(n, "safb")]["moment"] / results[(n, "SE3")]["moment"]
        for n, c in results
        if c == "safb" and results[(n, "SE3")]["moment"] > 1e-9
    }
    if ratios:
        listed = ", ".join(f"{n} {r:.2f}" for n, r in ratios.items())
        out.append(f"mean ‖τ‖ ≤ 2 × SE3's (safb/SE3: {listed}): {'holds' if max(ratios.values()) <= 2 else 'MISSED'}")
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--short", action="store_true", help="2 s of the step and the circle, print only (CI)")
    ap.add_argument("--only", help="fly only the scenarios whose name contains this")
    args = ap.parse_args(argv)
    results: dict = {}
    rows = []
    for name, make, duration, start, truth, wind in SCENARIOS:
        if args.only and args.only not in name:
            continue
        if args.short:
            if name not in ("hover step", "circle"):
                continue
            duration = min(duration, 2.0)
        for ctrl in ("SE3", "safb") if args.short else ("SE3", "safb", "safb PID"):
            r = fly(ctrl, make, duration, start, truth, wind)
            results[(name, ctrl)] = r
            rows.append((name, ctrl, r))
            print(
                f"{name:10s} {ctrl:4s} rms {100 * r['rms']:6.2f} cm  max {100 * r['max']:6.2f} cm  "
                f"settle {r['settle']:6.2f} s  tilt {r['tilt']:5.1f}°  |τ| {1e6 * r['moment']:6.1f} µN·m  "
                f"{r['exit']}  ({r['wall']:.1f} s wall)",
                flush=True,
            )
    text = table(rows)
    checks = verdicts(results)
    print()
    print(text)
    print()
    print("\n".join(checks))
    if not args.short and not args.only:
        from importlib.metadata import version

        block = "\n".join(
            [
                BEGIN,
                "Measured by `python benches/python/rotorpy_compare.py` with rotorpy "
                f"{version('rotorpy')} "
                f"on {cpu_model()} (Python {platform.python_version()}).",
                "",
                text,
                "",
                "Against issue 26's targets:",
                "",
                *[f"- {c}" for c in checks],
                END,
            ]
        )
        doc = DOCS.read_text()
        doc = re.sub(re.escape(BEGIN) + ".*?" + re.escape(END), lambda _: block, doc, flags=re.S)
        DOCS.write_text(doc)
        print(f"\nwrote the table into {DOCS}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
