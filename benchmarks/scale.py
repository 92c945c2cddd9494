"""Scale benchmark: the controller against ORCA, the SUMO bridge against SUMO's own I/O floor.

    python benchmarks/scale.py [--quick] [--smoke]

(``--smoke``: tiny N and one repeat, to check that the script runs; tests/test_benchmarks.py.)

One run prints every figure and ratio of the scale issue:

* the controller step alone (``FormationController.step`` over one 0.1 s step) for N = 15,
  100, 1000, 5000 agents (3 m x 1 m) on a fixed random layout, a jittered grid with about ten
  neighbours per agent within the 10 m communication range, every agent tracking a
  translating formation (1 m/s, speed limit 2 m/s), with the compiled kernels and with the
  numpy reference;
* ORCA (`pyrvo`, RVO2's C++ through pybind11; ``pip install --no-deps pyrvo``) ``do_step``
  for the same N and positions: neighbour distance 10 m, 10 neighbours, time horizons 2 s,
  radius the agents' half-diagonal, preferred velocities the same 1 m/s;
* in SUMO (libsumo), N = 100 and 1000 off-road vehicles: the floor (simulationStep plus
  getPosition, getAngle and moveToXY for every vehicle, nothing else) and the full bridge step
  (``Platoon.step`` + simulationStep, no recording), plus what recording costs on top;
* reading the poses with calls against subscriptions, with libsumo and with traci (N = 100);
* peak memory (resident set, the whole process) of a controller at N = 5000, in a fresh
  process.

Times are medians over repeats of each call's CPU time (see :func:`median_ms`).
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
OPEN = ROOT / "sumo_nets" / "open_area" / "open_area.net.xml"
DENSITY = 10 / (np.pi * 10.0**2)  # agents per m^2: ten within 10 m
DT = 0.1


def layout(n: int, seed: int = 0):
    """Centres (n, 2) and headings (n,) on a jittered grid at DENSITY; no two agents within
    about 1.3 m of each other."""
    rng = np.random.default_rng(seed)
    g = 1 / np.sqrt(DENSITY)
    k = int(np.ceil(np.sqrt(n)))
    cells = np.array([(a, b) for a in range(k) for b in range(k)][:n], dtype=float)
    xy = (cells + 0.5) * g + rng.uniform(-0.1, 0.1, (n, 2)) * g
    return xy, rng.uniform(-0.3, 0.3, n)


def median_ms(fn, repeats: int, warmup: int = 2) -> float:
    """Median CPU time of one call, ms. CPU time (this process's, SUMO's included: libsumo
    runs in it) rather than wall time, because this machine is shared: other processes
    stretch the wall clock but not the work a call does."""
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(repeats):
        t = time.process_time()
        fn()
        times.append(time.process_time() - t)
    return statistics.median(times) * 1e3


def controller_case(n: int, kernel: str = "auto"):
    from rect_platoon.core.controller import FormationController
    from rect_platoon.core.formations import Formation
    from rect_platoon.core.model import Agents, ControlParams, Obstacles

    xy, head = layout(n)
    rng = np.random.default_rng(1)
    q = np.column_stack([xy + rng.uniform(-0.3, 0.3, (n, 2)), head + rng.uniform(-0.2, 0.2, n)])
    agents = Agents(np.full(n, 3.0), np.full(n, 1.0), max_speed_mps=2.0, max_turn_rate_radps=1.0)
    points = tuple(map(tuple, np.column_stack([xy, head])))
    formation = Formation("points", n, speed_mps=1.0, points=points)
    ctl = FormationController(ControlParams(max_substep_s=DT, kernel=kernel), agents, formation)
    state = {"q": q, "t": 0.0, "substeps": 0, "steps": 0}
    obstacles = Obstacles()

    def step():
        state["q"], _, ns = ctl.step(state["t"], state["q"], DT, obstacles)
        state["t"] += DT
        state["substeps"] += ns
        state["steps"] += 1

    return step, state


def orca_case(n: int):
    """ORCA's do_step for the layout, or None where pyrvo is not installed (it is not a test
    dependency: ``pip install --no-deps pyrvo``; the smoke test goes without it)."""
    try:
        import pyrvo
    except ImportError:
        return None

    xy, _ = layout(n)
    sim = pyrvo.RVOSimulator(DT, 10.0, 10, 2.0, 2.0, float(np.hypot(3.0, 1.0) / 2), 2.0)
    for p in xy:
        sim.add_agent((float(p[0]), float(p[1])))
    for a in range(n):
        sim.set_agent_pref_velocity(a, (1.0, 0.0))
    return sim.do_step


def sumo_cases(n: int, api: str = "libsumo", read: str = "auto"):
    """(floor, bridge, bridge with recording, close) step functions over one simulation; the
    bridge's Platoon is ``bridge.platoon``."""
    import importlib
    import tempfile

    from rect_platoon.core.formations import Formation
    from rect_platoon.core.model import ControlParams
    from rect_platoon.recording import Recorder
    from rect_platoon.sumo_bridge import Platoon, centre_to_front, write_poses
    from rect_platoon.sumo_bridge.conventions import MATCH_THRESHOLD_M

    mod = importlib.import_module(api)
    args = ["sumo", "-n", str(OPEN), "--step-length", str(DT), "--no-step-log", "--no-warnings"]
    label = f"bench{n}{read}"
    mod.start(args, **({"label": label} if api == "traci" else {}))
    conn = mod.getConnection(label) if api == "traci" else mod
    conn.route.add("r", ["WE"])
    conn.vehicletype.copy("DEFAULT_VEHTYPE", "agent")
    conn.vehicletype.setLength("agent", 3.0)
    conn.vehicletype.setWidth("agent", 1.0)
    xy, head = layout(n)
    q0 = np.column_stack([xy - 200.0, head])  # off-road, north of the lane
    ids = [f"a{k}" for k in range(n)]
    placed = 0
    while placed < n:  # the lane holds about 100 at a time: depart in batches, then move off
        batch = ids[placed : placed + 100]
        for k, vid in enumerate(batch):
            conn.vehicle.add(vid, "r", typeID="agent", departPos=str(590 - 5.5 * k))
        conn.simulationStep()
        placed += len(batch)
        # one length per placed vehicle (write_poses is vectorised: no silent zip truncation)
        write_poses(conn, ids[:placed], q0[:placed], np.full(placed, 3.0))
    conn.simulationStep()
    for vid in ids:
        conn.vehicle.setSpeedMode(vid, 0)
        conn.vehicle.setLaneChangeMode(vid, 0)
    front = np.array([centre_to_front(x, y, h, 3.0) for x, y, h in q0]).tolist()

    # each case moves every vehicle, then steps (an off-road vehicle not moved in a step
    # drops out of the network)
    shift = [0.0]

    def floor():
        # the vehicles move as the bridge's do (1 m/s along +x): SUMO's moveToXY costs more
        # for a vehicle that moves than for one put back where it is
        shift[0] += 1.0 * DT
        for vid, (fx, fy, ang) in zip(ids, front):
            conn.vehicle.getPosition(vid)
            conn.vehicle.getAngle(vid)
            # positional arguments (libsumo's keyword arguments cost about 1 us a call more),
            # the bridge's lane search radius
            conn.vehicle.moveToXY(vid, "", -1, fx + shift[0], fy, ang, 2, MATCH_THRESHOLD_M)
        conn.simulationStep()

    points = tuple(map(tuple, q0))
    formation = Formation("points", n, speed_mps=1.0, points=points)
    params = ControlParams(max_substep_s=DT)  # as in the controller case: one sub-step
    platoon = Platoon(conn, formation, params, vehicles=ids, read=read)

    def bridge():
        platoon.step()
        conn.simulationStep()

    bridge.platoon = platoon

    tmp = tempfile.TemporaryDirectory()
    recorder = Recorder(tmp.name)

    def recorded():
        platoon.recorder = recorder
        platoon.step()
        conn.simulationStep()
        platoon.recorder = None

    def close():
        recorder.close()
        tmp.cleanup()
        platoon.close()
        conn.close()

    floor()
    assert len(conn.vehicle.getIDList()) == n
    return floor, bridge, recorded, close


def peak_memory_mb(n: int) -> float:
    """Peak resident memory of a fresh process that runs the controller at N for 20 steps."""
    code = (
        "import sys, resource; sys.path.insert(0, %r); import scale; "
        "step, _ = scale.controller_case(%d); [step() for _ in range(20)]; "
        "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)"
    ) % (str(Path(__file__).parent), n)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return int(out.stdout.strip().splitlines()[-1]) / 1024  # ru_maxrss is in kB on Linux


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="fewer repeats")
    p.add_argument("--smoke", action="store_true", help="tiny N, one repeat: does it run?")
    p.add_argument("--json", default=None, help="also write the figures to this file")
    a = p.parse_args()
    rep = 1 if a.smoke else 5 if a.quick else 20
    ns, sumo_ns, mem_n = (
        ((15, 40), (20,), 200) if a.smoke else ((15, 100, 1000, 5000), (100, 1000), 5000)
    )
    fig: dict = {}
    print("controller step (one 0.1 s step) vs ORCA do_step, median CPU ms")
    print(f"{'N':>6} {'ours':>9} {'numpy':>9} {'ORCA':>9} {'ours/ORCA':>10} {'sub-steps':>10}")
    for n in ns:
        reps = rep if n < 5000 else max(3, rep // 2)
        ours_fn, state = controller_case(n)
        ours = median_ms(ours_fn, reps)
        numpy_fn, _ = controller_case(n, kernel="numpy")
        ref = median_ms(numpy_fn, max(1, min(3, reps), reps // 2))
        orca_fn = orca_case(n)
        orca = median_ms(orca_fn, reps) if orca_fn is not None else float("nan")
        sub = state["substeps"] / state["steps"]
        fig[f"controller_ms_{n}"], fig[f"numpy_ms_{n}"], fig[f"orca_ms_{n}"] = ours, ref, orca
        print(f"{n:>6} {ours:>9.3f} {ref:>9.3f} {orca:>9.3f} {ours / orca:>10.2f} {sub:>10.2f}")
    if orca_fn is None:
        print("(ORCA: pyrvo is not installed; pip install --no-deps pyrvo)")
    n1, n2 = ns[-2:]
    growth = fig[f"controller_ms_{n2}"] / fig[f"controller_ms_{n1}"]
    print(f"controller growth N = {n1} -> {n2}: {growth:.2f}x ({n2 / n1:g}x the agents)")
    fig[f"growth_{n1}_{n2}"] = growth

    print("\nSUMO, off-road vehicles, median CPU ms per step (bridge: Platoon.step, no recording)")
    print(f"{'api':>8} {'read':>13} {'N':>6} {'floor':>9} {'bridge':>9} {'bridge/floor':>13}"
          f" {'+ recording':>12}")  # fmt: skip
    cases = [("libsumo", read, n) for n in sumo_ns for read in ("calls", "subscriptions")]
    cases += [("traci", "calls", sumo_ns[0]), ("traci", "subscriptions", sumo_ns[0])]
    for api, read, n in cases:
        floor, bridge, recorded, close = sumo_cases(n, api, read)
        r_ = rep if api == "libsumo" or a.smoke else max(3, rep // 4)
        try:
            f = median_ms(floor, r_)
            b = median_ms(bridge, r_)
            r = median_ms(recorded, max(min(3, r_), r_ // 2))
        finally:
            close()
        key = f"{api}_{read}_{n}"
        fig[f"floor_ms_{key}"], fig[f"bridge_ms_{key}"], fig[f"recorded_ms_{key}"] = f, b, r
        print(f"{api:>8} {read:>13} {n:>6} {f:>9.3f} {b:>9.3f} {b / f:>13.2f} {r:>12.3f}")
    auto = "calls"  # what read="auto" picks with libsumo
    m = sumo_ns[-1]
    fig[f"bridge_ms_{m}"] = fig[f"bridge_ms_libsumo_{auto}_{m}"]
    fig[f"floor_ms_{m}"] = fig[f"floor_ms_libsumo_{auto}_{m}"]

    recorded = fig[f"recorded_ms_libsumo_{auto}_{m}"]
    mem = peak_memory_mb(mem_n)
    fig[f"peak_memory_mb_{mem_n}"] = mem
    print(f"\npeak memory, controller at N = {mem_n} (whole process): {mem:.0f} MB")
    print(
        f"\nratios: controller/ORCA at {n1} = "
        f"{fig[f'controller_ms_{n1}'] / fig[f'orca_ms_{n1}']:.2f} (goal <= 2); "
        f"bridge/floor at {m} = {fig[f'bridge_ms_{m}'] / fig[f'floor_ms_{m}']:.2f} (goal <= 2); "
        f"recorded/floor at {m} = {recorded / fig[f'floor_ms_{m}']:.2f}; "
        f"growth {n1} -> {n2} = {growth:.2f} (goal <= 6); memory {mem:.0f} MB (goal < 1024)"
    )
    if a.json:
        Path(a.json).write_text(json.dumps(fig, indent=2) + "\n")


if __name__ == "__main__":
    main()
