"""Where a long vehicle's body will be (``Surroundings.swings``), held to SUMO itself: a 16 m
bus drives through the lane shift of sumo_nets/rules/shift.net.xml (3.3 m sideways over 3 m,
two bends), and every predicted rectangle is compared with the bus's rectangle by SUMO's own
pose that much later. SUMO turns a vehicle to the line from its back to its front, both on its
lanes; a straight extrapolation of the rectangle (the obstacles' constant-velocity model) is
off by its swing."""

from __future__ import annotations

import math
from pathlib import Path

import libsumo
import numpy as np
import pytest
import shapely

from rect_platoon.core.model import Obstacles
from rect_platoon.sumo_bridge import Surroundings, front_to_centre, sumo_binary

SHIFT = Path(__file__).resolve().parents[1] / "sumo_nets" / "rules" / "shift.net.xml"
STEP_S = 0.1
BUS_M, BUS_W, BUS_MPS = 16.0, 2.55, 11.0


def _rect(row):
    x, y, h, length, width = row
    c, s = math.cos(h), math.sin(h)
    pts = [(x + a * length / 2 * c - b * width / 2 * s, y + a * length / 2 * s + b * width / 2 * c)
           for a, b in ((1, 1), (1, -1), (-1, -1), (-1, 1))]  # fmt: skip
    return shapely.Polygon(pts)


def _bus_run():
    """The bus's rectangle by SUMO's pose after every step, and the swings predicted then."""
    conn = libsumo
    conn.start([sumo_binary(), "-n", str(SHIFT), "--step-length", str(STEP_S), "--no-step-log",
                "--no-warnings"])  # fmt: skip
    try:
        conn.route.add("r", ["W2E"])
        conn.vehicletype.copy("DEFAULT_VEHTYPE", "bus")
        conn.vehicletype.setLength("bus", BUS_M)
        conn.vehicletype.setWidth("bus", BUS_W)
        conn.vehicletype.setMaxSpeed("bus", BUS_MPS)
        conn.vehicle.add("bus", "r", typeID="bus", depart="now", departLane="1",
                         departPos="100", departSpeed="max")  # fmt: skip
        conn.vehicle.setLaneChangeMode("bus", 0)
        surroundings = Surroundings(conn, Obstacles())
        actual, predicted = [], []
        for _ in range(round(8.0 / STEP_S)):
            conn.simulationStep()
            if "bus" not in conn.vehicle.getIDList():
                break
            fx, fy = conn.vehicle.getPosition("bus")
            x, y, h = front_to_centre(fx, fy, conn.vehicle.getAngle("bus"), BUS_M)
            actual.append((float(x), float(y), float(h), BUS_M, BUS_W))
            obs = surroundings.gather({"bus"}, np.array([[x, y, h]]), np.array([100.0]), 0.0)
            predicted.append(surroundings.swings(obs, 1.0, 0.5))
        surroundings.close()
    finally:
        conn.close()
    return np.array(actual), predicted


@pytest.fixture(scope="module")
def bus_run():
    return _bus_run()


def test_a_long_vehicles_swing_is_predicted_as_sumo_moves_it(bus_run):
    """Every prediction 0.5 s and 1 s ahead overlaps SUMO's rectangle of the bus then by at
    least 90 % (intersection over union) and its centre is within 0.2 m, its heading within
    1 degree, through both bends (measured: 0.919, 0.11 m, 0.72 degrees); the rectangle moved
    on straight at the bus's velocity (the obstacles' constant-velocity model) falls to below
    half there (measured: 0.03)."""
    actual, predicted = bus_run
    worst_iou, worst_d, worst_h, straight_worst = 1.0, 0.0, 0.0, 1.0
    n_checked = 0
    for k, (rows, info) in enumerate(predicted):
        for row, (_, _, tau, speed) in zip(rows, info):
            j = k + round(tau / STEP_S)
            if j >= len(actual) or k < 10:  # the first second: the trail is being drawn
                continue
            a, p = _rect(actual[j]), _rect(row)
            worst_iou = min(worst_iou, a.intersection(p).area / a.union(p).area)
            worst_d = max(worst_d, float(np.hypot(*(actual[j][:2] - row[:2]))))
            dh = (actual[j][2] - row[2] + math.pi) % (2 * math.pi) - math.pi
            worst_h = max(worst_h, abs(math.degrees(dh)))
            x, y, h = actual[k][:3]
            straight = (x + speed * tau * math.cos(h), y + speed * tau * math.sin(h), h, BUS_M,
                        BUS_W)  # fmt: skip
            s = _rect(straight)
            straight_worst = min(straight_worst, a.intersection(s).area / a.union(s).area)
            n_checked += 1
    assert n_checked > 60
    assert worst_iou >= 0.9, worst_iou
    assert worst_d <= 0.2, worst_d
    assert worst_h <= 1.0, worst_h
    assert straight_worst < 0.5, straight_worst  # the swing is there to be predicted
