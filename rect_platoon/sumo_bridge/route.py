"""Roads: a route's geometry through SUMO's network, the formation reference along it, and the
traffic rules that reference keeps (it slows for what is in its lanes and stops at red).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import shapely

from ..core.formations import PathFormation
from ..core.model import Obstacles
from .api import SumoError, sumo_exceptions

STOP_STATES = (
    "ryu"  # SUMO link states a road-following reference stops for: red, yellow, red-yellow
)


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
        except sumo_exceptions():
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


def longest_route(conn, from_edge: str, vtype: str) -> list[str]:
    """The edges of the longest route SUMO finds (``simulation.findRoute``) from ``from_edge``
    to any other normal edge for vehicles of ``vtype``."""
    best = None
    for edge in conn.edge.getIDList():
        if edge.startswith(":"):
            continue
        r = conn.simulation.findRoute(from_edge, edge, vType=vtype)
        if r.edges and (best is None or r.length > best.length):
            best = r
    if best is None:
        raise SumoError(f"no route for {vtype!r} from edge {from_edge!r}")
    return list(best.edges)


def net_file(conn) -> str | None:
    """The network file SUMO loaded (its ``net-file`` option), an absolute path; None when
    SUMO does not say."""
    try:
        value = conn.simulation.getOption("net-file")
    except (AttributeError, *sumo_exceptions()):
        return None
    return str(Path(value).resolve()) if value else None


def link_state(conn, link) -> str:
    """The signal state of the junction link (from-lane, to-lane) now ("" if none)."""
    from_lane, to_lane = link
    for x in conn.lane.getLinks(from_lane):
        if x[0] == to_lane:
            return x[5]
    return ""


class YieldingReference:
    """A road-following reference (a :class:`PathFormation`) driven like a car.

    Choice (the paper's reference ignores what is ahead): each step its speed is the largest,
    up to the formation's speed, that keeps every slot's reference ``standstill_gap_m`` plus
    half a vehicle length behind the first obstacle in its lane within ``headway_s`` (a
    vehicle, a pedestrian on a crossing, anything within half a vehicle width plus
    ``lane_margin_m`` of the lane's line) and short of every junction link whose signal says
    stop; it speeds up at most at the vehicles' accel.
    """

    def __init__(self, formation, headway_s=1.0, standstill_gap_m=2.0, lane_margin_m=0.5):
        self.formation = formation
        self.headway_s, self.standstill_gap_m = headway_s, standstill_gap_m
        self.lane_margin_m = lane_margin_m
        self.speed_mps = getattr(formation, "speed_mps", 0.0)
        self.held_s = 0.0  # time the reference ran below its speed

    def regulate(self, conn, t, dt, obstacles: Obstacles, slots, length_m, width_m, accel_mps2):
        """Set the reference's speed from now on; ``slots`` are the controlled slots,
        ``length_m`` and ``width_m`` their vehicles' largest, ``accel_mps2`` their smallest
        accel."""
        f = self.formation
        stop = length_m / 2 + self.standstill_gap_m
        look = f.speed_mps * self.headway_s + stop + 1.0
        # only a stop line some slot is short of by less than the look-ahead can change what
        # clear_distance_m returns (it is at most the look-ahead): ask SUMO about those only
        s0, _ = f.origin_m(t)
        s_slot = s0 + f.offsets[:, 0]
        first, last = float(s_slot.min()), float(s_slot.max()) + look
        stops = [
            arc
            for arc, link in f.links
            if first <= arc < last and link_state(conn, link) in STOP_STATES
        ]
        free = f.clear_distance_m(
            t, obstacles.rects, obstacles.circles, width_m / 2 + self.lane_margin_m, look, stops
        )
        d = float(free[np.asarray(slots)].min()) - stop
        v = min(f.speed_mps, max(0.0, d / self.headway_s))
        v = min(v, self.speed_mps + accel_mps2 * dt)
        f.set_speed(t, v)
        self.speed_mps = v
        if v < f.speed_mps - 1e-9:
            self.held_s += dt
