"""Run records: trajectories.csv, obstacles.csv and summary.json, written as the run goes.

Column schema (units in the names; angles in radians, counter-clockwise from +x; positions are
rectangle centres):

trajectories.csv: time_s, agent_id, x_m, y_m, heading_rad, length_m, width_m,
    ref_x_m, ref_y_m, ref_heading_rad (q_id, the reference tracked now),
    form_x_m, form_y_m, form_heading_rad (q_if, the formation reference),
    mode (tracking / escaping / yielding), min_agent_gap_m, min_obstacle_gap_m
    (the agent's least gap to the other agents in range, its communication range or theirs,
    and to the obstacles within its sensing range, at that time; empty when there is none:
    anything farther is at least R_i - r_i - r_max, nu_i - r_i away).
obstacles.csv: time_s, obstacle_id, kind (rect or circle), x_m, y_m, heading_rad, length_m,
    width_m, radius_m (empty where the kind has none), source.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

TRAJECTORY_COLUMNS = (
    "time_s",
    "agent_id",
    "x_m",
    "y_m",
    "heading_rad",
    "length_m",
    "width_m",
    "ref_x_m",
    "ref_y_m",
    "ref_heading_rad",
    "form_x_m",
    "form_y_m",
    "form_heading_rad",
    "mode",
    "min_agent_gap_m",
    "min_obstacle_gap_m",
)
OBSTACLE_COLUMNS = (
    "time_s",
    "obstacle_id",
    "kind",
    "x_m",
    "y_m",
    "heading_rad",
    "length_m",
    "width_m",
    "radius_m",
    "source",
)


def _num(v) -> str:
    v = float(v)
    return "" if not np.isfinite(v) else repr(round(v, 9))


class Recorder:
    """Writes one row per agent (and per obstacle) per recorded step, flushed every step."""

    def __init__(self, out_dir, agent_ids=()):
        self.out_dir = Path(out_dir)
        self.out_dir.mkdir(parents=True, exist_ok=True)
        self.agent_ids = list(agent_ids)
        self._traj_f = open(self.out_dir / "trajectories.csv", "w", newline="")
        self._obs_f = open(self.out_dir / "obstacles.csv", "w", newline="")
        self._traj = csv.writer(self._traj_f)
        self._obs = csv.writer(self._obs_f)
        self._traj.writerow(TRAJECTORY_COLUMNS)
        self._obs.writerow(OBSTACLE_COLUMNS)

    def record(
        self,
        t,
        q,
        length,
        width,
        q_ref,
        q_form,
        mode,
        agent_gap,
        obstacle_gap,
        obstacles,
        agent_ids=None,
    ) -> None:
        """One row per agent at time t (``agent_ids``: who they are now, when agents come and
        go; default the ids given at construction), and one per obstacle."""
        tt = _num(t)
        ids = self.agent_ids if agent_ids is None else list(agent_ids)
        # one writerows call per file and step: an interrupt lands between steps, not mid-step
        rows = []
        for k, aid in enumerate(ids):
            rows.append(
                (
                    tt,
                    aid,
                    _num(q[k, 0]),
                    _num(q[k, 1]),
                    _num(q[k, 2]),
                    _num(length[k]),
                    _num(width[k]),
                    _num(q_ref[k, 0]),
                    _num(q_ref[k, 1]),
                    _num(q_ref[k, 2]),
                    _num(q_form[k, 0]),
                    _num(q_form[k, 1]),
                    _num(q_form[k, 2]),
                    mode[k],
                    _num(agent_gap[k]),
                    _num(obstacle_gap[k]),
                )
            )
        obs = [
            (tt, oid, "rect", _num(r[0]), _num(r[1]), _num(r[2]), _num(r[3]), _num(r[4]), "", src)
            for r, oid, src in zip(obstacles.rects, obstacles.rect_ids, obstacles.rect_sources)
        ]
        obs += [
            (tt, oid, "circle", _num(c[0]), _num(c[1]), "", "", "", _num(c[2]), src)
            for c, oid, src in zip(
                obstacles.circles, obstacles.circle_ids, obstacles.circle_sources
            )
        ]
        self._traj.writerows(rows)
        self._obs.writerows(obs)
        self._traj_f.flush()
        self._obs_f.flush()

    def close(self) -> None:
        self._traj_f.close()
        self._obs_f.close()

    def write_summary(self, summary: dict) -> None:
        write_summary(self.out_dir, summary)


def write_summary(out_dir, summary: dict) -> None:
    """summary.json, written whole or not at all (a temporary file, then a rename)."""
    tmp = Path(out_dir) / "summary.json.tmp"
    tmp.write_text(json.dumps(summary, indent=2, sort_keys=True) + "\n")
    tmp.replace(Path(out_dir) / "summary.json")
