"""Sweeps: many randomized runs of a scenario on local processes or a Dask cluster.

``spec`` reads and expands sweep files, ``layouts`` draws valid random layouts, ``task`` runs
one run in its own process, ``check`` is the shapely collision check, ``execute`` schedules
the runs, ``table`` assembles the results table, ``summary`` aggregates it.
"""

from .execute import SweepResult, run_one, run_sweep
from .spec import RunSpec, Sweep, SweepError, load_sweep
from .summary import aggregate, format_summary
from .table import load_table

__all__ = [
    "RunSpec",
    "Sweep",
    "SweepError",
    "SweepResult",
    "aggregate",
    "format_summary",
    "load_sweep",
    "load_table",
    "run_one",
    "run_sweep",
]
