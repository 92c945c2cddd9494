"""The checked-in SUMO networks and scenarios (sumo_nets/), run through real libsumo.

Each test starts one simulation at a time (libsumo holds one per process) and closes it in a
``finally``. The parked-car tests derive the car's rectangle the project's way
(``front_to_centre`` of SUMO's front-bumper pose) and compare it with SUMO's own, independent
description of where the car stands: the lane geometry (sumolib) and the parkingArea/space
attributes in the additional file.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from contextlib import contextmanager
from pathlib import Path

import libsumo
import numpy as np
import pytest
import sumolib
from shapely.geometry import Point, Polygon

from rect_platoon.cosim import COLLISION_ARGS
from rect_platoon.sumo_bridge import front_to_centre

NETS = Path(__file__).resolve().parents[1] / "sumo_nets"
SCENARIO_OPTS = ["--step-length", "0.1", *COLLISION_ARGS, "--no-step-log"]
# the platoon's documented departure (sumo_nets/README.md): 4 cars in a column, fronts 10 m
# apart, leader first
PLATOON_DEPART = {"street": ("2", [40, 30, 20, 10]), "town": ("1", [40, 30, 20, 10])}


def _files(name):
    d = NETS / name
    return d / f"{name}.net.xml", d / f"{name}.add.xml", d / f"{name}.rou.xml"


@contextmanager
def _sumo(*args):
    libsumo.start(["sumo", *map(str, args)])
    try:
        yield libsumo
    finally:
        libsumo.close()


def _scenario(name, *extra):
    net, add, rou = _files(name)
    return _sumo("-n", net, "-a", add, "-r", rou, *SCENARIO_OPTS, *extra)


def _run_until(t_end, on_step=None):
    """Step to t_end; return the set of (collider, victim) collisions seen on the way."""
    seen = set()
    while libsumo.simulation.getTime() < t_end - 1e-9:
        libsumo.simulationStep()
        seen |= {(c.collider, c.victim) for c in libsumo.simulation.getCollisions()}
        if on_step is not None:
            on_step(libsumo.simulation.getTime())
    return seen


def _rectangle(x, y, heading, length, width):
    c, s = math.cos(heading), math.sin(heading)
    hl, hw = length / 2, width / 2
    return Polygon(
        [
            (x + c * a - s * b, y + s * a + c * b)
            for a, b in ((hl, hw), (-hl, hw), (-hl, -hw), (hl, -hw))
        ]
    )


def _angle_diff(a, b):
    return (a - b + math.pi) % (2 * math.pi) - math.pi


# ---------------------------------------------------------------------------- the networks


@pytest.mark.parametrize("net", sorted(NETS.glob("**/*.net.xml")), ids=lambda p: p.parent.name)
def test_every_net_loads(net):
    with _sumo("-n", net, "--no-step-log", "--end", "1") as s:
        s.simulationStep()
        assert s.edge.getIDCount() > 0
        assert s.simulation.getTime() == pytest.approx(1.0)


def test_street_net_has_sidewalks_crossings_and_walking_areas():
    net = sumolib.net.readNet(str(_files("street")[0]), withPedestrianConnections=True)
    street = ["W2C", "C2D", "D2E", "E2D", "D2C", "C2W"]
    for eid in street:
        edge = net.getEdge(eid)
        assert edge.getLaneNumber() == 3
        assert edge.getLane(0).getPermissions() == {"pedestrian"}  # the sidewalk
        for lane in edge.getLanes()[1:]:
            assert lane.allows("passenger") and not lane.allows("pedestrian")
    assert net.getEdge("W2C").getLane(0).getWidth() == pytest.approx(2.0)
    # the street runs west -> east along +x, 400 m
    assert net.getNode("W").getCoord() == pytest.approx((0.0, 0.0))
    assert net.getNode("E").getCoord() == pytest.approx((400.0, 0.0))

    special = net.getEdges(withInternal=True)
    crossings = [e for e in special if e.getFunction() == "crossing"]
    assert {e.getFromNode().getID() for e in crossings} == {"C", "D"}
    # every vehicle lane of the street, both directions, at the crossing's x
    ys = [
        y
        for eid in street
        for lane in net.getEdge(eid).getLanes()[1:]
        for y in (
            lane.getShape()[0][1] - lane.getWidth() / 2,
            lane.getShape()[0][1] + lane.getWidth() / 2,
        )
    ]
    for e in crossings:
        (x0, y0), (x1, y1) = e.getLane(0).getShape()[0], e.getLane(0).getShape()[-1]
        assert x0 == pytest.approx(x1)
        assert x0 == pytest.approx({"C": 200.0, "D": 300.0}[e.getFromNode().getID()])
        assert min(y0, y1) <= min(ys) and max(y0, y1) >= max(ys)
        assert e.getLane(0).getPermissions() == {"pedestrian"}
    walking = {e.getFromNode().getID() for e in special if e.getFunction() == "walkingarea"}
    assert {"C", "D"} <= walking


def test_town_net_and_platoon_route():
    net = sumolib.net.readNet(str(_files("town")[0]), withPedestrianConnections=True)
    root = ET.parse(_files("town")[2]).getroot()
    routes = {r.get("id"): r.get("edges").split() for r in root.iter("route") if r.get("id")}
    route = routes["platoon_route"]
    edges = [net.getEdge(e) for e in route]
    for a, b in zip(edges, edges[1:]):
        assert a.getToNode() == b.getFromNode()
        assert a.getConnections(b), f"no connection {a.getID()} -> {b.getID()}"
    passed = [e.getToNode() for e in edges[:-1]]
    junctions = [n for n in passed if len(n.getIncoming()) >= 3]  # real junctions, not bends
    assert len(junctions) >= 2
    dirs = [a.getConnections(b)[0].getDirection() for a, b in zip(edges, edges[1:])]
    assert {"l", "r"} & set(dirs), dirs
    assert edges[0].getID() == "A0B0" and dirs[0] == "l"  # east along the south street, left
    # sidewalks and crossings at the junctions
    for e in net.getEdges():
        if e.getFunction() == "":  # normal edges (the list holds the pedestrian ones too)
            assert e.getLane(0).getPermissions() == {"pedestrian"}
            assert e.getLane(1).allows("passenger")
    crossing_nodes = {
        e.getFromNode().getID()
        for e in net.getEdges(withInternal=True)
        if e.getFunction() == "crossing"
    }
    assert {n.getID() for n in junctions} <= crossing_nodes
    assert {n.getType() for n in net.getNodes()} == {"priority"}
    # no background traffic on the platoon's first edge, ever (nor on A1A0, which leads there)
    bg = [routes[v.get("route")] for v in root.iter("vehicle") if v.get("type") == "bg_car"]
    assert 30 <= len(bg) <= 60
    assert not any({"A0B0", "A1A0"} & set(e) for e in bg)


@pytest.mark.parametrize("name", ["street", "town"])
def test_platoon_vtype_and_route_defined(name):
    root = ET.parse(_files(name)[2]).getroot()
    vt = {v.get("id"): v.attrib for v in root.iter("vType")}["platoon_car"]
    assert vt["vClass"] == "passenger"
    want = {"length": 5, "width": 1.8, "maxSpeed": 13.9, "accel": 2.6, "decel": 4.5}
    assert {k: float(vt[k]) for k in want} == want
    assert "platoon_route" in {r.get("id") for r in root.iter("route")}
    # no platoon vehicles: the controller adds them
    assert not [v for v in root.iter("vehicle") if v.get("type") == "platoon_car"]


# ---------------------------------------------------------------------------- the scenarios


def test_street_scenario_parked_cars_persons_and_no_collisions():
    parked = [f"parked_{k}" for k in range(5)]
    crossers = [
        "cross_c_0",
        "cross_c_1",
        "cross_c_2",
        "cross_c_3",
        "cross_d_0",
        "cross_d_1",
        "cross_d_2",
    ]
    on_crossing = {}
    seen_persons = set()

    def watch(t):
        for p in libsumo.person.getIDList():
            seen_persons.add(p)
            road = libsumo.person.getRoadID(p)
            if road in (":C_c0", ":D_c0"):
                on_crossing.setdefault(p, [road, t, t])[2] = t

    with _scenario("street", "--end", "150"):
        collisions = _run_until(0.5, watch)
        assert set(parked) <= set(libsumo.vehicle.getIDList())
        assert all(libsumo.vehicle.isStoppedParking(v) for v in parked)
        ids = {
            v
            for pa in libsumo.parkingarea.getIDList()
            for v in libsumo.parkingarea.getVehicleIDs(pa)
        }
        assert ids == set(parked)
        collisions |= _run_until(150.0, watch)
        assert all(libsumo.vehicle.isStoppedParking(v) for v in parked)  # still, at t = 150
        assert collisions == set()
        assert libsumo.simulation.getCollidingVehiclesNumber() == 0
    assert {"walk_n_0", "walk_n_1", "walk_s_0", "walk_s_1"} <= seen_persons
    assert set(on_crossing) == set(crossers)
    assert {road for road, _, _ in on_crossing.values()} == {":C_c0", ":D_c0"}
    for _, t0, t1 in on_crossing.values():
        assert 5.0 <= t0 and t1 <= 45.0  # crossing between about 5 s and 40 s


def test_town_scenario_traffic_parking_and_no_collisions():
    net = sumolib.net.readNet(str(_files("town")[0]))
    departed, on_first_edge, persons = {}, set(), set()

    def watch(t):
        for v in libsumo.simulation.getDepartedIDList():
            departed[v] = t
        if t <= 20.0:
            on_first_edge.update(v for v in libsumo.edge.getLastStepVehicleIDs("A0B0"))
        persons.update(libsumo.person.getIDList())

    with _scenario("town", "--end", "150"):
        collisions = _run_until(0.5, watch)
        parked = sorted(v for v in libsumo.vehicle.getIDList() if v.startswith("parked_"))
        assert len(parked) == 6 and all(libsumo.vehicle.isStoppedParking(v) for v in parked)
        pa_edges = {
            libsumo.parkingarea.getLaneID(pa).rsplit("_", 1)[0]
            for pa in libsumo.parkingarea.getIDList()
            if libsumo.parkingarea.getVehicleIDs(pa)
        }
        assert len(pa_edges & {"A0B0", "B0B1", "B1B2", "B2C2"}) >= 2  # on the platoon's route
        collisions |= _run_until(150.0, watch)
        assert all(libsumo.vehicle.isStoppedParking(v) for v in parked)
        assert collisions == set()
        assert libsumo.simulation.getCollidingVehiclesNumber() == 0
    background = {v: t for v, t in departed.items() if v.startswith("bg_")}
    assert 30 <= len(background) <= 60 and max(background.values()) <= 120.0
    assert on_first_edge <= set(parked)  # only the parked cars: no background traffic
    assert len(persons) >= 3
    assert net.getEdge("A0B0").getLength() > 45.0  # room for the platoon before the parking


@pytest.mark.parametrize("name", ["street", "town"])
def test_platoon_departs_as_documented(name):
    """4 platoon cars at the documented departLane/departPos all depart at once, no collision."""
    lane, positions = PLATOON_DEPART[name]
    with _scenario(name, "--end", "60"):
        for k, pos in enumerate(positions):
            libsumo.vehicle.add(
                f"platoon_{k}",
                "platoon_route",
                typeID="platoon_car",
                depart="0",
                departLane=lane,
                departPos=str(pos),
                departSpeed="0",
            )
        libsumo.simulationStep()
        first = libsumo.route.getEdges("platoon_route")[0]
        for k, pos in enumerate(positions):
            assert libsumo.vehicle.getLaneID(f"platoon_{k}") == f"{first}_{lane}"
            assert libsumo.vehicle.getLanePosition(f"platoon_{k}") == pytest.approx(pos)
        assert _run_until(60.0) == set()


# ---------------------------------------------------------------------------- parked cars


def _parking_areas(add_file):
    return {pa.get("id"): pa for pa in ET.parse(add_file).iter("parkingArea")}


@pytest.mark.parametrize("name", ["street", "town"])
def test_roadside_parked_car_rectangle(name):
    """The rectangle from front_to_centre lies in its parkingArea, parallel to the lane, to the
    right of the lane centre by lane width / 2 + parkingArea width / 2, off the vehicle lane;
    its front bumper at the end of one of the area's (endPos - startPos) / capacity lots."""
    net_file, add_file, _ = _files(name)
    net = sumolib.net.readNet(str(net_file))
    areas = _parking_areas(add_file)
    with _scenario(name, "--end", "5"):
        _run_until(0.5)
        parked = [v for v in libsumo.vehicle.getIDList() if libsumo.vehicle.isStoppedParking(v)]
        assert len(parked) >= 4
        where = {v: pa for pa in areas for v in libsumo.parkingarea.getVehicleIDs(pa)}
        cars = {
            v: (
                libsumo.vehicle.getPosition(v),
                libsumo.vehicle.getAngle(v),
                libsumo.vehicle.getLength(v),
                libsumo.vehicle.getWidth(v),
            )
            for v in parked
        }
    assert set(where) == set(parked)
    for vid, ((fx, fy), angle, length, width) in cars.items():
        assert (length, width) == (5.0, 1.8)
        pa = areas[where[vid]]
        lane = net.getLane(pa.get("lane"))
        shape = lane.getShape()
        start, end, cap = (
            float(pa.get("startPos")),
            float(pa.get("endPos")),
            int(pa.get("roadsideCapacity")),
        )
        pa_width = float(pa.get("width", 3.2))
        x, y, heading = front_to_centre(fx, fy, angle, length)
        car = _rectangle(x, y, heading, length, width)
        # the lane's own direction and right-hand normal there (lanes here are straight)
        p0 = np.array(sumolib.geomhelper.positionAtShapeOffset(shape, start))
        p1 = np.array(sumolib.geomhelper.positionAtShapeOffset(shape, end))
        t = (p1 - p0) / np.linalg.norm(p1 - p0)
        n = np.array([t[1], -t[0]])  # to the right of the driving direction
        assert abs(_angle_diff(heading, math.atan2(t[1], t[0]))) < 1e-9  # parallel, same way
        # laterally: right of the lane centre by lane width / 2 + width / 2 (MSParkingArea)
        rel = np.array([x, y]) - p0
        assert rel @ n == pytest.approx(lane.getWidth() / 2 + pa_width / 2, abs=1e-6)
        # longitudinally: within startPos..endPos, front bumper at the end of a lot
        inner, outer = lane.getWidth() / 2, lane.getWidth() / 2 + pa_width
        area = Polygon([p0 + inner * n, p1 + inner * n, p1 + outer * n, p0 + outer * n])
        assert area.buffer(1e-6).contains(car)
        lots = (np.array([fx, fy]) - p0) @ t / ((end - start) / cap)
        assert lots == pytest.approx(round(lots), abs=1e-6) and 1 <= round(lots) <= cap
        # off the vehicle lane it parks beside, over the sidewalk (lane 0) instead
        lane_area = Polygon([p0 + inner * n, p1 + inner * n, p1 - inner * n, p0 - inner * n])
        assert car.intersection(lane_area).area < 1e-9
        sidewalk = lane.getEdge().getLane(0)
        walk_off = (np.array(sidewalk.getShape()[0]) - p0) @ n
        hw = sidewalk.getWidth() / 2
        strip = Polygon(
            [
                p0 + (walk_off - hw) * n,
                p1 + (walk_off - hw) * n,
                p1 + (walk_off + hw) * n,
                p0 + (walk_off + hw) * n,
            ]
        )
        assert strip.buffer(1e-6).contains(car)


LOT = [  # x, y, angle (deg), length, width of each <space>: a small lot south of the street
    (20.0, -20.0, 0.0, 6.0, 2.5),
    (30.0, -20.0, 30.0, 6.0, 2.5),
    (40.0, -20.0, 90.0, 6.0, 2.5),
    (50.0, -20.0, 180.0, 6.0, 2.5),
    (60.0, -20.0, 270.0, 5.0, 2.0),
    (70.0, -20.0, 135.0, 6.0, 2.5),
]


def test_parking_lot_space_rectangle(tmp_path):
    """Cars parked in <space> lots: SUMO reports the space's x, y as the front bumper and a
    navigation angle of 180 - the space's angle (issue #18141: the documented meaning is the
    navigation angle itself), and draws the lot as a length x width box behind (x, y); the
    rectangle from front_to_centre fills that box from its front end."""
    add = tmp_path / "lot.add.xml"
    spaces = "\n".join(
        f'        <space x="{x}" y="{y}" angle="{a}" length="{ln}" width="{w}"/>'
        for x, y, a, ln, w in LOT
    )
    add.write_text(
        '<additional>\n    <parkingArea id="lot" lane="W2C_1" startPos="20" endPos="40"'
        f' roadsideCapacity="0">\n{spaces}\n    </parkingArea>\n</additional>\n'
    )
    rou = tmp_path / "lot.rou.xml"
    cars = "\n".join(  # one a second: each takes the first free space, in file order
        f'    <vehicle id="lot_{k}" depart="{k}" departPos="stop" departLane="1">'
        '<route edges="W2C"/><stop parkingArea="lot" duration="1000"/></vehicle>'
        for k in range(len(LOT))
    )
    rou.write_text(
        f'<routes>\n    <vType id="DEFAULT_VEHTYPE" length="5" width="1.8"/>\n{cars}\n</routes>\n'
    )
    with _sumo("-n", _files("street")[0], "-a", add, "-r", rou, *SCENARIO_OPTS, "--end", "20"):
        _run_until(len(LOT) + 1)
        got = []
        for k in range(len(LOT)):
            vid = f"lot_{k}"
            assert libsumo.vehicle.isStoppedParking(vid)
            assert libsumo.vehicle.getLaneID(vid) == ""  # off the lane, in the lot
            got.append(
                (
                    libsumo.vehicle.getPosition(vid),
                    libsumo.vehicle.getAngle(vid),
                    libsumo.vehicle.getLength(vid),
                    libsumo.vehicle.getWidth(vid),
                )
            )
        assert list(libsumo.parkingarea.getVehicleIDs("lot")) == [
            f"lot_{k}" for k in range(len(LOT))
        ]
    for ((fx, fy), angle, length, width), (sx, sy, sa, sl, sw) in zip(got, LOT):
        # the front bumper stands on the space's point
        assert (fx, fy) == pytest.approx((sx, sy), abs=1e-9)
        # #18141: getAngle is 180 - the space's angle, i.e. the documented (navigation) heading
        # mirrored in the x axis: they agree only for 90 and 270 (east, west)
        assert angle == pytest.approx((180.0 - sa) % 360.0, abs=1e-9)
        x, y, heading = front_to_centre(fx, fy, angle, length)
        true_heading = math.radians(sa - 90.0)  # counter-clockwise from +x
        assert abs(_angle_diff(heading, true_heading)) < 1e-9
        documented = math.radians(90.0 - sa)  # the angle read as navigation degrees
        assert (abs(_angle_diff(heading, documented)) < 1e-9) == (sa in (90.0, 270.0))
        # centre half a car length behind the space's point
        back = (sx - length / 2 * math.cos(true_heading), sy - length / 2 * math.sin(true_heading))
        assert (x, y) == pytest.approx(back, abs=1e-9)
        # the lot as SUMO draws it (GUIParkingArea): the box [-w/2, w/2] x [0, length] turned
        # counter-clockwise by the angle about (x, y), i.e. behind the car's front
        c, s = math.cos(math.radians(sa)), math.sin(math.radians(sa))
        box = Polygon(
            [
                (sx + c * a - s * b, sy + s * a + c * b)
                for a, b in ((-sw / 2, 0), (sw / 2, 0), (sw / 2, sl), (-sw / 2, sl))
            ]
        )
        car = _rectangle(x, y, heading, length, width)
        assert box.buffer(1e-6).contains(car)
        assert box.exterior.distance(Point(fx, fy)) < 1e-9  # flush with the lot's front end
