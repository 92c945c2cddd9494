"""Hostile input (issue 14): every mutation of a shipped scenario is a clean one-line error or a
valid run, and the checks behind that (the rule table, the CLI's overrides, the sweep's runs,
the core's own dataclasses).

The whole mutation table (about 2000 cases) is scripts/fuzz_inputs.py; here runs a fixed
subset of it: every field of every shipped file with three of the nine mutations (rotating, so
that every mutation is tried on a third of the fields), every hand-made case that is settled
before SUMO starts, and a few cases that start SUMO (each in its own process).
"""

from __future__ import annotations

import dataclasses
import math
import textwrap

import numpy as np
import pytest
from fuzz_table import MUTATIONS, ROOT, all_cases, handmade_cases, run_case, starts_sumo, write_case

from rect_platoon.cli import main
from rect_platoon.core.formations import Formation
from rect_platoon.core.model import Agents, ControlParams, Obstacles
from rect_platoon.scenario import CONTROLLER_FIELDS, FORMATION_FIELDS, ScenarioError, load
from rect_platoon.sweep import SweepError, load_sweep

KINDS = list(MUTATIONS)
# cases that start SUMO, run here (the rest of them only in scripts/fuzz_inputs.py)
SUMO_SAMPLE = (
    "street_parked_pedestrians:sumo.depart_lane=99",
    "street_parked_pedestrians:sumo.sumo_args=--bogus",
    "sumo_paper_circle:sumo.route_edges=unknown",
    "sumo_paper_circle:sumo.depart_pos_m=0",
    "street_parked_pedestrians:sumo.path_lane_index=99",
)


def _subset():
    fields = {}
    chosen = []
    handmade = {c.name for c in handmade_cases()}
    for case in all_cases():
        if case.name in handmade:
            chosen.append(case)
            continue
        k = fields.setdefault((case.source, case.field), len(fields))
        m = KINDS.index(case.mutation)
        if m % 3 == k % 3:  # three of the nine mutations, a different three field by field
            chosen.append(case)
    return chosen


SUBSET = _subset()
CHUNKS = 4  # so that pytest -n spreads them


@pytest.fixture(scope="module")
def sumo_free_cases(tmp_path_factory):
    """The subset's cases settled without SUMO (rejected by the checks, or kinematic)."""
    folder = tmp_path_factory.mktemp("probe")
    out = []
    for k, case in enumerate(SUBSET):
        if not starts_sumo(write_case(case, folder / f"p{k}")):
            out.append(case)
    return out


def test_the_subset_covers_every_field_and_every_mutation():
    everything = all_cases()
    fields = {(c.source, c.field) for c in everything}
    assert {(c.source, c.field) for c in SUBSET} == fields
    assert {c.mutation for c in SUBSET} >= set(KINDS)
    assert len(SUBSET) < len(everything) / 2


@pytest.mark.parametrize("chunk", range(CHUNKS))
def test_every_mutation_without_sumo_is_a_clean_error_or_a_valid_run(
    sumo_free_cases, tmp_path, chunk
):
    bad = []
    outcomes = {}
    for k, case in enumerate(sumo_free_cases[chunk::CHUNKS]):
        outcome, detail = run_case(case, tmp_path / f"c{k}", timeout_s=60.0)
        outcomes[outcome] = outcomes.get(outcome, 0) + 1
        if outcome not in ("clean error", "valid run"):
            bad.append(f"{outcome}: {case.name}: {detail}")
    assert not bad, "\n".join(bad)
    # both outcomes occur: the subset tests the checks and the runs, not one of them
    assert outcomes.get("clean error", 0) > 25 and outcomes.get("valid run", 0) > 0


@pytest.mark.parametrize("name", SUMO_SAMPLE)
def test_sumo_start_up_errors_are_one_line(name, tmp_path):
    case = next(c for c in all_cases() if c.name == name)
    assert starts_sumo(write_case(case, tmp_path / "probe"))
    outcome, detail = run_case(case, tmp_path / "case", timeout_s=120.0)
    assert outcome in ("clean error", "valid run"), detail


def test_sumo_errors_carry_sumos_reason(tmp_path):
    case = next(c for c in all_cases() if c.name == SUMO_SAMPLE[0])
    outcome, detail = run_case(case, tmp_path, timeout_s=120.0)
    assert outcome == "clean error"
    assert "sumo.depart_lane" in detail and "departLane" in detail  # SUMO's own words


# ----- the rules behind it ------------------------------------------------------------------------
def test_every_parameter_of_the_core_has_a_rule():
    assert {f.name for f in dataclasses.fields(ControlParams)} == set(CONTROLLER_FIELDS)
    assert {f.name for f in dataclasses.fields(Formation)} - {"n"} == set(FORMATION_FIELDS)


@pytest.mark.parametrize(
    "flag, value, expected",
    [
        ("--duration", "inf", "got inf"),
        ("--duration", "1e308", "got 1e+308"),
        ("--duration", "nan", "got nan"),
        ("--step", "1e-300", "got 1e-300"),
        ("--seed", "-1", "got -1"),
    ],
)
def test_command_line_overrides_are_checked_like_the_file(tmp_path, capsys, flag, value, expected):
    f = ROOT / "scenarios" / "paper_circle.toml"
    code = main(["run", str(f), "--out", str(tmp_path / "o"), "--quiet", flag, value])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith(f"rect-platoon: {f}: {flag} (scenario.") and expected in err
    assert not (tmp_path / "o").exists()


def test_a_step_too_short_for_the_duration_is_refused(tmp_path):
    f = tmp_path / "long.toml"
    f.write_text(
        (ROOT / "scenarios" / "paper_circle.toml")
        .read_text()
        .replace("step_s = 0.05", "step_s = 1e-4")
    )
    s = load(f)  # 2e5 steps: fine
    with pytest.raises(ScenarioError, match=r"scenario\.step_s: got 0\.0001, expected at least"):
        s.with_overrides(duration_s=5e6)
    with pytest.raises(ScenarioError, match=r"controller\.max_substep_s: got 0\.05"):
        s.with_overrides(duration_s=1e6, step_s=1.0)  # 1e6 steps of 20 sub-steps


def test_a_swarm_too_big_for_memory_is_refused_with_the_estimate(tmp_path):
    f = tmp_path / "big.toml"
    f.write_text("[agents]\ncount = 100000\ninitial = 'circle'\ninitial_radius_m = 20.0\n")
    with pytest.raises(ScenarioError, match=r"agents\.count: got 100000, .* GiB") as e:
        load(f)
    assert str(f) in str(e.value)
    spread = tmp_path / "spread.toml"  # the same count on a circle of 1000 km: no such issue
    spread.write_text(
        "[agents]\ncount = 100000\ninitial = 'circle'\ninitial_radius_m = 1e6\n"
        "[formation]\nkind = 'circle'\nradius_m = 1e6\n"
    )
    assert load(spread).agents.n == 100000


def test_every_run_of_a_sweep_is_checked_before_any_runs(tmp_path):
    f = tmp_path / "sweep.toml"
    f.write_text(
        textwrap.dedent(
            f"""
            [[group]]
            name = "g"
            base = "{ROOT / "scenarios" / "paper_circle.toml"}"
            [group.params]
            "scenario.step_s" = [0.05, 1e-9]
            """
        )
    )
    with pytest.raises(SweepError, match=r"group\[0\]\.params\.scenario\.step_s: got 1e-09") as e:
        load_sweep(f)
    assert str(f) in str(e.value)


@pytest.mark.parametrize(
    "make, field",
    [
        (lambda: ControlParams(c1=math.inf), "c1"),
        (lambda: ControlParams(mu_m=math.nan), "mu_m"),
        (lambda: ControlParams(guard_fraction=math.nan), "guard_fraction"),
        (lambda: Formation("circle", 3, radius_m=math.nan), "radius_m"),
        (lambda: Formation("line", 3, speed_mps=math.inf), "speed_mps"),
        (lambda: Formation("points", 1, points=((0.0, math.nan, 0.0),)), "points"),
        (lambda: Agents(np.array([3.0]), np.array([math.inf])), "width_m"),
        (lambda: Agents(np.array([3.0]), np.array([1.0]), comm_range_m=math.nan), "comm_range_m"),
        (lambda: Obstacles(rects=np.array([[0.0, 0.0, math.nan, 1.0, 1.0]])), "rects"),
        (lambda: Obstacles(circles=np.array([[math.inf, 0.0, 1.0]])), "circles"),
    ],
)
def test_the_core_refuses_non_finite_values_naming_the_field(make, field):
    with pytest.raises(ValueError, match=f"^{field}:"):
        make()


def test_no_speed_limit_is_still_inf_in_the_core():
    a = Agents(np.array([3.0]), np.array([1.0]))
    assert np.isinf(a.max_speed_mps).all() and np.isinf(a.max_turn_rate_radps).all()
