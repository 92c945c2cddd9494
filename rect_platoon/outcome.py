"""How a run ended, as summary.json records it and the command line reports it.

``status`` is one of :data:`STATUSES`; ``error`` is the one-line reason of a ``failed`` run
and null otherwise; the older ``interrupted`` key stays, true for ``interrupted`` (SIGINT) and
``terminated`` (SIGTERM). A run whose process ends before it writes its summary (killed with
SIGKILL, crashed, or ended by the libsumo watchdog) leaves the summary written when its loop
began: ``failed``, with :data:`UNFINISHED` as the error.
"""

from __future__ import annotations

from .progress import Terminated

COMPLETED, INTERRUPTED, TERMINATED, FAILED = "completed", "interrupted", "terminated", "failed"
STATUSES = (COMPLETED, INTERRUPTED, TERMINATED, FAILED)
UNFINISHED = (
    "the run did not finish: its process ended before it wrote this summary "
    "(killed, crashed, or ended by the SUMO watchdog)"
)
# what a run that did not complete cannot know: it reads null, never a value like success
UNKNOWN_UNLESS_COMPLETED = ("formation_time_s",)


class RunFailed(RuntimeError):
    """A run stopped by an error mid-run. Its whole steps are kept in ``out_dir`` and its
    summary.json says ``"status": "failed"``; the message is the one-line reason."""

    def __init__(self, reason: str, out_dir, summary: dict):
        super().__init__(reason)
        self.out_dir = out_dir
        self.summary = summary


def one_line(e: BaseException) -> str:
    """``Type: first line of the message`` (the type alone when there is no message)."""
    lines = [ln.strip() for ln in str(e).splitlines() if ln.strip()]
    return f"{type(e).__name__}: {lines[0]}" if lines else type(e).__name__


def status_of(e: BaseException | None) -> str:
    """The status an exception that ended a run gives it (None: completed)."""
    if e is None:
        return COMPLETED
    if isinstance(e, Terminated):
        return TERMINATED
    if isinstance(e, KeyboardInterrupt):
        return INTERRUPTED
    return FAILED


def ending(status: str, error: str | None = None) -> dict:
    """The summary keys that say how the run ended."""
    if status not in STATUSES:
        raise ValueError(f"status: expected one of {', '.join(STATUSES)}, got {status!r}")
    return {
        "status": status,
        "error": error if status == FAILED else None,
        "interrupted": status in (INTERRUPTED, TERMINATED),
    }


def finish(summary: dict, status: str, error: str | None = None) -> dict:
    """``summary`` with its ending, and null for what a run that did not complete cannot know."""
    out = {**summary, **ending(status, error)}
    if status != COMPLETED:
        for key in UNKNOWN_UNLESS_COMPLETED:
            if key in out:
                out[key] = None
    return out


# what a summary written before the run's loop can already know
IDENTITY = (
    "scenario",
    "scenario_file",
    "net_file",
    "backend",
    "seed",
    "n_agents",
    "step_s",
    "duration_s",
)


def unfinished(summary: dict) -> dict:
    """The summary to leave before a run's loop: who the run is, ``failed`` with
    :data:`UNFINISHED`, and nothing it cannot know yet (the CSVs hold what was recorded)."""
    return finish({k: summary[k] for k in IDENTITY if k in summary}, FAILED, UNFINISHED)


def reraise(status: str, error: str | None, out_dir, summary: dict) -> None:
    """After the summary is written: raise again what ended the run (nothing if it completed)."""
    if status == TERMINATED:
        raise Terminated
    if status == INTERRUPTED:
        raise KeyboardInterrupt
    if status == FAILED:
        raise RunFailed(error or "failed", out_dir, summary)
