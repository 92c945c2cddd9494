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
    """

    def __init__(self, conn, static: Obstacles, polygon_obstacles=True, polygon_types=None):
        self.conn = conn
        self.static = static
        self.polygon_obstacles = polygon_obstacles
        self.polygon_types = None if polygon_types is None else set(polygon_types)
        self._vehicles: dict[str, _Seen] = {}
        self._persons: dict[str, _Seen] = {}
        self._polygons: dict[str, tuple] = {}
        self.add_scenario_polygons(self.static)

    def gather(self, others, q, reach, t) -> Obstacles:
        """Everything an agent may sense: the vehicles ``others`` (parked or moving), persons,
        polygons, the scenario's obstacles at time ``t``. Only those within some agent's
        sensing range ``reach`` (one per row of the centre poses ``q``) are kept."""
        conn = self.conn
        rects, rect_v, rect_ids, rect_src = [], [], [], []
        circles, circ_v, circ_ids, circ_src = [], [], [], []
        for vid in others:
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
            self.add_scenario_polygons(s)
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
        keep_r = _near(q, reach, rects_a, True)
        keep_c = _near(q, reach, circles_a, False)
        pick = lambda seq, keep: [x for x, k in zip(seq, keep) if k]  # noqa: E731
        return Obstacles(
            rects_a[keep_r],
            circles_a[keep_c],
            tuple(pick(rect_ids, keep_r)),
            tuple(pick(circ_ids, keep_c)),
            tuple(pick(rect_src, keep_r)),
            tuple(pick(circ_src, keep_c)),
            rect_velocity=np.asarray(rect_v, dtype=float).reshape(-1, 2)[keep_r],
            circle_velocity=np.asarray(circ_v, dtype=float).reshape(-1, 2)[keep_c],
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


def _near(q, reach, obstacles, rects: bool) -> np.ndarray:
    """Which obstacles (rows of rectangles or circles) some agent may sense (a k-d tree
    search, no agents x obstacles array)."""
    keep = np.zeros(len(obstacles), dtype=bool)
    if len(obstacles) and len(q):
        _, ok = obstacle_candidates(q, reach, obstacles, rects)
        keep[ok] = True
    return keep
