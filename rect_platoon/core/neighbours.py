"""Who can see whom: neighbour and obstacle candidates in about N log N (k-d trees; every pair
at once where there are few).

Nothing here builds an N x N (or N x M) array: scipy's cKDTree returns only the pairs within a
distance. (A compiled cell list was measured too: 0.36 ms against the tree's 0.43 ms for 1000
agents, not worth its code.) The pairs come back sorted (agent-major, then partner), so every
sum over them runs in a fixed order whatever the tree does inside.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from . import kernels

# Choice: up to this many agent-obstacle pairs the candidates are found by testing every pair
# (measured: 4 cars and 90 vehicles in fokr_bs_demo, two k-d trees cost more than the test)
BRUTE_FORCE_PAIRS = 4096


def neighbour_pairs(xy: np.ndarray, radius_m: float):
    """All pairs (i < j) of points within ``radius_m`` of each other, and their distances.

    Returns (i, j, d), sorted by i, then j.
    """
    n = len(xy)
    if n < 2:
        empty = np.zeros(0, dtype=np.int64)
        return empty, empty, np.zeros(0)
    pairs = _tree(xy).query_pairs(radius_m, output_type="ndarray")
    i, j = pairs[:, 0].astype(np.int64), pairs[:, 1].astype(np.int64)
    if not len(i):
        empty = np.zeros(0, dtype=np.int64)
        return empty, empty, np.zeros(0)
    order = np.argsort(i * n + j)  # query_pairs gives i < j
    i, j = i[order], j[order]
    d = np.hypot(xy[j, 0] - xy[i, 0], xy[j, 1] - xy[i, 1])
    return i, j, d


def obstacle_candidates(q: np.ndarray, reach_m: np.ndarray, obstacles: np.ndarray, rects: bool):
    """(agent, obstacle) index pairs that may be within each agent's reach: a superset of
    those whose nearest point is within ``reach_m[agent]`` of the agent's centre.

    ``obstacles``: rows x, y, heading, length, width (``rects``) or x, y, radius. An obstacle
    is no nearer than its centre distance less its bounding radius. Sorted agent-major.
    """
    if rects:
        bound = np.hypot(obstacles[:, 3], obstacles[:, 4]) / 2
    else:
        bound = obstacles[:, 2]
    if len(q) * len(obstacles) <= BRUTE_FORCE_PAIRS:
        # few agents or few obstacles (a platoon in a street): every pair at once is cheaper
        # than two trees; the same test, so the same pairs, already agent-major
        if kernels.HAVE_NUMBA:  # one compiled loop (about ten numpy calls otherwise)
            return kernels.within_reach(q, reach_m, obstacles, bound)
        dx = q[:, None, 0] - obstacles[None, :, 0]
        dy = q[:, None, 1] - obstacles[None, :, 1]
        ai, ok = np.nonzero(np.sqrt(dx * dx + dy * dy) <= reach_m[:, None] + bound[None, :])
        return ai.astype(np.int64), ok.astype(np.int64)
    cut = float(reach_m.max() + bound.max())
    found = _tree(q[:, :2]).sparse_distance_matrix(
        _tree(obstacles[:, :2]), cut, output_type="ndarray"
    )
    ai, ok, d = found["i"].astype(np.int64), found["j"].astype(np.int64), found["v"]
    keep = d <= reach_m[ai] + bound[ok]
    ai, ok = ai[keep], ok[keep]
    order = np.argsort(ai * len(obstacles) + ok)
    return ai[order], ok[order]


def _tree(xy) -> cKDTree:
    # rebuilt every step, so built the quick way (no balancing, no node compaction)
    return cKDTree(xy, balanced_tree=False, compact_nodes=False)
