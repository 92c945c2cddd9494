"""Holonomic against bicycle agents on the same scenario files: one line per run, then a table.

    python scripts/car_compare.py [--seeds 20] [--steps 0.05 0.5] [--models holonomic bicycle]
                                  [--scenarios paper_lattice ...] [--out runs/car_compare]

The scenario files are used as they are, with ``agents.model`` switched. Each run's CSVs are
checked with shapely (tests/oracle.py, independent of the controller's geometry); slip,
curvature and reversing are measured at the rear axle from the CSV
(:func:`rect_platoon.analysis.measures.car_motion`), for both models alike. Slip and
curvature are measured a second time on every pose the run's sub-steps produced (the
controller's ``on_substep``; columns ``*_sub``): a record interval may hold several arcs
(an S-bend), whose chord the record-level measure cannot tell from a slip.
"""

from __future__ import annotations

import argparse
import sys
import tomllib
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
from oracle import min_gaps as shapely_min_gaps  # noqa: E402

from rect_platoon.analysis import load_run  # noqa: E402
from rect_platoon.analysis.measures import SubstepTrace, car_motion  # noqa: E402
from rect_platoon.kinematic import run  # noqa: E402
from rect_platoon.scenario import build  # noqa: E402

# run lengths: long enough for every bicycle run to form (stop 17; stop 16 and before used
# 30, 20, 20 and 50 s, which cut many of them short)
DURATION_S = {
    "paper_lattice": 45.0,
    "paper_circle": 60.0,
    "paper_multicircle": 20.0,
    "paper_line_obstacles": 90.0,
}


def scenario_for(name: str, model: str, seed: int, step_s: float):
    path = ROOT / "scenarios" / f"{name}.toml"
    raw = tomllib.loads(path.read_text())
    raw.setdefault("agents", {})["model"] = model
    return build(raw, str(path)).with_overrides(
        seed=seed, step_s=step_s, duration_s=DURATION_S.get(name)
    )


def one(job):
    name, model, seed, step_s, out = job
    sc = scenario_for(name, model, seed, step_s)
    d = Path(out) / f"{name}_{model}_s{seed}_dt{step_s}"
    trace = SubstepTrace(sc.initial)
    s = run(sc, d, on_substep=trace).summary
    aa, ao = shapely_min_gaps(d)
    m = car_motion(load_run(d), sc.agents.wheelbase_m)
    sub = trace.motion(sc.agents.wheelbase_m)
    limit = float(np.min(sc.agents.max_curvature_1pm))
    slip = np.degrees(m["slip_rad"])
    return {
        "scenario": name,
        "model": model,
        "seed": seed,
        "step_s": step_s,
        "formation_s": s["formation_time_s"],
        "final_err_m": s["final_max_position_error_m"],
        "agent_gap_m": aa,
        "obstacle_gap_m": ao,
        "slip_p95_deg": float(np.percentile(slip, 95)) if slip.size else 0.0,
        "slip_max_deg": float(slip.max(initial=0.0)),
        "curv_max_ratio": float(m["curvature_1pm"].max(initial=0.0)) / limit,
        "slip_max_deg_sub": float(np.degrees(sub["slip_rad"]).max(initial=0.0)),
        "curv_max_ratio_sub": float(sub["curvature_1pm"].max(initial=0.0)) / limit,
        "reverse_share": m["reversing"] / max(1, m["moving"]),
        "turns_on_spot": m["turns_on_spot"],
        "direction_changes": m["direction_changes"],
        "wall_s": s["wall_time_s"],
    }


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=20)
    p.add_argument("--steps", type=float, nargs="+", default=[0.05, 0.5])
    p.add_argument("--models", nargs="+", default=["holonomic", "bicycle"])
    p.add_argument("--scenarios", nargs="+", default=list(DURATION_S))
    p.add_argument("--duration", type=float, default=None, help="override every duration, s")
    p.add_argument("--out", default="runs/car_compare")
    p.add_argument("--workers", type=int, default=2)
    a = p.parse_args(argv)
    if a.duration is not None:
        for k in DURATION_S:
            DURATION_S[k] = a.duration
    jobs = [
        (n, m, s, dt, a.out)
        for n in a.scenarios
        for m in a.models
        for dt in a.steps
        for s in range(a.seeds)
    ]
    rows = []
    with ProcessPoolExecutor(a.workers) as ex:
        for r in ex.map(one, jobs):
            rows.append(r)
            cells = (f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in r.items())
            print(" ".join(cells), flush=True)
    df = pd.DataFrame(rows)
    df.to_csv(Path(a.out) / "car_compare.csv", index=False)
    g = df.groupby(["scenario", "model", "step_s"])
    table = g.agg(
        runs=("seed", "size"),
        formed=("formation_s", lambda v: int(v.notna().sum())),
        formation_median_s=("formation_s", "median"),
        formation_worst_s=("formation_s", "max"),
        agent_gap_min_m=("agent_gap_m", "min"),
        obstacle_gap_min_m=("obstacle_gap_m", "min"),
        slip_p95_deg=("slip_p95_deg", "max"),
        slip_max_deg=("slip_max_deg", "max"),
        curv_max_ratio=("curv_max_ratio", "max"),
        slip_max_deg_sub=("slip_max_deg_sub", "max"),
        curv_max_ratio_sub=("curv_max_ratio_sub", "max"),
        reverse_share=("reverse_share", "mean"),
        turns_on_spot=("turns_on_spot", "sum"),
        direction_changes=("direction_changes", "median"),
    )
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        print(table.round(3).to_string())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
