"""The control law [48]-[49] and a guarded integrator of qdot = u [18].

``FormationController.command`` evaluates the distributed law for every agent at one instant;
``FormationController.step`` advances the closed loop over an outer step of any length by
sub-steps that can never make two shapes touch.

The guard. Over a sub-step of length h an agent moving with translation dp and rotation dphi
moves none of its points farther than s_i = |dp| + |dphi| r_i (r_i its half-diagonal). Each
agent's clearance g_i is its least gap to what it sees, capped by a horizon that bounds the gap
to what it does not see (R_i - r_i - r_max for agents, nu_i - r_i for obstacles). The step is
chosen so that s_i <= b_i = min(f g_i, g_i - g_min) / 2 (f = ``guard_fraction``, g_min =
GUARD_FLOOR_M), and where the minimum sub-step would exceed it the agent's motion is scaled down
to it. Then s_i + s_j <= min(f g_ij, g_ij - g_min) for every pair and s_i <= the same of g_ik
for every static obstacle, so every gap keeps at least (1 - f) of itself and never falls below
g_min over every sub-step, in continuous time, not only at the sample points: no collision and
no touch at any step length. (Above g_min / (1 - f), 2 mm, b_i is f g_i / 2. Without the floor a
gap keeps (1 - f) of itself per sub-step, and a motion that closes it at every sub-step takes
it to 0 in floating point within some fifty: two cars side by side, pushed apart, whose arcs
swing their ends into each other did, tests/test_vehicle.py.) Car-like agents
(``Agents.model == "bicycle"``) move on arcs instead of straight lines; for them s_i is the
swept bound of :func:`rect_platoon.core.vehicle.swept_bound_m`, the farthest any point of the
rectangle travels on the arc, and the argument is unchanged.
The sub-steps are local: only the clusters of agents near contact take short ones, each on its
own clock, and a cross-cluster budget keeps the argument exact between clusters
(:meth:`FormationController._advance`).

Integration. The goal term of [49] with a tracked reference q_d(t) is linear,
qdot = -c k (q - q_d) + qdot_d, and is integrated exactly over the sub-step (exponential
decay of the error towards the moving reference); the repulsion terms -c D, -c E are
integrated by explicit Euler, which the guard keeps stable. Both integrate the same ODE [61].
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from itertools import repeat

import numpy as np

from . import kernels
from .avoidance import AGENT, CIRCLE, RECT, TRACKING, Avoidance
from .formations import Formation, PathFormation
from .geometry import rect_circle_distance
from .kernels import (
    accumulate_pairs,
    agent_pairs_distance,
    pair_distance,
    pairs_in_range,
    scatter_min,
)
from .model import Agents, ControlParams, Obstacles
from .neighbours import neighbour_pairs, obstacle_candidates
from .potentials import wrap_angle
from .vehicle import (
    KEEP_GEAR_GAP_M,
    KEEP_GEAR_SHARE,
    arc_motion,
    free_way_m,
    limited_speed,
    nearest_twist,
    park,
    swept_bound_m,
    turn_about,
)

GUARD_FLOOR_M = 1e-3  # the least gap the guard keeps (the module docstring)
VERLET_SKIN_M = 2.0  # margin of the neighbour list: searched again after 1 m of motion
DRIFT_SKIN_M = 0.2  # margin of a cluster's own pair list: filtered again after 0.1 m of motion
# a car's way ahead (FormationController._clear_arc_twist): sampled every CLEAR_STEP_M along
# its arc, over its stopping distance plus CLEAR_LOOKAHEAD_M; clear when CLEAR_MARGIN_M off
CLEAR_STEP_M = 0.02
CLEAR_LOOKAHEAD_M = 0.5
CLEAR_MARGIN_M = 0.02
LANE_REACH_LENGTHS = 3.0  # a car looks for a lane past obstacles this many lengths away


@dataclass(frozen=True)
class Command:
    """The law evaluated at one instant for all n agents.

    rho (n,); q_ref (n, 3) is q_id, q_formation (n, 3) is q_if; q_ref_dot (n, 3) is qdot_id;
    tracking (n,) marks agents whose q_id is q_if; repulse (n, 3) is -(c1 D, c2 E), the
    velocity the collision and obstacle potentials ask for; clearance_m (n,) is g_i;
    mode (n,) is tracking / escaping / yielding; u (n, 3) is the commanded velocity [49];
    obstacle_time_s (n,) is the longest sub-step agent i's moving obstacles allow;
    agent_gap_m, obstacle_gap_m (n,) are each agent's least gap to the agents in range (it
    sees them or they see it) and to the obstacles it senses (inf where there are none).
    repulse_agents (n, 3), where a car may drive on a lane: the collision potential's part of
    repulse alone, without the obstacles' (:meth:`FormationController._clear_arc_twist`).
    """

    rho: np.ndarray
    q_ref: np.ndarray
    q_ref_dot: np.ndarray
    q_formation: np.ndarray
    tracking: np.ndarray
    repulse: np.ndarray
    clearance_m: np.ndarray
    mode: np.ndarray
    u: np.ndarray
    obstacle_time_s: np.ndarray
    agent_gap_m: np.ndarray | None = None
    obstacle_gap_m: np.ndarray | None = None
    repulse_agents: np.ndarray | None = None


class FormationController:
    """The distributed controller for n rectangular agents and a formation reference."""

    def __init__(self, params: ControlParams, agents: Agents, formation: Formation):
        if formation.n != agents.n:
            raise ValueError(f"formation: expected {agents.n} agents, got {formation.n}")
        agents.check_ranges(params)
        self.params = params
        self.agents = agents
        self.formation = formation
        self.avoidance = Avoidance(
            agents.n, params, agents.length_m, agents.width_m, car=agents.car
        )
        self._numba = params.kernel != "numpy"
        self._verlet = None  # (positions at the search, i, j) of the candidate pairs
        # (that list, a cluster mask, the positions then, the pairs of a member it may need)
        self._verlet_cluster = None
        self._car = agents.car
        self.speed_mps = np.zeros(agents.n)  # car-like agents' rear-axle speeds (signed)
        self._parking = np.zeros(agents.n, dtype=int)  # cars parking: 1 forwards, 2 backwards
        self._gear = np.zeros(agents.n)  # +1 forwards, -1 reverse, 0 not yet moved
        self._stood_since = np.full(agents.n, -np.inf)  # when each car last came to a stop
        # an observer of the motion, for analysis: called after every sub-step with each
        # agent's clock (n,), the poses q (n, 3; they change in place: copy what is kept) and
        # the agents that moved in it (n,) bool. Not carried over by with_agents (the indices
        # change there).
        self.on_substep = None

    def agent_pairs(self, q, local=None):
        """The pairs (i < j, in lexicographic order) where one sees the other: centres within
        R_i or R_j, with whether i sees j and j sees i. Found with a k-d tree (about
        N log N), never over all N^2 pairs.

        A Verlet list: the tree search runs with a margin (``VERLET_SKIN_M``) and is reused
        until some agent has moved half the margin since, so no pair can have come into range
        unseen; each call filters the list by the current distances. Exact, and the search
        runs once every few steps instead of every sub-step.

        ``local``: (cluster, rows, label, horizon) of a cluster's sub-step: only the pairs
        that sub-step needs (:func:`.kernels.local_pairs`), out of the list's pairs with a
        ``cluster`` member, which are kept while the list and the mask (the same object) are:
        a cluster's sub-steps look at their own pairs only, not every agent's.
        """
        ag = self.agents
        xy = q[:, :2]
        if local is None:
            v = self._pair_lists(q)
            return pairs_in_range(xy, v[1], v[2], ag.comm_range_m, self._numba)
        cluster, rows, label, horizon = local
        kept = self._cluster_list(q, cluster, label, horizon)
        return kernels.local_pairs(
            xy, kept[3], kept[4], rows, label, ag.comm_range_m, ag.half_diagonal_m,
            ag.inscribed_m, self._slope_m, horizon, self._numba,
        )  # fmt: skip

    def _horizon_m(self) -> np.ndarray:
        """Each agent's clearance before any gap is counted (a new array): the least of its
        neighbours' farthest point within comm range and its sensing range's."""
        ag = self.agents
        r = ag.half_diagonal_m
        return np.minimum(ag.comm_range_m - r - r.max(), ag.sensing_range_m - r)

    @property
    def _push_limit(self) -> np.ndarray:
        """The heading push's bound (rad/s, per agent): its corners at push_corner_speed_mps."""
        return self.params.push_corner_speed_mps / self.agents.half_diagonal_m

    @property
    def _slope_m(self) -> float:
        """Where the collision potential's slope vanishes: sqrt(b_agent) [29]."""
        return float(np.sqrt(self.params.b_agent))

    def _pair_lists(self, q):
        """The Verlet list of :meth:`agent_pairs` at q: (positions at its search, i, j),
        searched again once some agent has moved half its skin."""
        xy = q[:, :2]
        v = self._verlet
        if v is None or kernels.moved_farther(xy, v[0], VERLET_SKIN_M / 2, self._numba):
            reach = float(self.agents.comm_range_m.max())
            i, j, _ = neighbour_pairs(xy, reach + VERLET_SKIN_M)
            v = self._verlet = (xy.copy(), i, j)
        return v

    def _cluster_list(self, q, cluster, label, horizon):
        """The pairs a cluster's sub-steps may need at q (:meth:`agent_pairs`' ``local``):
        (Verlet list, cluster mask, positions then, i, j) of the list's pairs with a
        ``cluster`` member that kernels.drift_pairs keeps; filtered again once the list or
        the mask (the same object) changes, or some agent has moved half DRIFT_SKIN_M."""
        ag = self.agents
        xy = q[:, :2]
        v = self._pair_lists(q)
        kept = self._verlet_cluster
        if (
            kept is None
            or kept[0] is not v
            or kept[1] is not cluster
            or kernels.moved_farther(xy, kept[2], DRIFT_SKIN_M / 2, self._numba)
        ):
            mine = cluster[v[1]] | cluster[v[2]]
            i, j = v[1][mine], v[2][mine]
            near = kernels.drift_pairs(
                xy, i, j, label, ag.comm_range_m, ag.half_diagonal_m, ag.inscribed_m,
                self._slope_m, horizon, DRIFT_SKIN_M + 2 * kernels.BOUND_SLACK_M, self._numba,
            )  # fmt: skip
            kept = self._verlet_cluster = (v, cluster, xy.copy(), i[near], j[near])
        return kept

    def with_agents(self, agents: Agents, formation, old_of_new) -> "FormationController":
        """The controller for a changed set of agents (a co-simulation's vehicles come and go).

        ``old_of_new[a]`` is new agent a's index in this controller, or -1 for a new agent.
        The agents that stay keep their Algorithm 1 state, renumbered.
        """
        new = FormationController(self.params, agents, formation)
        new.avoidance = self.avoidance.remapped(
            old_of_new, agents.length_m, agents.width_m, agents.car
        )
        old_of_new = np.asarray(old_of_new, dtype=int)
        kept = old_of_new >= 0
        for name in ("speed_mps", "_gear", "_stood_since", "_parking"):
            getattr(new, name)[kept] = getattr(self, name)[old_of_new[kept]]
        return new

    # ----- the law --------------------------------------------------------------------------
    def command(self, t: float, q: np.ndarray, obstacles: Obstacles) -> Command:
        """u_i of [49] for every agent at time t, state q (n, 3)."""
        p, ag = self.params, self.agents
        n = ag.n
        q_f, q_f_dot = self.formation.reference(t)
        grad = np.zeros((n, 3))  # Omega of [48] without the goal term: (D_i, E_i)
        r = ag.half_diagonal_m
        clearance = self._horizon_m()
        agent_gap, obstacle_gap = np.full(n, np.inf), np.full(n, np.inf)

        i, j, sees_ij, sees_ji = self.agent_pairs(q)
        # the exact gaps of the pairs that can matter; a lower bound of the rest's
        reach = max(np.sqrt(p.b_agent), p.mu_m)
        exact, dist = kernels.gap_bounds(
            q[:, :2], i, j, sees_ij, sees_ji, r, ag.inscribed_m, reach, clearance, self._numba
        )
        dist = self._pair_terms(
            q, i, j, sees_ij, sees_ji, grad, clearance, agent_gap, which=exact, dist=dist
        )
        close = dist < p.mu_m
        ij, ji = close & sees_ij, close & sees_ji
        # (i, j) with i seeing j closer than mu_m, both ways round, for Algorithm 1
        close_pairs = np.vstack([np.column_stack([i[ij], j[ij]]), np.column_stack([j[ji], i[ji]])])
        # the pairs in range, their gaps (where not exact, a lower bound), for step()
        self._pairs = (q.copy(), i, j, dist, exact)
        # Choice: a car off the road whose slot stands still (a goal point, a parking slot)
        # looks for a lane past what blocks it (Avoidance._engage_lane); only such a car
        # uses the push without the obstacles' (_clear_arc_twist)
        lane_cars = self._car & ~ag.keep_lane & np.all(q_f_dot == 0, axis=1)
        grad_agents = grad.copy() if lane_cars.any() or self.avoidance.on_lane.any() else None
        close_obstacles, obstacle_time = self._obstacle_terms(
            q, obstacles, None, grad, clearance, obstacle_gap, lane_cars=lane_cars
        )

        ahead = p.lookahead_s * q_f_dot[:, :2]
        reach = np.hypot(ahead[:, 0], ahead[:, 1])
        cap = self.avoidance.alpha / np.maximum(reach, 1e-12)
        goal = q_f[:, :2] + ahead * np.minimum(1.0, cap)[:, None]
        rho, mode = self.avoidance.update(
            t, q, q_f, goal, ag, obstacles, close_pairs, close_obstacles, q_f[:, 2], lane_cars
        )
        target = self.avoidance.target
        tracking = np.isnan(target[:, 0])
        q_ref = q_f.copy()
        q_ref_dot = q_f_dot.copy()
        esc = ~tracking
        q_ref[esc, :2] = target[esc]
        q_ref[esc, 2] = self.avoidance.frozen_heading[esc]
        q_ref_dot[esc] = 0.0  # while avoiding, qdot_id = 0

        repulse, u = self._repulse_and_law(grad, q, q_ref, q_ref_dot, rho)
        return Command(
            rho,
            q_ref,
            q_ref_dot,
            q_f,
            tracking,
            repulse,
            clearance,
            mode,
            u,
            obstacle_time,
            agent_gap,
            obstacle_gap,
            None if grad_agents is None else self._repulse(grad_agents),
        )

    def _repulse(self, grad):
        """-(c1 D_i, c2 E_i) of [49] from the potentials' gradient (n, 3), the heading push
        bounded by ``push_corner_speed_mps`` (Choice: near contact the barrier's slope turns
        an agent at hundreds of rad/s, which only drives the guard's sub-steps to their
        floor; bounded, the push still turns agents apart, in the same sense)."""
        p = self.params
        out = -np.column_stack([p.c1 * grad[:, 0], p.c1 * grad[:, 1], p.c2 * grad[:, 2]])
        limit = self._push_limit
        out[:, 2] = np.minimum(np.maximum(out[:, 2], -limit), limit)
        return out

    def _repulse_and_law(self, grad, q, q_ref, q_ref_dot, rho):
        """:meth:`_repulse` of grad and :meth:`_law` with it, in one compiled loop where
        numba is (kernels.law_terms, the same operations)."""
        if self._numba and kernels.HAVE_NUMBA:
            p = self.params
            limit = self._push_limit
            return kernels.law_terms(grad, q, q_ref, q_ref_dot, rho, p.c1, p.c2, limit, self._gain)
        repulse = self._repulse(grad)
        return repulse, self._law(q, q_ref, q_ref_dot, rho, repulse)

    def _pair_terms(self, q, i, j, sees_ij, sees_ji, grad, clearance, gap, which=None, dist=None):
        """The collision potential [29] of the agent pairs (i, j), added in place to grad,
        clearance (what each sees) and gap (all its pairs); returns the pairs' gaps. With
        ``which`` (a mask), only those pairs' terms, their gaps into ``dist`` (the others'
        are left as they are)."""
        p, ag = self.params, self.agents
        if which is None:
            which, dist = np.ones(len(i), dtype=bool), np.empty(len(i))
        if self._numba and kernels.HAVE_NUMBA:  # one compiled pass
            kernels.pair_terms(
                q, ag.length_m, ag.width_m, i, j, sees_ij, sees_ji, which, dist, p.k_agent,
                p.a_agent, p.b_agent, p.smooth_order, grad, clearance, gap,
            )  # fmt: skip
            return dist
        i, j, sees_ij, sees_ji = i[which], j[which], sees_ij[which], sees_ji[which]
        if not i.size:
            return dist
        pd = agent_pairs_distance(q, ag.length_m, ag.width_m, i, j, self._numba)
        dbeta = kernels.repulsion_slope(
            pd.dist, p.k_agent, p.a_agent, p.b_agent, p.smooth_order, self._numba
        )
        # [29]: beta_ij enters phi once; each agent descends it w.r.t. its own pose
        accumulate_pairs(
            i, j, sees_ij, sees_ji, pd.dist, dbeta, pd.grad_i, pd.grad_j, grad, clearance, gap,
            self._numba,
        )  # fmt: skip
        dist[which] = pd.dist
        return dist

    def _law(self, q, q_ref, q_ref_dot, rho, repulse) -> np.ndarray:
        """u of [49] from the references, rho and the repulsion."""
        err = q - q_ref
        err[:, 2] = wrap_angle(err[:, 2])  # Choice: heading error wrapped to (-pi, pi]
        # [49]. Choice: rho gates the goal term only; a yielding agent still obeys the
        # collision potential, so the agent it yields to can nudge it aside in a crowd.
        return rho[:, None] * (-self._gain * err + q_ref_dot) + repulse

    @property
    def _gain(self) -> np.ndarray:
        """(c1 k1, c1 k1, c2 k2): the goal term's rates [49]."""
        p = self.params
        return np.array([p.c1 * p.k1, p.c1 * p.k1, p.c2 * p.k2])

    def _obstacle_terms(
        self, q, obstacles, rows, grad, clearance, obstacle_gap, tau=None, H=0.0, lane_cars=None
    ):
        """The obstacle potential [32] of the agents ``rows`` (a mask; None: all), added in
        place to grad, clearance and obstacle_gap; returns the close obstacles (agent, kind,
        index) for Algorithm 1 and each agent's obstacle time: the longest sub-step its
        moving obstacles allow, unseen ones included. ``tau`` (n,): each agent sees the moving
        obstacles where they are that long after ``obstacles`` (at most H). ``lane_cars`` (n,)
        bool: the cars that look for lanes (they also get the obstacles within their reach)."""
        p, ag = self.params, self.agents
        if not (len(obstacles.rects) or len(obstacles.circles)):  # none: nothing to add
            return [], np.full(ag.n, np.inf)
        r = ag.half_diagonal_m
        v_max = float(obstacles.speeds_mps.max(initial=0.0))
        drift = v_max * H if tau is not None else 0.0
        obstacle_time = np.full(ag.n, np.inf)
        if v_max > 0:
            obstacle_time[:] = p.guard_fraction * (ag.sensing_range_m - r) / (2 * v_max)
        close_obstacles: list[tuple[int, str, int]] = []
        for kind, arr in ((RECT, obstacles.rects), (CIRCLE, obstacles.circles)):
            if not len(arr):
                continue
            ai, ok = obstacle_candidates(q, ag.sensing_range_m + drift, arr, kind == RECT)
            if rows is not None:
                mine = rows[ai]
                ai, ok = ai[mine], ok[mine]
            o = arr[ok]
            if tau is not None and drift > 0:
                vel = obstacles.rect_velocity if kind == RECT else obstacles.circle_velocity
                o = o.copy()
                o[:, :2] += vel[ok] * tau[ai, None]
            if kind == RECT:
                seen = kernels.point_rect_dists(q[ai, 0], q[ai, 1], o, self._numba)
                seen = seen <= ag.sensing_range_m[ai]
                ai, ok, o = ai[seen], ok[seen], o[seen]
                od = kernels.rect_rect_rows(
                    q[ai, 0], q[ai, 1], q[ai, 2], ag.length_m[ai], ag.width_m[ai], o, self._numba
                )
            else:
                centre_gap = np.hypot(q[ai, 0] - o[:, 0], q[ai, 1] - o[:, 1]) - o[:, 2]
                seen = centre_gap <= ag.sensing_range_m[ai]
                ai, ok, o = ai[seen], ok[seen], o[seen]
                od = kernels.rect_circle_rows(
                    q[ai, 0], q[ai, 1], q[ai, 2], ag.length_m[ai], ag.width_m[ai], o, self._numba
                )
            if not ai.size:
                continue
            dtheta = kernels.repulsion_slope(
                od.dist, p.k_obstacle, p.a_obstacle, p.b_obstacle, p.smooth_order, self._numba
            )  # [32]
            kernels.scatter_add_slopes(grad, ai, dtheta, od.grad_i)
            scatter_min(clearance, ai, od.dist)
            scatter_min(obstacle_gap, ai, od.dist)
            vel = obstacles.rect_velocity if kind == RECT else obstacles.circle_velocity
            v = np.hypot(vel[ok, 0], vel[ok, 1])
            moving = v > 0
            # a moving obstacle may close at most guard_fraction / 2 of a gap per sub-step
            scatter_min(
                obstacle_time,
                ai[moving],
                p.guard_fraction * np.maximum(od.dist[moving], 0.0) / (2 * v[moving]),
            )
            # Algorithm 1 sees the obstacles within mu_obstacle_m; the lane_cars also those
            # within LANE_REACH_LENGTHS of their lengths (for a lane, Avoidance._engage_lane)
            near = od.dist < p.mu_obstacle_m
            close = near
            if lane_cars is not None and lane_cars.any():
                lane_reach = np.maximum(p.mu_obstacle_m, LANE_REACH_LENGTHS * ag.length_m[ai])
                close = near | (lane_cars[ai] & (od.dist < lane_reach))
            close_obstacles += list(zip(ai[close], repeat(kind), ok[close], near[close]))
        return close_obstacles, obstacle_time

    # ----- the integrator -------------------------------------------------------------------
    def step(self, t: float, q: np.ndarray, dt: float, obstacles: Obstacles, first=None):
        """Advance the closed loop from t to t + dt; returns (q, last Command, sub-steps).

        ``obstacles`` are the obstacles at t; moving ones are moved at their velocity within
        the step (the caller moves them, or SUMO does, for the next step). ``first``: the
        Command at (t, q) if the caller has already evaluated it (it is used, not redone).

        The step is cut into macro steps of at most ``max_substep_s`` (shorter where moving
        obstacles ask for it). Each evaluates the law with Algorithm 1 at its start; then
        every agent far from contact moves through it in one piece, and the clusters near
        contact sub-step among themselves (:meth:`_advance`). The sub-steps returned are the
        most any agent took, summed over the macro steps.
        """
        p = self.params
        q = np.array(q, dtype=float)
        start, end = t, t + dt
        substeps = 0
        cmd = None
        while end - t > 1e-12:
            now = obstacles.advanced(t - start)
            if first is not None:
                cmd, first = first, None
            else:
                cmd = self.command(t, q, now)
            macro = min(end - t, p.max_substep_s)
            q, rounds = self._advance(t, q, macro, cmd, now)
            t += macro
            substeps += rounds
        return q, cmd, substeps

    def _advance(self, t, q, H, cmd: Command, obstacles: Obstacles):
        """Move every agent from t to t + H under the Command at t: local sub-stepping.

        Each agent's sub-step would be h_i = b_i / v_i, its guard bound b_i = b(g_i) over
        the fastest its points can move (b(g) = min(f g, g - g_min) / 2, :func:`guard_bound`:
        f g / 2 above 2 mm). Agents with h_i >= H move in one piece. The others form
        clusters: the connected components of the pairs in range whose gap a full-speed move
        over H could use up (f g_ij / 2 < H max(v_i, v_j)). Each cluster sub-steps on its own
        clock, all its members with the same sub-step (the least its members ask for, at
        least ``min_substep_s``); between sub-steps the law is evaluated again for its
        members (:meth:`_local_command`; Algorithm 1's state stays as the macro step's start
        left it: it runs once per macro step).

        No collision, exactly, across cluster boundaries too. Let g_ij be the gaps at t.
        (a) An agent moving in one piece moves none of its points farther than b(g_i),
            g_i <= g_ij for every j (the pairs it sees; its horizon for those it does not).
        (b) A cluster member's points move at most b(g_i^k) in its k-th sub-step, g_i^k its
            least gap to its own cluster's members and to the obstacles, at the sub-step's
            start, and at most B_i = b(min(g_ij : j outside its cluster; its horizon; its
            moving obstacles' gaps)) over the whole macro step, summed over its sub-steps
            (the cross-cluster budget).
        Within a cluster both members of a pair take the same sub-steps, so (b) gives
        s_i + s_j <= 2 b(g_ij^k) in each: the guard's argument, sub-step by sub-step. Across
        clusters (or between a cluster and an agent moving in one piece), each side's whole
        path over the macro step is at most b(g_ij) by (a) and the budget of (b), so the
        pair keeps (1 - f) of g_ij, and g_min, at every instant (the gap between two shapes
        shrinks at most by the distance their points travel). A moving obstacle closes at
        most f g / 2 of a gap over the macro step (H <= its obstacle time); the agent's
        budget holds its own share. Dropping the budget breaks it: a member then keeps no
        account of the agents outside its cluster while it sub-steps towards them
        (tests/test_controller.py::test_local_substeps_keep_cross_cluster_gaps).

        Without cars and obstacles in them, the clusters' sub-steps after the first are one
        compiled loop (:meth:`_cluster_rounds`), the same operations.
        """
        p, ag = self.params, self.agents
        n, f = ag.n, p.guard_fraction
        r = ag.half_diagonal_m
        ref0 = cmd.q_ref
        ref1 = ref0.copy()  # escape points stand still
        if cmd.tracking.any():
            q_next, _ = self.formation.reference(t + H)
            ref1[cmd.tracking] = q_next[cmd.tracking]
        d_ref = ref1 - ref0
        d_ref[:, 2] = wrap_angle(d_ref[:, 2])
        everyone = np.ones(n, dtype=bool)
        speed, twist, bound, wants = self._guard(q, cmd, everyone, obstacles)
        budget = np.full(n, np.inf)
        label = np.arange(n)
        cluster = wants < H
        if cluster.any():
            q_cmd, i, j, dist, exact = self._pairs
            fast = H * np.maximum(speed[i], speed[j])
            touch = cluster[i] | cluster[j]
            self._exact_gaps(q_cmd, i, j, dist, exact, ~exact & touch & (f * dist / 2 < fast))
            edge = (f * dist / 2 < fast) & touch
            if edge.any():
                label = kernels.components(n, i[edge], j[edge])
                cluster[i[edge]] = cluster[j[edge]] = True
            horizon = ag.comm_range_m - r - r.max()
            if not exact.all():
                lazy = kernels.cross_least(i, j, dist, exact, label, horizon)
                self._exact_gaps(q_cmd, i, j, dist, exact, lazy)
            budget = cross_cluster_budget(horizon, i, j, dist, label, f)
            budget[~cluster] = np.inf
        macro = cmd  # each sub-step's references are the macro step's, moved on (_local_command)
        tau = np.zeros(n)  # each agent's clock within the macro step
        used = np.zeros(n)  # how far its points have moved in it (the budget spent)
        rows = everyone
        rounds = 0
        while True:
            h = np.full(n, np.inf)
            scatter_min(h, label[rows], np.maximum(wants[rows], p.min_substep_s))
            h = np.minimum(h[label], H - tau)
            h[rows & ~cluster] = H  # one piece
            cap = np.minimum(bound, budget - used)
            s = self._move(t + tau, q, h, cmd, d_ref / H, rows, cap, twist)
            used += s
            tau = np.where(rows, tau + h, tau)
            rounds += 1
            if self.on_substep is not None:
                self.on_substep(t + tau, q, rows)
            rows = cluster & (H - tau > 1e-12)
            if not rows.any():
                return q, rounds
            if self._compiled_rounds(cluster, obstacles):
                args = (t, q, cluster, label, tau, used, budget, H, macro, d_ref / H)
                return q, rounds + self._cluster_rounds(*args)
            cmd = self._local_command(q, rows, label, macro, tau, H, d_ref / H, obstacles, cluster)
            speed, twist, bound, wants = self._guard(q, cmd, rows, obstacles)

    def _compiled_rounds(self, cluster, obstacles: Obstacles) -> bool:
        """Whether the clusters' sub-steps can run as one compiled loop (kernels.cluster_rounds):
        numba, no car among them, no obstacle (their terms stay in :meth:`_local_command`)."""
        return (
            self._numba
            and kernels.HAVE_NUMBA
            and not (self._car & cluster).any()
            and not (len(obstacles.rects) or len(obstacles.circles))
        )

    def _cluster_rounds(self, t, q, cluster, label, tau, used, budget, H, macro: Command,
                        ref_rate) -> int:  # fmt: skip
        """The loop of :meth:`_advance` from its second round on, compiled
        (kernels.cluster_rounds: :meth:`_local_command`, :meth:`_guard` and :meth:`_move`,
        the same operations): q, tau and used change in place; returns the rounds done. The
        pair lists are refreshed here when the kernel finds them stale, and ``on_substep``
        is called after every round (the kernel then does one at a time)."""
        p, ag = self.params, self.agents
        r = ag.half_diagonal_m
        clear0, limit = self._horizon_m(), self._push_limit
        rows = np.zeros(ag.n, dtype=bool)
        most = 1 if self.on_substep is not None else 1 << 30
        rounds = 0
        while True:
            kept = self._cluster_list(q, cluster, label, clear0)
            done, status = kernels.cluster_rounds(
                q, rows, cluster, label, tau, used, budget, H, most, kept[0][0],
                VERLET_SKIN_M / 2, kept[3], kept[4], kept[2], DRIFT_SKIN_M / 2, ag.length_m,
                ag.width_m, ag.comm_range_m, r, ag.inscribed_m, self._slope_m, clear0,
                p.k_agent, p.a_agent, p.b_agent, p.smooth_order, macro.q_ref, macro.q_ref_dot,
                macro.tracking, ref_rate, macro.rho, p.c1, p.c2, limit, self._gain,
                ag.max_speed_mps, ag.max_turn_rate_radps, p.guard_fraction, GUARD_FLOOR_M,
                p.min_substep_s,
            )  # fmt: skip
            rounds += done
            if done and self.on_substep is not None:
                self.on_substep(t + tau, q, rows.copy())
            if status == kernels.ROUNDS_DONE:
                return rounds

    def _exact_gaps(self, q, i, j, dist, exact, which):
        """The exact gaps of the pairs ``which`` (a mask) at q, into dist and exact (in place):
        for those whose lower bound from :meth:`command` could decide a cluster's edge or
        budget."""
        if which.any():
            ag = self.agents
            dist[which] = agent_pairs_distance(
                q, ag.length_m, ag.width_m, i[which], j[which], self._numba
            ).dist
            exact[which] = True

    def _guard(self, q, cmd: Command, rows, obstacles: Obstacles):
        """For the agents ``rows``: how fast their points can move and the cars' twists
        (:meth:`_speeds`), the guard bound of each agent's clearance (:func:`guard_bound`)
        and the sub-step it asks for (:meth:`_wants`); in one compiled loop where no car is
        among ``rows`` (kernels.holonomic_wants, the same operations)."""
        ag, f = self.agents, self.params.guard_fraction
        if self._numba and kernels.HAVE_NUMBA and not (self._car & rows).any():
            speed, bound, wants = kernels.holonomic_wants(
                cmd.u, rows, ag.max_speed_mps, ag.max_turn_rate_radps, ag.half_diagonal_m,
                cmd.clearance_m, f, GUARD_FLOOR_M, cmd.obstacle_time_s,
            )  # fmt: skip
            return speed, None, bound, wants
        speed, twist = self._speeds(q, cmd, rows, obstacles)
        bound = guard_bound(cmd.clearance_m, f)
        return speed, twist, bound, self._wants(bound, speed, cmd)

    def _wants(self, bound, speed, cmd: Command):
        """The sub-step each agent asks for: its guard bound over its speed, and at most its
        moving obstacles' time (each then closes at most f g / 2 of any gap in it). Below
        min_substep_s this is not guaranteed: an obstacle that drives into an agent faster
        than the agent can get away from it collides (as in traffic)."""
        wants = np.divide(bound, speed, out=np.full(len(speed), np.inf), where=speed > 0)
        return np.minimum(wants, cmd.obstacle_time_s)

    def _speeds(self, q, cmd: Command, rows, obstacles: Obstacles):
        """How fast each agent's points can move under cmd (its limits applied: this only
        keeps sub-steps from being needlessly short; the guard holds whatever they are), and
        the car-like agents' wanted (speed, curvature), for the agents ``rows``."""
        ag, car = self.agents, self._car
        r = ag.half_diagonal_m
        speed = np.minimum(np.hypot(cmd.u[:, 0], cmd.u[:, 1]), ag.max_speed_mps)
        speed = speed + np.minimum(np.abs(cmd.u[:, 2]), ag.max_turn_rate_radps) * r
        speed[~rows] = 0.0
        twist = None
        cars = car & rows
        if cars.any():
            v_want, kappa = twist = self._car_twist(q, cmd, cars, obstacles)
            fastest = np.maximum(np.abs(self.speed_mps[cars]), np.abs(v_want))
            speed[cars] = swept_bound_m(fastest, kappa, ag.wheelbase_m[cars], r[cars])
        return speed, twist

    def _move(self, t, q, h, cmd: Command, ref_rate, rows, bound, twist):
        """Move the agents ``rows`` over their sub-steps h (n,) in place (at their clocks t);
        no point of agent i moves farther than bound_i. Returns how far each agent's points
        moved at most (its guard's s_i; 0 outside rows)."""
        ag, car = self.agents, self._car
        # the goal term, exact for a reference moving linearly over the sub-step (escape
        # points stand still), Euler repulsion, the limits and the guard (kernels.guarded_move)
        err = q - cmd.q_ref
        err[:, 2] = wrap_angle(err[:, 2])
        dq, s = kernels.guarded_move(
            err, self._gain, cmd.tracking, ref_rate, cmd.rho, h, cmd.repulse, ag.max_speed_mps,
            ag.max_turn_rate_radps, bound, ag.half_diagonal_m, rows, self._numba,
        )  # fmt: skip
        cars = car & rows
        if cars.any():
            dq[cars] = 0.0
            v_want, kappa = twist
            q[cars], s[cars] = self._car_motion(
                t[cars], q[cars], h[cars], v_want, kappa, np.maximum(bound[cars], 0.0), cars
            )
        q += dq
        return s

    def _local_command(self, q, rows, label, macro: Command, tau, H, ref_rate, obstacles,
                       cluster):  # fmt: skip
        """The law [49] for the agents ``rows`` between a cluster's sub-steps, at their clocks
        tau (n,) into the macro step of length H: the potentials at the current poses, with
        the moving obstacles where they are at each agent's clock; the goal term towards the
        macro step's references, moved on along the formation's motion (``ref_rate`` per
        second); Algorithm 1's rho and escape points as the macro step left them. The
        clearance g_i^k counts the agent's own cluster and the obstacles only (the rest is
        in the budget of :meth:`_advance`). ``cluster``: the agents that sub-step in this
        macro step (``rows`` among them), the same object each time."""
        ag = self.agents
        n = ag.n
        grad = np.zeros((n, 3))
        clearance = self._horizon_m()
        i, j, sees_ij, sees_ji = self.agent_pairs(q, local=(cluster, rows, label, clearance))
        # the pairs' share of the clearance is the own cluster's, both ways (not what each sees)
        unused = np.full(n, np.inf)
        dist = self._pair_terms(q, i, j, sees_ij, sees_ji, grad, unused, unused.copy())
        same = label[i] == label[j]
        scatter_min(clearance, i[same], dist[same])
        scatter_min(clearance, j[same], dist[same])
        grad_agents = grad.copy() if self.avoidance.on_lane.any() else None
        _, obstacle_time = self._obstacle_terms(
            q, obstacles, rows, grad, clearance, np.full(n, np.inf), tau, H
        )
        q_ref = macro.q_ref.copy()
        q_ref_dot = macro.q_ref_dot.copy()
        track = macro.tracking
        q_ref[track] += tau[track, None] * ref_rate[track]
        q_ref_dot[track] = ref_rate[track]
        repulse, u = self._repulse_and_law(grad, q, q_ref, q_ref_dot, macro.rho)
        return dataclasses.replace(
            macro,
            q_ref=q_ref,
            q_ref_dot=q_ref_dot,
            repulse=repulse,
            clearance_m=clearance,
            u=u,
            obstacle_time_s=obstacle_time,
            repulse_agents=None if grad_agents is None else self._repulse(grad_agents),
        )

    def _car_twist(self, q, cmd: Command, car, obstacles: Obstacles):
        """The wanted rear-axle speeds and curvatures of the car-like agents ``car`` (a mask):
        the twist nearest the command [49] that a car can drive (core/vehicle.py), within the
        turn-rate limit."""
        ag, p = self.agents, self.params
        u = cmd.u[car].copy()
        wheelbase, km = ag.wheelbase_m[car], ag.max_curvature_1pm[car]
        # Choice: an escape point is a waypoint, not a pose: a car drives to it and takes the
        # heading its way gives it (no goal term for the heading; the collision and obstacle
        # potentials' heading push stays, so that the nearest twist still descends them).
        escaping = ~cmd.tracking[car]
        u[escaping, 2] = cmd.repulse[car][escaping, 2]
        # Choice: a standing slot (a lattice, a goal point) is parked into (vehicle.park),
        # where the car may reverse; the repulsion and rho act on the parking twist as on [49].
        moving = cmd.tracking[car] & np.any(cmd.q_ref_dot[car] != 0, axis=1)
        # Choice: so is a lane's entry and exit pose (Avoidance._follow_lane)
        on_lane = self.avoidance.on_lane[car]
        standing = ((cmd.tracking[car] & ~moving) | on_lane) & ag.reverse[car]
        state = np.zeros(int(car.sum()), dtype=int)
        if standing.any():
            # the free way ahead and behind each parking car, past the other agents and the
            # obstacles (circles as their squares): its plan does not back into a neighbour
            idx = np.flatnonzero(car)[standing]
            agents_rects = np.column_stack([q, ag.length_m, ag.width_m])
            others = np.vstack([agents_rects, obstacles.as_rects()])
            free = free_way_m(q[idx], ag.length_m[idx], ag.width_m[idx], others, skip=idx)
            v_p, k_p, state[standing] = park(
                q[car][standing],
                cmd.q_ref[car][standing],
                wheelbase[standing],
                km[standing],
                self._parking[car][standing],
                p.c1 * p.k1,
                ag.max_decel_mps2[car][standing],
                free,
                p.max_substep_s,
            )
            near = state[standing] > 0
            standing[standing] = near
            v_p, k_p = v_p[near], k_p[near]
            th = q[car][standing, 2]
            lev = 0.5 * wheelbase[standing]
            twist = np.column_stack(
                [
                    v_p * (np.cos(th) - lev * k_p * np.sin(th)),
                    v_p * (np.sin(th) + lev * k_p * np.cos(th)),
                    v_p * k_p,
                ]
            )
            u[standing] = cmd.rho[car][standing, None] * twist + cmd.repulse[car][standing]
        self._parking[car] = state
        keep = ag.keep_lane[car]
        if keep.any():
            # on a road (Agents.keep_lane): the potentials only slow the car, and it stays on
            # its formation reference (an escape is not driven: it waits)
            th = q[car][keep, 2]
            e = np.column_stack([np.cos(th), np.sin(th)])
            rep = cmd.repulse[car][keep]
            along = np.minimum((rep[:, :2] * e).sum(axis=1), 0.0)  # slows, never pushes on
            tracking = cmd.tracking[car][keep]
            rate = np.where(tracking[:, None], cmd.q_ref_dot[car][keep], 0.0)
            goal = self._law(
                q[car][keep], cmd.q_formation[car][keep], rate, cmd.rho[car][keep],
                np.zeros((int(keep.sum()), 3)),
            )  # fmt: skip
            u[keep] = goal + np.column_stack([along[:, None] * e, np.zeros(len(th))])
        # Choice: a car follows a moving slot forwards only (the case the law is proved for:
        # backwards, its heading is unstable), unless the collision or obstacle potentials
        # push it (or it yields): then it may back off. It reverses to park, and to back up
        # when stuck.
        pushed = np.any(cmd.repulse[car] != 0, axis=1) | (cmd.rho[car] == 0)
        reverse = ag.reverse[car] & ~(moving & ~pushed)
        # Choice: a car tracking its slot and not parking keeps its gear while driving that way
        # still does well and not against the potentials' push, unless it is within
        # KEEP_GEAR_GAP_M of contact (vehicle.nearest_twist's keep_gear); a parking car
        # follows its own plan, an escaping one chooses afresh (keeping it there too slowed
        # the line past its obstacles from 54.55 / 46.25 s to 60.65 / 60.5 s)
        # (a car that may not reverse now has no other way to keep out of)
        keeps = (state == 0) & cmd.tracking[car] & reverse
        keeps &= cmd.clearance_m[car] >= KEEP_GEAR_GAP_M
        keep_gear = np.where(keeps, self._gear[car], 0.0) if keeps.any() else None
        v, kappa = self._nearest_twist(
            u, q[car, 2], wheelbase, km, reverse, keep_gear, cmd.repulse[car]
        )
        # Choice: a car that follows its moving slot forwards only and stands though its
        # command does not (the slot is behind it) turns about (vehicle.turn_about) unless
        # the slot comes towards it; not on a road, where it waits for its slot to come
        about = moving & ~pushed & ~keep
        if about.any():
            c = np.flatnonzero(car)[about]
            v[about], kappa[about] = turn_about(
                u[about], q[c], cmd.q_ref[c], cmd.q_ref_dot[c], v[about], kappa[about],
                km[about], ag.max_speed_mps[c],
            )  # fmt: skip
        if cmd.repulse_agents is not None:
            self._clear_arc_twist(q, cmd, car, u, v, kappa, reverse, obstacles)
        turn_cap = ag.max_turn_rate_radps[car] / np.maximum(np.abs(v), 1e-12)
        return v, np.minimum(np.maximum(kappa, -turn_cap), turn_cap)

    def _nearest_twist(self, u, heading, wheelbase, km, reverse, keep_gear=None, push=None):
        """vehicle.nearest_twist at the cars' heading weight, in one compiled loop where numba
        is (kernels.nearest_twist, the same operations)."""
        lam = self.params.car_heading_weight_m
        if self._numba and kernels.HAVE_NUMBA:
            return kernels.nearest_twist(
                u, heading, wheelbase, km, lam, reverse, keep_gear, push, KEEP_GEAR_SHARE
            )
        return nearest_twist(u, heading, wheelbase, km, lam, reverse, keep_gear, push)

    def _clear_arc_twist(self, q, cmd: Command, car, u, v, kappa, reverse, obstacles):
        """Choice (a car on a lane, Avoidance._follow_lane): the obstacle potential [32] is
        dropped while the car's own way is clear. ``v``, ``kappa`` (the twists of the cars
        ``car``) are changed in place.

        Why. [32] keeps a holonomic agent off an obstacle by pushing it away; a car can only
        brake or steer, and near an obstacle the push along its heading is a hill: in a gap
        with 0.1 m to spare either side it pushes back at up to about 130 m/s (c1 = 1e4,
        k_obstacle = 1e-5) against the goal term's c1 k1 |p - p_d| (25 m/s at 25 m), so a car
        stops at the mouth of a gap it fits through (scenarios/narrow_passage.toml).

        The rule. The twist nearest the law without the obstacle push is looked at: the
        rectangle is moved along its arc (forwards or backwards as it wants to drive) over
        its stopping distance and CLEAR_LOOKAHEAD_M, sampled every CLEAR_STEP_M; if the arc
        keeps CLEAR_MARGIN_M (plus half the distance a point moves between two samples) off
        every obstacle it senses and every agent it sees (where it is now, grown by how far
        it may still go), past the first sample, the car drives that twist, its speed capped
        so that it can stop (at its max_decel_mps2, and within a macro step) before the first
        sample that does not.
        Otherwise (the arc is blocked at once, or an obstacle that moves is in range, whose
        future the arc does not know) the push stays, as in [49]. The collision potential
        between agents is kept either way. Safety does not rest on this: the guard holds
        whatever the twist.
        """
        ag = self.agents
        idx = np.flatnonzero(car)
        rows = np.flatnonzero(self.avoidance.on_lane[idx] & ~ag.keep_lane[idx])
        if not rows.size:
            return
        c = idx[rows]
        u_a = u[rows] - cmd.repulse[c] + cmd.repulse_agents[c]
        v_a, k_a = self._nearest_twist(
            u_a, q[c, 2], ag.wheelbase_m[c], ag.max_curvature_1pm[c], reverse[rows]
        )
        for k, i in enumerate(c):
            free = self._free_arc(q, float(v_a[k]), float(k_a[k]), i, obstacles)
            if free is None:
                continue
            v[rows[k]] = np.sign(v_a[k]) * min(abs(v_a[k]), self._safe_speed(i, free))
            kappa[rows[k]] = k_a[k]

    def _safe_speed(self, i, free):
        """The speed from which car i stops within ``free`` metres though it first runs a
        macro step H at its present speed and then one at the new: |v0| H + v H + v^2 / (2 dec)
        <= free."""
        dec, H = self.agents.max_decel_mps2[i], self.params.max_substep_s
        room = max(free - abs(self.speed_mps[i]) * H, 0.0)
        if np.isfinite(dec):
            return dec * (np.sqrt(H * H + 2.0 * room / dec) - H)
        return room / H

    def _stopping_reach(self, i, speed):
        """How far ahead car(s) i look at ``speed``: a macro step's run, the braking distance
        at max_decel_mps2 and CLEAR_LOOKAHEAD_M."""
        dec = self.agents.max_decel_mps2[i]
        with np.errstate(divide="ignore"):
            brake = np.where(np.isfinite(dec), speed**2 / (2.0 * dec), 0.0)
        return speed * self.params.max_substep_s + brake + CLEAR_LOOKAHEAD_M

    def _free_arc(self, q, v, kappa, i, obstacles: Obstacles):
        """How far car i can drive from its pose q[i] along the arc (v's sign, curvature
        kappa) keeping CLEAR_MARGIN_M off the static obstacles it senses and the agents it
        sees: inf if it can over its look-ahead; None if it cannot even start, or a moving
        obstacle is in range (see :meth:`_clear_arc_twist`)."""
        ag = self.agents
        qi = q[i]
        rects, circles = obstacles.within(qi[0], qi[1], ag.sensing_range_m[i])
        moving = np.any(obstacles.rect_velocity[rects] != 0) or np.any(
            obstacles.circle_velocity[circles] != 0
        )
        if moving:
            return None
        seen = np.hypot(q[:, 0] - qi[0], q[:, 1] - qi[1]) <= ag.comm_range_m[i]
        seen[i] = False
        others = np.flatnonzero(seen)
        # every rectangle with how much it is grown: an obstacle not at all, an agent by how
        # far it may still go (its stopping reach: a car; a holonomic agent a macro step at
        # its speed limit)
        grow = np.where(
            self._car[others],
            self._stopping_reach(others, np.abs(self.speed_mps[others])) - CLEAR_LOOKAHEAD_M,
            ag.max_speed_mps[others] * self.params.max_substep_s,
        )
        boxes = np.vstack([
            np.column_stack([obstacles.rects[rects], np.zeros(int(rects.sum()))]),
            np.column_stack([q[others], ag.length_m[others], ag.width_m[others], grow]),
        ])  # fmt: skip
        discs = obstacles.circles[circles]
        wheelbase, r = ag.wheelbase_m[i], ag.half_diagonal_m[i]
        fastest = max(abs(v), abs(self.speed_mps[i]))
        reach = min(float(self._stopping_reach(i, fastest)), ag.sensing_range_m[i])
        reach = reach if v != 0 else 0.0
        count = int(np.ceil(reach / CLEAR_STEP_M)) + 1
        s = np.sign(v) * CLEAR_STEP_M * np.arange(count)
        poses = arc_motion(np.repeat(qi[None, :], count, axis=0), s, kappa, wheelbase)
        gap = np.full(count, np.inf)
        for o in (boxes, discs):
            if not len(o):
                continue
            pk = np.repeat(np.arange(count), len(o))
            ok = np.tile(np.arange(len(o)), count)
            x, y, h = poses[pk, 0], poses[pk, 1], poses[pk, 2]
            length, width = np.full(len(pk), ag.length_m[i]), np.full(len(pk), ag.width_m[i])
            if o is boxes:
                oo = o[ok]
                d = pair_distance(x, y, h, length, width, *oo[:, :5].T, use_numba=self._numba)
                d = d.dist - oo[:, 5]
            else:
                d = rect_circle_distance(x, y, h, length, width, *o[ok].T).dist
            scatter_min(gap, pk, d)
        slack = 0.5 * float(swept_bound_m(CLEAR_STEP_M, kappa, wheelbase, r))
        clear = gap >= CLEAR_MARGIN_M + slack
        if clear.all():
            return np.inf
        first = int(np.argmin(clear))
        if first <= 1:
            return None
        return (first - 1) * CLEAR_STEP_M

    def _car_motion(self, t, q_car, h, v_want, kappa, bound, car):
        """Move the car-like agents ``car`` (a mask; t, h, bound theirs) along their arcs;
        returns their new poses and how far their points moved at most.

        The speed changes within the vehicle's accel and decel limits; a car changes its
        direction only after standing still for ``gear_change_s`` (a gear change: without
        it, a car with no accel limit could shuttle back and forth within a step). The guard
        then holds the swept bound S (core/vehicle.py) within its bound b_i: where it would not,
        the distance is cut to fit (a braking the guard forces, beyond decel if it must:
        safety first)."""
        ag = self.agents
        v0 = self.speed_mps[car]
        gear = self._gear[car]
        turning_about = (np.sign(v_want) != gear) & (v_want != 0) & (gear != 0)
        waiting = turning_about & (v0 == 0) & (t - self._stood_since[car] < ag.gear_change_s[car])
        v_want = np.where(waiting, 0.0, v_want)
        v1 = limited_speed(
            v0, v_want, h, ag.max_speed_mps[car], ag.max_accel_mps2[car], ag.max_decel_mps2[car]
        )
        dist = 0.5 * (v0 + v1) * h
        wheelbase, r = ag.wheelbase_m[car], ag.half_diagonal_m[car]
        sweep = swept_bound_m(dist, kappa, wheelbase, r)
        bound = np.maximum(bound, 0.0)
        over = sweep > bound
        if over.any():
            dist[over] *= bound[over] / sweep[over]
            v1[over] = dist[over] / h[over]
        self.speed_mps[car] = v1
        stopped = (v1 == 0) & (v0 != 0)
        self._stood_since[np.flatnonzero(car)[stopped]] = (t + h)[stopped]
        moved = dist != 0
        self._gear[np.flatnonzero(car)[moved]] = np.sign(dist[moved])
        sweep = np.minimum(swept_bound_m(dist, kappa, wheelbase, r), bound)
        return arc_motion(q_car, dist, kappa, wheelbase), sweep


def cross_cluster_budget(horizon_m, i, j, gap_m, label, guard_fraction) -> np.ndarray:
    """B_i of :meth:`FormationController._advance`: :func:`guard_bound` of agent i's least
    gap to an agent of another cluster (pairs i, j with gaps gap_m), or to its horizon_m (n,) for
    those it does not see: how far its points may move, in all, over a macro step."""
    budget = np.array(horizon_m, dtype=float)
    cross = label[i] != label[j]
    scatter_min(budget, i[cross], gap_m[cross])
    scatter_min(budget, j[cross], gap_m[cross])
    return guard_bound(budget, guard_fraction)


def guard_bound(gap_m, guard_fraction) -> np.ndarray:
    """How far an agent's points may move against a gap g: min(f g, g - GUARD_FLOOR_M) / 2,
    at least 0 (the module docstring's b_i)."""
    gap = np.asarray(gap_m, dtype=float)
    return np.maximum(np.minimum(guard_fraction * gap, gap - GUARD_FLOOR_M), 0.0) / 2


def warm_up(params: ControlParams) -> None:
    """One step of the controller on a tiny problem (three close agents, rectangles and
    circles near them), so that numba's kernels are loaded now, from its cache (or compiled
    when there is none), rather than in the first real step.

    Measured with numba 0.68: the first call of a cached kernel in a process sets up
    numba's compiler context, 170-370 ms; every later call costs microseconds. A user calls
    this where a pause is harmless (the SUMO plug-in does when it is constructed); nothing
    is done with the numpy kernel.
    """
    if params.kernel == "numpy":
        return
    from .formations import Formation as _Formation

    # three agents (several pairs: the kernels' arguments then have the strides of a real
    # step; numba compiles, or loads, one version per memory layout), two of each obstacle
    agents = Agents(np.full(3, 3.0), np.full(3, 1.0))
    ctl = FormationController(params, agents, _Formation("line", 3, spacing_m=2.0))
    q = np.array([[0.0, 0.0, 0.0], [0.0, 1.5, 0.1], [0.5, 3.0, -0.1]])
    near = Obstacles(
        np.array([[3.5, 0.0, 0.2, 3.0, 1.0], [3.5, 3.0, -0.2, 3.0, 1.0]]),
        np.array([[0.0, -1.5, 0.3], [-3.0, 1.5, 0.3]]),
        ("r1", "r2"),
        ("c1", "c2"),
        rect_velocity=np.array([[0.5, 0.0], [0.0, 0.0]]),
        circle_velocity=np.array([[0.0, 0.5], [0.0, 0.0]]),
    )
    first = ctl.command(0.0, q, near)
    ctl.step(0.0, q, 0.1, near, first=first)
    # and without obstacles, where the clusters' sub-steps are one compiled loop
    ctl.step(0.0, q, 0.1, Obstacles())
    # Algorithm 1's one-shape kernels (engagements are rare in a first step)
    kernels.point_rect_dist1(1.0, 1.0, 0.0, 0.0, 0.1, 3.0, 1.0)
    kernels.segment_rect_dist1(-5.0, 0.0, 5.0, 0.0, 0.0, 0.0, 0.1, 3.0, 1.0)
    kernels.sweep_separation1(0.0, 0.0, 0.0, 3.0, 1.0, 5.0, 0.0, 4.0, 0.5, 0.2, 3.0, 1.0)
    kernels.vertices1(0.0, 0.0, 0.1, 3.0, 1.0, 0.5)
    pair = np.array([0], dtype=np.int64), np.array([1], dtype=np.int64)
    shape = np.array([[0.0, 1.5, 0.1, 3.0, 1.0]])
    kernels.still_blocks(*pair, shape, q[:, :2].copy(), q, agents.length_m, agents.width_m,
                         np.ones(3), 0.6)  # fmt: skip
    kernels.components(3, np.array([0, 1]), np.array([1, 2]))  # the clusters of _advance
    # the exact gaps and cross-cluster least gaps of _advance, Algorithm 1's least gaps
    # (measured: missed here, the first crowded step compiled them, 2-3 s, on a new install)
    i, j = np.array([0, 1]), np.array([1, 2])
    kernels.agent_pairs_distance(q, agents.length_m, agents.width_m, i, j)
    kernels.cross_least(i, j, np.ones(2), np.array([True, False]), np.arange(3), np.ones(3))
    kernels.least_gaps(q[:, 0], q[:, 1], 0.1, 3.0, 1.0, *near.rects.T)
    kernels.nearest_twist(q, q[:, 2], 2.5, 0.3, 1.0, [True] * 3, None, None, KEEP_GEAR_SHARE)
    # a road-following formation's poses and lane scan (the plug-in's every step)
    path = PathFormation(_Formation("column", 2, spacing_m=5.0), [[0, 0], [9, 0], [9, 9]], 1.0)
    path.reference(0.0)
    path.blocked_samples(0.0, near.rects, near.circles, 1.0, 2.0)
    path.blocked_samples(0.0, near.rects, near.circles, 1.0, 2.0, mask=np.ones((4, 2), bool))


__all__ = [
    "AGENT",
    "TRACKING",
    "Command",
    "FormationController",
    "cross_cluster_budget",
    "warm_up",
]
