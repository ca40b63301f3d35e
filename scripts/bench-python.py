#!/usr/bin/env python3
"""Benchmarks of the Python module (figures in README.md#python and docs/python.md).

    .venv/bin/python scripts/bench-python.py            # all
    .venv/bin/python scripts/bench-python.py simulate env ray

Each figure is the best of a few repetitions (wall time); run it on an idle machine.
"""

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import rotorsim

ROOT = Path(__file__).resolve().parents[1]
CLI = ROOT / "target" / "release" / "rotorsim"


def best(f, n=5):
    out = []
    for _ in range(n):
        t = time.perf_counter()
        f()
        out.append(time.perf_counter() - t)
    return min(out)


def bench_simulate():
    cli = {}
    for fmt in ("csv", "parquet"):
        with tempfile.TemporaryDirectory() as d:
            cli[fmt] = best(lambda: subprocess.run(
                [str(CLI), "simulate", "--scenario", "seed000", "--out", d, "--json", "--format", fmt],
                check=True, capture_output=True))
    py = best(lambda: rotorsim.simulate("seed000"))
    print(f"simulate seed000 (40 s at 1 kHz, 40,000 trace rows): CLI {cli['csv']:.3f} s with trace.csv, "
          f"{cli['parquet']:.3f} s with trace.parquet (each + report); Python {py:.3f} s (numpy columns): "
          f"{py / cli['csv']:.2f}x and {py / cli['parquet']:.2f}x the CLI's wall time")


def bench_env():
    import rotorsim.gym

    env = rotorsim.gym.HoverEnv()
    env.reset(seed=0)
    a = np.zeros(4)
    n = 200_000

    def single():
        for _ in range(n):
            _, _, te, tr, _ = env.step(a)
            if te or tr:
                env.reset()

    t = best(single, 3)
    print(f"Hover-v0 single env step() from Python: {n / t:,.0f} steps/s")
    for num in (1024,):
        v = rotorsim.gym.HoverVecEnv(num)
        v.reset(seed=0)
        A = np.zeros((num, 4))
        m = 500

        def vec():
            for _ in range(m):
                v.step(A)

        t = best(vec, 3)
        print(f"Hover-v0 vector env, {num} vehicles: {num * m / t / 1e6:.2f} M vehicle-steps/s")


def bench_ray():
    import ray

    campaign = str(ROOT / "benches" / "sweep-dual-nn.toml")
    samples = 128
    rates = {}
    for cpus in (1, 2):
        ray.init(num_cpus=cpus, include_dashboard=False, log_to_driver=False, configure_logging=False)
        # warm the workers, then measure
        rotorsim.sweep(campaign, backend="ray", samples=4, out=tempfile.mkdtemp())
        times = []
        for _ in range(2):
            d = tempfile.mkdtemp()
            t = time.perf_counter()
            s = rotorsim.sweep(campaign, backend="ray", samples=samples, out=d)
            times.append(time.perf_counter() - t)
        ray.shutdown()
        steps = sum(int(r["steps"]) for r in rows(d))
        rates[cpus] = steps / min(times)
        print(f"Ray sweep, {samples} samples x 1 controller on a local {cpus}-CPU instance: "
              f"{min(times):.2f} s, {rates[cpus] / 1e6:.2f} M vehicle-steps/s")
    print(f"Ray 2 CPUs / 1 CPU: {rates[2] / rates[1]:.2f}x")


def rows(d):
    import csv

    with open(Path(d, "samples.csv"), newline="") as f:
        return list(csv.DictReader(f))


if __name__ == "__main__":
    which = sys.argv[1:] or ["simulate", "env", "ray"]
    for w in which:
        globals()[f"bench_{w}"]()
