"""What a platoon senses in SUMO besides its own vehicles, as the core's :class:`Obstacles`.

Other vehicles (moving or parked) and SUMO's filled polygons become rectangles, persons on
foot become circles; the scenario's own obstacles are added to them (and to SUMO, as polygons
that sumo-gui draws). Only what some agent may sense is kept.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import shapely

from ..core.model import Obstacles
from ..core.neighbours import obstacle_candidates
from .api import (
    CMD_GET_PERSON_VARIABLE,
    CMD_GET_VEHICLE_VARIABLE,
    VAR_ANGLE,
    VAR_POSITION,
    VAR_SPEED,
    VAR_STOPSTATE,
    VAR_VEHICLE,
    sumo_exceptions,
)
from .conventions import INVALID_M, front_to_centre

SCENARIO_POLYGON_PREFIX = "rect_platoon:"  # polygons the bridge adds for scenario obstacles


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


@dataclass
class _Seen:
    """What the bridge keeps of a SUMO object between steps."""

    length_m: float
    width_m: float
    extra: dict = field(default_factory=dict)


_VEHICLE_VARS = (VAR_POSITION, VAR_ANGLE, VAR_SPEED, VAR_STOPSTATE)
_PERSON_VARS = (VAR_POSITION, VAR_ANGLE, VAR_SPEED, VAR_VEHICLE)
_PARKING = 2  # the stop-state bit of a parking vehicle (traci's isStoppedParking)


class NetworkContext:
    """Every vehicle on a lane and every person of the network in two results a step.

    Two context subscriptions, each on a junction (a junction is never removed, so no user
    action can make SUMO's next step raise, as a removed ego vehicle does with libsumo), whose
    range covers the whole network: SUMO's own R-tree search then returns every vehicle on
    a lane or parked beside one, and every person on an edge (riding ones with their vehicle),
    with the variables the obstacles need. Measured with SUMO 1.28: the values equal the
    getters' (tests/test_gathering.py); vehicles off every lane (moved with keepRoute=2) are
    never in a context result, so the caller reads those with the getters.

    Returns None from :meth:`open` when the network has fewer than two junctions.
    """

    def __init__(self, conn, vehicle_ego: str, person_ego: str, range_m: float):
        self.conn = conn
        self.egos = {CMD_GET_VEHICLE_VARIABLE: vehicle_ego, CMD_GET_PERSON_VARIABLE: person_ego}
        self.range_m = range_m
        for domain in self.egos:
            self._subscribe(domain)

    @classmethod
    def open(cls, conn) -> "NetworkContext | None":
        junctions = [j for j in conn.junction.getIDList() if not j.startswith(":")]
        if len(junctions) < 2:
            return None
        (x0, y0), (x1, y1) = conn.simulation.getNetBoundary()
        # from a junction inside the boundary, its diagonal reaches every lane; the margin
        # covers vehicles parked beside a lane at the network's edge
        return cls(conn, junctions[0], junctions[-1], math.hypot(x1 - x0, y1 - y0) + 1000.0)

    def _subscribe(self, domain):
        variables = _VEHICLE_VARS if domain == CMD_GET_VEHICLE_VARIABLE else _PERSON_VARS
        self.conn.junction.subscribeContext(self.egos[domain], domain, self.range_m, variables)

    def results(self, domain) -> dict:
        """{ID: {variable: value}} as of SUMO's last step."""
        found = self.conn.junction.getContextSubscriptionResults(self.egos[domain])
        if not found:
            # empty, or gone: another Platoon on the same junction closed and unsubscribed it
            self._subscribe(domain)
            found = self.conn.junction.getContextSubscriptionResults(self.egos[domain])
        return found or {}

    def close(self) -> None:
        for domain, ego in self.egos.items():
            try:
                self.conn.junction.unsubscribeContext(ego, domain, self.range_m)
            except sumo_exceptions():
                pass


@dataclass
class _Rows:
    """Obstacles of one kind as arrays: rows (k, 5) rectangles or (k, 3) circles."""

    rows: np.ndarray
    velocity: np.ndarray
    ids: list
    sources: list


class Surroundings:
    """The obstacles around a platoon in one SUMO simulation, gathered each step.

    It keeps what does not change between steps: each vehicle's and person's size, each
    polygon's rectangle (polygons do not move).

    Parameters
    ----------
    conn : the started connection (libsumo or traci).
    static : scenario obstacles (static or constant-velocity, in the core's convention);
        added to SUMO as polygons so that sumo-gui shows them.
    polygon_obstacles : whether SUMO's own polygons are obstacles; ``polygon_types`` restricts
        them to those types.
    read : how vehicles and persons are read: "context" (two context subscriptions covering
        the network, :class:`NetworkContext`, plus the getters for vehicles off every lane)
        or "calls" (the getters for every vehicle and person). Both give the same obstacles
        (tests/test_gathering.py); "context" makes two calls a step instead of four or five
        per vehicle and person, and no ``person.getIDList`` (which walks every person SUMO
        has loaded, departed or not). "context" falls back to "calls" on a network with
        fewer than two junctions.
    """

    def __init__(
        self, conn, static: Obstacles, polygon_obstacles=True, polygon_types=None, read="context"
    ):
        if read not in ("context", "calls"):
            raise ValueError(f"read: expected 'context' or 'calls', got {read!r}")
        self.conn = conn
        self.static = static
        self.polygon_obstacles = polygon_obstacles
        self.polygon_types = None if polygon_types is None else set(polygon_types)
        self._vehicles: dict[str, _Seen] = {}
        self._persons: dict[str, _Seen] = {}
        self._polygons: dict[str, tuple] = {}
        self.add_scenario_polygons(self.static)
        self.context = NetworkContext.open(conn) if read == "context" else None

    def close(self) -> None:
        """End the context subscriptions (call before the connection closes)."""
        if self.context is not None:
            self.context.close()
            self.context = None

    def gather(self, others, q, reach, t) -> Obstacles:
        """Everything an agent may sense: the vehicles ``others`` (parked or moving), persons,
        polygons, the scenario's obstacles at time ``t``. Only those within some agent's
        sensing range ``reach`` (one per row of the centre poses ``q``) are kept."""
        rects = [self._vehicle_rows(others)]
        circles = [self._person_rows()]
        if self.polygon_obstacles:
            polygons = self._read_polygons()
            rects.append(
                _Rows(
                    np.asarray(list(polygons.values()), dtype=float).reshape(-1, 5),
                    np.zeros((len(polygons), 2)),
                    list(polygons),
                    ["polygon"] * len(polygons),
                )
            )
        s = self.static.advanced(t)  # itself when nothing moves
        if s is not self.static:
            self.add_scenario_polygons(s)
        rects.append(_Rows(s.rects, s.rect_velocity, list(s.rect_ids), list(s.rect_sources)))
        circles.append(
            _Rows(s.circles, s.circle_velocity, list(s.circle_ids), list(s.circle_sources))
        )
        r, c = _joined(rects, 5), _joined(circles, 3)
        keep_r = _near(q, reach, r.rows, True)
        keep_c = _near(q, reach, c.rows, False)
        pick = lambda seq, keep: [x for x, k in zip(seq, keep) if k]  # noqa: E731
        return Obstacles(
            r.rows[keep_r],
            c.rows[keep_c],
            tuple(pick(r.ids, keep_r)),
            tuple(pick(c.ids, keep_c)),
            tuple(pick(r.sources, keep_r)),
            tuple(pick(c.sources, keep_c)),
            rect_velocity=r.velocity[keep_r],
            circle_velocity=c.velocity[keep_c],
        )

    # ----- vehicles and persons -----------------------------------------------------------
    def _vehicle_size(self, vid) -> _Seen:
        seen = self._vehicles.get(vid)
        if seen is None:
            seen = _Seen(self.conn.vehicle.getLength(vid), self.conn.vehicle.getWidth(vid))
            self._vehicles[vid] = seen
        return seen

    def _person_size(self, pid) -> _Seen:
        seen = self._persons.get(pid)
        if seen is None:
            seen = _Seen(self.conn.person.getLength(pid), self.conn.person.getWidth(pid))
            seen.extra["radius_m"] = math.hypot(seen.length_m, seen.width_m) / 2
            self._persons[pid] = seen
        return seen

    def _vehicle_rows(self, others) -> _Rows:
        """The vehicles ``others`` as rectangles with their velocities: those in the context
        result from it, the rest (off every lane) with the getters."""
        found = self.context.results(CMD_GET_VEHICLE_VARIABLE) if self.context else {}
        ids = [vid for vid in found if vid in others]
        rows = [found[v] for v in ids]
        front = [r[VAR_POSITION] for r in rows]
        angle = [r[VAR_ANGLE] for r in rows]
        parked = [(r[VAR_STOPSTATE] & _PARKING) == _PARKING for r in rows]
        speed = [0.0 if p else r[VAR_SPEED] for r, p in zip(rows, parked)]
        vehicle = self.conn.vehicle
        for vid in [v for v in others if v not in found] if found else others:
            fx, fy = vehicle.getPosition(vid)
            if fx == INVALID_M:
                continue  # off-road and not moved in the last step: not in the network now
            is_parked = vehicle.isStoppedParking(vid)
            ids.append(vid)
            front.append((fx, fy))
            angle.append(vehicle.getAngle(vid))
            parked.append(is_parked)
            speed.append(0.0 if is_parked else vehicle.getSpeed(vid))
        sizes = [self._vehicle_size(v) for v in ids]
        length = np.array([s.length_m for s in sizes], dtype=float)
        width = np.array([s.width_m for s in sizes], dtype=float)
        front_a = np.array(front, dtype=float).reshape(-1, 2)
        x, y, h = front_to_centre(front_a[:, 0], front_a[:, 1], np.array(angle, float), length)
        v = np.asarray(speed, dtype=float)
        return _Rows(
            np.column_stack([x, y, h, length, width]),
            np.column_stack([v * np.cos(h), v * np.sin(h)]),
            ids,
            ["parked" if p else "vehicle" for p in parked],
        )

    def _person_rows(self) -> _Rows:
        """Persons on foot as circles (a riding one is inside its vehicle)."""
        if self.context is not None:
            found = self.context.results(CMD_GET_PERSON_VARIABLE)
            ids = [pid for pid, r in found.items() if not r[VAR_VEHICLE]]
            rows = [found[p] for p in ids]
            front = [r[VAR_POSITION] for r in rows]
            angle = [r[VAR_ANGLE] for r in rows]
            speed = [r[VAR_SPEED] for r in rows]
        else:
            person = self.conn.person
            ids = [pid for pid in person.getIDList() if not person.getVehicle(pid)]
            front = list(map(person.getPosition, ids))
            angle = list(map(person.getAngle, ids))
            speed = list(map(person.getSpeed, ids))
        sizes = [self._person_size(p) for p in ids]
        front_a = np.array(front, dtype=float).reshape(-1, 2)
        length = np.array([s.length_m for s in sizes], dtype=float)
        x, y, h = front_to_centre(front_a[:, 0], front_a[:, 1], np.array(angle, float), length)
        v = np.asarray(speed, dtype=float)
        radius = np.array([s.extra["radius_m"] for s in sizes], dtype=float)
        return _Rows(
            np.column_stack([x, y, radius]),
            np.column_stack([v * np.cos(h), v * np.sin(h)]),
            ids,
            ["pedestrian"] * len(ids),
        )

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

    def add_scenario_polygons(self, obstacles: Obstacles) -> None:
        """Scenario obstacles appear in SUMO as polygons, so that sumo-gui draws them."""
        from ..core.geometry import vertices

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


def _joined(parts: list[_Rows], width: int) -> _Rows:
    return _Rows(
        np.concatenate([np.asarray(p.rows, dtype=float).reshape(-1, width) for p in parts]),
        np.concatenate([np.asarray(p.velocity, dtype=float).reshape(-1, 2) for p in parts]),
        [i for p in parts for i in p.ids],
        [x for p in parts for x in p.sources],
    )


def _near(q, reach, obstacles, rects: bool) -> np.ndarray:
    """Which obstacles (rows of rectangles or circles) some agent may sense (a k-d tree
    search, no agents x obstacles array)."""
    keep = np.zeros(len(obstacles), dtype=bool)
    if len(obstacles) and len(q):
        _, ok = obstacle_candidates(q, reach, obstacles, rects)
        keep[ok] = True
    return keep
