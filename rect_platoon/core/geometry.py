"""Rectangle geometry of the paper's Section II, vectorised over arrays of shapes.

Conventions (the whole core uses them): a rectangle is its centre ``(x_m, y_m)``, its heading
``phi_rad`` (counter-clockwise from +x), its length ``b`` along the heading and its width ``a``
across it. Arrays broadcast: every function takes arrays of equal (or broadcastable) shape and
returns arrays of that shape, so one call answers a question for every candidate pair.

Distances are *signed*: positive is the exact Euclidean gap between disjoint shapes, zero is
touching, negative is penetration (the depth of the minimum translation that separates the two
shapes, from a separating-axis test). Equation [14] alone reports a positive gap for two long
rectangles crossed like a plus sign; :func:`rect_rect_distance` detects that case.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# Vertex signs in the body frame, in the paper's order [1]-[4]: front-left, front-right,
# rear-right, rear-left. Walking 1 -> 2 -> 3 -> 4 goes clockwise around the rectangle.
_VERTEX_SIGNS = np.array([[1.0, 1.0], [1.0, -1.0], [-1.0, -1.0], [-1.0, 1.0]])


def vertices(x, y, phi, length, width, inflate=0.0) -> np.ndarray:
    """Corners [1]-[4] (or the escape points [62]-[65] with ``inflate = alpha_i``).

    Returns shape ``(..., 4, 2)``: front-left, front-right, rear-right, rear-left.
    """
    x, y, phi, length, width, inflate = np.broadcast_arrays(
        *(np.asarray(v, dtype=float) for v in (x, y, phi, length, width, inflate))
    )
    c, s = np.cos(phi)[..., None], np.sin(phi)[..., None]
    hb = (length / 2 + inflate)[..., None] * _VERTEX_SIGNS[:, 0]
    ha = (width / 2 + inflate)[..., None] * _VERTEX_SIGNS[:, 1]
    vx = x[..., None] + hb * c - ha * s
    vy = y[..., None] + hb * s + ha * c
    return np.stack([vx, vy], axis=-1)


def to_body(px, py, x, y, phi):
    """World point(s) P seen from a frame at (x, y) with heading phi: R(phi) (P - p) [8], [9]."""
    c, s = np.cos(phi), np.sin(phi)
    dx, dy = px - x, py - y
    return c * dx + s * dy, -s * dx + c * dy


@dataclass(frozen=True)
class PointRect:
    """Distance from points to rectangles [11]-[13] with what its gradient needs.

    ``dist`` is xi (zero inside). ``cx, cy`` is the closest point of the rectangle (world),
    ``nx, ny`` the unit vector from it towards the point (zero where the point is inside).
    """

    dist: np.ndarray
    cx: np.ndarray
    cy: np.ndarray
    nx: np.ndarray
    ny: np.ndarray


def point_rect(px, py, x, y, phi, length, width) -> PointRect:
    """xi_i(P) of [13] for points P and rectangles i, broadcast together."""
    c, s = np.cos(phi), np.sin(phi)
    lx, ly = to_body(px, py, x, y, phi)
    hb, ha = np.asarray(length) / 2, np.asarray(width) / 2
    qx = np.minimum(np.maximum(lx, -hb), hb)  # np.clip is slow on small arrays
    qy = np.minimum(np.maximum(ly, -ha), ha)
    fx, fy = lx - qx, ly - qy  # [11], [12] with their signs kept for the direction
    dist = np.hypot(fx, fy)
    safe = np.where(dist > 0, dist, 1.0)
    ux, uy = np.where(dist > 0, fx / safe, 0.0), np.where(dist > 0, fy / safe, 0.0)
    # body -> world is R(phi)^T
    cx, cy = x + c * qx - s * qy, y + s * qx + c * qy
    return PointRect(dist, cx, cy, c * ux - s * uy, s * ux + c * uy)


def _half_extent(length, width, c, s, ax, ay):
    """Half the width of a rectangle's projection on the unit axis (ax, ay)."""
    return length / 2 * np.abs(c * ax + s * ay) + width / 2 * np.abs(-s * ax + c * ay)


def sat_separation(xi, yi, phii, bi, ai, xj, yj, phij, bj, aj) -> np.ndarray:
    """Largest separation over the four edge normals (separating-axis test).

    Positive means disjoint (a lower bound of the gap); zero or negative means the rectangles
    touch or overlap, and then its value is minus the penetration depth.
    """
    ci, si, cj, sj = np.cos(phii), np.sin(phii), np.cos(phij), np.sin(phij)
    dx, dy = xj - xi, yj - yi
    best = None
    for ax, ay in ((ci, si), (-si, ci), (cj, sj), (-sj, cj)):
        sep = (
            np.abs(dx * ax + dy * ay)
            - _half_extent(bi, ai, ci, si, ax, ay)
            - _half_extent(bj, aj, cj, sj, ax, ay)
        )
        best = sep if best is None else np.maximum(best, sep)
    return best


@dataclass(frozen=True)
class PairDistance:
    """Signed rectangle-rectangle distance with its gradients w.r.t. both poses.

    ``grad_i`` and ``grad_j`` have shape ``(..., 3)``: d(dist)/d(x, y, phi) of rectangle i and
    of rectangle j. They are exact where the minimum of [14] is attained by one vertex-edge
    pair (almost everywhere); at overlap they point along the centre line, a fallback the
    guarded integrator never needs.
    """

    dist: np.ndarray
    grad_i: np.ndarray
    grad_j: np.ndarray


def _perp_dot(nx, ny, rx, ry):
    """n . (d r / d phi) for a point at offset r from the centre of a rotating body."""
    return -nx * ry + ny * rx


def rect_rect_distance(xi, yi, phii, bi, ai, xj, yj, phij, bj, aj) -> PairDistance:
    """d_ij of [14], signed (penetration is negative), with gradients for the control law."""
    args = np.broadcast_arrays(
        *(np.asarray(v, dtype=float) for v in (xi, yi, phii, bi, ai, xj, yj, phij, bj, aj))
    )
    xi, yi, phii, bi, ai, xj, yj, phij, bj, aj = args
    vi = vertices(xi, yi, phii, bi, ai)  # (..., 4, 2)
    vj = vertices(xj, yj, phij, bj, aj)
    e = (Ellipsis, None)
    # vertices of i against rectangle j, then vertices of j against rectangle i
    pij = point_rect(vi[..., 0], vi[..., 1], xj[e], yj[e], phij[e], bj[e], aj[e])
    pji = point_rect(vj[..., 0], vj[..., 1], xi[e], yi[e], phii[e], bi[e], ai[e])
    dist8 = np.concatenate([pij.dist, pji.dist], axis=-1)  # (..., 8)
    k = np.argmin(dist8, axis=-1)
    dist = np.take_along_axis(dist8, k[..., None], axis=-1)[..., 0]

    def pick(a_ij, a_ji):
        both = np.concatenate([a_ij, a_ji], axis=-1)
        return np.take_along_axis(both, k[..., None], axis=-1)[..., 0]

    nx, ny = pick(pij.nx, -pji.nx), pick(pij.ny, -pji.ny)  # unit vector from j towards i
    # the two witness points: on i (a vertex of i, or the closest point of i) and on j
    wix, wiy = pick(vi[..., 0], pji.cx), pick(vi[..., 1], pji.cy)
    wjx, wjy = pick(pij.cx, vj[..., 0]), pick(pij.cy, vj[..., 1])

    sep = sat_separation(xi, yi, phii, bi, ai, xj, yj, phij, bj, aj)
    overlap = sep <= 0
    if np.any(overlap):
        dist = np.where(overlap, sep, dist)
        cx, cy = xi - xj, yi - yj
        cn = np.hypot(cx, cy)
        safe = np.where(cn > 0, cn, 1.0)
        # coincident centres: any unit push will do; +x
        nx = np.where(overlap, np.where(cn > 0, cx / safe, 1.0), nx)
        ny = np.where(overlap, cy / safe, ny)
        wix, wiy = np.where(overlap, xi, wix), np.where(overlap, yi, wiy)
        wjx, wjy = np.where(overlap, xj, wjx), np.where(overlap, yj, wjy)

    grad_i = np.stack([nx, ny, _perp_dot(nx, ny, wix - xi, wiy - yi)], axis=-1)
    grad_j = np.stack([-nx, -ny, _perp_dot(-nx, -ny, wjx - xj, wjy - yj)], axis=-1)
    return PairDistance(dist, grad_i, grad_j)


def rect_circle_distance(xi, yi, phii, bi, ai, cx, cy, r) -> PairDistance:
    """dhat_ik of [17]: gap between rectangle i and a circle, signed, with its gradient.

    Negative where they overlap (the circle's centre inside the rectangle gives -r).
    ``grad_j`` is the gradient w.r.t. the circle's centre (its phi entry is 0).
    """
    args = np.broadcast_arrays(
        *(np.asarray(v, dtype=float) for v in (xi, yi, phii, bi, ai, cx, cy, r))
    )
    xi, yi, phii, bi, ai, cx, cy, r = args
    pr = point_rect(cx, cy, xi, yi, phii, bi, ai)
    nx, ny = -pr.nx, -pr.ny  # from the circle towards the rectangle
    inside = pr.dist <= 0
    if np.any(inside):
        dx, dy = xi - cx, yi - cy
        dn = np.hypot(dx, dy)
        safe = np.where(dn > 0, dn, 1.0)
        nx = np.where(inside, np.where(dn > 0, dx / safe, 1.0), nx)
        ny = np.where(inside, dy / safe, ny)
    grad_i = np.stack([nx, ny, _perp_dot(nx, ny, pr.cx - xi, pr.cy - yi)], axis=-1)
    grad_j = np.stack([-nx, -ny, np.zeros_like(nx)], axis=-1)
    return PairDistance(pr.dist - r, grad_i, grad_j)


def half_diagonal(length, width):
    """sqrt(a^2 + b^2) / 2: the radius of the circle around a rectangle (part of [66], [71])."""
    return np.hypot(length, width) / 2


def segment_rect_distance(p0x, p0y, p1x, p1y, x, y, phi, length, width):
    """Distance from the segment P0 P1 to a rectangle (zero when they intersect).

    Used for the release test of Algorithm 1, line 31. Exact: the minimum is either an end
    point against the rectangle, or a rectangle corner against the segment, or zero when the
    segment crosses an edge.
    """
    p0x, p0y, p1x, p1y, x, y, phi, length, width = np.broadcast_arrays(
        *(np.asarray(v, dtype=float) for v in (p0x, p0y, p1x, p1y, x, y, phi, length, width))
    )
    d0 = point_rect(p0x, p0y, x, y, phi, length, width).dist
    d1 = point_rect(p1x, p1y, x, y, phi, length, width).dist
    best = np.minimum(d0, d1)
    v = vertices(x, y, phi, length, width)
    sx, sy = (p1x - p0x)[..., None], (p1y - p0y)[..., None]
    ss = sx * sx + sy * sy
    t = np.clip(
        ((v[..., 0] - p0x[..., None]) * sx + (v[..., 1] - p0y[..., None]) * sy)
        / np.where(ss > 0, ss, 1.0),
        0.0,
        1.0,
    )
    dv = np.hypot(p0x[..., None] + t * sx - v[..., 0], p0y[..., None] + t * sy - v[..., 1])
    best = np.minimum(best, dv.min(axis=-1))
    # crossing: the segment, seen in the body frame, intersects the box (slab test)
    lx0, ly0 = to_body(p0x, p0y, x, y, phi)
    lx1, ly1 = to_body(p1x, p1y, x, y, phi)
    crosses = _segment_hits_box(lx0, ly0, lx1, ly1, np.asarray(length) / 2, np.asarray(width) / 2)
    return np.where(crosses, 0.0, best)


def _segment_hits_box(x0, y0, x1, y1, hx, hy):
    """Liang-Barsky slab test of a segment against the axis-aligned box |x|<=hx, |y|<=hy."""
    dx, dy = x1 - x0, y1 - y0
    t0 = np.zeros(np.broadcast(x0, hx).shape)
    t1 = np.ones_like(t0)
    ok = np.ones(t0.shape, dtype=bool)
    for p, d, h in ((x0, dx, hx), (y0, dy, hy)):
        with np.errstate(divide="ignore", invalid="ignore"):
            ta, tb = (-h - p) / d, (h - p) / d
        lo, hi = np.minimum(ta, tb), np.maximum(ta, tb)
        par = d == 0
        ok &= ~(par & (np.abs(p) > h))
        t0 = np.where(par, t0, np.maximum(t0, lo))
        t1 = np.where(par, t1, np.minimum(t1, hi))
    return ok & (t0 <= t1)


def segment_point_distance(p0x, p0y, p1x, p1y, qx, qy):
    """Distance from the segment P0 P1 to the point Q."""
    sx, sy = p1x - p0x, p1y - p0y
    ss = sx * sx + sy * sy
    t = np.clip(((qx - p0x) * sx + (qy - p0y) * sy) / np.where(ss > 0, ss, 1.0), 0.0, 1.0)
    return np.hypot(p0x + t * sx - qx, p0y + t * sy - qy)


def sweep_separation(x, y, phi, length, width, dx, dy, ox, oy, ophi, olength, owidth):
    """Separation of a rectangle swept along (dx, dy) from another rectangle.

    The swept shape is the convex hull of the rectangle at its start and at its end; its edge
    normals are the rectangle's two axes and the normal of the sweep, so a separating-axis
    test over those and the other rectangle's two axes is exact for overlap: positive means
    the sweep misses the other rectangle (and is then a lower bound of the gap), zero or
    negative means the rectangle would touch it on the way. Scalars (a float back), or arrays
    that broadcast together (one separation each).
    """
    c, s = np.cos(phi), np.sin(phi)
    oc, os_ = np.cos(ophi), np.sin(ophi)
    norm = np.hypot(dx, dy)
    with np.errstate(invalid="ignore", divide="ignore"):
        # no sweep: the rectangle's own first axis once more (it changes nothing)
        nx, ny = np.where(norm > 0, -dy / norm, c), np.where(norm > 0, dx / norm, s)
    best = -np.inf
    for ax, ay in [(c, s), (-s, c), (oc, os_), (-os_, oc), (nx, ny)]:
        centre = x * ax + y * ay
        shift = dx * ax + dy * ay
        h = _half_extent(length, width, c, s, ax, ay)
        lo = np.minimum(centre, centre + shift) - h
        hi = np.maximum(centre, centre + shift) + h
        oc_ = ox * ax + oy * ay
        oh = _half_extent(olength, owidth, oc, os_, ax, ay)
        best = np.maximum(best, np.maximum(oc_ - oh - hi, lo - (oc_ + oh)))
    return float(best) if np.ndim(best) == 0 else best
