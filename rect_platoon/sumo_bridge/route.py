"""Roads: a route's geometry through SUMO's network, the formation reference along it, and the
traffic rules that reference keeps (it slows for what is in its lanes and stops at red).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import shapely

from ..core.formations import LANE_SAMPLE_M, PathFormation, smooth_path
from ..core.model import Obstacles
from .api import SumoError, sumo_exceptions

STOP_STATES = "ryu"  # SUMO link states a road reference stops for: red, yellow, red-yellow
# minor links (green without priority, unregulated minor, off-blinking, stop sign, all-way
# stop): a road reference enters only when no foe is coming
YIELD_STATES = "gmos="


# a car's tightest turn where the vType does not say: 35 degrees of steering, 2.7 m wheelbase
DEFAULT_WHEELBASE_M = 2.7
DEFAULT_MAX_STEER_RAD = float(np.radians(35.0))
DEFAULT_MAX_CURVATURE_1PM = float(np.tan(DEFAULT_MAX_STEER_RAD) / DEFAULT_WHEELBASE_M)
# Choice: a road reference turns at most this share of a car's tightest turn, so that a car
# tracking it with some lag still has steering to spare (measured: at the full limit the
# inner car of two abreast through a right turn ran wide into the outer one's lane)
PATH_CURVATURE_SHARE = 0.8
PLAN_DECEL_SHARE = 0.8  # Choice: a road reference brakes at this share of the vType's decel
PRIORITY_STATES = "GMO"  # SUMO link states with priority: green, major, no signal (major)
FOE_WAITING_S = 3.0  # a foe that has stood this long inside the junction waits for us
FOE_TIME_GAP_S = 1.0  # the gap a car on a minor link leaves before a foe (SUMO's jmTimegapMinor)
FOE_HALF_WIDTH_M = 1.25  # a foe's half width where its conflict with a link is placed (a bus)
CONFLICT_MARGIN_M = 0.5  # Choice: the margin either side of two paths that makes them conflict
HELD_BACK_M = 0.5  # a car this far behind its reference is held back (by what it avoids)
# Choice: a slot's reference runs at most this far ahead of its held-back car (measured: a car
# held 16 m behind its reference steered at it across a kink of the lanes and drove 1.4 m out
# of its lane, into a SUMO car in the next one)
CAR_LEASH_M = 3.0
# Choice: a car's front this near a place where a long vehicle's body will swing into its lane,
# at the time it does, is in its way
SWING_MARGIN_M = 2.0
SWING_LANE_M = 40.0  # how far behind and ahead of a car its lane is looked at for long vehicles
OTHERS_DECEL_MPS2 = 4.5  # how hard another road user ahead is taken to brake (SUMO's default)
# Choice: a car waiting at a junction stops with its front this far before the stop line, so
# that SUMO maps it onto its approach lane, not into the junction (measured: at 0.5 m a car
# that lagged its reference was mapped onto the internal lane, SUMO's own cars then waited
# for it inside the junction and it for them)
STOP_LINE_MARGIN_M = 1.5  # Choice: a road reference brakes at this share of the vType's decel


@dataclass(frozen=True)
class Link:
    """A junction link (connection) the route takes, and where it lies along the route."""

    from_lane: str
    to_lane: str
    vias: tuple[str, ...]  # the internal lanes through the junction, in order
    stop_m: float  # arc length of the stop line (the from-lane's end)
    exit_m: float  # arc length where the route leaves the junction (the to-lane's start)
    # the same junction crossed from the other lanes of the edge: (offset to the left, m; Link)
    beside: tuple = ()

    def for_offset(self, left_m: float) -> "Link":
        """The link of the lane nearest ``left_m`` to the left of this one (this one's
        offset is 0): a slot beside the route's line obeys its own lane's link."""
        best, d = self, abs(left_m)
        for y, other in self.beside:
            if abs(left_m - y) < d:
                best, d = other, abs(left_m - y)
        return best


def route_path(conn, edges, lane_index: int = 0) -> np.ndarray:
    """The centre line of a route through the network, as an (m, 2) polyline.

    It runs along lane ``lane_index`` of each edge (clamped to the edge's lanes) and through
    junctions along SUMO's own internal lanes (the connection's via lanes), so it turns as a
    vehicle would.
    """
    return _route_geometry(conn, edges, lane_index)[0]


def _route_geometry(conn, edges, lane_index: int = 0):
    """The route's polyline; its junction links as (stop line xy, exit xy, from-lane, to-lane,
    vias); and its lanes as (first xy, lane ID) in order."""
    points: list[tuple[float, float]] = []
    links_taken: list[tuple] = []
    lanes: list[tuple] = []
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
        shape = conn.lane.getShape(lane)
        lanes.append((shape[0], lane))
        points += shape
        if k + 1 == len(edges):
            break
        links = [x for x in conn.lane.getLinks(lane) if x[0].startswith(f"{nxt}_")]
        if not links:
            raise SumoError(f"route: edge {edge!r} does not lead to edge {nxt!r}")
        want = f"{nxt}_{lane_index}"
        link = next((x for x in links if x[0] == want), links[0])
        stop_xy = points[-1]
        vias = _via_chain(conn, link[4])
        for via in vias:
            shape = conn.lane.getShape(via)
            lanes.append((shape[0], via))
            points += shape
        links_taken.append(
            (stop_xy, points[-1], lane, link[0], vias, _beside(conn, edge, lane, nxt))
        )
        lane = link[0]
    return np.asarray(points, dtype=float), links_taken, lanes


def _via_chain(conn, via) -> tuple[str, ...]:
    """The internal lanes of a connection through a junction, from its first (``via``) on:
    possibly several in a row."""
    out = []
    while via:
        out.append(via)
        inner = conn.lane.getLinks(via)
        via = inner[0][4] if inner else ""
    return tuple(out)


def _beside(conn, edge, lane, nxt) -> tuple:
    """The other lanes of ``edge`` that lead on to edge ``nxt``: (their offset to the left of
    ``lane`` at its end, m; from-lane, to-lane, vias) of each's connection."""
    shape = np.asarray(conn.lane.getShape(lane), dtype=float)
    end, d = shape[-1], shape[-1] - shape[-2]
    d = d / max(np.hypot(*d), 1e-12)
    out = []
    for j in range(conn.edge.getLaneNumber(edge)):
        other = f"{edge}_{j}"
        if other == lane:
            continue
        links = [x for x in conn.lane.getLinks(other) if x[0].startswith(f"{nxt}_")]
        if not links:
            continue
        rel = np.asarray(conn.lane.getShape(other)[-1], dtype=float) - end
        left = float(d[0] * rel[1] - d[1] * rel[0])
        out.append((left, other, links[0][0], _via_chain(conn, links[0][4])))
    return tuple(out)


def path_formation_for(
    conn,
    shape,
    edges,
    speed_mps,
    lane_index=0,
    leader_xy=None,
    max_curvature_1pm=PATH_CURVATURE_SHARE * DEFAULT_MAX_CURVATURE_1PM,
):
    """A :class:`PathFormation` along a SUMO route, its origin where the leader is now.

    The route's centre line (:func:`route_path`) is smoothed to ``max_curvature_1pm`` (by default
    :data:`PATH_CURVATURE_SHARE` of a car's tightest turn, 35 degrees of steering on a 2.7 m
    wheelbase; inf leaves it as SUMO draws it), so that a car can drive it. Its ``links`` are the
    junction links the route takes, as (stop line arc_m, :class:`Link`); its ``lanes`` are (first
    arc_m, lane ID, speed limit m/s) of the lanes it runs on, internal lanes included: a
    :class:`Platoon` keeps the road rules there (:class:`YieldingReference`).
    """
    raw, links, lanes = _route_geometry(conn, edges, lane_index)
    path = smooth_path(raw, max_curvature_1pm)
    line = shapely.LineString(path)
    arc = lambda xy: float(line.project(shapely.Point(*xy)))  # noqa: E731
    start = 0.0 if leader_xy is None else arc(leader_xy)
    taken = []
    for stop_xy, exit_xy, f, t, vias, beside in links:
        a, e = arc(stop_xy), arc(exit_xy)
        others = tuple((y, Link(bf, bt, bv, a, max(a, e))) for y, bf, bt, bv in beside)
        taken.append((a, Link(f, t, vias, a, max(a, e), others)))
    lane_rows = [(arc(xy), lane, float(conn.lane.getMaxSpeed(lane))) for xy, lane in lanes]
    return PathFormation(shape, path, speed_mps, start_m=start, links=taken, lanes=lane_rows)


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


def link_state(conn, link: Link) -> str:
    """The signal state of the junction link now ("" if none)."""
    for x in conn.lane.getLinks(link.from_lane):
        if x[0] == link.to_lane and (not link.vias or x[4] == link.vias[0]):
            return x[5]
    return ""


def safe_speed(gap_m, leader_speed_mps, reaction_s, decel_mps2):
    """The largest speed v from which a car that first drives ``reaction_s`` at v and then
    brakes at ``decel_mps2`` stays behind a leader ``gap_m`` ahead that brakes as hard from
    ``leader_speed_mps``: v tau + v^2 / 2b <= gap + v_l^2 / 2b (Krauss's safe speed, with
    the leader's decel equal to one's own)."""
    args = (gap_m, leader_speed_mps, reaction_s, decel_mps2)
    if all(isinstance(a, (float, int)) for a in args):  # one car: plain floats are faster
        b, tau = float(decel_mps2), float(reaction_s)
        g = 0.0 if gap_m < 0 else float(gap_m)
        vl = 0.0 if leader_speed_mps < 0 else float(leader_speed_mps)
        return b * (-tau + math.sqrt(tau * tau + 2.0 * g / b + (vl / b) ** 2))
    b = np.asarray(decel_mps2, dtype=float)
    g = np.maximum(np.asarray(gap_m, dtype=float), 0.0)
    vl = np.maximum(np.asarray(leader_speed_mps, dtype=float), 0.0)
    tau = np.asarray(reaction_s, dtype=float)
    return b * (-tau + np.sqrt(tau * tau + 2.0 * g / b + (vl / b) ** 2))


def _inside_span(line, area, step_m=0.25):
    """The first and last arc length along ``line`` that lie inside ``area`` (None, None if
    none does), sampled every ``step_m``."""
    arcs = np.append(np.arange(0.0, line.length, step_m), line.length)
    pts = shapely.line_interpolate_point(line, arcs)
    inside = shapely.contains_xy(area, shapely.get_coordinates(pts))
    if not inside.any():
        return None, None
    k = np.flatnonzero(inside)
    return float(arcs[k[0]]), float(arcs[k[-1]])


def _time_to_cover(d_m, speed_mps, accel_mps2, max_speed_mps) -> float:
    """The time to drive ``d_m`` from ``speed_mps``, speeding up at ``accel_mps2`` up to
    ``max_speed_mps``."""
    v0 = max(speed_mps, 0.0)
    vm = max(max_speed_mps, v0, 0.1)
    a = max(accel_mps2, 1e-3)
    d_acc = (vm * vm - v0 * v0) / (2 * a)  # the distance it speeds up over
    if d_m <= d_acc:
        return float((-v0 + np.sqrt(v0 * v0 + 2 * a * d_m)) / a)
    return float((vm - v0) / a + (d_m - d_acc) / vm)


def _is_crossing_lane(lane_id: str) -> bool:
    """SUMO names a pedestrian crossing's lane ``:<junction>_c<k>_0``."""
    return re.fullmatch(r":.+_c\d+_\d+", lane_id) is not None


def _junction_of(link: Link) -> str:
    """The junction a link crosses: its internal lane ``:<junction>_<k>_<lane>``."""
    return link.vias[0][1:].rpartition("_")[0].rpartition("_")[0] if link.vias else ""


class YieldingReference:
    """The road rules of a road-following formation (a :class:`PathFormation` from
    :func:`path_formation_for`): each slot's reference drives along the route as a car.

    Choice (the paper's reference ignores what is ahead; our own rules, after SUMO's drivers).
    Every step, each controlled slot's reference speed is set (``PathFormation.set_speeds``)
    to the largest that

    * keeps its formation place: the slot ahead of it in its lane's column (or, beside the
      foremost slot, the foremost) at its formation offset (speed of that slot plus
      ``gap_gain_1ps`` times the offset error), within the vehicle's max speed and the lane's
      speed limit; the foremost slot drives at the formation's speed (at most the lane's
      limit); and no more than :data:`CAR_LEASH_M` ahead of its own car when something holds
      that car back (its speed plus ``gap_gain_1ps`` times the excess), so that the car tracks
      its lane, not a point far ahead;
    * stays safe behind what is in its lane (:meth:`PathFormation.first_blockers`: a vehicle,
      a pedestrian, anything within half a vehicle width plus ``lane_margin_m`` of its line):
      Krauss's safe speed (:func:`safe_speed`) with ``headway_s`` of reaction, at the
      vehicle's decel, ``standstill_gap_m`` behind it; behind the slot ahead (a platoon member
      whose reference it knows) with one step of reaction instead;
    * stays behind where a long vehicle's body will swing into its lane in a bend
      (:meth:`_swing_blocks`, from ``Surroundings.swings``);
    * stops at a junction's stop line when it may not enter. Each slot asks about its own lane's
      link (:meth:`Link.for_offset`). It may not enter when the link shows red, yellow or
      red-yellow; when it is a minor link (``g``, ``m``, ``o``, ``s``, ``=``) and the car must give
      way to a foe (:meth:`_gives_way`); or when the junction could not be left: the lane after it
      has no room for the car (the back of its last vehicle, plus that vehicle's braking distance,
      is less than the car's length plus ``standstill_gap_m`` from the lane's start, or a person
      walks on it there; a platoon member driving on does not count, but the car may not enter where
      it would come to stand inside the junction behind the column ahead of it, as far as the
      references know where that stops), a vehicle stands on the link's internal lanes, a person is
      on a crossing the link crosses, or a person about to step onto one would come within half a
      vehicle width plus 1 m of the route through the junction in the time the car needs to clear
      it. A waiting car stops :data:`STOP_LINE_MARGIN_M` before the line. When a signal changes, a
      slot that could stop before the line only beyond its vType decel goes on (the yellow dilemma,
      as SUMO's drivers do); one already stopping, or waiting for anything else, stops unless that
      takes more than twice its decel. So the slots behind a changing signal wait at the line while
      those past it go on;
    * stops before the end of the route (the front 1 m short of ``end_m``: the last lane's
      end, or where a :class:`Platoon` ends the route before a stop of its vehicles);
    * is reached from the current speed within the vehicle's accel and
      :data:`PLAN_DECEL_SHARE` of its decel (the car, which lags its reference a little,
      then stops within its decel); harder braking only when a safe speed forces it (counted
      in ``forced_brakings``).

    A split: a slot more than ``split_gap_m`` behind its formation place behind the slot ahead
    of it; re-joined when back within ``rejoin_gap_m``. While a slot behind it is split, the
    slots ahead of the split drive at most at the split slot's speed plus ``gap_gain_1ps``
    times (``reform_leash_m`` less its offset error): they wait for the part left behind. Yet
    no slower than ``reform_min_speed_mps`` (a car standing on the road would hold up the
    traffic the part left behind may be waiting for), and not inside a junction. Splits and
    re-joins are returned as events and counted.
    """

    def __init__(
        self,
        formation,
        headway_s=1.0,
        standstill_gap_m=2.0,
        lane_margin_m=0.5,
        gap_gain_1ps=0.5,
        split_gap_m=10.0,
        rejoin_gap_m=2.0,
        reform_leash_m=0.0,
        reform_min_speed_mps=2.0,
    ):
        self.formation = formation
        self.headway_s, self.standstill_gap_m = headway_s, standstill_gap_m
        self.lane_margin_m = lane_margin_m
        self.gap_gain_1ps = gap_gain_1ps
        self.split_gap_m, self.rejoin_gap_m = split_gap_m, rejoin_gap_m
        self.reform_leash_m = reform_leash_m
        self.reform_min_speed_mps = reform_min_speed_mps
        self.speed_mps = getattr(formation, "speed_mps", 0.0)  # the foremost slot's
        # where the column's route ends (the formation's end; before a stop: Platoon)
        self.end_m = float(getattr(formation, "length_m", np.inf))
        self.held_s = 0.0  # time the foremost slot's reference ran below the formation's speed
        self.splits = self.rejoins = self.forced_brakings = 0
        self.waiting: dict[int, str] = {}  # slot -> why it waits at a stop line now
        self._split: set[tuple[int, int]] = set()
        self._forced: set[int] = set()
        self._started: set[int] = set()  # slots whose reference speed was set once
        self._stopping: set = set()  # (slot, link): stopping at that link's line
        self._crossings: dict[Link, tuple] = {}
        self._foes: dict[Link, tuple] = {}
        self._foe_still_since: dict = {}  # a standing foe -> since when
        self._windows: dict = {}  # link -> its foes' windows, this step
        self._links_arcs = None
        self._windows_at = None
        lanes = getattr(formation, "lanes", ())
        self._lane_start = np.array([x[0] for x in lanes] or [0.0])
        self._lane_limit = np.array([x[2] for x in lanes] or [np.inf])

    def lookahead_m(self, length_m, decel_mps2) -> float:
        """How far ahead of a slot's reference the rules look (the stopping distance from the
        formation's speed after the reaction time, plus the stand-still gap)."""
        v = self.formation.speed_mps
        return (
            v * self.headway_s
            + v * v / (2 * decel_mps2)
            + length_m / 2
            + (self.standstill_gap_m + 2.0)
        )

    def speed_limit(self, arc_m) -> np.ndarray:
        """The speed limit of the lane the route runs on at arc lengths ``arc_m``."""
        k = np.maximum(np.searchsorted(self._lane_start, arc_m, side="right") - 1, 0)
        return self._lane_limit[k]

    def regulate(
        self,
        conn,
        t,
        dt,
        obstacles: Obstacles,
        slots,
        length_m,
        width_m,
        accel_mps2,
        decel_mps2,
        max_speed_mps,
        speed_now_mps=None,
        own=frozenset(),
        car_q=None,
        car_speed_mps=None,
        swings=None,
    ) -> list[tuple[int, str]]:
        """Set each slot's reference speed from time t on (see the class). ``slots`` are the
        controlled slots; the other arguments are per controlled slot. A slot's reference
        starts at ``speed_now_mps`` (its vehicle's speed when it was picked up; default the
        formation's speed). ``own``: the platoon's vehicle IDs (a member driving on does not
        take the room after a junction). ``car_q``: the cars' centre poses (n, 3), for how far
        each is behind its reference along the road (a car held back by something its
        reference does not wait for: the slot behind keeps its distance to the car, not to the
        reference); ``car_speed_mps`` each car's speed (default: its reference's). ``swings``:
        where long vehicles will be (``Surroundings.swings``: rectangles, and the front now of
        the vehicle each is of); a slot stays behind those of a vehicle whose front is ahead of
        its car's front, as it does behind what is in its lane (it does not drive beside a
        bus whose body will cut across its lane in a bend). Returns the splits and re-joins
        of this step as (slot, what)."""
        f = self.formation
        slots = np.asarray(slots, dtype=int)
        L, W = np.asarray(length_m, float), np.asarray(width_m, float)
        acc = np.asarray(accel_mps2, float)
        # the reference brakes at a share of the car's decel: the car lags it a little and
        # must still be able to stop where it stops (measured: at the full decel a car
        # overshot its stopped reference by 1.7 m at the end of a route)
        dec_full = np.asarray(decel_mps2, float)
        dec = PLAN_DECEL_SHARE * dec_full
        vmax = np.asarray(max_speed_mps, float)
        s_all, v_all = f.arcs_m(t)
        s, v = s_all[slots], v_all[slots].copy()
        if speed_now_mps is not None:
            new = np.array([j not in self._started for j in slots.tolist()])
            v[new] = np.asarray(speed_now_mps, float)[new]
        self._started.update(slots.tolist())
        x, y = f.offsets[slots, 0], f.offsets[slots, 1]
        look = self.lookahead_m(float(L.max()), float(dec.min()))
        ref, _ = f.reference(t)
        free, v_block = f.first_blockers(
            t,
            obstacles.rects,
            obstacles.circles,
            float(W.max()) / 2 + self.lane_margin_m,
            look,
            obstacles.rect_velocity,
            obstacles.circle_velocity,
            ref=ref,
        )
        if swings is not None and len(swings[0]):
            swing_free = self._swing_blocks(
                t, f, ref, swings, slots, s_all[slots], v_all[slots], L, W, look, dec, car_q
            )
            v_block = np.where(swing_free < free, 0.0, v_block)  # a place, not a mover
            free = np.minimum(free, swing_free)
        free, v_block = free[slots], v_block[slots]
        # the centre is ``axle_ahead_m`` ahead of a slot's arc (a car's rear axle on the path)
        centre = s + getattr(f, "axle_ahead_m", np.zeros(f.n))[slots]
        front = centre + L / 2
        # where each car is (behind its reference by its lag), for the slot behind it
        lag = np.zeros(len(slots))
        if car_q is not None:
            r, q = ref[slots], np.asarray(car_q, float)
            lag = (r[:, 0] - q[:, 0]) * np.cos(r[:, 2]) + (r[:, 1] - q[:, 1]) * np.sin(r[:, 2])
            lag = np.maximum(lag, 0.0)
        car_back = centre - lag - L / 2
        car_v = v.copy() if car_speed_mps is None else np.asarray(car_speed_mps, float)
        limit = self.speed_limit(s)
        # a slot y to the left of the route's line moves (1 - y kappa) times the line's arc
        # speed: in a turn the outer slot's reference drives faster, within its own limits
        # (accel, max speed), so across lanes it falls back in a turn and catches up after
        _, both = f.heading_at(np.concatenate([s, s + v * dt]))
        kappa, kappa_next = both[: len(s)], both[len(s) :]
        c_now = np.maximum(1.0 - y * kappa, 0.2)
        scale = np.maximum(1.0 - y * kappa_next, 0.2)
        stops, exits = self._link_arcs()
        inside = ((front[:, None] > stops) & ((centre - L / 2)[:, None] < exits)).any(axis=1)
        order = np.argsort(-x, kind="stable")  # front to back
        pred = np.full(len(slots), -1)
        for rank, j in enumerate(order):
            for k in order[:rank][::-1]:
                if x[k] > x[j] and abs(y[k] - y[j]) < (W[k] + W[j]) / 2:
                    pred[j] = k
                    break
        # the slot whose reference each keeps its place to: the one ahead in its column, else
        # (beside the foremost) the foremost
        lead = order[0]
        keep = np.where(pred >= 0, pred, lead)
        keep[lead] = -1
        gap_err = np.where(keep >= 0, s[keep] - s - (x[keep] - x), 0.0)
        # everyone ahead of a split waits for the part left behind (the leash)
        split_behind = np.zeros(len(slots), dtype=bool)
        leash_speed = np.full(len(slots), np.inf)
        for j in range(len(slots)):
            if pred[j] >= 0 and (slots[pred[j]], slots[j]) in self._split:
                free_run = v[j] + self.gap_gain_1ps * (self.reform_leash_m - gap_err[j])
                k = pred[j]
                while k >= 0:
                    split_behind[k] = True
                    leash_speed[k] = min(leash_speed[k], max(free_run, self.reform_min_speed_mps))
                    k = pred[k]
        v_new = np.zeros(len(slots))
        stand_front = np.full(len(slots), np.inf)
        self.waiting = {}
        checked: dict[Link, tuple[str, str]] = {}  # link -> (why not, signal state)
        stopping: set = set()
        for j in order:
            b = dec[j]
            # what is in the lane: a stranger, one reaction time
            caps = [
                safe_speed(
                    free[j] - (front[j] - s[j]) - self.standstill_gap_m,
                    v_block[j],
                    self.headway_s,
                    b,
                )
            ]
            # the end of the route: a planned stop
            # (and where the path formation stops the slot: its offset short of the end)
            end = min(self.end_m - front[j] - 1.0, f.slot_stop_m[slots[j]] - s[j])
            caps.append(safe_speed(end, 0.0, dt, b))
            k = pred[j]
            if k >= 0:  # the platoon member ahead: its new speed is known, one step of reaction
                g = centre[k] - L[k] / 2 - front[j] - self.standstill_gap_m
                caps.append(safe_speed(g, v_new[k], dt, b))
                if lag[k] > HELD_BACK_M:  # its car is held back: keep clear of the car too
                    g = car_back[k] - front[j] - self.standstill_gap_m
                    caps.append(safe_speed(g, car_v[k], dt, b))
            waits_at = np.inf
            ahead = np.flatnonzero((stops > front[j] - 0.01) & (stops < front[j] + look))
            for base in (f.links[i][1] for i in ahead):
                link = base.for_offset(y[j])
                if link not in checked:
                    checked[link] = self._may_not_enter(
                        conn, link, f, float(L.max()), float(W.max()), v[j], acc[j], own
                    )
                why, state = checked[link]
                if not why and state in YIELD_STATES:
                    foes = self._foe_windows(conn, link, float(W.max()), own)
                    top = min(f.speed_mps, float(limit[j]), float(vmax[j]))
                    if self._gives_way(foes, link, front[j], L[j], v[j], acc[j], top):
                        why = "right of way"
                if not why and k >= 0 and np.isfinite(stand_front[k]):
                    # the column ahead: where this car would come to stand behind it
                    behind = stand_front[k] - L[k] - self.standstill_gap_m
                    if link.stop_m < behind and behind - L[j] < link.exit_m:
                        why = "no room after the junction (the column ahead stops there)"
                if not why:
                    continue
                key = (int(slots[j]), link)
                d_line = link.stop_m - front[j]
                d = max(d_line - STOP_LINE_MARGIN_M, 0.0)
                full = dec_full[j]
                need = v[j] ** 2 / (2 * max(d_line - 0.25, 1e-3))
                # a signal that changes lets a car go on that could stop only beyond its decel;
                # one already stopping for it, or that waits for anything else, stops unless
                # that takes more than twice its decel
                limit_b = (
                    full if why.startswith("signal") and key not in self._stopping else 2 * full
                )
                if need > limit_b:
                    continue  # cannot stop before the line any more: it goes on
                if v[j] ** 2 / (2 * max(d, 1e-3)) <= b:
                    caps.append(safe_speed(d, 0.0, dt, b))
                else:  # short of the margin: stop at the line, as hard as it takes
                    caps.append(safe_speed(max(d_line - 0.25, 0.0), 0.0, dt, full))
                stopping.add(key)
                self.waiting[int(slots[j])] = why
                waits_at = link.stop_m - STOP_LINE_MARGIN_M
                break
            # the farthest its front can come to stand, as far as it knows: behind what is in
            # its lane (after that one's own braking), the slot ahead, a line it waits at, the
            # end of the route
            stand = [waits_at, self.end_m - 1.0]
            if free[j] < look:
                stand.append(
                    s[j]
                    + free[j]
                    - self.standstill_gap_m
                    + v_block[j] ** 2 / (2 * OTHERS_DECEL_MPS2)
                )
            if k >= 0:
                behind = stand_front[k] - L[k]
                if lag[k] > HELD_BACK_M:  # its car is held back where it is
                    behind = min(behind, car_back[k])
                stand.append(behind - self.standstill_gap_m)
            stand_front[j] = min(stand)
            # arc speed along the route's line -> the slot's own speed along its offset line
            c = scale[j]
            v_safe = float(min(caps)) * c
            if keep[j] >= 0:
                want = v_new[keep[j]] + self.gap_gain_1ps * gap_err[j]
                want = min(max(want, 0.0), limit[j]) * c
            else:
                want = min(f.speed_mps, limit[j]) * c
            if split_behind[j] and not inside[j]:
                want = min(want, leash_speed[j])
            if lag[j] > CAR_LEASH_M:  # its car is held back: the reference waits for it
                want = min(want, max(car_v[j] + self.gap_gain_1ps * (CAR_LEASH_M - lag[j]), 0.0))
            now = v[j] * c_now[j]
            vj = min(want, vmax[j], now + acc[j] * dt, v_safe)
            floor = max(0.0, now - b * dt)
            if vj < floor:
                if v_safe < floor:  # forced: brake as hard as it takes
                    vj = max(0.0, v_safe)
                    if j not in self._forced:
                        self.forced_brakings += 1
                    self._forced.add(j)
                else:
                    vj = floor
            if v_safe >= floor:
                self._forced.discard(j)
            v_new[j] = vj / c
        self._stopping = stopping
        events = self._splits(slots, pred, s + v_new * dt, x)
        speeds = np.full(f.n, float(v_new[order[0]]))
        speeds[slots] = v_new
        f.set_speeds(t, speeds)
        self.speed_mps = float(v_new[order[0]])
        if self.speed_mps < f.speed_mps - 1e-9:
            self.held_s += dt
        return events

    def _link_arcs(self):
        """The stop-line and exit arcs of the formation's links, as arrays (cached)."""
        if self._links_arcs is None:
            links = getattr(self.formation, "links", ())
            self._links_arcs = (
                np.array([link.stop_m for _, link in links], dtype=float),
                np.array([link.exit_m for _, link in links], dtype=float),
            )
        return self._links_arcs

    def _swing_blocks(self, t, f, ref, swings, slots, s, v, L, W, look, dec, car_q) -> np.ndarray:
        """How far ahead of each slot's reference a long vehicle's body will cut into its
        lane (:meth:`regulate`'s ``swings``; ``look`` where none does; ``s``, ``v``: the
        slots' arcs and speeds at t, the other arguments per slot too). Only a vehicle whose
        front is ahead of the car's front along its lane, or that is faster and not in its lane
        (it overtakes: the car lets it by), counts (a slower one behind passes behind it; one
        following in the lane keeps behind it); only where the car, going on at its
        reference's speed, would be there by then (its front within :data:`SWING_MARGIN_M` of
        that place at that time); and only where it can still stop before that place at its
        planned decel: a car that can no longer stop goes on (as at a yellow light) rather than
        stand where the body will cut."""
        rows, info = swings
        bus_front, tau, bus_speed = info[:, :2], info[:, 2], info[:, 3]
        # how far each car's front is ahead of its slot's arc (its centre the axle offset on)
        front_ahead = getattr(f, "axle_ahead_m", np.zeros(f.n))[slots] + L / 2
        # where each vehicle's front is along each slot's lane: its arc and its distance
        # from the lane's line (sampled every metre within SWING_LANE_M of the car)
        q_car = ref[slots] if car_q is None else np.asarray(car_q, float)
        u = np.stack([np.cos(q_car[:, 2]), np.sin(q_car[:, 2])], axis=-1)
        car_front = q_car[:, :2] + 0.5 * L[:, None] * u
        arcs = s[:, None] + np.arange(-SWING_LANE_M, SWING_LANE_M + 0.5, 1.0)[None]
        line = np.stack(f.lane_line(arcs, f.offsets[slots, 1][:, None])[:2], axis=-1)
        d_bus = np.hypot(*(bus_front[:, None, None, :] - line[None]).transpose(3, 0, 1, 2))
        k_bus = np.argmin(d_bus, axis=2)  # (k, slots)
        k_car = np.argmin(np.hypot(*(car_front[:, None, :] - line).transpose(2, 0, 1)), axis=1)
        ahead = k_bus > k_car[None]
        in_lane = np.take_along_axis(d_bus, k_bus[..., None], axis=2)[..., 0] < W[None]
        # one behind that is faster overtakes: let it by; not one following in the lane
        ahead |= (bus_speed[:, None] > v[None] + 0.5) & ~in_lane
        mask = np.zeros((len(rows), f.n), dtype=bool)
        mask[:, slots] = ahead
        # every rectangle's first blocked sample of every lane at once, then per horizon the
        # first of its rectangles (first_blockers of each horizon's rectangles)
        first, h = f.blocked_samples(
            t, rows, np.zeros((0, 3)), float(W.max()) / 2 + self.lane_margin_m, look,
            ref=ref, mask=mask,
        )  # fmt: skip
        out = np.full(f.n, look)
        for when in np.unique(tau):
            k = first[tau == when].min(axis=0)
            free = f.free_m(k, h.shape[1], LANE_SAMPLE_M, look)
            # the front (from the slot's arc) when the body is there, going on at its speed
            there = free[slots] < front_ahead + v * when + SWING_MARGIN_M
            stoppable = v**2 / (2 * dec) <= free[slots] - front_ahead
            hit = there & stoppable
            out[slots[hit]] = np.minimum(out[slots[hit]], free[slots][hit])
        return out

    def _splits(self, slots, pred, s_next, x):
        events = []
        for j in range(len(slots)):
            k = pred[j]
            if k < 0:
                continue
            key = (int(slots[k]), int(slots[j]))
            err = s_next[k] - s_next[j] - (x[k] - x[j])
            if key not in self._split and err > self.split_gap_m:
                self._split.add(key)
                self.splits += 1
                why = self.waiting.get(key[1], "held back")
                events.append((key[1], f"split from slot {key[0]} ({why})"))
            elif key in self._split and err < self.rejoin_gap_m:
                self._split.discard(key)
                self.rejoins += 1
                events.append((key[1], f"re-joined slot {key[0]}"))
        return events

    def _may_not_enter(
        self, conn, link: Link, f, length, width, speed, accel, own
    ) -> tuple[str, str]:
        """Why a car may not enter the junction by ``link`` now ("" if it may), but for the
        right of way (each car's own, :meth:`_gives_way`); and the link's signal state."""
        state = link_state(conn, link)
        if state in STOP_STATES:
            return f"signal {state}", state
        need = self.standstill_gap_m + length
        try:
            room = conn.lane.getLength(link.to_lane)
            need = min(need, room)
            for vid in conn.lane.getLastStepVehicleIDs(link.to_lane):
                sp = max(conn.vehicle.getSpeed(vid), 0.0)
                if vid in own and sp > 0.5:
                    continue  # a platoon member driving on: the column keeps its gap to it
                back = conn.vehicle.getLanePosition(vid) - conn.vehicle.getLength(vid)
                room = min(room, back + sp * sp / (2 * conn.vehicle.getDecel(vid)))
            if room < need:
                return "no room after the junction", state
            edge = link.to_lane.rpartition("_")[0]
            for p in conn.edge.getLastStepPersonIDs(edge):  # one walking on the road itself
                if conn.person.getLaneID(p) == link.to_lane:
                    if conn.person.getLanePosition(p) < need + self.standstill_gap_m:
                        return "a person on the road after the junction", state
            for via in link.vias:
                for vid in conn.lane.getLastStepVehicleIDs(via):
                    if vid not in own and conn.vehicle.getSpeed(vid) < 1.0:
                        return "a vehicle stands in the junction", state
            if self._person_in_the_way(conn, link, f, length, width, speed, accel):
                return "a person on the crossing", state
        except sumo_exceptions():
            return "", state
        return "", state

    def _conflicts(self, conn, link, width) -> tuple:
        """Where the link crosses or merges with each foe connection (cached): the foe
        vehicles' lanes to watch, each as (lane, via, offset_m, conflict). ``via`` is the
        first internal lane of the foe's connection when ``lane`` is its approach lane (a
        vehicle there takes that connection only if its next link's via is it), else "";
        ``offset_m`` is the distance from ``lane``'s end (approach) or start (internal) to the
        foe lane's start along the foe's way. The conflict is (ego_in_m, ego_out_m, foe_in_m,
        foe_out_m): along this link's internal lanes from its stop line, where a car of
        ``width`` on it overlaps the band of the foe lane (:data:`FOE_HALF_WIDTH_M` plus
        :data:`CONFLICT_MARGIN_M` either side); along the foe lane, where the foe's band
        overlaps ours."""
        if link in self._foes:
            return self._foes[link]
        if not link.vias:  # a network without internal lanes: no geometry to place it by
            self._foes[link] = ()
            return ()
        ego = np.concatenate([np.asarray(conn.lane.getShape(v), float) for v in link.vias])
        ego_line = shapely.LineString(ego)
        ego_band = ego_line.buffer(width / 2 + CONFLICT_MARGIN_M)
        foes = {f for via in link.vias for f in conn.lane.getInternalFoes(via)}
        foes = {f for f in foes if not _is_crossing_lane(f) and f not in link.vias}
        conflict = {}
        for foe in sorted(foes):
            foe_line = shapely.LineString(np.asarray(conn.lane.getShape(foe), float))
            e_in, e_out = _inside_span(
                ego_line, foe_line.buffer(FOE_HALF_WIDTH_M + CONFLICT_MARGIN_M)
            )
            f_in, f_out = _inside_span(foe_line, ego_band)
            if e_in is None or f_in is None:  # a foe by right of way only: the whole of both
                e_in, e_out, f_in, f_out = 0.0, ego_line.length, 0.0, foe_line.length
            conflict[foe] = (e_in, e_out, f_in, f_out)
        watch = []
        junction = _junction_of(link)
        for edge in conn.junction.getIncomingEdges(junction) if junction else ():
            for k in range(conn.edge.getLaneNumber(edge)):
                lane = f"{edge}_{k}"
                for x in conn.lane.getLinks(lane):
                    chain = _via_chain(conn, x[4]) if x[4] else ()
                    if lane == link.from_lane and chain == link.vias:
                        continue
                    lengths = [conn.lane.getLength(c) for c in chain]
                    for i, c in enumerate(chain):
                        if c not in conflict:
                            continue
                        watch.append((lane, x[4], float(sum(lengths[:i])), conflict[c]))
                        for m in range(i + 1):  # already on the foe's way through
                            watch.append((chain[m], "", float(sum(lengths[m:i])), conflict[c]))
        self._foes[link] = tuple(watch)
        return self._foes[link]

    def _foe_windows(self, conn, link, width, own) -> list:
        """The foes of a minor link now, each as (ego_in_m, ego_out_m, t_in_s, t_out_s,
        brake_s): the stretch of the link (from its stop line) a foe vehicle crosses, the time
        window it will be there, and its braking distance over its speed (0 standing). A
        moving foe keeps its speed; a foe standing with priority that is about to go (it has
        stood less than :data:`FOE_WAITING_S`, before its line or inside the
        junction) starts at its accel. Not counted: the platoon's own vehicles, a foe that has
        stood :data:`FOE_WAITING_S` (it waits, for this car among others: a left turner at its
        waiting point, say), a foe standing at a line it must wait at itself (red, a minor link:
        Choice, SUMO's ``isOpen`` counts such a foe as approaching, and a car moved by moveToXY
        never gets its turn: measured in the town scenario, 37 s held at B1 with the foe
        standing 1 m before its line), a foe that can stop at its own red before its line at its
        decel, and a foe past the conflict."""
        now = conn.simulation.getTime()
        if self._windows_at != now:
            self._windows, self._windows_at = {}, now
        if link in self._windows:
            return self._windows[link]
        out = []
        lane_length: dict[str, float] = {}
        for lane, via, offset, (e_in, e_out, f_in, f_out) in self._conflicts(conn, link, width):
            for v in conn.lane.getLastStepVehicleIDs(lane):
                if v in own:
                    continue
                pos = conn.vehicle.getLanePosition(v)
                sp = conn.vehicle.getSpeed(v)
                state = "G"
                if via:  # before the junction: only if it takes that connection
                    nxt = conn.vehicle.getNextLinks(v)
                    if not nxt or nxt[0][4] != via:
                        continue
                    state = nxt[0][5]
                    if lane not in lane_length:
                        lane_length[lane] = conn.lane.getLength(lane)
                    to_in = lane_length[lane] - pos + offset + f_in
                    if state in STOP_STATES:
                        decel = conn.vehicle.getDecel(v)
                        if sp * sp / (2 * decel) < lane_length[lane] - pos:
                            continue  # it stops at its own red
                else:
                    to_in = offset - pos + f_in
                to_out = to_in + (f_out - f_in) + conn.vehicle.getLength(v)
                if to_out <= 0:
                    continue  # past the conflict
                still = ("still", v)
                brake_s = 0.0
                if sp > 0.5:
                    self._foe_still_since.pop(still, None)
                    t_in, t_out = max(to_in, 0.0) / sp, to_out / sp
                    brake_s = sp / (2 * conn.vehicle.getDecel(v))
                else:
                    if via and state not in PRIORITY_STATES:
                        continue  # it must wait itself
                    since = self._foe_still_since.setdefault(still, now)
                    if now - since >= FOE_WAITING_S:
                        continue  # it waits
                    a = max(conn.vehicle.getAccel(v), 0.5)
                    t_in = float(np.sqrt(2 * max(to_in, 0.0) / a))
                    t_out = float(np.sqrt(2 * to_out / a))
                out.append((e_in, e_out, t_in, t_out, brake_s))
        self._windows[link] = out
        return out

    @staticmethod
    def _gives_way(windows, link, front_m, length, speed, accel, max_speed) -> bool:
        """Must a car whose front is at arc ``front_m`` (at ``speed``, speeding up at
        ``accel`` to ``max_speed``) give way to a foe (:meth:`_foe_windows`)? Going now, it may
        pass a foe's stretch only :data:`FOE_TIME_GAP_S` after the foe has left it, or leave it
        so long before the foe arrives that the foe need not brake: it stays, over the time
        the car is on the stretch, a reaction time (:data:`FOE_TIME_GAP_S`, SUMO's tau) plus its
        braking distance from its speed away (Krauss's safe speed keeps that speed: measured
        with the bare 1 s, a major-road car braked at 4.48 m/s2 for a car still crossing).
        SUMO's gap acceptance on a minor link, with each foe's conflict point instead of the
        whole junction."""
        for e_in, e_out, t_in, t_out, brake_s in windows:
            d_in = link.stop_m + e_in - front_m
            d_out = link.stop_m + e_out - front_m + length
            if d_out <= 0:
                continue  # already past it
            me_in = _time_to_cover(max(d_in, 0.0), speed, accel, max_speed)
            me_out = _time_to_cover(d_out, speed, accel, max_speed)
            if me_in < t_out + FOE_TIME_GAP_S and t_in < me_out + FOE_TIME_GAP_S + brake_s:
                return True
        return False

    @staticmethod
    def _clear_time_s(link, length, speed, accel) -> float:
        """The time a car at ``speed`` before the link's stop line needs (speeding up at
        ``accel``) to leave the junction with its whole length."""
        way = link.exit_m + length - link.stop_m
        a = max(accel, 0.5)
        return float((-speed + np.sqrt(speed * speed + 2 * a * way)) / a)

    def _person_in_the_way(self, conn, link, f, length, width, speed, accel) -> bool:
        """Is a person on a crossing the link crosses, or about to step onto one (on the
        junction's walking area with the crossing next on its way) and within half a vehicle
        width plus 1 m of the route through the junction within the time the car needs to
        clear it (walking from the crossing's nearer end along it at its speed, at least
        1 m/s)?"""
        if link not in self._crossings:
            lanes = {c for via in link.vias for c in conn.lane.getInternalFoes(via)}
            crossings = sorted(c for c in lanes if _is_crossing_lane(c))
            junction = _junction_of(link)
            walks = tuple(
                e for e in conn.edge.getIDList() if re.fullmatch(rf":{re.escape(junction)}_w\d+", e)
            )
            shapes = {c.rpartition("_")[0]: np.asarray(conn.lane.getShape(c)) for c in crossings}
            self._crossings[link] = (shapes, walks)
        shapes, walks = self._crossings[link]
        if any(conn.edge.getLastStepPersonIDs(c) for c in shapes):
            return True  # Choice: nobody enters while a person is on the crossing
        tracks = []  # (start xy, velocity xy) of each person about to step on
        for w in walks:
            for p in conn.edge.getLastStepPersonIDs(w):
                nxt = conn.person.getNextEdge(p)
                if nxt not in shapes or conn.person.getSpeed(p) < 0.2:
                    continue  # not going there, or waiting (its signal, a gap)
                xy = np.asarray(conn.person.getPosition(p))
                ends = shapes[nxt][[0, -1]]
                near = int(np.argmin(np.hypot(*(ends - xy).T)))
                d = ends[1 - near] - ends[near]
                v = max(conn.person.getSpeed(p), 1.0) * d / max(np.hypot(*d), 1e-9)
                tracks.append((ends[near], v))
        if not tracks:
            return False
        t_clear = self._clear_time_s(link, length, speed, accel)
        arcs = np.arange(link.stop_m, link.exit_m + length + 0.5, 1.0)
        c, _ = f.centre_at(arcs)
        ts = np.linspace(0.0, t_clear, max(2, int(t_clear / 0.5) + 1))
        for (px, py), (vx, vy) in tracks:
            d = np.hypot(
                px + vx * ts[:, None] - c[None, :, 0], py + vy * ts[:, None] - c[None, :, 1]
            )
            if d.min() < width / 2 + 1.0:
                return True
        return False
