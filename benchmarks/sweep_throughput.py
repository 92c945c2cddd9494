"""Sweep throughput: runs per minute with 1 and 2 local workers on the same runs.

    python benchmarks/sweep_throughput.py [--sweep scenarios/sweeps/stress.toml] [--every 25]
        [--smoke]

Takes every k-th run of the sweep (a sample of all its groups and step lengths), runs it
into a fresh folder with 1 worker and then with 2, and prints runs per minute (wall clock,
process start and shapely check included). ``--smoke``: the sweep's first run, 1 s of it, one
worker (does it run?).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import tempfile
import time

from rect_platoon.sweep import load_sweep, run_sweep


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sweep", default="scenarios/sweeps/stress.toml")
    p.add_argument("--every", type=int, default=25)
    p.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    p.add_argument("--smoke", action="store_true", help="one short run, one worker")
    a = p.parse_args()
    s = load_sweep(a.sweep)
    sample = dataclasses.replace(s, runs=s.runs[:: a.every])
    if a.smoke:
        first = s.runs[0]
        short = dataclasses.replace(
            first, overrides={**first.overrides, "scenario.duration_s": 1.0}
        )
        sample, a.workers = dataclasses.replace(s, runs=(short,)), [1]
    for w in a.workers:
        load = os.getloadavg()[0]
        with tempfile.TemporaryDirectory() as d:
            t0 = time.perf_counter()
            res = run_sweep(sample, d, workers=w, quiet=True)
            wall = time.perf_counter() - t0
        n = len(res.table)
        busy = res.table.task_wall_time_s.sum() / wall  # how many runs were going on average
        print(
            f"workers {w}: {n} runs in {wall:.1f} s = {60 * n / wall:.1f} runs/min "
            f"(failed {int((res.table.status != 'ok').sum())}; runs in flight {busy:.2f}; "
            f"load average before {load:.2f}, after {os.getloadavg()[0]:.2f})",
            flush=True,
        )


if __name__ == "__main__":
    main()
