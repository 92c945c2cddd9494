"""The paper's four simulations (Section V), 20 seeds each, at 0.05 s and 0.5 s steps.

Safety is checked on the written CSVs with shapely (tests/oracle.py). Formation time is the
first time from which every agent stays within 0.5 m and 0.1 rad of its formation reference.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from oracle import min_gaps

from rect_platoon.kinematic import run
from rect_platoon.scenario import load

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
# what the paper reports (about 16 s, 6 s, 6 s; line: back in formation by t = 35 s)
PAPER_FORMATION_S = {
    "paper_lattice": 16.0,
    "paper_circle": 6.0,
    "paper_multicircle": 6.0,
    "paper_line_obstacles": 35.0,
}
# long enough to see whether every run forms at all, even where it is slower than the paper
DURATION_S = {
    "paper_lattice": 30.0,
    "paper_circle": 20.0,
    "paper_multicircle": 20.0,
    "paper_line_obstacles": 50.0,
}
SEEDS = range(20)


@pytest.mark.slow
@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("step_s", [0.05, 0.5])
@pytest.mark.parametrize("name", sorted(PAPER_FORMATION_S))
def test_paper_scenario(name, step_s, seed, tmp_path):
    scenario = load(SCENARIOS / f"{name}.toml").with_overrides(
        seed=seed, step_s=step_s, duration_s=DURATION_S[name]
    )
    summary = run(scenario, tmp_path).summary
    agent_gap, obstacle_gap = min_gaps(tmp_path)
    assert agent_gap > 0, f"agents touched or overlapped (oracle gap {agent_gap})"
    assert obstacle_gap > 0, f"an agent touched an obstacle (oracle gap {obstacle_gap})"
    assert summary["min_agent_gap_m"] > 0
    assert summary["formation_time_s"] is not None, "never in formation"
    assert summary["final_max_position_error_m"] < 0.05
    if summary["formation_time_s"] > PAPER_FORMATION_S[name]:
        # measured and reported in docs/results.md: this run is slower than the paper's figure
        pytest.xfail(
            f"formed at {summary['formation_time_s']:.2f} s, the paper reports "
            f"{PAPER_FORMATION_S[name]} s"
        )


def test_the_scenario_files_line_is_back_in_formation_within_its_40_s(tmp_path):
    # seed 1 at 0.05 s (README's first command): agents 9 and 10 ended side by side in each
    # other's slots; the yield of 10 ended with the walk of 9 round it, 10 drove on into 9, and
    # the line formed only at 44.6 s (avoidance.Avoidance._priorities: a yield outlasts the walk)
    sc = load(Path(__file__).resolve().parents[1] / "scenarios" / "paper_line_obstacles.toml")
    summary = run(sc, tmp_path).summary
    assert summary["formation_time_s"] is not None and summary["formation_time_s"] <= 40.0
    assert summary["min_agent_gap_m"] > 0 and summary["min_obstacle_gap_m"] > 0
