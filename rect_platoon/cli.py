"""Command line: ``rect-platoon run SCENARIO [--out DIR] [--seed N] [--duration S] [--step S]``.

The CLI only parses arguments and calls the library. Bad input is one line on stderr and
exit code 2; an interrupted run keeps what it recorded and exits with 130.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .scenario import ScenarioError, load


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="rect-platoon", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run a scenario headless and write its records")
    r.add_argument("scenario", help="scenario file (TOML)")
    r.add_argument("--out", default=None, help="output folder (default runs/<scenario name>)")
    r.add_argument("--seed", type=int, default=None, help="seed of the random initial headings")
    r.add_argument("--duration", type=float, default=None, help="simulated time, s")
    r.add_argument("--step", type=float, default=None, help="outer step length, s")
    r.add_argument("--quiet", action="store_true", help="no progress line")
    r.add_argument(
        "--gui", action="store_true", help="SUMO scenarios: run in sumo-gui (through traci)"
    )
    return p


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    try:
        scenario = load(args.scenario)
        for name, value in (("--duration", args.duration), ("--step", args.step)):
            if value is not None and not value > 0:
                raise ScenarioError(f"{name}: expected a positive number of seconds, got {value}")
        scenario = scenario.with_overrides(args.seed, args.duration, args.step)
    except ScenarioError as e:
        print(f"rect-platoon: {e}", file=sys.stderr)
        return 2
    out = Path(args.out) if args.out else Path("runs") / scenario.name
    from .runner import run

    if scenario.sumo is not None:
        from .sumo_bridge import SumoError

        if args.gui:
            scenario.sumo["api"] = "traci-gui"
    else:
        SumoError = ScenarioError  # noqa: N806 - nothing of SUMO to fail
    try:
        result = run(scenario, out, quiet=args.quiet)
    except SumoError as e:
        print(f"rect-platoon: {scenario.path}: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"rect-platoon: interrupted; what was recorded is in {out}", file=sys.stderr)
        return 130
    except OSError as e:
        print(f"rect-platoon: {out}: cannot write: {e.strerror}", file=sys.stderr)
        return 2
    s = result.summary
    print(
        json.dumps(
            {
                k: s[k]
                for k in (
                    "scenario",
                    "formation_time_s",
                    "min_agent_gap_m",
                    "min_obstacle_gap_m",
                    "final_max_position_error_m",
                    "wall_time_s",
                )
            }
        )
    )
    print(f"wrote {out}/trajectories.csv, obstacles.csv, summary.json")
    return 0


if __name__ == "__main__":
    sys.exit(main())
