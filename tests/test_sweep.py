"""Sweeps: deterministic expansion, valid random layouts, local vs Dask, resume, failures."""

from __future__ import annotations

import dataclasses
import io
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import shapely
from oracle import corners
from oracle import min_gaps as oracle_min_gaps

from rect_platoon.cli import main
from rect_platoon.sweep import SweepError, format_summary, load_sweep, run_sweep
from rect_platoon.sweep.layouts import LayoutError, random_obstacles, random_poses
from rect_platoon.sweep.table import WALL_COLUMNS

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"

SMALL = f"""
[sweep]
name = "small"
seed = 5
timeout_s = 120

[params]
"scenario.duration_s" = 1.5

[[group]]
name = "circle"
base = "{SCENARIOS / "paper_circle.toml"}"
runs = 2
[group.params]
"scenario.step_s" = [0.1, 0.5]
"agents.count" = {{ randint = [2, 6] }}
"controller.k_agent" = {{ uniform = [1e-5, 3e-5] }}
[group.agents_layout]
area_m = [-25, 25, -25, 25]

[[group]]
name = "line"
base = "{SCENARIOS / "paper_line_obstacles.toml"}"
[group.params]
"agents.count" = {{ randint = [2, 5] }}
"scenario.step_s" = {{ choice = [0.1, 0.5], weights = [1, 3] }}
[group.agents_layout]
area_m = [-20, 0, -15, 15]
[group.obstacle_layout]
count = [1, 3]
area_m = [10, 30, -15, 15]

[[group]]
name = "street"
base = "{SCENARIOS / "street_parked_pedestrians.toml"}"
[group.params]
"agents.count" = {{ randint = [2, 4] }}
"sumo.depart_pos_m" = {{ uniform = [60, 80] }}
"scenario.step_s" = 0.5
[group.pedestrians]
flows = [1, 2]
begin_s = [0, 1]
end_s = 2
walks = [["W2C", "C2W", 196, 8]]
"""


def write(tmp_path, text, name="sweep.toml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def comparable(df: pd.DataFrame) -> pd.DataFrame:
    return df.drop(columns=list(WALL_COLUMNS)).reset_index(drop=True)


# --- the sweep file ---------------------------------------------------------------------------


def test_expansion_is_deterministic_and_counts_grid_times_runs(tmp_path):
    f = write(tmp_path, SMALL)
    a, b = load_sweep(f), load_sweep(f)
    assert len(a.runs) == 2 * 2 + 1 + 1  # circle: 2 steps x 2 runs; line 1; street 1
    assert [r.to_dict() for r in a.runs] == [r.to_dict() for r in b.runs]
    assert len({r.run_id for r in a.runs}) == len(a.runs)
    circle = [r for r in a.runs if r.group == "circle"]
    assert sorted(r.overrides["scenario.step_s"] for r in circle) == [0.1, 0.1, 0.5, 0.5]
    for r in circle:
        n = r.overrides["agents.count"]
        assert 2 <= n <= 6 and len(r.overrides["agents.poses"]) == n
        assert 1e-5 <= r.overrides["controller.k_agent"] <= 3e-5
    other = load_sweep(write(tmp_path, SMALL.replace("seed = 5", "seed = 6"), "other.toml"))
    assert [r.run_id for r in other.runs] != [r.run_id for r in a.runs]


def test_range_axis_and_fixed_list_value(tmp_path):
    text = f"""
[[group]]
base = "{SCENARIOS / "paper_circle.toml"}"
[group.params]
"controller.mu_m" = {{ range = [0.6, 1.0, 0.2] }}
"scenario.seed" = {{ range = [1, 3, 1] }}
"agents.count" = 1
"agents.initial" = "explicit"
"agents.poses" = {{ value = [[30.0, 0.0, 0.0]] }}
"""
    s = load_sweep(write(tmp_path, text))
    assert len(s.runs) == 9
    assert sorted({r.overrides["controller.mu_m"] for r in s.runs}) == [0.6, 0.8, 1.0]
    assert {r.overrides["scenario.seed"] for r in s.runs} == {1, 2, 3}


@pytest.mark.parametrize(
    "change, field",
    [
        (("runs = 2", "runs = 0"), "group[0].runs"),
        (("seed = 5", "sede = 5"), "sweep.sede"),
        (
            ('"agents.count" = { randint = [2, 6] }', '"agents.count" = { randint = [6, 2] }'),
            "group[0].params.agents.count.randint",
        ),
        (('"agents.count" = { randint = [2, 6] }', '"agents.cont" = 3'), "agents.cont"),
        (
            ('"agents.count" = { randint = [2, 6] }', '"agents.count" = { normal = 3 }'),
            "group[0].params.agents.count",
        ),
        (("paper_circle.toml", "no_such.toml"), "group[0].base"),
        (
            ("area_m = [-25, 25, -25, 25]", "area_m = [25, -25, -25, 25]"),
            "group[0].agents_layout.area_m",
        ),
    ],
)
def test_bad_sweep_file_is_one_line_naming_file_and_field(tmp_path, capsys, change, field):
    f = write(tmp_path, SMALL.replace(*change, 1))
    with pytest.raises(SweepError) as e:
        load_sweep(f)
    assert str(f) in str(e.value) and field in str(e.value)
    assert main(["sweep", str(f), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and field in err


# --- random layouts ---------------------------------------------------------------------------


def _inside(shape, area) -> bool:
    return shapely.box(area[0], area[2], area[1], area[3]).buffer(1e-9).contains(shape)


def test_random_layouts_are_valid_by_shapely_over_many_seeds():
    agent_area, obstacle_area = (-30.0, 30.0, -30.0, 30.0), (-30.0, 30.0, -30.0, 30.0)
    for seed in range(150):
        rng = np.random.default_rng(seed)
        obs = random_obstacles(rng, (0, 6), obstacle_area, min_gap_m=1.0)
        n = int(rng.integers(2, 31))
        lengths = rng.uniform(1.0, 5.0, n)
        poses = np.asarray(random_poses(rng, n, lengths, 1.0, agent_area, 0.3, obstacles=obs))
        assert poses.shape == (n, 3)
        agents = shapely.polygons(corners(poses[:, 0], poses[:, 1], poses[:, 2], lengths, 1.0))
        shapes = []
        for o in obs:
            if o["kind"] == "rect":
                shapes.append(
                    shapely.Polygon(
                        corners(o["x_m"], o["y_m"], o["heading_rad"], o["length_m"], o["width_m"])
                    )
                )
            else:
                shapes.append(shapely.Point(o["x_m"], o["y_m"]).buffer(o["radius_m"], 256))
        assert all(_inside(a, agent_area) for a in agents)
        assert all(_inside(s, obstacle_area) for s in shapes)
        i, j = np.triu_indices(n, 1)
        assert not shapely.intersects(agents[i], agents[j]).any()
        assert shapely.distance(agents[i], agents[j]).min() >= 0.3 - 1e-9
        for s in shapes:
            assert not shapely.intersects(agents, s).any()
            assert shapely.distance(agents, s).min() >= 0.3 - 1e-3  # the disc is a polygon
        for a in range(len(shapes)):
            for b in range(a + 1, len(shapes)):
                assert shapely.distance(shapes[a], shapes[b]) >= 1.0 - 1e-3


def test_a_layout_that_cannot_fit_is_an_error_and_a_failed_run(tmp_path):
    with pytest.raises(LayoutError, match="no room for agent"):
        random_poses(np.random.default_rng(0), 30, 3.0, 1.0, (0, 6, 0, 6), max_tries=50)
    text = SMALL.replace("area_m = [-25, 25, -25, 25]", "area_m = [0, 6, 0, 6]\nmax_tries = 20")
    text = text.replace("randint = [2, 6]", "randint = [20, 20]")
    s = load_sweep(write(tmp_path, text))
    circle = [r for r in s.runs if r.group == "circle"][:1]
    res = run_sweep(
        dataclasses.replace(s, timeout_s=60.0, runs=tuple(circle)),
        tmp_path / "o",
        workers=1,
        quiet=True,
    )
    row = res.table.iloc[0]
    assert row.status == "failed" and "no room for agent" in row.error
    assert row.reason.startswith("failed: LayoutError")


# --- running ----------------------------------------------------------------------------------


def test_local_and_dask_give_identical_rows(tmp_path):
    distributed = pytest.importorskip("distributed")
    s = load_sweep(write(tmp_path, SMALL))
    local = run_sweep(s, tmp_path / "local", workers=2, quiet=True).table
    assert len(local) == len(s.runs) and (local.status == "ok").all(), local.error.tolist()
    assert not local.overlap.any()
    assert set(local.backend) == {"kinematic", "sumo"}
    cluster = None
    try:
        cluster = distributed.LocalCluster(
            n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None
        )
        remote = run_sweep(
            s, tmp_path / "dask", scheduler=cluster.scheduler_address, quiet=True
        ).table
    finally:
        if cluster is not None:
            cluster.close(timeout=30)
    pd.testing.assert_frame_equal(comparable(local), comparable(remote))
    on_disk = pd.read_csv(tmp_path / "dask" / "results.csv")
    assert list(on_disk.run_id) == list(local.run_id)


def test_row_gaps_match_the_test_oracle(tmp_path):
    s = load_sweep(write(tmp_path, SMALL))
    line = [r for r in s.runs if r.group == "line"]
    res = run_sweep(
        dataclasses.replace(s, timeout_s=60.0, runs=tuple(line)),
        tmp_path / "o",
        workers=1,
        quiet=True,
    )
    row = res.table.iloc[0]
    aa, ao = oracle_min_gaps(tmp_path / "o" / "runs" / row.run_id)
    assert row.shapely_agent_gap_m == pytest.approx(aa, abs=1e-9)
    assert row.shapely_obstacle_gap_m == pytest.approx(ao, abs=1e-3)  # the oracle's disc
    assert row["param.obstacle_count"] >= 1


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGINT], ids=["SIGKILL", "SIGINT"])
def test_killed_sweep_resumes_without_redoing_finished_runs(tmp_path, sig):
    text = SMALL.replace("runs = 2", "runs = 3").replace(
        '"scenario.duration_s" = 1.5', '"scenario.duration_s" = 3.0'
    )
    f = write(tmp_path, text)
    out = tmp_path / "out"
    total = len(load_sweep(f).runs)
    p = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "rect_platoon",
            "sweep",
            str(f),
            "--out",
            str(out),
            "--workers",
            "1",
            "--quiet",
        ],
        start_new_session=True,  # its own process group: kill it and its runs together
        # a shell's background job ignores SIGINT, and a child would inherit that
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 90
        while len(list(out.glob("runs/*/row.json"))) < 2:
            assert p.poll() is None, "the sweep ended before it could be killed"
            assert time.monotonic() < deadline
            time.sleep(0.05)
    finally:
        os.killpg(p.pid, sig)
        _, err = p.communicate(timeout=60)
    finished = {q.parent.name: q.stat().st_mtime_ns for q in out.glob("runs/*/row.json")}
    assert 2 <= len(finished) < total
    if sig == signal.SIGINT:  # a clean stop: the runs in flight killed, the table written
        assert p.returncode == 130 and "interrupted" in err
        assert len(pd.read_csv(out / "results.csv")) == len(finished)
    res = run_sweep(load_sweep(f), out, workers=2, quiet=True)
    assert res.skipped == len(finished) and res.ran == total - len(finished)
    assert {
        q.parent.name: q.stat().st_mtime_ns
        for q in out.glob("runs/*/row.json")
        if q.parent.name in finished
    } == finished
    assert len(res.table) == total and (res.table.status == "ok").all()
    again = run_sweep(load_sweep(f), out, workers=2, quiet=True)
    assert again.ran == 0 and again.skipped == total


def test_a_hung_or_failing_run_is_recorded_and_the_sweep_goes_on(tmp_path, capsys):
    text = SMALL.replace('"scenario.duration_s" = 1.5', '"scenario.duration_s" = 1.0')
    # the street's 4th agent would depart before the lane starts: SumoError, a failed run
    text = text.replace("randint = [2, 4]", "randint = [9, 9]")
    s = load_sweep(write(tmp_path, text))
    res = run_sweep(s, tmp_path / "o", workers=2, quiet=True)
    by_group = res.table.set_index("group")
    street = by_group.loc["street"]
    assert street.status == "failed" and "SumoError" in street.error
    assert (res.table[res.table.group != "street"].status == "ok").all()
    slow = text.replace('"scenario.duration_s" = 1.0', '"scenario.duration_s" = 200.0')
    s2 = load_sweep(write(tmp_path, slow, "slow.toml"))
    one = s2.__class__(s2.path, s2.name, s2.seed, 2.0, s2.runs[:1])
    t0 = time.monotonic()
    row = run_sweep(one, tmp_path / "slow", workers=1, quiet=True).table.iloc[0]
    assert time.monotonic() - t0 < 30
    assert row.status == "timeout" and "killed" in row.error and not row.reached_formation
    assert main(["sweep", "--summary", str(tmp_path / "o")]) == 0
    text_out = capsys.readouterr().out
    assert f"runs {len(s.runs)}, failed 1" in text_out and "SumoError" in text_out


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def test_summary_figures_and_progress_bar(tmp_path, monkeypatch):
    s = load_sweep(write(tmp_path, SMALL))
    bar = _Terminal()
    monkeypatch.chdir(tmp_path)
    res = run_sweep(s, "o", workers=2, stream=bar)  # a relative folder (street: person flows)
    assert (res.table.status == "ok").all(), res.table.error.tolist()
    assert f"{len(s.runs)} / {len(s.runs)} runs  failed 0  min gap " in bar.getvalue()
    text = format_summary(tmp_path / "o")
    assert text.startswith(f"runs {len(s.runs)}, failed 0, runs with an overlap (shapely) 0")
    assert "formation time: p50" in text
    df = pd.read_parquet(tmp_path / "o" / "results.parquet")
    assert comparable(df).equals(comparable(res.table))
    row = json.loads(next((tmp_path / "o" / "runs").glob("*/row.json")).read_text())
    assert math.isfinite(row["task_wall_time_s"])


def test_the_stress_sweep_file_expands_as_documented():
    s = load_sweep(SCENARIOS / "sweeps" / "stress.toml")
    assert len(s.runs) >= 1000
    counts = [r.params["agents.count"] for r in s.runs]
    steps = {r.params["scenario.step_s"] for r in s.runs}
    assert min(counts) == 2 and max(counts) == 30
    assert min(steps) == 0.01 and max(steps) == 0.5
    assert {r.group for r in s.runs} == {"circle", "lattice", "multicircle", "line", "street"}
    assert all("layout_error" not in r.overrides for r in s.runs)


def test_a_run_whose_process_dies_is_recorded_as_crashed(tmp_path, monkeypatch):
    from rect_platoon.sweep import run_one

    s = load_sweep(write(tmp_path, SMALL))
    monkeypatch.setattr(sys, "executable", "/bin/false")  # a process that dies at once
    row = run_one(s.runs[0].to_dict(), str(tmp_path / "r"), 30.0)
    assert row["status"] == "crashed" and row["error"].startswith("exit code 1")
    assert json.loads((tmp_path / "r" / "row.json").read_text())["status"] == "crashed"
