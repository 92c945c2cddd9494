"""Random valid layouts: initial agent poses and obstacles, by rejection sampling.

Valid by construction: every agent's rectangle and every obstacle lies wholly inside its
area (every corner; a circle's whole disc), no two overlap, and each keeps ``min_gap_m`` from
what was placed before it (agents from agents and obstacles; obstacles from obstacles). The
gaps are the project's exact signed distances (:mod:`rect_platoon.core.geometry`); the tests
check the result with shapely.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.geometry import rect_circle_distance, rect_rect_distance


class LayoutError(ValueError):
    """No valid layout was found within the allowed number of tries."""


def _corners(x, y, phi, length, width) -> np.ndarray:
    c, s = math.cos(phi), math.sin(phi)
    hl, hw = length / 2, width / 2
    return np.array(
        [
            [x + sb * hl * c - sa * hw * s, y + sb * hl * s + sa * hw * c]
            for sb, sa in ((1, 1), (1, -1), (-1, -1), (-1, 1))
        ]
    )


def _rect_inside(area, x, y, phi, length, width) -> bool:
    p = _corners(x, y, phi, length, width)
    return bool(
        p[:, 0].min() >= area[0]
        and p[:, 0].max() <= area[1]
        and p[:, 1].min() >= area[2]
        and p[:, 1].max() <= area[3]
    )


def _gap_to_obstacles(x, y, phi, length, width, obstacles) -> float:
    """Least signed gap of one rectangle to scenario-style obstacle tables."""
    g = math.inf
    for o in obstacles:
        if o["kind"] == "rect":
            d = rect_rect_distance(
                x,
                y,
                phi,
                length,
                width,
                o["x_m"],
                o["y_m"],
                o.get("heading_rad", 0.0),
                o["length_m"],
                o["width_m"],
            ).dist
        else:
            c = (o["x_m"], o["y_m"], o["radius_m"])
            d = rect_circle_distance(x, y, phi, length, width, *c).dist
        g = min(g, float(d))
    return g


def random_poses(
    rng: np.random.Generator,
    n: int,
    length_m,
    width_m,
    area_m,
    min_gap_m: float = 0.5,
    heading_rad=(-math.pi, math.pi),
    obstacles=(),
    max_tries: int = 2000,
) -> list[list[float]]:
    """``n`` poses ``[x_m, y_m, heading_rad]`` inside ``area_m`` = (x_min, x_max, y_min, y_max),
    each rectangle at least ``min_gap_m`` from every other and from every obstacle."""
    lengths = np.broadcast_to(np.asarray(length_m, dtype=float), (n,))
    widths = np.broadcast_to(np.asarray(width_m, dtype=float), (n,))
    placed: list[list[float]] = []
    for k in range(n):
        L, W = float(lengths[k]), float(widths[k])
        for _ in range(max_tries):
            x = float(rng.uniform(area_m[0], area_m[1]))
            y = float(rng.uniform(area_m[2], area_m[3]))
            phi = float(rng.uniform(heading_rad[0], heading_rad[1]))
            if not _rect_inside(area_m, x, y, phi, L, W):
                continue
            if placed:
                q = np.asarray(placed)
                d = rect_rect_distance(
                    x, y, phi, L, W, q[:, 0], q[:, 1], q[:, 2], lengths[:k], widths[:k]
                ).dist
                if float(np.min(d)) < min_gap_m:
                    continue
            if _gap_to_obstacles(x, y, phi, L, W, obstacles) < min_gap_m:
                continue
            placed.append([x, y, phi])
            break
        else:
            raise LayoutError(
                f"layout: no room for agent {k} of {n} in area {list(area_m)} with gap "
                f"{min_gap_m} m after {max_tries} tries"
            )
    return placed


def random_obstacles(
    rng: np.random.Generator,
    count,
    area_m,
    rect_length_m=(1.0, 8.0),
    rect_width_m=(1.0, 8.0),
    circle_radius_m=(0.5, 4.0),
    circle_share: float = 0.5,
    min_gap_m: float = 2.0,
    max_tries: int = 2000,
) -> list[dict]:
    """A random number (``count`` = (low, high)) of rect and circle obstacles inside
    ``area_m``, each at least ``min_gap_m`` from the others, as scenario ``[[obstacles]]``."""
    n = int(rng.integers(count[0], count[1] + 1))
    out: list[dict] = []
    for k in range(n):
        for _ in range(max_tries):
            if rng.uniform() < circle_share:
                r = float(rng.uniform(*circle_radius_m))
                if area_m[1] - area_m[0] <= 2 * r or area_m[3] - area_m[2] <= 2 * r:
                    continue  # this disc does not fit
                x = float(rng.uniform(area_m[0] + r, area_m[1] - r))
                y = float(rng.uniform(area_m[2] + r, area_m[3] - r))
                o = {"id": f"circle{k}", "kind": "circle", "x_m": x, "y_m": y, "radius_m": r}
                gap = _circle_gap(o, out, min_gap_m)
            else:
                L = float(rng.uniform(*rect_length_m))
                W = float(rng.uniform(*rect_width_m))
                x = float(rng.uniform(area_m[0], area_m[1]))
                y = float(rng.uniform(area_m[2], area_m[3]))
                phi = float(rng.uniform(-math.pi, math.pi))
                if not _rect_inside(area_m, x, y, phi, L, W):
                    continue
                o = {
                    "id": f"rect{k}",
                    "kind": "rect",
                    "x_m": x,
                    "y_m": y,
                    "heading_rad": phi,
                    "length_m": L,
                    "width_m": W,
                }
                gap = _gap_to_obstacles(x, y, phi, L, W, out)
            if gap >= min_gap_m:
                out.append(o)
                break
        else:
            raise LayoutError(
                f"layout: no room for obstacle {k} of {n} in area {list(area_m)} after "
                f"{max_tries} tries"
            )
    return out


def _circle_gap(c: dict, obstacles: list[dict], min_gap_m: float) -> float:
    g = math.inf
    for o in obstacles:
        if o["kind"] == "circle":
            d = math.hypot(c["x_m"] - o["x_m"], c["y_m"] - o["y_m"]) - c["radius_m"] - o["radius_m"]
        else:
            d = float(
                rect_circle_distance(
                    o["x_m"],
                    o["y_m"],
                    o["heading_rad"],
                    o["length_m"],
                    o["width_m"],
                    c["x_m"],
                    c["y_m"],
                    c["radius_m"],
                ).dist
            )
        g = min(g, d)
    return g
