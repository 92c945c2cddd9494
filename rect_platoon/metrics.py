"""Run metrics: gaps over all pairs, formation time, tracking errors."""

from __future__ import annotations

import numpy as np

from .core.geometry import rect_circle_distance, rect_rect_distance
from .core.model import Agents, Obstacles
from .core.potentials import wrap_angle

FORMATION_POSITION_TOL_M = 0.5
FORMATION_HEADING_TOL_RAD = 0.1


def min_gaps(q: np.ndarray, agents: Agents, obstacles: Obstacles):
    """Each agent's least gap to any other agent and to any obstacle (inf where none)."""
    n = agents.n
    agent_gap = np.full(n, np.inf)
    obstacle_gap = np.full(n, np.inf)
    i, j = np.triu_indices(n, k=1)
    if i.size:
        d = rect_rect_distance(
            q[i, 0],
            q[i, 1],
            q[i, 2],
            agents.length_m[i],
            agents.width_m[i],
            q[j, 0],
            q[j, 1],
            q[j, 2],
            agents.length_m[j],
            agents.width_m[j],
        ).dist
        np.minimum.at(agent_gap, i, d)
        np.minimum.at(agent_gap, j, d)
    for o in obstacles.rects:
        d = rect_rect_distance(q[:, 0], q[:, 1], q[:, 2], agents.length_m, agents.width_m, *o).dist
        obstacle_gap = np.minimum(obstacle_gap, d)
    for c in obstacles.circles:
        d = rect_circle_distance(
            q[:, 0], q[:, 1], q[:, 2], agents.length_m, agents.width_m, *c
        ).dist
        obstacle_gap = np.minimum(obstacle_gap, d)
    return agent_gap, obstacle_gap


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
