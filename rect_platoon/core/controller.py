"""The control law [48]-[49] and a guarded integrator of qdot = u [18].

``FormationController.command`` evaluates the distributed law for every agent at one instant;
``FormationController.step`` advances the closed loop over an outer step of any length by
sub-steps that can never make two shapes touch.

The guard. Over a sub-step of length h an agent moving with translation dp and rotation dphi
moves none of its points farther than s_i = |dp| + |dphi| r_i (r_i its half-diagonal). Each
agent's clearance g_i is its least gap to what it sees, capped by a horizon that bounds the gap
to what it does not see (R_i - r_i - r_max for agents, nu_i - r_i for obstacles). The step is
chosen so that s_i <= f g_i / 2 (f = ``guard_fraction``), and where the minimum sub-step would
exceed it the agent's motion is scaled down to it. Then s_i + s_j <= f g_ij for every pair and
s_i <= f g_ik for every static obstacle, so every gap keeps at least (1 - f) of itself over
every sub-step, in continuous time, not only at the sample points: no collision at any step
length. Car-like agents (``Agents.model == "bicycle"``) move on arcs instead of straight
lines, and their share is held along each pair's normal: the farthest any point of the car
comes towards the other shape on its arc (:func:`rect_platoon.core.vehicle.arc_approach_m`,
zero driving straight away), within f g / 2 of each gap (their obstacles: within f g less
what the obstacle closes). Both shapes are convex, so the gap lies above its tangent plane in
the two translations and the argument is unchanged (:meth:`FormationController._advance`).
The sub-steps are local: only the clusters of agents near contact take short ones, each on its
own clock, and a cross-cluster budget keeps the argument exact between clusters.

Integration. The goal term of [49] with a tracked reference q_d(t) is linear,
qdot = -c k (q - q_d) + qdot_d, and is integrated exactly over the sub-step (exponential
decay of the error towards the moving reference); the repulsion terms -c D, -c E are
integrated by explicit Euler, which the guard keeps stable. Both integrate the same ODE [61].
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from .avoidance import AGENT, CIRCLE, RECT, TRACKING, Avoidance
from .formations import Formation
from .geometry import point_rect, rect_circle_distance
from .kernels import (
    accumulate_pairs,
    agent_pairs_distance,
    pair_distance,
    pairs_in_range,
    scatter_min,
)
from .model import Agents, ControlParams, Obstacles
from .neighbours import neighbour_pairs, obstacle_candidates
from .potentials import repulsion, wrap_angle
from .vehicle import (
    arc_approach_m,
    arc_motion,
    limited_speed,
    nearest_twist,
    park,
    swept_bound_m,
)

VERLET_SKIN_M = 2.0  # margin of the neighbour list: searched again after 1 m of motion


@dataclass(frozen=True)
class Command:
    """The law evaluated at one instant for all n agents.

    rho (n,); q_ref (n, 3) is q_id, q_formation (n, 3) is q_if; q_ref_dot (n, 3) is qdot_id;
    tracking (n,) marks agents whose q_id is q_if; repulse (n, 3) is -(c1 D, c2 E), the
    velocity the collision and obstacle potentials ask for; clearance_m (n,) is g_i;
    mode (n,) is tracking / escaping / yielding; u (n, 3) is the commanded velocity [49];
    obstacle_time_s (n,) is the longest sub-step agent i's moving obstacles allow;
    agent_gap_m, obstacle_gap_m (n,) are each agent's least gap to the agents in range (it
    sees them or they see it) and to the obstacles it senses (inf where there are none);
    car_obstacles: the car-like agents' obstacles for the guard (agent, gap, unit normal
    towards the obstacle, its velocity), one row each.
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
    car_obstacles: tuple | None = None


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
        self._car = agents.car
        self.speed_mps = np.zeros(agents.n)  # car-like agents' rear-axle speeds (signed)
        self._parking = np.zeros(agents.n, dtype=int)  # cars parking: 1 driving in, 2 backing
        self._gear = np.zeros(agents.n)  # +1 forwards, -1 reverse, 0 not yet moved
        self._stood_since = np.full(agents.n, -np.inf)  # when each car last came to a stop

    def agent_pairs(self, q):
        """The pairs (i < j, in lexicographic order) where one sees the other: centres within
        R_i or R_j, with whether i sees j and j sees i. Found with a k-d tree (about
        N log N), never over all N^2 pairs.

        A Verlet list: the tree search runs with a margin (``VERLET_SKIN_M``) and is reused
        until some agent has moved half the margin since, so no pair can have come into range
        unseen; each call filters the list by the current distances. Exact, and the search
        runs once every few steps instead of every sub-step.
        """
        ag = self.agents
        xy = q[:, :2]
        reach = float(ag.comm_range_m.max())
        v = self._verlet
        if v is None or np.max(np.hypot(*(xy - v[0]).T), initial=0.0) > VERLET_SKIN_M / 2:
            i, j, _ = neighbour_pairs(xy, reach + VERLET_SKIN_M)
            v = self._verlet = (xy.copy(), i, j)
        return pairs_in_range(xy, v[1], v[2], ag.comm_range_m, self._numba)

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
        clearance = np.minimum(ag.comm_range_m - r - r.max(), ag.sensing_range_m - r)
        agent_gap, obstacle_gap = np.full(n, np.inf), np.full(n, np.inf)

        close_pairs: list[tuple[int, int]] = []
        i, j, sees_ij, sees_ji = self.agent_pairs(q)
        dist, normal = self._pair_terms(q, i, j, sees_ij, sees_ji, grad, clearance, agent_gap)
        if i.size:
            close = dist < p.mu_m
            close_pairs = [(a, b) for a, b in zip(i[close & sees_ij], j[close & sees_ij])]
            close_pairs += [(b, a) for a, b in zip(i[close & sees_ji], j[close & sees_ji])]
        self._pairs = (i, j, dist, normal)  # the pairs in range, their gaps, for step()
        close_obstacles, obstacle_time, car_obstacles = self._obstacle_terms(
            q, obstacles, None, grad, clearance, obstacle_gap
        )

        ahead = p.lookahead_s * q_f_dot[:, :2]
        reach = np.hypot(ahead[:, 0], ahead[:, 1])
        cap = self.avoidance.alpha / np.maximum(reach, 1e-12)
        goal = q_f[:, :2] + ahead * np.minimum(1.0, cap)[:, None]
        rho, mode = self.avoidance.update(
            t, q, q_f, goal, ag, obstacles, close_pairs, close_obstacles, q_f[:, 2]
        )
        target = self.avoidance.target
        tracking = np.isnan(target[:, 0])
        q_ref = q_f.copy()
        q_ref_dot = q_f_dot.copy()
        esc = ~tracking
        q_ref[esc, :2] = target[esc]
        q_ref[esc, 2] = self.avoidance.frozen_heading[esc]
        q_ref_dot[esc] = 0.0  # while avoiding, qdot_id = 0

        repulse = self._repulse(grad)
        u = self._law(q, q_ref, q_ref_dot, rho, repulse)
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
            car_obstacles,
        )

    def _repulse(self, grad):
        """-(c1 D_i, c2 E_i) of [49] from the potentials' gradient (n, 3), the heading push
        bounded by ``push_corner_speed_mps`` (Choice: near contact the barrier's slope turns
        an agent at hundreds of rad/s, which only drives the guard's sub-steps to their
        floor; bounded, the push still turns agents apart, in the same sense)."""
        p = self.params
        out = -np.column_stack([p.c1 * grad[:, 0], p.c1 * grad[:, 1], p.c2 * grad[:, 2]])
        limit = p.push_corner_speed_mps / self.agents.half_diagonal_m
        out[:, 2] = np.minimum(np.maximum(out[:, 2], -limit), limit)
        return out

    def _pair_terms(self, q, i, j, sees_ij, sees_ji, grad, clearance, gap):
        """The collision potential [29] of the agent pairs (i, j), added in place to grad,
        clearance (what each sees) and gap (all its pairs); returns the pairs' gaps and their
        unit normals from i towards j (the gap's gradient w.r.t. j's position)."""
        p, ag = self.params, self.agents
        if not i.size:
            return np.zeros(0), np.zeros((0, 2))
        pd = agent_pairs_distance(q, ag.length_m, ag.width_m, i, j, self._numba)
        dbeta = _repulsion_slope(pd.dist, p.k_agent, p.a_agent, p.b_agent, p.smooth_order)
        # [29]: beta_ij enters phi once; each agent descends it w.r.t. its own pose
        accumulate_pairs(
            i, j, sees_ij, sees_ji, pd.dist, dbeta, pd.grad_i, pd.grad_j, grad, clearance, gap,
            self._numba,
        )  # fmt: skip
        return pd.dist, pd.grad_j[:, :2]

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

    def _obstacle_terms(self, q, obstacles, rows, grad, clearance, obstacle_gap, tau=None, H=0.0):
        """The obstacle potential [32] of the agents ``rows`` (a mask; None: all), added in
        place to grad, clearance and obstacle_gap; returns the close obstacles (agent, kind,
        index) for Algorithm 1, each agent's obstacle time (the longest sub-step its moving
        obstacles allow, unseen ones included; for a car, by their speeds towards it) and the
        cars' obstacles for the guard (Command.car_obstacles). ``tau`` (n,): each agent sees
        the moving obstacles where they are that long after ``obstacles`` (at most H)."""
        p, ag = self.params, self.agents
        r = ag.half_diagonal_m
        v_max = float(obstacles.speeds_mps.max(initial=0.0))
        drift = v_max * H if tau is not None else 0.0
        obstacle_time = np.full(ag.n, np.inf)
        if v_max > 0:
            obstacle_time[:] = p.guard_fraction * (ag.sensing_range_m - r) / (2 * v_max)
        close_obstacles: list[tuple[int, str, int]] = []
        car_rows: list[tuple] = []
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
                seen = point_rect(q[ai, 0], q[ai, 1], *o.T).dist <= ag.sensing_range_m[ai]
                ai, ok, o = ai[seen], ok[seen], o[seen]
                od = pair_distance(
                    q[ai, 0], q[ai, 1], q[ai, 2], ag.length_m[ai], ag.width_m[ai], *o.T,
                    use_numba=self._numba,
                )  # fmt: skip
            else:
                centre_gap = np.hypot(q[ai, 0] - o[:, 0], q[ai, 1] - o[:, 1]) - o[:, 2]
                seen = centre_gap <= ag.sensing_range_m[ai]
                ai, ok, o = ai[seen], ok[seen], o[seen]
                od = rect_circle_distance(
                    q[ai, 0], q[ai, 1], q[ai, 2], ag.length_m[ai], ag.width_m[ai], *o.T
                )
            if not ai.size:
                continue
            dtheta = _repulsion_slope(
                od.dist, p.k_obstacle, p.a_obstacle, p.b_obstacle, p.smooth_order
            )  # [32]
            np.add.at(grad, ai, dtheta[:, None] * od.grad_i)
            scatter_min(clearance, ai, od.dist)
            scatter_min(obstacle_gap, ai, od.dist)
            vel = obstacles.rect_velocity if kind == RECT else obstacles.circle_velocity
            v = np.hypot(vel[ok, 0], vel[ok, 1])
            on_car = self._car[ai]
            if on_car.any():
                # a car's obstacles are held along their normals (_advance): the obstacle's
                # speed towards the car is what it closes
                towards = -od.grad_i[on_car, :2]
                car_rows.append((ai[on_car], od.dist[on_car], towards, vel[ok][on_car]))
                v[on_car] = np.maximum(-(towards * vel[ok][on_car]).sum(axis=1), 0.0)
            moving = v > 0
            # a moving obstacle may close at most guard_fraction / 2 of a gap per sub-step
            scatter_min(
                obstacle_time,
                ai[moving],
                p.guard_fraction * np.maximum(od.dist[moving], 0.0) / (2 * v[moving]),
            )
            close = od.dist < p.mu_obstacle_m
            close_obstacles += [(a, kind, b) for a, b in zip(ai[close], ok[close])]
        return close_obstacles, obstacle_time, _stack_rows(car_rows)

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

        The guard bounds how far each agent comes towards each thing it could touch. Let
        g > 0 be a pair's gap (two agents, or an agent and an obstacle) and n the unit normal
        from the agent's nearest point towards the other's. A holonomic agent's approach in
        a piece is s_i = |dp| + r_i |dphi| (no point moves farther). A car-like agent's is
        the bound of :func:`rect_platoon.core.vehicle.arc_approach_m` along n: how far any of
        its points can come towards n on its arc, 0 when it drives straight away (Choice:
        directional for cars only; their speed changes within their accel and decel, while a
        holonomic agent's barrier push can fling it metres in one Euler step near contact,
        which the absolute bound keeps from happening). Both shapes are convex, so their gap
        is a convex function of their translations and lies above its tangent plane:

            gap(d_a, d_b) >= g + n . (d_b - d_a)                                     (T)

        and turning a shape about its centre by dphi moves none of its points farther than
        r |dphi|. Hence a pair keeps (1 - f) of g over any motion in which each side comes at
        most f g / 2 towards the other (the sides' clocks need not agree).

        Clusters. A pair whose bound would be spent within H at the agents' speeds (f g / 2
        over the faster side's approach rate) is an edge; an agent whose own bound (its
        obstacles, its horizons) would be is a cluster by itself; the connected components
        are the clusters. Each cluster sub-steps on its own clock, all its members with the
        same sub-step (the least its members and its pairs ask for, at least
        ``min_substep_s``), the law evaluated again for its members between sub-steps
        (:meth:`_local_command`; Algorithm 1 runs once per macro step). The others move
        through H in one piece.

        What holds, exactly, for every pair (the cuts of :meth:`_move`):
        - two agents on one clock (both in one piece, or in one cluster): each side within
          f g / 2 in each piece, with the gap and normal at the piece's start;
        - two agents on different clocks: each side within f g / 2 summed over its pieces of
          the macro step, with the gap and normal at its start (the cross-clock budget);
        - agents not in range: their gap is at least each one's horizon R_i - r_i - r_max,
          and no agent's points move farther than f/2 of its horizon over the macro step;
        - an obstacle, for a holonomic agent: a piece moves no point farther than f/2 of its
          least obstacle gap (and of nu_i - r_i), and a moving obstacle closes at most f/2
          of a gap in a sub-step (``obstacle_time_s``); for a car: its approach within
          f g + min(0, n . D) (D the obstacle's move in the piece), the obstacle closing at
          most f g / 2 in the piece (``obstacle_time_s``, along n).
        The motion the law asks for is cut (scaled towards zero) until these hold. Dropping
        the cross-clock budget breaks it
        (tests/test_controller.py::test_without_the_cross_cluster_budget_agents_collide).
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
        ref_rate = d_ref / H
        everyone = np.ones(n, dtype=bool)
        i, j, dist, normal = self._pairs
        speed, twist = self._speeds(q, cmd, everyone)
        own = self._own_bound(cmd.obstacle_gap_m)
        wants = self._wants(q, own, speed, twist, cmd)
        pair_t = self._pair_times(q, speed, twist, i, j, dist, normal)
        cluster, label = self._clusters(wants < H, i, j, pair_t, H)
        sides = cross_clock_sides(i, j, dist, normal, label, f)
        budget = f * np.maximum(ag.comm_range_m - r - r.max(), 0.0) / 2  # unseen agents
        used = np.zeros(n)
        tau = np.zeros(n)  # each agent's clock within the macro step
        same = label[i] == label[j]
        pairs = (i[same], j[same], dist[same], normal[same], pair_t[same])
        rows = everyone
        rounds = 0
        while True:
            h = self._substeps(rows, cluster, label, wants, pairs, H - tau, H)
            cap = np.minimum(own, budget - used)
            s = self._move(t + tau, q, h, cmd, ref_rate, rows, cap, twist, sides, pairs[:4])
            used += s
            tau = np.where(rows, tau + h, tau)
            rounds += 1
            rows = cluster & (H - tau > 1e-12)
            if not rows.any():
                return q, rounds
            cmd, (pi, pj, pd, pn) = self._local_command(
                q, rows, label, cmd, tau, H, ref_rate, obstacles
            )
            speed, twist = self._speeds(q, cmd, rows)
            own = self._own_bound(cmd.obstacle_gap_m)
            wants = self._wants(q, own, speed, twist, cmd)
            pairs = (pi, pj, pd, pn, self._pair_times(q, speed, twist, pi, pj, pd, pn))

    def _own_bound(self, obstacle_gap):
        """How far each agent's points may move in one piece on its own account: f/2 of its
        obstacle horizon nu_i - r_i and, for a holonomic agent, of its least obstacle gap (a
        car's obstacles are held along their normals in :meth:`_move`)."""
        ag = self.agents
        gap = np.where(self._car, np.inf, obstacle_gap)
        gap = np.minimum(ag.sensing_range_m - ag.half_diagonal_m, gap)
        return self.params.guard_fraction * np.maximum(gap, 0.0) / 2

    def _wants(self, q, bound, speed, twist, cmd: Command):
        """The sub-step each agent asks for on its own account: its own bound over its
        speed, at most its moving obstacles' time (each then closes at most f g / 2 of any
        gap in it), and for a car the time it takes to come f g / 2 towards an obstacle.
        Below min_substep_s this is not guaranteed: an obstacle that drives into an agent
        faster than the agent can get away from it collides (as in traffic)."""
        wants = np.divide(bound, speed, out=np.full(len(speed), np.inf), where=speed > 0)
        wants = np.minimum(wants, cmd.obstacle_time_s)
        if cmd.car_obstacles is not None and len(cmd.car_obstacles[0]):
            agent, gap, normal, _ = cmd.car_obstacles
            rate = self._approach_rates(q, speed, twist, agent, normal)
            half = self.params.guard_fraction * np.maximum(gap, 0.0) / 2
            hit = rate > 0
            scatter_min(wants, agent[hit], half[hit] / rate[hit])
        return wants

    def _approach_rates(self, q, speed, twist, agent, normal):
        """How fast each agent ``agent`` (k,) comes towards the unit direction ``normal``
        (k, 2) at most: a holonomic agent's points' speed, a car's rate of
        :func:`arc_approach_m` at its wanted speed (first order: only chooses sub-steps)."""
        rate = speed[agent].copy()
        cars = self._car[agent]
        if cars.any() and twist is not None:
            ag = self.agents
            v_want, kappa = self._car_rates
            k = self._car_slot[agent[cars]]
            rate[cars] = arc_approach_m(
                v_want[k], kappa[k], ag.wheelbase_m[agent[cars]], ag.half_diagonal_m[agent[cars]],
                q[agent[cars], 2], normal[cars],
            )  # fmt: skip
        return rate

    def _pair_times(self, q, speed, twist, i, j, dist, normal):
        """How long each pair's bound of :meth:`_advance` lasts at the agents' speeds: f g / 2
        over the faster side's approach rate. Only chooses the sub-steps: the cuts of
        :meth:`_move` hold whatever they are."""
        a_i = self._approach_rates(q, speed, twist, i, normal)
        a_j = self._approach_rates(q, speed, twist, j, -normal)
        faster = np.maximum(a_i, a_j)
        g = self.params.guard_fraction * np.maximum(dist, 0.0) / 2
        return np.divide(g, faster, out=np.full(len(g), np.inf), where=faster > 0)

    def _clusters(self, seed, i, j, pair_t, H):
        """(cluster mask, label): the agents that sub-step, and a clock label per agent (the
        agents moving in one piece share the label n): the connected components of the
        pairs whose time is below H, and the agents whose own time is (``seed``)."""
        n = len(seed)
        edge = pair_t < H
        cluster = seed.copy()
        if edge.any():
            graph = coo_matrix((np.ones(int(edge.sum())), (i[edge], j[edge])), shape=(n, n))
            label = connected_components(graph, directed=False)[1]
            cluster[i[edge]] = cluster[j[edge]] = True
        else:
            label = np.arange(n)
        return cluster, np.where(cluster, label, n)

    def _substeps(self, rows, cluster, label, wants, pairs, left, H):
        """Each agent's next sub-step: its cluster's, the least its members and its own
        pairs ask for (at least ``min_substep_s``, at most what is left of H); H for the
        agents moving in one piece."""
        n = len(rows)
        want = np.where(rows & cluster, wants, np.inf)
        pi, _, _, _, pt = pairs
        inner = cluster[pi]
        scatter_min(want, pi[inner], pt[inner])
        h = np.full(n + 1, np.inf)
        scatter_min(h, label[rows], np.maximum(want[rows], self.params.min_substep_s))
        h = np.minimum(h[label], left)
        h[rows & ~cluster] = H  # one piece
        return h

    def _speeds(self, q, cmd: Command, rows):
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
            v_want, kappa = twist = self._car_twist(q, cmd, cars)
            fastest = np.maximum(np.abs(self.speed_mps[cars]), np.abs(v_want))
            speed[cars] = swept_bound_m(fastest, kappa, ag.wheelbase_m[cars], r[cars])
            # for the approach rates: the cars' speeds signed as they would drive
            self._car_rates = (np.where(v_want < 0, -fastest, fastest), kappa)
            self._car_slot = np.cumsum(cars) - 1
        return speed, twist

    def _wanted_motion(self, q, h, cmd: Command, ref_rate):
        """The holonomic agents' motion over their sub-steps h (n,) (0: none) under cmd,
        within their speed and turn-rate limits, before the guard: the goal term exact for a
        reference moving linearly over the sub-step (escape points stand still), plus Euler
        repulsion; zero where rho = 0."""
        ag = self.agents
        gain = self._gain
        err = q - cmd.q_ref
        err[:, 2] = wrap_angle(err[:, 2])
        d_ref = np.where(cmd.tracking[:, None], ref_rate * h[:, None], 0.0)
        dq = d_ref - (1.0 - np.exp(-gain * h[:, None])) * err
        dq = cmd.rho[:, None] * dq + h[:, None] * cmd.repulse
        reach = np.multiply(ag.max_speed_mps, h, out=np.zeros(len(h)), where=h > 0)
        lin = np.hypot(dq[:, 0], dq[:, 1])
        over = lin > reach
        if over.any():
            dq[over, :2] *= (reach[over] / lin[over])[:, None]
        turn = np.multiply(ag.max_turn_rate_radps, h, out=np.zeros(len(h)), where=h > 0)
        dq[:, 2] = np.minimum(np.maximum(dq[:, 2], -turn), turn)
        return dq

    def _move(self, t, q, h, cmd: Command, ref_rate, rows, cap, twist, sides, pairs):
        """Move the agents ``rows`` over their sub-steps h (n,) in place (at their clocks t),
        under the guard of :meth:`_advance`: no point of agent i moves farther than cap_i;
        each cross-clock side (``sides``) approaches by at most what is left of its budget
        (spent here); each side of a same-clock pair (``pairs``: i, j, gap, normal at the
        piece's start) by at most f g / 2; each car its obstacles as :meth:`_advance` says.
        Returns how far each agent's points moved at most (0 outside rows)."""
        ag, car, f = self.agents, self._car, self.params.guard_fraction
        r = ag.half_diagonal_m
        n = ag.n
        h = np.where(rows, h, 0.0)
        hol = rows & ~car
        cars = car & rows
        dq = self._wanted_motion(q, h, cmd, ref_rate)
        dq[~hol] = 0.0
        s = np.hypot(dq[:, 0], dq[:, 1]) + np.abs(dq[:, 2]) * r
        cap = np.maximum(cap, 0.0)
        # the sides of this piece: the cross-clock ones (with what is left of their budgets),
        # and both sides of each same-clock pair (f g / 2); a pair in contact (no gap: never
        # reached) freezes both
        pi, pj, g, nrm = pairs
        live = rows[pi] & rows[pj]
        pi, pj, g, nrm = pi[live], pj[live], g[live], nrm[live]
        m = len(sides.agent)
        agent = np.concatenate([sides.agent, pi, pj])
        towards = np.concatenate([sides.normal, nrm, -nrm])
        half = f * np.maximum(g, 0.0) / 2
        rem = np.concatenate([np.maximum(sides.rem, 0.0), half, half])
        cap[agent[np.concatenate([sides.gap <= 0, g <= 0, g <= 0])]] = 0.0
        if cmd.car_obstacles is not None and len(cmd.car_obstacles[0]):
            oa, og, on, ov = cmd.car_obstacles
            mine = rows[oa]
            oa, og, on, ov = oa[mine], og[mine], on[mine], ov[mine]
            closing = np.minimum((on * ov).sum(axis=1) * h[oa], 0.0)
            agent = np.concatenate([agent, oa])
            towards = np.concatenate([towards, on])
            rem = np.concatenate([rem, np.maximum(f * np.maximum(og, 0.0) + closing, 0.0)])
            cap[oa[og <= 0]] = 0.0
        mine = rows[agent]
        spent = np.zeros(len(agent))
        if cars.any():
            v_want, kappa = twist
            plan = self._car_plan(t[cars], h[cars], v_want, cars)
            k = self._car_slot[agent]
            on_car = mine & car[agent]
            # the cut that keeps every side of each car within its remaining budget: its
            # arc's approach scales at most linearly with the distance driven
            want = arc_approach_m(
                plan[2][k[on_car]], kappa[k[on_car]], ag.wheelbase_m[agent[on_car]],
                r[agent[on_car]], q[agent[on_car], 2], towards[on_car],
            )  # fmt: skip
            alpha = np.ones(n)
            _cut(alpha, agent[on_car], rem[on_car], want)
            sweep = swept_bound_m(plan[2], kappa, ag.wheelbase_m[cars], r[cars])
            bound = np.minimum(cap[cars], alpha[cars] * sweep)
            q_car, s[cars], dist = self._car_apply(
                t[cars], q[cars], h[cars], plan, kappa, bound, cars
            )
            spent[on_car] = arc_approach_m(
                dist[k[on_car]], kappa[k[on_car]], ag.wheelbase_m[agent[on_car]],
                r[agent[on_car]], q[agent[on_car], 2], towards[on_car],
            )  # fmt: skip
            q[cars] = q_car
        # holonomic agents: every side within its budget, by its whole motion
        on_hol = mine & hol[agent]
        alpha = np.divide(cap, s, out=np.ones(n), where=s > cap)
        _cut(alpha, agent[on_hol], rem[on_hol], s[agent[on_hol]])
        alpha[~hol] = 1.0
        dq *= alpha[:, None]
        s[hol] *= alpha[hol]
        spent[on_hol] = s[agent[on_hol]]
        q += dq
        sides.rem -= spent[:m]  # the cross-clock sides spend their budgets
        return s

    def _local_command(self, q, rows, label, macro: Command, tau, H, ref_rate, obstacles):
        """The law [49] for the agents ``rows`` between a cluster's sub-steps, at their clocks
        tau (n,) into the macro step of length H: the potentials at the current poses, with
        the moving obstacles where they are at each agent's clock; the goal term towards the
        macro step's references, moved on along the formation's motion (``ref_rate`` per
        second); Algorithm 1's rho and escape points as the macro step left them.

        Returns the Command and the pairs of the clusters among themselves (i, j, gap,
        normal from i towards j) at the current poses, for the guard's (C); the clearance
        g_i^k counts the agent's own cluster and the obstacles only (the pairs of two clocks
        are held by their budgets, :meth:`_advance`)."""
        ag = self.agents
        n = ag.n
        r = ag.half_diagonal_m
        grad = np.zeros((n, 3))
        clearance = np.minimum(ag.comm_range_m - r - r.max(), ag.sensing_range_m - r)
        i, j, sees_ij, sees_ji = self.agent_pairs(q)
        mine = rows[i] | rows[j]
        i, j, sees_ij, sees_ji = i[mine], j[mine], sees_ij[mine], sees_ji[mine]
        unused = np.full(n, np.inf)
        dist, normal = self._pair_terms(q, i, j, sees_ij, sees_ji, grad, unused, unused.copy())
        same = label[i] == label[j]
        i, j, dist, normal = i[same], j[same], dist[same], normal[same]
        scatter_min(clearance, i, dist)
        scatter_min(clearance, j, dist)
        obstacle_gap = np.full(n, np.inf)
        _, obstacle_time, car_obstacles = self._obstacle_terms(
            q, obstacles, rows, grad, clearance, obstacle_gap, tau, H
        )
        q_ref = macro.q_ref.copy()
        q_ref_dot = macro.q_ref_dot.copy()
        track = macro.tracking
        q_ref[track] += tau[track, None] * ref_rate[track]
        q_ref_dot[track] = ref_rate[track]
        repulse = self._repulse(grad)
        u = self._law(q, q_ref, q_ref_dot, macro.rho, repulse)
        cmd = dataclasses.replace(
            macro,
            q_ref=q_ref,
            q_ref_dot=q_ref_dot,
            repulse=repulse,
            clearance_m=clearance,
            u=u,
            obstacle_time_s=obstacle_time,
            obstacle_gap_m=obstacle_gap,
            car_obstacles=car_obstacles,
        )
        return cmd, (i, j, dist, normal)

    def _car_twist(self, q, cmd: Command, car):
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
        standing = cmd.tracking[car] & ~moving & ag.reverse[car]
        state = np.zeros(int(car.sum()), dtype=int)
        if standing.any():
            v_p, k_p, state[standing] = park(
                q[car][standing],
                cmd.q_ref[car][standing],
                wheelbase[standing],
                km[standing],
                self._parking[car][standing],
                p.c1 * p.k1,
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
        v, kappa = nearest_twist(u, q[car, 2], wheelbase, km, p.car_heading_weight_m, reverse)
        turn_cap = ag.max_turn_rate_radps[car] / np.maximum(np.abs(v), 1e-12)
        return v, np.minimum(np.maximum(kappa, -turn_cap), turn_cap)

    def _car_plan(self, t, h, v_want, car):
        """The car-like agents ``car`` (a mask; t, h theirs): (v0, v1, distance) they would
        drive over h towards v_want. The speed changes within the vehicle's accel and decel
        limits; a car changes its direction only after standing still for ``gear_change_s``
        (a gear change: without it, a car with no accel limit could shuttle back and forth
        within a step)."""
        ag = self.agents
        v0 = self.speed_mps[car]
        gear = self._gear[car]
        turning_about = (np.sign(v_want) != gear) & (v_want != 0) & (gear != 0)
        waiting = turning_about & (v0 == 0) & (t - self._stood_since[car] < ag.gear_change_s[car])
        v_want = np.where(waiting, 0.0, v_want)
        v1 = limited_speed(
            v0, v_want, h, ag.max_speed_mps[car], ag.max_accel_mps2[car], ag.max_decel_mps2[car]
        )
        return v0, v1, 0.5 * (v0 + v1) * h

    def _car_apply(self, t, q_car, h, plan, kappa, bound, car):
        """Drive the planned distances along the arcs, cut so that the swept bound S
        (core/vehicle.py) stays within ``bound`` (a braking the guard forces, beyond decel if
        it must: safety first). Returns the new poses, how far their points moved at most,
        and the distances driven."""
        ag = self.agents
        v0, v1, dist = (np.array(v, dtype=float) for v in plan)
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
        return arc_motion(q_car, dist, kappa, wheelbase), sweep, dist


@dataclass
class ClockSides:
    """The (D) budgets of the pairs whose two agents are on different clocks in a macro step
    (:meth:`FormationController._advance`): one row per side, the agent, the unit normal
    towards the other agent, what is left of its f g / 2, and the pair's gap at the start."""

    agent: np.ndarray
    normal: np.ndarray
    rem: np.ndarray
    gap: np.ndarray


def cross_clock_sides(i, j, gap_m, normal, label, guard_fraction) -> ClockSides:
    """The sides of the pairs (i, j) (gaps gap_m, normals from i towards j) whose agents have
    different clock labels, each with a budget of f / 2 of the pair's gap."""
    cross = label[i] != label[j]
    gap = gap_m[cross]
    half = guard_fraction * np.maximum(gap, 0.0) / 2
    return ClockSides(
        np.concatenate([i[cross], j[cross]]),
        np.concatenate([normal[cross], -normal[cross]]),
        np.concatenate([half, half]),
        np.concatenate([gap, gap]),
    )


def _stack_rows(rows):
    """The cars' obstacle rows of each kind as one (agent, gap, normal, velocity) tuple."""
    if not rows:
        return np.zeros(0, dtype=int), np.zeros(0), np.zeros((0, 2)), np.zeros((0, 2))
    return tuple(np.concatenate(parts) for parts in zip(*rows))


def _cut(alpha, agent, rem, approach) -> None:
    """alpha[agent] <= rem / approach where approach > 0, in place: the scale that keeps each
    side's approach within what it may still use."""
    hit = approach > rem
    if hit.any():
        scatter_min(alpha, agent[hit], rem[hit] / approach[hit])


def _repulsion_slope(d, k, a, b, p):
    """d(beta)/dd of [29] (or [32]), evaluated only where it is not zero: beta vanishes, with
    its slope, at gaps of sqrt(b) and more (most pairs in range)."""
    out = np.zeros(len(d))
    near = d < np.sqrt(b)
    if near.any():
        _, out[near] = repulsion(d[near], k, a, b, p)
    return out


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
    # Algorithm 1's one-shape kernels (engagements are rare in a first step)
    from . import kernels

    kernels.point_rect_dist1(1.0, 1.0, 0.0, 0.0, 0.1, 3.0, 1.0)
    kernels.segment_rect_dist1(-5.0, 0.0, 5.0, 0.0, 0.0, 0.0, 0.1, 3.0, 1.0)
    kernels.sweep_separation1(0.0, 0.0, 0.0, 3.0, 1.0, 5.0, 0.0, 4.0, 0.5, 0.2, 3.0, 1.0)
    kernels.vertices1(0.0, 0.0, 0.1, 3.0, 1.0, 0.5)


__all__ = [
    "AGENT",
    "TRACKING",
    "Command",
    "FormationController",
    "ClockSides",
    "cross_clock_sides",
    "warm_up",
]
