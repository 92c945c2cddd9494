"""The recorder: its numbers are the schema's (Python's round to 9 decimals, empty where not
finite), CSV and Parquet hold the same rows, rows reach the disk as the run goes, and a run
recorded either way gives the same analysis (kinematic and real SUMO)."""

from __future__ import annotations

import csv
import json
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
from cli_helper import LINE, ROOT, cli

from rect_platoon import recording
from rect_platoon.analysis import load_run
from rect_platoon.analysis.measures import run_metrics
from rect_platoon.analysis.runs import RunFolderError
from rect_platoon.core.model import Obstacles
from rect_platoon.outcome import UNFINISHED
from rect_platoon.recording import OBSTACLE_COLUMNS, TRAJECTORY_COLUMNS, Recorder, round9
from rect_platoon.runner import run
from rect_platoon.scenario import load

SCENARIOS = ROOT / "scenarios"
ARRAYS = ("time_s", "q", "q_ref", "q_form", "length_m", "width_m", "agent_gap_m")
ARRAYS += ("obstacle_gap_m", "mode")


@pytest.mark.parametrize("compiled", [True, False])
def test_round9_is_pythons_round(compiled, monkeypatch):
    if not compiled:  # the numpy path (where numba is missing)
        monkeypatch.setattr(recording, "HAVE_NUMBA", False)
    elif not recording.HAVE_NUMBA:
        pytest.skip("numba is not installed")
    rng = np.random.default_rng(7)
    values = [rng.uniform(-s, s, 20000) for s in (1e-6, 1.0, 300.0, 1e4, 4e6, 1e8, 1e12)]
    # binary fractions: exact half-way cases at the 9th decimal and around it
    values.append(np.array([k / 2.0**j for k in range(-2000, 2000) for j in (28, 29, 30, 31)]))
    values.append(np.array([0.5e-9, 1.5e-9, 2.5e-9, -2.5e-9, 0.0, -0.0, -1e-12, 5e-324, 1e300]))
    x = np.concatenate(values)
    got = round9(x)
    want = np.array([round(v, 9) for v in x.tolist()])
    np.testing.assert_array_equal(got, want)
    assert np.array_equal(np.signbit(got), np.signbit(want))  # -0.0 stays -0.0
    special = round9(np.array([np.nan, np.inf, -np.inf]))
    assert np.isnan(special[0]) and special[1] == np.inf and special[2] == -np.inf
    assert round9(2.0000000004) == 2.0 and np.shape(round9(1.0)) == ()


def _record_steps(rec, steps, n=6, ids=None):
    """Awkward rows: whole numbers, huge and tiny values, non-finite gaps, odd ids."""
    rng = np.random.default_rng(3)
    obstacles = Obstacles(
        rects=rng.uniform(0, 9, (2, 5)),
        circles=np.array([[1.0, 2.0, 0.5]]),
        rect_ids=("car,1", 'say "hi"'),
        circle_ids=("p0",),
        rect_sources=("sumo:parked", "scenario"),
        circle_sources=("sumo:person",),
    )
    rows = []
    for k in range(steps):
        q = rng.uniform(-300, 300, (n, 3))
        q[0] = (3.0, -0.0, 1e-7)
        q[1, 0] = 5e6 + 0.1234567891234
        gaps = rng.uniform(0, 5, n)
        gaps[1], gaps[2], gaps[3] = np.inf, np.nan, -np.inf
        mode = np.array(["tracking", "escaping", "yielding"] * (n // 3))
        args = (0.1 * k, q, np.full(n, 3.0), np.full(n, 1.25), q + 1e-10, q - 2.5, mode)
        rec.record(*args, gaps, gaps[::-1].copy(), obstacles, agent_ids=ids)
        rows.append(args + (gaps,))
    return rows


def test_csv_cells_are_the_rounded_values_and_empty_where_not_finite(tmp_path):
    ids = ["a0", "a,1", 'a"2', "a3", "a4", "a5"]
    rec = Recorder(tmp_path, ids)
    rows = _record_steps(rec, 3, ids=ids)
    rec.close()
    with open(tmp_path / "trajectories.csv", newline="") as f:
        table = list(csv.reader(f))
    assert tuple(table[0]) == TRAJECTORY_COLUMNS and len(table) == 1 + 3 * 6
    col = {c: k for k, c in enumerate(TRAJECTORY_COLUMNS)}
    for step, (t, q, length, width, q_ref, q_form, mode, gaps) in enumerate(rows):
        for a in range(6):
            cells = table[1 + 6 * step + a]
            assert cells[col["agent_id"]] == ids[a] and cells[col["mode"]] == mode[a]
            expect = {"time_s": t, "x_m": q[a, 0], "y_m": q[a, 1], "heading_rad": q[a, 2]}
            expect |= {"length_m": 3.0, "width_m": 1.25, "ref_x_m": q_ref[a, 0]}
            expect |= {"form_heading_rad": q_form[a, 2], "min_agent_gap_m": gaps[a]}
            for name, v in expect.items():
                cell = cells[col[name]]
                if np.isfinite(v):
                    assert float(cell) == round(float(v), 9), (name, cell, v)
                    assert "." in cell or "e" in cell  # a float's text: 3.0, never 3
                else:
                    assert cell == "", (name, cell)
    with open(tmp_path / "obstacles.csv", newline="") as f:
        obs = list(csv.reader(f))
    assert tuple(obs[0]) == OBSTACLE_COLUMNS and len(obs) == 1 + 3 * 3
    assert [r[1] for r in obs[1:4]] == ["car,1", 'say "hi"', "p0"]
    assert obs[3][2] == "circle" and obs[3][5:8] == ["", "", ""] and obs[3][8] == "0.5"
    assert obs[1][8] == "" and obs[1][9] == "sumo:parked"


def _cell_texts(values, compiled: bool) -> list[str]:
    """The CSV text of each value, one numeric column (the recorder's formatter, its compiled
    or its plain-Python loop)."""
    if not compiled:  # the same loop run as Python (what runs where numba is missing)
        patch = pytest.MonkeyPatch()
        patch.setattr(recording, "_csv_rows", recording._csv_rows.py_func)
        patch.setattr(recording, "_write_fixed", recording._write_fixed.py_func)
    try:
        text = recording._csv_block(("v",), np.asarray(values, float)[None, :], {})
    finally:
        if not compiled:
            patch.undo()
    return text.decode().split("\n")[:-1]


@pytest.mark.parametrize("compiled", [True, False])
def test_a_csv_number_is_the_shortest_decimal_of_the_rounded_value(compiled):
    if compiled and not recording.HAVE_NUMBA:
        pytest.skip("numba is not installed")
    rng = np.random.default_rng(11)
    scales = (1e-9, 3e-8, 1e-6, 1e-3, 1.0, 300.0, 1e4, 999999.0, 1e6, 4e6, 1e9, 1e17)
    values = [rng.uniform(-s, s, 3000 if compiled else 200) for s in scales]
    values.append(np.array([k / 2.0**j for k in range(-300, 300) for j in (28, 30, 31)]))
    edge = [0.0, -0.0, 3.0, -2.0, 1e-9, -1e-9, 4e-10, 5e-10, 6e-10, -1e-10, 0.1, 0.5]
    edge += [999999.9999999994, 999999.999999999, 1e6, -1e6, 123456.000000001, 5e-324, 1e300]
    values.append(np.array(edge + [np.nan, np.inf, -np.inf]))
    x = np.concatenate(values)
    texts = _cell_texts(x, compiled)
    assert len(texts) == len(x)
    for v, text in zip(x.tolist(), texts):
        if not np.isfinite(v):
            assert text == "", (v, text)
            continue
        r = round(v, 9)
        back = float(text)
        assert back == r and np.signbit(back) == np.signbit(r), (v, text)
        if abs(r) < 1e6:  # the shortest positional decimal, ".0" on whole numbers (Dragon4)
            assert text == np.format_float_positional(r, unique=True, trim="0"), (v, text)
        else:
            assert text == repr(r), (v, text)


def test_csv_text_cells_are_quoted_only_where_needed(tmp_path):
    ids = ["plain", "a,b", 'say "hi"', "line\nend", "", "ünï"]
    rec = Recorder(tmp_path, ids)
    _record_steps(rec, 1, ids=ids)
    rec.close()
    lines = (tmp_path / "trajectories.csv").read_bytes().decode().split("\n")
    assert lines[1].startswith("0.0,plain,") and lines[2].startswith('0.0,"a,b",')
    assert lines[3].startswith('0.0,"say ""hi""",') and lines[4].startswith('0.0,"line')
    with open(tmp_path / "trajectories.csv", newline="", encoding="utf-8") as f:
        table = list(csv.reader(f))
    assert [row[1] for row in table[1:]] == ids


def test_csv_and_parquet_hold_the_same_rows(tmp_path):
    recs = [
        Recorder(tmp_path / f, [f"v{k}" for k in range(6)], format=f) for f in ("csv", "parquet")
    ]
    for rec in recs:
        _record_steps(rec, 4)
        rec.close()
    for name in ("trajectories", "obstacles"):
        from_csv = pd.read_csv(tmp_path / "csv" / f"{name}.csv")
        from_parquet = pq.read_table(tmp_path / "parquet" / f"{name}.parquet").to_pandas()
        pd.testing.assert_frame_equal(from_csv, from_parquet, check_dtype=False, check_exact=True)
    a, b = load_run(tmp_path / "csv"), load_run(tmp_path / "parquet")
    for name in ARRAYS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert a.agent_ids == b.agent_ids
    pd.testing.assert_frame_equal(a.obstacles, b.obstacles)


def test_rows_are_on_disk_step_by_step(tmp_path, monkeypatch):
    csv_rec = Recorder(tmp_path / "c", [f"v{k}" for k in range(6)])
    _record_steps(csv_rec, 3)  # not closed: what a killed run leaves
    assert len(pd.read_csv(tmp_path / "c" / "trajectories.csv")) == 18
    assert load_run(tmp_path / "c").time_s.size == 3

    monkeypatch.setattr(recording, "PARQUET_PART_WALL_S", 3600.0)
    waiting = Recorder(tmp_path / "w", [f"v{k}" for k in range(6)], format="parquet")
    _record_steps(waiting, 3)  # nothing written yet: the rows wait for their part
    with pytest.raises(RunFolderError, match="no Parquet part files"):
        load_run(tmp_path / "w")
    monkeypatch.setattr(recording, "PARQUET_PART_WALL_S", 0.0)  # a part every step
    pq_rec = Recorder(tmp_path / "p", [f"v{k}" for k in range(6)], format="parquet")
    _record_steps(pq_rec, 3)
    parts = sorted(p.name for p in (tmp_path / "p" / "trajectories.parquet").iterdir())
    assert parts == ["part-00000.parquet", "part-00001.parquet", "part-00002.parquet"]
    # a part being written (a killed run's last) has a hidden name and is not read
    (tmp_path / "p" / "trajectories.parquet" / ".part-00003.parquet.tmp").write_bytes(b"PAR1")
    assert load_run(tmp_path / "p").time_s.size == 3


def test_killed_parquet_run_keeps_its_written_parts(tmp_path):
    proc = subprocess.Popen(
        [sys.executable, "-m", "rect_platoon", "run", str(LINE), "--out", str(tmp_path)]
        + ["--duration", "400", "--format", "parquet", "--no-plots", "--quiet"],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    parts = tmp_path / "trajectories.parquet"
    deadline = time.time() + 120
    while time.time() < deadline and len(list(parts.glob("part-*.parquet"))) < 2:
        time.sleep(0.2)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=60)
    # it never got to the end: the summary left before the loop says so
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["status"] == "failed" and summary["error"] == UNFINISHED
    r = load_run(tmp_path)
    assert r.n_agents == 15 and r.time_s.size >= 2
    assert r.present.all()  # whole steps only
    np.testing.assert_allclose(np.diff(r.time_s), 0.05)  # and none missing between


def test_unknown_format_is_refused(tmp_path):
    with pytest.raises(ValueError, match="format: expected one of csv, parquet"):
        Recorder(tmp_path, format="xlsx")
    r = cli("run", LINE, "--out", tmp_path / "r", "--format", "xlsx")
    assert r.returncode == 2 and "Traceback" not in r.stderr


def test_sumo_run_gives_the_same_analysis_from_csv_and_parquet(tmp_path):
    sc = load(SCENARIOS / "street_parked_pedestrians.toml").with_overrides(seed=2, duration_s=3.0)
    run(sc, tmp_path / "csv")
    run(sc, tmp_path / "parquet", record_format="parquet")
    assert not (tmp_path / "parquet" / "trajectories.csv").exists()
    a, b = load_run(tmp_path / "csv"), load_run(tmp_path / "parquet")
    assert a.backend == b.backend == "sumo" and len(a.obstacles) > 0
    for name in ARRAYS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    pd.testing.assert_frame_equal(a.trajectories, b.trajectories)
    pd.testing.assert_frame_equal(a.obstacles, b.obstacles)
    assert run_metrics(a) == run_metrics(b)


def test_every_analysis_command_reads_a_parquet_run(tmp_path):
    for fmt in ("csv", "parquet"):
        r = cli("run", LINE, "--out", tmp_path / fmt, "--duration", "1", "--step", "0.1",
                "--seed", "4", "--format", fmt, "--no-plots")  # fmt: skip
        assert r.returncode == 0, r.stderr
        assert f"trajectories.{fmt}" in r.stdout
    assert (tmp_path / "parquet" / "trajectories.parquet").is_dir()
    assert not (tmp_path / "parquet" / "trajectories.csv").exists()
    p = tmp_path / "parquet"
    for args in (
        ("plot", p),
        ("report", p),
        ("animate", p / "trajectories.parquet", "--max-frames", "3", "--quiet"),
        ("compare", tmp_path / "csv", p, "--out", tmp_path / "cmp"),
    ):
        r = cli(*args)
        assert r.returncode == 0, (args, r.stderr)
    assert (p / "paper.png").stat().st_size > 0 and (p / "report.html").stat().st_size > 0
    assert (p / "animation.gif").stat().st_size > 0
    table = pd.read_csv(tmp_path / "cmp" / "compare.csv", index_col=0).drop("wall_time_s")
    assert list(table.columns) == ["csv", "parquet"]
    pd.testing.assert_series_equal(table["csv"], table["parquet"], check_names=False)


def test_a_folder_recorded_again_in_the_other_format_holds_the_new_run(tmp_path):
    first = Recorder(tmp_path, [f"v{k}" for k in range(6)])
    _record_steps(first, 4)
    first.close()
    second = Recorder(tmp_path, [f"v{k}" for k in range(6)], format="parquet")
    _record_steps(second, 2)
    second.close()
    assert not (tmp_path / "trajectories.csv").exists()
    assert load_run(tmp_path).time_s.size == 2
    third = Recorder(tmp_path, [f"v{k}" for k in range(6)])
    _record_steps(third, 3)
    third.close()
    assert not (tmp_path / "trajectories.parquet").exists()
    assert load_run(tmp_path).time_s.size == 3


@pytest.mark.parametrize("fmt", ["csv", "parquet"])
def test_recording_does_not_import_pandas(fmt, tmp_path):
    # the runners never import pandas (0.3-0.5 s, 400 modules); Arrow does on some calls
    # (pa.array, Schema.empty_table: a Parquet run without obstacles wrote its empty part so)
    code = f"""
import sys, numpy as np
from rect_platoon.recording import Recorder
from rect_platoon.core.model import Obstacles
rec = Recorder({str(tmp_path)!r}, ["a", "b"], format={fmt!r})
q = np.zeros((2, 3))
for k in range(3):
    rec.record(0.1 * k, q, [3, 3], [1, 1], q, q, ["tracking"] * 2, [1, 1], [1, 1], Obstacles())
rec.close()
print("pandas" in sys.modules)
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "False"
    assert load_run(tmp_path).time_s.size == 3


@pytest.mark.parametrize("kind", [object, str])
def test_mode_index_finds_each_mode_and_gives_up_on_an_unknown_one(kind):
    rng = np.random.default_rng(5)
    modes = ("tracking", "escaping", "yielding")
    for share in (1.0, 0.9, 0.0):  # all tracking, most, none
        pick = np.where(rng.random(200) < share, 0, rng.integers(1, 3, 200))
        mode = np.array([modes[k] for k in pick], dtype=kind)
        assert recording._mode_index(mode).tolist() == pick.tolist()
        odd = mode.copy()
        odd[17] = "parking"
        assert recording._mode_index(odd) is None
