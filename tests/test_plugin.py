"""The plug-in in a plain user loop, with real SUMO (libsumo and traci): which vehicles it
takes, vehicles that depart late or are removed by the user, a step the user skips, and one of
SUMO's own example networks with its own routes."""

from __future__ import annotations

import importlib
import os
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import sumo
from oracle import min_gaps

from rect_platoon.core.formations import Formation
from rect_platoon.cosim import COLLISION_ARGS
from rect_platoon.recording import Recorder
from rect_platoon.sumo_bridge import (
    Platoon,
    SumoError,
    front_to_centre,
    longest_route,
    path_formation_for,
    sumo_binary,
)

ROOT = Path(__file__).resolve().parents[1]
STREET = ROOT / "sumo_nets" / "street"
OPEN = ROOT / "sumo_nets" / "open_area" / "open_area.net.xml"
COLLISIONS = [*COLLISION_ARGS, "--no-step-log", "--no-warnings"]


def _start(api, args, label):
    """What a user does: start SUMO with their own files, get a connection."""
    mod = importlib.import_module(api)
    if api == "traci":
        mod.start([sumo_binary(), *args], label=label)
        return mod.getConnection(label)
    mod.start([sumo_binary(), *args])
    return mod


def _close(conn, platoon=None):
    if platoon is not None:
        platoon.close()  # removes our off-road vehicles (libsumo restarts crash otherwise)
    conn.close()


def _centre(conn, vid):
    fx, fy = conn.vehicle.getPosition(vid)
    x, y, _ = front_to_centre(fx, fy, conn.vehicle.getAngle(vid), conn.vehicle.getLength(vid))
    return float(x), float(y)


@pytest.mark.parametrize("api", ["libsumo", "traci"])
def test_user_loop_prefix_late_departure_and_user_removal(api, tmp_path):
    args = ["-n", str(STREET / "street.net.xml"), "-r", str(STREET / "street.rou.xml")]
    args += ["-a", str(STREET / "street.add.xml"), "--step-length", "0.1", *COLLISIONS]
    conn = _start(api, args, f"loop_{api}")
    platoon = None
    try:
        # the user's own vehicles: two now, one three seconds later
        for k, (depart, pos) in enumerate((("0", "40"), ("0", "30"), ("3", "20"))):
            conn.vehicle.add(
                f"mine.{k}", "platoon_route", typeID="platoon_car", depart=depart,
                departLane="1", departPos=pos, departSpeed="0",
            )  # fmt: skip
        conn.simulationStep()
        shape = Formation("column", 3, spacing_m=10.0)
        form = path_formation_for(
            conn, shape, conn.route.getEdges("platoon_route"), 6.0, lane_index=1,
            leader_xy=_centre(conn, "mine.0"),
        )  # fmt: skip
        events = []
        platoon = Platoon(
            conn, form, prefix="mine.", comm_range_m=25.0, sensing_range_m=30.0,
            recorder=Recorder(tmp_path), log=events.append,
        )  # fmt: skip
        for step in range(300):
            platoon.step()
            if step == 100:
                conn.vehicle.remove("mine.1")  # the user's loop takes one away mid-run
            conn.simulationStep()
        platoon.recorder.close()
        summary = platoon.summary()
    finally:
        if platoon is not None:
            _close(conn, platoon)
        else:
            conn.close()
    what = {(e.vehicle_id, e.what.split(":")[0].split(" (")[0]) for e in events}
    assert {("mine.0", "picked up"), ("mine.1", "picked up"), ("mine.2", "picked up")} <= what
    assert ("mine.1", "dropped") in what
    late = next(e for e in events if e.vehicle_id == "mine.2")
    assert late.time_s >= 2.9  # picked up when it departed, not before
    assert summary["controlled_at_end"] == ["mine.0", "mine.2"]
    assert summary["sumo_collision_count"] == 0
    traj = pd.read_csv(tmp_path / "trajectories.csv")
    gone = traj[traj.agent_id == "mine.1"].time_s.max()
    assert 9.9 <= gone <= 10.2  # no row for it after the user removed it
    assert traj[traj.agent_id == "mine.2"].time_s.min() >= 2.9
    aa, ao = min_gaps(tmp_path)
    assert aa > 0 and ao > 0
    # the two left drive on in their own slots, and mine.2 has caught up with its reference
    end = traj[traj.time_s == traj.time_s.max()].set_index("agent_id")
    err = np.hypot(end.x_m - end.form_x_m, end.y_m - end.form_y_m)
    assert err.max() < 0.5


def test_vtype_selection_more_vehicles_than_slots_and_a_skipped_step(tmp_path):
    conn = _start("libsumo", ["-n", str(OPEN), "--step-length", "0.1", *COLLISIONS], None)
    platoon = None
    try:
        conn.route.add("r", ["WE"])
        for vtype, size in (("agentX", (3.0, 1.0)), ("other", (5.0, 1.8))):
            conn.vehicletype.copy("DEFAULT_VEHTYPE", vtype)
            conn.vehicletype.setLength(vtype, size[0])
            conn.vehicletype.setWidth(vtype, size[1])
        for k in range(4):
            conn.vehicle.add(f"a{k}", "r", typeID="agentX", departPos=str(200 - 10 * k))
        conn.vehicle.add("b", "r", typeID="other", departPos="20")
        conn.simulationStep()
        # three slots in a line abreast, off the road, 20 m north of the lane
        form = Formation("line", 3, origin_x_m=-100.0, origin_y_m=-280.0, first_offset_m=-6.0)
        events = []
        platoon = Platoon(conn, form, vtype="agentX", log=events.append, sensing_range_m=15.0)
        for step in range(200):
            if step != 120:  # the user's loop forgets the plug-in once
                platoon.step()
            conn.simulationStep()
        summary = platoon.summary()
        q = np.array([_centre(conn, v) for v in platoon.ids])
    finally:
        _close(conn, platoon) if platoon is not None else conn.close()
    assert len(platoon.events) == len(events)
    texts = [str(e) for e in events]
    assert any("a3" in e and "every formation slot is taken" in e for e in texts)
    assert any("put back" in e for e in texts)
    assert summary["vehicles_lost"] == [] and summary["n_agents"] == 3
    assert summary["controlled_at_end"] == ["a0", "a1", "a2"]
    ref, _ = form.reference(0.0)
    assert np.hypot(*(q - ref[:, :2]).T).max() < 0.5  # they reached their off-road places


def test_unknown_vehicle_id_is_an_error():
    conn = _start("libsumo", ["-n", str(OPEN), *COLLISIONS], None)
    try:
        conn.route.add("r", ["WE"])
        conn.vehicle.add("known", "r")
        with pytest.raises(SumoError, match="unknown vehicle ID 'nobody'"):
            Platoon(conn, Formation("line", 2), vehicles=["known", "nobody"])
        with pytest.raises(ValueError, match="exactly one"):
            Platoon(conn, Formation("line", 2), vehicles=["known"], prefix="k")
    finally:
        conn.close()


def test_plugin_on_a_sumo_example_network_with_its_own_routes(tmp_path):
    """SUMO's own fokr_bs_demo (Braunschweig, traffic lights, cars, bikes, pedestrians) with its
    own route files; the user adds a platoon of three cars on one of its roads."""
    cfg = Path(sumo.SUMO_HOME) / "tools" / "game" / "fokr_bs_demo.sumocfg"
    assert cfg.is_file(), cfg
    conn = _start("libsumo", ["-c", str(cfg), *COLLISIONS], None)
    platoon = None
    try:
        start_edge = "7.40"
        edges = longest_route(conn, start_edge, "veh_car")
        conn.route.add("platoon", edges)
        for k in range(3):
            conn.vehicle.add(
                f"platoon.{k}", "platoon", typeID="veh_car", depart="now", departLane="3",
                departPos=str(50 - 10 * k),
            )  # fmt: skip
        conn.simulationStep()
        form = path_formation_for(
            conn, Formation("column", 3, spacing_m=10.0), edges, 6.0, lane_index=3,
            leader_xy=_centre(conn, "platoon.0"),
        )  # fmt: skip
        platoon = Platoon(
            conn, form, prefix="platoon.", comm_range_m=25.0, sensing_range_m=30.0,
            recorder=Recorder(tmp_path),
        )  # fmt: skip
        dt = conn.simulation.getDeltaT()
        start = np.array(_centre(conn, "platoon.0"))
        for _ in range(round(60.0 / dt)):  # the user's loop
            conn.simulationStep()
            platoon.step()
        platoon.recorder.close()
        summary = platoon.summary()
        moved = float(np.hypot(*(np.array(_centre(conn, "platoon.0")) - start)))
    finally:
        _close(conn, platoon) if platoon is not None else conn.close()
    assert summary["vehicles_lost"] == [] and len(summary["controlled_at_end"]) == 3
    assert summary["obstacles_seen"].get("vehicle", 0) >= 5  # the demo's own traffic
    assert summary["sumo_collision_count"] == 0, summary["sumo_collisions"]
    aa, ao = min_gaps(tmp_path)
    assert aa > 0 and ao > 0
    assert moved > 100.0  # it drove along the road, through its junctions
    assert summary["final_max_position_error_m"] < 0.5


def test_sumo_binary_is_found():
    assert os.access(sumo_binary(), os.X_OK)


@pytest.fixture(scope="module")
def grid_net(tmp_path_factory):
    """A 3 x 3 grid of two-lane roads (SUMO's own netgenerate) whose right turns at B1 and B0
    are two-lane turns (each lane has its own connection), so a formation across both lanes
    turns in its lanes. (With netgenerate's default, a right turn from lane 0 only, SUMO maps
    both cars of a line abreast onto the one internal lane and its lane-based junction check
    counts a collision where shapely measures a 1.3 m gap.)"""
    d = tmp_path_factory.mktemp("grid")
    base, out = d / "grid_base.net.xml", d / "grid2.net.xml"
    tool = lambda name: str(Path(sumo_binary()).with_name(name))  # noqa: E731
    subprocess.run(
        [tool("netgenerate"), "--grid", "--grid.number", "3", "--grid.length", "150", "-L",
         "2", "--default.lanewidth", "3.2", "--no-turnarounds", "-o", str(base)],
        check=True, capture_output=True,
    )  # fmt: skip
    con = d / "turns.con.xml"
    con.write_text(
        "<connections>\n"
        + "".join(
            f'  <connection from="{a}" to="{b}" fromLane="{k}" toLane="{k}"/>\n'
            for a, b in (("A1B1", "B1B0"), ("B1B0", "B0A0"))
            for k in (0, 1)
        )
        + "</connections>\n"
    )
    subprocess.run(
        [tool("netconvert"), "-s", str(base), "-x", str(con), "-o", str(out)],
        check=True,
        capture_output=True,
    )
    return out


@pytest.mark.parametrize(
    "shape",
    [
        Formation("line", 2, spacing_m=3.2, first_offset_m=-3.2),  # abreast: lanes 0 and 1
        Formation("points", 4, points=((0, 0, 0), (0, 3.2, 0), (-10, 0, 0), (-10, 3.2, 0))),
    ],
    ids=["line_abreast", "lattice_2x2"],
)
def test_formations_across_lanes_follow_the_road_through_turns(shape, grid_net, tmp_path):
    conn = _start("libsumo", ["-n", str(grid_net), "--step-length", "0.1", *COLLISIONS], None)
    platoon = None
    edges = ["A1B1", "B1B0", "B0A0"]  # east, right at B1, right again at B0
    try:
        conn.route.add("r", edges)
        for k, (x, y, _) in enumerate(shape._offsets):
            conn.vehicle.add(
                f"p{k}", "r", departLane=str(round(y / 3.2)), departPos=str(40 + x),
                departSpeed="0",
            )  # fmt: skip
        conn.simulationStep()
        form = path_formation_for(conn, shape, edges, 8.0, 0, leader_xy=_centre(conn, "p0"))
        platoon = Platoon(
            conn, form, vehicles=[f"p{k}" for k in range(shape.n)], recorder=Recorder(tmp_path)
        )
        for _ in range(600):
            platoon.step()
            conn.simulationStep()
        platoon.step()
        platoon.recorder.close()
        summary = platoon.summary()
    finally:
        _close(conn, platoon) if platoon is not None else conn.close()
    assert summary["sumo_collision_count"] == 0 and summary["vehicles_lost"] == []
    aa, ao = min_gaps(tmp_path)
    assert aa > 0 and ao > 0
    traj = pd.read_csv(tmp_path / "trajectories.csv")
    for node in ((150.0, 150.0), (150.0, 0.0)):  # B1 and B0: every car turns through both
        near = np.hypot(traj.x_m - node[0], traj.y_m - node[1]) < 10.0
        assert traj[near].agent_id.nunique() == shape.n
    err = np.hypot(traj.x_m - traj.form_x_m, traj.y_m - traj.form_y_m)
    # in formation through both turns, not only at the end: cars (the bicycle model) lag
    # their references into a turn (measured 1.05 m, line abreast, at B1)
    assert err.max() < 1.5
    end = traj[traj.time_s == traj.time_s.max()]
    assert (end.x_m < 140).all() and (end.y_m.abs() < 8).all()  # on B0A0, heading west


def test_polygons_and_scenario_obstacles(tmp_path):
    """A filled SUMO polygon (a triangle, from an additional file) is an obstacle; an unfilled
    one (a line marking) is not; the scenario's own obstacles appear in SUMO as polygons."""
    import shapely

    from rect_platoon.core.model import Obstacles

    tri = [(-110.0, -292.0), (-90.0, -292.0), (-100.0, -284.0)]
    add = tmp_path / "walls.add.xml"
    shape = " ".join(f"{x},{y}" for x, y in tri)
    add.write_text(
        "<additional>\n"
        f'  <poly id="wall" type="building" color="1,0,0" fill="1" shape="{shape}"/>\n'
        '  <poly id="marking" type="line" color="1,1,1" fill="0" '
        'shape="-130,-290 -70,-290"/>\n'
        "</additional>\n"
    )
    args = ["-n", str(OPEN), "-a", str(add), "--step-length", "0.1", *COLLISIONS]
    conn = _start("libsumo", args, None)
    platoon = None
    try:
        conn.route.add("r", ["WE"])
        for k in range(2):
            conn.vehicle.add(f"a{k}", "r", departPos=str(200 - 8 * k))
        conn.simulationStep()
        # their places lie beyond the triangle: they must go round it
        form = Formation("points", 2, points=((-102.0, -276.0, 1.57), (-96.0, -276.0, 1.57)))
        rock = Obstacles(circles=[[-80.0, -280.0, 1.5]], circle_ids=("rock",))
        platoon = Platoon(
            conn, form, vehicles=["a0", "a1"], obstacles=rock, recorder=Recorder(tmp_path)
        )
        assert "rect_platoon:rock" in conn.polygon.getIDList()  # sumo-gui draws it
        for _ in range(400):
            platoon.step()
            conn.simulationStep()
        platoon.recorder.close()
        summary = platoon.summary()
    finally:
        _close(conn, platoon) if platoon is not None else conn.close()
    assert summary["obstacles_seen"].get("polygon") == 1  # the wall; not the marking
    obs = pd.read_csv(tmp_path / "obstacles.csv")
    wall = obs[obs.source == "polygon"].iloc[0]
    assert wall.obstacle_id == "wall"
    from oracle import corners

    rect = shapely.Polygon(corners(wall.x_m, wall.y_m, wall.heading_rad, wall.length_m,
                                   wall.width_m))  # fmt: skip
    assert rect.buffer(1e-6).contains(shapely.Polygon(tri))  # it covers the triangle
    traj = pd.read_csv(tmp_path / "trajectories.csv")
    cars = shapely.polygons(corners(traj.x_m, traj.y_m, traj.heading_rad, traj.length_m,
                                    traj.width_m))  # fmt: skip
    assert shapely.distance(cars, shapely.Polygon(tri)).min() > 0  # never touched the wall
    aa, ao = min_gaps(tmp_path)
    assert aa > 0 and ao > 0
    assert summary["final_max_position_error_m"] < 0.5  # and got round it


def test_sumo_traffic_brakes_for_a_controlled_vehicle(tmp_path):
    """A controlled car stands in the right lane (moved there by moveToXY every step); an
    ordinary SUMO car coming up behind it in that lane sees it and stops behind it."""
    args = ["-n", str(STREET / "street.net.xml"), "-r", str(STREET / "street.rou.xml")]
    args += ["-a", str(STREET / "street.add.xml"), "--step-length", "0.1", *COLLISIONS]
    conn = _start("libsumo", args, None)
    platoon = None
    try:
        conn.vehicle.add("mine", "platoon_route", typeID="platoon_car", departLane="1",
                         departPos="100", departSpeed="0")  # fmt: skip
        conn.vehicle.add("follower", "platoon_route", typeID="platoon_car", departLane="1",
                         departPos="5", departSpeed="13")  # fmt: skip
        conn.simulationStep()
        conn.vehicle.setLaneChangeMode("follower", 0)  # it may not go round in the other lane
        x, y = _centre(conn, "mine")
        platoon = Platoon(conn, Formation("points", 1, points=((x + 5.0, y, 0.0),)),
                          vehicles=["mine"], sensing_range_m=20.0)  # fmt: skip
        for _ in range(300):
            platoon.step()
            conn.simulationStep()
        summary = platoon.summary()
        mine_back = _centre(conn, "mine")[0] - 2.5
        follower_front = conn.vehicle.getPosition("follower")[0]
        follower_speed = conn.vehicle.getSpeed("follower")
        lane = conn.vehicle.getLaneID("mine")
    finally:
        _close(conn, platoon) if platoon is not None else conn.close()
    assert lane == "W2C_1"  # SUMO has it on the lane, where traffic can see it
    assert summary["sumo_collision_count"] == 0
    assert follower_speed < 0.1 and 0 < mine_back - follower_front < 5.0  # queued behind it
