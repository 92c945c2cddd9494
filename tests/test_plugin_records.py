"""A plug-in run's folder is a run like the runner's: the Platoon writes summary.json when it
closes (with the network SUMO loaded, and how the run ended), so ``rect-platoon plot`` draws
the network under it. Real SUMO (libsumo) on the street network."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest
import shapely
import sumolib
from test_plugin import _centre, _start

from rect_platoon import cli
from rect_platoon.analysis.plots import standard_figures
from rect_platoon.core.formations import Formation
from rect_platoon.cosim import COLLISION_ARGS
from rect_platoon.recording import Recorder
from rect_platoon.sumo_bridge import Platoon, path_formation_for

ROOT = Path(__file__).resolve().parents[1]
STREET = ROOT / "sumo_nets" / "street"
NET = STREET / "street.net.xml"


def _add(conn, prefix, n=3):
    for k in range(n):
        conn.vehicle.add(
            f"{prefix}{k}", "platoon_route", typeID="platoon_car", depart="now",
            departLane="1", departPos=str(40 - 10 * k), departSpeed="0",
        )  # fmt: skip
    while not {f"{prefix}{k}" for k in range(n)} <= set(conn.vehicle.getIDList()):
        conn.simulationStep()  # they depart


def _platoon(conn, prefix, out):
    form = path_formation_for(
        conn, Formation("column", 3, spacing_m=10.0), conn.route.getEdges("platoon_route"),
        6.0, lane_index=1, leader_xy=_centre(conn, f"{prefix}0"),
    )  # fmt: skip
    return Platoon(
        conn, form, prefix=prefix, comm_range_m=25.0, sensing_range_m=30.0,
        recorder=Recorder(out),
    )  # fmt: skip


def test_a_plugin_runs_folder_plotted_draws_the_network(tmp_path):
    args = [
        "-n",
        str(NET),
        "-r",
        str(STREET / "street.rou.xml"),
        "-a",
        str(STREET / "street.add.xml"),
    ]
    args += ["--step-length", "0.1"]
    conn = _start("libsumo", [*args, *COLLISION_ARGS, "--no-step-log", "--no-warnings"], "")
    try:
        # a user's loop that fails: the summary says so, with the error
        _add(conn, "a.")
        with pytest.raises(RuntimeError, match="the user's loop broke"):
            with _platoon(conn, "a.", tmp_path / "failed") as platoon:
                for step in range(20):
                    conn.simulationStep()
                    platoon.step()
                raise RuntimeError("the user's loop broke")
        # and one that ends well
        _add(conn, "b.")
        with _platoon(conn, "b.", tmp_path / "run") as platoon:
            for step in range(100):
                conn.simulationStep()
                platoon.step()
    finally:
        conn.close()
    failed = json.loads((tmp_path / "failed" / "summary.json").read_text())
    assert failed["status"] == "failed" and failed["steps"] == 20
    assert failed["error"] == "RuntimeError: the user's loop broke"
    s = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert s["status"] == "completed" and s["error"] is None and s["steps"] == 100
    assert s["net_file"] == str(NET) and s["backend"] == "sumo"
    assert s["controlled_at_end"] == ["b.0", "b.1", "b.2"]  # written before the close removed them

    # what `rect-platoon plot` draws: the street's lanes under the run, by kind
    figures = standard_figures(tmp_path / "run")
    (ax,) = figures["snapshots"].axes
    drawn = {c.get_gid(): c for c in ax.collections if c.get_gid()}
    assert {"road", "sidewalk", "crossing"} <= set(drawn)
    net = sumolib.net.readNet(str(NET))
    roads = [lane for e in net.getEdges() for lane in e.getLanes() if lane.allows("passenger")]
    assert len(drawn["road"].get_paths()) >= len(roads) > 0  # internal lanes are road too
    # in SUMO's coordinates, the ones the run recorded: every agent centre is on a road drawn
    road = shapely.union_all([shapely.Polygon(p.vertices) for p in drawn["road"].get_paths()])
    tr = pd.read_csv(tmp_path / "run" / "trajectories.csv")
    assert shapely.contains_xy(road, tr.x_m.to_numpy(), tr.y_m.to_numpy()).all()
    lead = tr[tr.agent_id == "b.0"]
    assert lead.x_m.iloc[-1] - lead.x_m.iloc[0] > 20.0  # it drove east along the route
    # and the command line writes the figures
    assert cli.main(["plot", str(tmp_path / "run")]) == 0
    assert (tmp_path / "run" / "snapshots.png").stat().st_size > 0
