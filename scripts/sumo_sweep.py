"""Run every SUMO scenario over seeds and step lengths; print one line per run and a summary.

    python scripts/sumo_sweep.py [--seeds 3] [--steps 0.1 0.5] [--out runs/sumo_sweep]

The paper's four runs are made twice, kinematic and in SUMO, from the same start. Each SUMO
run's CSVs are checked with shapely (tests/oracle.py, independent of the controller's
geometry); SUMO's own collision count comes from its summary.json. libsumo runs one simulation
per process, so each run is its own process (two at a time on two cores).
"""

from __future__ import annotations

import argparse
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from oracle import min_gaps as shapely_min_gaps

from rect_platoon.runner import run
from rect_platoon.scenario import load

PAPER = ("lattice", "circle", "multicircle", "line_obstacles")
SUMO = tuple(f"sumo_paper_{k}" for k in PAPER) + ("street_parked_pedestrians", "town_platoon")


def one(args):
    name, seed, step, out = args
    sc = load(Path("scenarios") / f"{name}.toml").with_overrides(seed=seed, step_s=step)
    d = Path(out) / f"{name}_s{seed}_dt{step}"
    s = run(sc, d).summary
    aa, ao = shapely_min_gaps(d)
    row = {
        "scenario": name,
        "seed": seed,
        "step_s": step,
        "formation_time_s": s["formation_time_s"],
        "shapely_agent_gap_m": aa,
        "shapely_obstacle_gap_m": ao,
        "final_max_error_m": s["final_max_position_error_m"],
        "wall_s": s["wall_time_s"],
    }
    if s["backend"] == "sumo":
        row |= {
            "sumo_collisions": s["sumo_collision_count"],
            "lost": len(s["vehicles_lost"]),
            "reference_held_s": s.get("reference_held_s"),
            "seen": s["obstacles_seen"],
        }
    return row


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=3)
    p.add_argument("--steps", type=float, nargs="+", default=[0.1, 0.5])
    p.add_argument("--out", default="runs/sumo_sweep")
    a = p.parse_args()
    jobs = [
        (name, seed, step, a.out)
        for name in SUMO + tuple(f"paper_{k}" for k in PAPER)
        for seed in range(a.seeds)
        for step in a.steps
    ]
    with ProcessPoolExecutor(2, max_tasks_per_child=1) as ex:
        rows = list(ex.map(one, jobs))
    df = pd.DataFrame(rows)
    pd.set_option("display.width", 200)
    print(df.drop(columns=["seen"]).to_string(index=False))
    print("\nper scenario and step (min over seeds of gaps; max of collisions):")
    agg = df.groupby(["scenario", "step_s"]).agg(
        formation_median_s=("formation_time_s", "median"),
        formation_worst_s=("formation_time_s", "max"),
        agent_gap_m=("shapely_agent_gap_m", "min"),
        obstacle_gap_m=("shapely_obstacle_gap_m", "min"),
        sumo_collisions=("sumo_collisions", "max"),
        lost=("lost", "max"),
    )
    print(agg.to_string())
    print("\nSUMO vs kinematic formation time (same seed and step):")
    kin = df[df.scenario.str.startswith("paper_")].copy()
    kin["scenario"] = "sumo_" + kin.scenario
    m = df.merge(kin, on=["scenario", "seed", "step_s"], suffixes=("_sumo", "_kin"))
    m["rel_diff"] = (m.formation_time_s_sumo - m.formation_time_s_kin) / m.formation_time_s_kin
    cols = ["scenario", "seed", "step_s", "formation_time_s_sumo", "formation_time_s_kin"]
    print(m[cols + ["rel_diff"]].to_string(index=False))
    print(f"\nworst |relative difference|: {m.rel_diff.abs().max():.4f}")


if __name__ == "__main__":
    main()
