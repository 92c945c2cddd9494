"""Algorithm 1 of the paper: engagement, priorities, escape references [62]-[71].

Our reading, with the choices the paper leaves open (marked Choice here, in the code and in
docs/model.md):

* The goal. The escape frame (line 11) and the "way" of line 31 point at each agent's goal:
  its formation point p_if looked ahead along the formation's motion by lookahead_s, at most
  alpha_i (Choice: a tracking agent sits on p_if itself, so the way to it has no direction).
* In the way (Choice for the paper's d(O_i O_if, O_j) > mu~). Object o stands in agent i's way
  when i's rectangle, swept straight to its goal, would touch it (an exact separating-axis
  test); an engagement lasts while the sweep comes within eta of o (hysteresis).
* Engaging obstacles (lines 3-8): gap below mu_obstacle_m and in the way.
* Engaging agents (Choice; fixes the deadlocks of the published rule). A tracking agent
  engages a neighbour whose gap is below mu_m only once it is stuck: it is farther than
  stuck_distance_m (position error plus half-diagonal times heading error) from its formation
  reference and has not come 5 cm closer for stall_time_s. If the neighbour is in its way it
  goes round it; if not (two agents turning into each other), it moves to the nearest spot
  where it fits turned to its heading reference (a one-point escape, "make room"). A
  neighbour sitting on i's goal is never gone round: it has to move; unless i sits on the
  neighbour's goal too (a swapped pair side by side: neither would ever move).
  ``agent_engagement = "distance"`` restores the paper's rule. Cars (docs/cars.md): a car
  queued straight behind a neighbour whose slot moves does not make room; it waits for it
  to drive on (:meth:`Avoidance._queued`). A car stalled on its way round something backs
  up a car length first, and the engagement lasts until that backup ends.
* Yielding (lines 14-17, 35). An agent stands still (rho = 0) while a higher-priority agent
  (smaller index) goes round it; with ``yield_rule = "paper"`` not while it is engaged with
  two or more agents. Choice (``"strict"``): it goes on standing after that walk has ended
  while the walker still stands in its way, for at most stall_time_s (Avoidance._priorities).
* Side (lines 18-21). sigma = -1 (pass on the left, clockwise round o) if
  Lambda = max x^e + min x^e of o's corners in the escape frame is >= 0, else +1. For a circle,
  the sign of its centre's x^e [69], [70].
* Escape points (lines 39-41). Each engagement walks round o's escape polygon: the four
  corners of o inflated by alpha_i [62]-[65], or, for a circle, an octagon whose edges lie at
  r_e [71] from the centre, its first vertex the paper's point [69]/[70] pushed out by
  1/cos(pi/8). The first vertex is the paper's min |x^e| with sigma x^e > 0 (ties to the
  nearer one; stepped back along the walk while the straight way to it crosses o). The walk
  moves on to the next vertex in the sigma direction when the current one is reached (within
  eps, line 26: t_e := now and the frame is rebuilt), when the next one is in plain sight, or
  when the agent has stalled; only towards the goal: past the vertex nearest the goal the
  engagement ends (Choice: the paper does not say which point follows; this never oscillates
  and never wraps round to the far side). With several engagements the escape point is the
  current vertex with the least |x^e| (line 40). Heading reference phi_id = phi_if(t_e).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from itertools import compress

import numpy as np

from . import kernels
from .geometry import (
    half_diagonal,
    point_rect,
    rect_circle_distance,
    rect_rect_distance,
    segment_point_distance,
    segment_rect_distance,
    sweep_separation,
    vertices,
)
from .potentials import wrap_angle
from .vehicle import PARK_HEADING_TOL_RAD, PARK_LATERAL_TOL_M

AGENT, RECT, CIRCLE = "agent", "rect", "circle"
TRACKING, ESCAPING, YIELDING = "tracking", "escaping", "yielding"
_OCTAGON_STRETCH = 1.0 / np.cos(np.pi / 8)
LOS_MARGIN_M = 0.1  # clearance beyond the half-diagonal for a vertex to count as in sight
# a car's lane to its goal (Avoidance._engage_lane): candidates every LANE_STEP_M across the
# obstacle; clear when the car, swept along it, keeps LANE_MARGIN_M off every obstacle sensed
LANE_STEP_M = 0.02
LANE_MARGIN_M = 0.05
LANE_TIGHT_M = 1.0  # where the lane passes closer than this to an obstacle, it is tight
LANE_ALONG_TOL_M = 0.3  # lined up at the entry: this near it along the lane, ...
LANE_QUEUE_LENGTHS = 2.5  # a car waits this many lengths behind a higher-priority car lining up
_LANE_EXIT = -2  # the stall clock's waypoint while a car drives its lane to the exit
LANE_PATIENCE_S = 30.0  # a car that has not passed the gap this long after it took the lane
_TRACKING_REF = (None, 0)  # the stall clock's reference while an agent tracks its formation


class _Shapes:
    """Algorithm 1's geometry, one shape at a time: the compiled scalar kernels
    (core/kernels.py), or the numpy functions of core/geometry.py (the reference, with
    ``ControlParams(kernel="numpy")``); tests/test_geometry.py holds the two together."""

    def __init__(self, compiled: bool):
        self.compiled = compiled and kernels.HAVE_NUMBA

    def point_dist(self, px, py, x, y, phi, length, width) -> float:
        if self.compiled:
            return kernels.point_rect_dist1(px, py, x, y, phi, length, width)
        return float(point_rect(px, py, x, y, phi, length, width).dist)

    def segment_dist(self, p0x, p0y, p1x, p1y, x, y, phi, length, width) -> float:
        if self.compiled:
            return kernels.segment_rect_dist1(p0x, p0y, p1x, p1y, x, y, phi, length, width)
        a = (np.asarray(p0x), np.asarray(p0y), np.asarray(p1x), np.asarray(p1y))
        return float(segment_rect_distance(*a, x, y, phi, length, width))

    def sweep(self, *args) -> float:
        if self.compiled:
            return kernels.sweep_separation1(*(float(v) for v in args))
        return sweep_separation(*args)

    def corners(self, x, y, phi, length, width, inflate=0.0) -> np.ndarray:
        if self.compiled:
            return kernels.vertices1(x, y, phi, length, width, inflate)
        return vertices(x, y, phi, length, width, inflate=inflate)

    def least_gaps(self, *args) -> np.ndarray:
        return kernels.least_gaps(*args, use_numba=self.compiled)


@dataclass
class Engagement:
    """One engagement I_io = 1 of agent i with object o, and where i is in its walk round o."""

    kind: str
    index: object  # an agent's index, or an obstacle's (source, id)
    t_engaged: float
    sigma: int
    waypoint: int
    octagon_angle_rad: float = 0.0
    room: np.ndarray | None = None  # "make room": the one point to back off to
    backup: np.ndarray | None = None  # a car backing up before it drives on to the waypoint
    backed_up: bool = False  # it has, once, on this engagement
    lane: "Lane | None" = None  # a car's lane past the obstacle (Avoidance._engage_lane)


@dataclass
class Lane:
    """A car's straight lane to its standing goal through a gap (Avoidance._engage_lane).

    Points on it are given by their distance before the goal along ``direction``: the car
    lines up with it at ``entry`` (stage 1, a pose it parks into), then drives along it to
    ``exit``, past the obstacles (stage 2)."""

    goal: np.ndarray
    direction: np.ndarray
    entry: float
    exit: float
    t_start: float
    stage: int = 1

    def point(self, before_goal_m: float) -> np.ndarray:
        return self.goal - self.direction * before_goal_m

    def frame(self, p) -> tuple[float, float]:
        """(distance before the goal, offset to the left) of point p."""
        dx, dy = np.asarray(p, dtype=float) - self.goal
        ex, ey = self.direction
        return float(-(dx * ex + dy * ey)), float(ex * dy - ey * dx)


def escape_frame_angle(origin, goal) -> float:
    """phi_e of Algorithm 1 line 11: in the frame R(phi_e), the goal lies on +y."""
    return -np.pi / 2 + np.arctan2(goal[1] - origin[1], goal[0] - origin[0])


def to_frame(points, origin, phi_e):
    """P^e = R(phi_e) (P - origin) for points of shape (..., 2); returns x^e, y^e."""
    c, s = np.cos(phi_e), np.sin(phi_e)
    d = np.asarray(points, dtype=float) - origin
    return c * d[..., 0] + s * d[..., 1], -s * d[..., 0] + c * d[..., 1]


class Avoidance:
    """The bookkeeping of Algorithm 1 for all agents; touches only engaged pairs."""

    def __init__(self, n: int, params, length_m, width_m, car=None):
        self.n = n
        self.params = params
        self.car = np.zeros(n, dtype=bool) if car is None else np.asarray(car, dtype=bool)
        self.length = np.asarray(length_m, dtype=float)
        self.width = np.asarray(width_m, dtype=float)
        self.half_diag = half_diagonal(self.length, self.width)
        self.alpha = self.half_diag + params.eta_m  # [66]
        self.engaged: list[dict[tuple[str, int], Engagement]] = [{} for _ in range(n)]
        self.frame_origin = np.zeros((n, 2))
        self.frozen_heading = np.zeros(n)
        self.target = np.full((n, 2), np.nan)
        self._target_key: list[tuple[str, int] | None] = [None] * n
        self._progress_ref: list = [None] * n
        # _progress_ref[i] == _TRACKING_REF, kept as an array for the vectorised stall test
        self._progress_tracking = np.zeros(n, dtype=bool)
        self._progress_dist = np.full(n, np.inf)
        self._progress_t = np.zeros(n)
        self._last_rho = np.ones(n)
        self._obstacle_index: dict = {}
        self._geo = _Shapes(params.kernel != "numpy")
        self._lane_miss: list[tuple | None] = [None] * n  # (key, t) of the last lane not found
        self.on_lane = np.zeros(n, dtype=bool)  # cars following a lane now (_follow_lane)
        # every agent tracking: the mode column _priorities starts from (an object array's
        # copy: np.full of a str is a Python loop, 56 us at n = 1000 against 4)
        self._all_tracking = np.full(n, TRACKING, dtype=object)
        # the agent each one last yielded to (-1: none), and until when it may go on yielding
        # once that agent's walk round it has ended (_priorities)
        self._yielded_to = np.full(n, -1)
        self._yield_until = np.full(n, -np.inf)

    def remapped(self, old_of_new, length_m, width_m, car=None) -> "Avoidance":
        """The bookkeeping for a new set of agents: ``old_of_new[a]`` is new agent a's index
        here, or -1 for an agent that is new. Kept agents keep their engagements (those with
        agents that left are dropped), their escape points and their stall clocks."""
        old_of_new = np.asarray(old_of_new, dtype=int)
        new = Avoidance(len(old_of_new), self.params, length_m, width_m, car)
        new_of_old = {int(o): a for a, o in enumerate(old_of_new) if o >= 0}
        for a, o in enumerate(old_of_new):
            if o < 0:
                continue
            for key, e in self.engaged[o].items():
                if key[0] != AGENT:
                    new.engaged[a][key] = e
                elif key[1] in new_of_old:
                    k = (AGENT, new_of_old[key[1]])
                    new.engaged[a][k] = dataclasses.replace(e, index=k[1])
            tk = self._target_key[o]
            if tk is not None and tk[0] == AGENT:
                tk = (AGENT, new_of_old[tk[1]]) if tk[1] in new_of_old else None
            new._target_key[a] = tk if tk in new.engaged[a] else None
            if new._target_key[a] is not None:
                new.target[a] = self.target[o]
            new.frame_origin[a] = self.frame_origin[o]
            new.frozen_heading[a] = self.frozen_heading[o]
            new._progress_ref[a] = self._progress_ref[o]
            new._progress_tracking[a] = self._progress_tracking[o]
            new._progress_dist[a] = self._progress_dist[o]
            new._progress_t[a] = self._progress_t[o]
            new._last_rho[a] = self._last_rho[o]
            new._lane_miss[a] = self._lane_miss[o]
            new.on_lane[a] = self.on_lane[o]
            yielded = int(self._yielded_to[o])
            if yielded in new_of_old:  # a yield to an agent still there goes on
                new._yielded_to[a] = new_of_old[yielded]
                new._yield_until[a] = self._yield_until[o]
        return new

    # ----- the objects an agent can engage ------------------------------------------------
    def _shape(self, key, q, agents, obstacles):
        """The shape of agent (AGENT, index) or obstacle (kind, (source, id)); None if gone."""
        kind, k = key
        if kind == AGENT:
            return (q[k, 0], q[k, 1], q[k, 2], agents.length_m[k], agents.width_m[k])
        index = self._obstacle_index.get(key)
        if index is None:
            return None
        return tuple(obstacles.rects[index] if kind == RECT else obstacles.circles[index])

    def _corridor_distance(self, p, goal, key, shape):
        """Distance from the straight way p -> goal to the object (0 if it crosses it)."""
        if key[0] == CIRCLE:
            a = (np.asarray(p[0]), np.asarray(p[1]), np.asarray(goal[0]), np.asarray(goal[1]))
            return float(segment_point_distance(*a, shape[0], shape[1]) - shape[2])
        return self._geo.segment_dist(
            float(p[0]), float(p[1]), float(goal[0]), float(goal[1]), *map(float, shape)
        )

    def _point_distance(self, p, key, shape):
        if key[0] == CIRCLE:
            return float(np.hypot(p[0] - shape[0], p[1] - shape[1]) - shape[2])
        return self._geo.point_dist(float(p[0]), float(p[1]), *map(float, shape))

    def _waypoints(self, i, eng, shape):
        """The escape polygon of ``eng`` for agent i, clockwise, shape (m, 2)."""
        if eng.room is not None:
            return eng.room[None, :]
        if eng.kind == CIRCLE:
            r_e = shape[2] + self.alpha[i]  # [71]: r_obj + sqrt(a^2 + b^2)/2 + eta
            ang = eng.octagon_angle_rad - np.arange(8) * np.pi / 4
            rad = r_e * _OCTAGON_STRETCH
            return np.stack([shape[0] + rad * np.cos(ang), shape[1] + rad * np.sin(ang)], axis=-1)
        return self._geo.corners(*map(float, shape), float(self.alpha[i]))  # [62]-[65]

    # ----- the algorithm ------------------------------------------------------------------
    def update(
        self,
        t,
        q,
        qf,
        goal,
        agents,
        obstacles,
        close_pairs,
        close_obstacles,
        formation_heading,
        lane_cars=None,
    ):
        """One pass of Algorithm 1 at time t.

        close_pairs: (i, j) with i seeing j and d_ij < mu_m (ordered both ways; (m, 2) or a
            list of pairs).
        close_obstacles: (i, kind, k, near) with i sensing obstacle k and gap < mu_obstacle_m
            (near True), or, for a car, within the reach of its lane search (near False:
            only a lane is engaged, :meth:`_engage_lane`).
        goal: (n, 2) where each agent is heading for: its formation point, looked ahead along
            the formation's motion (the paper's frame and corridor use p_if itself, which is
            useless for a moving formation: a tracking agent sits on it, so "the way to it"
            has no direction. Choice: p_if + lookahead_s * pdot_if).
        formation_heading: phi_if(t) for every agent (frozen into phi_id on events).
        lane_cars: (n,) bool, the cars that look for a lane (:meth:`_engage_lane`; none if
            not given).
        Returns rho (n,) and mode (n,); the escape point of each agent (NaN while it tracks
        its formation) is left in ``self.target``, its heading reference in
        ``self.frozen_heading``.
        """
        # Choice: agents engage each other only when a tracking agent is stuck: it has not
        # come closer to its formation reference (position and heading) for stall_time_s.
        # While agents flow, the collision potential alone slides them past each other, as in
        # the paper's own runs; the escape walk and the yielding of Algorithm 1 break the
        # deadlocks the potential cannot (head-on, swaps, neighbours turning into each other).
        self.goal = goal
        # obstacles are known by (source, id), not by index: a co-simulation gathers a
        # different list every step, and an engagement must follow the same object
        keys = {RECT: obstacles.rect_keys, CIRCLE: obstacles.circle_keys}
        self._obstacle_index = {(kind, key): k for kind in keys for k, key in enumerate(keys[kind])}
        stuck = np.zeros(self.n, dtype=bool)
        self.on_lane[:] = False
        lanes = np.zeros(self.n, dtype=bool) if lane_cars is None else lane_cars
        r = self.half_diag
        free = np.ones(self.n, dtype=bool)
        free[list(compress(range(self.n), self.engaged))] = False
        dist = np.hypot(q[:, 0] - qf[:, 0], q[:, 1] - qf[:, 1]) + r * np.abs(
            wrap_angle(q[:, 2] - qf[:, 2])
        )
        far = np.flatnonzero(free & (dist > self.params.stuck_distance_m))
        if far.size:
            stuck[far] = self._stalled_tracking(far, t, dist[far])
        # lines 3-8, with the "in the way" test, and sides (18-21)
        pairs = np.asarray(close_pairs, dtype=np.int64).reshape(-1, 2)
        if self.params.agent_engagement == "stuck":  # only a stuck agent engages another
            pairs = pairs[stuck[pairs[:, 0]]]
        for i, key, near in [(i, (AGENT, j), True) for i, j in pairs.tolist()] + [
            (i, (kind, keys[kind][k]), near) for i, kind, k, near in close_obstacles
        ]:
            if key in self.engaged[i] or (
                key[0] == AGENT and not stuck[i] and self.params.agent_engagement == "stuck"
            ):
                continue
            shape = self._shape(key, q, agents, obstacles)
            if self._blocks(i, key, shape, q, for_engaging=True):
                if (
                    lanes[i]
                    and key[0] != AGENT
                    and self._engage_lane(i, key, t, q, agents, obstacles, formation_heading)
                ):
                    continue
                if near:
                    self._engage(i, key, shape, t, q, formation_heading)
            elif key[0] == AGENT and stuck[i] and not self._queued(i, key, shape, q, qf):
                # stuck beside a neighbour that is not in the way: the two are turning into
                # each other. Move to where the agent fits turned, then carry on.
                self._make_room(i, key, t, q, qf, agents, obstacles, formation_heading)

        engaged = list(compress(range(self.n), self.engaged))
        # line 31: release what no longer stands in the way (or is gone: an agent that left,
        # an obstacle no longer seen); the holonomic agents' tests at once (what each agent's
        # turn below changes is its own state only)
        gone = self._releases(engaged, q, agents, obstacles)
        for i in engaged:
            eng = self.engaged[i]
            for key in list(eng):
                if not self.car[i] and self._geo.compiled:  # tested at once above
                    if (i, key) in gone:
                        del eng[key]
                    continue
                shape = self._shape(key, q, agents, obstacles)
                if shape is None or (
                    eng[key].room is None
                    and eng[key].lane is None  # a lane ends in _follow_lane
                    and eng[key].backup is None  # a car backing up backs up (below)
                    and not self._blocks(i, key, shape, q, for_engaging=False)
                ):
                    del eng[key]
            if not eng:
                self.target[i] = np.nan
                self._target_key[i] = None
                continue
            key = self._target_key[i]
            if key not in eng:  # nothing followed yet, or what was followed is released
                self._choose_target(i, q, agents, obstacles)
                key = self._target_key[i]
            e = eng[key]
            shape = self._shape(key, q, agents, obstacles)
            if e.lane is not None:
                self._follow_lane(i, key, e, shape, t, q, agents, obstacles, formation_heading)
                continue
            wp = self._waypoints(i, e, shape)  # (the walk's state does not change below)
            self.target[i] = wp[e.waypoint]
            if e.backup is not None:
                dist = float(np.hypot(*(q[i, :2] - e.backup)))
                if dist < self.params.eps_m or self._stalled(i, t, dist, key, -1):
                    e.backup = None  # backed up (or as far as it could): on to the waypoint
                else:
                    self.target[i] = e.backup
                    continue
            # line 26: escape point reached -> t_e := now, next vertex, new frame.
            # Choice: an escape point the agent has stopped getting closer to (another agent
            # or a corner holds it off) counts as reached, so the walk goes on.
            # Choice: so is one from which the next vertex is in plain sight (the straight way
            # to it keeps the agent's half-diagonal off o): the walk cuts the corner instead of
            # stopping on it, a taut string round o.
            dist = float(np.hypot(*(q[i, :2] - self.target[i])))
            stalled = self._stalled(i, t, dist, key, e.waypoint)
            if stalled and self.car[i] and agents.reverse[i] and e.room is None:
                # Choice (cars): stalled on the way to a waypoint (no room to turn towards it),
                # a car that may reverse first backs up a car length straight behind it, then
                # drives on to the same waypoint (a three-point turn); the walk goes on only
                # once it stalls again after that.
                if not e.backed_up:
                    heading = np.array([np.cos(q[i, 2]), np.sin(q[i, 2])])
                    e.backup = q[i, :2] - self.length[i] * heading
                    e.backed_up = True
                    self.target[i] = e.backup
                    continue
            if dist < self.params.eps_m or stalled or self._next_in_sight(i, q, e, key, shape, wp):
                nxt = (e.waypoint + (1 if e.sigma < 0 else -1)) % len(wp)
                goal = self.goal[i]
                # Choice: the walk goes on only while the next vertex is nearer the goal, so it
                # never wraps round to the far side; past the best vertex the engagement ends
                # and the agent tracks its formation point again (re-engaging if still blocked).
                if np.hypot(*(wp[nxt] - goal)) < np.hypot(*(wp[e.waypoint] - goal)):
                    e.waypoint = nxt
                else:
                    del eng[key]
                self.frame_origin[i] = q[i, :2]
                self.frozen_heading[i] = formation_heading[i]
                if eng:
                    self._choose_target(i, q, agents, obstacles)
                else:
                    self.target[i] = np.nan
                    self._target_key[i] = None

        return self._priorities(t, q, agents)

    def _releases(self, engaged, q, agents, obstacles) -> set:
        """(i, key) of the holonomic agents ``engaged`` whose engagement with ``key`` line 31
        releases now: the object is gone, or no longer in the way (:meth:`_blocks` with
        ``for_engaging=False``, here for all of them in one compiled loop,
        kernels.still_blocks: the same scalar kernels in the same order). Empty without the
        compiled kernels (update then tests each in turn)."""
        gone: set = set()
        if not self._geo.compiled:
            return gone
        keys, ci, kinds, index = [], [], [], []  # each test: its agent, the object's kind, index
        for i in engaged:
            if self.car[i]:
                continue
            for key, e in self.engaged[i].items():
                k = key[1] if key[0] == AGENT else self._obstacle_index.get(key)
                if k is None:
                    gone.add((i, key))  # no longer seen
                    continue
                if e.room is not None or e.lane is not None or e.backup is not None:
                    continue  # a room, a lane, a backup end elsewhere
                keys.append((i, key))
                ci.append(i)
                kinds.append(key[0])
                index.append(k)
        if not keys:
            return gone
        ci, index, kinds = np.asarray(ci, np.int64), np.asarray(index, np.int64), np.array(kinds)
        a, r, c = kinds == AGENT, kinds == RECT, kinds == CIRCLE
        cj = np.where(a, index, -1)  # the agent an object is (-1: an obstacle)
        shapes = np.empty((len(keys), 5))
        j = index[a]
        shapes[a] = np.column_stack([q[j], agents.length_m[j], agents.width_m[j]])
        shapes[r] = obstacles.rects[index[r]]
        circles = obstacles.circles[index[c]]
        # a circle counts as its bounding square (as in _blocks)
        shapes[c] = np.column_stack(
            [circles[:, 0], circles[:, 1], np.zeros(len(circles)), 2 * circles[:, 2],
             2 * circles[:, 2]]
        )  # fmt: skip
        blocks = kernels.still_blocks(
            ci, cj, shapes, kernels._f64(self.goal), kernels._f64(q), kernels._f64(self.length),
            kernels._f64(self.width), kernels._f64(self.alpha), float(self.params.eta_m),
        )  # fmt: skip
        gone.update(k for k, b in zip(keys, blocks.tolist()) if not b)
        return gone

    def _yield_on(self, t, q, agents, walks, yielding) -> None:
        """The yields that outlast the walk that began them (see _priorities); ``yielding``
        is changed in place."""
        first: dict[int, int] = {}  # j yields to the highest-priority agent going round it
        for i, j in walks:
            if i < j:
                first[j] = min(i, first.get(j, i))
        for j, i in first.items():
            self._yielded_to[j] = i
        walked = np.flatnonzero(yielding)
        self._yield_until[walked] = t + self.params.stall_time_s
        waiting = np.flatnonzero((self._yielded_to >= 0) & ~yielding)
        if not waiting.size:
            return
        for j in waiting.tolist():
            i = int(self._yielded_to[j])
            key = (AGENT, i)
            if (
                t <= self._yield_until[j]
                and self._sweep_separation(j, self._shape(key, q, agents, None), q)[0] <= 0.0
            ):
                yielding[j] = True
            else:
                self._yielded_to[j] = -1

    def _next_in_sight(self, i, q, e, key, shape, wp) -> bool:
        """Is the walk's next vertex (of its escape polygon ``wp``) in plain sight?"""
        if e.room is not None:
            return False
        nxt = wp[(e.waypoint + (1 if e.sigma < 0 else -1)) % len(wp)]
        clear = self._corridor_distance(q[i, :2], nxt, key, shape)
        return clear > self.half_diag[i] + LOS_MARGIN_M

    def _stalled(self, i, t, dist, key, waypoint) -> bool:
        """True once agent i has not come closer to the same reference for stall_time_s."""
        ref = (key, waypoint)
        if (
            self._progress_ref[i] != ref
            or dist < self._progress_dist[i] - 0.05
            or self._last_rho[i] == 0
        ):
            self._progress_ref[i], self._progress_dist[i], self._progress_t[i] = ref, dist, t
            self._progress_tracking[i] = ref == _TRACKING_REF
            return False
        if t - self._progress_t[i] > self.params.stall_time_s:
            self._progress_ref[i] = None
            self._progress_tracking[i] = False
            return True
        return False

    def _stalled_tracking(self, idx, t, dist) -> np.ndarray:
        """:meth:`_stalled` with the formation reference, for the agents ``idx`` at once."""
        reset = (
            ~self._progress_tracking[idx]
            | (dist < self._progress_dist[idx] - 0.05)
            | (self._last_rho[idx] == 0)
        )
        for i in idx[reset]:
            self._progress_ref[i] = _TRACKING_REF
        self._progress_tracking[idx[reset]] = True
        self._progress_dist[idx[reset]] = dist[reset]
        self._progress_t[idx[reset]] = t
        stalled = ~reset & (t - self._progress_t[idx] > self.params.stall_time_s)
        for i in idx[stalled]:
            self._progress_ref[i] = None
        self._progress_tracking[idx[stalled]] = False
        return stalled

    def _blocks(self, i, key, shape, q, for_engaging):
        """Does object ``key`` stand in agent i's way to its goal?

        Choice for the paper's d(O_i O_if, O_j) > mu~ (line 31): the agent's own rectangle,
        swept straight to the goal, would touch o (to engage), or come within eta of it (to
        stay engaged: hysteresis). A circle counts as its bounding square here.
        """
        # Choice: a neighbour sitting on i's goal is never gone round; it has to move. Unless
        # i sits on the neighbour's goal too (two agents whose goals are swapped, side by
        # side): then neither would ever move, so i goes round it like anything else in its
        # way (and the one of lower priority yields while the other does).
        if key[0] == AGENT and self._point_distance(self.goal[i], key, shape) <= self.alpha[i]:
            j = key[1]
            gx, gy = self.goal[j]
            mine = self._geo.point_dist(
                float(gx), float(gy), *map(float, q[i]), self.length[i], self.width[i]
            )
            if mine > self.alpha[j]:
                return False
        if key[0] == CIRCLE:
            shape = (shape[0], shape[1], 0.0, 2 * shape[2], 2 * shape[2])
        sep, stay = self._sweep_separation(i, shape, q)
        return sep <= (0.0 if for_engaging else stay)

    def _sweep_separation(self, i, shape, q) -> tuple[float, float]:
        """How far agent i's rectangle, swept straight to its goal, stays off the rectangle
        ``shape`` (negative: they overlap), and the hysteresis an engagement keeps (eta; 0
        for a car)."""
        d = self.goal[i] - q[i, :2]
        heading, stay = q[i, 2], self.params.eta_m
        if self.car[i]:
            # Choice: a car drives its way lined up with it (forwards or backwards), so its
            # rectangle is swept turned to the way; and it stays engaged only while that
            # sweep touches o (no hysteresis of eta: a gap a car fits through is taken, not
            # gone round)
            way = np.arctan2(d[1], d[0])
            heading = way if np.cos(way - heading) >= 0 else way + np.pi
            stay = 0.0
        sep = self._geo.sweep(
            q[i, 0], q[i, 1], heading, self.length[i], self.width[i], d[0], d[1], *shape
        )
        return sep, stay

    def _engage(self, i, key, shape, t, q, formation_heading):
        """Record t_io (line 5), rebuild the frame at p_i(t_e), t_e = t_io, pick a side."""
        origin = q[i, :2].copy()
        phi_e = escape_frame_angle(origin, self.goal[i])
        self.frame_origin[i] = origin
        self.frozen_heading[i] = formation_heading[i]
        if key[0] == CIRCLE:
            xe, _ = to_frame(np.asarray(shape[:2]), origin, phi_e)
            sigma = -1 if xe > 0 else 1
            # [69]/[70]: the point beside the circle on the passing side; vertex 0 is on the
            # frame's +x (right) side, vertex 4 on its left.
            eng = Engagement(key[0], key[1], t, sigma, 4 if sigma < 0 else 0, phi_e)
        else:
            corners = self._geo.corners(*map(float, shape))
            xe, _ = to_frame(corners, origin, phi_e)
            lam = xe.max() + xe.min()
            sigma = -1 if lam >= 0 else 1
            eng = Engagement(key[0], key[1], t, sigma, 0)
            eng.waypoint = self._first_vertex(i, eng, shape, origin, phi_e)
        self.engaged[i][key] = eng

    def _engage_lane(self, i, key, t, q, agents, obstacles, formation_heading) -> bool:
        """Choice (cars): a lane past the obstacle ``key`` instead of the walk round it.

        The walk round one obstacle's inflated corners cannot find a gap between two (a car
        between two parked cars: the escape points of one lie across the other), and a car
        gets through a tight gap only lined up with it. So a car that an obstacle blocks first
        looks for a straight lane to its goal: the lines through the goal and points every
        LANE_STEP_M across the obstacle (on the line through its centre across the way, as far
        as the two half-diagonals and a metre either side); a lane is clear when the car's
        rectangle, lined up with it and swept along it from abreast of the car to the goal,
        keeps LANE_MARGIN_M off every obstacle the car senses. Of the clear lanes it takes the
        one nearest the straight way in direction (another lane it already follows, if it
        has one: one lane past all of them) and follows it (:meth:`_follow_lane`). Returns
        False when no lane is clear: then the walk, as for any agent.
        """
        lane = self._lane_of(i)
        miss = self._lane_miss[i]
        if lane is None and miss is not None and miss[0] == key:
            if t - miss[1] < self.params.stall_time_s:  # looked for lately: not again yet
                return False
        if lane is None:
            lane = self._find_lane(i, key, t, q, agents, obstacles)
        if lane is None:
            self._lane_miss[i] = (key, t)
            return False
        self.frame_origin[i] = q[i, :2].copy()
        self.frozen_heading[i] = formation_heading[i]
        self.engaged[i][key] = Engagement(key[0], key[1], t, 0, 0, lane=lane)
        return True

    def _lane_of(self, i) -> "Lane | None":
        """The lane agent i follows (one for all its engagements on it), or None."""
        return next((e.lane for e in self.engaged[i].values() if e.lane is not None), None)

    def _drop_lane(self, i, lane) -> None:
        """End every engagement of agent i on ``lane``."""
        for key in [k for k, e in self.engaged[i].items() if e.lane is lane]:
            del self.engaged[i][key]
        self.on_lane[i] = False

    def _sensed_rects(self, i, p, agents, obstacles) -> np.ndarray:
        """(m, 5) the rectangles agent i at p senses, circles as their bounding squares."""
        return obstacles.as_rects(*obstacles.within(p[0], p[1], agents.sensing_range_m[i]))

    def _find_lane(self, i, key, t, q, agents, obstacles) -> "Lane | None":
        """The clear lane of :meth:`_engage_lane` nearest the straight way, or None; its
        entry is the first point where the car on it would pass within LANE_TIGHT_M of an
        obstacle, its exit a car length past the last."""
        p, goal = q[i, :2], np.asarray(self.goal[i], dtype=float)
        way = goal - p
        dist = float(np.hypot(*way))
        if dist < 1e-9:
            return None
        u = way / dist
        across = np.array([-u[1], u[0]])
        shape = self._shape(key, q, agents, obstacles)
        centre = np.array(shape[:2], dtype=float)
        extent = shape[2] if key[0] == CIRCLE else 0.5 * np.hypot(shape[3], shape[4])
        reach = extent + self.half_diag[i] + 1.0
        offsets = np.arange(-reach, reach + LANE_STEP_M / 2, LANE_STEP_M)
        gate = centre + offsets[:, None] * across
        d = goal - gate
        d /= np.hypot(d[:, 0], d[:, 1])[:, None]
        along = (goal - p) @ d.T  # how far the goal is along each lane, from abreast of the car
        start = goal - along[:, None] * d
        heading = np.arctan2(d[:, 1], d[:, 0])
        clear = along > 0
        L, W = self.length[i], self.width[i]
        rects = self._sensed_rects(i, p, agents, obstacles)
        for o in rects:
            sep = sweep_separation(
                start[:, 0], start[:, 1], heading, L, W, along * d[:, 0], along * d[:, 1], *o
            )
            clear &= sep >= LANE_MARGIN_M
        if not clear.any():
            return None
        turn = np.abs(wrap_angle(heading - np.arctan2(u[1], u[0])))
        k = int(np.argmin(np.where(clear, turn, np.inf)))
        # where on it the car passes close to an obstacle (samples every 0.25 m)
        before = np.arange(0.0, along[k] + 0.25, 0.25)
        at = goal - before[:, None] * d[k]
        gap = np.full(len(before), np.inf)
        for o in rects:
            dd = rect_rect_distance(at[:, 0], at[:, 1], heading[k], L, W, *o).dist
            gap = np.minimum(gap, dd)
        tight = before[gap < LANE_TIGHT_M]
        if not tight.size:
            return None  # nothing is close on it: the straight way does
        return Lane(goal, d[k], float(tight.max()), float(max(tight.min() - L, 0.0)), t)

    def _follow_lane(self, i, key, e, shape, t, q, agents, obstacles, formation_heading):
        """A car on its lane (:meth:`_engage_lane`). Stage 1: its reference is the entry pose
        (the lane's point ``entry``, turned along it), parked into as a standing slot is
        (core/vehicle.py's park: the shortest way a car can drive to it); once
        within LANE_ALONG_TOL_M of it along the lane, and within park's tolerances across it
        and in heading, stage 2: the exit pose, driven to along the lane. There the lane ends
        (every engagement on it). A car still on stage 1 LANE_PATIENCE_S after it took the
        lane gives it up for the walk round the obstacle."""
        lane = e.lane
        self.on_lane[i] = True
        before, left = lane.frame(q[i, :2])
        theta = float(np.arctan2(lane.direction[1], lane.direction[0]))
        psi = abs(float(wrap_angle(q[i, 2] - theta)))
        lined_up = abs(left) < PARK_LATERAL_TOL_M and psi < PARK_HEADING_TOL_RAD
        if lane.stage == 1 and lined_up and before < lane.entry + LANE_ALONG_TOL_M:
            lane.stage = 2
        elif lane.stage == 2 and self._stalled(i, t, before, key, _LANE_EXIT):
            # stuck in the gap's mouth (not lined up well enough to go in): line up again
            lane.stage = 1
        if lane.stage == 2 and before <= lane.exit + self.params.eps_m:
            self._drop_lane(i, lane)
            self.target[i] = np.nan
            self._target_key[i] = None
            if self.engaged[i]:
                self._choose_target(i, q, agents, obstacles)
            return
        if lane.stage == 1 and t - lane.t_start > LANE_PATIENCE_S:
            self._drop_lane(i, lane)
            self._engage(i, key, shape, t, q, formation_heading)
            self._choose_target(i, q, agents, obstacles)
            return
        self.frozen_heading[i] = theta
        if lane.stage == 2:
            self.target[i] = lane.point(lane.exit)
            return
        # Choice: cars queue for a gap by priority (lines 14-17): one of higher priority
        # lining up at an entry near this one (within two car lengths) goes first; this car's
        # slot is LANE_QUEUE_LENGTHS of its lengths farther back for each (room for the one
        # ahead to back up and drive in again)
        mine = lane.point(lane.entry)
        ahead = 0
        for j in range(i):
            other = self._lane_of(j)
            if other is not None and other.stage == 1:
                ahead += np.hypot(*(other.point(other.entry) - mine)) < 2 * self.length[i]
        self.target[i] = lane.point(lane.entry + ahead * LANE_QUEUE_LENGTHS * self.length[i])

    def _queued(self, i, key, shape, q, qf) -> bool:
        """Choice (cars): is car i queued behind neighbour ``key``: does the neighbour stand
        straight ahead of it (its rectangle, driven mu_m straight on, would touch it), and
        does the neighbour's slot move (so that it drives on; one parked in a standing slot
        does not)? A queued car waits; it does not make room beside the car ahead. (It did:
        it stood while its slot drove on, the car behind came up and made room in turn, and
        the jam went round the paper's circle for good.)"""
        if not self.car[i]:
            return False
        j = key[1]
        if not np.any(self.goal[j] != qf[j, :2]):  # the goal is looked ahead along the slot's
            return False  # motion: a standing slot's goal is the slot
        x, y, phi = map(float, q[i])
        ahead = self.params.mu_m
        dx, dy = ahead * np.cos(phi), ahead * np.sin(phi)
        return self._geo.sweep(x, y, phi, self.length[i], self.width[i], dx, dy, *shape) <= 0.0

    def _make_room(self, i, key, t, q, qf, agents, obstacles, formation_heading):
        """Choice: the escape point of a turning conflict (the paper has none).

        The nearest point (rings of 0.25 m to 3 m round the agent, 16 directions; on the ring
        the one nearest its formation point) where the agent's rectangle, turned to phi_if,
        keeps eta / 2 from every agent and obstacle it sees: it goes there, turns, and tracks
        its formation again. If no such point is near, nothing is engaged.
        """
        p = q[i, :2]
        ang = np.arange(16) * np.pi / 8
        ring = np.stack([np.cos(ang), np.sin(ang)], axis=-1)
        centre = np.hypot(q[:, 0] - p[0], q[:, 1] - p[1])
        near = centre <= agents.comm_range_m[i]
        near[i] = False
        seen = np.flatnonzero(near)
        h = qf[i, 2]
        L, W = self.length[i], self.width[i]
        # a neighbour whose circumscribed circle stays eta / 2 off every candidate's cannot
        # make one fail (the clearances only decide ok below)
        reach = centre[seen] - self.half_diag[seen] - self.half_diag[i] - self.params.eta_m / 2
        room = None
        for radius in (0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 2.5, 3.0):
            cand = p + radius * ring
            clear = np.full(len(cand), np.inf)
            others = seen[reach <= radius + 1e-9]
            if others.size:  # every candidate against every neighbour at once
                d = self._geo.least_gaps(
                    cand[:, 0], cand[:, 1], h, L, W, q[others, 0], q[others, 1], q[others, 2],
                    agents.length_m[others], agents.width_m[others],
                )  # fmt: skip
                clear = np.minimum(clear, d)
            if len(obstacles.rects):
                o = obstacles.rects
                clear = np.minimum(
                    clear, self._geo.least_gaps(cand[:, 0], cand[:, 1], h, L, W, *o.T)
                )
            if len(obstacles.circles):
                c = obstacles.circles
                d = rect_circle_distance(cand[:, None, 0], cand[:, None, 1], h, L, W, *c.T).dist
                clear = np.minimum(clear, d.min(axis=1))
            ok = clear >= self.params.eta_m / 2
            if ok.any():
                dgoal = np.hypot(*(cand - qf[i, :2]).T)
                dgoal[~ok] = np.inf
                room = cand[int(np.argmin(dgoal))]
                break
        if room is None:
            return
        self.frame_origin[i] = p.copy()
        self.frozen_heading[i] = formation_heading[i]
        self.engaged[i][key] = Engagement(key[0], key[1], t, 0, 0, room=room)

    def _first_vertex(self, i, eng, shape, origin, phi_e) -> int:
        """Line 40 for a new engagement, made safe to drive to in a straight line."""
        wp = self._waypoints(i, eng, shape)
        xe, _ = to_frame(wp, origin, phi_e)
        ok = eng.sigma * xe > 0
        dist = np.hypot(*(wp - origin).T)
        if not ok.any():
            k = int(np.argmax(eng.sigma * xe))
        else:
            score = np.where(ok, np.abs(xe), np.inf)
            best = score.min()
            ties = np.flatnonzero(score <= best + 1e-9)
            k = int(ties[np.argmin(dist[ties])])
        step_back = 1 if eng.sigma > 0 else -1
        for _ in range(len(wp) - 1):
            crossing = self._geo.segment_dist(
                float(origin[0]), float(origin[1]), float(wp[k, 0]), float(wp[k, 1]),
                *map(float, shape),
            )  # fmt: skip
            if crossing > 0:
                break
            k = (k + step_back) % len(wp)
        return k

    def _choose_target(self, i, q, agents, obstacles):
        """Lines 39-41: the current vertex with the least |x^e| over i's engagements."""
        origin = self.frame_origin[i]
        phi_e = escape_frame_angle(origin, self.goal[i])
        best, best_key, best_point = np.inf, None, None
        for key, e in self.engaged[i].items():
            if e.lane is not None:
                point = e.lane.point(e.lane.entry if e.lane.stage == 1 else e.lane.exit)
            else:
                shape = self._shape(key, q, agents, obstacles)
                point = self._waypoints(i, e, shape)[e.waypoint]
            xe, _ = to_frame(point, origin, phi_e)
            if abs(xe) < best:
                best, best_key, best_point = abs(xe), key, point
        self.target[i] = best_point
        self._target_key[i] = best_key

    def _priorities(self, t, q, agents):
        """rho_i: stand still while a higher-priority agent goes round you (lines 14-17, 35).

        Choice (``yield_rule = "strict"``): and after its walk round you has ended, while it
        still stands in your way (your rectangle swept straight to your goal touches it), for
        at most stall_time_s after its last pass. Why: a walk round a neighbour ends as soon
        as the neighbour no longer stands in the walker's way, which for a swapped pair in a
        moving line (each beside the other's slot) came within half a second, long before the
        walker had left the yielder's way; the yielder then drove on into it, the potentials
        held the two side by side, and Algorithm 1 engaged them again and again (the line past
        its obstacles, seed 1 at 0.05 s: agents 9 and 10 from 30 s to 43 s, in formation at
        44.6 s; with this rule at 38.6 s).
        """
        n = self.n
        rho = np.ones(n)
        escaped_by_higher = np.zeros(n, dtype=bool)
        engaged = list(compress(range(n), self.engaged))
        # the walks round agents (not the make-room points): i goes round j
        walks = [
            (i, j)
            for i in engaged
            for (kind, j), e in self.engaged[i].items()
            if kind == AGENT and e.room is None
        ]
        involved = np.zeros(n, dtype=int)  # sum_j I_ij of line 35: i's distinct partners
        if walks:
            i, j = np.array(walks, dtype=np.int64).T
            escaped_by_higher[j[i < j]] = True
            both = np.unique(np.concatenate([i * n + j, j * n + i]))  # (agent, partner) once
            involved = np.bincount(both // n, minlength=n)
        yielding = escaped_by_higher
        if self.params.yield_rule == "paper":
            yielding &= involved < 2
        else:
            self._yield_on(t, q, agents, walks, yielding)

        rho[yielding] = 0.0
        self._last_rho = rho
        mode = self._all_tracking.copy()
        mode[engaged] = ESCAPING
        mode[yielding] = YIELDING
        return rho, mode
