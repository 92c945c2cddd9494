"""The SUMO pose conventions, converted and round-tripped through real SUMO (libsumo, traci)."""

from __future__ import annotations

import importlib
from pathlib import Path

import numpy as np
import pytest

from rect_platoon.sumo_bridge import (
    centre_to_front,
    front_to_centre,
    heading_rad_to_sumo_angle_deg,
    read_poses,
    read_sizes,
    sumo_angle_deg_to_heading_rad,
    write_poses,
)


def close(conn):
    """Remove the vehicles before closing: libsumo 1.28 segfaults on the next start in this
    process if a vehicle was off-road at close (see Platoon.close)."""
    for vid in conn.vehicle.getIDList():
        conn.vehicle.remove(vid)
    conn.simulationStep()
    conn.close()


NET = Path(__file__).resolve().parents[1] / "sumo_nets" / "open_area" / "open_area.net.xml"


def test_compass_conventions():
    # SUMO: 0 = north (+y), 90 = east (+x), clockwise
    assert sumo_angle_deg_to_heading_rad(90.0) == pytest.approx(0.0)
    assert sumo_angle_deg_to_heading_rad(0.0) == pytest.approx(np.pi / 2)
    assert sumo_angle_deg_to_heading_rad(180.0) == pytest.approx(-np.pi / 2)
    assert heading_rad_to_sumo_angle_deg(np.pi) == pytest.approx(270.0)
    assert heading_rad_to_sumo_angle_deg(-np.pi / 2) == pytest.approx(180.0)


def test_front_and_centre_are_inverse():
    rng = np.random.default_rng(0)
    x, y, h, L = (
        rng.uniform(-50, 50, 100),
        rng.uniform(-50, 50, 100),
        rng.uniform(-7, 7, 100),
        rng.uniform(1, 20, 100),
    )
    fx, fy, ang = centre_to_front(x, y, h, L)
    cx, cy, ch = front_to_centre(fx, fy, ang, L)
    assert np.allclose(cx, x) and np.allclose(cy, y)
    assert np.allclose(np.mod(ch - h + np.pi, 2 * np.pi) - np.pi, 0.0)
    # the front lies half a length ahead of the centre along the heading
    assert np.allclose(np.hypot(fx - x, fy - y), L / 2)


def _start(conn, label):
    conn.start(
        ["sumo", "-n", str(NET), "--no-step-log", "--no-warnings", "--step-length", "0.1"],
        **({"label": label} if label else {}),
    )
    conn.route.add("r", ["WE"])
    conn.vehicletype.copy("DEFAULT_VEHTYPE", "agent")
    conn.vehicletype.setLength("agent", 3.0)
    conn.vehicletype.setWidth("agent", 1.0)
    for k in range(3):
        conn.vehicle.add(f"a{k}", "r", typeID="agent", departPos=str(20 + 10 * k))
    conn.simulationStep()  # depart onto the lane first (placing off-road earlier crashes SUMO)


@pytest.mark.parametrize("api", ["libsumo", "traci"])
def test_pose_round_trip_through_sumo(api):
    conn = importlib.import_module(api)  # both come with the test extras: no skipping
    _start(conn, "roundtrip" if api == "traci" else None)
    try:
        ids = ["a0", "a1", "a2"]
        length, width = read_sizes(conn, ids)
        assert np.allclose(length, 3.0) and np.allclose(width, 1.0)
        # on the road (the lane runs along y = -301.6) and off it, any heading
        q = np.array([[10.0, -301.6, 0.3], [-30.0, 80.0, 2.5], [60.0, -12.0, -1.9]])
        for _ in range(3):  # moved every step: off-road vehicles vanish otherwise
            write_poses(conn, ids, q, length)
            conn.simulationStep()
            back = read_poses(conn, ids)
            assert np.allclose(back[:, :2], q[:, :2], atol=1e-6)
            assert np.allclose(
                np.mod(back[:, 2] - q[:, 2] + np.pi, 2 * np.pi) - np.pi, 0, atol=1e-6
            )
            q = q + np.array([0.5, 0.2, 0.05])
    finally:
        close(conn)


@pytest.mark.parametrize("api", ["libsumo", "traci"])
def test_write_poses_puts_vehicles_on_the_lanes_sumos_default_search_does(api):
    # write_poses searches MATCH_THRESHOLD_M (10 m) round the front, not SUMO's 100 m: the
    # same lane, or off-road, as the default gives, on the lane and off it (with keepRoute=2
    # SUMO takes a vehicle off the road once its front is more than half the lane's width
    # plus half its own off the lane's line, whatever the search radius)
    from rect_platoon.sumo_bridge.conventions import MATCH_THRESHOLD_M

    conn = importlib.import_module(api)
    _start(conn, "threshold" if api == "traci" else None)
    try:
        off = np.array([0.0, 1.5, 2.4, 2.6, 5.0, 15.0, 60.0])  # the lane: y = -301.6, east
        assert MATCH_THRESHOLD_M < off.max()
        ids = [f"b{k}" for k in range(2 * len(off))]
        for k, vid in enumerate(ids):
            conn.vehicle.add(vid, "r", typeID="agent", departPos=str(60 + 4 * k))
        conn.simulationStep()
        length, width = read_sizes(conn, ids)
        edge = (conn.lane.getWidth("WE_0") + width[0]) / 2  # 2.1 m
        x = np.arange(len(off)) * 20.0 - 200.0
        q = np.column_stack([x, -301.6 + off, np.zeros(len(off))])
        ours, theirs = ids[: len(off)], ids[len(off) :]
        for _ in range(2):
            write_poses(conn, ours, q, length[: len(off)])
            for vid, (fx, fy) in zip(theirs, q[:, :2] + [[1.5 + 4.0, 0.0]] * len(off)):
                conn.vehicle.moveToXY(vid, "", -1, float(fx), float(fy), 90.0, 2)  # 100 m
            conn.simulationStep()
        lanes = [conn.vehicle.getLaneID(v) for v in ours]
        assert lanes == [conn.vehicle.getLaneID(v) for v in theirs]
        assert lanes == ["WE_0" if o < edge else "" for o in off]
        assert np.allclose(read_poses(conn, ours)[:, :2], q[:, :2], atol=1e-6)  # exactly there
    finally:
        close(conn)


@pytest.mark.parametrize("api", ["libsumo", "traci"])
def test_write_poses_moves_the_rest_when_one_has_gone(api):
    # write_poses moves every vehicle in one pass; when one SUMO no longer has raises, it
    # goes one at a time: the gone one is returned, every other one is placed all the same
    conn = importlib.import_module(api)
    _start(conn, "gone" if api == "traci" else None)
    try:
        ids = ["a0", "a1", "a2"]
        length, _ = read_sizes(conn, ids)
        conn.vehicle.remove("a1")
        conn.simulationStep()
        q = np.array([[-30.0, 80.0, 2.5], [0.0, 0.0, 0.0], [60.0, -12.0, -1.9]])
        failed = write_poses(conn, ids, q, length, errors=(conn.TraCIException,))
        assert failed == ["a1"]
        conn.simulationStep()
        back = read_poses(conn, ["a0", "a2"])
        assert np.allclose(back[:, :2], q[[0, 2], :2], atol=1e-6)
        with pytest.raises(conn.TraCIException):  # without errors to catch, it raises
            write_poses(conn, ids, q, length)
    finally:
        close(conn)


def test_direct_calls_are_libsumos_own_and_leave_wrapped_ones_alone():
    # api.direct gives the compiled function behind libsumo's pass-through wrappers, which
    # answers as the wrapper does, raises as it does (a vehicle SUMO does not have) and moves
    # as it does; traci's methods and a wrapper the user put in libsumo's place (one that
    # counts calls, as benchmarks/plugin_step.py does) are left as they are
    import libsumo
    import traci

    from rect_platoon.sumo_bridge.api import direct

    _start(libsumo, None)
    try:
        vehicle = libsumo.vehicle
        get_position, get_angle = direct(vehicle.getPosition), direct(vehicle.getAngle)
        move = direct(vehicle.moveToXY)
        assert {type(f).__name__ for f in (get_position, get_angle, move)} == {
            "builtin_function_or_method"
        }
        for vid in ("a0", "a1", "a2"):
            assert get_position(vid) == vehicle.getPosition(vid)
            assert get_angle(vid) == vehicle.getAngle(vid)
        with pytest.raises(libsumo.TraCIException):
            get_position("nobody")
        move("a1", "", -1, -30.0, 80.0, 200.0, 2)
        libsumo.simulationStep()
        assert vehicle.getPosition("a1") == pytest.approx((-30.0, 80.0))
        assert vehicle.getAngle("a1") == pytest.approx(200.0)

        calls = []

        def counted(*args):
            calls.append(args)
            return get_position(*args)

        assert direct(counted) is counted
        assert direct(traci.vehicle.getPosition) == traci.vehicle.getPosition
        assert direct(len) is len
    finally:
        close(libsumo)


SUMO_APIS = {"libsumo", "traci"}


def _sumo_api_uses(path: Path) -> list[str]:
    """Where a source file reaches libsumo or traci: imports of either (``import``,
    ``from ... import``, ``importlib.import_module``, ``__import__``) and ``sys.modules``
    look-ups of their names."""
    import ast

    found = []
    for node in ast.walk(ast.parse(path.read_text())):
        names: list[str] = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names = [node.module]
        elif isinstance(node, ast.Call) and node.args and isinstance(node.args[0], ast.Constant):
            f = node.func
            fname = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", "")
            on_modules = isinstance(f, ast.Attribute) and ast.unparse(f.value) == "sys.modules"
            if fname in ("import_module", "__import__") or (on_modules and fname == "get"):
                names = [str(node.args[0].value)]
        elif isinstance(node, ast.Subscript) and ast.unparse(node.value) == "sys.modules":
            if isinstance(node.slice, ast.Constant):
                names = [str(node.slice.value)]
        found += [f"{path.name}:{node.lineno}: {n}" for n in names if n.split(".")[0] in SUMO_APIS]
    return found


def test_only_the_api_module_imports_libsumo_or_traci():
    package = Path(__file__).resolve().parents[1] / "rect_platoon"
    api = package / "sumo_bridge" / "api.py"
    assert len(_sumo_api_uses(api)) >= 3  # the check sees the api module's own uses
    others = [u for p in sorted(package.rglob("*.py")) if p != api for u in _sumo_api_uses(p)]
    assert others == []


def test_safe_speed_stops_within_the_gap():
    # Krauss's safe speed: drive tau at v, then brake at b; with a leader that brakes as
    # hard from v_l, the gap is never used up (checked by integrating both stops)
    from rect_platoon.sumo_bridge.route import safe_speed

    rng = np.random.default_rng(0)
    for _ in range(500):
        gap, vl = rng.uniform(0, 60), rng.uniform(0, 20)
        tau, b = rng.uniform(0.05, 1.5), rng.uniform(1.0, 9.0)
        v = float(safe_speed(gap, vl, tau, b))
        own = v * tau + v * v / (2 * b)
        leader = vl * vl / (2 * b)
        assert own <= gap + leader + 1e-9
        assert abs(own - (gap + leader)) < 1e-6  # the largest such speed
    assert float(safe_speed(0.0, 0.0, 0.1, 4.5)) == 0.0


def test_safe_speed_on_floats_and_arrays_agree():
    # one car's speeds go through plain floats (math), several through numpy: the same values
    from rect_platoon.sumo_bridge.route import safe_speed

    rng = np.random.default_rng(1)
    gap, vl = rng.uniform(-5, 60, 200), rng.uniform(-1, 20, 200)
    tau, b = rng.uniform(0.05, 1.5, 200), rng.uniform(1.0, 9.0, 200)
    many = safe_speed(gap, vl, tau, b)
    one = [
        safe_speed(float(g), float(w), float(t), float(d)) for g, w, t, d in zip(gap, vl, tau, b)
    ]
    assert np.array_equal(many, np.array(one))


def _swing_case(bus_front, bus_speed, speed_mps=8.0):
    """One car's slot on a straight road along +x (its reference's centre at x = 0), and a
    16 m bus's body predicted 1.5 s ahead 14-30 m ahead, its right side at y = 1.0 (within
    the lane's band: half the car's width plus 0.5 m); the bus's front now at ``bus_front``,
    driving at ``bus_speed``. Returns how far ahead the slot must stop (30 m: not at all)."""
    from rect_platoon.core.formations import Formation, PathFormation
    from rect_platoon.sumo_bridge.route import YieldingReference

    f = PathFormation(Formation("column", 1), [(-100.0, 0.0), (200.0, 0.0)], speed_mps,
                      start_m=100.0)  # fmt: skip
    road = YieldingReference(f)
    ref, _ = f.reference(0.0)
    rows = np.array([[22.0, 2.3, 0.0, 16.0, 2.55]])
    info = np.array([[bus_front[0], bus_front[1], 1.5, bus_speed]])
    out = road._swing_blocks(
        0.0, f, ref, (rows, info), np.array([0]), *f.arcs_m(0.0), np.array([4.5]),
        np.array([1.8]), 30.0, np.array([0.8 * 4.5]), ref[[0]],
    )  # fmt: skip
    return float(out[0])


def test_swing_rule_which_buses_hold_a_car_back():
    """The slot stops short of where a bus's body will cut into its lane when the bus is ahead
    of the car, or overtakes it in the next lane; not for a faster one behind in its own lane
    (it follows), not for a slower one behind in the next lane, and not when the car could
    no longer stop short of that place."""
    blocked = _swing_case((10.0, 3.2), 11.0)  # overtaking in the next lane
    assert 12.0 < blocked < 14.0  # before the body's near end at 14 m
    assert _swing_case((30.0, 3.2), 5.0) == blocked  # ahead in the next lane, slower
    assert _swing_case((-10.0, 0.0), 11.0) == 30.0  # behind in the car's own lane, faster
    assert _swing_case((-10.0, 3.2), 5.0) == 30.0  # behind in the next lane, slower
    assert _swing_case((10.0, 3.2), 11.0, speed_mps=14.0) == 30.0  # too fast to stop short
