"""One entry point for any scenario: the kinematic backend, or SUMO for a ``[sumo]`` table."""

from __future__ import annotations

from .kinematic import RunResult
from .scenario import Scenario


def run(
    scenario: Scenario, out_dir, quiet: bool = True, log=None, record_format: str = "csv"
) -> RunResult:
    """Run a scenario headless on its backend; see :func:`rect_platoon.kinematic.run` and
    :func:`rect_platoon.cosim.run` (which raises :class:`~rect_platoon.sumo_bridge.SumoError`
    if SUMO cannot start or be used as the scenario asks). ``record_format``: "csv" or
    "parquet" (see :class:`~rect_platoon.recording.Recorder`)."""
    if scenario.sumo is None:
        from .kinematic import run as kinematic_run

        return kinematic_run(scenario, out_dir, quiet=quiet, record_format=record_format)
    from .cosim import run as cosim_run

    return cosim_run(scenario, out_dir, quiet=quiet, log=log, record_format=record_format)
