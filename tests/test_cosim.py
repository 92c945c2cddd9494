"""The SUMO co-simulation, run for real (libsumo and traci): the paper's runs in SUMO against
the kinematic backend, the street and town scenarios, and the runner's errors.

Safety is checked by the shapely oracle on the written CSVs; SUMO's own collision count must
be 0 as well.
"""

from __future__ import annotations

import dataclasses
import json
import os
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import shapely
import sumolib
from oracle import corners, min_gaps

from rect_platoon import cli
from rect_platoon.runner import run
from rect_platoon.scenario import load

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"
PAPER = ("lattice", "circle", "multicircle", "line_obstacles")
STEPS = (0.1, 0.5)


def _recorded_gap(out, collision) -> float | None:
    """Shapely's gap between the two vehicles of a SUMO collision, from the recorded poses at
    its time (None where either was not recorded then)."""
    traj, obs = (pd.read_csv(out / f) for f in ("trajectories.csv", "obstacles.csv"))
    shapes = []
    for vid in (collision["collider"], collision["victim"]):
        rows = pd.concat(
            [
                traj[(traj.agent_id == vid) & np.isclose(traj.time_s, collision["time_s"])],
                obs[(obs.obstacle_id == vid) & np.isclose(obs.time_s, collision["time_s"])],
            ]
        )
        if rows.empty:
            return None
        r = rows.iloc[0]
        shapes.append(shapely.Polygon(corners(r.x_m, r.y_m, r.heading_rad, r.length_m, r.width_m)))
    return shapes[0].distance(shapes[1])


def _check_safe(out, summary, n):
    aa, ao = min_gaps(out)  # shapely, on the CSVs
    assert aa > 0 and ao > 0, (aa, ao)
    # SUMO's own collision check agrees, except for what it reports inside a junction between
    # vehicles that are metres apart: measured (town_platoon, 0.5 s, seed 0): "junction
    # collision" of platoon.0 with bg_00 on :B0_7_0 at 13.0 s, their recorded rectangles 3.95 m
    # apart then (0.47 m and 0.67 m at the two steps before). SUMO's junction check works on its
    # own lane model of a car placed with moveToXY, not on where the car is; every collision
    # it reports must be real or be that.
    real = [
        c
        for c in summary["sumo_collisions"]
        if c.get("type") != "junction" or (_recorded_gap(out, c) or 0.0) < 1.0
    ]
    assert real == [], summary["sumo_collisions"]
    assert summary["vehicles_lost"] == []
    # every car is controlled to the end, or handed back to SUMO at the end of its route
    assert len(summary["controlled_at_end"]) + len(summary.get("handed_back", [])) == n
    return aa, ao


def _last_rows(traj):
    """Each car's last record: at the end of the run, or where it was handed back to SUMO."""
    return traj.sort_values("time_s").groupby("agent_id").last()


@pytest.mark.slow
@pytest.mark.parametrize("seed", (0, 1, 2))
@pytest.mark.parametrize("step", STEPS)
@pytest.mark.parametrize("name", PAPER)
def test_paper_runs_in_sumo_match_the_kinematic_backend(name, step, seed, tmp_path):
    kin = load(SCENARIOS / f"paper_{name}.toml").with_overrides(seed=seed, step_s=step)
    sumo = load(SCENARIOS / f"sumo_paper_{name}.toml").with_overrides(seed=seed, step_s=step)
    assert np.allclose(kin.initial, sumo.initial)  # the same start, drawn from the same seed
    k = run(kin, tmp_path / "kinematic").summary
    s = run(sumo, tmp_path / "sumo").summary
    _check_safe(tmp_path / "sumo", s, kin.agents.n)
    assert s["backend"] == "sumo" and k["backend"] == "kinematic"
    assert k["formation_time_s"] is not None and s["formation_time_s"] is not None
    # the same controller: the first step's poses agree to 1e-6 m (SUMO rounds what it
    # stores; a convention wrong by anything would show here) ...
    apart = _apart(tmp_path / "kinematic", tmp_path / "sumo", 1.0)
    first = apart[apart.index > 0]
    assert len(first) and first.iloc[0] < 1e-6, apart.head()
    # ... and for the first second they agree to 2 cm, or as well as the kinematic run agrees
    # with itself started 1e-9 to 1e-6 m away: the closed loop amplifies round-off, by up to
    # 10^7 in 0.4 s where agents meet (Algorithm 1's events, the local sub-steps' clusters;
    # measured on circle, seed 1, 0.1 s: SUMO 4.2 cm off by 1 s, the kinematic run moved by
    # 1e-9 m 4.5 cm, by 1e-7 m 13 cm)
    if apart.max() >= 0.02:
        assert apart.max() <= 2 * _own_spread(kin, tmp_path / "kinematic", 1.0)
    # ... and then part as round-off grows: the closed loop is chaotic (Algorithm 1's events,
    # the clusters of the local sub-steps). Measured on line_obstacles, seed 2, 0.5 s: moving
    # the kinematic start by 1e-9 m moves its formation time from 33.5 s to 36.0-36.5 s (SUMO:
    # 37.5 s); so formation times are held to 15 %, not to round-off.
    assert abs(s["formation_time_s"] - k["formation_time_s"]) <= 0.15 * k["formation_time_s"]
    assert s["min_agent_gap_m"] > 0
    if name == "line_obstacles":
        assert s["min_obstacle_gap_m"] > 0
        # the five obstacles are SUMO polygons too (sumo-gui draws them)
        assert s["obstacles_seen"] == {"scenario": 5}


def _apart(a_dir, b_dir, until_s) -> pd.Series:
    """The farthest apart any agent of two runs is at each recorded time up to until_s, m."""
    a, b = (pd.read_csv(d / "trajectories.csv") for d in (a_dir, b_dir))
    both = a.merge(b, on=["time_s", "agent_id"], suffixes=("_a", "_b"))
    both = both[both.time_s <= until_s + 1e-9]
    apart = np.hypot(both.x_m_a - both.x_m_b, both.y_m_a - both.y_m_b)
    return apart.groupby(both.time_s).max()


def _own_spread(scenario, out, until_s) -> float:
    """How far the kinematic run of ``scenario`` (recorded in ``out``) moves within until_s
    when its start poses are moved by 1e-9, 1e-7 and 1e-6 m (seeded), at most, m."""
    rng = np.random.default_rng(0)
    short = scenario.with_overrides(duration_s=until_s + scenario.step_s)
    spread = 0.0
    for k, eps in enumerate((1e-9, 1e-7, 1e-6)):
        moved = scenario.initial + rng.uniform(-eps, eps, scenario.initial.shape) * [1, 1, 0]
        run(dataclasses.replace(short, initial=moved), out.parent / f"moved{k}")
        spread = max(spread, float(_apart(out, out.parent / f"moved{k}", until_s).max()))
    return spread


def _trajectories(out):
    return pd.read_csv(out / "trajectories.csv"), pd.read_csv(out / "obstacles.csv")


@pytest.mark.slow
@pytest.mark.parametrize("seed", (0, 1, 2))
@pytest.mark.parametrize("step", STEPS)
def test_street_platoon_passes_parked_cars_and_pedestrians(step, seed, tmp_path):
    sc = load(SCENARIOS / "street_parked_pedestrians.toml").with_overrides(seed=seed, step_s=step)
    summary = run(sc, tmp_path).summary
    _check_safe(tmp_path, summary, 4)
    traj, obs = _trajectories(tmp_path)
    seen = summary["obstacles_seen"]
    assert seen["parked"] == 5 and seen["pedestrian"] >= 4
    # back in formation (0.5 m) by the end (or where each was handed back to SUMO)
    end = _last_rows(traj)
    assert np.hypot(end.x_m - end.form_x_m, end.y_m - end.form_y_m).max() <= 0.5
    parked = obs[obs.source == "parked"]
    # the parked cars as the bridge gathered them: where SUMO parks them (front bumpers at the
    # ends of their 10 m roadside lots, x = 70, 90, 120, 160, 180; centre line 2.6 m right of
    # lane W2C_1, test_sumo_nets.py), 5 m x 1.8 m, along the lane
    last = parked.groupby("obstacle_id").last()
    assert np.allclose(np.sort(last.x_m), [67.5, 87.5, 117.5, 157.5, 177.5], atol=1e-6)
    assert np.allclose(last.y_m, -7.4, atol=1e-6) and np.allclose(last.heading_rad, 0, atol=1e-9)
    assert np.allclose(last.length_m, 5.0) and np.allclose(last.width_m, 1.8)
    assert end.x_m.min() > parked.x_m.max() + 10  # every car is past every parked car
    crossing = obs[(obs.source == "pedestrian") & obs.obstacle_id.str.startswith("cross_")]
    assert end.x_m.min() > crossing.x_m.max() + 5  # ... and past both zebras
    # pedestrians really crossed in front of it: one was on the carriageway less than 6 m
    # ahead of a car ...
    both = traj.merge(crossing, on="time_s", suffixes=("", "_p"))
    ahead = both[(both.y_m_p.abs() < 6.4) & (both.x_m_p > both.x_m)]
    assert np.hypot(ahead.x_m - ahead.x_m_p, ahead.y_m - ahead.y_m_p).min() < 6.0
    # ... and the platoon waited for them: its reference was held back, and the leader reached
    # the second zebra later than the formation's speed alone would have brought it there
    assert summary["reference_held_s"] > 0
    lead = traj[traj.agent_id == "platoon.0"]
    x0, speed = lead.x_m.iloc[0], sc.formation.speed_mps
    t_300 = lead[lead.x_m >= 300].time_s.min()
    assert t_300 > (300 - x0) / speed


@pytest.mark.slow
@pytest.mark.parametrize("seed", (0, 1, 2))
@pytest.mark.parametrize("step", STEPS)
def test_town_platoon_turns_through_junctions_among_traffic(step, seed, tmp_path):
    sc = load(SCENARIOS / "town_platoon.toml").with_overrides(seed=seed, step_s=step)
    summary = run(sc, tmp_path).summary
    _check_safe(tmp_path, summary, 4)
    traj, obs = _trajectories(tmp_path)
    assert summary["obstacles_seen"].get("vehicle", 0) >= 5  # real traffic came near
    assert summary["obstacles_seen"]["parked"] >= 4
    net = sumolib.net.readNet(sc.sumo["net_file"])
    # every car drives through the junctions of its route, found by SUMO's own geometry
    passed = set()
    for node in net.getNodes():
        x, y = node.getCoord()
        near = np.hypot(traj.x_m - x, traj.y_m - y) < 8.0
        if near.any() and traj[near].agent_id.nunique() == 4:
            passed.add(node.getID())
    # B0 is signalised; at B1 the route turns left off the major road and gives way: SUMO's
    # own drivers on the same route (the same four cars, not controlled) wait there 15-33 s
    # and two of them are still waiting at 70 s (measured, seed 0), so only the cars that get
    # their turn pass it; each car is near its own reference at the end
    assert "B0" in passed
    lead = traj[traj.agent_id == "platoon.0"]
    x, y = net.getNode("B1").getCoord()
    assert np.hypot(lead.x_m - x, lead.y_m - y).min() < 8.0
    # (a car, the bicycle model, lags a reference that speeds up or slows down: measured at
    # 0.5 s steps 0.73 m, seed 1, and 1.33 m, seed 2, the column setting off or stopping)
    assert summary["final_max_position_error_m"] <= 2.0


def test_sumo_run_writes_the_records(tmp_path):
    sc = load(SCENARIOS / "sumo_paper_circle.toml").with_overrides(duration_s=2.0)
    summary = run(sc, tmp_path).summary
    on_disk = json.loads((tmp_path / "summary.json").read_text())
    assert on_disk["backend"] == "sumo" and on_disk["steps"] == summary["steps"] == 21
    assert Path(on_disk["net_file"]).is_file()
    traj = pd.read_csv(tmp_path / "trajectories.csv")
    assert traj.agent_id.nunique() == 15 and traj.time_s.nunique() == 21
    assert traj.time_s.iloc[0] == 0.0 and traj.time_s.max() == pytest.approx(2.0)


# ----- errors: one line, exit code 2 --------------------------------------------------------------
def _scenario_with(tmp_path, base="sumo_paper_circle", **sumo):
    lines = [
        "[scenario]",
        'extends = "' + str(SCENARIOS / f"{base}.toml") + '"',
        "duration_s = 1.0",
        "[sumo]",
    ]
    lines += [f"{k} = {json.dumps(v)}" for k, v in sumo.items()]
    path = tmp_path / "s.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


def test_unloadable_network_is_one_line_and_exit_2(tmp_path, capsys):
    bad = tmp_path / "bad.net.xml"
    bad.write_text("<net><garbage")  # a truncated file: SUMO itself segfaults on it
    path = _scenario_with(tmp_path, net_file=str(bad))
    assert cli.main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "bad.net.xml" in err
    nonet = tmp_path / "x.net.xml"
    nonet.write_text("<additional/>")
    path = _scenario_with(tmp_path, net_file=str(nonet))
    assert cli.main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "network" in err


def test_missing_network_file_and_unknown_route_are_scenario_errors(tmp_path, capsys):
    path = _scenario_with(tmp_path, net_file="nowhere.net.xml")
    assert cli.main(["run", str(path), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert "sumo.net_file" in err and "nowhere.net.xml" in err and len(err.splitlines()) == 1
    path = _scenario_with(tmp_path, base="street_parked_pedestrians", route="no_such_route")
    assert cli.main(["run", str(path), "--quiet", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert "sumo.route" in err and len(err.splitlines()) == 1


def test_missing_sumo_binary_is_one_line_and_exit_2(tmp_path, capsys, monkeypatch):
    import shutil
    import sys

    monkeypatch.setattr(shutil, "which", lambda name: None)
    monkeypatch.setitem(sys.modules, "sumo", None)  # no eclipse-sumo wheel either
    path = SCENARIOS / "sumo_paper_circle.toml"
    assert cli.main(["run", str(path), "--quiet", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "SUMO binary not found" in err


def test_fcd_output_shows_the_vehicles_where_the_csv_has_them(tmp_path):
    import xml.etree.ElementTree as ET

    path = _scenario_with(tmp_path, fcd_output=True)
    sc = load(path)
    t0 = run(sc, tmp_path / "out").summary["sumo_start_time_s"]
    fcd = ET.parse(tmp_path / "out" / "fcd.xml").getroot()
    traj = pd.read_csv(tmp_path / "out" / "trajectories.csv").set_index(["time_s", "agent_id"])
    checked = 0
    for step in fcd.iter("timestep"):
        for v in step.iter("vehicle"):
            # the CSV's time counts from when the platoon started; FCD's is SUMO's clock, and
            # (measured, SUMO 1.28) it labels the state after a simulationStep with the time
            # that step began at: getTime() - step length
            t = round(float(step.get("time")) + sc.step_s - t0, 6)
            if (t, v.get("id")) not in traj.index:
                continue
            r = traj.loc[(t, v.get("id"))]
            front = (r.x_m + r.length_m / 2 * np.cos(r.heading_rad),
                     r.y_m + r.length_m / 2 * np.sin(r.heading_rad))  # fmt: skip
            assert float(v.get("x")) == pytest.approx(front[0], abs=0.01)
            assert float(v.get("y")) == pytest.approx(front[1], abs=0.01)
            checked += 1
    assert checked >= 15 * 5


def _own_vehicles_scenario(tmp_path, ids):
    """A street scenario that controls two cars of its own route file (no cars added)."""
    street = ROOT / "sumo_nets" / "street"
    rou = tmp_path / "mine.rou.xml"
    rou.write_text(
        "<routes>\n"
        + "".join(
            f'  <vehicle id="car{k}" type="platoon_car" route="platoon_route" depart="{d}" '
            f'departLane="1" departPos="{p}"/>\n'
            for k, (d, p) in enumerate((("1", "40"), ("2", "25")))
        )
        + "</routes>\n"
    )
    path = tmp_path / "own.toml"
    path.write_text(
        f"""[scenario]
duration_s = 20.0
step_s = 0.1
[agents]
count = 2
initial = "sumo"
comm_range_m = 25.0
sensing_range_m = 30.0
[formation]
kind = "column"
spacing_m = 10.0
speed_mps = 6.0
[sumo]
net_file = "{street / "street.net.xml"}"
route_files = ["{street / "street.rou.xml"}", "{rou}"]
additional_files = ["{street / "street.add.xml"}"]
vehicles = {json.dumps(ids)}
follow_route = true
path_lane_index = 1
"""
    )
    return path


def test_scenario_controls_vehicles_of_its_own_route_files(tmp_path, capsys):
    path = _own_vehicles_scenario(tmp_path, ["car0", "car1"])
    out = tmp_path / "out"
    assert cli.main(["run", str(path), "--out", str(out), "--quiet", "--no-plots"]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["sumo_start_time_s"] >= 1.0  # from when car0 departed
    assert s["controlled_at_end"] == ["car0", "car1"] and s["sumo_collision_count"] == 0
    assert s["final_max_position_error_m"] < 0.5  # car1, a second later, has caught up
    aa, ao = min_gaps(out)
    assert aa > 0 and ao > 0
    path = _own_vehicles_scenario(tmp_path, ["car0", "nobody"])
    assert cli.main(["run", str(path), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unknown vehicle ID 'nobody'" in err[0]


@pytest.mark.skipif(not os.environ.get("DISPLAY"), reason="sumo-gui needs a display")
def test_gui_through_traci(tmp_path):
    path = _scenario_with(tmp_path, sumo_args=["--quit-on-end"])
    assert cli.main(["run", str(path), "--gui", "--out", str(tmp_path / "o"), "--no-plots"]) == 0
    assert json.loads((tmp_path / "o" / "summary.json").read_text())["steps"] == 11
