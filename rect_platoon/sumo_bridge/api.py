"""SUMO itself: the only module that imports libsumo or traci.

Starting SUMO (:func:`start`, its preflight and its one-line errors), telling what an
exception mid-run says about SUMO (:func:`sumo_failure`, :func:`sumo_errors`), letting go of a
SUMO that died (:func:`abandon`), the libsumo watchdog (:class:`StepWatchdog`), and the few
names of the TraCI API the rest of the package needs (:class:`StepListener`, the exception
classes, the subscription variables). Every other module of the package takes a connection
(the ``libsumo`` or ``traci`` module, or a traci connection) and calls its methods.
"""

from __future__ import annotations

import contextlib
import shutil
import subprocess
import sys
from pathlib import Path

# SUMO's plug-in convention (libsumo shares the class), re-exported for the plug-in
from traci.step import StepListener as StepListener

VAR_POSITION, VAR_ANGLE = 0x42, 0x43  # TraCI's VAR_POSITION, VAR_ANGLE (the same in libsumo)
# TraCI's VAR_SPEED, VAR_VEHICLE (a person's) and the persons' context domain
VAR_SPEED, VAR_VEHICLE, CMD_GET_PERSON_VARIABLE = 0x40, 0xC3, 0xAE


class SumoError(RuntimeError):
    """SUMO cannot be started or used as asked; the message is one line for the user."""


# ----- starting SUMO ---------------------------------------------------------------------------
def sumo_binary(gui: bool = False) -> str:
    """The path of ``sumo`` (or ``sumo-gui``): the eclipse-sumo wheel's binary, else on PATH.

    The wheel's binary comes first: the ``sumo`` the wheel puts on PATH is a Python script
    that runs it as a child, so traci's process would be that script, not SUMO (killing or
    stopping it, or asking whether it exited, would miss SUMO itself).
    """
    name = "sumo-gui" if gui else "sumo"
    try:
        import sumo  # the eclipse-sumo wheel

        path = f"{sumo.SUMO_HOME}/bin/{name}"
        if shutil.which(path):
            return path
    except ImportError:
        pass
    found = shutil.which(name)
    if found:
        return found
    raise SumoError(f"{name}: SUMO binary not found (pip install eclipse-sumo)")


TRACI_LABEL = "rect_platoon"  # the traci connection's label when the caller names none


def start(args, api: str = "libsumo", label: str | None = None, timeout_s: float | None = None):
    """Start SUMO with command-line ``args`` (without the binary); returns the connection.

    ``api`` is "libsumo" (in-process, one simulation per process) or "traci" (a socket; the
    only way to drive sumo-gui). A failure (bad network, bad option, no display for sumo-gui)
    is a :class:`SumoError` carrying SUMO's own reason on one line. ``timeout_s`` (traci
    only) is how long a call may wait for SUMO's answer once connected: a SUMO that stops
    answering (stopped, deadlocked) then raises traci's FatalTraCIError instead of blocking
    for ever. libsumo runs in this process and has no such timeout (see :class:`StepWatchdog`).

    libsumo opens no socket. With traci, ``traci.start`` adds ``--remote-port`` (a free port)
    and connects at once; SUMO 1.28's TraCI server listens on all interfaces (it has no option
    to bind to loopback only) until its clients have connected. ``--num-clients 1`` makes
    that the first client: once we are connected SUMO stops listening, and if anyone else
    took the place first our connection fails instead. The server options are therefore ours:
    ``args`` that set them (a ``--remote-port`` would also make libsumo wait for a client
    forever) are refused.
    """
    if api not in ("libsumo", "traci", "traci-gui"):
        raise SumoError(f"api: expected 'libsumo', 'traci' or 'traci-gui', got {api!r}")
    for a in args:
        if a.split("=", 1)[0] in _SERVER_OPTIONS:
            raise SumoError(
                f"sumo.sumo_args: {a}: expected no TraCI server option "
                "(rect-platoon starts SUMO and connects to it itself)"
            )
    if api == "traci-gui" and _no_display():
        # sumo-gui would exit at once and traci retry it for a minute, printing every failure
        raise SumoError(
            "sumo.api: sumo-gui (api 'traci-gui' or --gui) needs a display, and DISPLAY is "
            "not set; run headless with api 'libsumo' or 'traci'"
        )
    binary = sumo_binary(gui=api == "traci-gui")
    _preflight(sumo_binary(), args)
    if api == "libsumo":
        import libsumo as conn
    else:
        import traci as conn
    try:
        if api == "libsumo":
            conn.start([binary, *args])
        else:
            conn.start([binary, *args, "--num-clients", "1"], label=label or TRACI_LABEL)
            if timeout_s is not None:
                # traci has no option for it; its socket is the connection's own attribute
                conn.getConnection(label or TRACI_LABEL)._socket.settimeout(timeout_s)
            if label:
                conn = conn.getConnection(label)
    except Exception as e:  # SUMO reports a bad network or option as a generic error
        message = str(e).strip().splitlines()
        raise SumoError(message[0] if message else f"SUMO did not start: {type(e).__name__}")
    return conn


def _traci_connection(conn):
    """The traci Connection object behind ``conn`` (the module or a connection); None for
    libsumo or a connection traci no longer knows."""
    traci = sys.modules.get("traci")
    if traci is None or conn is sys.modules.get("libsumo"):
        return None
    if conn is traci:
        try:
            return traci.getConnection(TRACI_LABEL)
        except traci.TraCIException:
            return None
    return conn if hasattr(conn, "_process") else None


def sumo_failure(conn, e: BaseException, timeout_s: float | None) -> tuple[str, bool] | None:
    """What an exception mid-run says about SUMO: a one-line reason (its process exited, and
    how; it did not answer within ``timeout_s``; or SUMO's own message) and whether SUMO is
    gone (nothing more may be asked of it). None when the exception is not SUMO's."""
    fatal = tuple(
        f for m in ("traci", "libsumo") if (f := getattr(sys.modules.get(m), "FatalTraCIError", 0))
    )
    known = tuple(
        k for m in ("traci", "libsumo") if (k := getattr(sys.modules.get(m), "TraCIException", 0))
    )
    c = _traci_connection(conn)
    proc = getattr(c, "_process", None)
    lines = str(e).strip().splitlines()
    message = lines[0] if lines else type(e).__name__
    if isinstance(e, fatal) or (c is not None and isinstance(e, OSError)):
        code = None
        if proc is not None:
            # traci says "Connection closed by SUMO." for a dead SUMO and a silent one alike;
            # a killed process may not have been reaped yet when its socket closes: give it
            # a moment (a stopped one never exits by itself)
            try:
                code = proc.wait(timeout=1.0)
            except subprocess.TimeoutExpired:
                code = None
        if code is not None:
            how = f"killed by signal {-code}" if code < 0 else f"exit code {code}"
            return f"SUMO exited mid-run ({how})", True
        if proc is not None and timeout_s is not None:
            return f"SUMO did not answer within {timeout_s:g} s (--sumo-timeout)", True
        return f"SUMO failed: {message}", True
    if isinstance(e, known):
        return f"SUMO: {message}", False
    return None


def abandon(conn) -> None:
    """Let go of a SUMO that died or stopped answering without asking it anything more.

    traci: close the socket, kill SUMO's process (SIGKILL ends a stopped process too) and
    reap it, and forget the connection so that a new one can start. libsumo: its own close,
    whose errors are ignored (nothing else can be done in-process).
    """
    c = _traci_connection(conn)
    if c is None:
        try:
            conn.close()
        except Exception:  # noqa: BLE001 - SUMO is gone; there is nothing left to close
            pass
        return
    sock = getattr(c, "_socket", None)
    if sock is not None:
        sock.close()
        c._socket = None
    proc = getattr(c, "_process", None)
    if proc is not None:
        if proc.poll() is None:
            proc.kill()
        proc.wait(timeout=30)
    try:
        c.close(wait=False)  # without a socket it only unregisters the connection
    except Exception:  # noqa: BLE001 - already forgotten
        pass


class StepWatchdog:
    """Ends this process when a libsumo call does not return within ``timeout_s``.

    libsumo runs SUMO in this process and holds the GIL inside each call (its SWIG wrapper
    never releases it), so no Python thread, signal handler or KeyboardInterrupt can run
    while a call hangs. The only sound escape is the one that needs no GIL:
    :func:`faulthandler.dump_traceback_later`, whose C thread writes the Python tracebacks
    to ``report_path`` and ends the process with exit code 1. It cannot write a summary or
    a line on stderr; the runner writes a ``failed`` summary before its loop for that case
    (see :mod:`rect_platoon.outcome`), and the CSVs keep every whole step (flushed each step).
    ``beat()`` after each whole step re-arms it (about 50 us, so only every ``timeout_s / 4``
    s): a stuck call is therefore ended after between ``timeout_s`` and ``1.25 timeout_s``.
    The faulthandler timer is process-wide: :meth:`stop` cancels it.
    """

    def __init__(self, timeout_s: float, report_path):
        import faulthandler
        import time

        self._fh, self._clock = faulthandler, time.monotonic
        self.timeout_s = float(timeout_s)
        self._file = open(report_path, "w")
        self._armed_at = None
        self.beat()

    def beat(self, force: bool = False) -> None:
        now = self._clock()
        if force or self._armed_at is None or now - self._armed_at >= self.timeout_s / 4:
            self._fh.dump_traceback_later(1.25 * self.timeout_s, exit=True, file=self._file)
            self._armed_at = now

    def stop(self) -> None:
        self._fh.cancel_dump_traceback_later()
        self._file.close()
        if Path(self._file.name).stat().st_size == 0:
            Path(self._file.name).unlink()


_SERVER_OPTIONS = ("--remote-port", "--num-clients")


def _no_display() -> bool:
    import os

    if not sys.platform.startswith("linux"):
        return False  # macOS and Windows need no X display
    return not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


_INPUT_OPTIONS = ("-n", "--net-file", "-r", "--route-files", "-a", "--additional-files", "-c")
# options the preflight leaves out (it sets its own end, writes no FCD, prints no step log),
# with how many values follow each
_PREFLIGHT_DROPS = {
    "-b": 1,
    "--begin": 1,
    "-e": 1,
    "--end": 1,
    "--fcd-output": 1,
    "--no-step-log": 0,
    "--no-warnings": 0,
    "-W": 0,
}
PREFLIGHT_TIMEOUT_S = 300.0


def _preflight(binary, args) -> None:
    """Load the inputs and options once in a separate sumo process and report its error.

    libsumo runs in this process, and a network SUMO cannot parse crashes it (measured with
    1.28: a truncated .net.xml segfaults sumo and libsumo alike), and SUMO prints a bad
    option's reason itself, on several lines; so everything is tried first where a crash costs
    nothing and SUMO's words can be read.
    """
    import subprocess

    if not any(a in _INPUT_OPTIONS for a in args[:-1]):
        return
    kept, skip = [], 0
    for a in args:
        option, eq, _ = a.partition("=")
        if skip:
            skip -= 1
        elif option in _PREFLIGHT_DROPS:
            skip = 0 if eq else _PREFLIGHT_DROPS[option]
        else:
            kept.append(a)
    try:
        res = subprocess.run(
            # begin 0 too: a configuration file (-c) may begin later than the end of 0
            [binary, *kept, "--begin", "0", "--end", "0", "--no-step-log", "--no-warnings"],
            capture_output=True,
            text=True,
            timeout=PREFLIGHT_TIMEOUT_S,
        )
    except subprocess.TimeoutExpired:
        raise SumoError(
            f"SUMO did not load its inputs in {PREFLIGHT_TIMEOUT_S:g} s (an option that makes "
            "it wait for a TraCI client, such as --remote-port?)"
        ) from None
    if res.returncode == 0:
        return
    message = _first_error(res.stderr + res.stdout)
    if message:
        raise SumoError(message)
    net = next((args[k + 1] for k, a in enumerate(args[:-1]) if a in ("-n", "--net-file")), "")
    raise SumoError(
        f"SUMO cannot load its inputs (it crashed with exit code {res.returncode}); "
        f"is {net or 'the network'} a valid .net.xml?"
    )


def _first_error(text: str) -> str | None:
    """SUMO's first error with the indented lines that continue it, as one line."""
    lines = text.splitlines()
    for k, line in enumerate(lines):
        if line.startswith("Error: "):
            parts = [line.removeprefix("Error: ").strip()]
            for more in lines[k + 1 :]:
                if not more.startswith(" "):
                    break
                parts.append(more.strip())
            return " ".join(parts)
    return None


@contextlib.contextmanager
def sumo_errors(field: str):
    """SUMO's own exceptions raised inside the block become one :class:`SumoError`,
    ``field: SUMO's message`` (its first line)."""
    try:
        yield
    except SumoError:
        raise
    except sumo_exceptions(fatal=True) as e:
        lines = str(e).strip().splitlines()
        raise SumoError(f"{field}: {lines[0] if lines else type(e).__name__}") from None


def sumo_exceptions(fatal: bool = False):
    """The exception classes a vehicle that left the simulation raises, for both APIs (and
    with ``fatal`` those of a simulation that cannot go on)."""
    out = []
    names = ("TraCIException", "FatalTraCIError") if fatal else ("TraCIException",)
    for name in ("libsumo", "traci"):
        mod = sys.modules.get(name)
        out += [getattr(mod, cls) for cls in names if hasattr(mod, cls)]
    return tuple(out) or (RuntimeError,)


def direct(function):
    """The compiled libsumo function behind ``function``, when that is one of libsumo's
    generated pass-through wrappers (``def getPosition(vehID, includeZ=False): return
    _libsumo.vehicle_getPosition(vehID, includeZ)``): the same call without the wrapper, which
    costs 0.1-0.3 us of a 0.3-1.8 us call (measured with libsumo 1.28; the bridge makes three
    such calls a vehicle a step). Anything else is returned as it is: traci's methods, and a
    wrapper the user put in libsumo's place (one that counts calls, say), so what the user
    sees called is what is called. Use it with positional arguments only.
    """
    code = getattr(function, "__code__", None)
    lib = sys.modules.get("libsumo.libsumo")
    if code is None or lib is None or code.co_filename != getattr(lib, "__file__", None):
        return function
    names = code.co_names
    if len(names) != 2 or names[0] != "_libsumo":
        return function
    return getattr(lib._libsumo, names[1], function)


def is_libsumo(conn) -> bool:
    """Whether ``conn`` is libsumo (in this process) rather than traci (a socket)."""
    return getattr(conn, "__name__", "") == "libsumo"
