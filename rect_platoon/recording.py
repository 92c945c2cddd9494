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


def _nums(values) -> list[str]:
    """_num over an array (the same strings, a list at a time)."""
    return [repr(round(v, 9)) if v - v == 0 else "" for v in np.asarray(values, float).tolist()]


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
        n = len(ids)
        # one writerows call per file and step: an interrupt lands between steps, not mid-step
        cols = [_nums(c) for c in (q[:, 0], q[:, 1], q[:, 2], length, width)]
        cols += [_nums(c) for c in (q_ref[:, 0], q_ref[:, 1], q_ref[:, 2])]
        cols += [_nums(c) for c in (q_form[:, 0], q_form[:, 1], q_form[:, 2])]
        rows = zip([tt] * n, ids, *cols, list(mode), _nums(agent_gap), _nums(obstacle_gap))
        r, c = obstacles.rects, obstacles.circles
        obs = list(
            zip(
                [tt] * len(r), obstacles.rect_ids, ["rect"] * len(r),
                *(_nums(r[:, k]) for k in range(5)), [""] * len(r), obstacles.rect_sources,
            )
        )  # fmt: skip
        blank = [""] * len(c)
        obs += zip(
            [tt] * len(c), obstacles.circle_ids, ["circle"] * len(c), _nums(c[:, 0]),
            _nums(c[:, 1]), blank, blank, blank, _nums(c[:, 2]), obstacles.circle_sources,
        )  # fmt: skip
        self._traj.writerows(rows)
        self._obs.writerows(obs)
        self._traj_f.flush()
        self._obs_f.flush()

    def record_command(self, t, q, agents, cmd, obstacles, agent_ids=None) -> None:
        """:meth:`record` of a controller's Command at (t, q): references, modes and gaps."""
        self.record(
            t,
            q,
            agents.length_m,
            agents.width_m,
            cmd.q_ref,
            cmd.q_formation,
            cmd.mode,
            cmd.agent_gap_m,
            cmd.obstacle_gap_m,
            obstacles,
            agent_ids=agent_ids,
        )

    def close(self) -> None:
        self._traj_f.close()
        self._obs_f.close()

    def write_summary(self, summary: dict) -> None:
        write_summary(self.out_dir, summary)


def json_safe(value):
    """``value`` as strict JSON can hold it: NaN and infinities become None (null), numpy
    scalars and arrays become Python numbers and lists, tuples become lists; anything else
    that JSON has no type for becomes its ``str``."""
    if isinstance(value, dict):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [json_safe(v) for v in value]
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return v if np.isfinite(v) else None
    return str(value)


def write_summary(out_dir, summary: dict) -> None:
    """summary.json, written whole or not at all (a temporary file, then a rename).

    Always strict JSON (``allow_nan=False``): a non-finite number is written as null.
    """
    text = json.dumps(json_safe(summary), indent=2, sort_keys=True, allow_nan=False)
    tmp = Path(out_dir) / "summary.json.tmp"
    tmp.write_text(text + "\n")
    tmp.replace(Path(out_dir) / "summary.json")
