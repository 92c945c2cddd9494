"""The road rules a road-following Platoon keeps, one test a rule, with real SUMO (libsumo).

Each test drives four cars (4.5 m x 1.8 m, accel 2.6, decel 4.5, maxSpeed 10) in a column, 10 m
apart, as ``Platoon(conn, path_formation_for(... column of 4, 8 m/s ...), vehicles=[...])`` on a
network of sumo_nets/rules/, and judges the run only from SUMO's own poses after every step
(tests/road_probe.py: the scenarios, the record and every measure). Every test also asserts
no SUMO collision involving a controlled car and a positive shapely gap between the cars and to
everything else.

The same checks on SUMO's own drivers (no Platoon) are the baseline
(``python tests/road_probe.py sumo``); :func:`test_probe_tells_sumo_drivers_rules_apart`
holds the probe to what SUMO's drivers do, so a measure that cannot fail, or always fails,
shows up there.
"""

from __future__ import annotations

import road_probe as rp


def _assert_rules(rule, tmp_path):
    rec, checks = rp.probe(rule, "platoon", tmp_path)
    failed = [c for c in checks if not c.ok]
    text = "\n".join(map(str, checks))
    assert not failed, f"{rule}: {len(failed)} of {len(checks)} checks failed\n{text}"


def test_yellow_catches_the_column_half_across(tmp_path):
    """The signal turns yellow when the leader's front is 1 m past the stop line: cars that can
    still stop (after one step at their decel) stay before the line until green, nobody enters
    on red, the leader clears the junction within 6 s, nobody stands in the junction, and after
    green the four are across and a column again (gaps within 5 m of the formation's)."""
    _assert_rules("yellow", tmp_path)


def test_pedestrians_on_the_exit_crossing(tmp_path):
    """Right turn S2C -> C2E on its green ('g') while persons walk on the E arm's crossing
    (green for them too): no car enters the junction while a person is on that crossing, none
    stands inside it, none comes within 0.5 m of a person, and all four are through by the end."""
    _assert_rules("pedestrians", tmp_path)


def test_queue_beyond_the_junction(tmp_path):
    """Both exit lanes hold stopped cars (the nearest rear 2 m after the junction) for 25 s on a
    green light: no car enters or is inside the junction while there is no room for it, none
    stands inside, and all four are across once the queue has gone."""
    _assert_rules("queue", tmp_path)


def test_end_of_route(tmp_path):
    """The route ends at the end of C2E's lane: braking (0.5 s windows along the route) within
    the vType's decel + 10 %, no front past the lane's end, all four arrive (SUMO's arrived
    list, not removed), and SUMO warns of no emergency braking by them."""
    _assert_rules("end", tmp_path)


def test_the_route_ends_at_a_parking_area(tmp_path):
    """Each car has a stop in a parking area 60-100 m along the route's last lane: the column
    ends its route before the area, the cars are handed back, and SUMO parks all four in it
    (braking within decel + 10 %, no emergency braking). (Measured before: the cars, moved
    through the area, counted as parked in SUMO and were driven on to the lane's end, where
    SUMO kept them standing on the lane.)"""
    _assert_rules("parking", tmp_path)


def test_lane_shift_is_driven_like_a_car(tmp_path):
    """The lane moves 3.3 m sideways over 3 m: the rear axle's path curves no more than
    tan(35 deg) / 2.7 m (+ 5 %) and slips no more than 5 deg above 0.5 m/s; all four get past."""
    _assert_rules("shift", tmp_path)


def test_double_parked_car(tmp_path):
    """A car stands on the platoon's lane (a stop on the lane, not parking): the column passes
    it or waits behind it (the leader comes within 15 m), without overlap, with slip <= 5 deg
    above 0.5 m/s and without reversing."""
    _assert_rules("double_parked", tmp_path)


# which checks SUMO 1.28's own drivers fail (seed 42), and why: see the module docstring of
# road_probe and sumo_nets/README.md ("rules")
def test_giving_way_on_a_minor_road(tmp_path):
    """The column crosses a major road from a minor one while SUMO's cars stream along it (one
    every 3 s at 13.89 m/s for 24 s): a post-encroachment time of at least 1 s with every
    major-road car, none made to brake harder than half its decel, none stands inside, and all
    four are across once the road is free. (Measured: with no gap acceptance, 11 steps
    together in the junction and a major-road car braking at 4.5 m/s2; with a bare 1 s gap
    after a foe's conflict point, braking at 4.48 m/s2.)"""
    _assert_rules("yield", tmp_path)


def test_a_bus_overtakes_through_a_bend(tmp_path):
    """A 16 m bus (11 m/s) overtakes the column in the next lane through the lane shift: past
    the second bend its body cuts about 0.5 m into the column's lane (SUMO's own poses). No
    car is where the body cuts, at any time (shapely gap > 0 to everything), and all four get
    past. (Measured without the swing prediction, ``Surroundings.swings``: overlaps for the
    bus departing 20-60 m from the start, this test's 30 m among them.)"""
    _assert_rules("bus", tmp_path)


SUMO_FAILS = {
    # SUMO's leader drives on at 8 m/s and arrives; its followers do not re-form a column
    "yellow": {"a column again at the end (gaps within 5 m of the spacing)"},
    # SUMO's right-turner pulls into the junction and waits at the crossing inside it
    "pedestrians": {
        "no car enters the junction while a person is on the exit crossing",
        "no car stands with its front inside a junction",
        "no car within 0.5 m of a person",
    },
    "queue": set(),
    "end": set(),
    "parking": set(),
    # SUMO turns its cars to the lane's angle (the kink) and changes lanes by a sideways jump
    "shift": {"rear-axle slip <= 5 deg above 0.5 m/s"},
    "double_parked": {"rear-axle slip <= 5 deg above 0.5 m/s"},
    # SUMO's own minor-road drivers keep the post-encroachment time (1.30 s here)
    "yield": set(),
    # SUMO's own drivers do not keep out of the bus's body (other lane); the lane shift's kink
    "bus": {"least gap to everything else > 0", "rear-axle slip <= 5 deg above 0.5 m/s"},
}


def test_probe_tells_sumo_drivers_rules_apart(tmp_path):
    """The probe on SUMO's own drivers: it finds what they do keep (stopping at yellow, no room
    after a junction, arriving at the route's end) and what they do not (standing in the
    junction at a crossing, slip at a lane's kink and at a lane change)."""
    got = {}
    for rule in rp.RULES:
        _, checks = rp.probe(rule, "sumo", tmp_path)
        got[rule] = {c.name for c in checks if not c.ok}  # set-up checks included: they pass
    assert got == SUMO_FAILS
