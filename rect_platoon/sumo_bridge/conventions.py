"""SUMO's pose conventions and the core's, converted both ways; reading and writing poses.

SUMO's pose of a vehicle is the centre of its FRONT BUMPER and a navigation angle in degrees
(0 = north, +y; clockwise; 90 = east, +x). The core's pose is the rectangle's CENTRE and a
heading in radians counter-clockwise from +x. The conversions live here and only here; their
names say the units. Persons are poses of the same kind (front, compass degrees).
"""

from __future__ import annotations

from collections import deque
from itertools import repeat

import numpy as np

from .api import direct

INVALID_M = -1073741824.0  # SUMO's INVALID_DOUBLE_VALUE, read for a vehicle not in the network
# moveToXY's matchThreshold: how far round the given front SUMO looks for the lane to put the
# vehicle on. With keepRoute=2 the vehicle is placed at the front exactly either way, on the
# lane SUMO scores best, or off-road once the front is more than half the lane's width plus
# half its own off the lane's line (measured: a 1.8 m car on a 3.2 m lane is on it up to
# 2.45 m off, off-road from 2.5 m, at 10 m and 100 m; tests/test_sumo_bridge.py). So a lane
# farther than 10 m could never take it, and SUMO's distance score, capped at a lane width
# (3.2 m), is the same unless no lane within 10 m is that far off. SUMO's default is 100 m,
# and the search scores every lane of every edge within it: four cars in fokr_bs_demo's town
# centre (benchmarks/plugin_step.py's 1200 steps) cost 394-595 us a step to write at 100 m,
# 127-164 at 10 m (SUMO 1.28), with the same poses, lanes and speeds of every vehicle over
# 2000 steps and the same trajectories in every SUMO scenario of scenarios/ and
# benchmarks/traffic.py.
MATCH_THRESHOLD_M = 10.0


def sumo_angle_deg_to_heading_rad(angle_deg):
    """SUMO navigation degrees (0 = +y, clockwise) -> radians counter-clockwise from +x, in
    (-pi, pi]."""
    h = np.pi / 2 - np.radians(angle_deg)
    return np.pi - np.mod(np.pi - h, 2 * np.pi)


def heading_rad_to_sumo_angle_deg(heading_rad):
    """Radians counter-clockwise from +x -> SUMO navigation degrees in [0, 360)."""
    return np.mod(90.0 - np.degrees(heading_rad), 360.0)


def front_to_centre(front_x_m, front_y_m, angle_deg, length_m):
    """SUMO's front-bumper pose -> (centre x_m, centre y_m, heading_rad)."""
    heading = sumo_angle_deg_to_heading_rad(angle_deg)
    return (
        front_x_m - length_m / 2 * np.cos(heading),
        front_y_m - length_m / 2 * np.sin(heading),
        heading,
    )


def centre_to_front(x_m, y_m, heading_rad, length_m):
    """(centre x_m, centre y_m, heading_rad) -> SUMO's (front x_m, front y_m, angle_deg)."""
    return (
        x_m + length_m / 2 * np.cos(heading_rad),
        y_m + length_m / 2 * np.sin(heading_rad),
        heading_rad_to_sumo_angle_deg(heading_rad),
    )


def read_poses(conn, vehicle_ids) -> np.ndarray:
    """Centre poses (n, 3) of SUMO vehicles: x_m, y_m, heading_rad."""
    out = np.empty((len(vehicle_ids), 3))
    for k, vid in enumerate(vehicle_ids):
        fx, fy = conn.vehicle.getPosition(vid)
        out[k] = front_to_centre(fx, fy, conn.vehicle.getAngle(vid), conn.vehicle.getLength(vid))
    return out


def read_sizes(conn, vehicle_ids) -> tuple[np.ndarray, np.ndarray]:
    """Each vehicle's own length_m and width_m."""
    length = np.array([conn.vehicle.getLength(v) for v in vehicle_ids], dtype=float)
    width = np.array([conn.vehicle.getWidth(v) for v in vehicle_ids], dtype=float)
    return length, width


def write_poses(conn, vehicle_ids, q, lengths, errors=None) -> list[str]:
    """Place each vehicle's rectangle at q (n, 3) with moveToXY, exactly (keepRoute=2).

    The angle is always passed explicitly: left to SUMO it takes the nearest lane's angle.
    SUMO looks for the lane to put it on within :data:`MATCH_THRESHOLD_M` of the front. The
    move shows after the next simulationStep. ``errors``:
    exception classes to catch per vehicle (one SUMO no longer has); the IDs that raised them
    are returned.
    """
    q = np.asarray(q, dtype=float).reshape(-1, 3)
    fx, fy, ang = centre_to_front(q[:, 0], q[:, 1], q[:, 2], np.asarray(lengths, dtype=float))
    move = direct(conn.vehicle.moveToXY)
    xs, ys, angles = fx.tolist(), fy.tolist(), ang.tolist()
    reach = repeat(MATCH_THRESHOLD_M)
    # the usual case, every vehicle in one map with positional arguments (libsumo's keyword
    # arguments cost about 1 us a call: the bridge at N = 1000 went from about 7 to 5 ms)
    try:
        deque(map(move, vehicle_ids, repeat(""), repeat(-1), xs, ys, angles, repeat(2), reach), 0)
        return []
    except errors or ():
        pass  # one has gone: again one at a time (moving a vehicle twice to a pose is harmless)
    failed = []
    for vid, x, y, a in zip(vehicle_ids, xs, ys, angles):
        try:
            move(vid, "", -1, x, y, a, 2, MATCH_THRESHOLD_M)
        except errors or ():
            failed.append(vid)
    return failed
