"""The bridge to SUMO: the only module that talks to libsumo or traci.

SUMO's pose of a vehicle is the centre of its FRONT BUMPER and a navigation angle in degrees
(0 = north, +y; clockwise; 90 = east, +x). The core's pose is the rectangle's CENTRE and a
heading in radians counter-clockwise from +x. The conversions live here and only here; their
names say the units. Persons are poses of the same kind (front, compass degrees).

:class:`Platoon` is the plug-in: a user creates it on their own, already started libsumo or
traci connection, says which vehicles it controls, and calls :meth:`Platoon.step` once after
every ``simulationStep``. The headless runner (:mod:`rect_platoon.cosim`) uses the same object.
"""

from __future__ import annotations

import contextlib
import math
import shutil
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import shapely

from traci.step import StepListener  # SUMO's plug-in convention; libsumo shares the class

from .core.controller import FormationController
from .core.formations import PathFormation, Subset
from .core.model import Agents, ControlParams, Obstacles
from .core.neighbours import obstacle_candidates
from .metrics import FormationClock, formation_errors
from .recording import Recorder

INVALID_M = -1073741824.0  # SUMO's INVALID_DOUBLE_VALUE, read for a vehicle not in the network
SCENARIO_POLYGON_PREFIX = "rect_platoon:"  # polygons the bridge adds for scenario obstacles
_POSITION, _ANGLE = 0x42, 0x43  # TraCI's VAR_POSITION, VAR_ANGLE (the same in libsumo)


class SumoError(RuntimeError):
    """SUMO cannot be started or used as asked; the message is one line for the user."""


# ----- conventions -----------------------------------------------------------------------------
def sumo_angle_deg_to_heading_rad(angle_deg):
    """SUMO navigation degrees (0 = +y, clockwise) -> radians counter-clockwise from +x, in
    (-pi, pi]."""
    h = np.pi / 2 - np.radians(angle_deg)
    return np.pi - np.mod(np.pi - h, 2 * np.pi)


def heading_rad_to_sumo_angle_deg(heading_rad):
    """Radians counter-clockwise from +x -> SUMO navigation degrees in [0, 360)."""
    return np.mod(90.0 - np.degrees(heading_rad), 360.0)


def front_to_centre(front_x_m, front_y_m, angle_deg, length_m):
    """SUMO's front-bumper pose -> (centre x_m, centre y_m, heading_rad)."""
    heading = sumo_angle_deg_to_heading_rad(angle_deg)
    return (
        front_x_m - length_m / 2 * np.cos(heading),
        front_y_m - length_m / 2 * np.sin(heading),
        heading,
    )


def centre_to_front(x_m, y_m, heading_rad, length_m):
    """(centre x_m, centre y_m, heading_rad) -> SUMO's (front x_m, front y_m, angle_deg)."""
    return (
        x_m + length_m / 2 * np.cos(heading_rad),
        y_m + length_m / 2 * np.sin(heading_rad),
        heading_rad_to_sumo_angle_deg(heading_rad),
    )


def read_poses(conn, vehicle_ids) -> np.ndarray:
    """Centre poses (n, 3) of SUMO vehicles: x_m, y_m, heading_rad."""
    out = np.empty((len(vehicle_ids), 3))
    for k, vid in enumerate(vehicle_ids):
        fx, fy = conn.vehicle.getPosition(vid)
        out[k] = front_to_centre(fx, fy, conn.vehicle.getAngle(vid), conn.vehicle.getLength(vid))
    return out


def read_sizes(conn, vehicle_ids) -> tuple[np.ndarray, np.ndarray]:
    """Each vehicle's own length_m and width_m."""
    length = np.array([conn.vehicle.getLength(v) for v in vehicle_ids], dtype=float)
    width = np.array([conn.vehicle.getWidth(v) for v in vehicle_ids], dtype=float)
    return length, width


def write_poses(conn, vehicle_ids, q, lengths, errors=None) -> list[str]:
    """Place each vehicle's rectangle at q (n, 3) with moveToXY, exactly (keepRoute=2).

    The angle is always passed explicitly: left to SUMO it takes the nearest lane's angle.
    The move shows after the next simulationStep. ``errors``: exception classes to catch per
    vehicle (one SUMO no longer has); the IDs that raised them are returned.
    """
    q = np.asarray(q, dtype=float).reshape(-1, 3)
    fx, fy, ang = centre_to_front(q[:, 0], q[:, 1], q[:, 2], np.asarray(lengths, dtype=float))
    move = conn.vehicle.moveToXY
    failed = []
    for vid, x, y, a in zip(vehicle_ids, fx.tolist(), fy.tolist(), ang.tolist()):
        try:
            move(vid, "", -1, x, y, angle=a, keepRoute=2)
        except errors or ():
            failed.append(vid)
    return failed


def rectangle_of_polygon(shape_xy) -> tuple[float, float, float, float, float] | None:
    """The least rotated rectangle covering a polygon: (x_m, y_m, heading_rad, length_m,
    width_m), heading along its longer side; None for a polygon with no area.

    A non-rectangular polygon becomes an obstacle a little larger than itself (never smaller):
    the controller's geometry is rectangles and circles.
    """
    poly = shapely.Polygon(shape_xy)
    if not poly.is_valid:
        poly = shapely.make_valid(poly)
    if poly.area <= 1e-9:
        return None
    ring = np.asarray(poly.minimum_rotated_rectangle.exterior.coords)[:4]
    e1, e2 = ring[1] - ring[0], ring[2] - ring[1]
    l1, l2 = float(np.hypot(*e1)), float(np.hypot(*e2))
    centre = ring.mean(axis=0)
    long_edge, length, width = (e1, l1, l2) if l1 >= l2 else (e2, l2, l1)
    heading = math.atan2(long_edge[1], long_edge[0])
    return (float(centre[0]), float(centre[1]), heading, length, width)


# ----- starting SUMO -----------------------------------------------------------------------------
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
            [binary, *kept, "--end", "0", "--no-step-log", "--no-warnings"],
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
    except _exceptions(fatal=True) as e:
        lines = str(e).strip().splitlines()
        raise SumoError(f"{field}: {lines[0] if lines else type(e).__name__}") from None


def _exceptions(fatal: bool = False):
    """The exception classes a vehicle that left the simulation raises, for both APIs (and
    with ``fatal`` those of a simulation that cannot go on)."""
    out = []
    names = ("TraCIException", "FatalTraCIError") if fatal else ("TraCIException",)
    for name in ("libsumo", "traci"):
        mod = sys.modules.get(name)
        out += [getattr(mod, cls) for cls in names if hasattr(mod, cls)]
    return tuple(out) or (RuntimeError,)


# ----- road paths ---------------------------------------------------------------------------------
def route_path(conn, edges, lane_index: int = 0) -> np.ndarray:
    """The centre line of a route through the network, as an (m, 2) polyline.

    It runs along lane ``lane_index`` of each edge (clamped to the edge's lanes) and through
    junctions along SUMO's own internal lanes (the connection's via lanes), so it turns as a
    vehicle would.
    """
    return _route_geometry(conn, edges, lane_index)[0]


def _route_geometry(conn, edges, lane_index: int = 0):
    """The route's polyline, and its junction links: (arc_m of the stop line, from-lane ID,
    to-lane ID) for each edge-to-edge connection it takes."""
    points: list[tuple[float, float]] = []
    links_taken: list[tuple[float, str, str]] = []
    edges = list(edges)
    if not edges:
        raise SumoError("route: expected at least one edge")
    lane = None
    for k, edge in enumerate(edges):
        try:
            n_lanes = conn.edge.getLaneNumber(edge)
        except _exceptions():
            raise SumoError(f"route: edge {edge!r} is not in the network") from None
        if lane is None or not lane.startswith(f"{edge}_"):
            lane = f"{edge}_{min(lane_index, n_lanes - 1)}"
        if k + 1 < len(edges):
            nxt = edges[k + 1]
            if not any(x[0].startswith(f"{nxt}_") for x in conn.lane.getLinks(lane)):
                # this lane does not go on to the next edge: the nearest lane that does
                order = sorted(range(n_lanes), key=lambda j: abs(j - int(lane.rsplit("_", 1)[1])))
                for j in order:
                    cand = f"{edge}_{j}"
                    if any(x[0].startswith(f"{nxt}_") for x in conn.lane.getLinks(cand)):
                        lane = cand
                        break
        points += conn.lane.getShape(lane)
        if k + 1 == len(edges):
            break
        links = [x for x in conn.lane.getLinks(lane) if x[0].startswith(f"{nxt}_")]
        if not links:
            raise SumoError(f"route: edge {edge!r} does not lead to edge {nxt!r}")
        want = f"{nxt}_{lane_index}"
        link = next((x for x in links if x[0] == want), links[0])
        links_taken.append((_arc_length(points), lane, link[0]))
        via = link[4]
        while via:  # internal lanes, possibly several in a row
            points += conn.lane.getShape(via)
            inner = conn.lane.getLinks(via)
            via = inner[0][4] if inner else ""
        lane = link[0]
    return np.asarray(points, dtype=float), links_taken


def _arc_length(points) -> float:
    p = np.asarray(points, dtype=float)
    return float(np.hypot(*np.diff(p, axis=0).T).sum()) if len(p) > 1 else 0.0


STOP_STATES = (
    "ryu"  # SUMO link states a road-following reference stops for: red, yellow, red-yellow
)


# ----- the plug-in --------------------------------------------------------------------------------
@dataclass
class Event:
    """Something that happened to a controlled vehicle: picked up, dropped, put back."""

    time_s: float
    vehicle_id: str
    what: str

    def __str__(self):
        return f"t = {self.time_s:.2f} s: {self.vehicle_id}: {self.what}"


@dataclass
class _Seen:
    """What the bridge keeps of a SUMO object between steps."""

    length_m: float
    width_m: float
    extra: dict = field(default_factory=dict)


class Platoon(StepListener):
    """The controller as a plug-in for a running SUMO (libsumo or traci).

    Three ways to use it: call :meth:`step` after each ``simulationStep`` in your loop; or
    register it as a step listener, ``conn.addStepListener(platoon)`` (SUMO's own plug-in
    convention, as simpla does), and SUMO calls it after every ``simulationStep``; either way
    preferably inside ``with Platoon(...) as platoon:``, which closes it (the controlled
    vehicles removed, the recorder closed) however the block ends, an exception included,
    so that the next SUMO run in the same process starts clean.

    Parameters
    ----------
    conn : the ``libsumo`` or ``traci`` module, or a traci connection, already started.
    formation : the formation reference for ``formation.n`` slots, an object with ``n`` and
        ``reference(t)`` (:class:`~rect_platoon.core.formations.Formation`, ``PathFormation``);
        t counts from the first :meth:`step`. Vehicles take the slots in the order they are
        listed (``vehicles``) or first seen (``prefix``, ``vtype``); slot 0 has the highest
        priority. More vehicles than slots are left to SUMO (logged once).
    params : the controller's gains and thresholds.
    vehicles, prefix, vtype : which vehicles to control (exactly one): a list of IDs, an ID
        prefix, or a vType ID. Listed vehicles must be known to SUMO (running or waiting to
        depart), else :class:`SumoError` (``check_known=False`` skips that, for vehicles that
        SUMO loads later); any of them is picked up when it departs.
    comm_range_m, sensing_range_m : R_i and nu_i (one number or one per slot).
    max_speed_mps : per slot; None takes each vehicle's own vType maxSpeed.
    max_turn_rate_radps : per slot; None is no limit (a SUMO vType has no turn-rate limit).
    obstacles : scenario obstacles (static or constant-velocity, in the core's convention);
        they are also added to SUMO as polygons so that sumo-gui shows them.
    polygon_obstacles : whether the polygons in SUMO (from the additional files) are
        obstacles; ``polygon_types`` restricts them to those types.
    recorder : a :class:`~rect_platoon.recording.Recorder` to write trajectories.csv and
        obstacles.csv as the run goes, or None.
    read : how poses are read: "calls" (getPosition, getAngle), "subscriptions" (one result
        per step), or "auto": subscriptions over traci, calls with libsumo (measured faster).
    yield_on_road : for a road-following formation (one with ``set_speed``, a
        :class:`PathFormation`): the reference drives like a car. Choice (the paper's
        reference ignores what is ahead): each step its speed is the largest, up to the
        formation's speed, that keeps every slot's reference ``standstill_gap_m`` plus half a
        vehicle length behind the first obstacle in its lane within ``headway_s`` (a vehicle,
        a pedestrian on a crossing, anything within half a vehicle width plus
        ``lane_margin_m`` of the lane's line), and it speeds up at most at the vehicles' vType
        accel. So a platoon queues behind slower traffic and waits for crossing pedestrians
        instead of going round them through the oncoming lane, and Algorithm 1 is left with
        what does stand in the way.
    log : called with each :class:`Event` (default: nothing).
    """

    def __init__(
        self,
        conn,
        formation,
        params: ControlParams | None = None,
        *,
        vehicles=None,
        prefix: str | None = None,
        vtype: str | None = None,
        comm_range_m=10.0,
        sensing_range_m=10.0,
        max_speed_mps=None,
        max_turn_rate_radps=None,
        obstacles: Obstacles | None = None,
        polygon_obstacles: bool = True,
        polygon_types=None,
        recorder: Recorder | None = None,
        log=None,
        yield_on_road: bool = True,
        headway_s: float = 1.0,
        standstill_gap_m: float = 2.0,
        lane_margin_m: float = 0.5,
        check_known: bool = True,
        read: str = "auto",
    ):
        if sum(x is not None for x in (vehicles, prefix, vtype)) != 1:
            raise ValueError("vehicles, prefix, vtype: expected exactly one of them")
        self.conn = conn
        self.formation = formation
        self.params = params or ControlParams()
        self.n_slots = formation.n
        self._per_slot = {
            "comm_range_m": np.broadcast_to(np.asarray(comm_range_m, float), (self.n_slots,)),
            "sensing_range_m": np.broadcast_to(np.asarray(sensing_range_m, float), (self.n_slots,)),
            "max_speed_mps": None
            if max_speed_mps is None
            else np.broadcast_to(np.asarray(max_speed_mps, float), (self.n_slots,)),
            "max_turn_rate_radps": np.broadcast_to(
                np.asarray(np.inf if max_turn_rate_radps is None else max_turn_rate_radps, float),
                (self.n_slots,),
            ),
        }
        self.prefix, self.vtype = prefix, vtype
        self.listed = list(vehicles) if vehicles is not None else None
        if self.listed is not None:
            if len(self.listed) > self.n_slots:
                raise ValueError(
                    f"vehicles: {len(self.listed)} listed, the formation has {self.n_slots} slots"
                )
            if check_known:
                self._check_known(self.listed)
        self.static = obstacles if obstacles is not None else Obstacles()
        self.polygon_obstacles = polygon_obstacles
        self.polygon_types = None if polygon_types is None else set(polygon_types)
        self.recorder = recorder
        self.log = log or (lambda event: None)
        self.errors = _exceptions()
        if read not in ("auto", "calls", "subscriptions"):
            raise ValueError(f"read: expected 'auto', 'calls' or 'subscriptions', got {read!r}")
        # measured (benchmarks/scale.py): over traci's socket a subscription saves a round
        # trip per value; in libsumo the calls are as cheap, and need no bookkeeping
        is_libsumo = getattr(conn, "__name__", "") == "libsumo"
        self._subscribe = read == "subscriptions" or (read == "auto" and not is_libsumo)
        self.yield_on_road = yield_on_road and hasattr(formation, "set_speed")
        self.headway_s, self.standstill_gap_m = headway_s, standstill_gap_m
        self.lane_margin_m = lane_margin_m
        self.reference_speed_mps = getattr(formation, "speed_mps", 0.0)
        self._accel: dict[str, float] = {}
        self.reference_held_s = 0.0  # time the road reference ran below its speed

        self.ids: list[str] = []  # controlled now, in slot order
        self._controlled: set[str] = set()
        self.slots: list[int] = []
        self.length_m = np.zeros(0)
        self.width_m = np.zeros(0)
        self._limits: dict[str, float] = {}
        self.controller: FormationController | None = None
        self.events: list[Event] = []
        self.dropped: set[str] = set()
        self._over: set[str] = set()
        self._not_wanted: set[str] = set()
        self._last_q: tuple[list[str], np.ndarray] = ([], np.zeros((0, 3)))
        self._vehicles: dict[str, _Seen] = {}
        self._persons: dict[str, _Seen] = {}
        self._polygons: dict[str, tuple] = {}
        self.t0: float | None = None
        self.t = 0.0
        self.steps = 0
        self.substeps = 0
        self.clock = FormationClock()
        self.min_agent_gap_m = np.inf
        self.min_obstacle_gap_m = np.inf
        self.sumo_collisions: dict[tuple[str, str], dict] = {}
        self.obstacles_seen: dict[tuple[str, str], str] = {}
        self.last_command = None
        self._add_scenario_polygons(self.static)

    # ----- set-up -------------------------------------------------------------------------
    def _check_known(self, ids):
        known = set(self.conn.vehicle.getIDList()) | set(self.conn.simulation.getPendingVehicles())
        known |= set(self.conn.simulation.getLoadedIDList())
        unknown = [v for v in ids if v not in known]
        if unknown:
            raise SumoError(f"vehicles: unknown vehicle ID {unknown[0]!r} (not in the simulation)")

    def _add_scenario_polygons(self, obstacles: Obstacles) -> None:
        """Scenario obstacles appear in SUMO as polygons, so that sumo-gui draws them."""
        from .core.geometry import vertices

        for (x, y, h, L, W), oid in zip(obstacles.rects, obstacles.rect_ids):
            self._add_polygon(oid, [tuple(map(float, p)) for p in vertices(x, y, h, L, W)])
        for (x, y, r), oid in zip(obstacles.circles, obstacles.circle_ids):
            ang = np.linspace(0, 2 * np.pi, 24, endpoint=False)
            shape = [(float(x + r * np.cos(a)), float(y + r * np.sin(a))) for a in ang]
            self._add_polygon(oid, shape)

    def _add_polygon(self, oid, shape):
        pid = SCENARIO_POLYGON_PREFIX + oid
        if pid in self.conn.polygon.getIDList():
            self.conn.polygon.setShape(pid, shape)
        else:
            self.conn.polygon.add(pid, shape, (200, 60, 60, 255), fill=True, polygonType="obstacle")

    # ----- the step -----------------------------------------------------------------------
    def step(self, t=0) -> bool:
        """One control step: read, gather, control, write. Call it after simulationStep (as a
        step listener SUMO does, with its ``t``, which is not needed: the time is SUMO's).
        Returns True: a step listener stays registered."""
        self._step()
        return True

    def __enter__(self) -> "Platoon":
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        """Close however the block ends; an exception goes on to the caller."""
        try:
            if self.recorder is not None:
                self.recorder.close()
        finally:
            try:
                self.close()
            except self.errors:  # SUMO is gone already: nothing is left to remove
                pass
        return False

    def _step(self) -> None:
        conn = self.conn
        now = float(conn.simulation.getTime())
        dt = float(conn.simulation.getDeltaT())
        if self.t0 is None:
            self.t0 = now
        t = now - self.t0
        self.t = t
        self._collect_collisions(now)
        present = set(conn.vehicle.getIDList())
        self._pick_up(present, t)
        q = self._read_controlled(present, t)
        if not self.ids:
            self.steps += 1
            return
        obstacles = self._gather(present, q, t)
        if self.yield_on_road:
            self._regulate_reference(t, dt, obstacles)
        cmd_q, substeps, first = self._control(t, q, dt, obstacles)
        self.substeps += substeps
        self.steps += 1
        self._observe(t, q, first, obstacles)
        failed = write_poses(conn, self.ids, cmd_q, self.length_m, self.errors)
        self._last_q = (list(self.ids), cmd_q)  # where each was sent, for the put-back
        for vid in failed:
            self._drop(vid, t, "removed from the simulation")

    def _collect_collisions(self, now):
        for c in self.conn.simulation.getCollisions():
            key = (c.collider, c.victim)
            if key not in self.sumo_collisions:
                self.sumo_collisions[key] = {
                    "time_s": now,
                    "collider": c.collider,
                    "victim": c.victim,
                    "type": c.type,
                    "lane": c.lane,
                }

    def _wanted(self, vid) -> bool:
        if vid in self.dropped or vid in self._controlled or vid in self._not_wanted:
            return False
        if self.listed is not None:
            ok = vid in self.listed
        elif self.prefix is not None:
            ok = vid.startswith(self.prefix)
        else:
            ok = self.conn.vehicle.getTypeID(vid) == self.vtype
        if not ok:
            self._not_wanted.add(vid)
        return ok

    def _pick_up(self, present, t):
        """Take control of the vehicles that have departed (new ones take free slots)."""
        fresh = present - self._controlled - self._not_wanted - self.dropped
        new = [v for v in sorted(fresh) if self._wanted(v)]
        if self.listed is not None:
            new.sort(key=self.listed.index)
        if not new:
            return
        conn = self.conn
        free = [s for s in range(self.n_slots) if s not in self.slots]
        old_ids, old_slots = list(self.ids), list(self.slots)
        for vid in new:
            if self.listed is not None:
                slot = self.listed.index(vid)
            elif free:
                slot = free.pop(0)
            else:
                if vid not in self._over:
                    self._over.add(vid)
                    self._event(t, vid, "not controlled: every formation slot is taken")
                continue
            if conn.vehicle.isStoppedParking(vid):
                continue  # moveToXY is ignored while parking: take it when it drives
            conn.vehicle.setSpeedMode(vid, 0)
            conn.vehicle.setLaneChangeMode(vid, 0)
            if self._subscribe:
                conn.vehicle.subscribe(vid, (_POSITION, _ANGLE))
            self._limits[vid] = float(conn.vehicle.getMaxSpeed(vid))
            self._accel[vid] = float(conn.vehicle.getAccel(vid))
            self.ids.append(vid)
            self.slots.append(slot)
            self._event(t, vid, f"picked up (slot {slot})")
        self._rebuild(old_ids, old_slots)

    def _rebuild(self, old_ids, old_slots):
        """A new controller for the vehicles now controlled, carrying over Algorithm 1 state."""
        order = np.argsort(self.slots, kind="stable")
        self.ids = [self.ids[k] for k in order]
        self.slots = [self.slots[k] for k in order]
        self._controlled = set(self.ids)
        if self.ids == old_ids:
            return
        if not self.ids:
            self.controller = None
            return
        length, width = read_sizes(self.conn, self.ids)
        slots = np.asarray(self.slots)
        ps = self._per_slot
        speed = (
            np.array([self._limits[v] for v in self.ids])
            if ps["max_speed_mps"] is None
            else ps["max_speed_mps"][slots]
        )
        agents = Agents(
            length,
            width,
            comm_range_m=ps["comm_range_m"][slots],
            sensing_range_m=ps["sensing_range_m"][slots],
            max_speed_mps=speed,
            max_turn_rate_radps=ps["max_turn_rate_radps"][slots],
        )
        formation = Subset(self.formation, tuple(int(s) for s in slots))
        old_of_new = [old_ids.index(v) if v in old_ids else -1 for v in self.ids]
        if self.controller is None:
            self.controller = FormationController(self.params, agents, formation)
        else:
            self.controller = self.controller.with_agents(agents, formation, old_of_new)
        self.length_m, self.width_m = length, width

    def _read_controlled(self, present, t) -> np.ndarray:
        """Centre poses of the controlled vehicles; drops the ones SUMO no longer has."""
        conn = self.conn
        n = len(self.ids)
        front: list = [(0.0, 0.0)] * n
        angle: list = [0.0] * n
        put_back = np.zeros(n, dtype=bool)
        gone = []
        results = conn.vehicle.getAllSubscriptionResults() if self._subscribe else None
        get_position, get_angle = conn.vehicle.getPosition, conn.vehicle.getAngle
        missing = []
        if results is None and present.issuperset(self.ids):  # the usual case, at C speed
            front = list(map(get_position, self.ids))
            angle = list(map(get_angle, self.ids))
        else:
            results = results or {}
            for k, vid in enumerate(self.ids):
                if vid not in present:
                    missing.append(k)
                elif vid in results:
                    front[k], angle[k] = results[vid][_POSITION], results[vid][_ANGLE]
                else:
                    front[k], angle[k] = get_position(vid), get_angle(vid)
        for k in missing:
            vid = self.ids[k]
            try:
                get_position(vid)  # raises if SUMO no longer has it
                # off-road and not moved in the last step (the user's loop skipped us): SUMO
                # parks it out of the network until the next move. Put it back.
                if vid not in self._last_q[0]:
                    raise self.errors[0](f"Vehicle '{vid}' is not in the network")
                put_back[k] = True
                self._event(t, vid, "was not moved for a step; put back where it was")
            except self.errors:
                gone.append(vid)
        front, angle = np.array(front, dtype=float).reshape(n, 2), np.array(angle, dtype=float)
        x, y, h = front_to_centre(front[:, 0], front[:, 1], angle, self.length_m)
        q = np.column_stack([x, y, h])
        for k in np.flatnonzero(put_back):
            last_ids, last_q = self._last_q
            q[k] = last_q[last_ids.index(self.ids[k])]
        if gone:
            keep = [k for k, v in enumerate(self.ids) if v not in gone]
            for vid in gone:
                self._drop(vid, t, "left the simulation (arrived or removed)", rebuild=False)
            old_ids, old_slots = list(self.ids), list(self.slots)
            self.ids = [old_ids[k] for k in keep]
            self.slots = [old_slots[k] for k in keep]
            q = q[keep]
            self._rebuild(old_ids, old_slots)
        return q

    def _drop(self, vid, t, why, rebuild=True):
        self.dropped.add(vid)
        self._event(t, vid, f"dropped: {why}")
        if rebuild and vid in self.ids:
            old_ids, old_slots = list(self.ids), list(self.slots)
            k = self.ids.index(vid)
            del self.ids[k], self.slots[k]
            self._rebuild(old_ids, old_slots)

    def _event(self, t, vid, what):
        e = Event(t, vid, what)
        self.events.append(e)
        self.log(e)

    # ----- obstacles ----------------------------------------------------------------------
    def _gather(self, present, q, t) -> Obstacles:
        """Everything an agent may sense: parked and moving vehicles, persons, polygons, the
        scenario's obstacles. Only those within some agent's sensing range are kept."""
        conn = self.conn
        rects, rect_v, rect_ids, rect_src = [], [], [], []
        circles, circ_v, circ_ids, circ_src = [], [], [], []
        for vid in present - self._controlled:
            seen = self._vehicles.get(vid)
            if seen is None:
                seen = _Seen(conn.vehicle.getLength(vid), conn.vehicle.getWidth(vid))
                self._vehicles[vid] = seen
            fx, fy = conn.vehicle.getPosition(vid)
            if fx == INVALID_M:
                continue
            x, y, h = front_to_centre(fx, fy, conn.vehicle.getAngle(vid), seen.length_m)
            parked = conn.vehicle.isStoppedParking(vid)
            v = 0.0 if parked else conn.vehicle.getSpeed(vid)
            rects.append((x, y, h, seen.length_m, seen.width_m))
            rect_v.append((v * math.cos(h), v * math.sin(h)))
            rect_ids.append(vid)
            rect_src.append("parked" if parked else "vehicle")
        for pid in conn.person.getIDList():
            if conn.person.getVehicle(pid):
                continue  # riding: inside its vehicle
            seen = self._persons.get(pid)
            if seen is None:
                seen = _Seen(conn.person.getLength(pid), conn.person.getWidth(pid))
                self._persons[pid] = seen
            fx, fy = conn.person.getPosition(pid)
            x, y, h = front_to_centre(fx, fy, conn.person.getAngle(pid), seen.length_m)
            v = conn.person.getSpeed(pid)
            circles.append((x, y, math.hypot(seen.length_m, seen.width_m) / 2))
            circ_v.append((v * math.cos(h), v * math.sin(h)))
            circ_ids.append(pid)
            circ_src.append("pedestrian")
        if self.polygon_obstacles:
            for pid, rect in self._read_polygons().items():
                rects.append(rect)
                rect_v.append((0.0, 0.0))
                rect_ids.append(pid)
                rect_src.append("polygon")
        s = self.static.advanced(t)  # itself when nothing moves
        if s is not self.static:
            self._add_scenario_polygons(s)
        rects += [tuple(r) for r in s.rects]
        rect_v += [tuple(v) for v in s.rect_velocity]
        rect_ids += list(s.rect_ids)
        rect_src += list(s.rect_sources)
        circles += [tuple(c) for c in s.circles]
        circ_v += [tuple(v) for v in s.circle_velocity]
        circ_ids += list(s.circle_ids)
        circ_src += list(s.circle_sources)

        rects_a = np.asarray(rects, dtype=float).reshape(-1, 5)
        circles_a = np.asarray(circles, dtype=float).reshape(-1, 3)
        reach = self.controller.agents.sensing_range_m
        keep_r = _near(q, reach, rects_a, True)
        keep_c = _near(q, reach, circles_a, False)
        pick = lambda seq, keep: [x for x, k in zip(seq, keep) if k]  # noqa: E731
        obstacles = Obstacles(
            rects_a[keep_r],
            circles_a[keep_c],
            tuple(pick(rect_ids, keep_r)),
            tuple(pick(circ_ids, keep_c)),
            tuple(pick(rect_src, keep_r)),
            tuple(pick(circ_src, keep_c)),
            rect_velocity=np.asarray(rect_v, dtype=float).reshape(-1, 2)[keep_r],
            circle_velocity=np.asarray(circ_v, dtype=float).reshape(-1, 2)[keep_c],
        )
        for key in obstacles.rect_keys + obstacles.circle_keys:
            self.obstacles_seen.setdefault(key, key[0])
        return obstacles

    def _read_polygons(self) -> dict:
        """SUMO's polygons as rectangles, read once each (polygons do not move)."""
        conn = self.conn
        for pid in conn.polygon.getIDList():
            if pid in self._polygons or pid.startswith(SCENARIO_POLYGON_PREFIX):
                continue
            rect = None
            ptype = conn.polygon.getType(pid)
            if conn.polygon.getFilled(pid) and (
                self.polygon_types is None or ptype in self.polygon_types
            ):
                rect = rectangle_of_polygon(conn.polygon.getShape(pid))
            self._polygons[pid] = rect
        return {pid: r for pid, r in self._polygons.items() if r is not None}

    def _regulate_reference(self, t, dt, obstacles: Obstacles) -> None:
        """The road-following reference slows for what is in its lanes (see yield_on_road)."""
        f = self.formation
        length, width = float(self.length_m.max()), float(self.width_m.max())
        stop = length / 2 + self.standstill_gap_m
        look = f.speed_mps * self.headway_s + stop + 1.0
        stops = [arc for arc, link in f.links if self._link_state(link) in STOP_STATES]
        free = f.clear_distance_m(
            t, obstacles.rects, obstacles.circles, width / 2 + self.lane_margin_m, look, stops
        )
        d = float(free[np.asarray(self.slots)].min()) - stop
        v = min(f.speed_mps, max(0.0, d / self.headway_s))
        accel = min(self._accel[v_id] for v_id in self.ids)
        v = min(v, self.reference_speed_mps + accel * dt)
        f.set_speed(t, v)
        self.reference_speed_mps = v
        if v < f.speed_mps - 1e-9:
            self.reference_held_s += dt

    def _link_state(self, link) -> str:
        """The signal state of the junction link (from-lane, to-lane) now ("" if none)."""
        from_lane, to_lane = link
        for x in self.conn.lane.getLinks(from_lane):
            if x[0] == to_lane:
                return x[5]
        return ""

    # ----- control and records ------------------------------------------------------------
    def _control(self, t, q, dt, obstacles):
        ctl = self.controller
        first = ctl.command(t, q, obstacles)
        q_new, _, substeps = ctl.step(t, q, dt, obstacles, first=first)
        return q_new, substeps, first

    def _observe(self, t, q, cmd, obstacles):
        agents = self.controller.agents
        agent_gap, obstacle_gap = cmd.agent_gap_m, cmd.obstacle_gap_m
        self.min_agent_gap_m = min(self.min_agent_gap_m, float(agent_gap.min(initial=np.inf)))
        self.min_obstacle_gap_m = min(
            self.min_obstacle_gap_m, float(obstacle_gap.min(initial=np.inf))
        )
        if len(self.ids) == self.n_slots:
            self.clock.update(t, q, cmd.q_formation)
        else:
            self.clock.formed_since = None
        self.last_command = cmd
        self.last_q = q
        if self.recorder is not None:
            self.recorder.record_command(t, q, agents, cmd, obstacles, agent_ids=self.ids)

    def close(self) -> None:
        """Remove the controlled vehicles from SUMO (one simulationStep makes it take effect);
        call it before closing the connection.

        Measured with libsumo 1.28: closing while a vehicle is off-road (moved by moveToXY
        with keepRoute=2 away from every lane) and then starting SUMO again in the same process
        segfaults in the new run's first simulationStep. Removing them first avoids it.
        """
        for vid in self.ids:
            try:
                if self._subscribe:
                    self.conn.vehicle.unsubscribe(vid)
                self.conn.vehicle.remove(vid)
            except self.errors:
                pass
        self.conn.simulationStep()
        self.ids, self.slots, self._controlled = [], [], set()
        self.controller = None

    def summary(self) -> dict:
        """The run's figures in the schema of the kinematic backend, plus SUMO's own."""
        out = {
            "backend": "sumo",
            "n_agents": self.n_slots,
            "controlled_at_end": list(self.ids),
            "steps": self.steps,
            "substeps": self.substeps,
            "end_time_s": self.t,
            "sumo_start_time_s": self.t0,  # SUMO's clock at t = 0 of the records
            "formation_time_s": self.clock.formed_since,
            "min_agent_gap_m": _finite(self.min_agent_gap_m),
            "min_obstacle_gap_m": _finite(self.min_obstacle_gap_m),
            "sumo_collision_count": len(self.sumo_collisions),
            "sumo_collisions": list(self.sumo_collisions.values()),
            "events": [str(e) for e in self.events],
            "vehicles_lost": sorted(self.dropped),
            "obstacles_seen": _count(self.obstacles_seen.values()),
            "reference_held_s": self.reference_held_s,
        }
        if self.last_command is not None and self.ids:
            pos, head = formation_errors(self.last_q, self.last_command.q_formation)
            out["final_max_position_error_m"] = float(pos.max())
            out["final_max_heading_error_rad"] = float(head.max())
            out["final_position_errors_m"] = {v: float(p) for v, p in zip(self.ids, pos)}
        return out


def _near(q, reach, obstacles, rects: bool) -> np.ndarray:
    """Which obstacles (rows of rectangles or circles) some agent may sense (a k-d tree
    search, no agents x obstacles array)."""
    keep = np.zeros(len(obstacles), dtype=bool)
    if len(obstacles) and len(q):
        _, ok = obstacle_candidates(q, reach, obstacles, rects)
        keep[ok] = True
    return keep


def _finite(v: float):
    return v if np.isfinite(v) else None


def _count(values) -> dict:
    out: dict[str, int] = {}
    for v in values:
        out[v] = out.get(v, 0) + 1
    return out


def path_formation_for(conn, shape, edges, speed_mps, lane_index=0, leader_xy=None):
    """A :class:`PathFormation` along a SUMO route, its origin where the leader is now.

    Its ``links`` are the junction links the route takes, (stop line arc_m, (from-lane,
    to-lane)): a :class:`Platoon` stops the reference at those whose signal shows red.
    """
    path, links = _route_geometry(conn, edges, lane_index)
    start = 0.0
    if leader_xy is not None:
        start = float(shapely.LineString(path).project(shapely.Point(*leader_xy)))
    return PathFormation(
        shape, path, speed_mps, start_m=start, links=[(a, (f, t)) for a, f, t in links]
    )
