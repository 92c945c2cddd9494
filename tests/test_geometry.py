"""Tests of rect_platoon.core.geometry against independent oracles.

Oracles used here, none of which share code with the library's distance routines:

* shapely distances between the polygons of the two rectangles (exact Euclidean gap when
  disjoint, zero when they intersect);
* the Minkowski difference A - B (convex hull of the 16 vertex differences): the signed
  distance of two convex shapes is the distance from the origin to that hull when the origin
  is outside, and minus the distance from the origin to its boundary (the minimum translation
  depth) when it is inside;
* hand-computed numbers for a catalogue of awkward cases;
* central finite differences for the gradients.

Rectangles are tuples (x, y, phi, length, width): length along the heading, width across it.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from bits import same_bits
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rect_platoon.core.geometry import (
    point_rect,
    rect_circle_distance,
    rect_rect_distance,
    segment_rect_distance,
    sweep_separation,
    vertices,
)

PI = math.pi
S2 = math.sqrt(2.0)

# --------------------------------------------------------------------------------------------
# Catalogue of awkward cases: (name, rect_i, rect_j, expected signed distance or None)
# Expected values are worked out by hand; None means "no closed form here, oracle only".
# --------------------------------------------------------------------------------------------
CATALOGUE = [
    # touching edges (full shared edge, and a partial shared edge)
    ("touch_edge_full", (0, 0, 0, 4, 2), (4, 0, 0, 4, 2), 0.0),
    ("touch_edge_partial", (0, 0, 0, 4, 2), (1, 2, 0, 4, 2), 0.0),
    (
        "touch_edge_rotated_30deg",
        (0, 0, PI / 6, 4, 2),
        (4 * math.cos(PI / 6), 4 * math.sin(PI / 6), PI / 6, 4, 2),
        0.0,
    ),
    # identical rectangles: the cheapest way out is across the short side
    ("identical", (1, 2, 0.7, 4, 2), (1, 2, 0.7, 4, 2), -2.0),
    ("identical_square", (0, 0, 0, 3, 3), (0, 0, 0, 3, 3), -3.0),
    # plus sign: two 0.5 x 10 rectangles crossed on the same centre
    ("plus_centred", (0, 0, 0, 10, 0.5), (0, 0, PI / 2, 10, 0.5), -5.25),
    ("plus_centred_rotated", (0, 0, 0.3, 10, 0.5), (0, 0, 0.3 + PI / 2, 10, 0.5), -5.25),
    # offset plus signs where no vertex of either lies inside the other
    ("plus_offset_2_-3", (0, 0, 0, 10, 0.5), (2, -3, PI / 2, 10, 0.5), -2.25),
    ("plus_offset_4.5_4.5", (0, 0, 0, 10, 0.5), (4.5, 4.5, PI / 2, 10, 0.5), -0.75),
    ("plus_offset_-4_1", (0, 0, 0, 10, 0.5), (-4, 1, PI / 2, 10, 0.5), -1.25),
    ("plus_oblique_60deg", (0, 0, 0, 10, 0.5), (0.5, 0.2, PI / 3, 10, 0.5), None),
    # 90-degree headings
    ("heading_90_side_by_side", (0, 0, PI / 2, 4, 2), (3, 0, PI / 2, 4, 2), 1.0),
    ("heading_90_vs_-90_nose_to_nose", (0, 0, PI / 2, 4, 2), (0, 5, -PI / 2, 4, 2), 1.0),
    ("heading_90_vs_0", (0, 0, PI / 2, 4, 2), (4, 0, 0, 4, 2), 1.0),
    ("heading_180_gap", (0, 0, PI, 4, 2), (5, 0, 0, 4, 2), 1.0),
    # corner-to-corner touching, and corner-of-a-diamond touching a corner / an edge
    ("corner_corner", (0, 0, 0, 2, 2), (2, 2, 0, 2, 2), 0.0),
    ("corner_corner_diamond", (0, 0, 0, 2, 2), (1 + S2, 1, PI / 4, 2, 2), 0.0),
    ("diamond_vertex_on_edge", (0, 0, 0, 2, 2), (1 + S2, 0, PI / 4, 2, 2), 0.0),
    ("corner_corner_gap", (0, 0, 0, 2, 2), (3, 3, 0, 2, 2), S2),
    # one inside the other
    ("inside_axis_aligned", (0, 0, 0, 10, 6), (1, 0.5, 0, 2, 1), -3.0),
    ("inside_rotated", (0, 0, 0, 10, 6), (1, 0.5, 0.3, 2, 1), None),
    # huge coordinates
    ("huge_touch", (1e6, 1e6, 0, 4, 2), (1e6 + 4, 1e6, 0, 4, 2), 0.0),
    ("huge_gap", (1e6, -1e6, 0, 4, 2), (1e6 + 5, -1e6, 0, 4, 2), 1.0),
    ("huge_plus", (1e6, 1e6, 0, 10, 0.5), (1e6, 1e6, PI / 2, 10, 0.5), -5.25),
    (
        "huge_rotated_gap",
        (1e6, 1e6, 0.3, 4, 2),
        (1e6 + 5 * math.cos(0.3), 1e6 + 5 * math.sin(0.3), 0.3, 4, 2),
        1.0,
    ),
    # tiny sizes
    ("tiny_gap", (0, 0, 0, 1e-3, 1e-3), (2e-3, 0, 0, 1e-3, 1e-3), 1e-3),
    ("tiny_touch", (0, 0, 0, 1e-3, 1e-3), (1e-3, 0, 0, 1e-3, 1e-3), 0.0),
    ("tiny_overlap", (0, 0, 0, 1e-3, 1e-3), (5e-4, 0, 0, 1e-3, 1e-3), -5e-4),
    ("tiny_rotated_gap", (0, 0, 0.4, 1e-3, 5e-4), (3e-3, 1e-3, -1.1, 1e-3, 5e-4), None),
]

CATALOGUE_PAIRS = [(ri, rj) for _, ri, rj, _ in CATALOGUE]
CATALOGUE_IDS = [name for name, *_ in CATALOGUE]


# --------------------------------------------------------------------------------------------
# helpers (test-side oracles)
# --------------------------------------------------------------------------------------------
def _arr(rects):
    return np.atleast_2d(np.asarray(rects, dtype=float))


def _random_rects(rng, n, min_size, max_size):
    """(n, 5) random rectangles: centres in [-5, 5]^2, any heading, sides in the range."""
    return np.column_stack(
        [
            rng.uniform(-5, 5, n),
            rng.uniform(-5, 5, n),
            rng.uniform(-PI, PI, n),
            rng.uniform(min_size, max_size, n),
            rng.uniform(min_size, max_size, n),
        ]
    )


def _polys(R):
    R = _arr(R)
    return shapely.polygons(vertices(*R.T))


def _overlap_area(pa, pb):
    """Area of pa & pb with pa shrunk by 1e-9 first: GEOS overlays of exactly collinear,
    touching edges can report a spurious full-area intersection; shrinking removes that."""
    return shapely.area(shapely.intersection(shapely.buffer(pa, -1e-9, join_style="mitre"), pb))


def _dist(Ri, Rj):
    Ri, Rj = _arr(Ri), _arr(Rj)
    return rect_rect_distance(*Ri.T, *Rj.T)


def _minkowski(Ri, Rj):
    """Hull of A - B and the signed distance it implies (origin outside: gap, inside: -depth)."""
    Ri, Rj = _arr(Ri), _arr(Rj)
    vi, vj = vertices(*Ri.T), vertices(*Rj.T)
    diff = (vi[:, :, None, :] - vj[:, None, :, :]).reshape(len(Ri), 16, 2)
    hull = shapely.convex_hull(shapely.multipoints(diff))
    origin = shapely.points(np.zeros((len(Ri), 2)))
    inside = shapely.intersects(hull, origin)
    d_out = shapely.distance(hull, origin)
    d_in = shapely.distance(shapely.boundary(hull), origin)
    return hull, inside, np.where(inside, -d_in, d_out)


def _tol(Ri, Rj, base=1e-9):
    """Absolute tolerance: 1e-9, widened by the coordinates' float resolution (1e6 -> 1e-10)."""
    Ri, Rj = _arr(Ri), _arr(Rj)
    scale = np.maximum(np.abs(Ri[:, :2]).max(axis=1), np.abs(Rj[:, :2]).max(axis=1))
    return base + 1e-15 * scale


def _random_pairs(rng, n):
    """A mix of overlapping, disjoint and nearly touching pairs, long-thin ones included."""
    Ri = np.empty((n, 5))
    Rj = np.empty((n, 5))
    for R in (Ri, Rj):
        R[:, 2] = rng.uniform(-PI, PI, n)
        snap = rng.random(n) < 0.15
        R[snap, 2] = rng.integers(-2, 3, snap.sum()) * PI / 2
        R[:, 3] = np.exp(rng.uniform(np.log(0.05), np.log(10.0), n))
        R[:, 4] = np.exp(rng.uniform(np.log(0.05), np.log(10.0), n))
    # a share of long thin rectangles (plus-sign crossings)
    thin = rng.random(n) < 0.2
    for R in (Ri, Rj):
        R[thin, 3] = rng.uniform(5, 20, thin.sum())
        R[thin, 4] = rng.uniform(0.05, 0.6, thin.sum())
    # a share of parallel / perpendicular pairs
    par = rng.random(n) < 0.1
    Rj[par, 2] = Ri[par, 2] + rng.integers(0, 4, par.sum()) * PI / 2
    Ri[:, :2] = rng.uniform(-5, 5, (n, 2))
    reach = (np.maximum(Ri[:, 3], Ri[:, 4]) + np.maximum(Rj[:, 3], Rj[:, 4])) / 2
    s = reach * rng.uniform(0.05, 1.3, n)
    Rj[:, :2] = Ri[:, :2] + rng.uniform(-1, 1, (n, 2)) * s[:, None]
    return Ri, Rj


def _touching_pairs(rng, n):
    """Rectangle j placed outside i with one of its vertices on the boundary of i."""
    Ri = np.column_stack(
        [
            rng.uniform(-10, 10, n),
            rng.uniform(-10, 10, n),
            rng.uniform(-PI, PI, n),
            rng.uniform(0.1, 8, n),
            rng.uniform(0.1, 8, n),
        ]
    )
    v = vertices(*Ri.T)
    e = rng.integers(0, 4, n)
    a, b = v[np.arange(n), e], v[np.arange(n), (e + 1) % 4]
    t = rng.uniform(0, 1, n)
    t[rng.random(n) < 0.15] = 0.0  # vertex on vertex
    P = a + t[:, None] * (b - a)
    d = b - a
    nrm = np.column_stack([-d[:, 1], d[:, 0]]) / np.hypot(d[:, 0], d[:, 1])[:, None]  # outward
    theta = rng.uniform(-PI / 2, 0, n)
    theta[rng.random(n) < 0.15] = 0.0  # edge on edge
    ang_n = np.arctan2(nrm[:, 1], nrm[:, 0])
    phij = ang_n + theta
    e1 = np.column_stack([np.cos(phij), np.sin(phij)])
    e2 = np.column_stack([-np.sin(phij), np.cos(phij)])
    L1, L2 = rng.uniform(0.1, 8, n), rng.uniform(0.1, 8, n)
    cj = P + L1[:, None] / 2 * e1 + L2[:, None] / 2 * e2
    Rj = np.column_stack([cj, phij, L1, L2])
    return Ri, Rj


def _rigid(R, theta, tx, ty):
    R = _arr(R).copy()
    c, s = np.cos(theta), np.sin(theta)
    x, y = R[:, 0].copy(), R[:, 1].copy()
    R[:, 0] = c * x - s * y + tx
    R[:, 1] = s * x + c * y + ty
    R[:, 2] = R[:, 2] + theta
    return R


def _vertex_distances(Ri, Rj):
    """The 8 distances of [14] (vertices of i to j, vertices of j to i), from shapely."""
    Ri, Rj = _arr(Ri), _arr(Rj)
    vi, vj = vertices(*Ri.T), vertices(*Rj.T)
    pi_, pj_ = _polys(Ri), _polys(Rj)
    d_ij = shapely.distance(shapely.points(vi), pj_[:, None])
    d_ji = shapely.distance(shapely.points(vj), pi_[:, None])
    return np.concatenate([d_ij, d_ji], axis=1)


SEEDS = st.integers(min_value=0, max_value=2**32 - 1)
BATCH_SETTINGS = settings(
    max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)

coord = st.floats(-30, 30, allow_nan=False, allow_infinity=False)
angle = st.one_of(
    st.floats(-2 * PI, 2 * PI, allow_nan=False),
    st.sampled_from([0.0, PI / 2, PI, -PI / 2, PI / 4, 3 * PI / 2]),
)
size = st.floats(1e-3, 20, allow_nan=False)
rect_st = st.tuples(coord, coord, angle, size, size)


# --------------------------------------------------------------------------------------------
# vertices
# --------------------------------------------------------------------------------------------
def test_vertices_order_phi_zero_explicit():
    v = vertices(1.0, 2.0, 0.0, 4.0, 2.0)
    expected = np.array([[3.0, 3.0], [3.0, 1.0], [-1.0, 1.0], [-1.0, 3.0]])  # FL, FR, RR, RL
    assert v.shape == (4, 2)
    np.testing.assert_allclose(v, expected, atol=1e-15)


def test_vertices_order_phi_half_pi_explicit():
    # heading +y: front is +y, left is -x
    v = vertices(1.0, 2.0, PI / 2, 4.0, 2.0)
    expected = np.array([[0.0, 4.0], [2.0, 4.0], [2.0, 0.0], [0.0, 0.0]])
    np.testing.assert_allclose(v, expected, atol=1e-14)


def test_vertices_inflate_matches_grown_rectangle():
    v = vertices(0.5, -1.0, 0.9, 3.0, 1.0, inflate=0.7)
    w = vertices(0.5, -1.0, 0.9, 3.0 + 1.4, 1.0 + 1.4)
    np.testing.assert_allclose(v, w, atol=1e-14)


@given(seed=SEEDS)
@BATCH_SETTINGS
def test_vertices_match_formulas_and_are_clockwise(seed):
    rng = np.random.default_rng(seed)
    n = 500
    x, y = rng.uniform(-50, 50, n), rng.uniform(-50, 50, n)
    phi = rng.uniform(-4 * PI, 4 * PI, n)
    b, a = rng.uniform(0.01, 10, n), rng.uniform(0.01, 10, n)
    v = vertices(x, y, phi, b, a)
    assert v.shape == (n, 4, 2)
    c, s = np.cos(phi), np.sin(phi)
    lit = np.stack(
        [  # FORMULAS.md [1]-[4], written out literally
            np.stack([x + b / 2 * c - a / 2 * s, y + b / 2 * s + a / 2 * c], -1),
            np.stack([x + b / 2 * c + a / 2 * s, y + b / 2 * s - a / 2 * c], -1),
            np.stack([x - b / 2 * c + a / 2 * s, y - b / 2 * s - a / 2 * c], -1),
            np.stack([x - b / 2 * c - a / 2 * s, y - b / 2 * s + a / 2 * c], -1),
        ],
        axis=1,
    )
    np.testing.assert_allclose(v, lit, atol=1e-12)
    # clockwise: shapely says not ccw, shoelace signed area is -a*b
    assert not shapely.is_ccw(shapely.linearrings(v)).any()
    xs, ys = v[..., 0], v[..., 1]
    signed = 0.5 * np.sum(xs * np.roll(ys, -1, axis=1) - np.roll(xs, -1, axis=1) * ys, axis=1)
    np.testing.assert_allclose(signed, -a * b, rtol=1e-9, atol=1e-9)
    # vertex 1 is front-left in the body frame
    r = v[:, 0] - np.column_stack([x, y])
    np.testing.assert_allclose(r[:, 0] * c + r[:, 1] * s, b / 2, atol=1e-9)
    np.testing.assert_allclose(-r[:, 0] * s + r[:, 1] * c, a / 2, atol=1e-9)


# --------------------------------------------------------------------------------------------
# point_rect
# --------------------------------------------------------------------------------------------
@given(seed=SEEDS)
@BATCH_SETTINGS
def test_point_rect_against_shapely(seed):
    rng = np.random.default_rng(seed)
    n = 2000
    R = _random_rects(rng, n, 0.05, 6)
    P = R[:, :2] + rng.uniform(-6, 6, (n, 2))
    pr = point_rect(P[:, 0], P[:, 1], *R.T)
    poly = _polys(R)
    pts = shapely.points(P)
    inside = shapely.contains(poly, pts)
    ref = shapely.distance(poly, pts)
    assert inside.sum() > 50 and (~inside).sum() > 50
    assert np.all(pr.dist[inside] == 0.0)
    np.testing.assert_allclose(pr.dist, ref, atol=1e-9)
    # the reported closest point is on the rectangle, at the reported distance from P
    assert np.all(shapely.distance(poly, shapely.points(np.column_stack([pr.cx, pr.cy]))) < 1e-9)
    np.testing.assert_allclose(np.hypot(P[:, 0] - pr.cx, P[:, 1] - pr.cy), pr.dist, atol=1e-9)
    # the normal is the unit vector from the closest point towards P (outside), zero inside
    out = ~inside & (ref > 1e-9)
    np.testing.assert_allclose(np.hypot(pr.nx, pr.ny)[out], 1.0, atol=1e-12)
    np.testing.assert_allclose(pr.nx[out] * pr.dist[out], (P[:, 0] - pr.cx)[out], atol=1e-9)
    np.testing.assert_allclose(pr.ny[out] * pr.dist[out], (P[:, 1] - pr.cy)[out], atol=1e-9)
    assert np.all(pr.nx[inside] == 0) and np.all(pr.ny[inside] == 0)


def test_point_rect_explicit():
    # rectangle centred (1, 2), heading +y, length 4 (along y), width 2 (along x)
    pr = point_rect(
        np.array([1.0, 4.0, 1.0, 4.0]), np.array([2.5, 2.0, 7.0, 6.0]), 1.0, 2.0, PI / 2, 4.0, 2.0
    )
    np.testing.assert_allclose(pr.dist, [0.0, 2.0, 3.0, math.hypot(2.0, 2.0)], atol=1e-12)


# --------------------------------------------------------------------------------------------
# rect_rect_distance: catalogue
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "name,ri,rj,expected",
    [c for c in CATALOGUE if c[3] is not None],
    ids=[c[0] for c in CATALOGUE if c[3] is not None],
)
def test_catalogue_expected_value(name, ri, rj, expected):
    d = float(_dist(ri, rj).dist[0])
    assert d == pytest.approx(expected, abs=float(_tol(ri, rj)[0]))


@pytest.mark.parametrize("name,ri,rj,expected", CATALOGUE, ids=CATALOGUE_IDS)
def test_catalogue_against_oracles(name, ri, rj, expected):
    res = _dist(ri, rj)
    d = float(res.dist[0])
    tol = float(_tol(ri, rj)[0])
    _, _, signed = _minkowski(ri, rj)
    assert d == pytest.approx(float(signed[0]), abs=tol)
    pi_, pj_ = _polys(ri)[0], _polys(rj)[0]
    if shapely.intersects(pi_, pj_):
        assert d <= tol
    else:
        assert d == pytest.approx(shapely.distance(pi_, pj_), abs=tol)
    # symmetry and a rigid motion on the catalogue too
    assert float(_dist(rj, ri).dist[0]) == pytest.approx(d, abs=tol)
    moved = _dist(_rigid(ri, 1.234, -3.0, 7.0), _rigid(rj, 1.234, -3.0, 7.0)).dist[0]
    assert float(moved) == pytest.approx(d, abs=tol * 10)
    assert np.all(np.isfinite(res.grad_i)) and np.all(np.isfinite(res.grad_j))


@pytest.mark.parametrize("name", [n for n in CATALOGUE_IDS if n.startswith("plus")] + ["huge_plus"])
def test_plus_sign_is_penetration_without_vertex_inside(name):
    _, ri, rj, _ = next(c for c in CATALOGUE if c[0] == name)
    pi_, pj_ = _polys(ri)[0], _polys(rj)[0]
    # precondition of the case: they overlap with area, yet no vertex of one is in the other
    assert _overlap_area(pi_, pj_) > 1e-3
    vi, vj = vertices(*ri), vertices(*rj)
    assert not shapely.intersects(pj_, shapely.points(vi)).any()
    assert not shapely.intersects(pi_, shapely.points(vj)).any()
    # the property: never a positive gap on penetration
    assert float(_dist(ri, rj).dist[0]) < -0.1
    assert float(_dist(rj, ri).dist[0]) < -0.1


# --------------------------------------------------------------------------------------------
# rect_rect_distance: random pairs
# --------------------------------------------------------------------------------------------
@given(ri=rect_st, rj=rect_st)
@settings(max_examples=2000, deadline=None)
def test_distance_matches_shapely_per_example(ri, rj):
    d = float(_dist(ri, rj).dist[0])
    pi_, pj_ = _polys(ri)[0], _polys(rj)[0]
    if shapely.intersects(pi_, pj_):
        assert d <= 1e-12
        if _overlap_area(pi_, pj_) > 1e-9:
            assert d < 0
    else:
        assert abs(d - shapely.distance(pi_, pj_)) < 1e-9
    _, _, signed = _minkowski(ri, rj)
    assert abs(d - float(signed[0])) < 1e-9


@given(seed=SEEDS)
@BATCH_SETTINGS
def test_distance_matches_shapely_batches(seed):
    rng = np.random.default_rng(seed)
    Ri, Rj = _random_pairs(rng, 3000)
    d = _dist(Ri, Rj).dist
    pi_, pj_ = _polys(Ri), _polys(Rj)
    inter = shapely.intersects(pi_, pj_)
    assert inter.sum() > 300 and (~inter).sum() > 300  # both regimes are exercised
    np.testing.assert_allclose(d[~inter], shapely.distance(pi_, pj_)[~inter], atol=1e-9)
    assert np.all(d[inter] <= 1e-12)
    area = _overlap_area(pi_, pj_)
    assert np.all(d[area > 1e-9] < 0)


@given(seed=SEEDS)
@BATCH_SETTINGS
def test_penetration_depth_is_minimum_translation(seed):
    rng = np.random.default_rng(seed)
    Ri, Rj = _random_pairs(rng, 3000)
    d = _dist(Ri, Rj).dist
    hull, inside, signed = _minkowski(Ri, Rj)
    np.testing.assert_allclose(d, signed, atol=1e-9)
    ov = inside & (d < -1e-3)
    assert ov.sum() > 300
    Ri, Rj, d, hull = Ri[ov], Rj[ov], d[ov], hull[ov]
    m = len(d)
    # (a) moving j by (1 + 1e-6) times the depth along the best direction separates them
    line = shapely.shortest_line(shapely.points(np.zeros((m, 2))), shapely.boundary(hull))
    q = shapely.get_coordinates(line).reshape(m, 2, 2)[:, 1]
    np.testing.assert_allclose(np.hypot(q[:, 0], q[:, 1]), -d, atol=1e-9)
    moved = Rj.copy()
    moved[:, :2] += q * (1 + 1e-6)
    after = _dist(Ri, moved).dist
    assert np.all(after > 0)
    assert np.all(after <= 1e-6 * -d + 1e-9)
    assert not shapely.intersects(_polys(Ri), _polys(moved)).any()
    # (b) no translation shorter than the depth separates them: try 16 directions
    for ang in np.linspace(0, 2 * PI, 16, endpoint=False):
        shifted = Rj.copy()
        shifted[:, 0] += (1 - 1e-6) * -d * np.cos(ang)
        shifted[:, 1] += (1 - 1e-6) * -d * np.sin(ang)
        assert shapely.intersects(_polys(Ri), _polys(shifted)).all()
        assert np.all(_dist(Ri, shifted).dist <= 1e-12)


@given(seed=SEEDS)
@BATCH_SETTINGS
def test_touching_pairs_have_zero_distance(seed):
    rng = np.random.default_rng(seed)
    Ri, Rj = _touching_pairs(rng, 2000)
    # precondition of the construction: shapely agrees they touch without overlapping
    pi_, pj_ = _polys(Ri), _polys(Rj)
    assert np.all(shapely.distance(pi_, pj_) < 1e-12)
    assert np.all(_overlap_area(pi_, pj_) < 1e-9)
    d = _dist(Ri, Rj).dist
    assert np.all(np.abs(d) < 1e-9)
    assert np.all(np.abs(_dist(Rj, Ri).dist) < 1e-9)
    # the same at a 1e6 offset (the coordinates' resolution is then ~1e-10)
    Ri2, Rj2 = Ri.copy(), Rj.copy()
    Ri2[:, :2] += 1e6
    Rj2[:, :2] += 1e6
    assert np.all(np.abs(_dist(Ri2, Rj2).dist) < 1e-9)


@given(seed=SEEDS)
@BATCH_SETTINGS
def test_tiny_rectangles_against_shapely(seed):
    rng = np.random.default_rng(seed)
    Ri, Rj = _random_pairs(rng, 2000)
    scale = 1e-3 / 10.0  # sizes down to 5e-6, up to 1e-3
    for R in (Ri, Rj):
        R[:, [0, 1, 3, 4]] *= scale
    d = _dist(Ri, Rj).dist
    _, _, signed = _minkowski(Ri, Rj)
    np.testing.assert_allclose(d, signed, atol=1e-12)
    pi_, pj_ = _polys(Ri), _polys(Rj)
    inter = shapely.intersects(pi_, pj_)
    np.testing.assert_allclose(d[~inter], shapely.distance(pi_, pj_)[~inter], atol=1e-12)
    assert np.all(d[inter] <= 1e-15)


# --------------------------------------------------------------------------------------------
# Lemma 1, symmetry, broadcasting
# --------------------------------------------------------------------------------------------
@given(seed=SEEDS)
@BATCH_SETTINGS
def test_lemma1_rigid_motion_invariance(seed):
    rng = np.random.default_rng(seed)
    n = 3000
    Ri, Rj = _random_pairs(rng, n)
    d = _dist(Ri, Rj).dist
    theta = rng.uniform(-3 * PI, 3 * PI, n)
    t = rng.uniform(-100, 100, (n, 2))
    d2 = _dist(_rigid(Ri, theta, *t.T), _rigid(Rj, theta, *t.T)).dist
    np.testing.assert_allclose(d2, d, rtol=1e-9, atol=1e-9 * (1 + np.abs(d)).max())
    # a rotation about a far point (1e6 away): the error budget is the coordinates' resolution
    big = rng.uniform(-1e6, 1e6, (n, 2))
    d3 = _dist(_rigid(Ri, theta, *big.T), _rigid(Rj, theta, *big.T)).dist
    np.testing.assert_allclose(d3, d, atol=1e-8)


@given(seed=SEEDS)
@BATCH_SETTINGS
def test_symmetry(seed):
    rng = np.random.default_rng(seed)
    Ri, Rj = _random_pairs(rng, 3000)
    a, b = _dist(Ri, Rj), _dist(Rj, Ri)
    np.testing.assert_allclose(a.dist, b.dist, atol=1e-12)
    # away from ties of [14], the gradient w.r.t. i seen from (i, j) is that w.r.t. i from (j, i)
    d8 = np.sort(_vertex_distances(Ri, Rj), axis=1)
    ok = (a.dist > 1e-3) & (d8[:, 1] - d8[:, 0] > 1e-4)
    assert ok.sum() > 300
    np.testing.assert_allclose(a.grad_i[ok], b.grad_j[ok], atol=1e-9)
    np.testing.assert_allclose(a.grad_j[ok], b.grad_i[ok], atol=1e-9)


def test_broadcasting_one_against_many():
    rng = np.random.default_rng(7)
    Ri, Rj = _random_pairs(rng, 50)
    one = Ri[0]
    res = rect_rect_distance(*one, *Rj.T)
    assert res.dist.shape == (50,) and res.grad_i.shape == (50, 3) and res.grad_j.shape == (50, 3)
    each = np.array([float(rect_rect_distance(*one, *r).dist) for r in Rj])
    np.testing.assert_allclose(res.dist, each, atol=1e-12)
    # 2-D batch shapes are kept
    res2 = rect_rect_distance(*(Ri.T.reshape(5, 5, 10)), *(Rj.T.reshape(5, 5, 10)))
    assert res2.dist.shape == (5, 10) and res2.grad_i.shape == (5, 10, 3)
    np.testing.assert_allclose(res2.dist.ravel(), _dist(Ri, Rj).dist, atol=1e-12)


# --------------------------------------------------------------------------------------------
# gradients
# --------------------------------------------------------------------------------------------
H = 1e-6


@given(seed=SEEDS)
@BATCH_SETTINGS
def test_rect_rect_gradient_finite_differences(seed):
    rng = np.random.default_rng(seed)
    Ri, Rj = _random_pairs(rng, 3000)
    P = np.concatenate([Ri, Rj], axis=1)
    res = rect_rect_distance(*P.T)
    d8 = np.sort(_vertex_distances(Ri, Rj), axis=1)
    ok = (res.dist > 1e-3) & (d8[:, 1] - d8[:, 0] > 1e-4)
    assert ok.sum() > 300
    P = P[ok]
    fd = np.empty((len(P), 6))
    for col, k in enumerate((0, 1, 2, 5, 6, 7)):
        up, dn = P.copy(), P.copy()
        up[:, k] += H
        dn[:, k] -= H
        fd[:, col] = (rect_rect_distance(*up.T).dist - rect_rect_distance(*dn.T).dist) / (2 * H)
    np.testing.assert_allclose(res.grad_i[ok], fd[:, :3], atol=1e-5)
    np.testing.assert_allclose(res.grad_j[ok], fd[:, 3:], atol=1e-5)


def test_overlap_gradient_points_along_centre_line():
    rng = np.random.default_rng(3)
    Ri, Rj = _random_pairs(rng, 2000)
    res = _dist(Ri, Rj)
    c = Ri[:, :2] - Rj[:, :2]
    cn = np.hypot(c[:, 0], c[:, 1])
    ov = (res.dist < 0) & (cn > 1e-6)
    assert ov.sum() > 100
    np.testing.assert_allclose(res.grad_i[ov, :2], c[ov] / cn[ov, None], atol=1e-12)
    np.testing.assert_allclose(res.grad_j[ov, :2], -c[ov] / cn[ov, None], atol=1e-12)


def test_overlap_gradient_coincident_centres_is_a_unit_push():
    res = rect_rect_distance(1.0, 2.0, 0.7, 4.0, 2.0, 1.0, 2.0, 0.7, 4.0, 2.0)
    assert float(res.dist) == pytest.approx(-2.0)
    assert math.hypot(res.grad_i[0], res.grad_i[1]) == pytest.approx(1.0)
    assert math.hypot(res.grad_j[0], res.grad_j[1]) == pytest.approx(1.0)


# --------------------------------------------------------------------------------------------
# rect_circle_distance
# --------------------------------------------------------------------------------------------
def _random_circles(rng, n):
    R = _random_rects(rng, n, 0.05, 8)
    C = R[:, :2] + rng.uniform(-8, 8, (n, 2))
    r = rng.uniform(0.01, 4, n)
    return R, C, r


@given(seed=SEEDS)
@BATCH_SETTINGS
def test_rect_circle_against_shapely(seed):
    rng = np.random.default_rng(seed)
    R, C, r = _random_circles(rng, 1000)
    res = rect_circle_distance(*R.T, C[:, 0], C[:, 1], r)
    poly = _polys(R)
    centres = shapely.points(C)
    inside = shapely.contains(poly, centres)
    xi = shapely.distance(poly, centres)
    assert inside.sum() > 25
    # exact value: distance to the centre minus r; centre inside the rectangle gives -r
    np.testing.assert_allclose(res.dist, xi - r, atol=1e-9)
    np.testing.assert_allclose(res.dist[inside], -r[inside], atol=1e-15)
    # against a 2048-gon circle (inscribed, so its gap exceeds the true one by < r * 1.2e-6)
    disks = shapely.buffer(centres, r, quad_segs=512)
    gap = shapely.distance(poly, disks)
    far = gap > 0
    assert far.sum() > 150
    err = gap[far] - res.dist[far]
    assert np.all(err >= -1e-9) and np.all(err <= r[far] * 1.2e-6 + 1e-9)
    # sign: penetration (the 2048-gon already overlaps) is never reported as a gap
    hit = shapely.intersects(poly, disks)
    assert hit.sum() > 150
    assert np.all(res.dist[hit] <= 1e-12)
    deep = shapely.area(shapely.intersection(poly, disks)) > 1e-9
    assert np.all(res.dist[deep] < 0)


@given(seed=SEEDS)
@BATCH_SETTINGS
def test_rect_circle_gradient_finite_differences(seed):
    rng = np.random.default_rng(seed)
    R, C, r = _random_circles(rng, 2000)
    P = np.column_stack([R, C, r])
    res = rect_circle_distance(*P.T)
    ok = shapely.distance(_polys(R), shapely.points(C)) > 1e-3
    assert ok.sum() > 300
    P = P[ok]
    fd = np.empty((len(P), 5))
    for col, k in enumerate((0, 1, 2, 5, 6)):
        up, dn = P.copy(), P.copy()
        up[:, k] += H
        dn[:, k] -= H
        fd[:, col] = (rect_circle_distance(*up.T).dist - rect_circle_distance(*dn.T).dist) / (2 * H)
    np.testing.assert_allclose(res.grad_i[ok], fd[:, :3], atol=1e-5)
    np.testing.assert_allclose(res.grad_j[ok, :2], fd[:, 3:], atol=1e-5)
    assert np.all(res.grad_j[:, 2] == 0)


def test_rect_circle_explicit():
    # rectangle 4 x 2 at the origin, heading 0; circles of radius 1
    cx = np.array([4.0, 0.0, 2.5, 0.0, 3.0])
    cy = np.array([0.0, 3.0, 0.0, 0.0, 2.0])
    res = rect_circle_distance(0.0, 0.0, 0.0, 4.0, 2.0, cx, cy, 1.0)
    np.testing.assert_allclose(res.dist, [1.0, 1.0, -0.5, -1.0, S2 - 1.0], atol=1e-12)


@given(seed=SEEDS)
@BATCH_SETTINGS
def test_rect_circle_rigid_motion_invariance(seed):
    rng = np.random.default_rng(seed)
    R, C, r = _random_circles(rng, 2000)
    d = rect_circle_distance(*R.T, C[:, 0], C[:, 1], r).dist
    th = rng.uniform(-PI, PI, 2000)
    t = rng.uniform(-100, 100, (2000, 2))
    R2 = _rigid(R, th, *t.T)
    C2 = np.column_stack(
        [
            np.cos(th) * C[:, 0] - np.sin(th) * C[:, 1] + t[:, 0],
            np.sin(th) * C[:, 0] + np.cos(th) * C[:, 1] + t[:, 1],
        ]
    )
    d2 = rect_circle_distance(*R2.T, C2[:, 0], C2[:, 1], r).dist
    np.testing.assert_allclose(d2, d, atol=1e-9)


# --------------------------------------------------------------------------------------------
# segment_rect_distance
# --------------------------------------------------------------------------------------------
def _seg(P0, P1, R):
    return segment_rect_distance(P0[:, 0], P0[:, 1], P1[:, 0], P1[:, 1], *R.T)


@given(seed=SEEDS)
@BATCH_SETTINGS
def test_segment_rect_against_shapely(seed):
    rng = np.random.default_rng(seed)
    n = 3000
    R = _random_rects(rng, n, 0.05, 8)
    R[rng.random(n) < 0.15, 2] = 0.0  # axis-aligned: parallel segments hit the slab branch
    P0 = R[:, :2] + rng.uniform(-10, 10, (n, 2))
    P1 = R[:, :2] + rng.uniform(-10, 10, (n, 2))
    axis = rng.random(n) < 0.1  # horizontal segments
    P1[axis, 1] = P0[axis, 1]
    point = rng.random(n) < 0.05  # degenerate segments
    P1[point] = P0[point]
    d = _seg(P0, P1, R)
    lines = shapely.linestrings(np.stack([P0, P1], axis=1))
    lines[point] = shapely.points(P0[point])
    ref = shapely.distance(lines, _polys(R))
    assert (ref == 0).sum() > 300 and (ref > 0).sum() > 300
    np.testing.assert_allclose(d, ref, atol=1e-9)
    assert np.all(d[ref == 0] == 0.0)


@given(seed=SEEDS)
@BATCH_SETTINGS
def test_segment_crossing_rectangle_is_zero(seed):
    rng = np.random.default_rng(seed)
    n = 2000
    R = _random_rects(rng, n, 0.5, 8)
    # a line through an interior point, both end points well outside the rectangle
    lx, ly = rng.uniform(-0.45, 0.45, n) * R[:, 3], rng.uniform(-0.45, 0.45, n) * R[:, 4]
    c, s = np.cos(R[:, 2]), np.sin(R[:, 2])
    Q = R[:, :2] + np.column_stack([c * lx - s * ly, s * lx + c * ly])
    ang = rng.uniform(-PI, PI, n)
    u = np.column_stack([np.cos(ang), np.sin(ang)])
    reach = np.hypot(R[:, 3], R[:, 4])[:, None] * rng.uniform(1.0, 3, (n, 2))
    P0, P1 = Q - reach[:, :1] * u, Q + reach[:, 1:] * u
    poly = _polys(R)
    # precondition: end points outside and the segment keeps away from every vertex
    assert not shapely.intersects(poly, shapely.points(P0)).any()
    assert not shapely.intersects(poly, shapely.points(P1)).any()
    lines = shapely.linestrings(np.stack([P0, P1], axis=1))
    vdist = shapely.distance(shapely.points(vertices(*R.T)), lines[:, None]).min(axis=1)
    keep = vdist > 1e-3
    assert keep.sum() > n // 2
    assert np.all(shapely.intersects(lines, poly))
    assert np.all(_seg(P0, P1, R)[keep] == 0.0)
    assert np.all(_seg(P1, P0, R)[keep] == 0.0)


def test_segment_rect_explicit():
    R = np.array([[0.0, 0.0, 0.0, 2.0, 2.0]] * 4)
    P0 = np.array([[-3.0, 0.0], [-3.0, 2.0], [2.0, 2.0], [3.0, 5.0]])
    P1 = np.array([[3.0, 0.0], [3.0, 2.0], [4.0, 4.0], [3.0, 5.0]])
    np.testing.assert_allclose(_seg(P0, P1, R), [0.0, 1.0, S2, math.hypot(2, 4)], atol=1e-12)


def test_segment_rect_accepts_python_scalars():
    d = segment_rect_distance(-3.0, 0.0, 3.0, 0.0, 0.0, 0.0, 0.0, 2.0, 2.0)
    assert float(d) == 0.0


@pytest.mark.parametrize("seed", range(3))
def test_scalar_kernels_match_the_numpy_geometry(seed):
    # Algorithm 1's one-shape-at-a-time kernels (core/kernels.py) against core/geometry.py,
    # on random shapes, points and segments (some crossing, some inside, some degenerate)
    from rect_platoon.core import kernels

    rng = np.random.default_rng(seed)
    for _ in range(300):
        x, y = rng.uniform(-5, 5, 2)
        phi = rng.uniform(-4, 4)
        length, width = rng.uniform(0.2, 6), rng.uniform(0.2, 3)
        p0 = rng.uniform(-8, 8, 2)
        p1 = p0 if rng.random() < 0.1 else rng.uniform(-8, 8, 2)
        if rng.random() < 0.1:  # axis-parallel segments in the body frame
            p1 = p0 + 3.0 * np.array([np.cos(phi), np.sin(phi)])
        assert kernels.point_rect_dist1(*p0, x, y, phi, length, width) == pytest.approx(
            float(point_rect(*p0, x, y, phi, length, width).dist), abs=1e-12
        )
        assert kernels.segment_rect_dist1(*p0, *p1, x, y, phi, length, width) == pytest.approx(
            float(
                segment_rect_distance(
                    *(np.asarray(v) for v in (*p0, *p1)), x, y, phi, length, width
                )
            ),
            abs=1e-12,
        )
        other = (
            *rng.uniform(-6, 6, 2),
            rng.uniform(-4, 4),
            rng.uniform(0.2, 6),
            rng.uniform(0.2, 3),
        )
        d = (0.0, 0.0) if rng.random() < 0.1 else tuple(rng.uniform(-9, 9, 2))
        assert kernels.sweep_separation1(x, y, phi, length, width, *d, *other) == pytest.approx(
            sweep_separation(x, y, phi, length, width, *d, *other), abs=1e-12
        )
        inflate = rng.uniform(0, 2)
        np.testing.assert_allclose(
            kernels.vertices1(x, y, phi, length, width, inflate),
            vertices(x, y, phi, length, width, inflate=inflate),
            atol=1e-12,
        )


def test_sweep_separation_over_arrays_is_the_scalar_one_each():
    # the lane search of Avoidance sweeps hundreds of candidate lanes in one call
    rng = np.random.default_rng(7)
    n = 400
    args = [
        rng.uniform(-5, 5, n), rng.uniform(-5, 5, n), rng.uniform(-np.pi, np.pi, n),
        rng.uniform(1, 5, n), rng.uniform(0.5, 2, n),
        np.where(rng.random(n) < 0.1, 0.0, rng.uniform(-8, 8, n)), rng.uniform(-8, 8, n),
        rng.uniform(-5, 5, n), rng.uniform(-5, 5, n), rng.uniform(-np.pi, np.pi, n),
        rng.uniform(1, 5, n), rng.uniform(0.5, 2, n),
    ]  # fmt: skip
    args[6] = np.where(args[5] == 0.0, 0.0, args[6])  # a tenth: no sweep at all
    together = sweep_separation(*args)
    one_by_one = [sweep_separation(*(float(a[k]) for a in args)) for k in range(n)]
    assert together.shape == (n,)
    assert np.array_equal(together, np.array(one_by_one))
    assert (together > 0).any() and (together <= 0).any()


@pytest.mark.parametrize("seed", range(4))
def test_least_gaps_is_the_least_of_every_pairs_gap(seed):
    # kernels.least_gaps (the candidates of Algorithm 1's make-room search against their
    # neighbours): compiled, the least of kernels.pair_distance's gaps bit for bit; by numpy,
    # of rect_rect_distance's; the two within rounding; against shapely: the gap, or an
    # overlap (negative); inf with nothing to be near
    from rect_platoon.core import kernels

    rng = np.random.default_rng(seed)
    for _ in range(50):
        k, n = int(rng.integers(1, 20)), int(rng.integers(1, 30))
        cx, cy = rng.uniform(-8, 8, k), rng.uniform(-8, 8, k)
        phi, length, width = rng.uniform(-4, 4), rng.uniform(0.5, 12), rng.uniform(0.3, 3)
        x, y, p = rng.uniform(-10, 10, n), rng.uniform(-10, 10, n), rng.uniform(-4, 4, n)
        lengths, widths = rng.uniform(0.5, 12, n), rng.uniform(0.3, 3, n)
        args = (cx, cy, phi, length, width, x, y, p, lengths, widths)
        want = rect_rect_distance(cx[:, None], cy[:, None], phi, length, width, x, y, p,
                                  lengths, widths).dist.min(axis=1)  # fmt: skip
        got = kernels.least_gaps(*args)
        assert np.array_equal(kernels.least_gaps(*args, use_numba=False), want)
        if kernels.HAVE_NUMBA:
            pairs = kernels.pair_distance(cx[:, None], cy[:, None], *args[2:]).dist
            assert np.array_equal(got, pairs.min(axis=1))
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
        shapes = list(_polys(np.column_stack([x, y, p, lengths, widths])))
        for a in range(k):
            mine = _polys([[cx[a], cy[a], phi, length, width]])[0]
            apart = [s for s in shapes if not s.intersects(mine)]
            if len(apart) == n:
                assert got[a] == pytest.approx(min(mine.distance(s) for s in apart), abs=1e-9)
            else:
                assert got[a] < 1e-9
    assert np.all(np.isinf(kernels.least_gaps([0.0, 1.0], [0.0, 0.0], 0.0, 3.0, 1.0,
                                              *([np.zeros(0)] * 5))))  # fmt: skip


def test_the_compiled_rect_circle_and_point_rect_rows_are_numpys():
    # kernels.rect_circle_rows and kernels.point_rect_dists (the controller's obstacle terms)
    # against geometry's numpy functions, and kernels.rect_rect_rows against pair_distance
    # (the same kernel, broadcast), bit for bit: random sizes and headings, circles
    # near and far, inside (a circle's centre on the rectangle's), zero radii, empty rows
    from rect_platoon.core import kernels

    if not kernels.HAVE_NUMBA:
        pytest.skip("numba is not installed")
    rng = np.random.default_rng(3)
    for trial in range(300):
        m = int(rng.integers(0, 30))
        x, y = rng.normal(scale=5, size=(2, m))
        phi = rng.uniform(-7, 7, m)
        length, width = rng.uniform(0.5, 12, m), rng.uniform(0.3, 3, m)
        spread = rng.choice([0.1, 3.0, 20.0])
        circles = np.column_stack(
            [x + rng.normal(scale=spread, size=m), y + rng.normal(scale=3, size=m),
             rng.uniform(0, 2, m) * (rng.random(m) < 0.9)]
        )  # fmt: skip
        if m and trial % 5 == 0:
            circles[0, :2] = x[0], y[0]
        got = kernels.rect_circle_rows(x, y, phi, length, width, circles)
        want = rect_circle_distance(x, y, phi, length, width, *circles.T)
        for a, b in ((got.dist, want.dist), (got.grad_i, want.grad_i), (got.grad_j, want.grad_j)):
            assert same_bits(a, b)
        rects = np.column_stack([circles[:, :2], phi[::-1], length[::-1], width[::-1]])
        got = kernels.rect_rect_rows(x, y, phi, length, width, rects)
        want = kernels.pair_distance(x, y, phi, length, width, *rects.T)
        for a, b in ((got.dist, want.dist), (got.grad_i, want.grad_i), (got.grad_j, want.grad_j)):
            assert same_bits(a, b)
        got = kernels.point_rect_dists(x, y, rects)
        want = np.asarray(point_rect(x, y, *rects.T).dist, dtype=float)
        assert same_bits(got, want)


def test_algorithm_1s_release_test_at_once_is_each_engagements_own():
    # Avoidance._releases (kernels.still_blocks, every holonomic agent's engagements at once)
    # against Avoidance._blocks(for_engaging=False) of each: random crowds with agents,
    # rectangles and circles engaged, goals on neighbours (the swapped-pair rule), far and
    # near; and an engaged obstacle no longer seen is released
    from rect_platoon.core import kernels
    from rect_platoon.core.avoidance import AGENT, CIRCLE, RECT, Avoidance, Engagement
    from rect_platoon.core.model import Agents, ControlParams, Obstacles

    if not kernels.HAVE_NUMBA:
        pytest.skip("numba is not installed")
    rng = np.random.default_rng(11)
    released = kept = 0
    for trial in range(200):
        n = int(rng.integers(2, 12))
        length, width = rng.uniform(1, 6, n), rng.uniform(0.5, 2.5, n)
        agents = Agents(length, width)
        q = np.column_stack([rng.normal(scale=4, size=(n, 2)), rng.uniform(-4, 4, n)])
        m, k = int(rng.integers(0, 4)), int(rng.integers(0, 4))
        rects = np.column_stack(
            [rng.normal(scale=5, size=(m, 2)), rng.uniform(-4, 4, m), rng.uniform(1, 8, (m, 2))]
        )  # fmt: skip
        circles = np.column_stack([rng.normal(scale=5, size=(k, 2)), rng.uniform(0.2, 3, k)])
        obstacles = Obstacles(rects, circles)
        av = Avoidance(n, ControlParams(), length, width)
        av.goal = q[:, :2] + rng.normal(scale=6, size=(n, 2))
        on_neighbour = rng.random(n) < 0.3  # some goals on a neighbour (or near one)
        other = rng.integers(0, n, n)
        av.goal[on_neighbour] = q[other[on_neighbour], :2] + rng.normal(scale=0.5, size=(1, 2))
        keys = {RECT: obstacles.rect_keys, CIRCLE: obstacles.circle_keys}
        av._obstacle_index = {(kd, key): i for kd in keys for i, key in enumerate(keys[kd])}
        for i in range(n):
            for j in range(n):
                if j != i and rng.random() < 0.4:
                    av.engaged[i][(AGENT, j)] = Engagement(AGENT, j, 0.0, 1, 0)
            for kind, ks in keys.items():
                for key in ks:
                    if rng.random() < 0.5:
                        av.engaged[i][(kind, key)] = Engagement(kind, key, 0.0, 1, 0)
        if trial % 7 == 0 and n:  # one seen no more
            av.engaged[0][(RECT, ("scenario", "gone"))] = Engagement(RECT, "gone", 0.0, 1, 0)
        engaged = [i for i in range(n) if av.engaged[i]]
        gone = av._releases(engaged, q, agents, obstacles)
        for i in engaged:
            for key in av.engaged[i]:
                shape = av._shape(key, q, agents, obstacles)
                want = shape is None or not av._blocks(i, key, shape, q, for_engaging=False)
                assert ((i, key) in gone) == want, (trial, i, key)
                released += want
                kept += not want
    assert released > 100 and kept > 100  # both outcomes were tested
