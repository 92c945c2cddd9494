"""The bridge to SUMO: the only module that talks to libsumo or traci.

SUMO's pose of a vehicle is the centre of its FRONT BUMPER and a navigation angle in degrees
(0 = north, +y; clockwise; 90 = east, +x). The core's pose is the rectangle's CENTRE and a
heading in radians counter-clockwise from +x. The conversions live here and only here; their
names say the units.

This first piece holds the conversions and the pose round trip through a live connection
(libsumo or traci: both expose the same ``vehicle`` API). The plug-in controller object and the
obstacle gathering of the co-simulation issue build on it.
"""

from __future__ import annotations

import numpy as np


def sumo_angle_deg_to_heading_rad(angle_deg):
    """SUMO navigation degrees (0 = +y, clockwise) -> radians counter-clockwise from +x."""
    return np.pi / 2 - np.radians(angle_deg)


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


def write_poses(conn, vehicle_ids, q, lengths) -> None:
    """Place each vehicle's rectangle at q (n, 3) with moveToXY, exactly (keepRoute=2).

    The angle is always passed explicitly: left to SUMO it takes the nearest lane's angle.
    The move shows after the next simulationStep.
    """
    for vid, (x, y, h), length in zip(vehicle_ids, q, lengths):
        fx, fy, ang = centre_to_front(x, y, h, length)
        conn.vehicle.moveToXY(vid, "", -1, float(fx), float(fy), angle=float(ang), keepRoute=2)
