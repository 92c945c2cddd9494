"""Several platoons in one simulation, each its own Platoon, each seeing the others as traffic
(real SUMO, libsumo, the street network with its parked cars and pedestrians)."""

from __future__ import annotations

from pathlib import Path

import libsumo
import numpy as np
import pandas as pd
import shapely
from oracle import corners
from test_plugin import _centre, _start

from rect_platoon.core.formations import Formation
from rect_platoon.cosim import COLLISION_ARGS
from rect_platoon.recording import Recorder
from rect_platoon.sumo_bridge import OWNER_PARAMETER, Platoon, path_formation_for

ROOT = Path(__file__).resolve().parents[1]
STREET = ROOT / "sumo_nets" / "street"
ARGS = [
    "-n", str(STREET / "street.net.xml"), "-r", str(STREET / "street.rou.xml"),
    "-a", str(STREET / "street.add.xml"), "--step-length", "0.1", *COLLISION_ARGS,
    "--no-step-log", "--no-warnings",
]  # fmt: skip
STEPS = 300


def _column(conn, leader):
    return path_formation_for(
        conn, Formation("column", 3, spacing_m=10.0), conn.route.getEdges("platoon_route"),
        6.0, lane_index=1, leader_xy=_centre(conn, leader),
    )  # fmt: skip


def _overlaps(frames: list[pd.DataFrame]) -> float:
    """The least distance between any two vehicles of all platoons at each recorded time
    (shapely; 0 for an overlap)."""
    rows = pd.concat(frames)
    least = np.inf
    for _, at in rows.groupby("time_s"):
        polys = [
            shapely.Polygon(corners(r.x_m, r.y_m, r.heading_rad, r.length_m, r.width_m))
            for r in at.itertuples()
        ]
        for i in range(len(polys)):
            for j in range(i + 1, len(polys)):
                least = min(least, polys[i].distance(polys[j]))
    return least


def test_two_platoons_on_one_road_see_each_other_as_traffic(tmp_path):
    conn = _start("libsumo", ARGS, "")
    try:
        # platoon B's cars ahead, platoon A's behind them, all of the same vType
        for k, pos in enumerate((70, 60, 50)):
            conn.vehicle.add(f"b.{k}", "platoon_route", typeID="platoon_car", depart="now",
                             departLane="1", departPos=str(pos), departSpeed="0")  # fmt: skip
        for k, pos in enumerate((35, 25, 15)):
            conn.vehicle.add(f"c.{k}", "platoon_route", typeID="platoon_car", depart="now",
                             departLane="1", departPos=str(pos), departSpeed="0")  # fmt: skip
        while not {"b.0", "c.0"} <= set(conn.vehicle.getIDList()):
            conn.simulationStep()  # they depart
        start = {v: np.array(_centre(conn, v)) for v in ("b.0", "c.0")}
        assert start["b.0"][0] > 60 and start["c.0"][0] > 30  # on the road where they departed
        b = Platoon(conn, _column(conn, "b.0"), prefix="b.", name="B", sensing_range_m=30.0,
                    comm_range_m=25.0, recorder=Recorder(tmp_path / "B"))  # fmt: skip
        # A takes any car of the vType: B's (first in ID order) are B's, so A takes its own
        a = Platoon(conn, _column(conn, "c.0"), vtype="platoon_car", name="A",
                    sensing_range_m=30.0, comm_range_m=25.0,
                    recorder=Recorder(tmp_path / "A"))  # fmt: skip
        with b, a:
            for step in range(STEPS):
                conn.simulationStep()
                b.step()
                a.step()
                if step == 0:
                    owners = {v: conn.vehicle.getParameter(v, OWNER_PARAMETER)
                              for v in ("b.0", "b.1", "b.2", "c.0", "c.1", "c.2")}  # fmt: skip
            moved = {v: float(np.hypot(*(np.array(_centre(conn, v)) - start[v]))) for v in start}
            a_ids, b_ids = list(a.ids), list(b.ids)
            sa, sb = a.summary(), b.summary()
        left = []  # both closed: SUMO no longer knows any controlled vehicle
        for v in [*a_ids, *b_ids]:
            try:
                conn.vehicle.getPosition(v)
                left.append(v)
            except libsumo.TraCIException:
                pass
    finally:
        conn.close()
    # each vehicle has one platoon
    assert b_ids == ["b.0", "b.1", "b.2"] and a_ids == ["c.0", "c.1", "c.2"]
    assert owners == {"b.0": "B", "b.1": "B", "b.2": "B", "c.0": "A", "c.1": "A", "c.2": "A"}
    assert sum("not controlled: platoon 'B' controls it" in e for e in sa["events"]) == 3
    assert sa["platoon"] == "A" and sb["platoon"] == "B"
    # each saw the other's cars as traffic (A behind B: A's front sees B's back, and back)
    seen_by_a = {oid for source, oid in a.obstacles_seen if source == "vehicle"}
    seen_by_b = {oid for source, oid in b.obstacles_seen if source == "vehicle"}
    assert {"b.1", "b.2"} <= seen_by_a and "c.0" in seen_by_b
    recorded = pd.read_csv(tmp_path / "A" / "obstacles.csv")
    assert "b.2" in set(recorded.obstacle_id[recorded.source == "vehicle"])
    # no overlap among the six over the run (shapely, on both recorders' CSVs)
    frames = [pd.read_csv(tmp_path / p / "trajectories.csv") for p in ("A", "B")]
    assert all(len(f.time_s.unique()) == STEPS for f in frames)
    assert _overlaps(frames) > 0
    assert sa["sumo_collision_count"] == 0 and sb["sumo_collision_count"] == 0, sa[
        "sumo_collisions"
    ]
    assert sa["vehicles_lost"] == [] and sb["vehicles_lost"] == []
    # both made progress along the road, A queued behind B rather than through it
    assert moved["b.0"] > 60.0 and moved["c.0"] > 60.0, moved
    assert sa["reference_held_s"] > 0
    assert left == []
