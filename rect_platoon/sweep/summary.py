"""A sweep's aggregate: runs, failures, collisions, worst gaps, formation-time percentiles."""

from __future__ import annotations

import math

import pandas as pd

from .table import load_table

PERCENTILES = (50, 90, 99)


def _min(s: pd.Series):
    s = pd.to_numeric(s, errors="coerce").dropna()
    return float(s.min()) if len(s) else None


def _truthy(s: pd.Series) -> pd.Series:
    return s.map(lambda v: v is True or v == 1 or str(v).lower() == "true")


def _quantile(s: pd.Series, q: float):
    return float(s.quantile(q / 100)) if len(s) else None


def aggregate(df: pd.DataFrame) -> dict:
    """The figures of a results table (a DataFrame in :mod:`rect_platoon.sweep.table`'s
    schema), overall; ``by_group`` has them per group."""
    ok = df.status == "ok"
    formed = pd.to_numeric(df.formation_time_s, errors="coerce")
    times = formed[ok & formed.notna()]
    out = {
        "runs": int(len(df)),
        "failed": int((~ok).sum()),
        "overlaps": int(_truthy(df.overlap).sum()),
        "sumo_collisions": int(pd.to_numeric(df.sumo_collision_count, errors="coerce").sum()),
        "not_formed": int((ok & formed.isna()).sum()),
        "worst_agent_gap_m": _min(df.shapely_agent_gap_m),
        "worst_obstacle_gap_m": _min(df.shapely_obstacle_gap_m),
        "formation_time_s": {
            **{f"p{q}": _quantile(times, q) for q in PERCENTILES},
            "max": float(times.max()) if len(times) else None,
        },
        "wall_time_s": float(pd.to_numeric(df.task_wall_time_s, errors="coerce").sum()),
    }
    return out


def _fmt(v, unit=""):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    return f"{v:.3f}{unit}" if isinstance(v, float) else f"{v}{unit}"


def format_summary(out_dir) -> str:
    """The text ``rect-platoon sweep --summary DIR`` prints."""
    df = load_table(out_dir)
    a = aggregate(df)
    ft = a["formation_time_s"]
    lines = [
        f"runs {a['runs']}, failed {a['failed']}, runs with an overlap (shapely) {a['overlaps']}, "
        f"SUMO collisions {a['sumo_collisions']}, not in formation at the end {a['not_formed']}",
        f"worst gap: agents {_fmt(a['worst_agent_gap_m'], ' m')}, "
        f"obstacles {_fmt(a['worst_obstacle_gap_m'], ' m')}",
        "formation time: "
        + ", ".join(f"p{q} {_fmt(ft[f'p{q}'], ' s')}" for q in PERCENTILES)
        + f", max {_fmt(ft['max'], ' s')}",
        f"task wall time, total: {a['wall_time_s']:.1f} s",
        "",
    ]
    rows = []
    for g, sub in df.groupby("group", sort=False):
        s = aggregate(sub)
        rows.append(
            {
                "group": g,
                "runs": s["runs"],
                "failed": s["failed"],
                "overlaps": s["overlaps"],
                "not_formed": s["not_formed"],
                "agent_gap_m": s["worst_agent_gap_m"],
                "obstacle_gap_m": s["worst_obstacle_gap_m"],
                **{f"formed_{k}_s": v for k, v in s["formation_time_s"].items()},
            }
        )
    lines.append(pd.DataFrame(rows).to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    bad = df[(df.status != "ok") | df.reason.notna()]
    if len(bad):
        lines += ["", f"runs that did not reach formation ({len(bad)}):"]
        for r in bad.itertuples():
            lines.append(f"  {r.run_id}: {r.reason}")
    return "\n".join(lines)
