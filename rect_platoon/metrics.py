"""Run metrics: gaps of the pairs that can touch, formation time, tracking errors."""

from __future__ import annotations

import numpy as np

from .core.geometry import rect_circle_distance, rect_rect_distance
from .core.model import Agents, Obstacles
from .core.neighbours import neighbour_pairs
from .core.potentials import wrap_angle

FORMATION_POSITION_TOL_M = 0.5
FORMATION_HEADING_TOL_RAD = 0.1


def pair_gaps(q: np.ndarray, agents: Agents):
    """Signed gaps (i, j, d), i < j, of the agent pairs that can touch: centres within two
    half-diagonals (a k-d tree search; every other pair is apart)."""
    r = agents.half_diagonal_m
    i, j, _ = neighbour_pairs(q[:, :2], 2 * float(r.max(initial=0.0)) + 1e-9)
    L, W = agents.length_m, agents.width_m
    d = rect_rect_distance(
        q[i, 0], q[i, 1], q[i, 2], L[i], W[i], q[j, 0], q[j, 1], q[j, 2], L[j], W[j]
    ).dist
    return i, j, d


def obstacle_gaps(q: np.ndarray, agents: Agents, obstacles: Obstacles):
    """Signed gaps (n, M + K) of every agent to every rectangle, then every circle, and ids."""
    cols = [
        rect_rect_distance(q[:, 0], q[:, 1], q[:, 2], agents.length_m, agents.width_m, *o).dist
        for o in obstacles.rects
    ]
    cols += [
        rect_circle_distance(q[:, 0], q[:, 1], q[:, 2], agents.length_m, agents.width_m, *c).dist
        for c in obstacles.circles
    ]
    gaps = np.column_stack(cols) if cols else np.zeros((agents.n, 0))
    return gaps, obstacles.rect_ids + obstacles.circle_ids


def formation_errors(q: np.ndarray, q_form: np.ndarray):
    """Position error (m) and wrapped heading error (rad) of every agent against q_if."""
    pos = np.hypot(q[:, 0] - q_form[:, 0], q[:, 1] - q_form[:, 1])
    head = np.abs(wrap_angle(q[:, 2] - q_form[:, 2]))
    return pos, head


class FormationClock:
    """Formation time: from when every agent is within tolerance of q_if and stays there."""

    def __init__(
        self, position_tol_m=FORMATION_POSITION_TOL_M, heading_tol_rad=FORMATION_HEADING_TOL_RAD
    ):
        self.position_tol_m = position_tol_m
        self.heading_tol_rad = heading_tol_rad
        self.formed_since: float | None = None

    def update(self, t: float, q: np.ndarray, q_form: np.ndarray) -> None:
        pos, head = formation_errors(q, q_form)
        ok = bool(np.all(pos <= self.position_tol_m) and np.all(head <= self.heading_tol_rad))
        if not ok:
            self.formed_since = None
        elif self.formed_since is None:
            self.formed_since = t
