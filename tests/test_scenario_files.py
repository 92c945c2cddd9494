"""Every scenario file in scenarios/ loads and runs a short while without a collision."""

from __future__ import annotations

from pathlib import Path

import pytest
from oracle import min_gaps

from rect_platoon.runner import run
from rect_platoon.scenario import load

FILES = sorted((Path(__file__).resolve().parents[1] / "scenarios").glob("*.toml"))


def test_there_are_scenarios():
    assert len(FILES) >= 4


@pytest.mark.parametrize("path", FILES, ids=[p.stem for p in FILES])
def test_scenario_runs(path, tmp_path):
    s = load(path).with_overrides(duration_s=3.0)
    summary = run(s, tmp_path).summary
    # kinematic: the steps taken; SUMO: the steps observed, the start included
    assert summary["steps"] == round(3.0 / s.step_s) + (s.sumo is not None)
    if s.sumo is not None:
        assert summary["backend"] == "sumo" and summary["sumo_collision_count"] == 0
        assert summary["vehicles_lost"] == []
    aa, ao = min_gaps(tmp_path)
    assert aa > 0 and ao > 0
