"""Several runs side by side: their metrics in one table, their curves on the same axes."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from .measures import run_metrics
from .plots import plot_compare_errors, plot_compare_gaps
from .runs import load_run

# summary.json keys shown first; where a run's summary lacks one (a bare CSV), the value the
# recorded rows give is used instead
SUMMARY_ROWS = (
    "scenario",
    "backend",
    "n_agents",
    "seed",
    "step_s",
    "duration_s",
    "end_time_s",
    "formation_time_s",
    "min_agent_gap_m",
    "min_obstacle_gap_m",
    "final_max_position_error_m",
    "final_max_heading_error_rad",
    "substeps",
    "wall_time_s",
    "status",
    "interrupted",
)
MEASURED_ROWS = ("least_distance_representative_m", "escaping_agent_s", "yielding_agent_s")


def run_labels(runs) -> list[str]:
    """Each run's folder name, or its whole path where two folder names are the same."""
    names = [r.path.name or r.name for r in runs]
    return [str(r.path) if names.count(n) > 1 else n for r, n in zip(runs, names)]


def compare_table(sources) -> pd.DataFrame:
    """One column per run, one row per metric."""
    runs = [load_run(s) for s in sources]
    cols = {}
    for run, label in zip(runs, run_labels(runs)):
        measured = run_metrics(run)
        col = {}
        for key in SUMMARY_ROWS:
            col[key] = run.summary.get(key, measured.get(key))
        for key in MEASURED_ROWS:
            col[key] = measured[key]
        cols[label] = col
    return pd.DataFrame(cols, index=list(SUMMARY_ROWS + MEASURED_ROWS))


def write_compare(sources, out_dir) -> tuple[pd.DataFrame, list[Path]]:
    """Write compare.csv, compare_gaps.png and compare_errors.png into ``out_dir``."""
    runs = [load_run(s) for s in sources]
    labels = run_labels(runs)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    table = compare_table(runs)
    paths = [out / "compare.csv", out / "compare_gaps.png", out / "compare_errors.png"]
    table.to_csv(paths[0], index_label="metric")
    plot_compare_gaps(runs, labels).savefig(paths[1], dpi=110)
    plot_compare_errors(runs, labels).savefig(paths[2], dpi=110)
    return table, paths
