"""Car-like agents (rect_platoon/core/vehicle.py): the bicycle's exact arcs, its swept bound,
the nearest-twist law, the limits, and the guard's no-collision property for cars."""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest
import shapely
from bits import same_bits
from oracle import corners, min_gaps

from rect_platoon.analysis import load_run
from rect_platoon.analysis.measures import SubstepTrace, car_motion
from rect_platoon.core import controller as controller_module
from rect_platoon.core.controller import FormationController
from rect_platoon.core.formations import Formation
from rect_platoon.core.model import Agents, ControlParams, Obstacles
from rect_platoon.core.vehicle import (
    KEEP_GEAR_SHARE,
    arc_motion,
    free_way_m,
    limited_speed,
    nearest_twist,
    park,
    rear_axle,
    swept_bound_m,
)
from rect_platoon.kinematic import run
from rect_platoon.scenario import build
from rect_platoon.sweep.layouts import random_poses

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


def _random_arcs(rng, n):
    q = np.column_stack([rng.uniform(-50, 50, n), rng.uniform(-50, 50, n), rng.uniform(-4, 4, n)])
    s = rng.uniform(-6, 6, n)
    kappa = rng.uniform(-0.6, 0.6, n)
    kappa[: n // 10] = 0.0  # straight lines too
    wheelbase = rng.uniform(1.0, 4.0, n)
    return q, s, kappa, wheelbase


def _euler(q, s, kappa, wheelbase, steps):
    """The bicycle's ODE per metre of the rear axle: r' = e(phi), phi' = kappa; explicit
    Euler, nothing shared with arc_motion but rear_axle's offset."""
    rear = rear_axle(q, wheelbase)
    phi = q[:, 2].copy()
    ds = s / steps
    for _ in range(steps):
        rear = rear + ds[:, None] * np.column_stack([np.cos(phi), np.sin(phi)])
        phi = phi + ds * kappa
    half = 0.5 * wheelbase
    return np.column_stack([rear[:, 0] + half * np.cos(phi), rear[:, 1] + half * np.sin(phi), phi])


def test_arc_motion_matches_a_fine_euler_reference():
    rng = np.random.default_rng(1)
    q, s, kappa, wheelbase = _random_arcs(rng, 300)
    exact = arc_motion(q, s, kappa, wheelbase)
    fine = _euler(q, s, kappa, wheelbase, 20_000)
    # Euler's error is about s^2 kappa / steps < 1e-3 here
    np.testing.assert_allclose(exact, fine, atol=1e-3)
    finer = _euler(q, s, kappa, wheelbase, 80_000)
    # and it is Euler's, not ours: four times the steps, a quarter of the difference
    assert np.abs(finer - exact).max() < 0.3 * np.abs(fine - exact).max()


def test_arc_motion_is_rigid_and_reversible():
    rng = np.random.default_rng(2)
    q, s, kappa, wheelbase = _random_arcs(rng, 200)
    there = arc_motion(q, s, kappa, wheelbase)
    back = arc_motion(there, -s, kappa, wheelbase)
    np.testing.assert_allclose(back, q, atol=1e-9)
    # the rear axle runs a circle of radius 1/kappa: no slip, exactly
    r0, r1 = rear_axle(q, wheelbase), rear_axle(there, wheelbase)
    chord = np.hypot(*(r1 - r0).T)
    turn = s * kappa
    np.testing.assert_allclose(chord, np.abs(s * np.sinc(turn / (2 * np.pi))), atol=1e-9)
    mid = np.arctan2(*(r1 - r0).T[::-1])
    along = np.angle(np.exp(1j * (mid - (q[:, 2] + turn / 2))))
    moved = chord > 1e-6
    dev = np.minimum(np.abs(along), np.pi - np.abs(along))[moved]
    assert dev.max() < 1e-9


def test_zero_distance_moves_nothing_whatever_the_steering():
    rng = np.random.default_rng(3)
    q, _, kappa, wheelbase = _random_arcs(rng, 100)
    out = arc_motion(q, np.zeros(100), kappa, wheelbase)
    np.testing.assert_allclose(out, q, atol=1e-12)  # no turn on the spot


def test_swept_bound_covers_every_point_on_the_way():
    rng = np.random.default_rng(4)
    q, s, kappa, wheelbase = _random_arcs(rng, 200)
    length = wheelbase / 0.6
    width = rng.uniform(0.8, 2.5, 200)
    r = 0.5 * np.hypot(length, width)
    bound = swept_bound_m(s, kappa, wheelbase, r)
    start = corners(q[:, 0], q[:, 1], q[:, 2], length, width)
    prev = start
    travelled = np.zeros((200, 4))
    reach = np.zeros((200, 4))
    for frac in np.linspace(0, 1, 401)[1:]:
        p = arc_motion(q, frac * s, kappa, wheelbase)
        c = corners(p[:, 0], p[:, 1], p[:, 2], length, width)
        travelled += np.hypot(*(c - prev).transpose(2, 0, 1))
        reach = np.maximum(reach, np.hypot(*(c - start).transpose(2, 0, 1)))
        prev = c
    assert np.all(travelled.max(axis=1) <= bound + 1e-9)
    assert np.all(reach.max(axis=1) <= bound + 1e-9)
    # the straight-line bound of the holonomic agents (chord plus turn times r) is not enough
    # on an arc: the centre's path is longer than its chord
    end = arc_motion(q, s, kappa, wheelbase)
    chord_bound = np.hypot(*(end[:, :2] - q[:, :2]).T) + np.abs(s * kappa) * r
    assert np.any(travelled.max(axis=1) > chord_bound + 1e-6)


def _random_commands(rng, n):
    """Commands u (n, 3) for n cars of random headings, wheelbases and steering limits."""
    u = rng.normal(0, 3, (n, 3))
    heading = rng.uniform(-4, 4, n)
    wheelbase = rng.uniform(1.5, 3.5, n)
    km = np.tan(np.radians(rng.uniform(20, 40, n))) / wheelbase
    return u, heading, wheelbase, km


def test_nearest_twist_is_feasible_and_nearest():
    rng = np.random.default_rng(5)
    n = 400
    u, heading, wheelbase, km = _random_commands(rng, n)
    reverse = rng.random(n) < 0.5
    lam = 1.0
    v, kappa = nearest_twist(u, heading, wheelbase, km, lam, reverse)
    assert np.all(np.abs(kappa) <= km + 1e-12)
    assert np.all(kappa[v == 0] == 0)
    assert np.all(v[~reverse] >= 0)

    e = np.column_stack([np.cos(heading), np.sin(heading)])
    perp = np.column_stack([-np.sin(heading), np.cos(heading)])
    lev = wheelbase / 2

    def cost(vv, kk):
        om = vv * kk
        vel = vv[:, None] * e + (om * lev)[:, None] * perp
        return np.sum((vel - u[:, :2]) ** 2, axis=1) + lam**2 * (om - u[:, 2]) ** 2

    best = cost(v, kappa)
    for _ in range(300):  # no sampled feasible twist does better
        vv = rng.normal(0, 4, n)
        vv = np.where(reverse, vv, np.abs(vv))
        kk = rng.uniform(-1, 1, n) * km
        assert np.all(best <= cost(vv, kk) + 1e-9)
    # a command a car can drive is driven as it is
    v0 = rng.uniform(0.5, 5, n)
    k0 = rng.uniform(-1, 1, n) * km
    om0 = v0 * k0
    feasible = np.column_stack(
        [v0 * e[:, 0] + om0 * lev * perp[:, 0], v0 * e[:, 1] + om0 * lev * perp[:, 1], om0]
    )
    v1, k1 = nearest_twist(feasible, heading, wheelbase, km, lam, reverse)
    np.testing.assert_allclose(v1, v0, rtol=1e-9)
    np.testing.assert_allclose(k1, k0, rtol=1e-9, atol=1e-12)


def test_a_kept_gear_holds_while_driving_that_way_does_well_and_not_into_the_push():

    rng = np.random.default_rng(7)
    n = 2000
    u, heading, wheelbase, km = _random_commands(rng, n)
    reverse = np.ones(n, dtype=bool)
    gear = rng.choice([-1.0, 0.0, 1.0], n)
    push = rng.normal(0, 3, (n, 3)) * (rng.random(n) < 0.5)[:, None]
    lam = 1.0
    free_v, free_k = nearest_twist(u, heading, wheelbase, km, lam, reverse)
    v, kappa = nearest_twist(u, heading, wheelbase, km, lam, reverse, gear, push)
    assert np.all(np.abs(kappa) <= km + 1e-12)
    # the best twist the kept way (backwards, the cost of (v, omega) against u is that of
    # (-v, -omega) against -u, at the same curvature: the nearest reversing twist is the
    # nearest forward one to -u, negated)
    fwd = nearest_twist(u, heading, wheelbase, km, lam, np.zeros(n, dtype=bool))
    back = nearest_twist(-u, heading, wheelbase, km, lam, np.zeros(n, dtype=bool))
    kept_v = np.where(gear > 0, fwd[0], -back[0])
    kept_k = np.where(gear > 0, fwd[1], back[1])
    e = np.column_stack([np.cos(heading), np.sin(heading)])
    perp = np.column_stack([-np.sin(heading), np.cos(heading)])

    def twist(vv, kk):
        om = vv * kk
        return np.column_stack([vv[:, None] * e + (om * wheelbase / 2)[:, None] * perp, om])

    def cost(vv, kk):
        d = twist(vv, kk) - u
        return d[:, 0] ** 2 + d[:, 1] ** 2 + lam**2 * d[:, 2] ** 2

    stand = cost(np.zeros(n), np.zeros(n))
    saved_kept, saved_best = stand - cost(kept_v, kept_k), stand - cost(free_v, free_k)
    along_push = np.sum(push * twist(kept_v, kept_k), axis=1)
    holds = (gear != 0) & (kept_v != 0) & (saved_kept >= KEEP_GEAR_SHARE * saved_best)
    holds &= along_push >= 0
    assert 0.1 * n < holds.sum() and np.any(holds & (np.sign(free_v) != gear))  # not vacuous
    np.testing.assert_allclose(v[holds], kept_v[holds], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(kappa[holds], kept_k[holds], rtol=1e-9, atol=1e-12)
    np.testing.assert_array_equal(v[~holds], free_v[~holds])
    # the case it is for: the command mostly across the car and a little behind it, where
    # backing up is nearer it but driving on (turning towards it) does nearly as well
    u1 = np.array([[-0.3, 3.0, 0.0]])  # heading 0: 3 m/s to the left, a little behind
    v_free, _ = nearest_twist(u1, [0.0], 2.0, 0.35, lam, [True])
    v_kept, k_kept = nearest_twist(u1, [0.0], 2.0, 0.35, lam, [True], [1.0])
    assert v_free[0] < 0 < v_kept[0] and k_kept[0] == pytest.approx(0.35)
    # ... but not where that drives into a neighbour's push (here: one ahead of it)
    v_pushed, _ = nearest_twist(u1, [0.0], 2.0, 0.35, lam, [True], [1.0], [[-1.0, 0.0, 0.0]])
    assert v_pushed[0] == v_free[0]
    # a command straight behind the car: driving on does not help, and it backs up
    v_back, _ = nearest_twist(np.array([[-3.0, 0.0, 0.0]]), [0.0], 2.0, 0.35, lam, [True], [1.0])
    assert v_back[0] == pytest.approx(-3.0)


def test_the_compiled_nearest_twist_is_the_numpy_one():
    """kernels.nearest_twist gives vehicle.nearest_twist's twists bit for bit: random commands
    with and without reversing, kept gears and pushes, and the ties and zeros that pick a
    candidate (commands of zero, along or across the heading, a push of zero)."""
    from rect_platoon.core import kernels

    if not kernels.HAVE_NUMBA:
        pytest.skip("numba is not installed")
    rng = np.random.default_rng(11)
    n = 3000
    u, heading, wheelbase, km = _random_commands(rng, n)
    u[::7] = 0.0  # standing still
    u[1::7, 1] = 0.0  # along the heading where heading is 0
    heading[1::7] = 0.0
    u[2::7, 0] = 0.0
    heading[2::7] = 0.0  # straight across
    u[3::7, 2] = 0.0
    reverse = rng.random(n) < 0.5
    gear = rng.choice([-1.0, 0.0, 1.0], n)
    push = rng.normal(0, 3, (n, 3)) * (rng.random(n) < 0.5)[:, None]
    for lam in (0.0, 1.0, 4.0):
        cases = [(None, None), (gear, None), (gear, push)]
        for keep_gear, pushed in cases:
            want = nearest_twist(u, heading, wheelbase, km, lam, reverse, keep_gear, pushed)
            got = kernels.nearest_twist(
                u, heading, wheelbase, km, lam, reverse, keep_gear, pushed, KEEP_GEAR_SHARE
            )
            for a, b in zip(got, want):
                assert same_bits(a, b)
    # one car and scalars, as the controller passes them
    one = nearest_twist(u[:1], heading[:1], 2.5, 0.3, 1.0, [True], [1.0], push[:1])
    got = kernels.nearest_twist(
        u[:1], heading[:1], 2.5, 0.3, 1.0, [True], [1.0], push[:1], KEEP_GEAR_SHARE
    )
    assert all(np.array_equal(a, b) for a, b in zip(got, one))


def test_a_car_following_a_moving_slot_keeps_its_gear_and_the_circle_forms(tmp_path):
    # the bicycle circle (0.05 s): cars that met stood a gap of 0.2-0.3 m apart, each with
    # its slot beside or behind it; the sign of the command along each heading flipped as
    # the slots ran on, and each flip was a 0.5 s gear change stood out. They were declared
    # stuck, escaped to escape points standing still while their slots ran on at 10 m/s,
    # and the jam went round the circle: seed 21 formed at 27.2 s (seed 0 at 38.9 s).
    # Keeping the gear: 10.0 s (17.7 s). Since the sub-steps' references were fixed (stop
    # 25): seed 0 9.75 s keeping the gear, 19.9 s not (seed 21 18.3 s, 32.1 s)
    assert _bicycle_run("paper_circle", 0, 15.0, tmp_path)["formation_time_s"] is not None


def _bicycle_run(name, seed, duration_s, tmp_path):
    """A paper scenario file with bicycle agents at 0.05 s, checked for overlaps: its summary."""
    raw = tomllib.loads((SCENARIOS / f"{name}.toml").read_text())
    raw["agents"]["model"] = "bicycle"
    sc = build(raw, f"{name}-bicycle").with_overrides(seed=seed, step_s=0.05, duration_s=duration_s)
    summary = run(sc, tmp_path).summary
    assert min_gaps(tmp_path)[0] > 0
    return summary


def test_cars_far_from_their_standing_slots_keep_their_gear_and_the_lattice_forms(tmp_path):
    # seed 3 of the bicycle lattice (0.05 s) formed at 26.3 s: its last car stood yielding
    # in the middle from 3 to 12 s. With the cars that are not parking keeping their gear
    # (as those following moving slots do) it forms at 8.0 s; over the 20 seeds the cars
    # spent 161 agent-seconds escaping and 50 yielding, against 218 and 111.
    assert _bicycle_run("paper_lattice", 3, 12.0, tmp_path)["formation_time_s"] is not None


def test_limited_speed_keeps_every_limit():
    rng = np.random.default_rng(6)
    n = 2000
    v_now = rng.normal(0, 5, n)
    v_now[:100] = 0.0
    want = rng.normal(0, 10, n)
    h = rng.uniform(0.001, 0.5, n)
    vmax, acc, dec = rng.uniform(1, 8, n), rng.uniform(0.5, 3, n), rng.uniform(1, 6, n)
    v_now = np.clip(v_now, -vmax, vmax)
    out = limited_speed(v_now, want, h, vmax, acc, dec)
    assert np.all(np.abs(out) <= vmax + 1e-12)
    faster = np.abs(out) > np.abs(v_now)
    slower = ~faster
    assert np.all(np.abs(out - v_now)[faster] <= acc[faster] * h[faster] + 1e-12)
    assert np.all(np.abs(out - v_now)[slower] <= dec[slower] * h[slower] + 1e-12)
    assert np.all(out * v_now >= 0)  # never through zero in one sub-step


def test_a_car_parks_into_a_standing_slot_from_anywhere_near():
    rng = np.random.default_rng(7)
    f = Formation("points", 1, points=((0.0, 0.0, 0.0),))
    for _ in range(8):
        agents = Agents([4.5], [1.8], model="bicycle")
        c = FormationController(ControlParams(), agents, f)
        q = np.array([[rng.uniform(-8, 8), rng.uniform(-8, 8), rng.uniform(-np.pi, np.pi)]])
        t = 0.0
        while t < 60.0:
            q, _, _ = c.step(t, q, 0.1, Obstacles())
            t += 0.1
        assert np.hypot(*q[0, :2]) < 0.1
        assert abs(np.angle(np.exp(1j * q[0, 2]))) < 0.05


def _park_alone(q0, length=3.0, width=1.0, step=0.05, limit_s=30.0):
    """A lone car parking into a slot at the origin: (seconds to lined up within park's
    tolerances and within 5 cm of it, metres its rear axle drove, changes of direction)."""
    f = Formation("points", 1, points=((0.0, 0.0, 0.0),))
    agents = Agents([length], [width], model="bicycle")
    c = FormationController(ControlParams(), agents, f)
    q, t, driven, turns, last = np.array([q0], dtype=float), 0.0, 0.0, 0, 0.0
    while t < limit_s:
        rear = rear_axle(q, agents.wheelbase_m)
        q, _, _ = c.step(t, q, step, Obstacles())
        t += step
        moved = rear_axle(q, agents.wheelbase_m) - rear
        along = moved[0, 0] * np.cos(q[0, 2]) + moved[0, 1] * np.sin(q[0, 2])
        driven += float(np.hypot(*moved[0]))
        if abs(along) > 1e-6:
            turns += int(last * along < 0)
            last = along
        err = np.hypot(
            *(
                rear_axle(q, agents.wheelbase_m)[0]
                - rear_axle(np.zeros((1, 3)), agents.wheelbase_m)[0]
            )
        )
        if err < 0.05 and abs(np.angle(np.exp(1j * q[0, 2]))) < 0.02:
            return t, driven, turns
    return np.inf, driven, turns


@pytest.mark.parametrize(
    "q0", [(0.0, 0.0, 0.64), (0.0, 0.0, -0.3), (0.0, 0.3, 0.0), (-1.0, 0.2, 0.1)]
)
def test_a_car_at_its_slot_but_off_parks_with_a_short_manoeuvre(q0):
    # 3 x 1 m, as in the lattice (its agent 0 starts on its slot 0.64 rad off): the planned
    # way in drives 1.3-2.5 m with one change of direction and takes 2-3 s. Stop 17's
    # back-up-and-drive-in-again drove 9.4-17.2 m with up to three, and took 4.7-8.3 s.
    t, driven, turns = _park_alone(q0)
    assert t < 4.0
    assert driven < 3.0
    assert turns <= 2


def test_a_parking_car_does_not_back_into_a_neighbour():
    # a car 3 m past its slot, lined up with it: the shortest way is straight back; with a
    # neighbour standing 1 m behind it, it sets off forwards instead (round, and in)
    wheelbase, km = np.array([2.7]), np.array([np.tan(np.radians(35)) / 2.7])
    q = np.array([[3.0, 0.4, 0.3]])
    slot = np.zeros((1, 3))
    v_free, _, _ = park(q, slot, wheelbase, km, [0], 1.0)
    assert v_free[0] < 0
    behind = np.array([[3.0 - 4.5 - 1.0, 0.4, 0.3, 4.5, 1.8]])
    behind[0, :2] = q[0, :2] - (4.5 + 1.0) * np.array([np.cos(0.3), np.sin(0.3)])
    free = free_way_m(q, [4.5], [1.8], behind)
    assert free[0, 0] == np.inf and free[0, 1] == pytest.approx(1.0)
    v_blocked, _, _ = park(q, slot, wheelbase, km, [0], 1.0, free_m=free)
    assert v_blocked[0] > 0


def test_free_way_is_the_distance_to_what_is_ahead_and_behind():
    q = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, np.pi]])
    others = np.array([[10.0, 0.5, 0.0, 4.0, 2.0], [-6.0, 0.0, np.pi / 2, 4.0, 2.0],
                       [0.0, 3.0, 0.0, 4.0, 2.0]])  # fmt: skip
    free = free_way_m(q, [4.0, 4.0], [2.0, 2.0], others)
    # ahead: the rear of the car at x = 10 (8) less the front at 2; behind: the side of the
    # one across at x = -6 (-5) less the rear at -2; the one beside is out of the band
    assert free[0] == pytest.approx([6.0, 3.0])
    assert free[1] == pytest.approx([3.0, 6.0])  # turned about: the same two, swapped
    assert np.all(free_way_m(q[:1], [4.0], [2.0], others[2:]) == np.inf)


def test_car_limits_hold_over_every_step_and_it_converges():
    # a car behind a moving slot, offset and turned: every limit holds, and it catches up
    f = Formation("line", 1, speed_mps=3.0, first_offset_m=-1.0, spacing_m=1.0)
    agents = Agents(
        [4.5], [1.8], model="bicycle", max_speed_mps=6.0, max_accel_mps2=2.0,
        max_decel_mps2=4.0, max_steer_rad=0.5, reverse=False,
    )  # fmt: skip
    c = FormationController(ControlParams(), agents, f)
    q = np.array([[-10.0, 6.0, 1.0]])
    t, dt = 0.0, 0.05  # = max_substep_s: one sub-step a step
    v_prev = 0.0
    km = np.tan(0.5) / agents.wheelbase_m[0]
    for _ in range(600):
        q2, cmd, ns = c.step(t, q, dt, Obstacles())
        assert ns == 1
        v = c.speed_mps[0]
        assert 0.0 <= v <= 6.0 + 1e-12
        dv = v - v_prev
        assert -4.0 * dt - 1e-12 <= dv <= 2.0 * dt + 1e-12
        r0, r1 = rear_axle(q, agents.wheelbase_m), rear_axle(q2, agents.wheelbase_m)
        ds = np.hypot(*(r1 - r0)[0])
        dphi = abs(q2[0, 2] - q[0, 2])
        assert 2 * np.sin(dphi / 2) <= km * ds * (1 + 1e-9) + 1e-12  # curvature of the arc
        assert ds <= 0.5 * (v + v_prev) * dt + 1e-9
        q, t, v_prev = q2, t + dt, v
    qf, _ = f.reference(t)
    assert np.hypot(*(q[0, :2] - qf[0, :2])) < 0.05
    assert abs(q[0, 2] - qf[0, 2]) < 0.01


def _head_on(step_s, duration_s=20.0):
    f = Formation("points", 2, points=((15.0, 0.0, 0.0), (-15.0, 0.0, np.pi)))
    agents = Agents([4.5, 4.5], [1.8, 1.8], model="bicycle", reverse=False)
    c = FormationController(ControlParams(), agents, f)
    q = np.array([[-6.0, 0.0, 0.0], [6.0, 0.0, np.pi]])
    t, least = 0.0, np.inf
    while t < duration_s:
        q, _, _ = c.step(t, q, step_s, Obstacles())
        t += step_s
        a, b = shapely.polygons(corners(q[:, 0], q[:, 1], q[:, 2], 4.5, 1.8))
        least = min(least, -1.0 if a.intersects(b) else a.distance(b))
    return least


@pytest.mark.parametrize("step_s", [0.05, 0.25, 1.0])
def test_guard_keeps_cars_apart_at_any_step(step_s):
    assert _head_on(step_s) > 0


def test_without_the_swept_bound_cars_collide(monkeypatch):
    # the same head-on cars with the guard's bound for arcs dropped: they drive into each other
    monkeypatch.setattr(controller_module, "swept_bound_m", lambda s, k, wb, r: 0.0 * s)
    assert _head_on(1.0) < 0


def _side_by_side(gap_m, heading_rad, step_s, duration_s=3.0):
    """Two 3 x 1 m cars side by side gap_m apart (the second at heading_rad), their slots
    30 m ahead and moving on at 5 m/s; returns the least shapely gap seen and the last."""
    agents = Agents([3.0, 3.0], [1.0, 1.0], model="bicycle")
    formation = Formation("points", 2, speed_mps=5.0, points=((30.0, 0.0, 0.0), (30.0, 5.0, 0.0)))
    c = FormationController(ControlParams(), agents, formation)
    q = np.array([[0.0, 0.0, 0.0], [0.0, 1.0 + gap_m, heading_rad]])
    obstacles, t, least, gap = Obstacles(), 0.0, np.inf, np.inf
    c.command(0.0, q, obstacles)
    for k in range(1, round(duration_s / step_s) + 1):
        q, _, _ = c.step(t, q, step_s, obstacles)
        t = k * step_s
        c.command(t, q, obstacles)
        a, b = shapely.polygons(corners(q[:, 0], q[:, 1], q[:, 2], [3.0, 3.0], [1.0, 1.0]))
        gap = -1.0 if shapely.intersects(a, b) else shapely.distance(a, b)
        least = min(least, gap)
    return least, gap


@pytest.mark.parametrize("step_s", [0.05, 0.5])
@pytest.mark.parametrize("heading_rad", [0.0, np.pi])
@pytest.mark.parametrize("gap_m", [0.02, 0.2])
def test_cars_side_by_side_never_touch(gap_m, heading_rad, step_s):
    # pushed apart across their headings, each car's nearest twist is a full-lock arc, and
    # the ends behind the rear axle swing into the other car: the gap shrank by f at every
    # sub-step, to 0 in floating point (a touch; shapely's intersects) within 1 s. The
    # guard's floor (controller.GUARD_FLOOR_M) keeps it; without it this fails.
    least, _ = _side_by_side(gap_m, heading_rad, step_s)
    assert least >= 0.999e-3  # GUARD_FLOOR_M, 1 mm


@pytest.mark.xfail(
    strict=True,
    reason="side by side and pushed apart, cars stay jammed at the guard's floor: their "
    "arcs close the gap (driving straight would slide them apart); not built",
)
def test_cars_side_by_side_drive_apart():
    _, last = _side_by_side(0.02, np.pi, 0.05, duration_s=10.0)
    assert last > 0.1


def _car_scenario(name, step_s, seed, n, duration_s, tmp_path):
    raw = tomllib.loads((SCENARIOS / f"{name}.toml").read_text())
    rng = np.random.default_rng([seed, int(step_s * 100), 7])
    raw["agents"].update(
        count=n,
        model="bicycle",
        initial="explicit",
        poses=random_poses(rng, n, 3.0, 1.0, (-40, 40, -40, 40), min_gap_m=0.5),
    )
    raw["scenario"].update(duration_s=duration_s, step_s=step_s, seed=seed)
    return build(raw, f"{name}-car{seed}")


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(2))
@pytest.mark.parametrize("step_s", [0.01, 0.1, 0.25])
@pytest.mark.parametrize("name", ["paper_circle", "paper_lattice"])
def test_random_car_layouts_never_overlap_and_never_slip(name, step_s, seed, tmp_path):
    rng = np.random.default_rng([seed, int(step_s * 100)])
    n = int(rng.integers(2, 13))
    sc = _car_scenario(name, step_s, seed, n, 6.0, tmp_path)
    trace = SubstepTrace(sc.initial)
    summary = run(sc, tmp_path, on_substep=trace).summary
    agent_gap, _ = min_gaps(tmp_path)
    assert agent_gap > 0, f"{n} cars: two touched or overlapped (shapely gap {agent_gap})"
    assert summary["min_agent_gap_m"] > 0
    m = car_motion(load_run(tmp_path), sc.agents.wheelbase_m)
    assert m["turns_on_spot"] == 0
    # every pose the sub-steps produced: no slip but rounding, the curvature within the limit
    # (the records alone hold S-bends at 0.1 and 0.25 s, whose chords look like slip)
    sub = trace.motion(sc.agents.wheelbase_m)
    assert sub["slip_rad"].size > 0
    assert np.degrees(sub["slip_rad"].max()) < 1e-6
    assert np.all(sub["curvature_1pm"] <= np.min(sc.agents.max_curvature_1pm) * (1 + 1e-9))


@pytest.mark.parametrize("n", [2, 8])
def test_car_antipodal_swaps_arrive(n, tmp_path):
    raw = {
        "scenario": {"duration_s": 60.0, "step_s": 0.1},
        "agents": {
            "count": n, "initial": "circle", "initial_radius_m": 10.0 if n == 2 else 30.0,
            "model": "bicycle",
        },
        "formation": {"kind": "antipodal"},
    }  # fmt: skip
    summary = run(build(raw, f"car-antipodal{n}"), tmp_path).summary
    aa, _ = min_gaps(tmp_path)
    assert aa > 0
    assert summary["formation_time_s"] is not None, "a car did not arrive"


def _narrow_passage(step_s, model="bicycle"):
    path = Path(__file__).resolve().parents[1] / "scenarios" / "narrow_passage.toml"
    raw = tomllib.loads(path.read_text())
    raw["agents"]["model"] = model
    return build(raw, str(path)).with_overrides(step_s=step_s)


@pytest.mark.parametrize("step_s", [0.05, 0.5])
def test_narrow_passage(step_s, tmp_path):
    """scenarios/narrow_passage.toml (a 2 m gap between two parked cars, three 1.8 m wide
    cars to goals beyond it): all three arrive, each through the gap (its centre inside the
    gap, not round the parked cars), never an overlap by shapely, and with a margin: every
    gap stays above half the braking margin of a car on its lane (CLEAR_MARGIN_M; without
    the braking the cars queueing for the gap backed into each other to 1.5e-5 m)."""
    summary = run(_narrow_passage(step_s), tmp_path).summary
    assert summary["formation_time_s"] is not None, "a car did not arrive"
    tr = load_run(tmp_path).trajectories
    inside = tr[(tr.x_m.abs() < 2.25) & (tr.y_m.abs() < 1.0)]
    assert set(inside.agent_id) == set(tr.agent_id), "a car went round the parked cars"
    aa, ao = min_gaps(tmp_path)
    margin = controller_module.CLEAR_MARGIN_M / 2
    assert aa > margin and ao > margin, (aa, ao)


def test_narrow_passage_needs_the_lane(tmp_path, monkeypatch):
    """Without the lane (a car that an obstacle blocks walks round its inflated corners, as
    before), the cars stand at the mouth of the gap or go round: not all through."""
    from rect_platoon.core import avoidance

    monkeypatch.setattr(avoidance.Avoidance, "_find_lane", lambda self, *a: None)
    scenario = _narrow_passage(0.5).with_overrides(duration_s=60.0)
    summary = run(scenario, tmp_path).summary
    tr = load_run(tmp_path).trajectories
    inside = tr[(tr.x_m.abs() < 2.25) & (tr.y_m.abs() < 1.0)]
    assert summary["formation_time_s"] is None or len(set(inside.agent_id)) < 3


def test_car_compare_script_runs(tmp_path):
    # scripts/car_compare.py, the side-by-side table of docs/cars.md, at a tiny size
    import subprocess
    import sys

    script = Path(__file__).resolve().parents[1] / "scripts" / "car_compare.py"
    r = subprocess.run(
        [sys.executable, str(script), "--seeds", "1", "--steps", "0.5", "--duration", "2",
         "--scenarios", "paper_circle", "--workers", "1", "--out", str(tmp_path)],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "bicycle" in r.stdout and "holonomic" in r.stdout
    assert (tmp_path / "car_compare.csv").exists()


def _pedestrian_passing(keep_lane: bool):
    """A car standing on its (standing) reference at the origin, heading +x; a pedestrian
    walks past its right side 0.35 m from it. Returns the car's poses."""
    f = Formation("points", 1, points=((0.0, 0.0, 0.0),))
    agents = Agents(
        [4.5], [1.8], model="bicycle", reverse=False, keep_lane=keep_lane,
        max_accel_mps2=2.6, max_decel_mps2=4.5,
    )  # fmt: skip
    c = FormationController(ControlParams(), agents, f)
    q = np.array([[0.0, 0.0, 0.0]])
    poses, t, dt = [q], 0.0, 0.1
    for _ in range(100):
        x = 6.0 - 1.3 * t  # walking at 1.3 m/s against the car's heading
        person = Obstacles(circles=[[x, -0.9 - 0.35 - 0.3, 0.3]], circle_velocity=[[-1.3, 0.0]])
        q, _, _ = c.step(t, q, dt, person)
        t += dt
        poses.append(q)
    return np.concatenate(poses)


def test_a_car_that_keeps_its_lane_is_not_pushed_out_of_it():
    # without keep_lane the obstacle potential pushes the standing car away from the
    # pedestrian, forwards and sideways (measured in SUMO's grid6: into the oncoming lane,
    # where a SUMO car hit it); keeping its lane it stands (it may only be slowed)
    free = _pedestrian_passing(keep_lane=False)
    kept = _pedestrian_passing(keep_lane=True)
    assert np.abs(free[:, 1]).max() > 0.05 or np.abs(free[:, 2]).max() > 0.02
    # on its lane's line and heading, and not pushed on either (it may only be slowed: it
    # stands, as its reference does)
    assert np.abs(kept[:, 1]).max() < 1e-9 and np.abs(kept[:, 2]).max() < 1e-9
    assert np.abs(kept[:, 0]).max() < 1e-9


def test_narrow_sweep_script_runs(tmp_path):
    # scripts/narrow_sweep.py (the narrow passage from random starts, docs/cars.md), tiny
    import subprocess
    import sys

    script = Path(__file__).resolve().parents[1] / "scripts" / "narrow_sweep.py"
    r = subprocess.run(
        [sys.executable, str(script), "--seeds", "1", "--steps", "0.5", "--duration", "3",
         "--workers", "1", "--out", str(tmp_path)],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "step 0.5 s: all arrive in 0 of 1" in r.stdout, r.stdout


@pytest.mark.parametrize("turn_about", [True, False])
def test_a_car_whose_moving_slot_stays_behind_it_turns_about(turn_about, monkeypatch):
    # a car outside the paper's circle, facing outwards (where seed 14 of the bicycle circle
    # left one): its slot runs round inside the circle, always behind it. Standing, it would
    # wait for ever; it turns about (forwards, full lock) and catches the slot up.
    f = Formation("circle", 1, radius_m=20.0, omega_radps=0.5)
    agents = Agents([3.0], [1.0], model="bicycle", reverse=False)
    c = FormationController(ControlParams(), agents, f)
    if not turn_about:
        monkeypatch.setattr(controller_module, "turn_about", lambda u, q, r, rd, v, k, *_: (v, k))
    a = 0.55
    q = np.array([[24.6 * np.cos(a), 24.6 * np.sin(a), a]])
    t, moved = 0.0, 0.0
    while t < 30.0:
        q2, _, _ = c.step(t, q, 0.05, Obstacles())
        moved += np.hypot(*(q2[0, :2] - q[0, :2]))
        q, t = q2, t + 0.05
    qf, _ = f.reference(t)
    err = np.hypot(*(q[0, :2] - qf[0, :2]))
    if turn_about:
        assert err < 0.5
    else:
        assert moved == 0.0 and err > 5.0  # what the rule is for: without it, it stands


@pytest.mark.parametrize("ahead_m", [6.0, 10.0])
def test_a_car_ahead_of_a_slot_that_comes_along_waits_for_it(ahead_m):
    # the other side of the turn about: a car ahead of its slot, which comes along behind it
    # on the same line, stands and waits (turned about, it drove a loop: 7.9 m off the line)
    f = Formation("line", 1, speed_mps=3.0, first_offset_m=-1.0, spacing_m=1.0)
    c = FormationController(ControlParams(), Agents([4.5], [1.8], model="bicycle"), f)
    q, _ = f.reference(0.0)
    q[0, 0] += ahead_m
    t, off = 0.0, 0.0
    while t < 10.0:
        q, _, _ = c.step(t, q, 0.05, Obstacles())
        t += 0.05
        qf, _ = f.reference(t)
        off = max(off, abs(q[0, 1] - qf[0, 1]), abs(q[0, 2]))
    assert off < 1e-6
    assert np.hypot(*(q[0, :2] - qf[0, :2])) < 0.05


def test_queued_is_a_car_straight_behind_a_neighbour_whose_slot_moves():
    from rect_platoon.core.avoidance import AGENT, Avoidance

    av = Avoidance(3, ControlParams(), [4.5] * 3, [1.8] * 3, car=[True, False, True])
    ahead = (0.0, 0.0, 0.0, 4.5, 1.8)  # agent 2's rectangle (x, y, heading, L, W)
    qf = np.zeros((3, 3))
    av.goal = np.array([[0.0, 0.0], [0.0, 0.0], [1.0, 0.0]])  # agent 2's slot moves on

    def queued(i, x, y, heading):
        q = np.zeros((3, 3))
        q[i] = (x, y, heading)
        return av._queued(i, (AGENT, 2), ahead, q, qf)

    assert queued(0, -5.1, 0.0, 0.0)  # 0.6 m behind it
    assert not queued(0, -1.0, 2.1, 0.0)  # 0.3 m to its left
    assert not queued(0, -5.1, 0.0, np.pi)  # behind it, facing away
    assert not queued(1, -5.1, 0.0, 0.0)  # a holonomic agent makes room as before
    av.goal[2] = qf[2, :2]  # a standing slot: the car ahead stays there
    assert not queued(0, -5.1, 0.0, 0.0)


@pytest.mark.parametrize("queue_rule", [True, False])
def test_cars_queued_behind_a_stopped_car_wait_and_the_circle_forms(
    queue_rule, monkeypatch, tmp_path
):
    # seed 57 of the bicycle circle (0.05 s): a car stood (making room beside the car ahead,
    # whose slot had run on), the car behind it stopped behind it and made room in turn, and
    # the jam went round the circle (9.7 m off after 30 s). Queued cars wait instead (formed
    # at 9.8 s). Seed 8 showed it until cars kept their gear (nearest_twist's keep_gear);
    # seed 57 until the sub-steps' references were fixed (stop 25: it forms at 7.25 s either
    # way). Seed 14 since: 9.8 s with the rule, not formed and 8.3 m off at 20 s without.
    from rect_platoon.core import avoidance

    if not queue_rule:
        monkeypatch.setattr(avoidance.Avoidance, "_queued", lambda *_: False)
    raw = tomllib.loads((SCENARIOS / "paper_circle.toml").read_text())
    raw["agents"]["model"] = "bicycle"
    sc = build(raw, "paper_circle-bicycle").with_overrides(seed=14, step_s=0.05, duration_s=20.0)
    summary = run(sc, tmp_path).summary
    aa, _ = min_gaps(tmp_path)
    assert aa > 0
    if queue_rule:
        assert summary["formation_time_s"] is not None
    else:
        assert summary["formation_time_s"] is None and summary["final_max_position_error_m"] > 5.0


@pytest.mark.parametrize("backing_up", [True, False])
def test_a_car_backing_up_round_a_neighbour_backs_up_to_the_end(backing_up):
    # a car stalled behind a neighbour it goes round backs up a car length first (a
    # three-point turn). Half a metre back, the neighbour no longer stands in its straight
    # way to its goal; had that ended the engagement, it would drive up behind the neighbour
    # again and stall there, round and round (the line, seed 15 at 0.05 s: 40 s so, with the
    # neighbour yielding to it against an obstacle). It backs up to the end first.
    from rect_platoon.core.avoidance import AGENT, Avoidance, Engagement

    av = Avoidance(2, ControlParams(), [3.0, 3.0], [1.0, 1.0], car=[True, True])
    agents = Agents([3.0, 3.0], [1.0, 1.0], model="bicycle")
    q = np.array([[-3.8, -1.2, 0.0], [0.0, 0.0, 0.0]])  # car 0 backed off behind car 1
    qf = np.array([[20.0, -2.0, 0.0], [24.0, 0.0, 0.0]])  # their slots, far ahead
    e = Engagement(AGENT, 1, 0.0, sigma=1, waypoint=1)
    if backing_up:
        e.backup, e.backed_up = np.array([-6.3, -1.2]), True
    av.engaged[0][(AGENT, 1)] = e
    av._target_key[0] = (AGENT, 1)
    close = [(0, 1), (1, 0)]
    av.update(0.05, q, qf, qf[:, :2], agents, Obstacles(), close, [], qf[:, 2])
    if backing_up:
        assert (AGENT, 1) in av.engaged[0] and np.allclose(av.target[0], [-6.3, -1.2])
    else:  # not in the way: released at once (what a backing car was too)
        assert not av.engaged[0]
