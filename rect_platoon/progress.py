"""A one-line progress bar on stderr for long jobs (a run, an animation).

It draws only when the stream is a terminal and ``quiet`` is off, so logs, pipes and CI get
nothing; redrawing happens at most once per percent.
"""

from __future__ import annotations

import signal
import sys
import threading
from contextlib import contextmanager

BAR_WIDTH = 30


class Progress:
    """``show(done)`` redraws ``label [#####.....]  45 %  done / total unit``; ``done()`` ends."""

    def __init__(
        self, total: float, quiet: bool = False, label: str = "", unit: str = "s", stream=None
    ):
        self.total = float(total)
        self.label = label
        self.unit = unit
        self.stream = sys.stderr if stream is None else stream
        self.on = not quiet and self.stream.isatty()
        self.last = -1
        self.note = ""

    def show(self, value: float, note: str = "") -> None:
        """Redraw at ``value``; ``note`` (a sweep's failures and least gap) follows the count
        and forces a redraw when it changes."""
        if not self.on:
            return
        frac = min(max(value / self.total, 0.0), 1.0) if self.total > 0 else 1.0
        pct = int(100 * frac)
        if pct == self.last and note == self.note:
            return
        self.last, self.note = pct, note
        filled = int(BAR_WIDTH * frac)
        bar = "#" * filled + "." * (BAR_WIDTH - filled)
        head = f"{self.label} " if self.label else ""
        count = (
            f"{value:.0f} / {self.total:.0f}"
            if self.unit == "runs"
            else f"{value:.2f} / {self.total:.2f}"
        )
        tail = f"  {note}\x1b[K" if note else ""  # erase what a longer note left
        self.stream.write(f"\r{head}[{bar}] {pct:3d} %  {count} {self.unit}{tail}")
        self.stream.flush()

    def done(self) -> None:
        if self.on and self.last >= 0:
            self.stream.write("\n")
            self.stream.flush()


class StopRequest:
    """Set by the first Ctrl-C inside :func:`stop_at_step_end`."""

    requested = False


@contextmanager
def stop_at_step_end():
    """Ctrl-C during a long run stops it between two steps, not inside one.

    The first SIGINT only sets ``requested``; the run checks it after each whole step and stops
    there (raising KeyboardInterrupt itself), so what it recorded ends on a whole step. A
    KeyboardInterrupt raised asynchronously can also land where Python swallows it (a
    finaliser: "Exception ignored in"), and the run would then go on to the end. A second
    Ctrl-C interrupts at once. Installed only in the main thread and only over Python's default
    handler: a caller's own SIGINT handling is left alone.
    """
    stop = StopRequest()
    if (
        threading.current_thread() is not threading.main_thread()
        or signal.getsignal(signal.SIGINT) is not signal.default_int_handler
    ):
        yield stop
        return

    def handler(signum, frame):
        if stop.requested:
            raise KeyboardInterrupt
        stop.requested = True

    signal.signal(signal.SIGINT, handler)
    try:
        yield stop
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler)
