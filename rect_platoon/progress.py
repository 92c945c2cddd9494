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


class Terminated(KeyboardInterrupt):
    """SIGTERM (a job scheduler, ``timeout``, ``kill``) stopped the run: it ends like Ctrl-C,
    after a whole step, and the command line exits with 143 (128 + SIGTERM)."""


class StopRequest:
    """Set by the first Ctrl-C or SIGTERM inside :func:`stop_at_step_end`.

    ``requested`` is what the run checks after each step; :meth:`raise_stop` raises
    KeyboardInterrupt for a Ctrl-C and :class:`Terminated` for a SIGTERM.
    """

    requested = False
    signal: int | None = None

    def raise_stop(self):
        if self.signal == signal.SIGTERM:
            raise Terminated
        raise KeyboardInterrupt


@contextmanager
def stop_at_step_end():
    """Ctrl-C or SIGTERM during a long run stops it between two steps, not inside one.

    The first SIGINT (or SIGTERM) only sets ``requested``; the run checks it after each whole
    step and stops there (``stop.raise_stop()``), so what it recorded ends on a whole step. A
    KeyboardInterrupt raised asynchronously can also land where Python swallows it (a
    finaliser: "Exception ignored in"), and the run would then go on to the end. A second
    signal interrupts at once. Installed only in the main thread and only over Python's
    default handlers (SIGINT: ``default_int_handler``, SIGTERM: ``SIG_DFL``): a caller's own
    handling is left alone.
    """
    stop = StopRequest()
    if threading.current_thread() is not threading.main_thread():
        yield stop
        return
    defaults = {signal.SIGINT: signal.default_int_handler, signal.SIGTERM: signal.SIG_DFL}
    ours = [s for s, h in defaults.items() if signal.getsignal(s) is h]

    def handler(signum, frame):
        if stop.requested:
            raise Terminated if signum == signal.SIGTERM else KeyboardInterrupt
        stop.requested, stop.signal = True, signum

    for s in ours:
        signal.signal(s, handler)
    try:
        yield stop
    finally:
        for s in ours:
            signal.signal(s, defaults[s])
