"""One sweep run in its own process: ``python -m rect_platoon.sweep.worker RUN_DIR``.

Reads ``RUN_DIR/run.json`` (a :class:`~rect_platoon.sweep.spec.RunSpec`), runs the scenario
on its backend into RUN_DIR, checks the CSVs with shapely, and writes the results-table row
to ``RUN_DIR/row.json`` last (the marker of a complete run). A run that raises writes a
failed row; an interrupted one writes none (it is redone on resume). libsumo runs one
simulation per process, hence a process per run. Nothing imports this module.
"""

from __future__ import annotations

import json
import sys
import traceback
from pathlib import Path

from .task import ROW, RUN, failed_row, result_row, write_json


def main(run_dir: str) -> int:
    run_dir = Path(run_dir)
    run = json.loads((run_dir / RUN).read_text())
    try:
        from ..runner import run as run_scenario
        from .check import shapely_gaps
        from .spec import RunSpec, build_run

        scenario = build_run(RunSpec.from_dict(run), run_dir)
        summary = run_scenario(scenario, run_dir, quiet=True).summary
        row = result_row(run, summary, shapely_gaps(run_dir))
    except KeyboardInterrupt:
        return 130
    except Exception as e:  # noqa: BLE001 - any failure is recorded in the row, the sweep goes on
        traceback.print_exc()
        msg = str(e).splitlines()[0] if str(e) else ""
        row = failed_row(run, "failed", f"{type(e).__name__}: {msg}")
    write_json(run_dir / ROW, row)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
