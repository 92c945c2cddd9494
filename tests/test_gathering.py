"""The obstacles a Platoon gathers (vehicles prefiltered by position, persons through a context
subscription on a POI that follows the platoon) are those the per-object getters give (the
way they were gathered before): same IDs, poses, sizes,
velocities and sources, step after step, in SUMO's busy fokr_bs_demo with its own traffic and
pedestrians, with vehicles off every lane (moved with keepRoute=2, or left unmoved), with
libsumo and traci. And the Platoon's construction loaded every compiled kernel its steps use."""

from __future__ import annotations

import importlib
import math
from pathlib import Path

import numpy as np
import pytest
import sumo

from rect_platoon.core import kernels
from rect_platoon.core.formations import Formation
from rect_platoon.core.model import Obstacles
from rect_platoon.sumo_bridge import (
    INVALID_M,
    Platoon,
    Surroundings,
    front_to_centre,
    path_formation_for,
    sumo_binary,
)

CFG = Path(sumo.SUMO_HOME) / "tools" / "game" / "fokr_bs_demo.sumocfg"
# every compiled kernel (numba's dispatchers): a plug-in's construction loads each one its
# steps use, in the argument layouts they use
KERNELS = (
    tuple(n for n, f in vars(kernels).items() if type(f).__name__ == "CPUDispatcher")
    if kernels.HAVE_NUMBA
    else ()
)
FIXED_REACH = np.array([10.0, 25.0, 5.0, 120.0])  # the last car senses furthest


def reference(conn, others):
    """The obstacles as the getters give them, one object at a time (the earlier code):
    {(source, id): (row, velocity, bounding radius)}."""
    out = {}
    for vid in others:
        fx, fy = conn.vehicle.getPosition(vid)
        if fx == INVALID_M:
            continue
        L, W = conn.vehicle.getLength(vid), conn.vehicle.getWidth(vid)
        x, y, h = front_to_centre(fx, fy, conn.vehicle.getAngle(vid), L)
        parked = conn.vehicle.isStoppedParking(vid)
        v = 0.0 if parked else conn.vehicle.getSpeed(vid)
        row, vel = (x, y, h, L, W), (v * math.cos(h), v * math.sin(h))
        out[("parked" if parked else "vehicle", vid)] = (row, vel, math.hypot(L, W) / 2)
    for pid in conn.person.getIDList():
        if conn.person.getVehicle(pid):
            continue
        L, W = conn.person.getLength(pid), conn.person.getWidth(pid)
        x, y, h = front_to_centre(*conn.person.getPosition(pid), conn.person.getAngle(pid), L)
        v = conn.person.getSpeed(pid)
        r = math.hypot(L, W) / 2
        out[("pedestrian", pid)] = ((x, y, r), (v * math.cos(h), v * math.sin(h)), r)
    return out


def within(objects, q, reach):
    """Those some agent may sense, by brute force: {(source, id): (row, velocity)}."""
    kept = {}
    for key, (row, vel, bound) in objects.items():
        if np.any(np.hypot(q[:, 0] - row[0], q[:, 1] - row[1]) <= reach + bound):
            kept[key] = (row, vel)
    return kept


def as_dict(obs: Obstacles) -> dict:
    out = {}
    for k, key in enumerate(obs.rect_keys):
        if key[0] != "polygon":
            out[key] = (tuple(obs.rects[k]), tuple(obs.rect_velocity[k]))
    for k, key in enumerate(obs.circle_keys):
        out[key] = (tuple(obs.circles[k]), tuple(obs.circle_velocity[k]))
    return out


def assert_same(got: dict, want: dict, where: str):
    assert set(got) == set(want), (
        f"{where}: only gathered {sorted(set(got) - set(want))[:5]}, "
        f"only in the reference {sorted(set(want) - set(got))[:5]}"
    )
    for key in want:
        for a, b in zip(got[key], want[key]):
            # the same values; the conversion runs on arrays instead of scalars, which
            # may round the last bit differently
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-9, err_msg=f"{where}: {key}")


def _start(api):
    mod = importlib.import_module(api)
    args = [sumo_binary(), "-c", str(CFG), "--no-step-log", "--no-warnings"]
    if api == "traci":
        mod.start(args, label="gathering")
        return mod.getConnection("gathering")
    mod.start(args)
    return mod


@pytest.mark.parametrize(
    ("api", "warmup_s", "steps"), [("libsumo", 400.0, 200), ("traci", 150.0, 60)]
)
def test_context_gathering_equals_the_getters(api, warmup_s, steps):
    conn = _start(api)
    platoon = None
    try:
        dt = conn.simulation.getDeltaT()
        for _ in range(round(warmup_s / dt)):
            conn.simulationStep()
        # into the demo's busiest street at that time (-2.10, the junction after it)
        edges = list(conn.simulation.findRoute("-2", "-1.23", vType="veh_car").edges)
        conn.route.add("platoon", edges)
        for k in range(4):
            conn.vehicle.add(
                f"platoon.{k}", "platoon", typeID="veh_car", depart="now", departLane="best",
                departPos=str(40 - 10 * k),
            )  # fmt: skip
        # one that parks beside the street the platoon takes
        conn.vehicle.add("parker", "platoon", typeID="veh_car", depart="now", departLane="3")
        conn.vehicle.setStop("parker", "-2.10", pos=25.0, laneIndex=3, duration=1e4, flags=1)
        # two vehicles the test itself moves off every lane (SUMO's context results never
        # hold them), one of them left unmoved now and then (its position then reads invalid)
        for k in range(2):
            conn.vehicle.add(f"offroad.{k}", "platoon", typeID="veh_car", depart="now")
        wanted = {f"platoon.{k}" for k in range(4)} | {"offroad.0", "offroad.1", "parker"}
        while not wanted <= set(conn.vehicle.getIDList()) or not conn.vehicle.isStoppedParking(
            "parker"
        ):
            conn.simulationStep()
        fx, fy = conn.vehicle.getPosition("platoon.0")
        x, y, _ = front_to_centre(fx, fy, conn.vehicle.getAngle("platoon.0"), 5.0)
        form = path_formation_for(
            conn, Formation("column", 4, spacing_m=10.0), edges, 6.0,
            lane_index=conn.vehicle.getLaneIndex("platoon.0"),
            leader_xy=(float(x), float(y)),
        )  # fmt: skip
        platoon = Platoon(conn, form, prefix="platoon.", comm_range_m=25.0, sensing_range_m=30.0)
        # its construction loaded every compiled kernel the steps use (numba compiles or
        # loads one version per argument layout; one more would be loaded mid-step)
        loaded = {name: list(getattr(kernels, name).signatures) for name in KERNELS}
        calls = Surroundings(conn, Obstacles(), read="calls")
        # its own POI, so that its network-wide range does not hide a short one of the others
        wide = Surroundings(conn, Obstacles(), read="context")
        assert platoon.surroundings.persons is not None
        seen = dict.fromkeys(("vehicle", "parked", "pedestrian", "near traffic", "near offroad"), 0)
        rng = np.random.default_rng(13)
        for step in range(steps):
            conn.simulationStep()
            platoon.step()
            present = set(conn.vehicle.getIDList())
            others = present - set(platoon.ids)
            q = platoon.last_q
            objects = reference(conn, others)
            want_all = within(objects, q, np.full(len(q), 1e7))
            # further than the platoon's 30 m (more to compare, and many objects near the edge
            # of the range): a fixed range for each car, and for the getters' instance one
            # new every step
            want_near = within(objects, q, FIXED_REACH)
            reach = rng.uniform(20.0, 150.0, size=len(q))
            everywhere = np.full(len(q), 1e7)
            for name, s, r, want in (
                ("context", platoon.surroundings, FIXED_REACH, want_near),
                ("calls", calls, reach, within(objects, q, reach)),
                ("context all", wide, everywhere, want_all),
                ("calls all", calls, everywhere, want_all),
            ):
                assert_same(as_dict(s.gather(others, q, r, 0.0)), want, f"{name} {step}")
            for key in want_near:
                traffic = not key[1].startswith("offroad.")
                seen["near traffic" if traffic else "near offroad"] += 1
            for key in want_all:
                seen[key[0]] += 1
            # the off-road pair keeps beside the leader, 12 m to its left, off the road
            hx, hy = math.cos(q[0, 2]), math.sin(q[0, 2])
            for k in range(2) if step % 7 else range(1):
                conn.vehicle.moveToXY(
                    f"offroad.{k}", "", -1, q[0, 0] - 12 * hy + 6 * k * hx,
                    q[0, 1] + 12 * hx + 6 * k * hy, angle=0.0, keepRoute=2,
                )  # fmt: skip
        assert {name: list(getattr(kernels, name).signatures) for name in KERNELS} == loaded
        platoon.close()
        platoon = None
    finally:
        if platoon is not None:
            platoon.close()
        conn.close()
    # the comparison covered traffic and pedestrians, near the platoon and all over the
    # network, and the off-road vehicles
    assert seen["near traffic"] > steps and seen["near offroad"] > steps, seen
    assert seen["vehicle"] > 20 * steps and seen["pedestrian"] > steps, seen
    assert seen["parked"] > steps // 2, seen


def test_persons_are_found_once_the_first_one_is_there():
    # without a single person in SUMO the context reader subscribes to nothing (no POI), and
    # finds persons added later as the getters do
    import libsumo as conn

    net = Path(__file__).resolve().parents[1] / "sumo_nets" / "street" / "street.net.xml"
    conn.start(["sumo", "-n", str(net), "--no-step-log", "--no-warnings"])
    try:
        context = Surroundings(conn, Obstacles(), read="context")
        calls = Surroundings(conn, Obstacles(), read="calls")
        x0, y0 = conn.lane.getShape("W2C_0")[0]
        q, reach = np.array([[x0 + 20.0, y0, 0.0]]), np.array([30.0])
        for _ in range(3):
            conn.simulationStep()
            assert context.gather(set(), q, reach, 0.0).circles.shape == (0, 3)
        assert conn.poi.getIDList() == ()
        conn.person.add("walker", "W2C", pos=15.0)
        conn.person.appendWalkingStage("walker", ["W2C"], arrivalPos=90.0)
        for _ in range(5):
            conn.simulationStep()
            got, want = (s.gather(set(), q, reach, 0.0) for s in (context, calls))
            assert got.circle_ids == want.circle_ids == ("walker",)
            np.testing.assert_array_equal(got.circles, want.circles)
        context.close()
        calls.close()
    finally:
        conn.close()


def test_a_sumo_run_gathers_and_records_its_obstacles_in_the_same_order_in_every_process(
    tmp_path,
):
    """The other vehicles come from a set of IDs, whose order follows the process's string
    hashing (PYTHONHASHSEED): gathered in that order, two runs of one scenario summed their
    obstacle terms and wrote obstacles.csv in different orders (seen at stop 31 in the street
    scenario, hash seeds 1 and 2)."""
    import subprocess
    import sys

    root = Path(__file__).resolve().parents[1]
    short = tmp_path / "street.toml"
    street = root / "scenarios" / "street_parked_pedestrians.toml"
    short.write_text(f'[scenario]\nextends = "{street}"\nduration_s = 20.0\n')
    outs = []
    for seed in ("1", "2"):
        out = tmp_path / f"run{seed}"
        env = {**__import__("os").environ, "PYTHONHASHSEED": seed}
        cmd = [sys.executable, "-m", "rect_platoon", "run", str(short), "--out", str(out)]
        r = subprocess.run([*cmd, "--no-plots"], env=env, capture_output=True, text=True)
        assert r.returncode == 0, r.stderr[-2000:]
        outs.append(out)
    first = (outs[0] / "obstacles.csv").read_bytes()
    assert first.count(b"\n") > 100  # vehicles and persons were gathered
    assert first == (outs[1] / "obstacles.csv").read_bytes()
    assert (outs[0] / "trajectories.csv").read_bytes() == (
        outs[1] / "trajectories.csv"
    ).read_bytes()
