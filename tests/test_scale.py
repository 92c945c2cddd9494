"""The fast path (k-d tree search, compiled pair kernels) against plain per-pair references.

The controller's speed-ups must change no result: a controller whose neighbour search,
obstacle search, pair geometry and accumulation are replaced by plain Python loops over every
pair gives the same commands, to 1e-9, step after step, on random layouts.
"""

from __future__ import annotations

import copy
import itertools

import numpy as np
import pytest
from bits import same_bits

import rect_platoon.core.controller as controller_module
from rect_platoon.core import kernels
from rect_platoon.core.controller import Command, FormationController
from rect_platoon.core.formations import Formation
from rect_platoon.core.geometry import PairDistance, rect_rect_distance
from rect_platoon.core.model import Agents, ControlParams, Obstacles
from rect_platoon.core.neighbours import neighbour_pairs, obstacle_candidates

# ----- plain per-pair references ------------------------------------------------------------------


def plain_neighbour_pairs(xy, radius_m):
    rows = [
        (i, j, float(np.hypot(*(xy[j] - xy[i]))))
        for i, j in itertools.combinations(range(len(xy)), 2)
        if np.hypot(*(xy[j] - xy[i])) <= radius_m
    ]
    if not rows:
        return np.zeros(0, int), np.zeros(0, int), np.zeros(0)
    i, j, d = (np.array(c) for c in zip(*rows))
    return i, j, d


def plain_obstacle_candidates(q, reach_m, obstacles, rects):
    # every agent with every obstacle: the exact sensing test follows in the controller
    pairs = [(a, k) for a in range(len(q)) for k in range(len(obstacles))]
    ai, ok = (np.array(c, dtype=int).reshape(-1) for c in zip(*pairs)) if pairs else ([], [])
    return np.asarray(ai, dtype=int), np.asarray(ok, dtype=int)


def plain_pairs_distance(q, length, width, i, j, use_numba=True):
    out = [
        rect_rect_distance(*q[a], length[a], width[a], *q[b], length[b], width[b])
        for a, b in zip(i, j)
    ]
    if not out:
        return PairDistance(np.zeros(0), np.zeros((0, 3)), np.zeros((0, 3)))
    return PairDistance(
        np.array([float(p.dist) for p in out]),
        np.array([p.grad_i for p in out]),
        np.array([p.grad_j for p in out]),
    )


def plain_pair_distance(*args, use_numba=True):
    return rect_rect_distance(*args)


def plain_accumulate(
    i, j, sees_ij, sees_ji, dist, dbeta, gi, gj, grad, clearance, gap, use_numba=True
):
    for k in range(len(i)):
        gap[i[k]] = min(gap[i[k]], dist[k])
        gap[j[k]] = min(gap[j[k]], dist[k])
    for k in range(len(i)):
        if sees_ij[k]:
            grad[i[k]] += dbeta[k] * gi[k]
            clearance[i[k]] = min(clearance[i[k]], dist[k])
    for k in range(len(i)):
        if sees_ji[k]:
            grad[j[k]] += dbeta[k] * gj[k]
            clearance[j[k]] = min(clearance[j[k]], dist[k])


@pytest.fixture
def plain(monkeypatch):
    """Switch the controller module to the per-pair references for the duration of a test."""

    def use():
        for name, fn in (
            ("neighbour_pairs", plain_neighbour_pairs),
            ("obstacle_candidates", plain_obstacle_candidates),
            ("agent_pairs_distance", plain_pairs_distance),
            ("pair_distance", plain_pair_distance),
            ("accumulate_pairs", plain_accumulate),
        ):
            monkeypatch.setattr(controller_module, name, fn)

    return use


def random_layout(seed, n, m_rect=4, m_circle=4, moving=True):
    """Agents of mixed sizes on a jittered grid (about 10 neighbours each within 10 m), a
    formation that moves them a little, rectangle and circle obstacles, some moving."""
    rng = np.random.default_rng(seed)
    g = np.sqrt(np.pi * 100 / 10)
    k = int(np.ceil(np.sqrt(n)))
    cells = np.array([(a, b) for a in range(k) for b in range(k)][:n], dtype=float)
    xy = (cells + 0.5) * g + rng.uniform(-0.1, 0.1, (n, 2)) * g
    head = rng.uniform(-np.pi, np.pi, n)
    length, width = rng.uniform(2.0, 3.5, n), rng.uniform(0.8, 1.2, n)
    q = np.column_stack([xy, head])
    pts = np.column_stack([xy + rng.uniform(-4, 4, (n, 2)), head + rng.uniform(-1, 1, n)])
    side = k * g
    rects = np.column_stack(
        [rng.uniform(0, side, m_rect), rng.uniform(-8, -4, m_rect), rng.uniform(-3, 3, m_rect),
         rng.uniform(1, 4, m_rect), rng.uniform(1, 3, m_rect)]
    )  # fmt: skip
    circles = np.column_stack(
        [rng.uniform(0, side, m_circle), rng.uniform(side + 4, side + 8, m_circle),
         rng.uniform(0.3, 2, m_circle)]
    )  # fmt: skip
    vr = rng.uniform(-1, 1, (m_rect, 2)) * moving
    vc = rng.uniform(-1, 1, (m_circle, 2)) * moving
    obstacles = Obstacles(rects, circles, rect_velocity=vr, circle_velocity=vc)
    agents = Agents(length, width, comm_range_m=rng.uniform(8, 12, n), sensing_range_m=12.0)
    formation = Formation("points", n, speed_mps=0.5, points=tuple(map(tuple, pts)))
    return q, agents, formation, obstacles


def _run(q, agents, formation, obstacles, steps, dt, kernel):
    ctl = FormationController(ControlParams(kernel=kernel), agents, formation)
    out, t = [], 0.0
    for _ in range(steps):
        cmd = ctl.command(t, q, obstacles)
        out.append(cmd)
        q, _, _ = ctl.step(t, q, dt, obstacles, first=cmd)
        obstacles = obstacles.advanced(dt)
        t += dt
    return out


def _same(a, b, tol=1e-9):
    for name in (
        "rho", "q_ref", "q_ref_dot", "q_formation", "repulse", "clearance_m", "u", "agent_gap_m",
        "obstacle_gap_m",
    ):  # fmt: skip
        x, y = getattr(a, name), getattr(b, name)
        assert np.allclose(x, y, rtol=0, atol=tol), (name, np.abs(x - y).max())
    assert list(a.mode) == list(b.mode)
    assert np.array_equal(a.tracking, b.tracking)
    assert np.allclose(a.obstacle_time_s, b.obstacle_time_s, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("kernel", ["auto", "numpy"])
def test_fast_path_gives_the_commands_of_plain_per_pair_loops(seed, kernel, plain):
    n = (20, 45, 80)[seed % 3]
    layout = random_layout(seed, n, moving=seed % 2 == 0)
    fast = _run(*layout, steps=12, dt=0.2, kernel=kernel)
    plain()
    ref = _run(*layout, steps=12, dt=0.2, kernel="numpy")
    assert any((c.repulse != 0).any() for c in ref)  # the pair terms did act
    for a, b in zip(fast, ref):
        _same(a, b)


def test_compiled_pair_kernel_equals_numpy_on_awkward_cases():
    # touching edges, identical rectangles, a plus-sign crossing, 90-degree headings,
    # coincident centres, far apart, huge coordinates; then random ones
    cases = [
        (0, 0, 0, 4, 2, 4, 0, 0, 4, 2),
        (1, 1, 0.3, 3, 1, 1, 1, 0.3, 3, 1),
        (0, 0, 0, 10, 1, 0, 0, np.pi / 2, 10, 1),
        (0, 0, np.pi / 2, 3, 1, 2, 0, 0, 3, 1),
        (5, 5, 0.1, 3, 1, 5, 5, 2.0, 2, 2),
        (0, 0, 0, 3, 1, 100, 50, 1, 3, 1),
        (1e6, -1e6, 0.7, 3, 1, 1e6 + 3, -1e6 + 1, -0.4, 3, 1),
    ]
    rng = np.random.default_rng(7)
    P = 5000
    rand = np.column_stack(
        [rng.uniform(0, 8, P), rng.uniform(0, 8, P), rng.uniform(-7, 7, P), rng.uniform(0.3, 6, P),
         rng.uniform(0.3, 2, P), rng.uniform(0, 8, P), rng.uniform(0, 8, P), rng.uniform(-7, 7, P),
         rng.uniform(0.3, 6, P), rng.uniform(0.3, 2, P)]
    )  # fmt: skip
    allc = np.vstack([np.array(cases, dtype=float), rand])
    fast = kernels.pair_distance(*allc.T, use_numba=True)
    ref = rect_rect_distance(*allc.T)
    assert kernels.HAVE_NUMBA
    assert np.allclose(fast.dist, ref.dist, rtol=0, atol=1e-9)
    assert np.allclose(fast.grad_i, ref.grad_i, rtol=0, atol=1e-9)
    assert np.allclose(fast.grad_j, ref.grad_j, rtol=0, atol=1e-9)
    assert (ref.dist < 0).sum() > 100 and (ref.dist > 0).sum() > 100  # both regimes covered


@pytest.mark.parametrize("n", [0, 1, 2, 17, 300])
def test_neighbour_pairs_are_exactly_the_pairs_within_range(n):
    rng = np.random.default_rng(n)
    xy = rng.uniform(0, 60, (n, 2))
    if n > 2:
        xy[1] = xy[0]  # coincident points
    i, j, d = neighbour_pairs(xy, 10.0)
    ri, rj, rd = plain_neighbour_pairs(xy, 10.0)
    assert np.array_equal(i, ri) and np.array_equal(j, rj) and np.allclose(d, rd)


@pytest.mark.parametrize("rects", [True, False])
@pytest.mark.parametrize("n_agents, n_obstacles", [(4, 90), (30, 100), (200, 50), (1, 1)])
def test_obstacle_candidates_every_pair_and_trees_agree(n_agents, n_obstacles, rects, monkeypatch):
    """Few pairs are tested all at once, many through two k-d trees: the same pairs, in the
    same order, either way."""
    from rect_platoon.core import neighbours

    rng = np.random.default_rng(n_agents * 1000 + n_obstacles)
    q = np.column_stack([rng.uniform(0, 80, (n_agents, 2)), np.zeros(n_agents)])
    reach = rng.uniform(5, 15, n_agents)
    xy = rng.uniform(0, 80, (n_obstacles, 2))
    obs = (np.column_stack([xy, rng.uniform(-3, 3, n_obstacles),
                            rng.uniform(1, 9, (n_obstacles, 2))])
           if rects else np.column_stack([xy, rng.uniform(0.2, 3, n_obstacles)]))  # fmt: skip
    monkeypatch.setattr(neighbours, "BRUTE_FORCE_PAIRS", 10**9)
    a1, o1 = obstacle_candidates(q, reach, obs, rects)
    with monkeypatch.context() as m:  # the numpy test of every pair (no numba)
        m.setattr(neighbours.kernels, "HAVE_NUMBA", False)
        a0, o0 = obstacle_candidates(q, reach, obs, rects)
    monkeypatch.setattr(neighbours, "BRUTE_FORCE_PAIRS", -1)
    a2, o2 = obstacle_candidates(q, reach, obs, rects)
    assert np.array_equal(a1, a2) and np.array_equal(o1, o2)
    assert np.array_equal(a0, a2) and np.array_equal(o0, o2)
    assert a0.dtype == a1.dtype == a2.dtype == np.int64


def test_obstacle_candidates_contain_every_obstacle_within_reach():
    rng = np.random.default_rng(3)
    q = np.column_stack([rng.uniform(0, 100, (200, 2)), np.zeros(200)])
    reach = rng.uniform(5, 15, 200)
    rects = np.column_stack(
        [rng.uniform(0, 100, (50, 2)), rng.uniform(-3, 3, 50), rng.uniform(1, 9, (50, 2))]
    )
    from rect_platoon.core.geometry import point_rect

    ai, ok = obstacle_candidates(q, reach, rects, True)
    got = set(zip(ai.tolist(), ok.tolist()))
    for a in range(200):
        d = point_rect(q[a, 0], q[a, 1], *rects.T).dist
        for k in np.flatnonzero(d <= reach[a]):
            assert (a, int(k)) in got
    assert len(got) < 200 * 50 / 4  # and it is not everything


@pytest.mark.parametrize("seed", range(3))
def test_compiled_bookkeeping_equals_numpy(seed):
    # the compiled scatter-min and pair filter of the integrator against numpy's own
    rng = np.random.default_rng(seed)
    out = rng.uniform(0, 5, 40)
    index = rng.integers(0, 40, 300)
    values = rng.uniform(-1, 6, 300)
    want = out.copy()
    np.minimum.at(want, index, values)
    kernels.scatter_min(out, index, values)
    np.testing.assert_array_equal(out, want)
    # the obstacle gradient's scatter-add: np.add.at's sums, bit for bit (repeated indices
    # add in order; values of mixed magnitudes make the order show)
    grad = rng.normal(size=(40, 3)) * 10.0 ** rng.integers(-8, 8, (40, 1))
    slope = rng.normal(size=300) * 10.0 ** rng.integers(-8, 8, 300)
    rows = rng.normal(size=(300, 3))
    want = grad.copy()
    np.add.at(want, index, slope[:, None] * rows)
    kernels.scatter_add_slopes(grad, index, slope, rows)
    assert same_bits(grad, want)
    xy = rng.uniform(-30, 30, (60, 2))
    comm = rng.uniform(5, 15, 60)
    i, j, _ = neighbour_pairs(xy, 17.0)
    got = kernels.pairs_in_range(xy, i, j, comm, use_numba=True)
    ref = kernels.pairs_in_range(xy, i, j, comm, use_numba=False)
    assert len(got[0]) > 10
    for a, b in zip(got, ref):
        np.testing.assert_array_equal(a, b)
    # the Verlet lists' test of how far the agents have moved, NaN (never farther) included
    xy0 = xy + rng.normal(scale=0.2, size=xy.shape)
    xy0[rng.integers(0, 60, 3)] = np.nan
    for r in (0.0, 0.1, 0.25, 0.4, 10.0):
        want = bool(np.max(np.hypot(*(xy - xy0).T), initial=0.0) > r)
        assert kernels.moved_farther(xy, xy0, r) == kernels.moved_farther(xy, xy0, r, False)
        assert kernels.moved_farther(xy, xy0, r) == want
    assert not kernels.moved_farther(xy[:0], xy0[:0], 0.0)


@pytest.mark.parametrize("compiled", [True, False])
def test_components_are_the_connected_components(compiled, monkeypatch):
    # the controller's clusters (kernels.components, a compiled union-find, or scipy's
    # connected_components where numba is missing) against a plain flood fill: the same
    # partition, each label the least node of its component
    if not compiled:
        monkeypatch.setattr(kernels, "HAVE_NUMBA", False)
    rng = np.random.default_rng(7)
    for _ in range(200):
        n = int(rng.integers(1, 60))
        m = int(rng.integers(0, 2 * n))
        i, j = rng.integers(0, n, m), rng.integers(0, n, m)
        adjacent = [set() for _ in range(n)]
        for a, b in zip(i, j):
            adjacent[a].add(b)
            adjacent[b].add(a)
        expected = np.full(n, -1)
        for start in range(n):  # in order, so the first node reached is the least
            if expected[start] >= 0:
                continue
            stack = [start]
            while stack:
                a = stack.pop()
                if expected[a] < 0:
                    expected[a] = start
                    stack.extend(adjacent[a])
        assert np.array_equal(kernels.components(n, i, j), expected)


def _pair_sums(q, length, width, i, j, sij, sji, label, horizon, p: ControlParams):
    """The gradient of [29] and each agent's least gap to its own label's agents (and its
    horizon) from the pairs (i, j), by the numpy reference (rect_rect_distance, np.add.at)."""
    n = len(q)
    grad, clearance, gap = np.zeros((n, 3)), horizon.copy(), np.full(n, np.inf)
    if len(i):
        pd = rect_rect_distance(q[i, 0], q[i, 1], q[i, 2], length[i], width[i],
                                q[j, 0], q[j, 1], q[j, 2], length[j], width[j])  # fmt: skip
        slope = kernels.repulsion_slope(pd.dist, p.k_agent, p.a_agent, p.b_agent, p.smooth_order)
        kernels.accumulate_pairs(i, j, sij, sji, pd.dist, slope, pd.grad_i, pd.grad_j, grad,
                                 np.full(n, np.inf), gap, use_numba=False)  # fmt: skip
        same = label[i] == label[j]
        np.minimum.at(clearance, i[same], pd.dist[same])
        np.minimum.at(clearance, j[same], pd.dist[same])
    return grad, clearance


def test_a_clusters_sub_step_leaves_out_only_pairs_that_change_nothing():
    # kernels.local_pairs against every pair in range with an agent in the rows: the same
    # gradient of [29] and the same least gaps within each cluster, exactly, over crowded
    # random layouts of rectangles of mixed sizes (long thin ones: the inscribed and the
    # circumscribed circles far apart), clusters and rows at random; and it does leave
    # pairs out
    rng = np.random.default_rng(13)
    p = ControlParams()
    dropped = 0
    for trial in range(150):
        n = int(rng.integers(2, 60))
        side = float(rng.uniform(4.0, 30.0))
        q = np.column_stack([rng.uniform(0, side, (n, 2)), rng.uniform(-np.pi, np.pi, n)])
        length = rng.uniform(0.5, 12.0, n)
        width = rng.uniform(0.3, 3.0, n) * rng.choice([1.0, 4.0], n)  # wider than long too
        comm = rng.uniform(3.0, 15.0, n)
        r = np.hypot(length, width) / 2
        horizon = np.minimum(comm - r - r.max(), rng.uniform(2.0, 15.0, n) - r)
        label = rng.integers(0, 3, n)
        rows = rng.random(n) < 0.5
        i, j, _ = neighbour_pairs(q[:, :2], float(comm.max()) + 1.0)
        full = kernels.pairs_in_range(q[:, :2], i, j, comm, use_numba=False)
        mine = rows[full[0]] | rows[full[1]]
        full = [a[mine] for a in full]
        inscribed = np.minimum(length, width) / 2
        kept = kernels.local_pairs(q[:, :2], i, j, rows, label, comm, r, inscribed,
                                   np.sqrt(p.b_agent), horizon)  # fmt: skip
        # the kept pairs, in order, are among the full ones
        index = {(a, b): k for k, (a, b) in enumerate(zip(full[0].tolist(), full[1].tolist()))}
        at = [index[(a, b)] for a, b in zip(kept[0].tolist(), kept[1].tolist())]
        assert at == sorted(at)
        assert np.array_equal(kept[2], full[2][at]) and np.array_equal(kept[3], full[3][at])
        dropped += len(full[0]) - len(kept[0])
        want = _pair_sums(q, length, width, *full, label, horizon, p)
        got = _pair_sums(q, length, width, *kept, label, horizon, p)
        np.testing.assert_array_equal(got[0], want[0])
        np.testing.assert_array_equal(got[1], want[1])
    assert dropped > 1000


def _random_crowd(rng):
    """A crowded random layout of rectangles of mixed sizes (wider than long too): n, poses,
    lengths, widths, ranges, half-diagonals and the least gaps' start (an agent's horizon)."""
    n = int(rng.integers(2, 60))
    side = float(rng.uniform(4.0, 30.0))
    q = np.column_stack([rng.uniform(0, side, (n, 2)), rng.uniform(-np.pi, np.pi, n)])
    length = rng.uniform(0.5, 12.0, n)
    width = rng.uniform(0.3, 3.0, n) * rng.choice([1.0, 4.0], n)
    comm = rng.uniform(3.0, 15.0, n)
    horizon = rng.uniform(0.5, 15.0, n)
    return n, q, length, width, comm, np.hypot(length, width) / 2, horizon


def test_the_commands_pairs_without_exact_gaps_change_nothing():
    # kernels.gap_bounds against every pair in range: the gradient of [29], the least gap
    # each agent sees (from its horizon) and of all its pairs, and the pairs closer than
    # mu_m are those of all the pairs, exactly; every bound is below its exact gap; over
    # crowded random layouts of mixed sizes (wider than long too), who sees whom by the
    # ranges and at random
    rng = np.random.default_rng(29)
    p = ControlParams()
    reach = max(np.sqrt(p.b_agent), p.mu_m)
    dropped = 0
    for trial in range(150):
        n, q, length, width, comm, r, horizon = _random_crowd(rng)
        i, j, _ = neighbour_pairs(q[:, :2], float(comm.max()) + 1.0)
        i, j, sij, sji = kernels.pairs_in_range(q[:, :2], i, j, comm, use_numba=False)
        if trial % 2:  # who sees whom at random (one at least)
            sij = rng.random(len(i)) < 0.5
            sji = ~sij | (rng.random(len(i)) < 0.5)
        inscribed = np.minimum(length, width) / 2
        exact, lb = kernels.gap_bounds(q[:, :2], i, j, sij, sji, r, inscribed, reach, horizon)
        dropped += int((~exact).sum())

        def sums(k):
            grad, seen, gap = np.zeros((n, 3)), horizon.copy(), np.full(n, np.inf)
            pd = rect_rect_distance(q[i[k], 0], q[i[k], 1], q[i[k], 2], length[i[k]],
                                    width[i[k]], q[j[k], 0], q[j[k], 1], q[j[k], 2],
                                    length[j[k]], width[j[k]])  # fmt: skip
            slope = kernels.repulsion_slope(
                pd.dist, p.k_agent, p.a_agent, p.b_agent, p.smooth_order, use_numba=False
            )
            kernels.accumulate_pairs(i[k], j[k], sij[k], sji[k], pd.dist, slope, pd.grad_i,
                                     pd.grad_j, grad, seen, gap, use_numba=False)  # fmt: skip
            close = {(a, b) for a, b, d in zip(i[k], j[k], pd.dist) if d < p.mu_m}
            return grad, seen, gap, close, pd.dist

        want, got = sums(np.ones(len(i), dtype=bool)), sums(exact)
        for w, g in zip(want[:3], got[:3]):
            np.testing.assert_array_equal(g, w)
        assert got[3] == want[3]
        assert np.all(lb <= want[4])
    assert dropped > 1000


def test_a_clusters_pair_list_holds_every_pair_its_sub_steps_need_until_it_is_refiltered():
    # kernels.drift_pairs at the positions of its filtering, then every agent moved by up to
    # half the skin (at random, and exactly half of it towards its nearest neighbour): the
    # sub-step's pairs (kernels.local_pairs) from that list are those from all the pairs,
    # over crowded random layouts of mixed sizes; and the list does leave pairs out
    from rect_platoon.core.controller import DRIFT_SKIN_M

    rng = np.random.default_rng(31)
    p = ControlParams()
    slope = np.sqrt(p.b_agent)
    dropped = 0
    for trial in range(200):
        n, q, length, width, comm, r, horizon = _random_crowd(rng)
        inscribed = np.minimum(length, width) / 2
        label = rng.integers(0, 3, n)
        i, j, _ = neighbour_pairs(q[:, :2], float(comm.max()) + 1.0)
        keep = kernels.drift_pairs(q[:, :2], i, j, label, comm, r, inscribed, slope, horizon,
                                   DRIFT_SKIN_M + 2 * kernels.BOUND_SLACK_M)  # fmt: skip
        dropped += int((~keep).sum())
        d = np.hypot(*(q[None, :, :2] - q[:, None, :2]).transpose(2, 0, 1))
        np.fill_diagonal(d, np.inf)
        nearest = q[d.argmin(axis=1), :2] - q[:, :2]
        for move in range(6):
            # at random, towards the nearest other centre, away from it (the least gaps grow)
            step = [rng.normal(size=(n, 2)), nearest, -nearest][move % 3]
            step = step / np.maximum(np.hypot(*step.T), 1e-12)[:, None]
            scale = DRIFT_SKIN_M / 2 * (rng.random(n) if move > 2 else np.ones(n))
            moved = q.copy()
            moved[:, :2] += step * scale[:, None]
            rows = (rng.random(3) < 0.7)[label]  # whole labels (a cluster shares a clock)
            want = kernels.local_pairs(moved[:, :2], i, j, rows, label, comm, r, inscribed,
                                       slope, horizon)  # fmt: skip
            got = kernels.local_pairs(moved[:, :2], i[keep], j[keep], rows, label, comm, r,
                                      inscribed, slope, horizon)  # fmt: skip
            for w, g in zip(want, got):
                np.testing.assert_array_equal(g, w)
    assert dropped > 1000


def test_a_clusters_pair_list_is_refiltered_once_an_agent_has_moved_half_its_skin():
    # four 3 x 1 m agents of one cluster in two close pairs, 1.3 m apart end to end: the
    # pairs across are out of the list; once one pair has driven 0.8 m towards the other
    # (more than half the skin, less than half the Verlet list's), the sub-step's pairs are
    # those a new list gives
    q = np.array([[0.0, 0.0, 0.0], [0.0, 1.5, 0.0], [4.3, 0.0, 0.0], [4.3, 1.5, 0.0]])
    agents = Agents(np.full(4, 3.0), np.full(4, 1.0), comm_range_m=10.0, sensing_range_m=10.0)
    formation = Formation("points", 4, points=tuple(map(tuple, q)))
    ctl = FormationController(ControlParams(), agents, formation)
    cluster, label = np.ones(4, dtype=bool), np.zeros(4, dtype=np.int64)
    horizon = np.full(4, 5.0)
    local = (cluster, cluster, label, horizon)
    before = ctl.agent_pairs(q, local=local)
    assert {(0, 2), (1, 3)}.isdisjoint(zip(before[0].tolist(), before[1].tolist()))
    moved = q.copy()
    moved[2:, 0] -= 0.8
    got = ctl.agent_pairs(moved, local=local)
    fresh = FormationController(ControlParams(), agents, formation)
    want = fresh.agent_pairs(moved, local=local)
    assert (0, 2) in zip(want[0].tolist(), want[1].tolist())
    for g, w in zip(got, want):
        np.testing.assert_array_equal(g, w)


def _dense_crowds():
    """Dense crowds: six random heaps of 6-30 agents of mixed sizes (none touching) with goals
    up to 15 m away, and a crossing of two blocks of twelve 3 x 1 m agents 0.3 m apart;
    (q0, goals, lengths, widths) each."""
    rng = np.random.default_rng(5)
    cases = []
    for _ in range(6):
        n = int(rng.integers(6, 30))
        side = float(np.sqrt(n) * rng.uniform(2.5, 4.0))
        q0 = np.column_stack([rng.uniform(0, side, (n, 2)), rng.uniform(-np.pi, np.pi, n)])
        length = rng.uniform(1.0, 6.0, n)
        width = rng.uniform(0.5, 2.0, n)
        keep = np.ones(n, dtype=bool)  # no overlap at the start: drop agents that touch
        for a in range(n):
            for b in range(a):
                if keep[a] and keep[b]:
                    d = rect_rect_distance(*q0[a], length[a], width[a], *q0[b], length[b],
                                           width[b]).dist  # fmt: skip
                    keep[a] = d > 0.05
        goal = q0[keep] + np.column_stack([rng.uniform(-15, 15, (keep.sum(), 2)),
                                           np.zeros(keep.sum())])  # fmt: skip
        cases.append((q0[keep], goal, length[keep], width[keep]))
    side = np.arange(4) * 1.3
    block = np.array([(-4.0 - 3.3 * d, y - 2.0, 0.0) for d in range(3) for y in side])
    cross = np.vstack([block, np.column_stack([-block[:, 1], block[:, 0], np.full(12, np.pi / 2)])])
    far = cross.copy()
    far[:, 0] += 20 * np.cos(cross[:, 2])
    far[:, 1] += 20 * np.sin(cross[:, 2])
    cases.append((cross, far, np.full(24, 3.0), np.full(24, 1.0)))
    return cases


def _crowd_controller(case, speed, turn, moving_mps=0.0):
    """The controller of a :func:`_dense_crowds` case: 8 m ranges, the agents' speed and turn
    limits, the goals moving at ``moving_mps`` (along y)."""
    q0, goal, length, width = case
    agents = Agents(length, width, comm_range_m=8.0, sensing_range_m=8.0,
                    max_speed_mps=speed, max_turn_rate_radps=turn)  # fmt: skip
    formation = Formation("points", len(q0), points=tuple(map(tuple, goal)),
                          speed_mps=moving_mps, heading_rad=np.pi / 2)  # fmt: skip
    return FormationController(ControlParams(), agents, formation)


def _crowd_run(case, speed, turn, steps=25, on_substep=None, moving_mps=0.0):
    """``steps`` steps of 0.1 s of a :func:`_dense_crowds` case without obstacles: each step's
    poses, sub-steps and command (repulse, clearance, agent gaps, rho)."""
    ctl = _crowd_controller(case, speed, turn, moving_mps)
    ctl.on_substep = on_substep
    q, out = case[0].copy(), []
    for k in range(steps):
        q, cmd, subs = ctl.step(0.1 * k, q, 0.1, Obstacles())
        out.append((q.copy(), subs, cmd.repulse, cmd.clearance_m, cmd.agent_gap_m, cmd.rho))
    return out


def _without_pruning(monkeypatch):
    """The controller computing every pair's exact gap, in the command and in every
    cluster's sub-step (kernels.gap_bounds and kernels.drift_pairs leaving nothing out)."""
    monkeypatch.setattr(
        kernels, "gap_bounds", lambda xy, i, *a: (np.ones(len(i), bool), np.full(len(i), -np.inf))
    )
    monkeypatch.setattr(kernels, "drift_pairs", lambda xy, i, *a: np.ones(len(i), bool))


@pytest.mark.parametrize("speed, turn", [(2.0, 1.0), (10.0, np.inf)])
def test_pruned_pairs_give_the_same_runs_bit_for_bit(monkeypatch, speed, turn):
    # whole steps of dense crowds (a crossing of 3 x 1 m blocks 0.3 m apart, and random
    # heaps of mixed sizes), with the command's and the clusters' pruning and without:
    # the same poses, sub-steps and commands, bit for bit. This covers the lazily exact
    # gaps of the clusters' edges and budgets, and the clusters' own pair lists across
    # their refilters (at 10 m/s an agent moves more than DRIFT_SKIN_M / 2 within a macro
    # step)
    cases = _dense_crowds()
    pruned = [_crowd_run(c, speed, turn) for c in cases]
    _without_pruning(monkeypatch)
    full = [_crowd_run(c, speed, turn) for c in cases]
    substeps = _assert_same_runs(pruned, full)
    assert substeps > 25 * len(cases) * 4  # the crowds did sub-step


def _assert_same_runs(runs, others) -> int:
    """Runs of :func:`_crowd_run` the same bit for bit; returns their sub-steps."""
    substeps = 0
    for a, b in zip(runs, others, strict=True):
        for sa, sb in zip(a, b, strict=True):
            assert sa[1] == sb[1]
            substeps += sa[1]
            for x, y in zip(sa[:1] + sa[2:], sb[:1] + sb[2:]):
                np.testing.assert_array_equal(x, y)
    return substeps


@pytest.mark.parametrize("speed, turn, moving", [(2.0, 1.0, 0.0), (10.0, np.inf, 0.0),
                                                (2.0, 1.0, 1.5)])  # fmt: skip
def test_the_compiled_cluster_rounds_are_the_python_loop(monkeypatch, speed, turn, moving):
    # the clusters' sub-steps as one compiled loop (kernels.cluster_rounds) and as the loop
    # of _local_command, _guard and _move: the same poses, sub-steps and commands, bit for
    # bit, and the same sub-steps seen by on_substep (each round's clocks, poses, movers;
    # the kernel then goes one round at a time). At 10 m/s the pair lists go stale within a
    # macro step: the kernel hands back for a refresh; with moving goals, the sub-steps'
    # references move on with the clocks
    cases = _dense_crowds()
    statuses = []
    compiled_rounds = kernels.cluster_rounds

    def counted(*args):
        done, status = compiled_rounds(*args)
        statuses.append(status)
        return done, status

    def traced(case):
        seen = []
        watch = lambda t, q, rows: seen.append((t.copy(), q.copy(), rows.copy()))  # noqa: E731
        return _crowd_run(case, speed, turn, on_substep=watch, moving_mps=moving), seen

    monkeypatch.setattr(kernels, "cluster_rounds", counted)
    compiled = [_crowd_run(c, speed, turn, moving_mps=moving) for c in cases]
    compiled_seen = [traced(c) for c in cases]
    assert kernels.ROUNDS_DONE in statuses and kernels.ROUNDS_MORE in statuses
    if speed > 5:
        assert kernels.ROUNDS_REFRESH in statuses
    monkeypatch.setattr(FormationController, "_compiled_rounds", lambda *a: False)
    statuses.clear()
    loop = [_crowd_run(c, speed, turn, moving_mps=moving) for c in cases]
    loop_seen = [traced(c) for c in cases]
    assert not statuses
    assert _assert_same_runs(compiled, loop) > 25 * len(cases) * 4
    _assert_same_runs([r for r, _ in compiled_seen], loop)
    for (_, a), (_, b) in zip(compiled_seen, loop_seen, strict=True):
        assert len(a) == len(b)
        for sa, sb in zip(a, b):
            for x, y in zip(sa, sb):
                np.testing.assert_array_equal(x, y)
    assert sum(len(a) for _, a in compiled_seen) > 25 * len(cases) * 4


def test_a_clusters_sub_steps_track_the_formation_where_it_is_at_their_clocks(monkeypatch):
    # in a cluster's sub-steps a tracking agent's reference is the formation's at the
    # agent's clock (the macro step's start t plus tau), not t plus the clocks' sum (until
    # stop 25 each sub-step moved the previous one's reference on by tau: it ran ahead)
    monkeypatch.setattr(FormationController, "_compiled_rounds", lambda *a: False)
    case = _dense_crowds()[-1]
    ctl = _crowd_controller(case, 2.0, 1.0, moving_mps=1.5)
    advance, local, start, checked = ctl._advance, ctl._local_command, [], []

    def at_start(t, *args):
        start.append(t)
        return advance(t, *args)

    def check(q, rows, label, macro, tau, H, *rest):
        cmd = local(q, rows, label, macro, tau, H, *rest)
        track = cmd.tracking
        want = ctl.formation.reference(0.0)[0]  # the formation at each agent's clock:
        want[:, 1] += ctl.formation.speed_mps * (start[-1] + tau)  # moving along y
        np.testing.assert_allclose(cmd.q_ref[track], want[track], rtol=0, atol=1e-9)
        checked.append(int(track.sum()))
        return cmd

    monkeypatch.setattr(ctl, "_advance", at_start)
    monkeypatch.setattr(ctl, "_local_command", check)
    q = case[0].copy()
    for k in range(10):
        q, _, _ = ctl.step(0.1 * k, q, 0.1, Obstacles())
    assert len(checked) > 20 and sum(checked) > 100


def test_the_compiled_cluster_rounds_hand_back_when_a_pair_list_is_stale(monkeypatch):
    # the kernel's own test of agent_pairs' rules: once an agent is farther than the
    # Verlet list's or the cluster list's half skin from where that list was made, it does
    # nothing and asks for a refresh; just within both, it sub-steps
    captured = []
    compiled_rounds = kernels.cluster_rounds

    def capture(*args):
        captured.append(copy.deepcopy(args))
        return compiled_rounds(*args)

    monkeypatch.setattr(kernels, "cluster_rounds", capture)
    _crowd_run(_dense_crowds()[-1], 2.0, 1.0, steps=2)
    args = list(captured[0])
    q, tau, used = args[0].copy(), args[4].copy(), args[5].copy()
    for at, radius in ((9, 10), (13, 14)):  # (positions, half skin) of each list
        for off, stale in ((1.01, True), (0.99, False)):
            trial = copy.deepcopy(args)
            trial[at] = trial[0][:, :2].copy()
            trial[at][3, 1] += off * trial[radius]
            trial[9 if at == 13 else 13] = trial[0][:, :2].copy()
            done, status = compiled_rounds(*trial)
            if stale:
                assert (done, status) == (0, kernels.ROUNDS_REFRESH)
                for got, want in ((trial[0], q), (trial[4], tau), (trial[5], used)):
                    np.testing.assert_array_equal(got, want)
            else:
                assert done >= 1  # (it may go stale later on)
                assert not np.array_equal(trial[0], q)


@pytest.mark.parametrize("order", [1, 2, 3])
def test_the_fused_pair_terms_are_the_three_calls(order):
    # kernels.pair_terms (one compiled pass) against agent_pairs_distance, repulsion_slope
    # and accumulate_pairs on the chosen pairs, bit for bit: the gaps of the chosen pairs
    # (the others' left as they were), the gradient of [29], what each sees and the least
    # gaps; crowded random layouts of mixed sizes, any subset of the pairs chosen
    if not kernels.HAVE_NUMBA:
        pytest.skip("numba is not installed")
    rng = np.random.default_rng(43 + order)
    p = ControlParams(smooth_order=order)
    close = 0
    for trial in range(120):
        n, q, length, width, comm, r, horizon = _random_crowd(rng)
        i, j, _ = neighbour_pairs(q[:, :2], float(comm.max()) + 1.0)
        i, j, sij, sji = kernels.pairs_in_range(q[:, :2], i, j, comm, use_numba=False)
        which = rng.random(len(i)) < rng.choice([0.0, 0.5, 1.0])
        start = rng.normal(size=(n, 3)), rng.uniform(0, 9, n), rng.uniform(0, 9, n)
        dist = rng.normal(size=len(i))
        got = [a.copy() for a in start] + [dist.copy()]
        kernels.pair_terms(
            q, length, width, i, j, sij, sji, which, got[3], p.k_agent, p.a_agent,
            p.b_agent, p.smooth_order, got[0], got[1], got[2],
        )  # fmt: skip
        want = [a.copy() for a in start] + [dist.copy()]
        w = which
        pd = kernels.agent_pairs_distance(q, length, width, i[w], j[w])
        slope = kernels.repulsion_slope(pd.dist, p.k_agent, p.a_agent, p.b_agent, order)
        kernels.accumulate_pairs(
            i[w], j[w], sij[w], sji[w], pd.dist, slope, pd.grad_i, pd.grad_j, *want[:3]
        )
        want[3][w] = pd.dist
        for a, b in zip(got, want):
            assert same_bits(a, b)
        close += int(np.sum(pd.dist < np.sqrt(p.b_agent)))
    assert close > 100  # the slope was not zero throughout


def test_the_compiled_law_and_guard_are_the_numpy_ones():
    # kernels.law_terms against FormationController._repulse and _law, and
    # kernels.holonomic_wants against _speeds, guard_bound and _wants, bit for bit: random
    # gradients (huge ones too), headings many turns apart and on the wrap's edge, rho 0 / 1,
    # limits and ranges of inf, clearances below the guard's floor and inf, obstacle times,
    # agents in and out of the rows
    if not kernels.HAVE_NUMBA:
        pytest.skip("numba is not installed")
    rng = np.random.default_rng(47)
    for trial in range(200):
        n = int(rng.integers(1, 30))
        length, width = rng.uniform(0.5, 12.0, n), rng.uniform(0.3, 3.0, n)
        agents = Agents(
            length, width, comm_range_m=30.0, sensing_range_m=30.0,
            max_speed_mps=np.where(rng.random(n) < 0.3, np.inf, rng.uniform(0.5, 10.0, n)),
            max_turn_rate_radps=np.where(rng.random(n) < 0.3, np.inf, rng.uniform(0.2, 3.0, n)),
        )  # fmt: skip
        params = ControlParams(push_corner_speed_mps=float(rng.choice([0.5, 10.0, np.inf])))
        ctl = FormationController(params, agents, Formation("points", n, points=((0, 0, 0),) * n))
        grad = rng.normal(scale=rng.choice([1e-6, 1.0, 1e4]), size=(n, 3))
        q = rng.normal(scale=10.0, size=(n, 3))
        q_ref = q + rng.normal(scale=rng.choice([0.01, 3.0]), size=(n, 3))
        q_ref[:, 2] = (
            q[:, 2]
            - rng.choice([np.pi, -np.pi, 3 * np.pi, 0.0, 1e3], n) * (rng.random(n) < 0.5)
            - rng.normal(size=n) * (rng.random(n) < 0.5)
        )
        q_ref_dot = rng.normal(size=(n, 3)) * (rng.random((n, 1)) < 0.5)
        rho = rng.choice([0.0, 1.0], n)
        repulse, u = ctl._repulse_and_law(grad, q, q_ref, q_ref_dot, rho)
        repulse_np = ctl._repulse(grad)
        u_np = ctl._law(q, q_ref, q_ref_dot, rho, repulse_np)
        for a, b in ((repulse, repulse_np), (u, u_np)):
            assert same_bits(a, b), trial
        rows = rng.random(n) < 0.7
        clearance = np.where(rng.random(n) < 0.1, np.inf, rng.uniform(-0.01, 2.0, n))
        obstacle_time = np.where(rng.random(n) < 0.5, np.inf, rng.uniform(0.0, 0.2, n))
        cmd = Command(
            rho, q_ref, q_ref_dot, q_ref, np.ones(n, bool), repulse, clearance,
            np.zeros(n, int), u * rng.choice([0.0, 1.0, 100.0]), obstacle_time,
            np.full(n, np.inf), np.full(n, np.inf), None,
        )  # fmt: skip
        speed, twist, bound, wants = ctl._guard(q, cmd, rows, Obstacles())
        speed_np, twist_np = ctl._speeds(q, cmd, rows, Obstacles())
        bound_np = controller_module.guard_bound(clearance, params.guard_fraction)
        wants_np = ctl._wants(bound_np, speed_np, cmd)
        assert twist is None and twist_np is None
        for a, b in ((speed, speed_np), (bound, bound_np), (wants, wants_np)):
            assert same_bits(a, b), trial


def test_the_compiled_decay_is_numpys_within_an_ulp():
    # kernels.exp_decay: the C library's exp compiled, numpy's on the numpy path
    if not kernels.HAVE_NUMBA:
        pytest.skip("numba is not installed")
    rng = np.random.default_rng(40)
    gain = np.array([1.0, 1.0, 2.5])
    h = np.concatenate([[0.0, 1e-9], rng.uniform(0, 0.5, 10_000)])
    compiled, numpy_path = kernels.exp_decay(gain, h), kernels.exp_decay(gain, h, False)
    np.testing.assert_array_max_ulp(compiled, numpy_path, maxulp=1)
    assert np.all((compiled >= 0) & (compiled <= 1)) and np.all(compiled[0] == 1.0)


def test_the_compiled_guarded_move_is_the_numpy_one(monkeypatch):
    # kernels.guarded_move compiled against its numpy path, bit for bit: random errors,
    # references, rho, sub-steps (zero ones too), repulsion, limits (inf included) and
    # bounds (negative ones too), agents in and out of the rows; and the move keeps its
    # limits and its guard. The decay is the same for both (exp_decay's compiled exp and
    # numpy's may differ by an ulp: the test above)
    if not kernels.HAVE_NUMBA:
        pytest.skip("numba is not installed")
    decay = kernels.exp_decay
    monkeypatch.setattr(kernels, "exp_decay", lambda gain, h, use_numba=True: decay(gain, h))
    rng = np.random.default_rng(41)
    for trial in range(300):
        n = int(rng.integers(1, 40))
        err = rng.normal(scale=rng.choice([0.01, 1.0, 100.0]), size=(n, 3))
        gain = np.array([1.0, 1.0, rng.uniform(0.1, 3.0)])
        tracking = rng.random(n) < 0.5
        ref_rate = rng.normal(size=(n, 3))
        rho = rng.choice([0.0, 1.0], n)
        h = rng.uniform(0, 0.05, n) * (rng.random(n) < 0.9)
        repulse = rng.normal(scale=rng.choice([0.1, 10.0, 300.0]), size=(n, 3))
        speed = np.where(rng.random(n) < 0.2, np.inf, rng.uniform(0.5, 10.0, n))
        turn = np.where(rng.random(n) < 0.3, np.inf, rng.uniform(0.2, 3.0, n))
        bound = rng.uniform(-0.01, 0.2, n)
        r = rng.uniform(0.3, 6.0, n)
        rows = rng.random(n) < 0.8
        args = (err, gain, tracking, ref_rate, rho, h, repulse, speed, turn, bound, r, rows)
        dq, s = kernels.guarded_move(*args)
        dq_np, s_np = kernels.guarded_move(*args, use_numba=False)
        assert same_bits(dq, dq_np)
        assert same_bits(s, s_np)
        assert np.all(s <= np.maximum(bound, 0.0)) and np.all(dq[~rows] == 0)
        moving = h > 0  # (inf x 0: a zero sub-step moves nothing)
        assert np.all(dq[~moving] == 0)
        reach, turned = speed[moving] * h[moving], turn[moving] * h[moving]
        assert np.all(np.hypot(dq[moving, 0], dq[moving, 1]) <= reach * (1 + 1e-12))
        assert np.all(np.abs(dq[moving, 2]) <= turned)
