"""Running a sweep: every run a task in its own process, on local workers or a Dask cluster.

Each task (:func:`run_one`) starts ``python -m rect_platoon.sweep.worker RUN_DIR`` and waits
for it at most the per-run timeout, then kills it. Choice: a process per run rather than a
``ProcessPoolExecutor(max_tasks_per_child=1)``: a hung run in a pool cannot be killed without
breaking the pool, a segfaulting libsumo takes only its own process down, and Dask's worker
processes are daemons, which may not start ``multiprocessing`` children but may start
subprocesses. Locally, ``workers`` threads each wait on one such process; on Dask
(``scheduler`` an address, ``distributed.Client``), each run is one Dask task doing the same,
so both give the same rows. With Dask the sweep folder must be on a file system every worker
sees (the rows come back to the client either way).

Resuming: a run whose folder is complete (:func:`rect_platoon.sweep.table.read_row`) is not
run again; a killed sweep loses at most the runs in flight.
"""

from __future__ import annotations

import json
import shutil
import signal
import subprocess
import sys
import threading
import time
from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from ..paths import is_inside, is_plain_name
from ..progress import Progress
from .spec import Sweep, SweepError
from .table import ResultsTable, read_row
from .task import ROW, RUN, failed_row, write_json

DASK_CONNECT_TIMEOUT_S = 20
_live: set[subprocess.Popen] = set()
_live_lock = threading.Lock()
_stopping = threading.Event()


def run_one(run: dict, run_dir: str, timeout_s: float) -> dict | None:
    """Run one run in its own process; return its row (also in RUN_DIR/row.json).

    A run that exceeds ``timeout_s`` is killed and recorded as ``timeout``; one whose process
    dies without a row (a crash) as ``crashed`` with its exit code and last log line. Returns
    None if the sweep is being stopped (the run is then redone on resume).
    """
    d = Path(run_dir)
    if not is_inside(d.parent, d):  # a link out, "..", "/": not a run's own folder to delete
        raise SweepError(f"{d}: not a folder inside {d.parent}; nothing deleted")
    if d.exists():
        shutil.rmtree(d)  # a half-written folder of a run killed in flight
    d.mkdir(parents=True)
    write_json(d / RUN, run)
    t0 = time.perf_counter()
    status = None
    with open(d / "task.log", "w") as log:
        with _live_lock:  # a sweep being stopped starts nothing more
            if _stopping.is_set():
                return None
            p = subprocess.Popen(
                [sys.executable, "-m", "rect_platoon.sweep.worker", str(d)],
                stdout=log,
                stderr=subprocess.STDOUT,
                stdin=subprocess.DEVNULL,
            )
            _live.add(p)
        try:
            rc = p.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()
            rc, status = None, "timeout"
        finally:
            with _live_lock:
                _live.discard(p)
    if _stopping.is_set() or rc in (130, -signal.SIGINT):
        return None  # interrupted (Ctrl-C reaches the runs too): redone on resume
    row = None if status else _read_json(d / ROW)
    if row is None:
        if status == "timeout":
            row = failed_row(run, "timeout", f"still running after {timeout_s:g} s; killed")
        else:
            row = failed_row(run, "crashed", f"exit code {rc}: {_last_line(d / 'task.log')}")
    row["task_wall_time_s"] = time.perf_counter() - t0
    write_json(d / ROW, row)
    return row


def _read_json(path: Path):
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def _last_line(path: Path) -> str:
    try:
        lines = [x for x in path.read_text(errors="replace").splitlines() if x.strip()]
    except OSError:
        return ""
    return lines[-1][:300] if lines else "no output"


def _kill_live() -> None:
    with _live_lock:
        for p in list(_live):
            p.kill()


@dataclass(frozen=True)
class SweepResult:
    out_dir: Path
    table: pd.DataFrame
    ran: int  # runs executed now
    skipped: int  # runs found complete and not run again


class _Bar:
    """The progress bar: runs done of total, failures, the running least gap."""

    def __init__(self, total: int, name: str, quiet: bool, stream=None):
        self.p = Progress(total, quiet, label=f"sweep {name}", unit="runs", stream=stream)
        self.done = self.failed = 0
        self.gap = float("inf")

    def add(self, row: dict) -> None:
        self.done += 1
        self.failed += row.get("status") != "ok"
        for key in ("shapely_agent_gap_m", "shapely_obstacle_gap_m"):
            v = row.get(key)
            if v is not None:
                self.gap = min(self.gap, float(v))
        gap = f"{self.gap:.3f} m" if self.gap < float("inf") else "-"
        self.p.show(self.done, note=f"failed {self.failed}  min gap {gap}")


def run_sweep(
    sweep: Sweep,
    out_dir,
    workers: int = 2,
    scheduler: str | None = None,
    timeout_s: float | None = None,
    retry_failed: bool = False,
    quiet: bool = False,
    stream=None,
) -> SweepResult:
    """Run every run of ``sweep`` not yet complete in ``out_dir``; write the results table.

    ``workers`` local processes at a time, or Dask tasks on the cluster at ``scheduler``;
    ``timeout_s`` overrides the sweep file's per-run timeout; ``retry_failed`` runs failed
    runs again. Returns the table and how many runs were run now and found complete."""
    out_dir = Path(out_dir)
    runs_dir = out_dir.resolve() / "runs"  # a worker's own working folder may differ
    _check_inside(out_dir, runs_dir, sweep.runs)
    runs_dir.mkdir(parents=True, exist_ok=True)
    timeout = sweep.timeout_s if timeout_s is None else timeout_s
    table = ResultsTable(out_dir)
    bar = _Bar(len(sweep.runs), sweep.name, quiet, stream)
    pending = []
    for r in sweep.runs:
        row = read_row(runs_dir / r.run_id)
        if row is not None and not (retry_failed and row.get("status") != "ok"):
            table.add(row)
            bar.add(row)
        else:
            pending.append(r)
    skipped = len(sweep.runs) - len(pending)
    tasks = [(r.to_dict(), str(runs_dir / r.run_id), timeout) for r in pending]
    ran = 0
    _stopping.clear()
    try:
        if scheduler is None:
            ran = _local(tasks, workers, table, bar)
        else:
            ran = _dask(tasks, scheduler, table, bar)
    except BaseException:
        _stopping.set()
        _kill_live()
        for r in sweep.runs:  # the folders are the truth: rows finished but not yet collected
            row = read_row(runs_dir / r.run_id)
            if row is not None:
                table.rows[row["run_id"]] = row
        table.write()
        bar.p.done()
        raise
    bar.p.done()
    return SweepResult(out_dir, table.write(), ran, skipped)


def _check_inside(out_dir: Path, runs_dir: Path, runs) -> None:
    """Before anything is written or deleted: every run folder lies inside the sweep folder
    (a run ID is a plain name; a symbolic link out of the sweep folder is refused)."""
    if not is_inside(out_dir, runs_dir):
        raise SweepError(f"{runs_dir}: leads out of the sweep folder {out_dir}")
    for r in runs:
        if not is_plain_name(r.run_id) or not is_inside(runs_dir, runs_dir / r.run_id):
            raise SweepError(f"{runs_dir / r.run_id}: run {r.run_id!r} leads out of {runs_dir}")


def _local(tasks, workers: int, table: ResultsTable, bar: _Bar) -> int:
    if workers < 1:
        raise ValueError(f"workers: expected at least 1, got {workers}")
    ran = 0
    ex = ThreadPoolExecutor(max_workers=workers)
    try:
        futures = {ex.submit(run_one, *t) for t in tasks}
        while futures:
            # a timeout keeps the main thread responsive to Ctrl-C
            done, futures = wait(futures, timeout=0.5, return_when=FIRST_COMPLETED)
            for f in done:
                row = f.result()
                if row is not None:
                    table.add(row)
                    bar.add(row)
                    ran += 1
    finally:
        ex.shutdown(wait=False, cancel_futures=True)
    return ran


def _dask(tasks, scheduler: str, table: ResultsTable, bar: _Bar) -> int:
    from distributed import Client, as_completed

    ran = 0
    try:
        client = Client(scheduler, timeout=DASK_CONNECT_TIMEOUT_S)
    except (OSError, TimeoutError, ValueError) as e:
        raise SweepError(f"--scheduler {scheduler}: cannot connect: {e}") from None
    with client:
        futures = [
            client.submit(run_one, *t, key=f"rect-platoon-run-{t[0]['run_id']}", pure=False)
            for t in tasks
        ]
        by_key = {f.key: t for f, t in zip(futures, tasks)}
        try:
            for f in as_completed(futures):
                try:
                    row = f.result()
                except Exception as e:  # noqa: BLE001 - a lost worker: recorded, sweep goes on
                    run, run_dir, _ = by_key[f.key]
                    row = failed_row(run, "crashed", f"dask: {type(e).__name__}: {e}")
                    write_json(Path(run_dir) / ROW, row)
                if row is not None:
                    table.add(row)
                    bar.add(row)
                    ran += 1
        finally:
            client.cancel(futures)
    return ran
