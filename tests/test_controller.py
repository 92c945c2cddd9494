"""The control law, Algorithm 1 and the guarded integrator, without SUMO."""

from __future__ import annotations

import dataclasses
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import shapely
from oracle import corners, min_gaps

from rect_platoon.core.controller import FormationController
from rect_platoon.core.formations import KINDS, Formation
from rect_platoon.core.model import Agents, ControlParams, Obstacles
from rect_platoon.kinematic import run
from rect_platoon.scenario import build, load


def controller(n, formation, **agent_kw):
    agents = Agents(np.full(n, 3.0), np.full(n, 1.0), **agent_kw)
    return FormationController(ControlParams(), agents, formation)


def test_core_imports_without_sumo():
    code = (
        "import sys; sys.modules['libsumo'] = None; sys.modules['traci'] = None; "
        "import rect_platoon.core.controller, rect_platoon.kinematic"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


WARM_UP_PROBE = """
import sys, tempfile
import numba
import rect_platoon.core.kernels as k
from rect_platoon.core.controller import warm_up
from rect_platoon.kinematic import run
from rect_platoon.scenario import load

def loaded():
    return {n: len(d.signatures) for n, d in vars(k).items()
            if isinstance(d, numba.core.registry.CPUDispatcher)}

scenarios = [load(sys.argv[1] + "/" + name + ".toml") for name in sys.argv[2:]]
warm_up(scenarios[0].params)
before = loaded()
for sc in scenarios:
    with tempfile.TemporaryDirectory() as out:
        run(sc, out)
after = loaded()
print({n: after[n] - before[n] for n in after if after[n] != before[n]})
"""


def test_warm_up_loads_every_kernel_a_run_calls():
    # a kernel warm_up leaves out is loaded (or, on a new install, compiled: 2-3 s) in the
    # middle of the first run that needs it: the line past its obstacles takes every path
    # (clusters that sub-step, exact and cross-cluster gaps, Algorithm 1's escapes), the
    # narrow passage the car-like ones
    pytest.importorskip("numba")
    root = Path(__file__).resolve().parents[1] / "scenarios"
    out = subprocess.run(
        [sys.executable, "-c", WARM_UP_PROBE, str(root), "paper_line_obstacles", "narrow_passage"],
        check=True, capture_output=True, text=True,
    )  # fmt: skip
    assert out.stdout.strip() == "{}", f"kernels first loaded after warm_up: {out.stdout}"


@pytest.mark.parametrize("step_s", [0.05, 0.5])
def test_a_kinematic_run_passes_algorithm_1_once_at_each_time(step_s, tmp_path, monkeypatch):
    # Algorithm 1 keeps state (engagements, waypoints, the stall clocks): a run that also
    # evaluated it for the record at the time the next step starts at moved it on twice
    from rect_platoon.core.avoidance import Avoidance

    times = []
    update = Avoidance.update

    def noted(self, t, *a, **kw):
        times.append(round(t, 9))
        return update(self, t, *a, **kw)

    monkeypatch.setattr(Avoidance, "update", noted)
    root = Path(__file__).resolve().parents[1] / "scenarios"
    sc = load(root / "paper_line_obstacles.toml").with_overrides(step_s=step_s, duration_s=3.0)
    run(sc, tmp_path)
    macro = int(np.ceil(step_s / sc.params.max_substep_s - 1e-9))
    assert len(times) == len(set(times)), "Algorithm 1 passed twice at some time"
    assert len(times) == round(3.0 / step_s) * macro + 1  # and the record's at the end


def test_tracking_is_exact_exponential_decay():
    # one agent, static reference 10 m away: e(t) = e0 exp(-c1 k1 t) (c1 k1 = 1)
    f = Formation("points", 1, points=((10.0, 0.0, 0.0),))
    c = controller(1, f)
    q, _, _ = c.step(0.0, np.array([[0.0, 0.0, 0.0]]), 2.0, Obstacles())
    assert q[0, 0] == pytest.approx(10.0 - 10.0 * np.exp(-2.0), rel=1e-9)
    assert q[0, 1] == pytest.approx(0.0, abs=1e-12)


def test_agent_on_moving_reference_moves_with_it():
    # on its reference at t = 0, an agent of a 5 m/s line stays on it: 5 m/s for 2 s is 10 m
    f = Formation("line", 1, speed_mps=5.0)
    c = controller(1, f)
    q0, _ = f.reference(0.0)
    q, _, _ = c.step(0.0, q0, 2.0, Obstacles())
    assert q[0, 0] == pytest.approx(10.0, abs=1e-9)
    assert q[0, 1] == pytest.approx(q0[0, 1], abs=1e-12)


@pytest.mark.parametrize("kind", KINDS)
def test_formation_derivative_matches_finite_differences(kind):
    pts = tuple((3.0 * k, -2.0 * k, 0.1 * k) for k in range(7))
    f = Formation(kind, 7, speed_mps=2.0, heading_rad=0.3, points=pts)
    for t in (0.0, 1.3, 7.9):
        _, qd = f.reference(t)
        a, _ = f.reference(t + 1e-6)
        b, _ = f.reference(t - 1e-6)
        fd = (a - b) / 2e-6
        assert np.allclose(fd, qd, atol=1e-5)


def test_paper_formations_match_section_v():
    n = 15
    i = np.arange(1, n + 1)
    q, _ = Formation("line", n, speed_mps=5.0).reference(2.0)
    assert np.allclose(q[:, 1], -3 * n / 2 + 2 * i) and np.allclose(q[:, 0], 10.0)
    q, _ = Formation("circle", n, omega_radps=0.5).reference(1.0)
    ang = 0.5 + 2 * np.pi * i / n
    assert np.allclose(q[:, 0], 20 * np.cos(ang)) and np.allclose(q[:, 2], np.pi / 2 + ang)
    q, _ = Formation("multicircle", n, radius_m=15.0, radius_step_m=3.0, omega_radps=0.3).reference(
        1.0
    )
    assert np.allclose(q[:, 1], (15 + 3 * (i - 1)) * np.sin(0.3))
    q, _ = Formation("lattice", n).reference(0.0)
    r0 = np.where(i <= 5, 10, 20)
    assert np.allclose(q[:, 0], -r0 * np.sin(4 * np.pi * (i - 1) / r0 + np.pi))
    assert np.allclose(q[:, 1], r0 * np.cos(4 * np.pi * (i - 1) / r0 + np.pi))


def _layout():
    # agents 0 and 1 close enough to repel and engage; agent 2 far away
    q = np.array([[0.0, 0.0, 0.0], [0.0, 1.3, 0.0], [0.0, 40.0, 0.0]])
    f = Formation("points", 3, points=((0.0, 5.0, 0.0), (0.0, -5.0, 0.0), (0.0, 30.0, 1.0)))
    return q, f


def test_agent_outside_comm_range_changes_nothing():
    q, f = _layout()
    c3 = controller(3, f, comm_range_m=10.0)
    u3 = [c3.command(t, q, Obstacles()).u for t in (0.0, 0.5, 1.0, 1.6)]
    # the same two agents without the third: identical commands
    f2 = Formation("points", 2, points=f.points[:2])
    c2 = controller(2, f2, comm_range_m=10.0)
    u2 = [c2.command(t, q[:2], Obstacles()).u for t in (0.0, 0.5, 1.0, 1.6)]
    for a, b in zip(u3, u2):
        assert np.array_equal(a[:2], b)
    # and the third is felt once it is inside the range
    q_near = q.copy()
    q_near[2] = [0.0, 2.6, 0.0]
    near = controller(3, f, comm_range_m=10.0).command(0.0, q_near, Obstacles()).u
    assert not np.allclose(near[1], u2[0][1])


def test_obstacle_outside_sensing_range_changes_nothing():
    q = np.array([[0.0, 0.0, 0.0]])
    f = Formation("points", 1, points=((10.0, 0.0, 0.0),))
    near = Obstacles(rects=[[3.0, 1.2, 0.0, 2.0, 0.8]])
    far = Obstacles(
        rects=[[3.0, 1.2, 0.0, 2.0, 0.8], [0.0, 14.0, 0.0, 2.0, 2.0]], circles=[[-13.0, 0.0, 1.0]]
    )
    for t in (0.0, 0.7):
        a = controller(1, f, sensing_range_m=10.0).command(t, q, near).u
        b = controller(1, f, sensing_range_m=10.0).command(t, q, far).u
        assert np.array_equal(a, b)
    # an obstacle inside the range does change the command
    close = Obstacles(rects=[[3.0, 1.2, 0.0, 2.0, 0.8], [0.0, 1.0, 0.0, 2.0, 0.4]])
    assert not np.array_equal(
        controller(1, f).command(0.0, q, close).u, controller(1, f).command(0.0, q, near).u
    )


@pytest.mark.parametrize("step_s", [0.01, 0.05, 0.2, 0.5, 1.0])
def test_guard_keeps_rectangles_apart_at_any_step(step_s):
    # two agents driven straight at each other; without the guard one long step overshoots
    f = Formation("points", 2, points=((10.0, 0.0, 0.0), (-10.0, 0.0, 0.0)))
    c = controller(2, f)
    q = np.array([[-3.0, 0.0, 0.0], [3.0, 0.0, np.pi]])
    t = 0.0
    while t < 20.0:
        q, _, _ = c.step(t, q, step_s, Obstacles())
        t += step_s
        a, b = shapely.polygons(corners(q[:, 0], q[:, 1], q[:, 2], 3.0, 1.0))
        assert not a.intersects(b) and a.distance(b) > 0


def _liveness(n, step_s, duration_s, tmp_path):
    raw = {
        "scenario": {"duration_s": duration_s, "step_s": step_s},
        "agents": {"count": n, "initial": "circle", "initial_radius_m": 10.0 if n == 2 else 30.0},
        "formation": {"kind": "antipodal"},
    }
    result = run(build(raw, f"antipodal{n}"), tmp_path / f"live{n}")
    aa, _ = min_gaps(tmp_path / f"live{n}")
    return result.summary, aa


@pytest.mark.parametrize("n", [2, 8, 15])
@pytest.mark.parametrize("step_s", [0.05, 0.5])
def test_antipodal_swaps_arrive_without_collision(n, step_s, tmp_path):
    # 2: exactly head-on; 8 and 15 on a 30 m circle, each to the opposite point
    summary, oracle_gap = _liveness(n, step_s, 90.0, tmp_path)
    assert oracle_gap > 0
    assert summary["formation_time_s"] is not None, "deadlock: not every agent arrived"
    assert summary["final_max_position_error_m"] < 0.05


def test_speed_and_turn_rate_limits_hold_over_every_step():
    f = Formation("points", 2, points=((30.0, 0.0, 3.0), (-30.0, 5.0, -3.0)))
    agents = Agents(
        np.full(2, 3.0), np.full(2, 1.0), max_speed_mps=[1.5, 4.0], max_turn_rate_radps=[0.2, 0.5]
    )
    c = FormationController(ControlParams(), agents, f)
    q = np.array([[0.0, 0.0, 0.0], [0.0, 6.0, 0.0]])
    t, dt = 0.0, 0.5
    for _ in range(20):
        q2, _, _ = c.step(t, q, dt, Obstacles())
        speed = np.hypot(*(q2[:, :2] - q[:, :2]).T) / dt
        turn = np.abs(q2[:, 2] - q[:, 2]) / dt
        assert np.all(speed <= agents.max_speed_mps + 1e-9)
        assert np.all(turn <= agents.max_turn_rate_radps + 1e-9)
        q, t = q2, t + dt
    # and the limits bind: the first agent moved at its limit while far from its goal
    assert speed[0] == pytest.approx(1.5)


@pytest.mark.parametrize("step_s", [0.05, 0.5])
def test_mixed_fleet_column_past_obstacles(step_s, tmp_path):
    # cars, vans and a bus of their own sizes in a column through a gap between obstacles
    raw = {
        "scenario": {"duration_s": 60.0, "step_s": step_s},
        "agents": {
            "count": 5,
            "length_m": [4.5, 3.0, 12.0, 5.5, 4.0],
            "width_m": [1.8, 1.0, 2.5, 2.1, 1.7],
            "comm_range_m": 25.0,
            "sensing_range_m": 25.0,
            "max_speed_mps": 8.0,
            "initial": "explicit",
            "poses": [[0, 0, 0], [-8, 2, 0.2], [-25, -3, 0], [-40, 1, 0], [-50, -2, 0.1]],
        },
        "formation": {"kind": "column", "speed_mps": 4.0, "spacing_m": 15.0},
        "obstacles": [
            {"kind": "rect", "x_m": 60.0, "y_m": 4.5, "length_m": 10.0, "width_m": 5.0},
            {"kind": "circle", "x_m": 90.0, "y_m": 0.5, "radius_m": 1.0},
        ],
    }
    summary = run(build(raw, "mixed"), tmp_path).summary
    aa, ao = min_gaps(tmp_path)
    assert aa > 0 and ao > 0
    assert summary["formation_time_s"] is not None


@pytest.mark.parametrize("step_s", [0.05, 0.2, 0.5])
def test_moving_obstacles_never_touch_an_agent(step_s, tmp_path):
    # a standing line abreast; a car-sized box drives through it along x at 12 m/s and a
    # pedestrian-sized circle crosses it along y at 4 m/s
    raw = {
        "scenario": {"duration_s": 40.0, "step_s": step_s},
        "agents": {
            "count": 5,
            "initial": "explicit",
            "poses": [[0.0, 4.0 * k, 0.0] for k in range(5)],
        },
        "formation": {
            "kind": "points",
            "points": [[0.0, 4.0 * k, 0.0] for k in range(5)],
        },
        "obstacles": [
            {
                "kind": "rect",
                "x_m": -30.0,
                "y_m": 4.0,
                "length_m": 4.5,
                "width_m": 1.8,
                "vx_mps": 12.0,
            },
            {"kind": "circle", "x_m": 1.0, "y_m": -20.0, "radius_m": 0.3, "vy_mps": 4.0},
        ],
    }
    summary = run(build(raw, "moving"), tmp_path).summary
    aa, ao = min_gaps(tmp_path)
    assert aa > 0 and ao > 0
    # the obstacles did pass through (recorded where they were) ...
    import pandas as pd

    ob = pd.read_csv(tmp_path / "obstacles.csv")
    assert ob[ob.kind == "rect"].x_m.max() == pytest.approx(-30.0 + 12.0 * 40.0)
    # ... and the agents are back on their points afterwards
    assert summary["final_max_position_error_m"] < 0.05


def test_fast_obstacle_shortens_the_substep():
    # an agent at rest, a circle coming at it along its axis at 20 m/s: with 0.05 s sub-steps
    # the circle would jump 1 m at a time, from a gap of 1 m straight into the agent before
    # any repulsion acts; the guard shortens the sub-step so that the agent gets away
    f = Formation("points", 1, points=((0.0, 0.0, 0.0),))
    c = controller(1, f)
    q = np.array([[0.0, 0.0, 0.0]])
    obstacles = Obstacles(circles=[[-20.0, 0.0, 0.5]], circle_velocity=[[20.0, 0.0]])
    t, dt, least, moved = 0.0, 0.05, np.inf, 0.0
    for _ in range(40):
        q, cmd, substeps = c.step(t, q, dt, obstacles)
        obstacles, t = obstacles.advanced(dt), t + dt
        cx, cy, cr = obstacles.circles[0]
        agent = shapely.Polygon(corners(*q[0], 3.0, 1.0))
        least = min(least, agent.distance(shapely.Point(cx, cy)) - cr)
        moved = max(moved, float(np.hypot(*q[0, :2])))
        assert not agent.intersects(shapely.Point(cx, cy).buffer(cr, quad_segs=64))
    assert least > 0
    assert moved > 0.1  # it had to move out of the way


def _cross_cluster_run(monkeypatch, keep_budget: bool) -> tuple[float, int]:
    """Agents A (0), B (1) and C (2), 3 x 1 m in a row along x: B 5 cm behind A, C 80 cm
    ahead of it (beyond the reach of the potential [29]). A law that pushes B into A at
    1.8 m/s when the macro step starts makes A and B a cluster (C, standing, is not in it:
    1.8 m/s over 0.05 s uses less than f/2 of the 80 cm); between the cluster's sub-steps
    the law turns adversarial and drives A at C at 50 m/s. The guard must hold whatever the
    law commands. Returns the least gap A-C over a few steps and the sub-steps taken."""
    import rect_platoon.core.controller as ctl_module

    if not keep_budget:
        monkeypatch.setattr(
            ctl_module, "cross_cluster_budget", lambda h, i, j, g, lab, f: np.full(len(h), np.inf)
        )
    q = np.array([[0.0, 0.0, 0.0], [-3.05, 0.0, 0.0], [3.8, 0.0, 0.0]])
    agents = Agents(np.full(3, 3.0), np.full(3, 1.0))
    formation = Formation("points", 3, points=tuple(map(tuple, q)))
    ctl = FormationController(ControlParams(kernel="numpy"), agents, formation)
    law, local = ctl.command, ctl._local_command

    def push(cmd, rows_speed):
        rep = cmd.repulse.copy()
        for k, v in rows_speed.items():
            rep[k] = (v, 0.0, 0.0)
        return dataclasses.replace(cmd, repulse=rep, u=rep.copy())

    monkeypatch.setattr(ctl, "command", lambda *a: push(law(*a), {0: 0.0, 1: 1.8}))
    monkeypatch.setattr(ctl, "_local_command", lambda *a: push(local(*a), {0: 50.0, 1: 0.0}))
    least, substeps = np.inf, 0
    for k in range(4):  # one macro step a call, to see where each ends
        q, _, ns = ctl.step(0.05 * k, q, 0.05, Obstacles())
        substeps += ns
        a, c = (shapely.Polygon(corners(*q[m], 3.0, 1.0)) for m in (0, 2))
        # A, pushed along +x, must stay behind C (sampled once a step, so passing through
        # C within a step counts too)
        through = a.intersects(c) or q[0, 0] > q[2, 0]
        least = min(least, -1.0 if through else a.distance(c))
    return least, substeps


def test_local_substeps_keep_cross_cluster_gaps(monkeypatch):
    # A and B sub-step as a cluster; C moves in one piece: with the cross-cluster budget A's
    # whole path in a macro step is at most f/2 of its gap to C, which keeps (1 - f) of it
    least, substeps = _cross_cluster_run(monkeypatch, keep_budget=True)
    assert substeps > 8  # the cluster did sub-step
    assert least > 0


def test_without_the_cross_cluster_budget_agents_collide(monkeypatch):
    least, _ = _cross_cluster_run(monkeypatch, keep_budget=False)
    assert least < 0


@pytest.mark.parametrize("cap", [5.0, 1.0])
def test_the_heading_push_is_bounded(cap):
    # two 3 x 1 m agents 8 cm apart, one turned against the other: the barrier's slope asks
    # for a turn of hundreds of rad/s; the push turns each at most so fast that its corners
    # move at push_corner_speed_mps, in the same sense as the unbounded push
    q = np.array([[0.0, 0.0, 0.3], [0.0, 1.5, 0.0]])
    agents = Agents(np.full(2, 3.0), np.full(2, 1.0))
    formation = Formation("points", 2, points=tuple(map(tuple, q)))
    r = np.hypot(3.0, 1.0) / 2
    free = FormationController(ControlParams(push_corner_speed_mps=np.inf), agents, formation)
    unbounded = free.command(0.0, q, Obstacles())
    assert 0 < unbounded.agent_gap_m.min() < 0.2
    assert np.abs(unbounded.repulse[:, 2]).max() * r > 10 * cap  # what the cap is for
    ctl = FormationController(ControlParams(push_corner_speed_mps=cap), agents, formation)
    cmd = ctl.command(0.0, q, Obstacles())
    assert np.all(np.abs(cmd.repulse[:, 2]) * r <= cap + 1e-12)
    turning = np.abs(unbounded.repulse[:, 2]) > 1e-9
    assert np.all(np.sign(cmd.repulse[turning, 2]) == np.sign(unbounded.repulse[turning, 2]))
    np.testing.assert_allclose(cmd.repulse[:, :2], unbounded.repulse[:, :2])  # translation kept
