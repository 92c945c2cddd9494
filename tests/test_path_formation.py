"""PathFormation: a translating shape carried along a road's polyline (pure, no SUMO)."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from bits import same_bits

from rect_platoon.core.formations import Formation, PathFormation, Subset
from rect_platoon.core.potentials import wrap_angle

L_PATH = np.array([[0.0, 0.0], [50.0, 0.0]] + [
    [50.0 + 10 * np.sin(a), 10 - 10 * np.cos(a)] for a in np.linspace(0, np.pi / 2, 12)[1:]
] + [[60.0, 60.0]])  # fmt: skip  # east, a quarter circle of radius 10 to the left, north


def test_straight_path_is_the_plain_translating_formation():
    for kind in ("column", "line", "lattice", "v"):
        shape = Formation(kind, 5, speed_mps=3.0, spacing_m=4.0)
        path = PathFormation(shape, [[-500.0, 0.0], [500.0, 0.0]], 3.0, start_m=500.0)
        for t in (0.0, 1.3, 7.0):
            q, qd = path.reference(t)
            q0, qd0 = shape.reference(t)
            assert np.allclose(q, q0, atol=1e-9) and np.allclose(qd, qd0, atol=1e-9)


def test_qdot_is_the_time_derivative_on_a_curved_road():
    shape = Formation("lattice", 6, spacing_m=3.0, inner_radius_m=3.0, outer_radius_m=5.0)
    path = PathFormation(shape, L_PATH, 4.0, start_m=20.0)
    rng = np.random.default_rng(3)
    h = 1e-6
    for t in rng.uniform(0, 20, 40):
        q, qd = path.reference(t)
        qp, _ = path.reference(t + h)
        qm, _ = path.reference(t - h)
        fd = (qp - qm) / (2 * h)
        fd[:, 2] = wrap_angle(qp[:, 2] - qm[:, 2]) / (2 * h)
        assert np.allclose(fd, qd, atol=1e-4), t


def test_references_follow_the_road_and_its_heading():
    shape = Formation("line", 3, spacing_m=3.0, first_offset_m=-6.0)  # y = -3, 0, +3
    path = PathFormation(shape, L_PATH, 5.0)
    line = shapely.LineString(L_PATH)
    for t in np.linspace(0, 16, 81):
        q, _ = path.reference(t)
        # the middle agent is on the road's centre line, the others 3 m to either side of it
        d = [line.distance(shapely.Point(*p)) for p in q[:, :2]]
        assert d[1] == pytest.approx(0.0, abs=0.2)
        assert d[0] == pytest.approx(3.0, abs=0.2) and d[2] == pytest.approx(3.0, abs=0.2)
        # left is left: agent 3 (y = +3) is on the left of the direction of travel
        fwd = np.array([np.cos(q[1, 2]), np.sin(q[1, 2])])
        rel = q[2, :2] - q[1, :2]
        assert fwd[0] * rel[1] - fwd[1] * rel[0] > 0
    q0, _ = path.reference(0.0)
    q16, _ = path.reference(16.0)
    assert q0[:, 2] == pytest.approx(0.0) and q16[:, 2] == pytest.approx(np.pi / 2)


def test_heading_has_no_jumps():
    path = PathFormation(Formation("column", 3, spacing_m=8.0), L_PATH, 5.0, start_m=16.0)
    t = np.linspace(0, 14, 2801)
    h = np.array([path.reference(x)[0][:, 2] for x in t])
    assert np.abs(np.diff(h, axis=0)).max() < 0.01  # at 5 m/s, 0.025 m apart


def test_stops_at_the_end_of_the_road():
    path = PathFormation(Formation("column", 3, spacing_m=8.0), L_PATH, 5.0, start_m=10.0)
    end = path.length_m
    q, qd = path.reference(1000.0)
    assert np.allclose(qd, 0.0)
    assert np.hypot(*(q[0, :2] - L_PATH[-1])) < 1e-9  # the foremost reference at the end
    assert path.origin_m(1000.0) == (end, 0.0)


def test_set_speed_is_continuous_and_can_stop():
    path = PathFormation(Formation("column", 2, spacing_m=8.0), L_PATH, 5.0, start_m=10.0)
    before, _ = path.reference(2.0)
    path.set_speed(2.0, 0.0)
    after, qd = path.reference(2.0)
    assert np.allclose(before, after) and np.allclose(qd, 0.0)
    assert np.allclose(path.reference(9.0)[0], after)
    path.set_speed(9.0, 2.0)
    assert path.origin_m(10.0) == pytest.approx((22.0, 2.0))
    with pytest.raises(ValueError, match="speed_mps"):
        path.set_speed(10.0, -1.0)


def test_clear_distance_sees_what_is_in_the_lane_ahead_only():
    shape = Formation("column", 2, spacing_m=10.0)  # slot 0 at s, slot 1 at s - 10
    path = PathFormation(shape, [[0.0, 0.0], [200.0, 0.0]], 5.0, start_m=50.0)
    car_ahead = [70.0, 0.0, 0.0, 5.0, 1.8]  # its back at x = 67.5
    car_beside = [50.0, 3.2, 0.0, 5.0, 1.8]  # the next lane
    car_behind = [44.0, 0.0, 0.0, 5.0, 1.8]  # between the two slots' references (40, 50)
    free = path.clear_distance_m(0.0, [car_ahead, car_beside], [], 1.4, 40.0)
    # the lane is blocked 1.4 m before the car's back: 67.5 - 1.4 - 50 = 16.1 (0.5 m samples)
    assert free[0] == pytest.approx(16.0, abs=0.5) and free[1] == pytest.approx(26.0, abs=0.5)
    free = path.clear_distance_m(0.0, [car_behind], [], 1.4, 40.0)
    assert free[0] == 40.0  # it is behind slot 0 ...
    assert free[1] < 3.0  # ... and ahead of slot 1
    pedestrian = [55.0, 0.5, 0.26]
    free = path.clear_distance_m(0.0, [], [pedestrian], 1.4, 40.0)
    assert free[0] == pytest.approx(55.0 - 0.26 - 1.4 * np.cos(0.3) - 50.0, abs=0.6)
    # a red signal's stop line at s = 60 stops both; once past it, it no longer counts
    free = path.clear_distance_m(0.0, [], [], 1.4, 40.0, stops_m=[60.0])
    assert free[0] == pytest.approx(10.0) and free[1] == pytest.approx(20.0)
    free = path.clear_distance_m(0.0, [], [], 1.4, 40.0, stops_m=[45.0])
    assert free[0] == 40.0 and free[1] == pytest.approx(5.0)


def test_subset_takes_the_slots_of_the_vehicles_present():
    base = Formation("column", 4, speed_mps=2.0, spacing_m=6.0)
    sub = Subset(base, (0, 3))
    q, qd = sub.reference(1.5)
    qb, qdb = base.reference(1.5)
    assert sub.n == 2 and np.allclose(q, qb[[0, 3]]) and np.allclose(qd, qdb[[0, 3]])
    with pytest.raises(ValueError, match="slots"):
        Subset(base, (0, 4))


def test_path_needs_a_translating_shape_and_two_points():
    with pytest.raises(ValueError, match="translating"):
        PathFormation(Formation("circle", 3), L_PATH, 1.0)
    with pytest.raises(ValueError, match="two distinct points"):
        PathFormation(Formation("column", 3), [[1.0, 1.0], [1.0, 1.0]], 1.0)


def test_each_slot_drives_at_its_own_speed_continuously():
    path = PathFormation(Formation("column", 3, spacing_m=8.0), L_PATH, 5.0, start_m=20.0)
    before, _ = path.arcs_m(2.0)
    path.set_speeds(2.0, [5.0, 0.0, 2.0])
    after, rate = path.arcs_m(2.0)
    assert np.allclose(before, after) and np.allclose(rate, [5.0, 0.0, 2.0])
    later, _ = path.arcs_m(4.0)
    assert np.allclose(later - after, [10.0, 0.0, 4.0])
    with pytest.raises(ValueError, match="non-negative"):
        path.set_speeds(4.0, [1.0, np.nan, 1.0])


def test_the_kept_reference_is_the_one_worked_out_afresh():
    # reference() keeps the poses of the last arcs it was asked at and works out only qdot
    # again when the arcs are the same (the road sets new speeds between the step's two
    # calls at t); bit for bit what a formation without the kept one gives, through new
    # speeds, a stop at the end of the path, a new axle offset (which moves the poses at the
    # same arcs) and the returned arrays changed by the caller
    shape = Formation("lattice", 6, spacing_m=3.0, inner_radius_m=3.0, outer_radius_m=5.0)
    kept, fresh = (PathFormation(shape, L_PATH, 4.0, start_m=20.0) for _ in range(2))
    rng = np.random.default_rng(8)
    t = 0.0
    for k in range(60):
        if k % 7 == 3:
            slots, ahead = rng.choice(6, 2, replace=False), rng.uniform(0, 1.5, 2)
            for f in (kept, fresh):
                f.set_axle_ahead(t, slots, ahead)
        for when in (t, t, t + 0.1):
            q, qd = kept.reference(when)
            fresh._ref_at = None
            q0, qd0 = fresh.reference(when)
            assert q.tobytes() == q0.tobytes() and qd.tobytes() == qd0.tobytes(), (k, when)
            q += 1.0  # what the caller does with its copy stays out of the kept poses
            qd += 1.0
            speeds = rng.uniform(0, 8, 6) * (rng.random(6) < 0.8)
            for f in (kept, fresh):
                f.set_speeds(when, speeds)
        t += float(rng.choice([0.05, 0.1, 0.5, 3.0]))
    assert kept.arcs_m(t)[1].min() == 0.0  # the slots went past the path's end and stopped


def test_a_car_reference_is_a_bicycle_motion_and_its_qdot_is_exact():
    # with axle_ahead_m a (half a wheelbase) the rear axle runs along the path: its velocity
    # lies along the heading (no slip, up to the heading's blend at the path's vertices: at
    # most half a vertex's turn), and qdot is the time derivative
    from rect_platoon.core.formations import smooth_path

    road = smooth_path(L_PATH, np.tan(np.radians(35)) / 2.7 * 0.8)  # as path_formation_for
    turn = np.abs(np.diff(np.unwrap(np.arctan2(*np.diff(road, axis=0).T[::-1])))).max()
    shape = Formation("line", 2, spacing_m=3.2, first_offset_m=-3.2)
    path = PathFormation(shape, road, 4.0, start_m=20.0)
    centres, _ = path.reference(0.0)
    path.set_axle_ahead(0.0, [0, 1], [1.35, 1.35])
    moved, _ = path.reference(0.0)
    assert np.allclose(moved[:, :2], centres[:, :2], atol=1e-9)  # centres stay at t
    h = 1e-6
    for t in np.linspace(0.5, 14.0, 30):
        q, qd = path.reference(t)
        qp, qm = path.reference(t + h)[0], path.reference(t - h)[0]
        fd = (qp - qm) / (2 * h)
        fd[:, 2] = wrap_angle(qp[:, 2] - qm[:, 2]) / (2 * h)
        assert np.allclose(fd, qd, atol=1e-4), t
        e = np.column_stack([np.cos(q[:, 2]), np.sin(q[:, 2])])
        n = np.column_stack([-e[:, 1], e[:, 0]])
        rear = qd[:, :2] - 1.35 * qd[:, 2:3] * n  # d/dt (centre - a e)
        slip = np.arctan2(np.abs((rear * n).sum(axis=1)), (rear * e).sum(axis=1))
        # the slot on the line; the one 3.2 m inside this tight curve (radius 4.8 m: its
        # own 1.6 m) slips more where the heading turns between two vertices (measured 5.7
        # degrees): a car tracks it with a small error, never slipping itself
        assert slip[0] <= 0.5 * turn + 1e-6, (t, slip, turn)


def test_smoothing_bounds_the_curvature_and_stays_near_the_road():
    from rect_platoon.core.formations import path_curvature, smooth_path

    kmax = np.tan(np.radians(35)) / 2.7
    shift = np.array([[0, 0], [50, 0], [53, 3.3], [100, 3.3]], dtype=float)  # 3.3 m over 3 m
    corner = np.array([[0, 0], [50, 0], [50, -50]], dtype=float)
    for raw in (shift, corner, L_PATH):
        p = smooth_path(raw, kmax)
        assert path_curvature(p).max() <= kmax
        line = shapely.LineString(raw)
        assert shapely.LineString(p).hausdorff_distance(line) < 2.0
        assert np.allclose(p[0], raw[0]) and np.allclose(p[-1], raw[-1])  # the ends stay
    straight = smooth_path([[0, 0], [10, 0], [20, 0]], kmax)
    assert np.allclose(straight[:, 1], 0.0)


def test_the_compiled_path_poses_are_the_numpy_ones(monkeypatch):
    """centre_at, heading_at and reference through kernels.path_* give numpy's results bit
    for bit, on random polylines, on a resampled one (every segment 0.5 m: both knots of a
    segment at its midpoint, where rounding used to put them out of order) and off both
    ends; the knots are in order."""
    from rect_platoon.core import kernels

    if not kernels.HAVE_NUMBA:
        pytest.skip("numba is not installed")
    rng = np.random.default_rng(5)
    for trial in range(120):
        m = int(rng.integers(2, 40))
        if trial % 3 == 0:
            pts = np.column_stack([np.arange(m) * 0.5, np.cumsum(rng.normal(size=m) * 0.05)])
        else:
            scale = rng.choice([0.01, 1.0, 10.0], size=(m, 1))
            pts = np.cumsum(rng.normal(size=(m, 2)) * scale, axis=0)
        blend = float(rng.choice([1e-4, 2.0, 50.0]))
        shape = Formation("lattice", 4, spacing_m=3.0, inner_radius_m=3.0, outer_radius_m=5.0)
        path = PathFormation(shape, pts, 6.0, blend_m=blend)  # slots off the line too
        assert np.all(np.diff(path.knot_s) >= 0), trial
        path.axle_ahead_m[:] = rng.uniform(0.0, 2.0, 4)
        s = np.concatenate(
            [rng.uniform(-10, path.length_m + 10, 40), path.arc, path.knot_s, [-1e9, 1e9]]
        )
        grid = s[: len(s) // 2 * 2].reshape(-1, 2)  # a 2-d query keeps its shape
        got = [*path.heading_at(s), *path.centre_at(grid)]
        fresh = []
        for t in (0.0, 3.3, 1e4):
            path._ref_at = None
            fresh += path.reference(t)
        monkeypatch.setattr(kernels, "HAVE_NUMBA", False)
        want = [*path.heading_at(s), *path.centre_at(grid)]
        for t in (0.0, 3.3, 1e4):
            path._ref_at = None
            want += path.reference(t)
        monkeypatch.setattr(kernels, "HAVE_NUMBA", True)
        for a, b in zip(got + fresh, want):
            assert same_bits(a, b), trial


def test_the_compiled_blocked_samples_are_the_numpy_ones(monkeypatch):
    """blocked_samples through kernels.first_blocked finds the same first blocked sample of
    every obstacle and slot as numpy's broadcast, with and without a mask, for rectangles and
    circles on, beside, behind and across a curved lane."""
    from rect_platoon.core import kernels

    if not kernels.HAVE_NUMBA:
        pytest.skip("numba is not installed")
    rng = np.random.default_rng(8)
    shape = Formation("lattice", 4, spacing_m=3.0, inner_radius_m=3.0, outer_radius_m=5.0)
    path = PathFormation(shape, L_PATH, 4.0, start_m=10.0)
    blocked_somewhere = 0
    for trial in range(150):
        t = float(rng.uniform(0, 15))
        ref, _ = path.reference(t)
        lane = ref[rng.integers(0, 4, 12), :2] + rng.normal(scale=6.0, size=(12, 2))
        nr = int(rng.integers(0, 8))
        rects = np.column_stack([
            lane[:nr], rng.uniform(-np.pi, np.pi, nr), rng.uniform(0.5, 12, nr),
            rng.uniform(0.5, 3, nr),
        ])  # fmt: skip
        circles = np.column_stack([lane[nr:], rng.uniform(0.1, 2, 12 - nr)])
        mask = rng.random((12, 4)) < 0.7 if trial % 2 else None
        args = (t, rects, circles, 1.2, float(rng.uniform(0.2, 25)))
        got_k, got_h = path.blocked_samples(*args, ref=ref, mask=mask)
        monkeypatch.setattr(kernels, "HAVE_NUMBA", False)
        want_k, want_h = path.blocked_samples(*args, ref=ref, mask=mask)
        monkeypatch.setattr(kernels, "HAVE_NUMBA", True)
        assert got_k.dtype == want_k.dtype and np.array_equal(got_k, want_k), trial
        assert np.array_equal(got_h, want_h), trial
        blocked_somewhere += int((want_k < want_h.shape[1]).any())
    assert blocked_somewhere > 50  # the layouts do block lanes
