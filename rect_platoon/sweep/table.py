"""The results table: one row per run, written as CSV and Parquet as runs finish."""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import pandas as pd

from .task import ROW

CSV = "results.csv"
PARQUET = "results.parquet"
COLUMNS = (
    "run_id",
    "index",
    "group",
    "base",
    "status",
    "error",
    "scenario",
    "backend",
    "n_agents",
    "step_s",
    "duration_s",
    "seed",
    "reached_formation",
    "formation_time_s",
    "reason",
    "arrived",
    "final_max_position_error_m",
    "final_max_heading_error_rad",
    "overlap",
    "overlap_agents",
    "overlap_obstacles",
    "shapely_agent_gap_m",
    "shapely_obstacle_gap_m",
    "min_agent_gap_m",
    "min_obstacle_gap_m",
    "sumo_collision_count",
    "vehicles_lost",
    "steps",
    "substeps",
    "wall_time_s",
    "task_wall_time_s",
)
WALL_COLUMNS = ("wall_time_s", "task_wall_time_s")


def read_row(run_dir) -> dict | None:
    """The row of a complete run folder, or None: complete means row.json is there (written
    after the run and its shapely check) and, for a run that ran, its summary.json is there
    and not interrupted."""
    run_dir = Path(run_dir)
    try:
        row = json.loads((run_dir / ROW).read_text())
    except (OSError, ValueError):
        return None
    if row.get("status") == "ok":
        try:
            summary = json.loads((run_dir / "summary.json").read_text())
        except (OSError, ValueError):
            return None
        if summary.get("interrupted"):
            return None
    return row


def frame(rows) -> pd.DataFrame:
    """Rows in run order, the fixed columns first, then the varied parameters."""
    df = pd.DataFrame(list(rows))
    if df.empty:
        return pd.DataFrame(columns=list(COLUMNS))
    params = sorted(c for c in df.columns if c not in COLUMNS)
    df = df.reindex(columns=list(COLUMNS) + params)
    return df.sort_values("index", kind="stable").reset_index(drop=True)


class ResultsTable:
    """Collects rows and rewrites ``results.csv`` and ``results.parquet`` (at most every
    ``every_s`` seconds, and on :meth:`write`)."""

    def __init__(self, out_dir, every_s: float = 2.0):
        self.out_dir = Path(out_dir)
        self.rows: dict[str, dict] = {}
        self.every_s = every_s
        self._last = 0.0

    def add(self, row: dict) -> None:
        self.rows[row["run_id"]] = row
        if time.monotonic() - self._last >= self.every_s:
            self.write()

    def frame(self) -> pd.DataFrame:
        return frame(self.rows.values())

    def write(self) -> pd.DataFrame:
        self._last = time.monotonic()
        df = self.frame()
        self.out_dir.mkdir(parents=True, exist_ok=True)
        for name, writer in ((CSV, df.to_csv), (PARQUET, df.to_parquet)):
            tmp = self.out_dir / (name + ".tmp")
            writer(tmp, index=False)
            os.replace(tmp, self.out_dir / name)
        return df


def load_table(out_dir) -> pd.DataFrame:
    """A sweep folder's results table (Parquet; CSV where pyarrow is missing)."""
    out_dir = Path(out_dir)
    if (out_dir / PARQUET).is_file():
        try:
            return pd.read_parquet(out_dir / PARQUET)
        except ImportError:
            pass
    return pd.read_csv(out_dir / CSV)
