"""Wall time of ``rect-platoon report`` on a 15-agent, 35 s run (the paper's line scenario).

    python benchmarks/report_bench.py [--repeat 3] [--keep DIR] [--smoke]

The run itself (0.05 s steps, 701 recorded times) is made first and not timed. The command is
timed as a user meets it: a fresh process, imports included. ``--smoke``: a 2 s run, timed
once (does it run?).
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "paper_line_obstacles.toml"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--keep", default=None, help="make the run in this folder and keep it")
    ap.add_argument("--smoke", action="store_true", help="a 2 s run, timed once")
    args = ap.parse_args()
    duration_s = 2.0 if args.smoke else 35.0
    if args.smoke:
        args.repeat = 1
    from rect_platoon.kinematic import run
    from rect_platoon.scenario import load

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(args.keep) if args.keep else Path(tmp) / "run"
        sc = load(SCENARIO).with_overrides(duration_s=duration_s)
        result = run(sc, out)
        print(
            f"run: {sc.agents.n} agents, {sc.duration_s:g} s at {sc.step_s:g} s steps, "
            f"{result.summary['wall_time_s']:.1f} s wall"
        )
        times = []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            subprocess.run(
                [sys.executable, "-m", "rect_platoon", "report", str(out)],
                check=True,
                capture_output=True,
            )
            times.append(time.perf_counter() - t0)
        size_kb = (out / "report.html").stat().st_size / 1024
        print(
            f"rect-platoon report: median {statistics.median(times):.2f} s, "
            f"worst {max(times):.2f} s over {args.repeat} ({size_kb:.0f} kB page)"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
