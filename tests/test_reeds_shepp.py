"""The shortest paths of a car that goes forwards and backwards (rect_platoon/core/
reeds_shepp.py): they end where they should (by a fine Euler integration of the bicycle, and
by its exact arcs), with the right pieces, no shorter than any car can do and as short as the
known cases; the cost of cusps and of blocked ways picks the paths it should."""

from __future__ import annotations

import numpy as np
import pytest

from rect_platoon.core.reeds_shepp import curvature_ahead, first_run, shortest
from rect_platoon.core.vehicle import arc_motion


def _euler(start, lengths, curvatures, steps=4000):
    """The rear axle driven along the pieces by small Euler steps (not the exact arcs)."""
    p = np.array(start, dtype=float)
    for k in range(lengths.shape[1]):
        ds = lengths[:, k] / steps
        for _ in range(steps):
            p[:, 0] += ds * np.cos(p[:, 2])
            p[:, 1] += ds * np.sin(p[:, 2])
            p[:, 2] += ds * curvatures[:, k]
    return p


def drive(start, lengths, curvatures):
    """The rear axle driven along the pieces exactly: the bicycle's arcs with no wheelbase."""
    p = np.array(start, dtype=float)
    for k in range(lengths.shape[1]):
        p = arc_motion(p, lengths[:, k], curvatures[:, k], 0.0)
    return p


def _random_pairs(rng, n):
    start = np.column_stack([rng.uniform(-20, 20, n), rng.uniform(-20, 20, n),
                             rng.uniform(-np.pi, np.pi, n)])  # fmt: skip
    goal = np.column_stack([rng.uniform(-20, 20, n), rng.uniform(-20, 20, n),
                            rng.uniform(-np.pi, np.pi, n)])  # fmt: skip
    return start, goal, rng.uniform(1.0, 6.0, n)


def _wrap(a):
    return np.angle(np.exp(1j * a))


def test_every_path_ends_at_its_goal():
    rng = np.random.default_rng(3)
    start, goal, radius = _random_pairs(rng, 400)
    near = np.column_stack([start[:50, :2] + rng.normal(0, 0.3, (50, 2)),
                            start[:50, 2] + rng.normal(0, 0.3, 50)])  # fmt: skip
    start = np.vstack([start, start[:50]])  # and goals close by, where cusps are
    goal = np.vstack([goal, near])
    radius = np.concatenate([radius, radius[:50]])
    lengths, curvatures = shortest(start, goal, radius)
    for end, tol in (
        (_euler(start, lengths, curvatures), 0.05),
        (drive(start, lengths, curvatures), 1e-9),
    ):
        assert np.hypot(*(end[:, :2] - goal[:, :2]).T).max() < tol
        assert np.abs(_wrap(end[:, 2] - goal[:, 2])).max() < tol
    # pieces are full-lock arcs or straights, at most two changes of direction
    k = np.abs(curvatures) * radius[:, None]
    assert np.all(np.isclose(k, 1.0) | (k == 0))
    live = np.abs(lengths) > 1e-9
    ways = [np.sign(row[m]) for row, m in zip(lengths, live)]
    assert max(int(np.sum(w[1:] != w[:-1])) for w in ways if len(w)) <= 2


def test_no_path_is_shorter_than_a_car_can_drive_and_the_known_ones_are_shortest():
    rng = np.random.default_rng(5)
    start, goal, radius = _random_pairs(rng, 400)
    lengths, _ = shortest(start, goal, radius)
    total = np.abs(lengths).sum(axis=1)
    # no shorter than the straight line, nor than turning the heading at full lock
    assert np.all(total >= np.hypot(*(goal[:, :2] - start[:, :2]).T) - 1e-9)
    assert np.all(total >= np.abs(_wrap(goal[:, 2] - start[:, 2])) * radius - 1e-9)
    # straight ahead and straight back: the distance; a turn on the spot by theta: R theta
    # (forwards, back, forwards at full lock: the least any car needs to turn theta)
    zero = np.zeros((3, 3))
    cases = np.array([[7.0, 0.0, 0.0], [-4.0, 0.0, 0.0], [0.0, 0.0, 0.6]])
    lengths, curvatures = shortest(zero, cases, np.array([2.0, 2.0, 2.0]))
    assert np.allclose(np.abs(lengths).sum(axis=1), [7.0, 4.0, 1.2])
    assert first_run(lengths, curvatures)[1][1] == pytest.approx(-4.0)  # backwards


def test_a_cusp_costs_what_it_is_told():
    # a little to the side: Reeds and Shepp go back and forth (short, with two cusps); with a
    # cusp as dear as 100 radii, the path has fewer (one: every word that gets there has one)
    start = np.zeros((1, 3))
    goal = np.array([[0.3, 0.4, 0.0]])
    free, _ = shortest(start, goal, [1.0])
    dear, _ = shortest(start, goal, [1.0], cusp_cost_m=100.0)

    def cusps(lengths):
        w = np.sign(lengths[np.abs(lengths) > 1e-9])
        return int(np.sum(w[1:] != w[:-1]))

    assert cusps(free[0]) == 2
    assert cusps(dear[0]) == 1
    assert np.abs(dear).sum() > np.abs(free).sum()
    # already moving forwards, a path that sets off backwards counts one more cusp
    # (up and to the left, turned a quarter: standing, it backs up a little first; moving
    # forwards, it drives on round)
    aside = np.array([[-1.0, 3.0, 1.57]])
    _, run_standing = first_run(*shortest(start, aside, [1.0], 100.0, 0))
    assert run_standing[0] < 0
    _, run_moving = first_run(*shortest(start, aside, [1.0], 100.0, 1))
    assert run_moving[0] > 0


def test_a_blocked_way_is_not_driven_when_another_is_free():
    start = np.zeros((1, 3))
    goal = np.array([[-4.0, -3.0, 1.0]])  # behind, to the right
    _, open_ = first_run(*shortest(start, goal, [2.0]))
    assert open_[0] < -4.0  # straight there, backwards
    # something 1 m behind: no run of the path goes back farther than the room there is
    lengths, _ = shortest(start, goal, [2.0], free_m=np.array([[np.inf, 1.0]]))
    signed = lengths[0][np.abs(lengths[0]) > 1e-9]
    moved, worst = 0.0, 0.0
    for way in np.split(signed, np.flatnonzero(np.diff(np.sign(signed))) + 1):
        run = way.sum()
        if run < 0:
            worst = max(worst, -run - (1.0 + moved))
        moved += run
    assert worst <= 1e-9
    # blocked both ways: it still goes (the guard keeps it off what is there)
    lengths, _ = shortest(start, goal, [2.0], free_m=np.array([[0.5, 0.5]]))
    assert np.abs(lengths).sum() > 0


def test_the_curvature_ahead_is_not_a_short_first_piece():
    lengths = np.array([[0.004, 0.001, 3.0, 0.0, 0.0]])
    curvatures = np.array([[0.4, 0.0, -0.4, 0.0, 0.0]])
    assert curvature_ahead(lengths, curvatures, np.array([0.002]))[0] == pytest.approx(0.4)
    ahead = curvature_ahead(lengths, curvatures, np.array([0.5]))[0]
    assert ahead == pytest.approx((0.004 * 0.4 - 0.495 * 0.4) / 0.5)
    # never beyond the first run: a cusp after 0.2 m ends it
    lengths = np.array([[0.2, -3.0, 0.0, 0.0, 0.0]])
    curvatures = np.array([[0.4, -0.4, 0.0, 0.0, 0.0]])
    assert curvature_ahead(lengths, curvatures, np.array([1.0]))[0] == pytest.approx(0.4)
