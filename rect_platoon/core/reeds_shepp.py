"""The shortest paths of a car that may drive forwards and backwards (Reeds and Shepp), for
many start and goal poses at once.

Reeds, J. A. and Shepp, L. A., "Optimal paths for a car that goes both forwards and
backwards", Pacific J. Math. 145(2), 1990. A car whose rear axle moves at unit speed either
way with curvature at most 1/R (no slip, no turn on the spot) has, between any two poses, a
shortest path among 48 words of at most five pieces: arcs of radius R (L left, R right) and
straight pieces (S), with at most two changes of direction (cusps). The formulas are the
paper's Section 8 (numbered as there), in the normalised frame R = 1 where the start is
(0, 0, 0) and the goal (x, y, phi). Each formula gives a word's piece lengths (t, u, v),
signed: positive forwards, negative backwards; the other words follow by the paper's three
symmetries: time flip (x, y, phi) -> (-x, y, -phi) negates the lengths, reflection
(x, -y, -phi) swaps L and R, and going backwards along the word (x cos phi + y sin phi,
x sin phi - y cos phi, phi) reverses the pieces' order.

:func:`shortest` returns, for each pose pair, the pieces of the shortest word: their signed
lengths in metres and their curvatures (``vehicle.arc_motion`` with a wheelbase of 0 drives a
rear-axle pose along them). Pure numpy; every formula works on arrays.
"""

from __future__ import annotations

import numpy as np

from .potentials import wrap_angle

_TOL = 1e-10  # a formula's sign conditions, with round-off
_LIVE_M = 1e-9  # a piece shorter than this (in the units given) has no length
_HALF_PI = 0.5 * np.pi


def _polar(x, y):
    return np.hypot(x, y), np.arctan2(y, x)


def _tau_omega(u, v, xi, eta, phi):
    delta = wrap_angle(u - v)
    a = np.sin(u) - np.sin(delta)
    b = np.cos(u) - np.cos(delta) - 1.0
    t1 = np.arctan2(eta * a - xi * b, xi * a + eta * b)
    t2 = 2.0 * (np.cos(delta) - np.cos(v) - np.cos(u)) + 3.0
    tau = np.where(t2 < 0.0, wrap_angle(t1 + np.pi), wrap_angle(t1))
    return tau, wrap_angle(tau - u + v - phi)


# Each formula: (x, y, phi) arrays -> (t, u, v, ok). ------------------------------------------


def _lsl(x, y, phi):  # 8.1: L+ S+ L+
    u, t = _polar(x - np.sin(phi), y - 1.0 + np.cos(phi))
    v = wrap_angle(phi - t)
    return t, u, v, (t >= -_TOL) & (v >= -_TOL)


def _lsr(x, y, phi):  # 8.2: L+ S+ R+
    u1, t1 = _polar(x + np.sin(phi), y - 1.0 - np.cos(phi))
    ok = u1 * u1 >= 4.0
    u = np.sqrt(np.maximum(u1 * u1 - 4.0, 0.0))
    t = wrap_angle(t1 + np.arctan2(2.0, u))
    v = wrap_angle(t - phi)
    return t, u, v, ok & (t >= -_TOL) & (v >= -_TOL)


def _lrl(x, y, phi):  # 8.3: L+ R- L
    u1, theta = _polar(x - np.sin(phi), y - 1.0 + np.cos(phi))
    ok = u1 <= 4.0
    u = -2.0 * np.arcsin(np.minimum(0.25 * u1, 1.0))
    t = wrap_angle(theta + 0.5 * u + np.pi)
    v = wrap_angle(phi - t + u)
    return t, u, v, ok & (t >= -_TOL) & (u <= _TOL)


def _lrlr_a(x, y, phi):  # 8.7: L+ R+ L- R-
    xi, eta = x + np.sin(phi), y - 1.0 - np.cos(phi)
    rho = 0.25 * (2.0 + np.hypot(xi, eta))
    ok = rho <= 1.0
    u = np.arccos(np.minimum(rho, 1.0))
    t, v = _tau_omega(u, -u, xi, eta, phi)
    return t, u, v, ok & (t >= -_TOL) & (v <= _TOL)


def _lrlr_b(x, y, phi):  # 8.8: L+ R- L- R+
    xi, eta = x + np.sin(phi), y - 1.0 - np.cos(phi)
    rho = (20.0 - xi * xi - eta * eta) / 16.0
    ok = (rho >= 0.0) & (rho <= 1.0)
    u = -np.arccos(np.clip(rho, 0.0, 1.0))
    ok &= u >= -_HALF_PI
    t, v = _tau_omega(u, u, xi, eta, phi)
    return t, u, v, ok & (t >= -_TOL) & (v >= -_TOL)


def _lrsl(x, y, phi):  # 8.9: L+ R-(pi/2) S- L-
    rho, theta = _polar(x - np.sin(phi), y - 1.0 + np.cos(phi))
    ok = rho >= 2.0
    r = np.sqrt(np.maximum(rho * rho - 4.0, 0.0))
    u = 2.0 - r
    t = wrap_angle(theta + np.arctan2(r, -2.0))
    v = wrap_angle(phi - _HALF_PI - t)
    return t, u, v, ok & (t >= -_TOL) & (u <= _TOL) & (v <= _TOL)


def _lrsr(x, y, phi):  # 8.10: L+ R-(pi/2) S- R-
    xi, eta = x + np.sin(phi), y - 1.0 - np.cos(phi)
    rho, theta = _polar(-eta, xi)
    ok = rho >= 2.0
    t = theta
    u = 2.0 - rho
    v = wrap_angle(t + _HALF_PI - phi)
    return t, u, v, ok & (t >= -_TOL) & (u <= _TOL) & (v <= _TOL)


def _lrslr(x, y, phi):  # 8.11: L+ R-(pi/2) S- L-(pi/2) R+
    xi, eta = x + np.sin(phi), y - 1.0 - np.cos(phi)
    rho, _ = _polar(xi, eta)
    ok = rho >= 2.0
    u = 4.0 - np.sqrt(np.maximum(rho * rho - 4.0, 0.0))
    t = wrap_angle(np.arctan2((4.0 - u) * xi - 2.0 * eta, -2.0 * xi + (u - 4.0) * eta))
    v = wrap_angle(t - phi)
    return t, u, v, ok & (u <= _TOL) & (t >= -_TOL) & (v >= -_TOL)


# The words: formula, curvature signs of its pieces (+1 L, -1 R, 0 S), and how (t, u, v) make
# the pieces' lengths; None: a fixed quarter turn (-pi/2, negated by the time flip).
_WORDS = (
    (_lsl, (1, 0, 1), ("t", "u", "v"), False),
    (_lsr, (1, 0, -1), ("t", "u", "v"), False),
    (_lrl, (1, -1, 1), ("t", "u", "v"), True),
    (_lrlr_a, (1, -1, 1, -1), ("t", "u", "-u", "v"), False),
    (_lrlr_b, (1, -1, 1, -1), ("t", "u", "u", "v"), False),
    (_lrsl, (1, -1, 0, 1), ("t", None, "u", "v"), True),
    (_lrsr, (1, -1, 0, -1), ("t", None, "u", "v"), True),
    (_lrslr, (1, -1, 0, 1, -1), ("t", None, "u", None, "v"), False),
)
PIECES = 5  # the most pieces of any word


def _candidates(x, y, phi):
    """Every word's pieces for normalised goals (x, y, phi) (n,): lengths (n, m, 5), signed,
    and curvature signs (n, m, 5), m the number of words tried; infeasible words get inf."""
    n = len(x)
    xb = x * np.cos(phi) + y * np.sin(phi)
    yb = x * np.sin(phi) - y * np.cos(phi)
    lengths, signs = [], []
    for formula, curv, recipe, backwards in _WORDS:
        goals = [(x, y, False)] + ([(xb, yb, True)] if backwards else [])
        for gx, gy, back in goals:
            for flip in (False, True):
                for mirror in (False, True):
                    ax = -gx if flip else gx
                    ay = -gy if mirror else gy
                    aphi = phi if flip == mirror else -phi
                    t, u, v, ok = formula(ax, ay, aphi)
                    part = {"t": t, "u": u, "v": v, "-u": -u}
                    seg = np.zeros((n, PIECES))
                    sgn = np.zeros(PIECES)
                    for k, (c, name) in enumerate(zip(curv, recipe)):
                        seg[:, k] = -_HALF_PI if name is None else part[name]
                        sgn[k] = c
                    count = len(curv)
                    if flip:
                        seg = -seg
                    if mirror:
                        sgn = -sgn
                    if back:
                        seg[:, :count] = seg[:, :count][:, ::-1]
                        sgn[:count] = sgn[:count][::-1]
                    seg[~ok] = np.inf
                    lengths.append(seg)
                    signs.append(np.broadcast_to(sgn, (n, PIECES)))
    return np.stack(lengths, axis=1), np.stack(signs, axis=1)


def shortest(start, goal, radius_m, cusp_cost_m=0.0, direction=0, free_m=None):
    """The shortest Reeds-Shepp paths from rear-axle poses ``start`` (n, 3) to ``goal``
    (n, 3), least turning radius ``radius_m`` (n,). Returns the pieces' signed lengths (n, 5)
    in metres (positive forwards; unused pieces 0) and their curvatures (n, 5) in 1/m.

    ``cusp_cost_m`` (n,) adds that many metres to a path for each change of direction, and
    ``direction`` (n,) (+1 forwards, -1 backwards, 0 standing) counts one more for a path
    whose first piece goes against the way the car already moves: the shortest path in time
    rather than length, where a change of gear costs time (0: Reeds and Shepp's own).
    ``free_m`` (n, 2): the free way ahead of the car and behind it (m, inf for a way that
    counts as free); a path whose first run (up to its first change of direction) is longer
    than the free way it drives into is taken only where every path's is."""
    start = np.asarray(start, dtype=float)
    goal = np.asarray(goal, dtype=float)
    n = len(start)
    radius = np.broadcast_to(np.asarray(radius_m, dtype=float), (n,))
    d = goal[:, :2] - start[:, :2]
    c, s = np.cos(start[:, 2]), np.sin(start[:, 2])
    x = (c * d[:, 0] + s * d[:, 1]) / radius
    y = (-s * d[:, 0] + c * d[:, 1]) / radius
    phi = wrap_angle(goal[:, 2] - start[:, 2])
    seg, sgn = _candidates(x, y, phi)
    total = np.abs(seg).sum(axis=2)
    cusp = np.broadcast_to(np.asarray(cusp_cost_m, dtype=float), (n,)) / radius
    if np.any(cusp > 0) or free_m is not None:
        runs, _ = _runs(seg * radius[:, None, None])
    if np.any(cusp > 0):
        # a cusp between two runs; and setting off against ``direction``
        way = np.broadcast_to(np.asarray(direction, dtype=float), (n,))[:, None]
        changes = (runs[..., 1:] != 0).sum(axis=2) + (runs[..., 0] * way < 0)
        total = total + cusp[:, None] * changes
    if free_m is not None:
        # each run against the free way it drives into, reckoned along a straight line: the
        # runs before it moved the car towards or away from what blocks that way
        moved = np.cumsum(runs, axis=-1) - runs  # forwards so far, before each run
        free = np.asarray(free_m, dtype=float)[:, None, None, :]
        room = np.where(runs >= 0, free[..., 0] - moved, free[..., 1] + moved)
        blocked = np.any(np.abs(runs) > np.maximum(room, 0.0), axis=-1)
        total = total + np.where(blocked, 1e6, 0.0)
    best = np.argmin(total, axis=1)
    rows = np.arange(n)
    seg, sgn = seg[rows, best], sgn[rows, best]
    seg = np.where(np.isfinite(seg), seg, 0.0)  # (a path always exists; guard round-off)
    return seg * radius[:, None], sgn / radius[:, None]


def first_run(lengths_m, curvatures_1pm):
    """The first piece of each path (..., 5) that has a length: its curvature (...), and the
    signed distance (...) driven before the path's first change of direction (the pieces
    that follow it in the same direction count too)."""
    runs, run_no = _runs(lengths_m)
    live = np.abs(np.where(np.isfinite(lengths_m), lengths_m, 0.0)) > _LIVE_M
    k0 = np.argmax(live, axis=-1)[..., None]
    kappa = np.take_along_axis(np.asarray(curvatures_1pm, dtype=float), k0, axis=-1)[..., 0]
    return np.where(live.any(axis=-1), kappa, 0.0), runs[..., 0]


def _runs(lengths_m):
    """Each path's runs (..., 5): the signed lengths driven in one direction between its
    changes of direction (pieces without length go the way of their neighbours; unused runs
    0), and the run each piece belongs to (..., 5): 0 the first, 1 the second, ..."""
    lengths_m = np.where(np.isfinite(lengths_m), lengths_m, 0.0)
    way = np.where(np.abs(lengths_m) > _LIVE_M, np.sign(lengths_m), 0.0)
    for k in range(1, PIECES):  # a piece without length goes the way of the one before
        way[..., k] = np.where(way[..., k] == 0, way[..., k - 1], way[..., k])
    lead = way[..., :1]
    for k in range(1, PIECES):  # (and of the first live one, if it leads)
        lead = np.where(lead == 0, way[..., k : k + 1], lead)
    way = np.where(way == 0, lead, way)
    change = np.concatenate([np.zeros_like(way[..., :1]), way[..., 1:] != way[..., :-1]], axis=-1)
    run_no = np.cumsum(change, axis=-1)
    runs = np.stack(
        [np.where(run_no == k, lengths_m, 0.0).sum(axis=-1) for k in range(PIECES)], axis=-1
    )
    return runs, run_no


def curvature_ahead(lengths_m, curvatures_1pm, look_m):
    """The mean curvature (n,) of each path over its first ``look_m`` (n,) metres, within
    its first run: what a car that holds one curvature over a sub-step of that length should
    hold (a piece shorter than the sub-step does not steer it for all of it)."""
    _, run_no = _runs(lengths_m)
    a = np.where(run_no == 0, np.abs(np.where(np.isfinite(lengths_m), lengths_m, 0.0)), 0.0)
    before = np.cumsum(a, axis=-1) - a
    take = np.clip(np.asarray(look_m, dtype=float)[..., None] - before, 0.0, a)
    total = take.sum(axis=-1)
    mean = np.divide((take * curvatures_1pm).sum(axis=-1), total,
                     out=np.zeros_like(total), where=total > 0)  # fmt: skip
    return np.where(total > 0, mean, first_run(lengths_m, curvatures_1pm)[0])
