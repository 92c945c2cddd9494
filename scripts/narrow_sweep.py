"""The narrow passage from random starts: scenarios/narrow_passage.toml with its three cars
placed at random, one line per run, then the counts.

    python scripts/narrow_sweep.py [--seeds 10] [--first 0] [--steps 0.05 0.5]
                                   [--duration 100] [--workers 2] [--out runs/narrow_sweep]

Each seed (numpy's default_rng) draws three start poses: x in [-35, -10] m, y in [-4, 4] m,
heading in [-0.4, 0.4] rad, the cars' centres at least 6 m apart; the parked cars, the goals
and everything else are the file's. Per run: whether all arrive (the summary's
formation time), how many cars passed through the gap (their centre inside it: |x| < 2.25 m,
|y| < 1 m), and the least gaps between cars and to the parked cars by shapely
(tests/oracle.py) on the CSVs.
"""

from __future__ import annotations

import argparse
import sys
import tomllib
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "narrow_passage.toml"
sys.path.insert(0, str(ROOT / "tests"))


def start_poses(seed: int) -> list[list[float]]:
    rng = np.random.default_rng(seed)
    while True:
        xy = np.column_stack([rng.uniform(-35.0, -10.0, 3), rng.uniform(-4.0, 4.0, 3)])
        apart = np.hypot(*(xy[:, None] - xy[None]).transpose(2, 0, 1)) + 99.0 * np.eye(3)
        if apart.min() > 6.0:
            return [[float(x), float(y), float(rng.uniform(-0.4, 0.4))] for x, y in xy]


def one(job):
    seed, step_s, duration_s, out = job
    import pandas as pd
    from oracle import min_gaps

    from rect_platoon.runner import run
    from rect_platoon.scenario import build

    raw = tomllib.loads(SCENARIO.read_text())
    raw["agents"]["poses"] = start_poses(seed)
    raw["scenario"]["duration_s"] = duration_s
    folder = Path(out) / f"seed{seed}_dt{step_s}"
    summary = run(build(raw, str(SCENARIO)).with_overrides(step_s=step_s), folder).summary
    tr = pd.read_csv(folder / "trajectories.csv")
    inside = tr[(tr.x_m.abs() < 2.25) & (tr.y_m.abs() < 1.0)]
    cars, parked = min_gaps(folder)
    return seed, step_s, summary["formation_time_s"], inside.agent_id.nunique(), cars, parked


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=10, help="how many seeds")
    p.add_argument("--first", type=int, default=0, help="the first seed")
    p.add_argument("--steps", type=float, nargs="+", default=[0.05, 0.5])
    p.add_argument("--duration", type=float, default=100.0)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--out", default="runs/narrow_sweep")
    a = p.parse_args(argv)
    seeds = range(a.first, a.first + a.seeds)
    jobs = [(s, st, a.duration, a.out) for st in a.steps for s in seeds]
    rows = []
    with ProcessPoolExecutor(a.workers) as ex:
        for seed, step_s, formed, through, cars, parked in ex.map(one, jobs):
            rows.append((step_s, formed, through, cars, parked))
            print(
                f"seed={seed} step_s={step_s} formation_s={formed} through_gap={through} "
                f"car_gap_m={cars:.4g} parked_gap_m={parked:.4g}",
                flush=True,
            )
    for step_s in a.steps:
        mine = [r for r in rows if r[0] == step_s]
        arrived = sum(r[1] is not None for r in mine)
        all_through = sum(r[2] == 3 for r in mine)
        print(
            f"step {step_s} s: all arrive in {arrived} of {len(mine)}, all three through the "
            f"gap in {all_through}; least gaps {min(r[3] for r in mine):.4g} m between cars, "
            f"{min(r[4] for r in mine):.4g} m to the parked cars"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
