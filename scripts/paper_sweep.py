"""Run the four paper scenarios over many seeds and step lengths; print one line per run.

    python scripts/paper_sweep.py [--seeds 20] [--steps 0.05 0.5] [--out runs/sweep]

Each run's CSVs are checked with shapely (tests/oracle.py, independent of the controller's
geometry): the least agent-agent and agent-obstacle distance over every recorded step.
"""

from __future__ import annotations

import argparse
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from oracle import min_gaps as shapely_min_gaps
from test_paper_scenarios import DURATION_S

from rect_platoon.kinematic import run
from rect_platoon.scenario import load

SCENARIOS = tuple(DURATION_S)


def one(args):
    name, seed, step, out = args
    sc = load(Path("scenarios") / f"{name}.toml").with_overrides(
        seed=seed, step_s=step, duration_s=DURATION_S[name]
    )
    d = Path(out) / f"{name}_s{seed}_dt{step}"
    res = run(sc, d)
    aa, ao = shapely_min_gaps(d)
    s = res.summary
    return (
        name,
        seed,
        step,
        s["formation_time_s"],
        aa,
        ao,
        s["final_max_position_error_m"],
        s["wall_time_s"],
    )


def main(argv=None):
    p = argparse.ArgumentParser()
    p.add_argument("--seeds", type=int, default=20)
    p.add_argument("--steps", type=float, nargs="+", default=[0.05, 0.5])
    p.add_argument("--out", default="runs/sweep")
    p.add_argument("--workers", type=int, default=2)
    a = p.parse_args(argv)
    jobs = [(n, s, dt, a.out) for n in SCENARIOS for dt in a.steps for s in range(a.seeds)]
    rows = []
    with ProcessPoolExecutor(a.workers) as ex:
        for r in ex.map(one, jobs):
            rows.append(r)
            print(" ".join(str(v) for v in r), flush=True)
    df = pd.DataFrame(
        rows,
        columns=[
            "scenario",
            "seed",
            "step_s",
            "formation_time_s",
            "min_agent_gap_m",
            "min_obstacle_gap_m",
            "final_err_m",
            "wall_s",
        ],
    )
    g = df.groupby(["scenario", "step_s"])
    print(
        g.agg(
            runs=("seed", "count"),
            ft_max=("formation_time_s", "max"),
            ft_median=("formation_time_s", "median"),
            unformed=("formation_time_s", lambda x: int(x.isna().sum())),
            min_aa=("min_agent_gap_m", "min"),
            min_ao=("min_obstacle_gap_m", "min"),
            err_max=("final_err_m", "max"),
            wall=("wall_s", "mean"),
        ).to_string()
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
