"""Road-rule probes: four cars on a small SUMO network (sumo_nets/rules/), driven by a
:class:`~rect_platoon.sumo_bridge.Platoon` or by SUMO itself, measured only from SUMO's own
poses after every step (nothing the controller reports is used to judge it).

A scenario (:class:`Scenario`) says where the cars go and what else is on the road; :func:`run`
drives it and returns a :class:`Record` of what SUMO showed; the ``check_*`` functions turn a
record into :class:`Check` verdicts, the same for both drivers. ``tests/test_road_rules.py``
asserts them for the platoon; ``python tests/road_probe.py`` prints them for both drivers
(the SUMO-driven baseline says whether SUMO's own drivers keep the same rules).

Conventions (SUMO 1.28, /work/shared/SUMO_NOTES.md): ``vehicle.getPosition`` is the front
bumper; ``getAngle`` is compass degrees (0 = +y, clockwise), so the heading counter-clockwise
from +x is 90 - angle; the car's centre is front - L/2 (cos h, sin h). The conversions are
written out here again on purpose (no code shared with the bridge).
"""

from __future__ import annotations

import math
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path

import libsumo
import numpy as np
import shapely

ROOT = Path(__file__).resolve().parents[1]
NETS = ROOT / "sumo_nets" / "rules"
CROSS = NETS / "cross.net.xml"
SHIFT = NETS / "shift.net.xml"
YIELD = NETS / "yield.net.xml"

CARS = ("car.0", "car.1", "car.2", "car.3")
VTYPE = "rules_car"
LENGTH_M, WIDTH_M = 4.5, 1.8
ACCEL_MPS2, DECEL_MPS2, MAX_SPEED_MPS = 2.6, 4.5, 10.0
SPACING_M = 10.0  # the column's spacing, fronts 10 m apart at departure
SPEED_MPS = 8.0  # the formation's speed (and the SUMO-driven cars' maxSpeed)
STEP_S = 0.1
WHEELBASE_M = 2.7  # axles symmetric about the centre: rear axle 1.35 m behind it
MAX_STEER_RAD = math.radians(35.0)
STAND_MPS = 0.1  # "standing": the centre moved slower than this over a step
EXTEND_M = 50.0  # the route line carried on straight beyond its ends, for the progress
SEEN_M = 40.0  # other vehicles and persons this close to a car's front are recorded

# cross.net.xml's signal C (static, from netconvert): phase index -> (duration s, meaning)
PHASES = {
    0: (15, "N-S green (right turns S2C->C2E, N2C->C2W yield 'g'); crossings over E, W arms green"),
    1: (5, "N-S green; all crossings red"),
    2: (3, "N-S yellow"),
    3: (15, "W-E green (right turns yield 'g'); crossings over N, S arms green"),
    4: (5, "W-E green; all crossings red"),
    5: (3, "W-E yellow"),
}
WE_GREEN, WE_YELLOW, NS_GREEN = 3, 5, 0


def sumo_args(net: Path, log: Path) -> list[str]:
    """The shared start: 0.1 s steps, collisions counted (physical overlap, junctions too),
    never teleported; SUMO's warnings (emergency braking) into ``log``."""
    return [
        "sumo", "-n", str(net), "--step-length", str(STEP_S),
        "--collision.action", "warn", "--collision.mingap-factor", "0",
        "--collision.check-junctions", "--time-to-teleport", "-1",
        "--no-step-log", "--seed", "42", "--log", str(log),
    ]  # fmt: skip


def add_vtype(conn, vtype=VTYPE):
    conn.vehicletype.copy("DEFAULT_VEHTYPE", vtype)
    conn.vehicletype.setLength(vtype, LENGTH_M)
    conn.vehicletype.setWidth(vtype, WIDTH_M)
    conn.vehicletype.setAccel(vtype, ACCEL_MPS2)
    conn.vehicletype.setDecel(vtype, DECEL_MPS2)
    conn.vehicletype.setMaxSpeed(vtype, MAX_SPEED_MPS)


# ----- route geometry (our own, from SUMO's lane shapes) ------------------------------------
@dataclass(frozen=True)
class Link:
    """A junction link the route takes: stop line and exit as arc length along the route."""

    stop_m: float  # end of the incoming lane (the stop line)
    exit_m: float  # start of the outgoing lane
    from_lane: str
    to_lane: str


def route_geometry(conn, edges, lane_index):
    """The route's centre line (lane ``lane_index`` of each edge, through the junctions along
    the connection's internal lanes) as a shapely LineString, and its links."""
    pts: list[tuple[float, float]] = []
    links = []
    lane = f"{edges[0]}_{lane_index}"
    for k, edge in enumerate(edges):
        pts += [p for p in conn.lane.getShape(lane) if not pts or p != pts[-1]]
        if k + 1 == len(edges):
            break
        nxt = edges[k + 1]
        cands = [x for x in conn.lane.getLinks(lane) if x[0].startswith(f"{nxt}_")]
        if not cands:
            raise ValueError(f"lane {lane} has no link to edge {nxt}")
        link = next((x for x in cands if x[0] == f"{nxt}_{lane_index}"), cands[0])
        stop = shapely.LineString(pts).length
        via = link[4]
        while via:
            pts += [p for p in conn.lane.getShape(via) if p != pts[-1]]
            inner = conn.lane.getLinks(via)
            via = inner[0][4] if inner else ""
        links.append(Link(stop, shapely.LineString(pts).length, lane, link[0]))
        lane = link[0]
    return shapely.LineString(pts), links


def link_state(conn, link: Link) -> str:
    """SUMO's signal state of the link now ('G', 'g', 'y', 'r', ...)."""
    for x in conn.lane.getLinks(link.from_lane):
        if x[0] == link.to_lane:
            return x[5]
    return ""


# ----- scenarios ------------------------------------------------------------------------------
@dataclass
class Scenario:
    """Four cars in a column on ``edges`` (lane ``lane``), fronts at ``depart_pos`` on the first
    edge; ``setup(conn)`` before they depart, ``hook(conn, rec, k)`` after every step."""

    name: str
    net: Path
    edges: tuple[str, ...]
    lane: int
    depart_pos: tuple[float, ...]
    duration_s: float
    junctions: tuple[str, ...] = ("C",)
    setup: object = None
    hook: object = None
    crossing: str | None = None  # a crossing whose persons are recorded as on it
    additional: Path | None = None  # an additional file SUMO loads (a parking area)
    cars_setup: object = None  # cars_setup(conn, car) once each car is added


@dataclass
class Record:
    """What SUMO showed after every step (T steps, 4 cars)."""

    scenario: Scenario
    driver: str
    t: list = field(default_factory=list)
    front: list = field(default_factory=list)  # (4, 2), NaN when absent
    angle: list = field(default_factory=list)  # (4,) compass degrees
    lane_id: list = field(default_factory=list)
    others: list = field(default_factory=list)  # per step [(id, shapely geometry, kind)]
    on_crossing: list = field(default_factory=list)  # per step: persons on scenario.crossing
    states: list = field(default_factory=list)  # per step: state of each route link
    stand_other: list = field(default_factory=list)  # per step: {vehicle: (lane, rear_pos)}
    collisions: set = field(default_factory=set)
    arrived: dict = field(default_factory=dict)  # car -> time it arrived
    marks: dict = field(default_factory=dict)  # what the scenario's hook noted
    line: object = None
    junction_shapes: list = field(default_factory=list)  # of scenario.junctions (shapely)
    links: list = field(default_factory=list)
    formation_offsets_m: object = None
    events: list = field(default_factory=list)
    summary: dict = field(default_factory=dict)
    log_text: str = ""
    error: str | None = None

    # the arrays, once recorded
    def arrays(self):
        if getattr(self, "_arr", None) is None:
            self._arr = _derive(self)
        return self._arr


def _rect(front_x, front_y, angle_deg, length, width):
    h = math.radians(90.0 - angle_deg)
    c, s = math.cos(h), math.sin(h)
    cx, cy = front_x - length / 2 * c, front_y - length / 2 * s
    pts = [
        (cx + a * length / 2 * c - b * width / 2 * s, cy + a * length / 2 * s + b * width / 2 * c)
        for a, b in ((1, 1), (1, -1), (-1, -1), (-1, 1))
    ]
    return shapely.Polygon(pts)


def _sample(conn, rec: Record, sizes: dict):
    sc = rec.scenario
    rec.t.append(float(conn.simulation.getTime()))
    present = set(conn.vehicle.getIDList())
    fr = np.full((len(CARS), 2), np.nan)
    ang = np.full(len(CARS), np.nan)
    lanes = [""] * len(CARS)
    for k, v in enumerate(CARS):
        if v in present:
            x, y = conn.vehicle.getPosition(v)
            if abs(x) < 1e8:  # not SUMO's invalid value (an off-road car nobody moved)
                fr[k] = (x, y)
                ang[k] = conn.vehicle.getAngle(v)
                lanes[k] = conn.vehicle.getLaneID(v)
    rec.front.append(fr)
    rec.angle.append(ang)
    rec.lane_id.append(lanes)
    near = fr[np.isfinite(fr[:, 0])]
    others, standing = [], {}
    for v in present - set(CARS):
        px, py = conn.vehicle.getPosition(v)
        if v not in sizes:
            sizes[v] = (conn.vehicle.getLength(v), conn.vehicle.getWidth(v))
        length, width = sizes[v]
        if abs(conn.vehicle.getSpeed(v)) < STAND_MPS:
            standing[v] = (conn.vehicle.getLaneID(v), conn.vehicle.getLanePosition(v) - length)
        if near.size and np.min(np.hypot(near[:, 0] - px, near[:, 1] - py)) <= SEEN_M:
            others.append((v, _rect(px, py, conn.vehicle.getAngle(v), length, width), "vehicle"))
    crossing = []
    for p in conn.person.getIDList():
        px, py = conn.person.getPosition(p)
        if sc.crossing is not None and conn.person.getRoadID(p) == sc.crossing:
            crossing.append(p)
        if near.size and np.min(np.hypot(near[:, 0] - px, near[:, 1] - py)) <= SEEN_M:
            length, width = conn.person.getLength(p), conn.person.getWidth(p)
            h = math.radians(90.0 - conn.person.getAngle(p))
            centre = shapely.Point(px - length / 2 * math.cos(h), py - length / 2 * math.sin(h))
            others.append((p, centre.buffer(math.hypot(length, width) / 2), "person"))
    rec.others.append(others)
    rec.on_crossing.append(crossing)
    rec.stand_other.append(standing)
    rec.states.append([link_state(conn, link) for link in rec.links])
    for c in conn.simulation.getCollisions():
        if c.collider in CARS or c.victim in CARS:
            rec.collisions.add((c.collider, c.victim, c.type, round(rec.t[-1], 2)))
    for v in conn.simulation.getArrivedIDList():
        if v in CARS:
            rec.arrived[v] = rec.t[-1]


def run(sc: Scenario, driver: str, log_dir: Path) -> Record:
    """Drive the scenario: ``driver`` "platoon" (a Platoon column of 4 at 8 m/s) or "sumo"
    (SUMO's own drivers, maxSpeed 8 m/s). The record holds what SUMO showed after every step."""
    from rect_platoon.core.formations import Formation
    from rect_platoon.sumo_bridge import Platoon, path_formation_for

    log_dir = Path(log_dir)
    log_dir.mkdir(parents=True, exist_ok=True)
    log = log_dir / f"{sc.name}_{driver}.log"
    conn = libsumo
    conn.start(sumo_args(sc.net, log) + (["-a", str(sc.additional)] if sc.additional else []))
    rec = Record(sc, driver)
    sizes: dict = {}
    try:
        add_vtype(conn)
        conn.route.add("rules_route", list(sc.edges))
        rec.line, rec.links = route_geometry(conn, sc.edges, sc.lane)
        rec.junction_shapes = [shapely.Polygon(conn.junction.getShape(j)) for j in sc.junctions]
        if sc.setup is not None:
            sc.setup(conn)
        for vid, pos in zip(CARS, sc.depart_pos):
            conn.vehicle.add(
                vid, "rules_route", typeID=VTYPE, depart="now", departLane=str(sc.lane),
                departPos=str(pos), departSpeed="0",
            )  # fmt: skip
            if sc.cars_setup is not None:
                sc.cars_setup(conn, vid)
        while not set(CARS) <= set(conn.vehicle.getIDList()):
            conn.simulationStep()
        n_steps = round(sc.duration_s / STEP_S)
        if driver == "sumo":
            for vid in CARS:
                conn.vehicle.setMaxSpeed(vid, SPEED_MPS)
            for k in range(n_steps):
                conn.simulationStep()
                _sample(conn, rec, sizes)
                if sc.hook is not None:
                    sc.hook(conn, rec, k)
        else:
            for vid in CARS:  # they stay in their lane until the Platoon's first move
                conn.vehicle.setLaneChangeMode(vid, 0)
            fx, fy = conn.vehicle.getPosition(CARS[0])
            h = math.radians(90.0 - conn.vehicle.getAngle(CARS[0]))
            leader = (fx - LENGTH_M / 2 * math.cos(h), fy - LENGTH_M / 2 * math.sin(h))
            form = path_formation_for(
                conn, Formation("column", len(CARS), spacing_m=SPACING_M), list(sc.edges),
                SPEED_MPS, lane_index=sc.lane, leader_xy=leader,
            )  # fmt: skip
            offsets = getattr(form, "offsets", None)
            rec.formation_offsets_m = None if offsets is None else np.asarray(offsets)[:, 0]
            with Platoon(conn, form, vehicles=list(CARS), comm_range_m=25.0,
                         sensing_range_m=30.0) as p:  # fmt: skip
                try:
                    for k in range(n_steps):
                        conn.simulationStep()
                        _sample(conn, rec, sizes)
                        if sc.hook is not None:
                            sc.hook(conn, rec, k)
                        p.step()
                finally:
                    rec.events = [str(e) for e in p.events]
                    rec.summary = p.summary()
    except Exception as e:  # a failed run is a record that says so (its checks fail)
        rec.error = f"{type(e).__name__}: {e}"
        if driver == "sumo":
            raise
    finally:
        conn.close()
    rec.log_text = log.read_text(errors="replace") if log.exists() else ""
    return rec


# ----- the derived arrays -----------------------------------------------------------------------
def _wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


def _derive(rec: Record) -> dict:
    t = np.asarray(rec.t)
    front = np.asarray(rec.front, dtype=float).reshape(-1, len(CARS), 2)
    angle = np.asarray(rec.angle, dtype=float).reshape(-1, len(CARS))
    present = np.isfinite(front[..., 0])
    heading = np.radians(90.0 - angle)
    e = np.stack([np.cos(heading), np.sin(heading)], axis=-1)
    centre = front - LENGTH_M / 2 * e
    rear_axle = centre - WHEELBASE_M / 2 * e
    # the front's arc length along the route line, on the line carried on straight 50 m
    # before its start and after its end (so a front past the end reads past it)
    pts = np.asarray(rec.line.coords)
    d0, d1 = pts[1] - pts[0], pts[-1] - pts[-2]
    d0, d1 = d0 / np.hypot(*d0), d1 / np.hypot(*d1)
    ext = shapely.LineString(np.vstack([pts[0] - EXTEND_M * d0, pts, pts[-1] + EXTEND_M * d1]))
    prog = np.full(present.shape, np.nan)
    for k in range(len(CARS)):
        have = present[:, k]
        if have.any():
            at = shapely.line_locate_point(ext, shapely.points(front[have, k])) - EXTEND_M
            prog[have, k] = at
    speed = np.full(present.shape, np.nan)
    step = np.hypot(*np.moveaxis(np.diff(centre, axis=0), -1, 0))
    speed[1:] = step / np.diff(t)[:, None]
    junctions = rec.junction_shapes
    inside = np.zeros(present.shape, bool)
    for poly in junctions:
        inside |= present & shapely.contains_xy(poly, front[..., 0], front[..., 1])
    cars = [[_rect(*front[i, k], angle[i, k], LENGTH_M, WIDTH_M) if present[i, k] else None
             for k in range(len(CARS))] for i in range(len(t))]  # fmt: skip
    return dict(t=t, front=front, angle=angle, present=present, heading=heading, e=e,
                centre=centre, rear=rear_axle, prog=prog, speed=speed, inside=inside,
                cars=cars)  # fmt: skip


# ----- measures ----------------------------------------------------------------------------------
def standing_in_junction(rec):
    """{car: seconds it stood (< 0.1 m/s) with its front inside a junction}."""
    a = rec.arrays()
    stood = a["inside"] & (a["speed"] < STAND_MPS)
    dt = np.diff(a["t"], prepend=a["t"][0] - STEP_S)
    return {v: float(np.sum(dt[stood[:, k]])) for k, v in enumerate(CARS)}


def gaps(rec):
    """Least shapely distance between two controlled cars, and between a controlled car and
    anything else recorded (vehicles: rectangles; persons: circles of radius
    hypot(length, width) / 2); an overlap is -1. Also the least car-person distance."""
    a = rec.arrays()
    cars_min = others_min = persons_min = np.inf
    for i, polys in enumerate(a["cars"]):
        mine = [p for p in polys if p is not None]
        for x in range(len(mine)):
            for y in range(x + 1, len(mine)):
                d = -1.0 if mine[x].intersects(mine[y]) else mine[x].distance(mine[y])
                cars_min = min(cars_min, d)
        for _, geom, kind in rec.others[i]:
            for p in mine:
                d = -1.0 if p.intersects(geom) else p.distance(geom)
                others_min = min(others_min, d)
                if kind == "person":
                    persons_min = min(persons_min, d)
    return cars_min, others_min, persons_min


def motion(rec, min_speed=0.5):
    """Rear-axle motion of each car between consecutive samples: curvature 2 sin(|dphi|/2)/|d|,
    slip (how far the displacement's direction lies outside the headings of the interval),
    and the signed speed along the heading. Curvature and slip only where the rear axle moved
    faster than ``min_speed``."""
    a = rec.arrays()
    d = np.diff(a["rear"], axis=0)
    dist = np.hypot(d[..., 0], d[..., 1])
    dt = np.diff(a["t"])[:, None]
    both = a["present"][1:] & a["present"][:-1]
    h0 = a["heading"][:-1]
    dphi = _wrap(np.diff(a["heading"], axis=0))
    with np.errstate(invalid="ignore", divide="ignore"):
        along = (d * a["e"][:-1]).sum(-1) / dt  # signed speed along the first heading
        off = _wrap(np.arctan2(d[..., 1], d[..., 0]) - h0)
        back = np.abs(off) > np.pi / 2
        off = np.where(back, _wrap(off + np.pi), off)
        lo, hi = np.minimum(0.0, dphi), np.maximum(0.0, dphi)
        slip = np.maximum(0.0, np.maximum(lo - off, off - hi))
        curv = 2 * np.sin(np.abs(dphi) / 2) / dist
    moving = both & (dist / dt > min_speed)
    return {
        "curvature": np.where(moving, curv, np.nan),
        "slip_deg": np.where(moving, np.degrees(slip), np.nan),
        "along_mps": np.where(both, along, np.nan),
    }


def route_decel(rec, window_s=0.5):
    """Each car's deceleration from its front's progress along the route: mean speed over
    ``window_s`` windows, differenced over the same window. (T', 4), positive = braking."""
    a = rec.arrays()
    w = max(1, round(window_s / STEP_S))
    p = a["prog"]
    v = (p[w:] - p[:-w]) / (w * STEP_S)
    acc = (v[w:] - v[:-w]) / (w * STEP_S)
    return -acc


def emergency_warnings(rec):
    """SUMO's 'performs emergency braking' warnings about the four cars."""
    pat = re.compile(r"Vehicle '([^']+)' performs emergency braking")
    return [v for v in pat.findall(rec.log_text) if v in CARS]


# ----- verdicts -----------------------------------------------------------------------------------
@dataclass
class Check:
    name: str
    ok: bool
    figure: str

    def __str__(self):
        return f"[{'ok' if self.ok else 'FAIL'}] {self.name}: {self.figure}"


def common_checks(rec) -> list[Check]:
    """In every scenario: the run ended without an error, no SUMO collision involving a
    controlled car, and a positive shapely gap between the cars and to everything else."""
    cars_min, others_min, _ = gaps(rec)
    out = [Check("run completed", rec.error is None, rec.error or "no error")]
    out.append(Check("SUMO collisions with a controlled car", not rec.collisions,
                     f"{len(rec.collisions)}: {sorted(rec.collisions)[:3]}"))  # fmt: skip
    out.append(Check("least gap between controlled cars > 0", cars_min > 0, f"{cars_min:.2f} m"))
    out.append(Check("least gap to everything else > 0", others_min > 0, f"{others_min:.2f} m"))
    return out


def no_standing_check(rec) -> Check:
    stood = standing_in_junction(rec)
    worst = max(stood, key=stood.get)
    return Check("no car stands with its front inside a junction", stood[worst] == 0.0,
                 f"{worst} stood {stood[worst]:.1f} s inside (all: "
                 + ", ".join(f"{v} {s:.1f}" for v, s in stood.items()) + ")")  # fmt: skip


def state_ahead(rec):
    """(T, 4): the SUMO signal state of the next route link ahead of each car's front ("" past
    the last link or absent)."""
    p = rec.arrays()["prog"]
    out = np.full(p.shape, "", dtype=object)
    stops = np.array([link.stop_m for link in rec.links])
    for i in range(p.shape[0]):
        for k in range(p.shape[1]):
            if np.isfinite(p[i, k]):
                ahead = np.flatnonzero(stops >= p[i, k])
                if ahead.size:
                    out[i, k] = rec.states[i][ahead[0]]
    return out


def entries(rec, link: Link):
    """(step index, car index) where a car's front crossed the link's stop line."""
    p = rec.arrays()["prog"]
    out = []
    for k in range(len(CARS)):
        before, after = p[:-1, k] <= link.stop_m, p[1:, k] > link.stop_m
        out += [(i + 1, k) for i in np.flatnonzero(before & after)]
    return out


def last_progress(rec):
    """Each car's front's last progress along the route while it was in the simulation (an
    arrived car keeps where it left)."""
    p = rec.arrays()["prog"]
    out = np.full(p.shape[1], np.nan)
    for k in range(p.shape[1]):
        have = np.flatnonzero(np.isfinite(p[:, k]))
        if have.size:
            out[k] = p[have[-1], k]
    return out


def across(rec, link: Link, what="all four across the junction by the end") -> Check:
    last = last_progress(rec)
    beyond = last - LENGTH_M - link.exit_m
    return Check(
        what,
        bool(np.all(beyond > 0)),
        "rear beyond the exit by " + ", ".join(f"{x:.1f}" for x in beyond) + " m",
    )


def column_at_end(rec, link: Link | None) -> list[Check]:
    """All four past the junction (their rear beyond the link's exit) and again a column: each
    consecutive distance along the route within 5 m of the formation's spacing."""
    a = rec.arrays()
    last = a["prog"][-1]
    offs = rec.formation_offsets_m
    spacing = -np.diff(offs) if offs is not None else np.full(len(CARS) - 1, SPACING_M)
    out = [] if link is None else [across(rec, link)]
    gap = -np.diff(last)  # NaN (fails) where a car is no longer in the simulation
    ok = bool(np.all(np.abs(gap - spacing) <= 5.0))
    out.append(Check("a column again at the end (gaps within 5 m of the spacing)", ok,
                     "gaps " + ", ".join(f"{g:.1f}" for g in gap) + " m, spacing "
                     + ", ".join(f"{s:.1f}" for s in spacing)))  # fmt: skip
    return out


# (a) yellow catches the column half across ------------------------------------------------------
def yellow_scenario():
    def setup(conn):
        conn.trafficlight.setPhase("C", WE_GREEN)
        conn.trafficlight.setPhaseDuration("C", 1000.0)

    def hook(conn, rec, k):
        link = rec.links[0]
        lead = rec.front[-1][0]
        if (
            "yellow_step" not in rec.marks
            and np.isfinite(lead[0])
            and (rec.line.project(shapely.Point(*lead)) > link.stop_m + 1.0)
        ):
            conn.trafficlight.setPhase("C", WE_YELLOW)  # 3 s yellow, then 23 s red
            rec.marks["yellow_step"] = len(rec.t) - 1
        if "yellow_step" in rec.marks and "green_step" not in rec.marks:
            if conn.trafficlight.getPhase("C") == WE_GREEN:
                rec.marks["green_step"] = len(rec.t) - 1

    return Scenario("yellow", CROSS, ("W2C", "C2E"), 1, (90, 80, 70, 60), 56.0,
                    setup=setup, hook=hook)  # fmt: skip


def check_yellow(rec) -> list[Check]:
    out = common_checks(rec)
    a = rec.arrays()
    link = rec.links[0]
    ky = rec.marks.get("yellow_step")
    kg = rec.marks.get("green_step", len(rec.t))
    if ky is None:
        return [*out, Check("the signal turned yellow with the leader past the line", False,
                            "never triggered")]  # fmt: skip
    p, v = a["prog"][ky], a["speed"][ky]
    past = p > link.stop_m
    # could stop at the vType's decel after one step's reaction: those must
    can_stop = (link.stop_m - p) > v * STEP_S + v**2 / (2 * DECEL_MPS2)
    out.append(Check("set-up: leader past the line, some car can stop at yellow",
                     bool(past[0] and can_stop.any()),
                     f"at t={a['t'][ky]:.1f} s fronts to the line "
                     + ", ".join(f"{link.stop_m - x:.1f}" for x in p) + " m, speeds "
                     + ", ".join(f"{x:.1f}" for x in v) + " m/s"))  # fmt: skip
    worst = -np.inf
    for k in np.flatnonzero(can_stop):
        worst = max(worst, float(np.nanmax(a["prog"][ky:kg, k])) - link.stop_m)
    out.append(Check("cars that could stop stay before the stop line until green", worst <= 0.1,
                     f"furthest front {worst:+.2f} m past the line"))  # fmt: skip
    red = [(i, k) for i, k in entries(rec, link) if rec.states[i - 1][0] in "r"]
    out.append(
        Check(
            "no car enters the junction on red",
            not red,
            f"{len(red)} entries on red"
            + (f" (first {CARS[red[0][1]]} at t={a['t'][red[0][0]]:.1f} s)" if red else ""),
        )
    )
    late = []
    for k in np.flatnonzero(past):
        out_at = np.flatnonzero(a["prog"][ky:, k] - LENGTH_M > link.exit_m)
        late.append((CARS[k], a["t"][ky + out_at[0]] - a["t"][ky] if out_at.size else np.inf))
    out.append(Check("cars past the line clear the junction within 6 s",
                     all(s <= 6 for _, s in late),
                     ", ".join(f"{v} {s:.1f} s" for v, s in late)))  # fmt: skip
    out.append(no_standing_check(rec))
    out += column_at_end(rec, link)
    return out


# (b) pedestrians on the exit crossing ---------------------------------------------------------
PED_CROSSING = ":C_c1"  # over the E arm, the right turn S2C -> C2E's exit


def pedestrian_scenario():
    def setup(conn):
        conn.trafficlight.setPhase("C", NS_GREEN)  # the right turn 'g', the E crossing green
        conn.trafficlight.setPhaseDuration("C", 1000.0)
        end = conn.lane.getLength("E2C_0")  # E2C ends at C
        for k in range(8):  # both ways, one each way every 2 s from t = 0 to 14 s
            north, south = f"ped.n{k}", f"ped.s{k}"
            conn.person.add(north, "C2E", pos=1.0, depart=2.0 * k)
            conn.person.appendWalkingStage(north, ["C2E", "E2C"], arrivalPos=end - 2.0)
            conn.person.add(south, "E2C", pos=end - 1.0, depart=2.0 * k + 1.0)
            conn.person.appendWalkingStage(south, ["E2C", "C2E"], arrivalPos=2.0)

    return Scenario("pedestrians", CROSS, ("S2C", "C2E"), 1, (105, 95, 85, 75), 50.0,
                    setup=setup, crossing=PED_CROSSING)  # fmt: skip


def check_pedestrians(rec) -> list[Check]:
    out = common_checks(rec)
    a = rec.arrays()
    busy = np.array([bool(x) for x in rec.on_crossing])
    on = np.flatnonzero(busy)
    # one unbroken stretch from before the leader could reach the line (at 8 m/s), then none:
    # a car that waits at the line for it never meets a person stepping on after it entered
    one = on.size > 0 and on[-1] - on[0] + 1 == on.size
    out.append(Check("set-up: persons on the exit crossing in one stretch, from before the cars "
                     "arrive", bool(one and a["t"][on[0]] < 5.0),
                     f"occupied {a['t'][on[0]]:.1f}..{a['t'][on[-1]]:.1f} s" if on.size
                     else "never occupied"))  # fmt: skip
    enter = a["inside"][1:] & ~a["inside"][:-1] & a["present"][:-1]
    bad = [(i + 1, k) for i, k in zip(*np.nonzero(enter)) if busy[i + 1]]
    out.append(
        Check(
            "no car enters the junction while a person is on the exit crossing",
            not bad,
            f"{len(bad)} entries"
            + (f" (first {CARS[bad[0][1]]} at t={a['t'][bad[0][0]]:.1f} s)" if bad else ""),
        )
    )
    out.append(no_standing_check(rec))
    _, _, persons = gaps(rec)
    out.append(Check("no car within 0.5 m of a person", persons >= 0.5, f"least {persons:.2f} m"))
    out.append(across(rec, rec.links[0], "all four through the turn by the end"))
    return out


# (c) a queue beyond the junction ------------------------------------------------------------
QUEUE_RELEASE_S = 25.0


def queue_scenario():
    def setup(conn):
        conn.trafficlight.setPhase("C", WE_GREEN)
        conn.trafficlight.setPhaseDuration("C", 1000.0)
        conn.route.add("queue_route", ["C2E"])
        for lane in (1, 2):  # both exit lanes: no room for a 4.5 m car after the junction
            for j, pos in enumerate((6.5, 13.5, 20.5)):
                vid = f"queue.{lane}{j}"
                conn.vehicle.add(
                    vid,
                    "queue_route",
                    typeID=VTYPE,
                    depart="now",
                    departLane=str(lane),
                    departPos=str(pos),
                    departSpeed="0",
                )
                conn.vehicle.setStop(vid, "C2E", pos=pos, laneIndex=lane,
                                     duration=QUEUE_RELEASE_S)  # fmt: skip

    return Scenario("queue", CROSS, ("W2C", "C2E"), 1, (100, 90, 80, 70), 50.0, setup=setup)


def check_queue(rec) -> list[Check]:
    out = common_checks(rec)
    a = rec.arrays()
    exit_lanes = ("C2E_1", "C2E_2")
    need = LENGTH_M + 1.0
    no_room = np.array([
        all(any(ln == lane and rear < need for ln, rear in st.values()) for lane in exit_lanes)
        for st in rec.stand_other
    ])  # fmt: skip
    out.append(Check("set-up: no room after the junction at first, room later",
                     bool(no_room[:50].all() and not no_room[-1]),
                     f"no room for {no_room.sum() * STEP_S:.1f} s"))  # fmt: skip
    enter = a["inside"][1:] & ~a["inside"][:-1] & a["present"][:-1]
    bad = [(i + 1, k) for i, k in zip(*np.nonzero(enter)) if no_room[i + 1]]
    inside_blocked = a["inside"] & no_room[:, None]
    out.append(
        Check(
            "no car enters (or is inside) the junction while there is no room",
            not bad and not inside_blocked.any(),
            f"{len(bad)} entries, {inside_blocked.sum() * STEP_S:.1f} car-s inside",
        )
    )
    out.append(no_standing_check(rec))
    out.append(across(rec, rec.links[0]))
    return out


# (d) the end of the route -------------------------------------------------------------------
def end_scenario():
    def setup(conn):
        conn.trafficlight.setPhase("C", WE_GREEN)
        conn.trafficlight.setPhaseDuration("C", 1000.0)

    return Scenario("end", CROSS, ("W2C", "C2E"), 1, (120, 110, 100, 90), 50.0, setup=setup)


def check_end(rec) -> list[Check]:
    out = common_checks(rec)
    a = rec.arrays()
    decel = route_decel(rec)
    worst = float(np.nanmax(decel)) if np.isfinite(decel).any() else 0.0
    out.append(Check("deceleration (0.5 s windows) within decel + 10 %",
                     worst <= 1.1 * DECEL_MPS2, f"hardest {worst:.2f} m/s2"))  # fmt: skip
    over = float(np.nanmax(a["prog"])) - rec.line.length
    out.append(Check("no front past the end of the last lane", over <= 0.05,
                     f"furthest front {over:+.2f} m from the end"))  # fmt: skip
    out.append(Check("all four arrive (getArrivedIDList) within the run",
                     set(rec.arrived) == set(CARS),
                     ", ".join(f"{v} {rec.arrived[v]:.1f} s" for v in CARS if v in rec.arrived)
                     + f" ({len(rec.arrived)} of 4)"))  # fmt: skip
    warns = emergency_warnings(rec)
    out.append(
        Check("no SUMO emergency-braking warning for the cars", not warns, f"{len(warns)} warnings")
    )
    return out


# (d') the route ends at a parking area ------------------------------------------------------
PARKING = NETS / "parking.add.xml"
PARKING_M = (60.0, 100.0)  # the parking area on C2E_1, from its start


def parking_scenario():
    """The four cars each have a stop in the parking area on C2E_1 (60-100 m); the column's
    route W2C C2E goes on to the lane's end."""

    def setup(conn):
        conn.trafficlight.setPhase("C", WE_GREEN)
        conn.trafficlight.setPhaseDuration("C", 1000.0)

    def hook(conn, rec, k):
        if k == 0:
            return
        parked = {}
        for v in CARS:
            if v in conn.vehicle.getIDList():
                stops = conn.vehicle.getStops(v, 1)  # the next (or current) stop
                where = stops[0].stoppingPlaceID if stops else ""
                parked[v] = (conn.vehicle.isStoppedParking(v), where,
                             conn.vehicle.getLanePosition(v))  # fmt: skip
        rec.marks["parked"] = parked

    def stop(conn, vid):
        conn.vehicle.setParkingAreaStop(vid, "pa", duration=1000.0)

    return Scenario("parking", CROSS, ("W2C", "C2E"), 1, (120, 110, 100, 90), 40.0,
                    setup=setup, hook=hook, additional=PARKING, cars_setup=stop)  # fmt: skip


def check_parking(rec) -> list[Check]:
    out = common_checks(rec)
    decel = route_decel(rec)
    worst = float(np.nanmax(decel)) if np.isfinite(decel).any() else 0.0
    out.append(Check("deceleration (0.5 s windows) within decel + 10 %",
                     worst <= 1.1 * DECEL_MPS2, f"hardest {worst:.2f} m/s2"))  # fmt: skip
    parked = rec.marks.get("parked", {})
    inside = {v for v, (p, where, pos) in parked.items()
              if p and where == "pa" and PARKING_M[0] <= pos <= PARKING_M[1] + 0.1}  # fmt: skip
    seen = ", ".join(f"{v} {'parked' if p else 'not parked'} ({where or '-'}) at {pos:.1f} m"
                     for v, (p, where, pos) in sorted(parked.items()))  # fmt: skip
    out.append(Check("all four parked in the parking area at the end", inside == set(CARS), seen))
    warns = emergency_warnings(rec)
    out.append(
        Check("no SUMO emergency-braking warning for the cars", not warns, f"{len(warns)} warnings")
    )
    return out


# (e) the lane shift --------------------------------------------------------------------------
MAX_CURVATURE = math.tan(MAX_STEER_RAD) / WHEELBASE_M


def shift_scenario():
    return Scenario("shift", SHIFT, ("W2E",), 0, (100, 90, 80, 70), 22.0, junctions=())


def car_like_checks(rec, curvature=True) -> list[Check]:
    m = motion(rec)
    out = []
    if curvature:
        c = m["curvature"]
        worst = float(np.nanmax(c)) if np.isfinite(c).any() else 0.0
        out.append(
            Check(
                "rear-axle curvature within tan(35 deg)/2.7 m + 5 %",
                worst <= 1.05 * MAX_CURVATURE,
                f"largest {worst:.3f} 1/m (limit {1.05 * MAX_CURVATURE:.3f})",
            )
        )
    s = m["slip_deg"]
    worst = float(np.nanmax(s)) if np.isfinite(s).any() else 0.0
    n_bad = int(np.sum(s > 5.0))
    out.append(
        Check(
            "rear-axle slip <= 5 deg above 0.5 m/s",
            worst <= 5.0,
            f"largest {worst:.1f} deg, {n_bad} samples over 5",
        )
    )
    return out


def check_shift(rec) -> list[Check]:
    out = common_checks(rec) + car_like_checks(rec)
    a = rec.arrays()
    past = a["rear"][-1, :, 0]
    out.append(
        Check(
            "all four past the shift by the end (rear axle x > 160)",
            bool(np.all(past > 160.0)),
            "rear axle x " + ", ".join(f"{x:.0f}" for x in past),
        )
    )
    return out


# (f) a double-parked car -----------------------------------------------------------------------
DOUBLE_PARKED_POS = 100.0  # its front on W2C lane 1 (the platoon's lane)


def double_parked_scenario():
    def setup(conn):
        conn.trafficlight.setPhase("C", WE_GREEN)
        conn.trafficlight.setPhaseDuration("C", 1000.0)
        conn.route.add("dp_route", ["W2C", "C2E"])
        conn.vehicle.add(
            "double_parked",
            "dp_route",
            typeID=VTYPE,
            depart="now",
            departLane="1",
            departPos=str(DOUBLE_PARKED_POS),
            departSpeed="0",
        )
        conn.vehicle.setStop(
            "double_parked", "W2C", pos=DOUBLE_PARKED_POS, laneIndex=1, duration=100000.0
        )  # on the lane: not parking="true"

    return Scenario("double_parked", CROSS, ("W2C", "C2E"), 1, (40, 30, 20, 10), 30.0,
                    setup=setup)  # fmt: skip


def check_double_parked(rec) -> list[Check]:
    out = common_checks(rec) + car_like_checks(rec, curvature=False)
    a = rec.arrays()
    m = motion(rec)
    back = np.nan_to_num(-m["along_mps"], nan=-np.inf)
    out.append(Check("no reversing (rear axle backwards > 0.1 m/s)", bool(np.all(back <= 0.1)),
                     f"fastest backwards {max(0.0, float(back.max())):.2f} m/s, "
                     f"{int(np.sum(back > 0.1))} samples"))  # fmt: skip
    rear_of_parked = DOUBLE_PARKED_POS - LENGTH_M  # W2C starts the route at arc 0
    lead = float(np.nanmax(a["prog"][:, 0]))
    out.append(Check("the leader comes within 15 m of the parked car (waits behind or passes)",
                     lead >= rear_of_parked - 15.0,
                     f"leader's front reached {lead:.1f} m (parked car's rear at "
                     f"{rear_of_parked:.1f} m)"))  # fmt: skip
    return out


# (g) giving way on a minor road -------------------------------------------------------------
STREAM_UNTIL_S = 24.0  # major-road cars depart every STREAM_EVERY_S until then
STREAM_EVERY_S = 3.0


def yield_scenario():
    """The column crosses a major road (W-E, priority) from the minor one (S2C -> C2N, links
    'm') while SUMO's own cars stream along the major road, one every 3 s at 13.89 m/s, for
    24 s; then the road is free."""

    def setup(conn):
        conn.route.add("major_route", ["W2C", "C2E"])
        t = 0.0
        while t < STREAM_UNTIL_S:
            conn.vehicle.add(f"major.{int(t * 10)}", "major_route", depart=str(t),
                             departSpeed="max", departPos="0")  # fmt: skip
            t += STREAM_EVERY_S

    def hook(conn, rec, k):
        worst = rec.marks.setdefault("major_accel", [])
        acc = [conn.vehicle.getAcceleration(v) for v in conn.vehicle.getIDList()
               if v.startswith("major.")]  # fmt: skip
        worst.append(min(acc, default=0.0))
        # the major-road cars' rectangles in the junction box, for the post-encroachment time
        shape = rec.junction_shapes[0]
        rects = {}
        for v in conn.vehicle.getIDList():
            if v.startswith("major."):
                r = _rect(*conn.vehicle.getPosition(v), conn.vehicle.getAngle(v),
                          conn.vehicle.getLength(v), conn.vehicle.getWidth(v))  # fmt: skip
                if r.intersects(shape):
                    rects[v] = r
        rec.marks.setdefault("major_rects", []).append(rects)

    return Scenario("yield", YIELD, ("S2C", "C2N"), 0, (100, 90, 80, 70), 50.0,
                    setup=setup, hook=hook)  # fmt: skip


MIN_PET_S = 1.0  # the post-encroachment time a minor-road car leaves (SUMO's jmTimegapMinor)
# half the major-road cars' decel (4.5): a car that enters in front of one must not make it
# brake hard (SUMO's own minor-road drivers make it brake at most 2.05 m/s2 here)
MAJOR_BRAKE_MPS2 = 2.25


def post_encroachment_s(rec) -> float:
    """The least post-encroachment time between a controlled car and a major-road car in the
    junction: over every place in the junction box that both covered (their rectangles by
    SUMO's poses overlap, at different steps), the time between the one leaving it and the
    other reaching it (a traffic engineer's surrogate measure of a near miss; inf when they
    never shared a place)."""
    shape = rec.junction_shapes[0]
    cars = []  # (step, car rectangle) in the junction box
    for k, (fr, ang) in enumerate(zip(rec.front, rec.angle)):
        for c in range(len(CARS)):
            if np.isfinite(fr[c, 0]):
                r = _rect(fr[c, 0], fr[c, 1], ang[c], LENGTH_M, WIDTH_M)
                if r.intersects(shape):
                    cars.append((k, r))
    major: dict[str, list] = {}
    for k, rects in enumerate(rec.marks.get("major_rects", [])):
        for v, r in rects.items():
            major.setdefault(v, []).append((k, r))
    best = np.inf
    for k, r in cars:
        for path in major.values():
            steps = np.array([j for j, _ in path])
            hit = shapely.intersects(r, np.array([g for _, g in path], dtype=object))
            if hit.any():
                best = min(best, float(np.abs(np.asarray(rec.t)[steps[hit]] - rec.t[k]).min()))
    return best


def check_yield(rec) -> list[Check]:
    out = common_checks(rec)
    pet = post_encroachment_s(rec)
    out.append(Check(f"post-encroachment time with major-road cars >= {MIN_PET_S:g} s",
                     pet >= MIN_PET_S, f"least {pet:.2f} s"))  # fmt: skip
    accel = np.asarray(rec.marks.get("major_accel", [0.0]))
    hardest = -float(accel.min())
    out.append(Check(f"no major-road car brakes harder than {MAJOR_BRAKE_MPS2:g} m/s2",
                     hardest <= MAJOR_BRAKE_MPS2, f"hardest {hardest:.2f} m/s2"))  # fmt: skip
    out.append(no_standing_check(rec))
    out.append(across(rec, rec.links[0], "all four across once the major road is free"))
    return out


# (h) a long vehicle beside the column through a bend --------------------------------------------
BUS_LENGTH_M, BUS_WIDTH_M, BUS_SPEED_MPS = 16.0, 2.55, 11.0
BUS_DEPART_M = 30.0  # its front on lane 1 at the start


def bus_scenario(depart_pos):
    """A 16 m bus overtakes the column in the next lane (lane 1) through the shift's two bends.
    SUMO turns a vehicle to the line from its back to its front, both on its lanes, so past
    the second bend the bus's body cuts across lane 0 (by about 0.5 m, SUMO's own poses), as a
    real long vehicle's off-tracking does; SUMO itself sees no collision (other lane)."""

    def setup(conn):
        conn.vehicletype.copy("DEFAULT_VEHTYPE", "bus")
        conn.vehicletype.setLength("bus", BUS_LENGTH_M)
        conn.vehicletype.setWidth("bus", BUS_WIDTH_M)
        conn.vehicletype.setMaxSpeed("bus", BUS_SPEED_MPS)
        conn.vehicle.add("bus", "rules_route", typeID="bus", depart="now", departLane="1",
                         departPos=str(depart_pos), departSpeed="max")  # fmt: skip
        conn.vehicle.setLaneChangeMode("bus", 0)

    return Scenario("bus", SHIFT, ("W2E",), 0, (100, 90, 80, 70), 22.0, junctions=(),
                    setup=setup)  # fmt: skip


def check_bus(rec) -> list[Check]:
    out = common_checks(rec) + car_like_checks(rec, curvature=False)
    a = rec.arrays()
    past = a["rear"][-1, :, 0]
    out.append(Check("all four past the shift by the end (rear axle x > 160)",
                     bool(np.all(past > 160.0)),
                     "rear axle x " + ", ".join(f"{x:.0f}" for x in past)))  # fmt: skip
    return out


RULES = {
    "yellow": (yellow_scenario, check_yellow),
    "pedestrians": (pedestrian_scenario, check_pedestrians),
    "queue": (queue_scenario, check_queue),
    "end": (end_scenario, check_end),
    "parking": (parking_scenario, check_parking),
    "shift": (shift_scenario, check_shift),
    "double_parked": (double_parked_scenario, check_double_parked),
    "yield": (yield_scenario, check_yield),
    "bus": (lambda: bus_scenario(BUS_DEPART_M), check_bus),
}


def probe(rule: str, driver: str, log_dir: Path):
    make, check = RULES[rule]
    rec = run(make(), driver, log_dir)
    return rec, check(rec)


def main(argv=None) -> int:
    """Print every rule's verdicts for the given drivers (default both)."""
    import tempfile
    import time

    args = sys.argv[1:] if argv is None else argv
    drivers = [a for a in args if a in ("sumo", "platoon")] or ["sumo", "platoon"]
    rules = [a for a in args if a in RULES] or list(RULES)
    with tempfile.TemporaryDirectory() as tmp:
        for driver in drivers:
            for rule in rules:
                c0 = time.process_time()
                _, checks = probe(rule, driver, Path(tmp))
                cpu = time.process_time() - c0
                verdict = "PASS" if all(c.ok for c in checks) else "FAIL"
                print(f"== {rule} / {driver}: {verdict} ({cpu:.1f} s CPU)")
                for c in checks:
                    print("   ", c)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
