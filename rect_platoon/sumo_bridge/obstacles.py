"""What a platoon senses in SUMO besides its own vehicles, as the core's :class:`Obstacles`.

Other vehicles (moving or parked) and SUMO's filled polygons become rectangles, persons on
foot become circles; the scenario's own obstacles are added to them (and to SUMO, as polygons
that sumo-gui draws). Only what some agent may sense is kept.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from itertools import chain

import numpy as np
import shapely

from ..core.model import Obstacles
from ..core.neighbours import obstacle_candidates
from .api import (
    CMD_GET_PERSON_VARIABLE,
    VAR_ANGLE,
    VAR_POSITION,
    VAR_SPEED,
    VAR_VEHICLE,
    direct,
    sumo_exceptions,
)
from .conventions import INVALID_M, front_to_centre

SCENARIO_POLYGON_PREFIX = "rect_platoon:"  # polygons the bridge adds for scenario obstacles
# A vehicle longer than this is watched for its swing through bends (Choice: a bus or a truck;
# a 4.5-5 m car swings by at most L^2 kappa / 8 = 0.6 m at a car's tightest turn, within the
# lanes' margins): SUMO turns a vehicle to the line from its back to its front, both on its
# lanes (measured: a 16 m bus's getAngle 21 degrees where its front's lane points 82), so its
# body cuts the inside of a bend as a real long vehicle's does (off-tracking)
LONG_VEHICLE_M = 7.0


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


_PERSON_VARS = (VAR_POSITION, VAR_ANGLE, VAR_SPEED, VAR_VEHICLE)
# how much further a person's context reaches than the agents' sensing ranges: a person's
# front (its position) lies within half its length of its centre, and its circle reaches
# half its diagonal further (0.3 m for SUMO's default pedestrian); what is left is slack for
# the platoon moving between steps, so that the subscription is renewed rarely
PERSON_MARGIN_M = 10.0


class PersonContext:
    """Every person within range of the platoon in one result a step.

    A context subscription for persons on a point of interest that the bridge adds and moves
    with the platoon (a POI, not a vehicle: SUMO would drop a vehicle's subscription when the
    vehicle leaves, and with libsumo raise in the next step when the user removed it). Its
    range covers every agent's sensing range plus :data:`PERSON_MARGIN_M` from where the POI
    stood in SUMO's last step; when the platoon has moved too far from it (or its ranges
    shrank to less than half), the subscription is renewed at once (SUMO answers a new
    subscription straight away). SUMO's result holds each
    person on an edge whose position is within range, a riding one too (with its vehicle).
    This replaces ``person.getIDList``, which walks every person SUMO has loaded (departed or
    not: 1500-3600 of them in fokr_bs_demo) and then one call per person and value.
    """

    def __init__(self, conn, poi_id: str):
        self.conn = conn
        self.poi_id = poi_id
        self.range_m = 0.0
        self._at: np.ndarray | None = None

    def results(self, q, reach) -> dict:
        """{person ID: {variable: value}} for the persons some agent (centre poses ``q``,
        sensing ranges ``reach``) may sense, and a few more."""
        poi = self.conn.poi
        if self._at is None and not self.conn.person.getIDCount():
            # SUMO has no person at all, walking or yet to depart (a network without
            # pedestrians): no subscription until one is there (its range search cost about
            # 0.1 ms a step at N = 1000)
            return {}
        if self._at is None:
            self._at = q[:, :2].mean(axis=0)
            poi.add(self.poi_id, *map(float, self._at), (0, 0, 0, 0), poiType="rect_platoon")
        need = float((np.hypot(*(q[:, :2] - self._at).T) + reach).max()) + PERSON_MARGIN_M
        if not need <= self.range_m <= 2 * need + PERSON_MARGIN_M:  # too short, or too long
            self.range_m = need + PERSON_MARGIN_M
            poi.subscribeContext(self.poi_id, CMD_GET_PERSON_VARIABLE, self.range_m, _PERSON_VARS)
        found = poi.getContextSubscriptionResults(self.poi_id) or {}
        # where SUMO's next step finds the persons from
        self._at = q[:, :2].mean(axis=0)
        poi.setPosition(self.poi_id, *map(float, self._at))
        return found

    def close(self) -> None:
        if self._at is None:
            return
        try:
            self.conn.poi.unsubscribeContext(self.poi_id, CMD_GET_PERSON_VARIABLE, self.range_m)
            self.conn.poi.remove(self.poi_id)
        except sumo_exceptions():
            pass
        self._at = None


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
    read : how persons are read: "context" (:class:`PersonContext`) or "calls"
        (``person.getIDList`` and the getters). Both give the same obstacles
        (tests/test_gathering.py).

    Vehicles are read with one call each (getPosition) and the rest only for those near
    enough (:meth:`_vehicle_rows`). Not a context subscription: SUMO's would cost more inside
    ``simulationStep`` than it saves and never holds vehicles off every lane (measured with
    SUMO 1.28 in fokr_bs_demo: a network-wide context subscription for vehicles and one for
    persons made each step 1.3 ms dearer).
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
        self._vehicles: dict[str, tuple[float, float]] = {}  # vehicle -> (length, width)
        self._persons: dict[str, _Seen] = {}
        self._polygons: dict[str, tuple] = {}
        self._trails: dict[str, list] = {}  # long vehicle -> its front's way: [x, y] points
        self._gathers = 0  # gathers so far (a trail not renewed in the last one is dropped)
        self._trail_at: dict[str, int] = {}
        self._trail_lane: dict[str, str] = {}
        self._lane_shapes: dict[str, np.ndarray] = {}
        self.add_scenario_polygons(self.static)
        poi_id = f"{SCENARIO_POLYGON_PREFIX}persons-{id(self):x}"
        self.persons = PersonContext(conn, poi_id) if read == "context" else None

    def close(self) -> None:
        """End the person context subscription and remove its POI (before SUMO closes)."""
        if self.persons is not None:
            self.persons.close()

    def gather(self, others, q, reach, t) -> Obstacles:
        """Everything an agent may sense: the vehicles ``others`` (parked or moving), persons,
        polygons, the scenario's obstacles at time ``t``. Only those within some agent's
        sensing range ``reach`` (one per row of the centre poses ``q``) are kept."""
        rects = [self._vehicle_rows(others, q, reach)]
        circles = [self._person_rows(q, reach)]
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
    def _vehicle_size(self, vid) -> tuple[float, float]:
        size = self._vehicles.get(vid)
        if size is None:
            size = (self.conn.vehicle.getLength(vid), self.conn.vehicle.getWidth(vid))
            self._vehicles[vid] = size
        return size

    def _person_size(self, pid) -> _Seen:
        seen = self._persons.get(pid)
        if seen is None:
            seen = _Seen(self.conn.person.getLength(pid), self.conn.person.getWidth(pid))
            seen.extra["radius_m"] = math.hypot(seen.length_m, seen.width_m) / 2
            self._persons[pid] = seen
        return seen

    def _vehicle_rows(self, others, q, reach) -> _Rows:
        """The vehicles ``others`` near enough as rectangles with their velocities.

        One getPosition each; the other values only for those whose front is within
        ``reach`` of some agent plus half their diagonal and half their length (the centre
        lies within half the length of the front): a superset of those the exact test in
        :meth:`gather` keeps, so nothing it would keep is left out.
        """
        vehicle = self.conn.vehicle
        # in a fixed order (``others`` is a set, whose order follows the process's string
        # hashing: two runs of one scenario summed their obstacle terms, and recorded their
        # obstacles, in different orders)
        ids = sorted(others)
        if not ids:  # no other traffic (a platoon alone, a benchmark): nothing to convert
            self._gathers += 1
            self._drop_stale_trails()
            return _Rows(np.zeros((0, 5)), np.zeros((0, 2)), [], [])
        get_position = direct(vehicle.getPosition)
        front = np.fromiter(chain.from_iterable(map(get_position, ids)), float, 2 * len(ids))
        front = front.reshape(-1, 2)
        # off-road and not moved in the last step: not in the network now
        on = np.flatnonzero(front[:, 0] != INVALID_M)
        seen = self._vehicles
        on_ids = [ids[k] for k in on.tolist()]
        for vid in on_ids:
            if vid not in seen:
                self._vehicle_size(vid)
        size = np.array([seen[vid] for vid in on_ids], dtype=float).reshape(-1, 2)
        length, width = size[:, 0], size[:, 1]
        reach_of = np.column_stack([front[on], np.hypot(length, width) / 2 + length / 2])
        near = np.flatnonzero(_near(q, reach, reach_of, False))
        ids = [on_ids[k] for k in near.tolist()]
        front, length, width = front[on[near]], length[near], width[near]
        angle = np.array(list(map(direct(vehicle.getAngle), ids)), dtype=float)
        parked = list(map(direct(vehicle.isStoppedParking), ids))
        get_speed = direct(vehicle.getSpeed)
        speed = [0.0 if p else get_speed(v) for v, p in zip(ids, parked)]
        x, y, h = front_to_centre(front[:, 0], front[:, 1], angle, length)
        v = np.asarray(speed, dtype=float)
        self._gathers += 1
        for k in np.flatnonzero(length > LONG_VEHICLE_M):
            lane = vehicle.getLaneID(ids[k])
            self._extend_trail(ids[k], front[k], h[k], length[k], lane)
        self._drop_stale_trails()
        return _Rows(
            np.column_stack([x, y, h, length, width]),
            np.column_stack([v * np.cos(h), v * np.sin(h)]),
            ids,
            ["parked" if p else "vehicle" for p in parked],
        )

    def _drop_stale_trails(self) -> None:
        """Forget the trails not renewed in the last gather."""
        for vid in [v for v, at in self._trail_at.items() if at < self._gathers]:
            for d in (self._trails, self._trail_at, self._trail_lane):
                d.pop(vid, None)

    def _extend_trail(self, vid, front, heading, length, lane) -> None:
        """Note a long vehicle's front. Its trail is the way its front came, at least its
        length (SUMO's back lies on it); new, or after a gap in the record or a lane change
        (which SUMO makes in one step: another lane of the same edge), it starts straight
        behind the front (where SUMO's angle puts the back)."""
        trail = self._trails.get(vid)
        back = front - length * np.array([np.cos(heading), np.sin(heading)])
        before = self._trail_lane.get(vid, lane)
        changed = before != lane and before.rpartition("_")[0] == lane.rpartition("_")[0]
        self._trail_lane[vid] = lane
        if trail is None or self._trail_at.get(vid) != self._gathers - 1 or changed:
            trail = [back, front.copy()]
        elif np.hypot(*(front - trail[-1])) > 1e-3:
            trail.append(front.copy())
            pts = np.asarray(trail)
            seg = np.hypot(*np.diff(pts, axis=0).T)
            keep = np.flatnonzero(np.cumsum(seg[::-1])[::-1] > 1.5 * length)
            if keep.size:  # drop what lies more than 1.5 lengths behind the front
                trail = trail[int(keep[-1]) :]
        self._trails[vid] = trail
        self._trail_at[vid] = self._gathers

    def swings(self, obstacles: Obstacles, horizon_s: float, step_s: float):
        """Where the long vehicles among ``obstacles`` (moving, longer than
        :data:`LONG_VEHICLE_M`) will be, as SUMO moves them: every ``step_s`` up to
        ``horizon_s`` ahead, its front driven on along its lane at its speed (straight on past
        the lane's end) and its back a length behind along the way the front came; the
        rectangle as SUMO draws it, its length back from the front towards the back. Returns
        the rectangles (k, 5), and (k, 4) the front now of the vehicle each is of, how far
        ahead (s) it is and the vehicle's speed."""
        rows, fronts = [], []
        taus = np.arange(step_s, horizon_s + step_s / 2, step_s)
        for k, vid in enumerate(obstacles.rect_ids):
            trail = self._trails.get(vid)
            if trail is None or self._trail_at.get(vid) != self._gathers:
                continue
            length, width = obstacles.rects[k, 3:5]
            speed = float(np.hypot(*obstacles.rect_velocity[k]))
            if speed < 0.5:
                continue
            try:
                ahead = self._lane_ahead(vid)
            except sumo_exceptions():
                continue
            came = np.asarray(trail, float)
            front = came[-1]
            way = np.vstack([came, ahead]) if len(ahead) else came
            line = shapely.LineString(way)
            s_now = shapely.LineString(came).length
            f_pts = shapely.get_coordinates(
                shapely.line_interpolate_point(line, s_now + speed * taus)
            )
            # past the way's end: straight on along its last direction
            over = s_now + speed * taus - line.length
            if (over > 0).any():
                d = way[-1] - way[-2]
                d = d / max(np.hypot(*d), 1e-12)
                f_pts = np.where(over[:, None] > 0, way[-1] + over[:, None] * d, f_pts)
            b_pts = shapely.get_coordinates(
                shapely.line_interpolate_point(line, np.maximum(s_now + speed * taus - length, 0))
            )
            d = f_pts - b_pts
            heading = np.arctan2(d[:, 1], d[:, 0])
            # SUMO's pose: the front, and the angle from the back to it; the rectangle reaches
            # its length back from the front (a little past the back in a bend)
            centre = f_pts - 0.5 * length * np.column_stack([np.cos(heading), np.sin(heading)])
            for c, hd, tau in zip(centre, heading, taus):
                rows.append((c[0], c[1], hd, length, width))
                fronts.append((front[0], front[1], tau, speed))
        return np.asarray(rows, float).reshape(-1, 5), np.asarray(fronts, float).reshape(-1, 4)

    def _lane_ahead(self, vid) -> np.ndarray:
        """The way a vehicle's front drives on: the rest of its lane, and the lanes its next
        link leads through (its internal lanes and the lane after them)."""
        conn = self.conn
        lane = conn.vehicle.getLaneID(vid)
        if not lane:
            return np.zeros((0, 2))
        pos = conn.vehicle.getLanePosition(vid)
        lanes = [lane]
        if lane.startswith(":"):  # inside a junction: on through its internal lanes
            while lanes[-1].startswith(":") and len(lanes) < 6:
                links = conn.lane.getLinks(lanes[-1])
                if not links:
                    break
                lanes.append(links[0][0])
        else:
            nxt = conn.vehicle.getNextLinks(vid)
            if nxt:
                via = nxt[0][4]
                while via and len(lanes) < 6:
                    lanes.append(via)
                    inner = conn.lane.getLinks(via)
                    via = inner[0][4] if inner and inner[0][4] else ""
                lanes.append(nxt[0][0])
        pts = []
        for k, ln in enumerate(lanes):
            shape = self._lane_shapes.get(ln)
            if shape is None:
                shape = np.asarray(conn.lane.getShape(ln), float)
                self._lane_shapes[ln] = shape
            if k == 0:  # from the front on
                line = shapely.LineString(shape)
                start = shapely.get_coordinates(shapely.line_interpolate_point(line, pos))
                rest = shape[np.searchsorted(_arcs(shape), pos, side="right") :]
                shape = np.vstack([start, rest])
            pts.append(shape)
        out = np.vstack(pts)
        keep = np.concatenate([[True], np.hypot(*np.diff(out, axis=0).T) > 1e-6])
        return out[keep][1:]  # the front itself is the trail's last point

    def _person_rows(self, q, reach) -> _Rows:
        """Persons on foot as circles (a riding one is inside its vehicle)."""
        if self.persons is not None:
            found = self.persons.results(q, reach)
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
        if not ids:
            return _Rows(np.zeros((0, 3)), np.zeros((0, 2)), [], [])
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


def _arcs(shape) -> np.ndarray:
    """Arc length at each vertex of a polyline."""
    return np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(shape, axis=0).T))])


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
