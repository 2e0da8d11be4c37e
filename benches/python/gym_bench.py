"""Throughput of safb.gym: the single env (steps/s from Python) and the vector env
(vehicle-steps/s), with crazyflow (JAX) beside it where it installs and runs.

    python benches/python/gym_bench.py [--quick]

Prints one line per figure. Targets: single env >= 200 k steps/s, vector env
with 1 024 vehicles >= 10 M vehicle-steps/s on 2 cores.
"""

from __future__ import annotations

import argparse
import os
import time

# numpy's OpenBLAS thread pool spins on the second core once anything calls
# BLAS; nothing here does linear algebra, so keep it to one thread.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import gymnasium as gym
import numpy as np

import safb.gym as sg


def best_rate(fn, steps: int, repeats: int = 3) -> float:
    """The best wall-clock rate [steps/s] of `repeats` runs (also kept: the CPU-time rate of that run)."""
    global last_cpu_rate
    best = 0.0
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        fn(steps)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        if steps / wall > best:
            best, last_cpu_rate = steps / wall, steps / max(cpu, 1e-9)
    return best


last_cpu_rate = 0.0


def single(make, steps: int) -> float:
    env = make()
    env.reset(seed=0)
    a = np.zeros(4, np.float32)

    def run(n):
        step, reset = env.step, env.reset
        for _ in range(n):
            _, _, te, tr, _ = step(a)
            if te or tr:
                reset()

    return best_rate(run, steps)


def vector(num_envs: int, steps: int, **kw) -> float:
    env = sg.QuadrotorVectorEnv(num_envs, **kw)
    env.reset(seed=0)
    a = np.zeros((num_envs, 4), np.float32)

    def run(n):
        for _ in range(n):
            env.step(a)

    global last_cpu_rate
    rate = best_rate(run, steps) * num_envs
    last_cpu_rate *= num_envs
    return rate


def crazyflow(num_envs: int, steps: int) -> str:
    try:
        import crazyflow  # noqa: F401
        from crazyflow.sim import Sim
    except Exception as e:  # not installed, or its JAX stack does not import
        return f"not available ({type(e).__name__}: {e})"
    try:
        import jax.numpy as jnp

        sim = Sim(n_worlds=num_envs, device="cpu")
        sim.reset()
        cmd = jnp.zeros((num_envs, sim.n_drones, 4))
        out = []
        for per_call in (1, 100):
            sim.attitude_control(cmd)
            sim.step(per_call)  # compile
            calls = max(1, steps // per_call)
            t0 = time.perf_counter()
            for _ in range(calls):
                sim.attitude_control(cmd)
                sim.step(per_call)
            sim.data.states.pos.block_until_ready()
            rate = calls * per_call * num_envs / (time.perf_counter() - t0)
            out.append(f"{rate / 1e6:.2f} M vehicle-steps/s with {per_call} step(s) per Python call")
        return f"Sim, attitude control, {num_envs} worlds, cpu, {sim.freq} Hz: " + "; ".join(out)
    except Exception as e:
        return f"installed but did not run ({type(e).__name__}: {e})"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="fewer steps")
    args = p.parse_args()
    k = 10 if args.quick else 1
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"cores: {os.cpu_count()}, load average at start: {load:.2f}")
    r = single(lambda: sg.QuadrotorEnv(), 200_000 // k)
    print(f"single env (QuadrotorEnv, open loop): {r / 1e3:.0f} k steps/s")
    r = single(lambda: sg.QuadrotorEnv(residual=True), 200_000 // k)
    print(f"single env (QuadrotorEnv, residual on the tracking law): {r / 1e3:.0f} k steps/s")
    r = single(lambda: gym.make("safb/Quadrotor-v0"), 100_000 // k)
    print(f"single env (gym.make, with Gymnasium's checker wrappers): {r / 1e3:.0f} k steps/s")
    for n, threshold in ((1024, 1 << 30), (1024, 64), (64, 1 << 30), (64, 16)):
        mode = "serial" if threshold > n else "rayon"
        for residual in (False, True):
            r = vector(n, 2_000 // k, residual=residual, parallel_threshold=threshold)
            label = "residual" if residual else "open loop"
            print(
                f"vector env {n} vehicles, {mode}, {label}: {r / 1e6:.2f} M vehicle-steps/s "
                f"(per CPU-second of this process: {last_cpu_rate / 1e6:.2f} M)"
            )
    r = vector(1024, 2_000 // k, copy=False)
    print(f"vector env 1024 vehicles, default (rayon), copy=False: {r / 1e6:.2f} M vehicle-steps/s")
    print(f"crazyflow: {crazyflow(1024, 1_000 // k)}")


if __name__ == "__main__":
    main()
