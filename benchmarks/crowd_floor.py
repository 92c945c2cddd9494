"""Crowd floor: the least a gap-guarded step can cost in a jam, against ORCA (issue 13).

    python benchmarks/crowd_floor.py [--n 1000] [--before 450] [--steps 10] [--smoke]

benchmarks/crowds.py's dense crossing of N agents (3 m x 1 m, 2 m/s, 1 rad/s, 0.1 s steps,
default ``ControlParams()``) is run ``--before`` steps into its crossing, then ``--steps``
more are measured:

* **done**: the controller's CPU ms a step, its rounds (the most sub-steps any agent took)
  and its agent-rounds (an agent moved in a round: the clusters sub-step in lock step, each
  at the least sub-step a member asks for). The agent-rounds and the next item are counted
  on a twin of the controller in the same state that takes the clusters' Python loop (the
  compiled one, kernels.cluster_rounds, is not instrumented): the same trajectory bit for
  bit, checked;
* **needed**: the agent-rounds the guard asks for at the least on these trajectories, with
  every agent on its own clock: for each agent and round, the distance its points moved over
  the bound it had (s / b), summed. A guard that lets an agent's points move at most its
  bound per sub-step cannot take fewer sub-steps along the same motion;
* **near pairs**: each agent's neighbours closer than mu_m (the pairs whose exact gap every
  one of its sub-steps needs), and the compiled rectangle gap's CPU cost per pair
  (``kernels.agent_pairs_distance`` over those pairs, repeated);
* **floor**: needed agent-rounds x (near pairs per agent / 2) x the cost per pair: the gaps
  alone, before the law, the guard and the move of any sub-step are counted;
* **ORCA** (pyrvo, circumscribed circles, as in benchmarks/crowds.py) on the same poses and
  goals: the median CPU ms of ``do_step`` over the same number of steps (skipped where pyrvo
  is not installed).

``--smoke``: N = 40, 20 + 3 steps (its clusters sub-step: the count's check runs), to check
that it runs (tests/test_benchmarks.py).
"""

from __future__ import annotations

import argparse
import copy
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
import crowds  # noqa: E402  (the layouts, units and ORCA set-up of the crowds benchmark)


class GuardCount:
    """Wraps a controller's sub-step move: counts the agent-rounds done and sums s / b."""

    def __init__(self, ctl):
        self.done = 0
        self.needed = 0.0
        self.rounds = 0
        self._move = ctl._move
        ctl._move = self

    def __call__(self, t, q, h, cmd, ref_rate, rows, bound, twist):
        s = self._move(t, q, h, cmd, ref_rate, rows, bound, twist)
        moved = rows & (s > 0)
        self.rounds += 1
        self.done += int(rows.sum())
        self.needed += float(np.sum(s[moved] / bound[moved]))
        return s


def orca_ms(layout, q, steps: int) -> float | None:
    """Median CPU ms of ORCA's do_step from the poses q towards the layout's goals."""
    try:
        import pyrvo
    except ImportError:
        return None
    sim = crowds.orca_simulator(pyrvo, layout, q, np.hypot(layout.length_m, layout.width_m) / 2)
    goal = layout.goal[:, :2]
    ms = []
    for _ in range(steps):
        xy = np.array([(p.x, p.y) for p in map(sim.get_agent_position, range(layout.n))])
        pref = crowds.preferred_velocity(goal, xy)
        for a in range(layout.n):
            sim.set_agent_pref_velocity(a, (float(pref[a, 0]), float(pref[a, 1])))
        t0 = time.process_time()
        sim.do_step()
        ms.append((time.process_time() - t0) * 1e3)
    return float(np.median(ms))


def gap_ns_per_pair(ctl, q, mu_m: float) -> tuple[float, float]:
    """(near pairs per agent, CPU ns per pair of the compiled gap over those pairs)."""
    from rect_platoon.core import kernels

    ag = ctl.agents
    i, j, _, _ = ctl.agent_pairs(q)
    d = kernels.agent_pairs_distance(q, ag.length_m, ag.width_m, i, j).dist
    near = d < mu_m
    i, j = i[near], j[near]
    if not len(i):
        return 0.0, float("nan")
    reps = max(1, 200_000 // len(i))
    t0 = time.process_time()
    for _ in range(reps):
        kernels.agent_pairs_distance(q, ag.length_m, ag.width_m, i, j)
    ns = (time.process_time() - t0) / reps / len(i) * 1e9
    return 2 * len(i) / ag.n, ns


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, default=1000, help="agents (even; default 1000)")
    p.add_argument("--before", type=int, default=450, help="steps run first (default 450)")
    p.add_argument("--steps", type=int, default=10, help="steps measured (default 10)")
    p.add_argument("--smoke", action="store_true", help="N = 40, 20 + 3 steps: does it run?")
    a = p.parse_args()
    n, before, steps = (40, 20, 3) if a.smoke else (a.n, a.before, a.steps)
    if n < 2 or n % 2 or before < 0 or steps < 1:
        p.error("expected an even --n of at least 2, --before >= 0 and --steps >= 1")

    from rect_platoon.core.model import ControlParams, Obstacles

    crowds.warm_up()
    layout = crowds.crossing(n, cpu_budget_s=np.inf)
    ctl = crowds.make_controller(layout)
    q, none = layout.q0.copy(), Obstacles()
    t0 = time.time()
    for k in range(before):
        q = ctl.step(k * crowds.DT, q, crowds.DT, none)[0]
        if k % 50 == 49:
            print(f"  {k + 1} of {before} steps run first ({time.time() - t0:.0f} s)", flush=True)
    # the counts come from a twin in the same state that takes the Python loop of the clusters'
    # sub-steps (the compiled one does not call _move; the same trajectory bit for bit)
    twin = copy.deepcopy(ctl)
    twin._compiled_rounds = lambda *args: False
    count = GuardCount(twin)
    cpu, rounds, twin_rounds, q_twin = 0.0, 0, 0, q.copy()
    for k in range(before, before + steps):
        t = time.process_time()
        q, _, sub = ctl.step(k * crowds.DT, q, crowds.DT, none)
        cpu += time.process_time() - t
        rounds += sub
        q_twin, _, sub = twin.step(k * crowds.DT, q_twin, crowds.DT, none)
        twin_rounds += sub
    if not np.array_equal(q, q_twin) or count.rounds != twin_rounds:
        print("crowd_floor: the counted twin left the measured run, or moved in rounds it did not"
              f" count ({count.rounds} of {twin_rounds})", file=sys.stderr)  # fmt: skip
        return 1
    per_agent, ns = gap_ns_per_pair(ctl, q, ControlParams().mu_m)
    orca = orca_ms(layout, q, steps)
    done, needed = count.done / steps, count.needed / steps
    floor_ms = needed * per_agent / 2 * ns * 1e-6 if per_agent else 0.0
    ms = cpu / steps * 1e3
    print(f"\ncrossing {n}, steps {before}-{before + steps} (t = {before * crowds.DT:.1f} s)")
    print(f"  controller: {ms:.2f} ms a step (CPU), {rounds / steps:.1f} rounds")
    print(f"  agent-rounds a step: done {done:.0f}, needed by the guard at the least {needed:.0f}")
    cost = f"{ns:.0f} ns a pair" if per_agent else "- (no near pairs)"
    print(f"  near pairs (gap < mu_m) per agent {per_agent:.2f}; gap kernel {cost}")
    print(f"  floor (the gaps alone of the needed agent-rounds): {floor_ms:.3f} ms a step")
    if orca is None:
        print("  ORCA: pyrvo is not installed (pip install --no-deps pyrvo)")
    else:
        print(f"  ORCA circ do_step on the same poses: {orca:.3f} ms")
        print(f"  ratios to ORCA: controller {ms / orca:.1f}, floor {floor_ms / orca:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
