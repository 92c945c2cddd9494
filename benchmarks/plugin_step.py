"""The plug-in step in a busy network: ``Platoon.step`` against SUMO's own ``simulationStep``.

SUMO's shipped ``tools/game/fokr_bs_demo.sumocfg`` (Braunschweig: signals, cars, bicycles,
pedestrians, step 0.05 s) runs unchanged with libsumo; its traffic builds up for
``--warmup-s`` simulated seconds; then four ``veh_car`` cars are added in a column on lane 3 of
edge 7.40 and a road-following column formation (``path_formation_for``, 6 m/s, spacing
10 m, the route the longest car route from 7.40, as tests/test_plugin.py builds it) controls
them, sensing range 30 m, as a user's loop does: ``simulationStep(); platoon.step()``.

Printed, over the same ``--steps`` steps once all four are controlled:

* median and p95 CPU ms (``time.process_time``; libsumo runs in this process, so the two
  calls are timed separately) of ``simulationStep`` and of ``Platoon.step``;
* the other vehicles and persons in the network, and those gathered as obstacles (within
  some car's sensing range);
* TraCI calls per ``Platoon.step``, counted over further steps by wrapping every function of
  libsumo's domain classes (vehicle, person, lane, ...) with a counter;
* the first ``Platoon.step`` after a fresh import, in a subprocess: the import, the
  construction and the first step, wall and CPU ms each, with numba's cache as it is (warm
  after any earlier run) and with an empty cache (``NUMBA_CACHE_DIR`` a new folder), and
  the functions that dominate the first step (cProfile, cumulative time).

``--smoke`` runs a few seconds (tests/test_benchmarks.py).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

N_CARS = 4
START_EDGE = "7.40"
LANE = 3


def config_file() -> Path:
    import sumo  # the eclipse-sumo wheel, as rect_platoon.sumo_bridge.api finds SUMO

    cfg = Path(sumo.SUMO_HOME) / "tools" / "game" / "fokr_bs_demo.sumocfg"
    if not cfg.is_file():
        sys.exit(f"plugin_step: {cfg}: not found (pip install eclipse-sumo)")
    return cfg


def start_busy(conn, warmup_s: float, binary: str):
    """Start the demo unchanged, let its traffic build up, add the four cars and step until
    they have departed; returns the route's edges."""
    from rect_platoon.sumo_bridge import longest_route

    conn.start([binary, "-c", str(config_file()), "--no-step-log", "--no-warnings"])
    dt = conn.simulation.getDeltaT()
    for _ in range(round(warmup_s / dt)):
        conn.simulationStep()
    edges = longest_route(conn, START_EDGE, "veh_car")
    conn.route.add("platoon", edges)
    for k in range(N_CARS):
        conn.vehicle.add(
            f"platoon.{k}", "platoon", typeID="veh_car", depart="now", departLane=str(LANE),
            departPos=str(60 - 10 * k),
        )  # fmt: skip
    for _ in range(round(60.0 / dt)):
        conn.simulationStep()
        if all(f"platoon.{k}" in conn.vehicle.getIDList() for k in range(N_CARS)):
            return edges
    raise SystemExit("plugin_step: the four cars did not depart within 60 s")


def make_platoon(conn, edges):
    from rect_platoon.core.formations import Formation
    from rect_platoon.sumo_bridge import Platoon, front_to_centre, path_formation_for

    fx, fy = conn.vehicle.getPosition("platoon.0")
    x, y, _ = front_to_centre(
        fx, fy, conn.vehicle.getAngle("platoon.0"), conn.vehicle.getLength("platoon.0")
    )
    form = path_formation_for(
        conn, Formation("column", N_CARS, spacing_m=10.0), edges, 6.0, lane_index=LANE,
        leader_xy=(float(x), float(y)),
    )  # fmt: skip
    return Platoon(
        conn, form, prefix="platoon.", comm_range_m=25.0, sensing_range_m=30.0,
        polygon_obstacles=True,
    )  # fmt: skip


class CallCounter:
    """Counts calls of every function of libsumo's domain classes while it is on."""

    DOMAINS = (
        "vehicle", "person", "lane", "edge", "simulation", "polygon", "route", "junction",
        "trafficlight", "vehicletype", "poi",
    )  # fmt: skip

    def __init__(self, conn):
        self.counts: dict[str, int] = {}
        self._saved = []
        self._depth = [0]
        for dom in self.DOMAINS:
            cls = getattr(conn, dom)
            for name in dir(cls):
                if name.startswith("_") or not callable(getattr(cls, name)):
                    continue
                self._saved.append((cls, name, cls.__dict__.get(name)))
                setattr(cls, name, staticmethod(self._wrap(f"{dom}.{name}", getattr(cls, name))))

    def _wrap(self, key, fn):
        counts = self.counts

        depth = self._depth

        def counted(*a, **kw):
            if depth[0] == 0:  # a call made by another of libsumo's functions is not one more
                counts[key] = counts.get(key, 0) + 1
            depth[0] += 1
            try:
                return fn(*a, **kw)
            finally:
                depth[0] -= 1

        return counted

    def restore(self):
        for cls, name, orig in self._saved:
            if orig is None:
                delattr(cls, name)
            else:
                setattr(cls, name, orig)


def measure(warmup_s: float, steps: int, count_steps: int, profile: bool = False) -> dict:
    import libsumo as conn

    from rect_platoon.sumo_bridge import sumo_binary

    edges = start_busy(conn, warmup_s, sumo_binary())
    platoon = make_platoon(conn, edges)
    gathered = []
    gather = platoon.surroundings.gather

    def noting(*a, **kw):
        obs = gather(*a, **kw)
        gathered.append((sum(s != "polygon" for s in obs.rect_sources), len(obs.circles)))
        return obs

    platoon.surroundings.gather = noting
    sim_ms, step_ms, in_net = [], [], []
    try:
        platoon.step()  # the first step (its cost is measured in a fresh process, below)
        for _ in range(steps):
            t0 = time.process_time()
            conn.simulationStep()
            t1 = time.process_time()
            platoon.step()
            t2 = time.process_time()
            sim_ms.append(1e3 * (t1 - t0))
            step_ms.append(1e3 * (t2 - t1))
            in_net.append(
                (conn.vehicle.getIDCount() - len(platoon.ids), len(conn.person.getIDList()))
            )
        prof_text = None
        if profile:  # further steps, profiled (cProfile's overhead kept out of the figures)
            import cProfile
            import io
            import pstats

            prof = cProfile.Profile()
            for _ in range(count_steps):
                conn.simulationStep()
                prof.enable()
                platoon.step()
                prof.disable()
            text = io.StringIO()
            pstats.Stats(prof, stream=text).sort_stats("tottime").print_stats(25)
            prof_text = text.getvalue()
        counter = CallCounter(conn)
        try:
            for _ in range(count_steps):
                conn.simulationStep()
                platoon.step()
        finally:
            counter.restore()
        per_step = sum(counter.counts.values()) / max(count_steps, 1)
        top = sorted(counter.counts.items(), key=lambda kv: -kv[1])[:8]
        controlled = len(platoon.ids)
    finally:
        platoon.close()
        conn.close()
    g = np.asarray(gathered[1:], dtype=float).reshape(-1, 2)
    n = np.asarray(in_net, dtype=float).reshape(-1, 2)
    return {
        "steps": steps,
        "controlled": controlled,
        "sim_ms": (float(np.median(sim_ms)), float(np.percentile(sim_ms, 95))),
        "step_ms": (float(np.median(step_ms)), float(np.percentile(step_ms, 95))),
        "vehicles_in_network": float(n[:, 0].mean()),
        "persons_in_network": float(n[:, 1].mean()),
        "vehicles_gathered": float(g[:steps, 0].mean()),
        "persons_gathered": float(g[:steps, 1].mean()),
        "calls_per_step": per_step,
        "top_calls": [(k, v / max(count_steps, 1)) for k, v in top],
        "profile": prof_text,
    }


FIRST_STEP = r"""
import cProfile, io, json, pstats, sys, time
sys.path.insert(0, {here!r})
import libsumo as conn
import plugin_step as b
from sumo import SUMO_HOME
out = {{}}
# the import first: start_busy imports the bridge too (for longest_route)
w, c = time.perf_counter(), time.process_time()
import rect_platoon.sumo_bridge
out["import"] = (1e3 * (time.perf_counter() - w), 1e3 * (time.process_time() - c))
edges = b.start_busy(conn, {warmup_s!r}, SUMO_HOME + "/bin/sumo")
w, c = time.perf_counter(), time.process_time()
platoon = b.make_platoon(conn, edges)
out["construct"] = (1e3 * (time.perf_counter() - w), 1e3 * (time.process_time() - c))
prof = cProfile.Profile() if {profile!r} else None
w, c = time.perf_counter(), time.process_time()
if prof: prof.enable()
platoon.step()
if prof: prof.disable()
out["first_step"] = (1e3 * (time.perf_counter() - w), 1e3 * (time.process_time() - c))
w, c = time.perf_counter(), time.process_time()
conn.simulationStep()
platoon.step()
out["second_step"] = (1e3 * (time.perf_counter() - w), 1e3 * (time.process_time() - c))
if prof:
    s = io.StringIO()
    pstats.Stats(prof, stream=s).sort_stats("cumulative").print_stats(18)
    out["profile"] = s.getvalue()
platoon.close()
conn.close()
print("RESULT " + json.dumps(out))
"""


def first_step(warmup_s: float, cold_cache: bool, profile: bool) -> dict:
    env = dict(os.environ)
    with tempfile.TemporaryDirectory() as cache:
        if cold_cache:
            env["NUMBA_CACHE_DIR"] = cache
        code = FIRST_STEP.format(
            here=str(Path(__file__).resolve().parent), warmup_s=warmup_s, profile=profile
        )
        # run from an empty folder: with -c the current folder comes first on sys.path
        r = subprocess.run(
            [sys.executable, "-c", code],
            capture_output=True,
            text=True,
            env=env,
            timeout=900,
            cwd=cache,
        )
    if r.returncode != 0:
        raise SystemExit(f"plugin_step: the first-step subprocess failed:\n{r.stderr[-2000:]}")
    line = next(x for x in r.stdout.splitlines() if x.startswith("RESULT "))
    return json.loads(line.removeprefix("RESULT "))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--smoke", action="store_true", help="a few seconds: tiny warm-up and run")
    ap.add_argument("--warmup-s", type=float, default=900.0, help="simulated s before the cars")
    ap.add_argument("--steps", type=int, default=1200, help="steps measured")
    ap.add_argument("--profile", action="store_true", help="print the first step's profile")
    a = ap.parse_args(argv)
    warmup_s, steps, count_steps = a.warmup_s, a.steps, 50
    if a.smoke:
        warmup_s, steps, count_steps = 20.0, 40, 5
    m = measure(warmup_s, steps, count_steps, a.profile)
    sim, stp = m["sim_ms"], m["step_ms"]
    print(
        f"fokr_bs_demo, libsumo, warm-up {warmup_s:g} s, {m['controlled']} cars controlled, "
        f"{m['steps']} steps (0.05 s) measured"
    )
    print(
        f"other vehicles in the network {m['vehicles_in_network']:.1f}, persons "
        f"{m['persons_in_network']:.1f}; gathered per step (within sensing range): vehicles "
        f"{m['vehicles_gathered']:.1f}, persons {m['persons_gathered']:.1f}"
    )
    print("| CPU ms | median | p95 |\n|---|---|---|")
    print(f"| simulationStep | {sim[0]:.3f} | {sim[1]:.3f} |")
    print(f"| Platoon.step | {stp[0]:.3f} | {stp[1]:.3f} |")
    print(f"Platoon.step / simulationStep (medians): {stp[0] / sim[0]:.2f}")
    print(f"TraCI calls per Platoon.step: {m['calls_per_step']:.1f}; most called:")
    print("  " + ", ".join(f"{k} {v:.1f}" for k, v in m["top_calls"]))
    if m["profile"]:
        print(m["profile"])
    fs_warmup = 20.0 if a.smoke else 120.0
    for cold in (False, True):
        f = first_step(fs_warmup, cold, a.profile)
        label = "empty numba cache" if cold else "numba cache as it is"
        print(f"fresh process ({label}), wall / CPU ms:")
        for key in ("import", "construct", "first_step", "second_step"):
            w, c = f[key]
            print(f"  {key.replace('_', ' ')}: {w:.1f} / {c:.1f}")
        if "profile" in f:
            print(f["profile"])
    return 0


if __name__ == "__main__":
    sys.exit(main())
