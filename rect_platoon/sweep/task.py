"""A sweep run's files and rows; :mod:`rect_platoon.sweep.worker` runs one run.

A run folder holds ``run.json`` (its :class:`~rect_platoon.sweep.spec.RunSpec`), the run's
records, and ``row.json`` (its results-table row, written last: the marker of a complete run).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

ROW = "row.json"
RUN = "run.json"


def write_json(path: Path, data) -> None:
    """Write atomically: a reader sees the old file or the whole new one."""
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=1, sort_keys=True, default=_plain))
    os.replace(tmp, path)


def _plain(v):
    if hasattr(v, "item"):
        return v.item()
    raise TypeError(f"not JSON: {v!r}")


def base_row(run: dict) -> dict:
    return {
        "run_id": run["run_id"],
        "index": run["index"],
        "group": run["group"],
        "base": Path(run["base"]).name,
        **{f"param.{k}": v for k, v in run["params"].items()},
    }


def failed_row(run: dict, status: str, error: str) -> dict:
    return {
        **base_row(run),
        "status": status,
        "error": error,
        "reached_formation": False,
        "reason": f"{status}: {error}",
    }


def result_row(run: dict, summary: dict, gaps: dict) -> dict:
    formed = summary.get("formation_time_s")
    pos = summary.get("final_max_position_error_m")
    head = summary.get("final_max_heading_error_rad")
    lost = summary.get("vehicles_lost", [])
    if summary.get("interrupted"):
        reason = "interrupted"
    elif formed is None:
        reason = (
            f"not in formation by the end: worst error {pos:.3g} m, {head:.3g} rad"
            if pos is not None
            else "not in formation by the end: no agent left"
        )
    else:
        reason = None
    arrived = pos is not None and head is not None and pos <= 0.5 and head <= 0.1 and not lost
    return {
        **base_row(run),
        "status": "ok",
        "error": None,
        "scenario": summary.get("scenario"),
        "backend": summary.get("backend"),
        "n_agents": summary.get("n_agents"),
        "step_s": summary.get("step_s"),
        "duration_s": summary.get("duration_s"),
        "seed": summary.get("seed"),
        "reached_formation": formed is not None,
        "formation_time_s": formed,
        "reason": reason,
        "arrived": bool(arrived),
        "final_max_position_error_m": pos,
        "final_max_heading_error_rad": head,
        "min_agent_gap_m": summary.get("min_agent_gap_m"),
        "min_obstacle_gap_m": summary.get("min_obstacle_gap_m"),
        **gaps,
        "sumo_collision_count": summary.get("sumo_collision_count"),
        "vehicles_lost": len(lost),
        "steps": summary.get("steps"),
        "substeps": summary.get("substeps"),
        "wall_time_s": summary.get("wall_time_s"),
    }
