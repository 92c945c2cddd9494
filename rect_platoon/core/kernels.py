"""Compiled (numba) versions of the hot pair geometry, and the switch between them and numpy.

The numpy functions of :mod:`rect_platoon.core.geometry` are the reference; the kernels here
compute the same thing pair by pair in one compiled loop (same formulas, same tie-breaks), and
``tests/test_kernels.py`` holds the two to 1e-9. :func:`pair_distance` picks the kernel when
numba is importable and ``use_numba`` is true.
"""

from __future__ import annotations

import math

import numpy as np

from .geometry import PairDistance, point_rect, rect_circle_distance, rect_rect_distance
from .potentials import _step_coefficients, repulsion

try:
    import numba

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover - numba is a dependency; this keeps the core importable
    HAVE_NUMBA = False


def _contiguous(a, dtype=np.float64):
    """``a`` as a C-contiguous, writable array of ``dtype``: one compiled version of a kernel
    per argument (numba types a read-only array, a broadcast view say, as another layout,
    and would compile or load a second version mid-run)."""
    a = np.ascontiguousarray(a, dtype=dtype)
    return a if a.flags.writeable else a.copy()


def _f64(a):
    """``a`` as a C-contiguous, writable float64 array (:func:`_contiguous`)."""
    return _contiguous(a)


def _point_rect2(px, py, x, y, c, s, hb, ha):
    """point_rect of geometry.py for one point and one rectangle (cos, sin given), without
    its square root: (squared distance, closest point, offset from it in the body frame)."""
    dx, dy = px - x, py - y
    lx, ly = c * dx + s * dy, -s * dx + c * dy
    qx = min(max(lx, -hb), hb)
    qy = min(max(ly, -ha), ha)
    fx, fy = lx - qx, ly - qy
    return fx * fx + fy * fy, x + c * qx - s * qy, y + s * qx + c * qy, fx, fy


def _vertex(x, y, c, s, hb, ha, v):
    """Vertex v (0-3: front-left, front-right, rear-right, rear-left) of a rectangle with
    half-length hb and half-width ha (heading as cos, sin), the order of geometry.vertices."""
    hb = hb * (1.0 if v < 2 else -1.0)
    ha = ha * (1.0 if v == 0 or v == 3 else -1.0)
    return x + hb * c - ha * s, y + hb * s + ha * c


def _edge_normal(axis, ci, si, cj, sj):
    """The separating-axis candidates of two rectangles (headings as cos, sin): i's two axes,
    then j's."""
    if axis == 0:
        return ci, si
    if axis == 1:
        return -si, ci
    if axis == 2:
        return cj, sj
    return -sj, cj


def _half_extent(b, a, c, s, ax, ay):
    return b / 2 * abs(c * ax + s * ay) + a / 2 * abs(-s * ax + c * ay)


def _rect_rect(xi, yi, ci, si, bi, ai, xj, yj, cj, sj, bj, aj, out, k):
    """rect_rect_distance of geometry.py for pair k (headings as cos, sin): out[k] = dist,
    grad_i (3), grad_j (3)."""
    best = math.inf
    best_side = 0
    fx = fy = wix = wiy = wjx = wjy = 0.0
    # vertices of i against j (indices 0-3), then of j against i (4-7); the first minimum
    # wins, as np.argmin does; squared distances order the same way
    for side in range(2):
        for v in range(4):
            if side == 0:
                vx, vy = _vertex(xi, yi, ci, si, bi / 2, ai / 2, v)
                d2, cx, cy, gx, gy = _point_rect2(vx, vy, xj, yj, cj, sj, bj / 2, aj / 2)
            else:
                vx, vy = _vertex(xj, yj, cj, sj, bj / 2, aj / 2, v)
                d2, cx, cy, gx, gy = _point_rect2(vx, vy, xi, yi, ci, si, bi / 2, ai / 2)
            if d2 < best:
                best, best_side, fx, fy = d2, side, gx, gy
                if side == 0:
                    wix, wiy, wjx, wjy = vx, vy, cx, cy
                else:
                    wix, wiy, wjx, wjy = cx, cy, vx, vy
    dist = math.sqrt(best)
    # the unit vector from j towards i, in the world frame (body frame of the rectangle the
    # winning vertex was tested against)
    c, s = (cj, sj) if best_side == 0 else (ci, si)
    if dist > 0:
        ux, uy = fx / dist, fy / dist
    else:
        ux, uy = 0.0, 0.0
    nx, ny = c * ux - s * uy, s * ux + c * uy
    if best_side == 1:
        nx, ny = -nx, -ny
    dx, dy = xj - xi, yj - yi
    sep = -math.inf
    for axis in range(4):
        ax, ay = _edge_normal(axis, ci, si, cj, sj)
        sp = (
            abs(dx * ax + dy * ay)
            - _half_extent(bi, ai, ci, si, ax, ay)
            - _half_extent(bj, aj, cj, sj, ax, ay)
        )
        sep = max(sep, sp)
    if sep <= 0:  # overlap: minus the penetration depth, pushed along the centre line
        dist = sep
        cx, cy = xi - xj, yi - yj
        cn = math.sqrt(cx * cx + cy * cy)
        if cn > 0:
            nx, ny = cx / cn, cy / cn
        else:
            nx, ny = 1.0, 0.0
        wix, wiy, wjx, wjy = xi, yi, xj, yj
    out[k, 0] = dist
    out[k, 1] = nx
    out[k, 2] = ny
    out[k, 3] = -nx * (wiy - yi) + ny * (wix - xi)
    out[k, 4] = -nx
    out[k, 5] = -ny
    out[k, 6] = nx * (wjy - yj) - ny * (wjx - xj)


def _rect_rect_all(xi, yi, pi, bi, ai, xj, yj, pj, bj, aj):
    n = xi.shape[0]
    out = np.empty((n, 7))
    for k in range(n):
        ci, si, cj, sj = math.cos(pi[k]), math.sin(pi[k]), math.cos(pj[k]), math.sin(pj[k])
        _rect_rect(xi[k], yi[k], ci, si, bi[k], ai[k], xj[k], yj[k], cj, sj, bj[k], aj[k], out, k)
    return out


def _least_gaps(cx, cy, phi, b, a, x, y, p, bj, aj):
    """The least gap of each rectangle (cx[k], cy[k], phi, b, a) to the rectangles (x, y, p,
    bj, aj): rect_rect_distance's min over them, each cos and sin taken once."""
    out = np.empty((1, 7))
    least = np.full(cx.shape[0], np.inf)
    ci, si = math.cos(phi), math.sin(phi)
    cj, sj = np.empty(x.shape[0]), np.empty(x.shape[0])
    for o in range(x.shape[0]):
        cj[o], sj[o] = math.cos(p[o]), math.sin(p[o])
    for k in range(cx.shape[0]):
        for o in range(x.shape[0]):
            _rect_rect(cx[k], cy[k], ci, si, b, a, x[o], y[o], cj[o], sj[o], bj[o], aj[o], out, 0)
            least[k] = min(least[k], out[0, 0])
    return least


def least_gaps(cx, cy, phi, length, width, x, y, p, lengths, widths, use_numba=True):
    """The least gap of each of the rectangles at (cx[k], cy[k]) with one heading phi and one
    size (length, width) to the rectangles (x, y, p, lengths, widths) (n,): (k,), inf where
    there are none. Compiled when numba is there (the numpy path: rect_rect_distance of every
    pair, then the least)."""
    cx, cy = np.asarray(cx, dtype=np.float64), np.asarray(cy, dtype=np.float64)
    if not len(x):
        return np.full(len(cx), np.inf)
    if not (use_numba and HAVE_NUMBA):
        d = rect_rect_distance(cx[:, None], cy[:, None], phi, length, width, x, y, p, lengths,
                               widths).dist  # fmt: skip
        return d.min(axis=1)
    return _least_gaps(
        cx, cy, float(phi), float(length), float(width),
        *(np.ascontiguousarray(v, dtype=np.float64) for v in (x, y, p, lengths, widths)),
    )  # fmt: skip


def _point_rect_dists(px, py, o):
    """geometry.point_rect(px, py, *o.T).dist: the points (m,) against the rectangles o
    (m, 5), the same operations (_point_rect2's, then hypot as numpy's point_rect)."""
    m = px.shape[0]
    out = np.empty(m)
    for k in range(m):
        c, s = math.cos(o[k, 2]), math.sin(o[k, 2])
        _, _, _, fx, fy = _point_rect2(
            px[k], py[k], o[k, 0], o[k, 1], c, s, o[k, 3] / 2, o[k, 4] / 2
        )
        out[k] = math.hypot(fx, fy)
    return out


def point_rect_dists(px, py, o, use_numba=True):
    """geometry.point_rect(px, py, *o.T).dist, compiled (about 50 us a call of numpy on the
    few pairs of a co-simulation step, a microsecond compiled; tests/test_geometry.py checks
    the two bit for bit)."""
    if not (use_numba and HAVE_NUMBA):
        return point_rect(px, py, *np.asarray(o, dtype=float).T).dist
    return _point_rect_dists(_f64(px), _f64(py), _f64(np.asarray(o, dtype=float).reshape(-1, 5)))


def rect_rect_rows(x, y, phi, length, width, rects, use_numba=True) -> PairDistance:
    """pair_distance of the rectangles (m,) against the rectangles ``rects`` (m, 5), row by
    row: the same kernel, without pair_distance's broadcasting (about 30 us of a
    co-simulation step's few pairs; this about 5)."""
    rects = np.asarray(rects, dtype=float).reshape(-1, 5)
    if not (use_numba and HAVE_NUMBA):
        return rect_rect_distance(x, y, phi, length, width, *rects.T)
    out = _rect_rect_all(
        _f64(x), _f64(y), _f64(phi), _f64(length), _f64(width),
        *(_f64(rects[:, c]) for c in range(5)),
    )  # fmt: skip
    return PairDistance(np.ascontiguousarray(out[:, 0]), out[:, 1:4], out[:, 4:7])


def _rect_circle_rows(x, y, phi, b, a, circles):
    m = x.shape[0]
    out = np.empty((m, 7))
    for k in range(m):
        cx, cy = circles[k, 0], circles[k, 1]
        c, s = math.cos(phi[k]), math.sin(phi[k])
        _, pcx, pcy, fx, fy = _point_rect2(cx, cy, x[k], y[k], c, s, b[k] / 2, a[k] / 2)
        dist = math.hypot(fx, fy)  # geometry's point_rect: hypot, not _point_rect2's square
        ux, uy = (fx / dist, fy / dist) if dist > 0 else (0.0, 0.0)
        nx, ny = -(c * ux - s * uy), -(s * ux + c * uy)
        if dist <= 0:  # the centre inside: away from the rectangle's centre
            ex, ey = x[k] - cx, y[k] - cy
            dn = math.hypot(ex, ey)
            safe = dn if dn > 0 else 1.0
            nx = ex / safe if dn > 0 else 1.0
            ny = ey / safe
        out[k, 0] = dist - circles[k, 2]
        out[k, 1], out[k, 2] = nx, ny
        out[k, 3] = -nx * (pcy - y[k]) + ny * (pcx - x[k])
        out[k, 4], out[k, 5], out[k, 6] = -nx, -ny, 0.0
    return out


def rect_circle_rows(x, y, phi, length, width, circles, use_numba=True) -> PairDistance:
    """geometry.rect_circle_distance(x, y, phi, length, width, *circles.T) for the rectangles
    (m,) against the circles (m, 3), compiled: the same operations, one pair at a time (about
    100 us a call of numpy on the few pairs of a co-simulation step; tests/test_geometry.py
    checks the two bit for bit)."""
    if not (use_numba and HAVE_NUMBA):
        return rect_circle_distance(x, y, phi, length, width, *np.asarray(circles, float).T)
    out = _rect_circle_rows(
        _f64(x), _f64(y), _f64(phi), _f64(length), _f64(width),
        _f64(np.asarray(circles, dtype=float).reshape(-1, 3)),
    )  # fmt: skip
    return PairDistance(np.ascontiguousarray(out[:, 0]), out[:, 1:4], out[:, 4:7])


def _rect_rect_pairs(x, y, phi, b, a, ii, jj):
    """Pairs (ii[k], jj[k]) of one set of rectangles; each cos and sin is taken once."""
    c, s = np.cos(phi), np.sin(phi)
    out = np.empty((ii.shape[0], 7))
    for k in range(ii.shape[0]):
        i, j = ii[k], jj[k]
        _rect_rect(x[i], y[i], c[i], s[i], b[i], a[i], x[j], y[j], c[j], s[j], b[j], a[j], out, k)
    return out


def _accumulate(i, j, sees_ij, sees_ji, dist, dbeta, gi, gj, grad, clearance, gap):
    """grad[i] += dbeta gi where i sees j, grad[j] += dbeta gj where j sees i, in pair order;
    clearance = the least gap each agent sees; gap = the least gap of each agent's pairs."""
    for k in range(i.shape[0]):
        gap[i[k]] = min(gap[i[k]], dist[k])
        gap[j[k]] = min(gap[j[k]], dist[k])
    for k in range(i.shape[0]):
        if sees_ij[k]:
            a = i[k]
            for c in range(3):
                grad[a, c] += dbeta[k] * gi[k, c]
            clearance[a] = min(clearance[a], dist[k])
    for k in range(i.shape[0]):
        if sees_ji[k]:
            b = j[k]
            for c in range(3):
                grad[b, c] += dbeta[k] * gj[k, c]
            clearance[b] = min(clearance[b], dist[k])


def accumulate_pairs(
    i, j, sees_ij, sees_ji, dist, dbeta, gi, gj, grad, clearance, gap, use_numba=True
):
    """Each agent's share of the pair terms (in place): the gradient of [29], the least gap it
    sees (its clearance), and the least gap of all its pairs (what is recorded).

    The numpy path sums with np.add.at in the same order (i-side for all pairs, then j-side).
    """
    if use_numba and HAVE_NUMBA:
        _accumulate(i, j, sees_ij, sees_ji, dist, dbeta, gi, gj, grad, clearance, gap)
        return
    np.minimum.at(gap, i, dist)
    np.minimum.at(gap, j, dist)
    np.add.at(grad, i[sees_ij], (dbeta[:, None] * gi)[sees_ij])
    np.add.at(grad, j[sees_ji], (dbeta[:, None] * gj)[sees_ji])
    np.minimum.at(clearance, i[sees_ij], dist[sees_ij])
    np.minimum.at(clearance, j[sees_ji], dist[sees_ji])


# ----- scalar geometry for Algorithm 1 (one shape at a time; core/avoidance.py) --------------
def point_rect_dist1(px, py, x, y, phi, length, width):
    """point_rect(...).dist of geometry.py for one point and one rectangle."""
    d2 = _point_rect2(px, py, x, y, math.cos(phi), math.sin(phi), length / 2, width / 2)[0]
    return math.sqrt(d2)


def _point_segment1(px, py, p0x, p0y, sx, sy, ss):
    t = ((px - p0x) * sx + (py - p0y) * sy) / (ss if ss > 0 else 1.0)
    t = min(max(t, 0.0), 1.0)
    return math.hypot(p0x + t * sx - px, p0y + t * sy - py)


def segment_rect_dist1(p0x, p0y, p1x, p1y, x, y, phi, length, width):
    """segment_rect_distance of geometry.py for one segment and one rectangle."""
    c, s = math.cos(phi), math.sin(phi)
    hb, ha = length / 2, width / 2
    best = min(
        math.sqrt(_point_rect2(p0x, p0y, x, y, c, s, hb, ha)[0]),
        math.sqrt(_point_rect2(p1x, p1y, x, y, c, s, hb, ha)[0]),
    )
    sx, sy = p1x - p0x, p1y - p0y
    ss = sx * sx + sy * sy
    for v in range(4):
        vx, vy = _vertex(x, y, c, s, hb, ha, v)
        best = min(best, _point_segment1(vx, vy, p0x, p0y, sx, sy, ss))
    # crossing: the segment in the body frame against the box (Liang-Barsky)
    dx0, dy0, dx1, dy1 = p0x - x, p0y - y, p1x - x, p1y - y
    lx0, ly0 = c * dx0 + s * dy0, -s * dx0 + c * dy0
    lx1, ly1 = c * dx1 + s * dy1, -s * dx1 + c * dy1
    t0, t1 = 0.0, 1.0
    for axis in range(2):
        p0, d, h = (lx0, lx1 - lx0, hb) if axis == 0 else (ly0, ly1 - ly0, ha)
        if d == 0:
            if abs(p0) > h:
                return best
            continue
        ta, tb = (-h - p0) / d, (h - p0) / d
        t0 = max(t0, min(ta, tb))
        t1 = min(t1, max(ta, tb))
    return 0.0 if t0 <= t1 else best


def sweep_separation1(x, y, phi, length, width, dx, dy, ox, oy, ophi, olength, owidth):
    """sweep_separation of geometry.py (the same axes in the same order)."""
    c, s = math.cos(phi), math.sin(phi)
    oc, os_ = math.cos(ophi), math.sin(ophi)
    norm = math.hypot(dx, dy)
    best = -math.inf
    for k in range(5):
        if k < 4:
            ax, ay = _edge_normal(k, c, s, oc, os_)
        elif norm > 0:
            ax, ay = -dy / norm, dx / norm
        else:
            break
        centre = x * ax + y * ay
        shift = dx * ax + dy * ay
        h = _half_extent(length, width, c, s, ax, ay)
        lo, hi = min(centre, centre + shift) - h, max(centre, centre + shift) + h
        oc_ = ox * ax + oy * ay
        oh = _half_extent(olength, owidth, oc, os_, ax, ay)
        best = max(best, oc_ - oh - hi, lo - (oc_ + oh))
    return best


def still_blocks(ci, cj, shapes, goal, q, length, width, alpha, stay):
    """Algorithm 1's release test (avoidance.Avoidance._blocks, ``for_engaging=False``) of
    holonomic agents ci[k] against the objects shapes[k] (rows x, y, phi, length, width; a
    circle as its bounding square), cj[k] the agent an object is (-1: an obstacle): does the
    object still stand in the agent's way? The same scalar kernels in the same order."""
    m = ci.shape[0]
    out = np.empty(m, dtype=np.bool_)
    for k in range(m):
        i, j = ci[k], cj[k]
        sx, sy, sphi, sl, sw = shapes[k, 0], shapes[k, 1], shapes[k, 2], shapes[k, 3], shapes[k, 4]
        if j >= 0 and point_rect_dist1(goal[i, 0], goal[i, 1], sx, sy, sphi, sl, sw) <= alpha[i]:
            # a neighbour on i's goal is not gone round, unless i sits on its goal too
            mine = point_rect_dist1(
                goal[j, 0], goal[j, 1], q[i, 0], q[i, 1], q[i, 2], length[i], width[i]
            )
            if mine > alpha[j]:
                out[k] = False
                continue
        dx, dy = goal[i, 0] - q[i, 0], goal[i, 1] - q[i, 1]
        sep = sweep_separation1(
            q[i, 0], q[i, 1], q[i, 2], length[i], width[i], dx, dy, sx, sy, sphi, sl, sw
        )
        out[k] = sep <= stay
    return out


def _within_reach(q, reach, obstacles, bound):
    """neighbours.obstacle_candidates's test of every pair (agent-major), the same arithmetic:
    sqrt(dx^2 + dy^2) <= reach[a] + bound[o]. Returns (agents, obstacles) index arrays."""
    n, m = q.shape[0], obstacles.shape[0]
    ai = np.empty(n * m, dtype=np.int64)
    ok = np.empty(n * m, dtype=np.int64)
    k = 0
    for a in range(n):
        for o in range(m):
            dx = q[a, 0] - obstacles[o, 0]
            dy = q[a, 1] - obstacles[o, 1]
            if math.sqrt(dx * dx + dy * dy) <= reach[a] + bound[o]:
                ai[k], ok[k] = a, o
                k += 1
    return ai[:k], ok[:k]


def within_reach(q, reach, obstacles, bound):
    """:func:`_within_reach`, compiled where numba is (its arguments made contiguous)."""
    return _within_reach(_f64(q), _f64(reach), _f64(obstacles), _f64(bound))


def vertices1(x, y, phi, length, width, inflate):
    """vertices of geometry.py for one rectangle: (4, 2), front-left first, clockwise."""
    c, s = math.cos(phi), math.sin(phi)
    out = np.empty((4, 2))
    for v in range(4):
        out[v, 0], out[v, 1] = _vertex(x, y, c, s, length / 2 + inflate, width / 2 + inflate, v)
    return out


def _scatter_min(out, index, values):
    for k in range(index.shape[0]):
        a = index[k]
        if values[k] < out[a]:
            out[a] = values[k]


def scatter_min(out, index, values) -> None:
    """np.minimum.at(out, index, values), in place: compiled (np.minimum.at costs about 50 us
    a call on a few hundred values, the loop a microsecond). The same result exactly (a
    minimum does not depend on the order). NaN values are skipped (np.minimum.at would keep
    them); the controller never passes any."""
    if not HAVE_NUMBA or out.dtype != np.float64:
        np.minimum.at(out, index, values)
        return
    index = np.asarray(index, dtype=np.int64)
    values = np.asarray(values, dtype=np.float64)
    if values.shape != index.shape:
        values = np.broadcast_to(values, index.shape)
    _scatter_min(out, index, np.ascontiguousarray(values))


def _scatter_add_slopes(out, index, slope, grad):
    for k in range(index.shape[0]):
        a = index[k]
        for c in range(out.shape[1]):
            out[a, c] += slope[k] * grad[k, c]


def scatter_add_slopes(out, index, slope, grad) -> None:
    """np.add.at(out, index, slope[:, None] * grad), in place (out (n, m), grad (k, m)):
    compiled, adding row after row in the order of ``index`` as np.add.at does (the same sums
    bit for bit; np.add.at costs about 10 us a call on a few rows)."""
    if not HAVE_NUMBA or out.dtype != np.float64 or not out.flags.c_contiguous:
        np.add.at(out, index, np.asarray(slope)[:, None] * grad)
        return
    _scatter_add_slopes(
        out, np.asarray(index, dtype=np.int64), _f64(slope), _f64(grad).reshape(len(slope), -1)
    )


def _pairs_in_range(x, y, i, j, reach, comm):
    n = i.shape[0]
    out_i, out_j = np.empty(n, dtype=np.int64), np.empty(n, dtype=np.int64)
    sees_ij = np.empty(n, dtype=np.bool_)
    sees_ji = np.empty(n, dtype=np.bool_)
    m = 0
    # a pair surely out of reach is told from the squared distance (its relative rounding is
    # a few 1e-16): hypot, exactly as before, only for the rest
    far2 = (reach * (1.0 + 1e-9)) ** 2
    for k in range(n):
        a, b = i[k], j[k]
        dx, dy = x[b] - x[a], y[b] - y[a]
        if dx * dx + dy * dy > far2:
            continue
        d = math.hypot(dx, dy)
        if d <= reach:
            ij, ji = d <= comm[a], d <= comm[b]
            if ij or ji:
                out_i[m], out_j[m], sees_ij[m], sees_ji[m] = a, b, ij, ji
                m += 1
    return out_i[:m], out_j[:m], sees_ij[:m], sees_ji[:m]


def pairs_in_range(xy, i, j, comm_range_m, use_numba=True):
    """The candidate pairs (i, j) whose centres are within R_i or R_j: (i, j, i sees j,
    j sees i), in the candidates' order (FormationController.agent_pairs)."""
    reach = float(comm_range_m.max())
    if use_numba and HAVE_NUMBA:
        return _pairs_in_range(
            np.ascontiguousarray(xy[:, 0]), np.ascontiguousarray(xy[:, 1]),
            np.asarray(i, dtype=np.int64), np.asarray(j, dtype=np.int64), reach,
            np.asarray(comm_range_m, dtype=np.float64),
        )  # fmt: skip
    d = np.hypot(xy[j, 0] - xy[i, 0], xy[j, 1] - xy[i, 1])
    near = d <= reach
    i, j, d = i[near], j[near], d[near]
    sees_ij, sees_ji = d <= comm_range_m[i], d <= comm_range_m[j]
    keep = sees_ij | sees_ji
    return i[keep], j[keep], sees_ij[keep], sees_ji[keep]


def _moved_farther(x, y, x0, y0, r):
    far = False
    for k in range(x.shape[0]):
        d = math.hypot(x[k] - x0[k], y[k] - y0[k])
        if d != d:
            return False  # np.max's NaN, which is not > r
        far = far or d > r
    return far


def moved_farther(xy, xy0, r: float, use_numba=True) -> bool:
    """Whether some point of xy (n, 2) is farther than r from its place in xy0:
    ``np.max(np.hypot(*(xy - xy0).T), initial=0) > r`` in one pass (a Verlet list's test),
    NaN included (never farther)."""
    if use_numba and HAVE_NUMBA:
        return _moved_farther(
            np.ascontiguousarray(xy[:, 0]), np.ascontiguousarray(xy[:, 1]),
            np.ascontiguousarray(xy0[:, 0]), np.ascontiguousarray(xy0[:, 1]), float(r),
        )  # fmt: skip
    return bool(np.max(np.hypot(*(xy - xy0).T), initial=0.0) > r)


# slack on the bounds of local_pairs (rounding in the exact distance; gaps are metres)
BOUND_SLACK_M = 1e-9


def _local_pairs(x, y, ii, jj, rows, label, comm, r, half_w, slope_m, horizon):
    m = ii.shape[0]
    reach = comm.max()
    keep = np.zeros(m, dtype=np.bool_)
    sees_ij = np.zeros(m, dtype=np.bool_)
    sees_ji = np.zeros(m, dtype=np.bool_)
    centre = np.zeros(m)
    ub = horizon.copy()
    for k in range(m):  # the pairs in range with a member in rows (as pairs_in_range finds)
        a, b = ii[k], jj[k]
        if not (rows[a] or rows[b]):
            continue
        d = math.hypot(x[b] - x[a], y[b] - y[a])
        if d <= reach:
            sees_ij[k] = d <= comm[a]
            sees_ji[k] = d <= comm[b]
            keep[k] = sees_ij[k] or sees_ji[k]
            centre[k] = d
            if keep[k] and label[a] == label[b]:  # at most the inscribed circles' gap
                u = max(d - half_w[a] - half_w[b], 0.0)
                ub[a] = min(ub[a], u)
                ub[b] = min(ub[b], u)
    out_i, out_j = np.empty(m, dtype=np.int64), np.empty(m, dtype=np.int64)
    n = 0
    for k in range(m):
        if keep[k]:
            a, b = ii[k], jj[k]
            lb = centre[k] - r[a] - r[b] - BOUND_SLACK_M  # at least the circumscribed gap
            near = lb < slope_m
            least = label[a] == label[b] and (lb <= ub[a] or lb <= ub[b])
            if near or least:  # kept, in the candidates' order
                out_i[n], out_j[n], sees_ij[n], sees_ji[n] = a, b, sees_ij[k], sees_ji[k]
                n += 1
    return out_i[:n], out_j[:n], sees_ij[:n], sees_ji[:n]


def local_pairs(xy, i, j, rows, label, comm_range_m, half_diagonal_m, inscribed_m, slope_m,
                horizon_m, use_numba=True):  # fmt: skip
    """Of the candidate pairs (i, j), those a cluster's sub-step needs (``_local_command``):
    pairs_in_range's pairs with an agent in ``rows``, less those that can change neither
    the potentials' gradient nor a clearance: (i, j, i sees j, j sees i), in the candidates'
    order. A pair is kept where its gap may be below ``slope_m`` (beta's slope vanishes from
    there on), or where the two share a ``label`` and its gap may be the least of one of them:
    at most that agent's ``horizon_m`` and its other same-label pairs' gaps. A pair's gap lies
    between its circumscribed circles' (centre distance less the half-diagonals) and its
    inscribed circles' (less the radii ``inscribed_m``: half the shorter side). So every
    gradient term and every least gap is that of all the pairs, exactly. Compiled; without
    numba, every pair in range with an agent in ``rows`` (the same terms and least gaps)."""
    if use_numba and HAVE_NUMBA:
        return _local_pairs(
            np.ascontiguousarray(xy[:, 0]), np.ascontiguousarray(xy[:, 1]),
            np.asarray(i, dtype=np.int64), np.asarray(j, dtype=np.int64),
            np.asarray(rows, dtype=np.bool_), np.asarray(label, dtype=np.int64),
            np.asarray(comm_range_m, dtype=np.float64), np.asarray(half_diagonal_m, float),
            np.asarray(inscribed_m, dtype=np.float64), float(slope_m),
            np.asarray(horizon_m, dtype=np.float64),
        )  # fmt: skip
    i, j, sij, sji = pairs_in_range(xy, i, j, comm_range_m, use_numba=False)
    mine = rows[i] | rows[j]
    return i[mine], j[mine], sij[mine], sji[mine]


def _drift_pairs(x, y, ii, jj, label, comm, r, half_w, slope_m, horizon, drift_m):
    m = ii.shape[0]
    keep = np.zeros(m, dtype=np.bool_)
    centre = np.zeros(m)
    ub = horizon.copy()
    for k in range(m):  # the least same-label gaps that stay in range, as upper bounds
        a, b = ii[k], jj[k]
        d = math.hypot(x[b] - x[a], y[b] - y[a])
        centre[k] = d
        if label[a] == label[b] and d + drift_m <= max(comm[a], comm[b]):
            u = max(d - half_w[a] - half_w[b], 0.0) + drift_m
            ub[a] = min(ub[a], u)
            ub[b] = min(ub[b], u)
    for k in range(m):
        a, b = ii[k], jj[k]
        lb = centre[k] - r[a] - r[b] - BOUND_SLACK_M - drift_m
        near = lb < slope_m
        least = label[a] == label[b] and (lb <= ub[a] or lb <= ub[b])
        keep[k] = near or least
    return keep


def drift_pairs(xy, i, j, label, comm_range_m, half_diagonal_m, inscribed_m, slope_m,
                horizon_m, drift_m, use_numba=True):  # fmt: skip
    """Of the candidate pairs (i, j), those :func:`local_pairs` may keep while no pair's
    centre distance has changed by more than ``drift_m`` from its value at xy, for any
    ``rows`` made of whole labels (a cluster's members share their clock): the rest stay out
    of beta's reach and farther than a least same-label gap of either agent, by the same
    bounds (an agent's least gap grows by at most drift_m: its pairs that stay in range).
    A mask over the candidates; all True without numba (local_pairs then looks at every
    pair in range)."""
    if not (use_numba and HAVE_NUMBA):
        return np.ones(len(i), dtype=bool)
    return _drift_pairs(
        np.ascontiguousarray(xy[:, 0]), np.ascontiguousarray(xy[:, 1]),
        np.asarray(i, dtype=np.int64), np.asarray(j, dtype=np.int64),
        np.asarray(label, dtype=np.int64), np.asarray(comm_range_m, dtype=np.float64),
        np.asarray(half_diagonal_m, float), np.asarray(inscribed_m, dtype=np.float64),
        float(slope_m), np.asarray(horizon_m, dtype=np.float64), float(drift_m),
    )  # fmt: skip


def _gap_bounds(x, y, ii, jj, sees_ij, sees_ji, r, half_w, reach_m, horizon):
    m = ii.shape[0]
    lb = np.zeros(m)
    exact = np.zeros(m, dtype=np.bool_)
    seen = horizon.copy()  # upper bounds of the least gap each sees, and of all its pairs'
    least = np.full(horizon.shape[0], np.inf)
    for k in range(m):
        a, b = ii[k], jj[k]
        d = math.hypot(x[b] - x[a], y[b] - y[a])
        lb[k] = d - r[a] - r[b] - BOUND_SLACK_M
        u = max(d - half_w[a] - half_w[b], 0.0)
        least[a] = min(least[a], u)
        least[b] = min(least[b], u)
        if sees_ij[k]:
            seen[a] = min(seen[a], u)
        if sees_ji[k]:
            seen[b] = min(seen[b], u)
    for k in range(m):
        a, b = ii[k], jj[k]
        g = lb[k]
        exact[k] = (
            g < reach_m
            or g <= least[a]
            or g <= least[b]
            or (sees_ij[k] and g <= seen[a])
            or (sees_ji[k] and g <= seen[b])
        )
    return exact, lb


def gap_bounds(xy, i, j, sees_ij, sees_ji, half_diagonal_m, inscribed_m, reach_m, horizon_m,
               use_numba=True):  # fmt: skip
    """Which of the pairs in range (i, j, i sees j, j sees i) need their exact gap for the
    command (FormationController.command), and a lower bound of every pair's gap (the
    circumscribed circles'): (exact, lb). Exact where the gap may be below ``reach_m`` (beta's
    slope and Algorithm 1's mu_m), or may be the least gap of one of the two (of its pairs,
    or of those it sees, at most its ``horizon_m``): the gap lies between the circumscribed
    and the inscribed circles' gaps (as in :func:`local_pairs`). Every gradient term, close
    pair and least gap is then that of all the pairs. Without numba: every pair exact."""
    if not (use_numba and HAVE_NUMBA):
        return np.ones(len(i), dtype=bool), np.full(len(i), -np.inf)
    return _gap_bounds(
        np.ascontiguousarray(xy[:, 0]), np.ascontiguousarray(xy[:, 1]),
        np.asarray(i, dtype=np.int64), np.asarray(j, dtype=np.int64),
        np.asarray(sees_ij, dtype=np.bool_), np.asarray(sees_ji, dtype=np.bool_),
        np.asarray(half_diagonal_m, float), np.asarray(inscribed_m, dtype=np.float64),
        float(reach_m), np.asarray(horizon_m, dtype=np.float64),
    )  # fmt: skip


def _cross_least(ii, jj, gap, exact, label, horizon):
    m = ii.shape[0]
    least = horizon.copy()
    for k in range(m):
        a, b = ii[k], jj[k]
        if exact[k] and label[a] != label[b]:
            least[a] = min(least[a], gap[k])
            least[b] = min(least[b], gap[k])
    need = np.zeros(m, dtype=np.bool_)
    for k in range(m):
        a, b = ii[k], jj[k]
        if not exact[k] and label[a] != label[b]:
            need[k] = gap[k] <= least[a] or gap[k] <= least[b]
    return need


def cross_least(i, j, gap, exact, label, horizon_m):
    """Of the pairs (i, j) whose ``gap`` is only a lower bound (not ``exact``), those between
    two labels that may hold the least such gap of i or j (at most its ``horizon_m``): the
    pairs whose exact gap the cross-cluster budget needs. (Only gap_bounds' compiled path
    leaves gaps inexact; without numba this is the same loop in Python.)"""
    return _cross_least(
        np.asarray(i, dtype=np.int64), np.asarray(j, dtype=np.int64),
        np.asarray(gap, dtype=np.float64), np.asarray(exact, dtype=np.bool_),
        np.asarray(label, dtype=np.int64), np.asarray(horizon_m, dtype=np.float64),
    )  # fmt: skip


def _power(x, p):
    """x ** p as numpy's power does it for an int p: squares and p = 1 exactly, others by pow."""
    if p == 1:
        return x
    if p == 2:
        return x * x
    return math.pow(x, float(p))


def _repulsion_slope(d, k, a, b, p, coef, norm):
    out = np.zeros(d.shape[0])
    reach = math.sqrt(b)
    for m in range(d.shape[0]):
        if not d[m] < reach:
            continue
        x = max(d[m], 1e-6)  # potentials.repulsion, operation for operation
        delta = x * x
        u = min(max((delta - a) / (b - a), 0.0), 1.0)
        lo = min(u, 1.0 - u)
        value = coef[-1] + lo * 0
        for c in range(coef.shape[0] - 2, -1, -1):
            value = coef[c] + value * lo
        h_lo = value / norm
        h = h_lo if u <= 0.5 else 1.0 - h_lo
        w = (delta - a) / (b - a)
        dh = 0.0
        if w > 0 and w < 1:
            wc = min(max(w, 0.0), 1.0)
            dh = _power(wc, p) * _power(1 - wc, p) / norm / (b - a)
        d_value_d_delta = k * (-dh * delta - (1.0 - h)) / (delta * delta)
        out[m] = 2.0 * x * d_value_d_delta
    return out


def repulsion_slope(d, k, a, b, p, use_numba=True):
    """d(beta)/dd of [29] (or [32]) at the gaps d, zero from sqrt(b) on (beta vanishes there,
    with its slope: most pairs in range): potentials.repulsion's slope, the same operations
    in the same order, compiled (tests/test_potentials.py checks the two agree bit for bit)."""
    d = np.asarray(d, dtype=np.float64)
    if use_numba and HAVE_NUMBA:
        coef, norm = _step_coefficients(p)
        return _repulsion_slope(d, float(k), float(a), float(b), int(p), coef, norm)
    out = np.zeros(len(d))
    near = d < np.sqrt(b)
    if near.any():
        _, out[near] = repulsion(d[near], k, a, b, p)
    return out


def _pair_terms(x, y, phi, length, width, ii, jj, sees_ij, sees_ji, which, dist, k_rep,
                a_rep, b_rep, p, coef, norm, grad, clearance, gap):  # fmt: skip
    m = 0
    for k in range(ii.shape[0]):
        m += which[k]
    n = x.shape[0]
    c, s = np.empty(n), np.empty(n)
    done = np.zeros(n, dtype=np.bool_)
    out = np.empty((m, 7))
    i, j = np.empty(m, dtype=np.int64), np.empty(m, dtype=np.int64)
    sij, sji = np.empty(m, dtype=np.bool_), np.empty(m, dtype=np.bool_)
    e = 0
    for k in range(ii.shape[0]):
        if not which[k]:
            continue
        a, b = ii[k], jj[k]
        for v in (a, b):  # each cos and sin once (math's are numpy's, value for value)
            if not done[v]:
                c[v], s[v], done[v] = math.cos(phi[v]), math.sin(phi[v]), True
        _rect_rect(x[a], y[a], c[a], s[a], length[a], width[a], x[b], y[b], c[b], s[b],
                   length[b], width[b], out, e)  # fmt: skip
        dist[k] = out[e, 0]
        i[e], j[e], sij[e], sji[e] = a, b, sees_ij[k], sees_ji[k]
        e += 1
    d = out[:, 0].copy()
    dbeta = _repulsion_slope(d, k_rep, a_rep, b_rep, p, coef, norm)
    _accumulate(i, j, sij, sji, d, dbeta, out[:, 1:4], out[:, 4:7], grad, clearance, gap)


def pair_terms(q, length, width, i, j, sees_ij, sees_ji, which, dist, k, a, b, p, grad,
               clearance, gap) -> None:  # fmt: skip
    """The collision potential [29] of the agent pairs (i[w], j[w]) for the w where
    ``which``, in one compiled pass: each pair's exact gap (rect_rect) into dist[w], beta's
    slope there (repulsion_slope), and its share added to grad, clearance and gap in pair
    order (accumulate_pairs). The same operations as those three calls on the pairs
    (tests/test_scale.py checks it bit for bit); compiled only (numba)."""
    coef, norm = _step_coefficients(p)
    _pair_terms(
        np.ascontiguousarray(q[:, 0]), np.ascontiguousarray(q[:, 1]),
        np.ascontiguousarray(q[:, 2]), np.asarray(length, dtype=np.float64),
        np.asarray(width, dtype=np.float64), np.asarray(i, dtype=np.int64),
        np.asarray(j, dtype=np.int64), np.asarray(sees_ij, dtype=np.bool_),
        np.asarray(sees_ji, dtype=np.bool_), np.asarray(which, dtype=np.bool_), dist,
        float(k), float(a), float(b), int(p), coef, norm, grad, clearance, gap,
    )  # fmt: skip


def _wrap1(a):
    """potentials.wrap_angle of one angle, operation for operation: to (-pi, pi]."""
    w = np.mod(a + math.pi, 2 * math.pi) - math.pi
    return math.pi if w == -math.pi else w


def _law_terms(grad, q, q_ref, q_ref_dot, rho, c1, c2, limit, gain):
    n = q.shape[0]
    repulse, u = np.empty((n, 3)), np.empty((n, 3))
    for k in range(n):
        repulse[k, 0] = -(c1 * grad[k, 0])
        repulse[k, 1] = -(c1 * grad[k, 1])
        repulse[k, 2] = _np_min(_np_max(-(c2 * grad[k, 2]), -limit[k]), limit[k])
        for c in range(3):
            e = q[k, c] - q_ref[k, c]
            if c == 2:
                e = _wrap1(e)
            u[k, c] = rho[k] * (-gain[c] * e + q_ref_dot[k, c]) + repulse[k, c]
    return repulse, u


def law_terms(grad, q, q_ref, q_ref_dot, rho, c1, c2, limit, gain):
    """The repulsion -(c1 D_i, c1 E_i, c2 E_i), its heading push bounded by ``limit`` (n,),
    and u of [49] (the goal term at the rates ``gain`` (3,), gated by rho, plus the
    repulsion), in one compiled loop: FormationController._repulse and _law, the same
    operations in the same order (tests/test_scale.py checks them bit for bit)."""
    return _law_terms(
        _f64(grad), _f64(q), _f64(q_ref), _f64(q_ref_dot), _f64(rho), float(c1), float(c2),
        _f64(limit), _f64(gain),
    )  # fmt: skip


def _holonomic_wants(u, rows, max_speed, max_turn, r, clearance, f, floor, obstacle_time):
    n = u.shape[0]
    speed, bound, wants = np.empty(n), np.empty(n), np.empty(n)
    for k in range(n):
        v = _np_min(math.hypot(u[k, 0], u[k, 1]), max_speed[k])
        v = v + _np_min(abs(u[k, 2]), max_turn[k]) * r[k]
        speed[k] = v if rows[k] else 0.0
        g = clearance[k]
        bound[k] = _np_max(_np_min(f * g, g - floor), 0.0) / 2
        w = bound[k] / speed[k] if speed[k] > 0 else np.inf
        wants[k] = _np_min(w, obstacle_time[k])
    return speed, bound, wants


def holonomic_wants(u, rows, max_speed, max_turn, r, clearance, f, floor, obstacle_time):
    """For holonomic agents under the command u: how fast each one's points can move (0
    outside ``rows``), its guard bound from its clearance and the sub-step it asks for, in
    one compiled loop: FormationController._speeds, guard_bound and _wants, the same
    operations (tests/test_scale.py checks them bit for bit)."""
    return _holonomic_wants(
        _f64(u), np.asarray(rows, dtype=np.bool_), _f64(max_speed), _f64(max_turn), _f64(r),
        _f64(clearance), float(f), float(floor), _f64(obstacle_time),
    )  # fmt: skip


def _np_max(x, y):
    """np.maximum of two floats: y where they are equal (the sign of a zero), NaN kept."""
    return x if x > y or x != x else y


def _np_min(x, y):
    """np.minimum of two floats: y where they are equal (the sign of a zero), NaN kept."""
    return x if x < y or x != x else y


def _guarded_move(err, decay, tracking, ref_rate, rho, h, repulse, max_speed, max_turn, bound,
                  r, rows):  # fmt: skip
    n = err.shape[0]
    dq = np.zeros((n, 3))
    s = np.zeros(n)
    for a in range(n):
        if not rows[a]:
            continue
        ha = h[a]
        for c in range(3):
            d_ref = ref_rate[a, c] * ha if tracking[a] else 0.0
            step = d_ref - (1.0 - decay[a, c]) * err[a, c]
            dq[a, c] = rho[a] * step + ha * repulse[a, c]
        reach = max_speed[a] * ha if ha > 0 else 0.0
        lin = math.hypot(dq[a, 0], dq[a, 1])
        if lin > reach:
            f = reach / lin
            dq[a, 0] *= f
            dq[a, 1] *= f
        turn = max_turn[a] * ha if ha > 0 else 0.0
        dq[a, 2] = _np_min(_np_max(dq[a, 2], -turn), turn)
        b = _np_max(bound[a], 0.0)
        sa = math.hypot(dq[a, 0], dq[a, 1]) + abs(dq[a, 2]) * r[a]
        if sa > b:
            f = b / sa
            dq[a, 0] *= f
            dq[a, 1] *= f
            dq[a, 2] *= f
            sa = b
        s[a] = sa
    return dq, s


def _exp_decay(gain, h):
    out = np.empty((len(h), 3))
    for a in range(len(h)):
        for c in range(3):
            out[a, c] = math.exp(-gain[c] * h[a])
    return out


def exp_decay(gain, h, use_numba=True):
    """exp(-gain h) (n, 3) for gains (3,) and sub-steps h (n,): the goal term's decay.
    Compiled, math.exp (the C library's); the numpy path, numpy's own exp, which need not
    agree: measured with numpy 2.4.6, 4.7 % of values an ulp apart (stop 25 found none in 1e7
    values, with the numpy it had). Every compiled path (guarded_move, cluster_rounds) takes
    this one, so that they agree bit for bit; the decay is in [0, 1] either way, which is all
    the guard needs of it."""
    if use_numba and HAVE_NUMBA:
        return _exp_decay(np.asarray(gain, dtype=np.float64), np.asarray(h, dtype=np.float64))
    return np.exp(-gain * h[:, None])


def guarded_move(err, gain, tracking, ref_rate, rho, h, repulse, max_speed, max_turn, bound, r,
                 rows, use_numba=True):  # fmt: skip
    """The holonomic move of FormationController._move over sub-steps h (n,) of the agents
    ``rows``: the goal term exact for a reference moving linearly (escape points stand still),
    Euler repulsion, the speed and turn-rate limits, then the guard (no point farther than
    bound). Returns (dq (n, 3), s (n,): how far each agent's points move at most); zero
    outside rows. Compiled, the same operations in the same order as the numpy path."""
    h = np.where(rows, h, 0.0)
    decay = exp_decay(gain, h, use_numba)
    if use_numba and HAVE_NUMBA:
        return _guarded_move(
            err, decay, np.asarray(tracking, dtype=np.bool_), np.asarray(ref_rate, float), rho,
            h, repulse, np.asarray(max_speed, float), np.asarray(max_turn, float),
            np.asarray(bound, float), np.asarray(r, float), np.asarray(rows, dtype=np.bool_),
        )  # fmt: skip
    d_ref = np.where(tracking[:, None], ref_rate * h[:, None], 0.0)
    dq = d_ref - (1.0 - decay) * err
    dq = rho[:, None] * dq + h[:, None] * repulse
    reach = np.multiply(max_speed, h, out=np.zeros(len(h)), where=h > 0)
    lin = np.hypot(dq[:, 0], dq[:, 1])
    over = lin > reach
    if over.any():
        dq[over, :2] *= (reach[over] / lin[over])[:, None]
    turn = np.multiply(max_turn, h, out=np.zeros(len(h)), where=h > 0)
    dq[:, 2] = np.minimum(np.maximum(dq[:, 2], -turn), turn)
    bound = np.maximum(bound, 0.0)
    s = np.hypot(dq[:, 0], dq[:, 1]) + np.abs(dq[:, 2]) * r
    over = s > bound
    if over.any():
        dq[over] *= (bound[over] / s[over])[:, None]
        s[over] = bound[over]
    dq[~rows] = 0.0
    s[~rows] = 0.0
    return dq, s


# statuses of cluster_rounds
ROUNDS_DONE = 0  # no member has time left in the macro step
ROUNDS_MORE = 1  # max_rounds done, time left
ROUNDS_REFRESH = 2  # a pair list is stale: refresh it (agent_pairs' rules), then call again


def _cluster_rounds(q, rows, cluster, label, tau, used, budget, H, max_rounds, vx, vy,
                    verlet_r, ki, kj, kx, ky, drift_r, length, width, comm, r, half_w, slope_m,
                    clear0, k_rep, a_rep, b_rep, p, coef, norm, q_ref0, q_ref_dot0, tracking,
                    ref_rate, rho, c1, c2, limit, gain, max_speed, max_turn, f, floor,
                    min_substep):  # fmt: skip
    n = q.shape[0]
    inf_n = np.full(n, np.inf)
    done = 0
    while done < max_rounds:
        left = False
        for a in range(n):  # the members with time left: this round's rows
            rows[a] = cluster[a] and H - tau[a] > 1e-12
            left = left or rows[a]
        if not left:
            return done, ROUNDS_DONE
        x, y, phi = q[:, 0].copy(), q[:, 1].copy(), q[:, 2].copy()
        if _moved_farther(x, y, vx, vy, verlet_r) or _moved_farther(x, y, kx, ky, drift_r):
            return done, ROUNDS_REFRESH
        # _local_command: the own cluster's pairs, the potentials, the clearance, the law
        i, j, sij, sji = _local_pairs(x, y, ki, kj, rows, label, comm, r, half_w, slope_m,
                                      clear0)  # fmt: skip
        m = i.shape[0]
        grad = np.zeros((n, 3))
        dist = np.empty(m)
        every, unused = np.ones(m, dtype=np.bool_), inf_n.copy()  # what each sees: not used
        _pair_terms(x, y, phi, length, width, i, j, sij, sji, every, dist, k_rep, a_rep, b_rep,
                    p, coef, norm, grad, unused, unused.copy())  # fmt: skip
        clearance = clear0.copy()
        for e in range(m):  # the own cluster's share, both ways
            if label[i[e]] == label[j[e]]:
                clearance[i[e]] = min(clearance[i[e]], dist[e])
                clearance[j[e]] = min(clearance[j[e]], dist[e])
        q_ref, q_ref_dot = q_ref0.copy(), q_ref_dot0.copy()
        for a in range(n):
            if tracking[a]:
                for c in range(3):
                    q_ref[a, c] += tau[a] * ref_rate[a, c]
                    q_ref_dot[a, c] = ref_rate[a, c]
        repulse, u = _law_terms(grad, q, q_ref, q_ref_dot, rho, c1, c2, limit, gain)
        # _guard (holonomic) and the cluster's sub-step: the least its members ask for
        speed, bound, wants = _holonomic_wants(u, rows, max_speed, max_turn, r, clearance, f,
                                               floor, inf_n)  # fmt: skip
        least = inf_n.copy()
        for a in range(n):
            if rows[a]:
                w = _np_max(wants[a], min_substep)
                if w < least[label[a]]:
                    least[label[a]] = w
        h, cap = np.empty(n), np.empty(n)
        err = np.empty((n, 3))
        for a in range(n):
            h[a] = _np_min(least[label[a]], H - tau[a])  # rows are cluster members only
            cap[a] = _np_min(bound[a], budget[a] - used[a])
            for c in range(3):
                err[a, c] = q[a, c] - q_ref[a, c]
            err[a, 2] = _wrap1(err[a, 2])
        # _move (kernels.guarded_move: h zero outside rows; its compiled decay, exp_decay)
        h_move = np.where(rows, h, 0.0)
        decay = _exp_decay(gain, h_move)
        dq, s = _guarded_move(err, decay, tracking, ref_rate, rho, h_move, repulse, max_speed,
                              max_turn, cap, r, rows)  # fmt: skip
        for a in range(n):
            for c in range(3):
                q[a, c] += dq[a, c]
            used[a] += s[a]
            if rows[a]:
                tau[a] = tau[a] + h[a]
        done += 1
    return done, ROUNDS_MORE


def cluster_rounds(q, rows, cluster, label, tau, used, budget, H, max_rounds, verlet_xy,
                   verlet_r, kept_i, kept_j, kept_xy, drift_r, length, width, comm, r, half_w,
                   slope_m, clear0, k, a, b, p, q_ref, q_ref_dot, tracking, ref_rate, rho, c1,
                   c2, limit, gain, max_speed, max_turn, f, floor, min_substep):  # fmt: skip
    """The sub-steps of holonomic clusters without obstacles after the macro step's first
    (FormationController._advance's loop, rounds 2 on), in one compiled loop: each round
    :meth:`~FormationController._local_command` (the own cluster's pairs of the kept list,
    kernels.local_pairs; the collision potential [29], pair_terms; the clearance of the own
    cluster; the law [49], law_terms), the guard (holonomic_wants), each cluster's sub-step
    (the least its members ask for, at least ``min_substep``) and the move (guarded_move):
    the same operations in the same order as the numpy calls of those methods.

    q, tau, used (the budget spent) change in place; ``rows`` (n,) bool is overwritten with
    each round's movers (after the call: the last round's). At most ``max_rounds``. Returns
    (rounds done, status): ROUNDS_DONE (no member has time left), ROUNDS_MORE, or
    ROUNDS_REFRESH (some agent moved farther than ``verlet_r`` from ``verlet_xy`` or
    ``drift_r`` from ``kept_xy``: the pair lists must be refreshed before the next round, as
    agent_pairs does; nothing of that round is done). Compiled only (numba)."""
    for name, arr, dtype in (("q", q, np.float64), ("rows", rows, np.bool_),
                             ("tau", tau, np.float64), ("used", used, np.float64)):  # fmt: skip
        if arr.dtype != dtype or not (arr.flags.c_contiguous and arr.flags.writeable):
            raise ValueError(f"cluster_rounds: {name} must be a writable C-contiguous {dtype}")
    coef, norm = _step_coefficients(p)
    return _cluster_rounds(
        q, rows, _contiguous(cluster, np.bool_), _contiguous(label, np.int64), tau, used,
        _f64(budget), float(H), int(max_rounds), _f64(verlet_xy[:, 0]), _f64(verlet_xy[:, 1]),
        float(verlet_r), _contiguous(kept_i, np.int64), _contiguous(kept_j, np.int64),
        _f64(kept_xy[:, 0]), _f64(kept_xy[:, 1]), float(drift_r), _f64(length), _f64(width),
        _f64(comm), _f64(r), _f64(half_w), float(slope_m), _f64(clear0), float(k), float(a),
        float(b), int(p), coef, norm, _f64(q_ref), _f64(q_ref_dot),
        _contiguous(tracking, np.bool_), _f64(ref_rate), _f64(rho), float(c1), float(c2),
        _f64(limit), _f64(gain), _f64(max_speed), _f64(max_turn), float(f), float(floor),
        float(min_substep),
    )  # fmt: skip


def _components(n, i, j):
    """Union-find over the edges (i[k], j[k]) of n nodes: each node's root."""
    parent = np.arange(n)
    for k in range(i.shape[0]):
        a, b = i[k], j[k]
        while parent[a] != a:  # path halving
            parent[a] = parent[parent[a]]
            a = parent[a]
        while parent[b] != b:
            parent[b] = parent[parent[b]]
            b = parent[b]
        if a != b:
            parent[max(a, b)] = min(a, b)
    for a in range(n):  # every node straight to its root
        while parent[a] != parent[parent[a]]:
            parent[a] = parent[parent[a]]
    return parent


def components(n: int, i, j) -> np.ndarray:
    """Connected components of the undirected graph of n nodes and edges (i[k], j[k]): a label
    (n,) per node, equal exactly where two nodes are connected (the labels are the least node
    of each component). scipy's connected_components finds the same partition, but building
    its sparse matrix costs about 100 us a call (the controller clusters every macro step)."""
    i = np.asarray(i, dtype=np.int64)
    j = np.asarray(j, dtype=np.int64)
    if HAVE_NUMBA:
        return _components(n, i, j)
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    graph = coo_matrix((np.ones(len(i)), (i, j)), shape=(n, n))
    label = connected_components(graph, directed=False)[1]
    first = np.full(n, n, dtype=np.int64)
    np.minimum.at(first, label, np.arange(n))
    return first[label]


# ----- a path's poses (PathFormation) ---------------------------------------------------------
def _upper(xs, x):
    """The first index of the sorted xs whose value is above x (numpy's searchsorted with
    side="right"; a nan x goes after everything, as there)."""
    lo, hi = 0, xs.shape[0]
    while lo < hi:
        mid = (lo + hi) // 2
        if x < xs[mid]:
            hi = mid
        else:
            lo = mid + 1
    return lo


def _interp(x, xp, fp, up):
    """np.interp(x, xp, fp) for one x, numpy's branches and formula (its compiled_base.c);
    ``up`` is _upper(xp, x)."""
    n = xp.shape[0]
    if n == 1 or x < xp[0]:
        return fp[0]
    if x > xp[n - 1]:
        return fp[n - 1]
    j = up - 1
    if j >= n - 1 or xp[j] == x:
        return fp[j]
    slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j])
    out = slope * (x - xp[j]) + fp[j]
    if math.isnan(out):  # numpy's: try from the other end, then the flat value
        out = slope * (x - xp[j + 1]) + fp[j + 1]
        if math.isnan(out) and fp[j] == fp[j + 1]:
            out = fp[j]
    return out


def _path_heading1(s, ks, kh):
    up = _upper(ks, s)
    heading = _interp(s, ks, kh, up)
    m = ks.shape[0]
    if m < 2:
        return heading, 0.0
    k = min(max(up - 1, 0), m - 2)
    span = ks[k + 1] - ks[k]
    if s >= ks[0] and s < ks[m - 1] and span > 0:
        return heading, (kh[k + 1] - kh[k]) / span
    return heading, 0.0


def _path_centre1(s, arc, points, seg_dir):
    k = min(max(_upper(arc, s) - 1, 0), seg_dir.shape[0] - 1)
    ux, uy, along = seg_dir[k, 0], seg_dir[k, 1], s - arc[k]
    return points[k, 0] + along * ux, points[k, 1] + along * uy, ux, uy


def _path_headings(s, ks, kh):
    n = s.shape[0]
    heading, slope = np.empty(n), np.empty(n)
    for m in range(n):
        heading[m], slope[m] = _path_heading1(s[m], ks, kh)
    return heading, slope


def _path_centres(s, arc, points, seg_dir):
    n = s.shape[0]
    c, u = np.empty((n, 2)), np.empty((n, 2))
    for m in range(n):
        c[m, 0], c[m, 1], u[m, 0], u[m, 1] = _path_centre1(s[m], arc, points, seg_dir)
    return c, u


def _path_poses(s, y, a, phi, arc, points, seg_dir, ks, kh):
    n = s.shape[0]
    q, dxy, dh = np.empty((n, 3)), np.empty((n, 2)), np.empty(n)
    for m in range(n):
        cx, cy, ux, uy = _path_centre1(s[m], arc, points, seg_dir)
        h, slope = _path_heading1(s[m], ks, kh)
        ch, sh = math.cos(h), math.sin(h)
        q[m, 0] = (cx + y[m] * -sh) + a[m] * ch
        q[m, 1] = (cy + y[m] * ch) + a[m] * sh
        q[m, 2] = h + phi[m]
        dxy[m, 0] = ux + (a[m] * -sh - y[m] * ch) * slope
        dxy[m, 1] = uy + (a[m] * ch - y[m] * sh) * slope
        dh[m] = slope
    return q, dxy, dh


def path_headings(s, knot_s, knot_h):
    """PathFormation.heading_at's numpy operations for the flat arc lengths s (m,) in one
    compiled loop: the heading at each and its derivative (tests/test_path_formation.py
    checks them bit for bit)."""
    return _path_headings(_f64(s), _f64(knot_s), _f64(knot_h))


def path_centres(s, arc, points, seg_dir):
    """PathFormation.centre_at's for the flat arc lengths s (m,): (m, 2) points and (m, 2)
    unit directions."""
    return _path_centres(_f64(s), _f64(arc), _f64(points), _f64(seg_dir))


def path_poses(s, y, a, phi, arc, points, seg_dir, knot_s, knot_h):
    """PathFormation.reference's poses (n, 3) at the slots' arcs s, with their rates along
    the path d(x, y)/ds (n, 2) and d heading/ds (n,): slot offsets y to the left, axles a
    behind the centre, heading offsets phi; the numpy operations of centre_at, heading_at and
    reference in their order, in one compiled loop."""
    return _path_poses(
        _f64(s), _f64(y), _f64(a), _f64(phi), _f64(arc), _f64(points), _f64(seg_dir),
        _f64(knot_s), _f64(knot_h),
    )  # fmt: skip


def _first_blocked(px, py, rects, circles, ref, half_width, mask, use_mask):
    n_r, n_c = rects.shape[0], circles.shape[0]
    n, m = px.shape
    k = np.full((n_r + n_c, n), m, dtype=np.int64)
    for i in range(n):
        fx, fy = math.cos(ref[i, 2]), math.sin(ref[i, 2])
        for o in range(n_r + n_c):
            if use_mask and not mask[o, i]:
                continue
            row = rects[o] if o < n_r else circles[o - n_r]
            if not ((row[0] - ref[i, 0]) * fx + (row[1] - ref[i, 1]) * fy > 0):
                continue  # not ahead of the slot's reference
            c = s = hb = ha = 0.0
            if o < n_r:  # the rectangle's frame, once for all its samples
                c, s = math.cos(row[2]), math.sin(row[2])
                hb, ha = row[3] / 2, row[4] / 2
            for j in range(m):
                if o < n_r:  # point_rect of geometry.py
                    dx, dy = px[i, j] - row[0], py[i, j] - row[1]
                    lx, ly = c * dx + s * dy, -s * dx + c * dy
                    qx = _np_min(_np_max(lx, -hb), hb)
                    qy = _np_min(_np_max(ly, -ha), ha)
                    d = math.hypot(lx - qx, ly - qy)
                else:
                    d = math.hypot(px[i, j] - row[0], py[i, j] - row[1]) - row[2]
                if d < half_width:
                    k[o, i] = j
                    break
    return k


def first_blocked(px, py, rects, circles, ref, half_width, mask=None):
    """PathFormation.blocked_samples's scan: for each obstacle (rectangles (r, 5), then
    circles (c, 3)) and slot, the first of the slot's lane points (px, py) (n, m) closer to
    the obstacle than ``half_width`` (m where none is, or the obstacle is not ahead of the
    slot's reference pose ``ref`` (n, 3), or ``mask`` (obstacles, n) says it may not block
    it); numpy's operations, in one compiled loop that stops at the first blocked point."""
    use_mask = mask is not None
    mask = np.ones((0, 0), np.bool_) if mask is None else _contiguous(mask, np.bool_)
    return _first_blocked(
        _f64(px), _f64(py), _f64(rects).reshape(-1, 5), _f64(circles).reshape(-1, 3),
        _f64(ref), float(half_width), mask, use_mask,
    )  # fmt: skip


def _argmin_np(j, k):
    """np.argmin of row k of j: the first least value, or the first NaN."""
    best, low = 0, j[k, 0]
    if low != low:
        return 0
    for c in range(1, j.shape[1]):
        x = j[k, c]
        if x != x:
            return c
        if x < low:
            best, low = c, x
    return best


def _nearest_twist(u, c, s, lev, lam2, km, rev, gear, has_gear, push, has_push, share):
    n = u.shape[0]
    cand_v, cand_k = np.zeros((n, 6)), np.zeros((n, 6))
    j, j_same = np.empty((n, 6)), np.empty((n, 6))
    v_out, k_out = np.empty(n), np.empty(n)
    for k in range(n):
        a = c[k] * u[k, 0] + s[k] * u[k, 1]
        b = -s[k] * u[k, 0] + c[k] * u[k, 1]
        w = u[k, 2]
        # the candidates: the unconstrained minimiser, the four half-rays of the curvature
        # bounds (forward and backward on each), standing still
        v0 = a
        om0 = (lev[k] * b + lam2[k] * w) / (lev[k] * lev[k] + lam2[k])
        ok0 = (abs(om0) <= km[k] * abs(v0)) and ((v0 >= 0) or rev[k])
        cand_v[k, 0] = v0
        cand_k[k, 0] = om0 / v0 if v0 != 0 else 0.0
        col = 1
        for sign_k in (1.0, -1.0):
            kk = sign_k * km[k]
            v_line = (a + kk * lev[k] * b + lam2[k] * kk * w) / (
                1.0 + kk * kk * (lev[k] * lev[k]) + lam2[k] * (kk * kk)
            )
            for forward in (True, False):
                v = _np_max(v_line, 0.0) if forward else _np_min(v_line, 0.0)
                cand_v[k, col] = v
                cand_k[k, col] = kk if v != 0 else 0.0
                col += 1
        for m in range(6):  # each candidate's cost, inf where it is not allowed
            ok = ok0 if m == 0 else (rev[k] if m == 2 or m == 4 else True)
            if ok:
                v = cand_v[k, m]
                om = v * cand_k[k, m]
                e1, e2, e3 = v - a, om * lev[k] - b, om - w
                j[k, m] = e1 * e1 + e2 * e2 + lam2[k] * (e3 * e3)
            else:
                j[k, m] = np.inf
        if has_gear:  # the hysteresis: the kept gear's best, against the best
            for m in range(6):
                v = cand_v[k, m]
                sg = 1.0 if v > 0 else (-1.0 if v < 0 else (0.0 if v == 0 else v))
                j_same[k, m] = j[k, m] if sg == gear[k] else np.inf
            kept = _argmin_np(j_same, k)
            low = j[k, 0]
            for m in range(1, 6):  # np.min: NaN propagates
                x = j[k, m]
                if x != x or low != low:
                    low = x if x != x else low
                elif x < low:
                    low = x
            gain_kept = j[k, 5] - j_same[k, kept]
            gain_best = j[k, 5] - low
            keep = (gain_kept > 0) and (gain_kept >= share * gain_best)
            if has_push:
                vk, kk = cand_v[k, kept], cand_k[k, kept]
                om = vk * kk
                along_push = (
                    push[k, 0] * (vk * c[k] - om * lev[k] * s[k])
                    + push[k, 1] * (vk * s[k] + om * lev[k] * c[k])
                    + push[k, 2] * om
                )
                keep = keep and along_push >= 0
            if keep:
                for m in range(6):
                    v = cand_v[k, m]
                    sg = 1.0 if v > 0 else (-1.0 if v < 0 else (0.0 if v == 0 else v))
                    if not (sg == gear[k]) and v != 0:
                        j[k, m] = np.inf
        best = _argmin_np(j, k)
        v_out[k], k_out[k] = cand_v[k, best], cand_k[k, best]
    return v_out, k_out


def nearest_twist(u, heading_rad, wheelbase_m, max_curvature_1pm, heading_weight_m, reverse,
                  keep_gear, push, share):  # fmt: skip
    """vehicle.nearest_twist in one compiled loop, numpy's operations and tie-breaks (the
    cosines and sines are numpy's; tests/test_vehicle.py checks the two bit for bit)."""
    u = _f64(u).reshape(-1, 3)
    n = u.shape[0]

    def each(a, dtype=np.float64):  # one per car
        if np.ndim(a) == 0:  # one for all (np.full: a broadcast view and its copy cost more)
            return np.full(n, a, dtype=dtype)
        return _contiguous(a if np.shape(a) == (n,) else np.broadcast_to(a, (n,)), dtype)

    heading, km = each(heading_rad), each(max_curvature_1pm)
    lev, lam2 = 0.5 * each(wheelbase_m), each(heading_weight_m) ** 2
    rev = each(reverse, np.bool_)
    has_gear, has_push = keep_gear is not None, push is not None and keep_gear is not None
    gear = each(keep_gear) if has_gear else np.zeros(n)
    push = _f64(push).reshape(-1, 3) if has_push else np.zeros((n, 3))
    return _nearest_twist(
        u, np.cos(heading), np.sin(heading), lev, lam2, km, rev, gear, has_gear, push,
        has_push, float(share),
    )  # fmt: skip


if HAVE_NUMBA:
    _jit = numba.njit(cache=True, nogil=True)
    _first_blocked = _jit(_first_blocked)
    _argmin_np = _jit(_argmin_np)
    _nearest_twist = _jit(_nearest_twist)
    _upper = _jit(_upper)
    _interp = _jit(_interp)
    _path_heading1 = _jit(_path_heading1)
    _path_centre1 = _jit(_path_centre1)
    _path_headings = _jit(_path_headings)
    _path_centres = _jit(_path_centres)
    _path_poses = _jit(_path_poses)
    _components = _jit(_components)
    _pairs_in_range = _jit(_pairs_in_range)
    _moved_farther = _jit(_moved_farther)
    _local_pairs = _jit(_local_pairs)
    _drift_pairs = _jit(_drift_pairs)
    _power = _jit(_power)
    _np_max = _jit(_np_max)
    _np_min = _jit(_np_min)
    _guarded_move = _jit(_guarded_move)
    _exp_decay = _jit(_exp_decay)
    _cluster_rounds = _jit(_cluster_rounds)
    _wrap1 = _jit(_wrap1)
    _law_terms = _jit(_law_terms)
    _holonomic_wants = _jit(_holonomic_wants)
    _repulsion_slope = _jit(_repulsion_slope)
    _pair_terms = _jit(_pair_terms)
    _gap_bounds = _jit(_gap_bounds)
    _cross_least = _jit(_cross_least)
    _scatter_min = _jit(_scatter_min)
    _scatter_add_slopes = _jit(_scatter_add_slopes)
    _accumulate = _jit(_accumulate)
    _point_rect2 = _jit(_point_rect2)
    _half_extent = _jit(_half_extent)
    _vertex = _jit(_vertex)
    _edge_normal = _jit(_edge_normal)
    _rect_rect = _jit(_rect_rect)
    _rect_rect_all = _jit(_rect_rect_all)
    _least_gaps = _jit(_least_gaps)
    _rect_rect_pairs = _jit(_rect_rect_pairs)
    _point_rect_dists = _jit(_point_rect_dists)
    _rect_circle_rows = _jit(_rect_circle_rows)
    _point_segment1 = _jit(_point_segment1)
    point_rect_dist1 = _jit(point_rect_dist1)
    segment_rect_dist1 = _jit(segment_rect_dist1)
    sweep_separation1 = _jit(sweep_separation1)
    vertices1 = _jit(vertices1)
    still_blocks = _jit(still_blocks)
    _within_reach = _jit(_within_reach)


def agent_pairs_distance(q, length, width, i, j, use_numba=True) -> PairDistance:
    """rect_rect_distance of the agent pairs (i[k], j[k]) of poses q (n, 3)."""
    if not (use_numba and HAVE_NUMBA):
        return rect_rect_distance(
            q[i, 0], q[i, 1], q[i, 2], length[i], width[i], q[j, 0], q[j, 1], q[j, 2], length[j],
            width[j],
        )  # fmt: skip
    out = _rect_rect_pairs(
        np.ascontiguousarray(q[:, 0]),
        np.ascontiguousarray(q[:, 1]),
        np.ascontiguousarray(q[:, 2]),
        np.asarray(length, dtype=float),
        np.asarray(width, dtype=float),
        np.asarray(i, dtype=np.int64),
        np.asarray(j, dtype=np.int64),
    )
    return PairDistance(np.ascontiguousarray(out[:, 0]), out[:, 1:4], out[:, 4:7])


def pair_distance(xi, yi, phii, bi, ai, xj, yj, phij, bj, aj, use_numba=True) -> PairDistance:
    """rect_rect_distance over 1-d arrays of pairs, compiled when numba is there."""
    if not (use_numba and HAVE_NUMBA):
        return rect_rect_distance(xi, yi, phii, bi, ai, xj, yj, phij, bj, aj)
    args = np.broadcast_arrays(
        *(np.asarray(v, dtype=float) for v in (xi, yi, phii, bi, ai, xj, yj, phij, bj, aj))
    )
    flat = [np.ascontiguousarray(a.reshape(-1)) for a in args]
    out = _rect_rect_all(*flat)
    shape = args[0].shape
    grad_i, grad_j = out[:, 1:4].reshape(shape + (3,)), out[:, 4:7].reshape(shape + (3,))
    return PairDistance(np.ascontiguousarray(out[:, 0]).reshape(shape), grad_i, grad_j)
