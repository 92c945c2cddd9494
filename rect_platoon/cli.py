"""Command line: ``rect-platoon run | plot | animate | report | compare | sweep``.

``run SCENARIO [--out DIR] [--seed N] [--duration S] [--step S] [--no-plots] [--format F]``
runs a scenario; the others read run folders (or trajectories CSV / Parquet files). The CLI only
parses arguments and calls the library. Bad input is one line on stderr and exit code 2. A run
that does not complete keeps every whole step it recorded and says how it ended in summary.json
(``status``): Ctrl-C exits with 130, SIGTERM with 143, an error mid-run (SUMO dying or not
answering within ``--sumo-timeout`` included) with one line on stderr and exit code 1.
"""

from __future__ import annotations

import argparse
import json
import math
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
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.add_argument("--no-plots", action="store_true", help="do not write the figures")
    r.add_argument(
        "--format",
        choices=("csv", "parquet"),
        default="csv",
        help="records as trajectories.csv / obstacles.csv (default) or .parquet",
    )
    r.add_argument(
        "--gui", action="store_true", help="SUMO scenarios: run in sumo-gui (through traci)"
    )
    r.add_argument(
        "--sumo-timeout",
        type=float,
        default=None,
        metavar="S",
        help="SUMO scenarios: fail the run when SUMO does not answer in S s "
        "(default: sumo.timeout_s, 60)",
    )

    pl = sub.add_parser("plot", help="write a run's figures (PNG)")
    pl.add_argument("run_dir", help="run folder (or its trajectories.csv)")
    pl.add_argument("--out", default=None, help="output folder (default: the run folder)")

    an = sub.add_parser("animate", help="write a run's animation (GIF; MP4 where ffmpeg is)")
    an.add_argument("run_dir", help="run folder (or its trajectories.csv)")
    an.add_argument("--out", default=None, help="GIF file (default RUN_DIR/animation.gif)")
    an.add_argument("--fps", type=float, default=10.0, help="frames per second (default 10)")
    an.add_argument("--speed", type=float, default=1.0, help="simulated s per s (default 1)")
    an.add_argument("--max-frames", type=int, default=300, help="at most this many frames")
    an.add_argument(
        "--follow",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="the view travels with the agents (default: when the formation travels)",
    )
    an.add_argument("--quiet", action="store_true", help="no progress bar")

    rp = sub.add_parser("report", help="write a run's report (one self-contained HTML page)")
    rp.add_argument("run_dir", help="run folder (or its trajectories.csv)")
    rp.add_argument("--out", default=None, help="HTML file (default RUN_DIR/report.html)")

    cp = sub.add_parser("compare", help="several runs side by side: metrics and curves")
    cp.add_argument("run_dirs", nargs="+", metavar="RUN_DIR", help="run folders (two or more)")
    cp.add_argument("--out", default="compare", help="output folder (default ./compare)")

    sw = sub.add_parser("sweep", help="run a sweep file's runs; or --summary DIR")
    sw.add_argument("sweep_file", nargs="?", help="sweep file (TOML)")
    sw.add_argument("--out", default=None, help="sweep folder (default runs/sweeps/<name>)")
    sw.add_argument("--summary", metavar="DIR", default=None, help="print a sweep's aggregate")
    sw.add_argument(
        "--workers", type=int, default=None, help="local worker processes (default: the cores)"
    )
    sw.add_argument("--scheduler", default=None, help="a Dask scheduler's address (tcp://...)")
    sw.add_argument("--timeout", type=float, default=None, help="per-run timeout, s")
    sw.add_argument("--retry-failed", action="store_true", help="run failed runs again")
    sw.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def _fail(message: str) -> int:
    print(f"rect-platoon: {message}", file=sys.stderr)
    return 2


def _analyse(args) -> int:
    """plot / animate / report / compare: read run folders, write figures and pages.

    A run folder read in part (a cut-off last line or step) is one warning line on stderr.
    """
    import warnings

    from .analysis.runs import DamagedRunWarning

    with warnings.catch_warnings():
        warnings.simplefilter("always", DamagedRunWarning)
        shown = warnings.showwarning

        def show(message, category, *rest, **kw):
            if issubclass(category, DamagedRunWarning):
                print(f"rect-platoon: warning: {message}", file=sys.stderr)
            else:
                shown(message, category, *rest, **kw)

        warnings.showwarning = show
        return _analyse_runs(args)


def _analyse_runs(args) -> int:
    from .analysis.runs import RunFolderError, load_run

    try:
        if args.command == "compare":
            if len(args.run_dirs) < 2:
                return _fail("compare: expected two or more run folders")
            from .analysis.compare import write_compare

            table, paths = write_compare([load_run(d) for d in args.run_dirs], args.out)
            print(table.to_string())
        elif args.command == "plot":
            from .analysis.plots import write_figures

            paths = write_figures(load_run(args.run_dir), args.out)
        elif args.command == "animate":
            for name, value in (("--fps", args.fps), ("--speed", args.speed)):
                if not value > 0:
                    return _fail(f"{name}: expected a positive number, got {value}")
            if args.max_frames < 1:
                return _fail(f"--max-frames: expected a positive integer, got {args.max_frames}")
            from .analysis.animate import animate

            paths = animate(
                load_run(args.run_dir),
                args.out,
                fps=args.fps,
                speed=args.speed,
                max_frames=args.max_frames,
                follow=args.follow,
                quiet=args.quiet,
            )
        else:
            from .analysis.report import write_report

            paths = [write_report(load_run(args.run_dir), args.out)]
    except RunFolderError as e:
        return _fail(str(e))
    except OSError as e:
        return _fail(f"{e.filename or args.out}: cannot write: {e.strerror}")
    print("wrote " + ", ".join(str(p) for p in paths))
    return 0


def _sweep(args) -> int:
    """sweep SWEEP.toml [--out DIR] ... runs a sweep; sweep --summary DIR prints its aggregate."""
    import os

    from .sweep import SweepError, format_summary, load_sweep, run_sweep

    if args.summary is not None:
        try:
            print(format_summary(args.summary))
        except (OSError, ValueError, KeyError) as e:
            return _fail(f"{args.summary}: not a sweep folder with a results table ({e})")
        return 0
    if args.sweep_file is None:
        return _fail("sweep: expected a sweep file (or --summary DIR)")
    workers = args.workers if args.workers is not None else os.cpu_count() or 1
    if workers < 1:
        return _fail(f"--workers: expected a positive integer, got {workers}")
    if args.timeout is not None and not args.timeout > 0:
        return _fail(f"--timeout: expected a positive number of seconds, got {args.timeout}")
    try:
        sweep = load_sweep(args.sweep_file)
    except SweepError as e:
        return _fail(str(e))
    out = Path(args.out) if args.out else Path("runs") / "sweeps" / sweep.name
    try:
        result = run_sweep(
            sweep,
            out,
            workers=workers,
            scheduler=args.scheduler,
            timeout_s=args.timeout,
            retry_failed=args.retry_failed,
            quiet=args.quiet,
        )
    except SweepError as e:
        return _fail(str(e))
    except KeyboardInterrupt:
        print(f"rect-platoon: interrupted; finished runs are in {out}", file=sys.stderr)
        return 130
    except OSError as e:
        return _fail(f"{e.filename or out}: {e.strerror}")
    t = result.table
    print(
        f"{len(t)} runs ({result.ran} run now, {result.skipped} already complete), "
        f"{int((t.status != 'ok').sum())} failed; wrote {out}/results.csv, results.parquet"
    )
    return 0


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    if args.command == "sweep":
        return _sweep(args)
    if args.command != "run":
        return _analyse(args)
    try:
        scenario = load(args.scenario)
        if args.sumo_timeout is not None and not (
            math.isfinite(args.sumo_timeout) and args.sumo_timeout > 0
        ):
            raise ScenarioError(
                f"--sumo-timeout: got {args.sumo_timeout}, expected a positive finite number "
                "of seconds"
            )
        if (args.seed, args.duration, args.step) != (None, None, None):
            scenario = scenario.with_overrides(args.seed, args.duration, args.step)
    except ScenarioError as e:
        print(f"rect-platoon: {e}", file=sys.stderr)
        return 2
    out = Path(args.out) if args.out else Path("runs") / scenario.name
    from .outcome import RunFailed
    from .progress import Terminated
    from .runner import run
    from .sumo_bridge import SumoError  # libsumo itself is imported only when SUMO starts

    if scenario.sumo is not None and args.gui:
        scenario.sumo["api"] = "traci-gui"
    if scenario.sumo is not None and args.sumo_timeout is not None:
        scenario.sumo["timeout_s"] = args.sumo_timeout
    try:
        result = run(scenario, out, quiet=args.quiet, record_format=args.format)
    except SumoError as e:
        print(f"rect-platoon: {scenario.path}: {e}", file=sys.stderr)
        return 2
    except RunFailed as e:
        print(f"rect-platoon: {scenario.path}: {e}; the whole steps are in {out}", file=sys.stderr)
        return 1
    except Terminated:
        print(f"rect-platoon: terminated; what was recorded is in {out}", file=sys.stderr)
        return 143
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
    ext = args.format
    print(f"wrote {out}/trajectories.{ext}, obstacles.{ext}, summary.json")
    if not args.no_plots:
        from .analysis.plots import write_figures

        try:
            paths = write_figures(result)
        except OSError as e:
            return _fail(f"{out}: cannot write the figures: {e.strerror}")
        print(f"wrote {out}/" + ", ".join(p.name for p in paths))
    return 0


if __name__ == "__main__":
    sys.exit(main())
