"""No overlap, at the step lengths the paper scenarios do not cover, from random layouts.

The paper runs (tests/test_paper_scenarios.py) use the paper's initial poses at 0.05 s and
0.5 s. Here each run draws its own: 2-15 agents at random poses and headings (0.5 m apart),
and for the line 1-5 random rectangles and circles in the band ahead of it, at outer steps
of 0.01 s, 0.1 s and 0.25 s. shapely (tests/oracle.py) checks every recorded step of the
written CSVs.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest
from oracle import min_gaps

from rect_platoon.kinematic import run
from rect_platoon.scenario import build
from rect_platoon.sweep.layouts import random_obstacles, random_poses

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
# the line (at 5 m/s from x = 0) reaches the obstacle area from about t = 7 s
GROUPS = {
    "paper_circle": dict(area=(-40, 40, -40, 40), duration_s=8.0),
    "paper_lattice": dict(area=(-40, 40, -40, 40), duration_s=8.0),
    "paper_multicircle": dict(area=(-40, 40, -40, 40), duration_s=8.0),
    "paper_line_obstacles": dict(area=(-30, 0, -45, 20), duration_s=14.0, obstacles=(35, 60)),
}


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("step_s", [0.01, 0.1, 0.25])
@pytest.mark.parametrize("name", sorted(GROUPS))
def test_random_layout_never_overlaps(name, step_s, seed, tmp_path):
    g = GROUPS[name]
    raw = tomllib.loads((SCENARIOS / f"{name}.toml").read_text())
    rng = np.random.default_rng([seed, int(step_s * 100), len(name)])
    n = int(rng.integers(2, 16))
    obstacles = []
    if "obstacles" in g:
        x0, x1 = g["obstacles"]
        obstacles = random_obstacles(  # in the band ahead of the line
            rng, (1, 5), (x0, x1, -45, 20), circle_radius_m=(0.5, 3.5), min_gap_m=3.0
        )
    raw["obstacles"] = obstacles
    raw["agents"].update(
        count=n,
        initial="explicit",
        poses=random_poses(rng, n, 3.0, 1.0, g["area"], min_gap_m=0.5),
    )
    raw["scenario"].update(duration_s=g["duration_s"], step_s=step_s, seed=seed)
    summary = run(build(raw, f"{name}-random{seed}"), tmp_path).summary
    agent_gap, obstacle_gap = min_gaps(tmp_path)
    assert agent_gap > 0, f"{n} agents: two touched or overlapped (shapely gap {agent_gap})"
    assert obstacle_gap > 0, f"{n} agents: one touched an obstacle (shapely gap {obstacle_gap})"
    assert summary["min_agent_gap_m"] > 0
