"""Crowds benchmark: the controller against ORCA on dense, interacting layouts (issue 13).

    python benchmarks/crowds.py [--quick] [--smoke] [--json PATH]

(``--smoke``: tiny layouts of 4-8 agents, 10 steps, to check that the script runs;
tests/test_benchmarks.py. ``--quick``: the full layouts with a quarter of the CPU budgets.)

Layouts (every agent holonomic, max speed 2 m/s, max turn rate 1 rad/s unless ``--turn-rate``
says otherwise (inf: none); outer steps of DT = 0.1 s; agents in the order given, agent 0
having the highest priority; ``--only swap mixed`` runs the layouts whose names start so):

* **crossing N** (N = 100, 500, 1000): two blocks of N/2 agents of 3 m x 1 m, 2 m apart
  edge to edge (centre pitch 5 m along the heading, 3 m across it), crossing each other at
  right angles. A block is ``across`` agents wide, the least divisor of N/2 that is at least
  sqrt(N/2): 10 wide x 5 deep at N = 100, 25 x 10 at 500, 25 x 20 at 1000. Block A (agents
  0 .. N/2 - 1) heads +x, centred on y = 0; block B (the rest) heads +y, centred on x = 0
  (A's layout turned by 90 degrees). Each block's front rank starts 2 m short of the crossing
  square (the square both blocks sweep); each agent's goal is its start pose moved along its
  heading so far that the block ends as the mirror image of its start (rear rank 2 m past the
  square): 55 / 125 / 175 m. R_i = nu_i = 10 m. (Side by side, the agents' circumscribed
  circles, 3.16 m across, overlap by 0.16 m at the start: ORCA circ starts in contact.)
* **swap N** (N = 20, 50): 3 m x 1 m agents on a 30 m circle (agent k at angle 2 pi k / N,
  facing the centre), each going to the diametrically opposite point with its start heading
  (the scenario files' ``initial = "circle"``, ``formation.kind = "antipodal"``).
  R_i = nu_i = 10 m.
* **mixed 20**: an antipodal swap on a 40 m circle of 14 cars of 4.5 m x 1.8 m and 6 trucks of
  12 m x 2.5 m, the trucks at places 0, 3, 7, 10, 13, 17 (round(20 k / 6)); holonomic like
  the rest. R_i = nu_i = 25 m (the controller needs more than two truck half-diagonals plus
  mu_m: 13.06 m).

Methods, in the same run, from the same start poses to the same goals:

* **controller**: ``FormationController`` with default ``ControlParams()`` and a standing
  formation of the goal poses (``Formation("points")``, speed 0), one
  ``step(t, q, 0.1, Obstacles())`` call per outer step; the figure is its CPU time
  (``time.process_time``; this machine is shared, and CPU time is what the call costs).
* **ORCA circ**: ORCA (``pyrvo``, RVO2's C++; ``pip install --no-deps pyrvo``; skipped where
  it is not installed) with each agent a circle of its rectangle's circumscribed radius (the
  half-diagonal); **ORCA half-L**: the same with radius half the length (the rectangle's
  corners stick out). Neighbour distance R_i, 10 neighbours, time horizons 2 s, max speed
  2 m/s; preferred velocity towards the goal, (g - p) / |g - p| min(2 m/s, |g - p| / DT),
  plus a random perturbation of at most 1e-4 m/s (seeded), as RVO2's example programs add to
  break symmetric equilibria (it does not break the swaps' jam here). The figure is
  ``do_step``'s CPU time. ORCA moves circles: the rectangle drawn for an ORCA agent has its
  circle's centre and its velocity's heading (kept from the last step while its speed is
  below 0.05 m/s; the start heading until it first moves).

Measured for every method, at every outer step:

* **interacting**: an outer step is interacting when, at its start, some pair of the agents'
  own shapes (the rectangles for the controller, ORCA's circles for ORCA) has a gap below
  mu_m = 0.8 m (the controller's interaction distance), or (controller) it took more
  sub-steps than a step with nobody near (DT / max_substep_s = 2 with the defaults).
  Reported: the median CPU ms over the interacting steps (over all steps if none was), the
  median over all steps, how many steps interacted; for the controller the median sub-step
  count over the interacting steps and the largest over all;
* **overlaps** of the real rectangles by shapely, before the first step and after every
  step: the steps with some pair of rectangles whose intersection area exceeds 1e-9 m^2, the
  number of such (step, pair) cases and the largest area; and the least rectangle gap seen
  (shapely; only gaps below 0.8 m are looked at, "-" when there were none);
* **arrival**: an agent has arrived when its centre is within 0.5 m of its goal (the
  formation clock's position tolerance); "arrived" counts them at the last step, with the
  time of the first step at which all had arrived (the run stops there);
* **progress**: the mean over agents of the fraction of the start distance to the goal closed,
  1 - |g - p(t)| / |g - p(0)|, at T, the controller's last step time (for ORCA its value at
  the same T, so that the two compare at equal simulated time).

How long each runs. Every method runs until every agent has arrived or the layout's time cap
(eight times the longest straight-line travel time at 2 m/s: 220 / 500 / 700 s for the
crossings at N = 100 / 500 / 1000, 240 s for the swaps, 320 s for the mixed fleet). ORCA also
stops when it has stalled: its best progress so far grew by less than 1e-4 over the last 30 s
(its agents keep no state but their velocities, so such a jam is taken as final; the
controller is never stopped so: its Algorithm 1 ended a 40 s near-standstill of the swap of
50 and every agent arrived). The
controller also stops once its step calls have used the layout's CPU budget (full run:
crossing 60 / 180 / 240 s, swap 20 60 s, swap 50 120 s, mixed 120 s; ``--quick``: a quarter),
so that a full run on today's sub-stepping ends in about 20 minutes. The table's "steps run"
column gives the outer steps run (every one of them timed), the simulated time they reached
(the controller's is T) and which rule ended the run.

The figures go to benchmarks/crowds_results.json in a full run (``--json PATH`` to choose;
``--quick`` and ``--smoke`` write nothing unless given ``--json``).
"""

from __future__ import annotations

import argparse
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import shapely
from scipy.spatial import cKDTree

ROOT = Path(__file__).resolve().parents[1]
RESULTS = Path(__file__).resolve().parent / "crowds_results.json"
DT = 0.1
MAX_SPEED_MPS = 2.0
MAX_TURN_RADPS = 1.0
GAP_M = 2.0  # the crossing: gap between neighbours in a block, and block to crossing square
ARRIVED_M = 0.5  # rect_platoon.metrics.FORMATION_POSITION_TOL_M
OVERLAP_M2 = 1e-9
STANDING_MPS = 0.05  # an ORCA agent slower than this keeps its last heading
STALL_S, STALL_GAIN = 30.0, 1e-4  # ORCA stalled: best progress grew less than this in STALL_S
CAP_FACTOR = 8  # time cap: this many times the longest straight-line travel time
PERTURB_M_S = 1e-4  # RVO2's own examples perturb the preferred velocity by up to this
ORCA_NEIGHBOURS = 10
ORCA_HORIZON_S = 2.0


@dataclass(frozen=True)
class Layout:
    """Start poses and goal poses (n, 3), sizes (n,), the range R_i = nu_i, and stop rules."""

    name: str
    q0: np.ndarray
    goal: np.ndarray
    length_m: np.ndarray
    width_m: np.ndarray
    range_m: float
    t_cap_s: float
    cpu_budget_s: float

    @property
    def n(self) -> int:
        return len(self.q0)


def time_cap_s(q0, goal) -> float:
    """CAP_FACTOR times the longest straight-line travel time at the speed limit, whole
    seconds."""
    travel = np.hypot(*(goal[:, :2] - q0[:, :2]).T).max() / MAX_SPEED_MPS
    return float(math.ceil(CAP_FACTOR * travel - 1e-9))


def crossing(n: int, cpu_budget_s: float, t_cap_s: float | None = None) -> Layout:
    """Two blocks of n/2 3 m x 1 m agents crossing at right angles (see the docstring)."""
    if n % 2:
        raise ValueError(f"n: expected an even number of agents, got {n}")
    half = n // 2
    across = min(d for d in range(1, half + 1) if half % d == 0 and d * d >= half)
    deep = half // across
    length, width = 3.0, 1.0
    pitch_along, pitch_across = length + GAP_M, width + GAP_M
    half_span = ((across - 1) * pitch_across + width) / 2  # the crossing square's half side
    front = half_span + GAP_M + length / 2  # front rank's centre, before the square
    travel = 2 * front + (deep - 1) * pitch_along  # rear rank ends where the front was, mirrored
    side = (np.arange(across) - (across - 1) / 2) * pitch_across
    along = -front - np.arange(deep) * pitch_along
    a_along, a_side = (m.ravel() for m in np.meshgrid(along, side, indexing="ij"))
    block_a = np.column_stack([a_along, a_side, np.zeros(half)])  # heading +x
    block_b = np.column_stack([-a_side, a_along, np.full(half, np.pi / 2)])  # heading +y
    q0 = np.vstack([block_a, block_b])
    goal = q0.copy()
    goal[:, 0] += travel * np.cos(q0[:, 2])
    goal[:, 1] += travel * np.sin(q0[:, 2])
    sizes = np.full(n, length), np.full(n, width)
    cap = time_cap_s(q0, goal) if t_cap_s is None else t_cap_s
    return Layout(f"crossing {n}", q0, goal, *sizes, 10.0, cap, cpu_budget_s)


def swap(name, length_m, width_m, radius_m, range_m, cpu_budget_s, t_cap_s=None) -> Layout:
    """Agents on a circle facing its centre, each to the opposite point, heading kept."""
    length_m, width_m = np.asarray(length_m, float), np.asarray(width_m, float)
    n = len(length_m)
    ang = 2 * np.pi * np.arange(n) / n
    q0 = np.column_stack([radius_m * np.cos(ang), radius_m * np.sin(ang), ang + np.pi])
    goal = np.column_stack([-q0[:, 0], -q0[:, 1], q0[:, 2]])
    cap = time_cap_s(q0, goal) if t_cap_s is None else t_cap_s
    return Layout(name, q0, goal, length_m, width_m, range_m, cap, cpu_budget_s)


def mixed_fleet(n, trucks, radius_m, cpu_budget_s, t_cap_s=None) -> Layout:
    """An antipodal swap of cars (4.5 m x 1.8 m) and trucks (12 m x 2.5 m), the trucks spread
    evenly (places round(n k / trucks)); R_i = nu_i = 25 m."""
    is_truck = np.zeros(n, dtype=bool)
    is_truck[[round(n * k / trucks) for k in range(trucks)]] = True
    length = np.where(is_truck, 12.0, 4.5)
    width = np.where(is_truck, 2.5, 1.8)
    return swap(f"mixed {n}", length, width, radius_m, 25.0, cpu_budget_s, t_cap_s)


def layouts(mode: str) -> list[Layout]:
    if mode == "smoke":
        return [
            crossing(8, 10.0, t_cap_s=1.0),
            swap("swap 4", np.full(4, 3.0), np.full(4, 1.0), 6.0, 10.0, 10.0, t_cap_s=1.0),
            mixed_fleet(4, 1, 12.0, 10.0, t_cap_s=1.0),
        ]
    scale = 0.25 if mode == "quick" else 1.0
    return [
        crossing(100, 60.0 * scale),
        crossing(500, 180.0 * scale),
        crossing(1000, 240.0 * scale),
        swap("swap 20", np.full(20, 3.0), np.full(20, 1.0), 30.0, 10.0, 60.0 * scale),
        swap("swap 50", np.full(50, 3.0), np.full(50, 1.0), 30.0, 10.0, 120.0 * scale),
        mixed_fleet(20, 6, 40.0, 120.0 * scale),
    ]


# ----- shapely checks (independent of the controller's geometry) -----------------------------
def rectangles(q, length_m, width_m):
    """shapely polygons of the rectangles centred at q[:, :2], heading q[:, 2] (radians,
    counter-clockwise from +x); the vertex formula written out again, as tests/oracle.py does."""
    c, s = np.cos(q[:, 2]), np.sin(q[:, 2])
    hl, hw = length_m / 2, width_m / 2
    corners = [
        np.column_stack([q[:, 0] + a * hl * c - b * hw * s, q[:, 1] + a * hl * s + b * hw * c])
        for a, b in ((1, 1), (1, -1), (-1, -1), (-1, 1))
    ]
    return shapely.polygons(np.stack(corners, axis=1))


def close_pairs(polys, within_m: float):
    """Pairs (i < j) of polygons within ``within_m`` of each other (touching and overlapping
    included), found through an STRtree."""
    tree = shapely.STRtree(polys)
    i, j = tree.query(polys, predicate="dwithin", distance=within_m)
    keep = i < j
    return i[keep], j[keep]


class Check:
    """The shapely figures of one run: overlaps and the least gap, over every step."""

    def __init__(self, length_m, width_m):
        self.length_m, self.width_m = length_m, width_m
        self.overlap_steps = 0
        self.overlap_pairs = 0
        self.max_overlap_m2 = 0.0
        self.min_gap_m = np.inf  # only gaps below MU are looked at

    def rect_gap_below(self, q, mu_m: float) -> bool:
        """Record overlaps and gaps at poses q; is some pair of rectangles within mu_m?"""
        polys = rectangles(q, self.length_m, self.width_m)
        i, j = close_pairs(polys, mu_m)
        if not i.size:
            return False
        area = shapely.area(shapely.intersection(polys[i], polys[j]))
        over = area > OVERLAP_M2
        if over.any():
            self.overlap_steps += 1
            self.overlap_pairs += int(over.sum())
            self.max_overlap_m2 = max(self.max_overlap_m2, float(area.max()))
            self.min_gap_m = min(self.min_gap_m, 0.0)
        else:
            self.min_gap_m = min(self.min_gap_m, float(shapely.distance(polys[i], polys[j]).min()))
        return True


def circle_gap_below(xy, radius_m, mu_m: float) -> bool:
    """Is some pair of ORCA's circles within mu_m of each other?"""
    i, j = cKDTree(xy).query_pairs(2 * radius_m.max() + mu_m, output_type="ndarray").T
    gap = np.hypot(*(xy[i] - xy[j]).T) - radius_m[i] - radius_m[j]
    return bool(np.any(gap < mu_m))


class Run:
    """What one method did on one layout, step by step."""

    def __init__(self, layout: Layout, method: str, stalls: bool):
        self.layout, self.method, self.stalls = layout, method, stalls
        self.cpu_ms: list[float] = []
        self.interacting: list[bool] = []
        self.substeps: list[int] = []
        self.progress: list[float] = [0.0]  # at t = 0, DT, 2 DT, ...
        self.best: list[float] = [0.0]  # the best progress so far, at the same times
        self.d0 = np.hypot(*(layout.goal[:, :2] - layout.q0[:, :2]).T)
        self.check = Check(layout.length_m, layout.width_m)
        self.arrived_s: float | None = None
        self.arrived_n = 0
        self.stop = "time cap"

    def after_step(self, q) -> bool:
        """Record the poses after a step; True once every agent has arrived, or (if the run
        ``stalls``) when the best progress so far grew by less than STALL_GAIN over the last
        STALL_S."""
        d = np.hypot(*(self.layout.goal[:, :2] - q[:, :2]).T)
        self.progress.append(float(np.mean(1 - d / self.d0)))
        self.best.append(max(self.best[-1], self.progress[-1]))
        self.arrived_n = int(np.sum(d <= ARRIVED_M))
        if self.arrived_n == self.layout.n:
            self.arrived_s = len(self.cpu_ms) * DT
            self.stop = "arrived"
            return True
        window = round(STALL_S / DT)
        if (
            self.stalls
            and len(self.best) > window
            and self.best[-1] - self.best[-1 - window] < STALL_GAIN
        ):
            self.stop = "stalled"
            return True
        return False

    def progress_at(self, steps: int) -> float:
        return self.progress[min(steps, len(self.progress) - 1)]

    def figures(self) -> dict:
        ms = np.array(self.cpu_ms)
        inter = np.array(self.interacting, dtype=bool)
        sub = np.array(self.substeps, dtype=int)
        timed = ms[inter] if inter.any() else ms
        return {
            "n": self.layout.n,
            "steps": len(ms),
            "interacting_steps": int(inter.sum()),
            "interacting_share": float(inter.mean()) if len(ms) else 0.0,
            "median_ms_interacting": float(np.median(timed)) if len(ms) else math.nan,
            "median_ms_all": float(np.median(ms)) if len(ms) else math.nan,
            "substeps_median": float(np.median(sub[inter])) if inter.any() and sub.size else None,
            "substeps_max": int(sub.max()) if sub.size else None,
            "arrived": self.arrived_n,
            "arrived_s": self.arrived_s,
            "time_s": len(ms) * DT,
            "stop": self.stop,
            "overlap_steps": self.check.overlap_steps,
            "overlap_pairs": self.check.overlap_pairs,
            "max_overlap_m2": self.check.max_overlap_m2,
            "min_gap_m": None if math.isinf(self.check.min_gap_m) else self.check.min_gap_m,
        }


# ----- the two methods ------------------------------------------------------------------------
def warm_up() -> None:
    """The controller's own warm_up, and one step of two agents close together, so that
    numba's kernels are compiled (or loaded from its cache) before anything is timed (without
    the first, Algorithm 1's kernels were loaded in the first step that engaged, 46 ms)."""
    from rect_platoon.core.controller import FormationController
    from rect_platoon.core.controller import warm_up as controller_warm_up
    from rect_platoon.core.formations import Formation
    from rect_platoon.core.model import Agents, ControlParams, Obstacles

    controller_warm_up(ControlParams())
    f = Formation("points", 2, points=((10.0, 0.0, 0.0), (-10.0, 0.0, 0.0)))
    ctl = FormationController(ControlParams(), Agents(np.full(2, 3.0), np.full(2, 1.0)), f)
    ctl.step(0.0, np.array([[-1.8, 0.0, 0.0], [1.8, 0.0, np.pi]]), DT, Obstacles())


def make_controller(layout: Layout):
    """The controller of a layout: default ``ControlParams()``, the layout's sizes and ranges,
    the agents' limits, a standing formation of the goal poses."""
    from rect_platoon.core.controller import FormationController
    from rect_platoon.core.formations import Formation
    from rect_platoon.core.model import Agents, ControlParams

    agents = Agents(
        layout.length_m,
        layout.width_m,
        comm_range_m=layout.range_m,
        sensing_range_m=layout.range_m,
        max_speed_mps=MAX_SPEED_MPS,
        max_turn_rate_radps=MAX_TURN_RADPS,
    )
    formation = Formation("points", layout.n, points=tuple(map(tuple, layout.goal)))
    return FormationController(ControlParams(), agents, formation)


def run_controller(layout: Layout) -> Run:
    from rect_platoon.core.model import Obstacles

    ctl = make_controller(layout)
    params = ctl.params
    obstacles = Obstacles()
    run = Run(layout, "controller", stalls=False)
    q = layout.q0.copy()
    # sub-steps an outer step takes with nobody near: DT in pieces of at most max_substep_s
    free = math.ceil(DT / params.max_substep_s - 1e-9)
    for k in range(round(layout.t_cap_s / DT)):
        near = run.check.rect_gap_below(q, params.mu_m)
        t0 = time.process_time()
        q, _, substeps = ctl.step(k * DT, q, DT, obstacles)
        run.cpu_ms.append((time.process_time() - t0) * 1e3)
        run.substeps.append(substeps)
        run.interacting.append(near or substeps > free)
        if run.after_step(q):
            break
        if sum(run.cpu_ms) / 1e3 >= layout.cpu_budget_s:
            run.stop = "CPU budget"
            break
    run.check.rect_gap_below(q, params.mu_m)  # the last poses' overlaps
    return run


def orca_simulator(pyrvo, layout: Layout, q, radius_m):
    """An RVO2 simulator of the layout's agents at the poses q, circles of radius_m (n,)."""
    sim = pyrvo.RVOSimulator(
        DT, layout.range_m, ORCA_NEIGHBOURS, ORCA_HORIZON_S, ORCA_HORIZON_S,
        float(radius_m.max()), MAX_SPEED_MPS,
    )  # fmt: skip
    for a, p in enumerate(q):
        sim.add_agent((float(p[0]), float(p[1])))
        sim.set_agent_radius(a, float(radius_m[a]))
    return sim


def preferred_velocity(goal, xy):
    """ORCA's preferred velocity towards the goals: (g - p) / |g - p| min(2 m/s, |g - p| / DT)."""
    to_goal = goal - xy
    dist = np.hypot(*to_goal.T)
    speed = np.minimum(MAX_SPEED_MPS, dist / DT)
    return to_goal * (speed / np.maximum(dist, 1e-12))[:, None]


def run_orca(layout: Layout, radius: str):
    """ORCA with circles of the half-diagonal (radius "circ") or half the length ("half-L");
    None where pyrvo is not installed (it is not a test dependency; the smoke test goes
    without it)."""
    try:
        import pyrvo
    except ImportError:
        return None
    from rect_platoon.core.model import ControlParams

    mu_m = ControlParams().mu_m
    r = np.hypot(layout.length_m, layout.width_m) / 2 if radius == "circ" else layout.length_m / 2
    sim = orca_simulator(pyrvo, layout, layout.q0, r)
    # ORCA's agents keep no state but their velocities: a jam that has not moved in STALL_S is
    # taken as final (the controller's Algorithm 1 can end one after a long wait: never stalled)
    run = Run(layout, f"ORCA {radius}", stalls=True)
    q = layout.q0.copy()
    goal = layout.goal[:, :2]
    rng = np.random.default_rng(0)
    for _ in range(round(layout.t_cap_s / DT)):
        run.check.rect_gap_below(q, mu_m)
        near = circle_gap_below(q[:, :2], r, mu_m)
        pref = preferred_velocity(goal, q[:, :2])
        # as RVO2's Circle example does: "perturb a little to avoid deadlocks due to equilibria"
        angle = rng.uniform(0, 2 * np.pi, layout.n)
        pref += rng.uniform(0, PERTURB_M_S, layout.n)[:, None] * np.column_stack(
            [np.cos(angle), np.sin(angle)]
        )
        for a in range(layout.n):
            sim.set_agent_pref_velocity(a, (float(pref[a, 0]), float(pref[a, 1])))
        t0 = time.process_time()
        sim.do_step()
        run.cpu_ms.append((time.process_time() - t0) * 1e3)
        run.interacting.append(near)
        for a in range(layout.n):
            pos, vel = sim.get_agent_position(a), sim.get_agent_velocity(a)
            q[a, 0], q[a, 1] = pos.x, pos.y
            if math.hypot(vel.x, vel.y) >= STANDING_MPS:
                q[a, 2] = math.atan2(vel.y, vel.x)
        if run.after_step(q):
            break
    run.check.rect_gap_below(q, mu_m)
    return run


# ----- the table --------------------------------------------------------------------------------
def fmt(v, spec=".2f", none="-"):
    return none if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, spec)


def row(layout: Layout, run: Run, fig: dict, ref_ms: float | None, progress: float) -> str:
    sub = (
        f"{fmt(fig['substeps_median'], '.0f')} / {fmt(fig['substeps_max'], 'd')}"
        if run.method == "controller"
        else "-"
    )
    ratio = fig["median_ms_interacting"] / ref_ms if ref_ms else None
    arrived = f"{fig['arrived']}/{fig['n']}" + (
        f" in {fig['arrived_s']:.1f} s" if fig["arrived_s"] is not None else ""
    )
    overlaps = f"{fig['overlap_steps']} / {fig['overlap_pairs']}"
    if fig["overlap_pairs"]:
        overlaps += f" ({fig['max_overlap_m2']:.3g} m^2)"
    cells = [
        layout.name,
        run.method,
        str(fig["n"]),
        f"{fig['steps']} ({fig['time_s']:.1f} s, {fig['stop']})",
        f"{fig['interacting_steps']} ({100 * fig['interacting_share']:.0f}%)",
        f"**{fmt(fig['median_ms_interacting'], '.3f')}**"
        + ("" if fig["interacting_steps"] else " (all steps)"),
        fmt(fig["median_ms_all"], ".3f"),
        fmt(ratio),
        sub,
        arrived,
        f"{100 * progress:.1f}%",
        overlaps,
        fmt(fig["min_gap_m"], ".3f"),
    ]
    return "| " + " | ".join(cells) + " |"


HEADER = (
    "| layout | method | N | steps run (sim time, stop) | interacting steps | "
    "median CPU ms / interacting step | median CPU ms / step | / ORCA circ | "
    "sub-steps median / max | arrived (time) | progress at T | overlap steps / pairs | "
    "least gap m |\n|" + "---|" * 13
)


def set_turn_rate(radps: float) -> None:
    """The controller's agents' turn-rate limit (``--turn-rate``; ORCA has none)."""
    global MAX_TURN_RADPS
    MAX_TURN_RADPS = radps


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="a quarter of the CPU budgets")
    p.add_argument("--smoke", action="store_true", help="tiny layouts, a few steps: does it run?")
    p.add_argument("--json", default=None, help="write the figures here (full run: %s)" % RESULTS)
    p.add_argument(
        "--turn-rate",
        type=float,
        default=MAX_TURN_RADPS,
        help="the agents' turn-rate limit, rad/s (inf: none; default %(default)s)",
    )
    p.add_argument("--only", nargs="*", default=None, help="layouts whose names start so")
    a = p.parse_args()
    if not a.turn_rate > 0:
        p.error(f"--turn-rate: expected a positive number or inf, got {a.turn_rate}")
    set_turn_rate(a.turn_rate)
    mode = "smoke" if a.smoke else "quick" if a.quick else "full"
    json_path = a.json or (RESULTS if mode == "full" else None)
    wall0 = time.time()
    warm_up()
    lines, figures, have_orca = [], {}, True
    for layout in layouts(mode):
        if a.only and not any(layout.name.startswith(name) for name in a.only):
            continue
        ctl = run_controller(layout)
        runs = [ctl] + [run_orca(layout, radius) for radius in ("circ", "half-L")]
        have_orca = have_orca and runs[1] is not None
        runs = [r for r in runs if r is not None]
        figs = [r.figures() for r in runs]
        ref = figs[1]["median_ms_interacting"] if len(runs) > 1 else None
        steps = len(ctl.cpu_ms)
        for run, fig in zip(runs, figs):
            fig["progress_at_T"] = run.progress_at(steps)
            fig["T_s"] = steps * DT
            fig["t_cap_s"] = layout.t_cap_s
            fig["cpu_budget_s"] = layout.cpu_budget_s
            figures[f"{layout.name} / {run.method}"] = fig
            lines.append(row(layout, run, fig, ref, fig["progress_at_T"]))
        print(f"{layout.name}: done ({time.time() - wall0:.0f} s wall so far)", flush=True)

    print(f"\nCrowds ({mode} run; DT = {DT} s; controller turn-rate limit {MAX_TURN_RADPS} rad/s; "
          "CPU time per step call; progress at T, the controller's last step time)\n")  # fmt: skip
    print(HEADER)
    print("\n".join(lines))
    if not have_orca:
        print("\n(ORCA: pyrvo is not installed; pip install --no-deps pyrvo)")
    wall = time.time() - wall0
    print(f"\nwall time {wall:.0f} s")
    if json_path:
        figures["mode"], figures["wall_s"] = mode, wall
        Path(json_path).write_text(json.dumps(figures, indent=2) + "\n")
        print(f"figures written to {json_path}")


if __name__ == "__main__":
    main()
