"""Faults during a run and damaged run folders: every ending recorded as what it was.

Each fault is real: a signal to the run's process, SUMO's own process killed or stopped (real
SUMO under traci), an error raised from our controller mid-run (a monkeypatch of our code,
not of SUMO), a CSV cut the way a killed writer leaves it, a summary.json with wrong types.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from cli_helper import LINE, ROOT, cli

from rect_platoon import cli as cli_module
from rect_platoon.core.controller import FormationController
from rect_platoon.kinematic import run as kinematic_run
from rect_platoon.outcome import UNFINISHED, RunFailed
from rect_platoon.recording import write_summary
from rect_platoon.scenario import load

SUMO_LINE = ROOT / "scenarios" / "sumo_paper_line_obstacles.toml"
N_LINE = 15  # agents of the line scenarios


def strict_json(path: Path) -> dict:
    """summary.json parsed as strict JSON: NaN or Infinity in it fails the test."""

    def refuse(name):
        raise AssertionError(f"{path}: {name} is not JSON")

    return json.loads(path.read_text(), parse_constant=refuse)


def start_run(*args) -> subprocess.Popen:
    """``rect-platoon run ...`` in its own process, SIGINT at its default (see test_cli)."""
    return subprocess.Popen(
        [sys.executable, "-m", "rect_platoon", "run", *map(str, args), "--no-plots", "--quiet"],
        cwd=ROOT,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def wait_for_rows(proc, csv: Path, size: int = 20000) -> None:
    deadline = time.time() + 60
    while time.time() < deadline and (not csv.exists() or csv.stat().st_size < size):
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.1)
    assert csv.exists() and csv.stat().st_size >= size


def whole_steps(csv: Path, n: int = N_LINE) -> pd.DataFrame:
    """The CSV, asserting it holds whole steps only: n rows at every recorded time."""
    tr = pd.read_csv(csv)
    per_time = tr.groupby("time_s").size()
    assert len(per_time) > 1 and (per_time == n).all(), per_time[per_time != n]
    return tr


def children(pid: int) -> list[int]:
    """The processes whose parent is ``pid`` (from /proc: no psutil needed)."""
    out = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                out.append(int(entry.name))
    return out


def traci_scenario(tmp_path: Path) -> Path:
    """The SUMO line scenario through traci: SUMO is a process of its own."""
    path = tmp_path / "traci_line.toml"
    net = ROOT / "sumo_nets" / "open_area" / "open_area.net.xml"
    path.write_text(
        f'[scenario]\nextends = "{SUMO_LINE}"\nname = "traci_line"\n'
        f'[sumo]\nnet_file = "{net}"\napi = "traci"\n'
    )
    return path


def sumo_of(proc) -> int:
    pids = [p for p in children(proc.pid) if "sumo" in Path(f"/proc/{p}/cmdline").read_text()]
    assert len(pids) == 1, pids
    return pids[0]


# --- signals --------------------------------------------------------------------------------


@pytest.mark.parametrize("scenario", [LINE, SUMO_LINE], ids=["kinematic", "sumo"])
def test_sigterm_stops_after_a_whole_step_and_says_terminated(tmp_path, scenario):
    proc = start_run(scenario, "--out", tmp_path, "--duration", "400")
    wait_for_rows(proc, tmp_path / "trajectories.csv")
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 143 and "Traceback" not in err
    assert err.strip().splitlines() == [
        f"rect-platoon: terminated; what was recorded is in {tmp_path}"
    ]
    s = strict_json(tmp_path / "summary.json")
    assert s["status"] == "terminated" and s["error"] is None and s["interrupted"]
    assert s["formation_time_s"] is None  # a run cut short cannot know it
    tr = whole_steps(tmp_path / "trajectories.csv")
    assert 0 < s["end_time_s"] < 400 and math.isclose(tr.time_s.max(), s["end_time_s"])


def test_a_completed_run_says_so(tmp_path):
    r = cli("run", LINE, "--out", tmp_path, "--duration", "1", "--no-plots")
    assert r.returncode == 0, r.stderr
    s = strict_json(tmp_path / "summary.json")
    assert s["status"] == "completed" and s["error"] is None and not s["interrupted"]


# --- SUMO dying or hanging under traci ------------------------------------------------------


def test_sumo_killed_mid_run_fails_the_run_in_one_line(tmp_path):
    out = tmp_path / "out"
    proc = start_run(traci_scenario(tmp_path), "--out", out, "--duration", "400")
    wait_for_rows(proc, out / "trajectories.csv")
    os.kill(sumo_of(proc), signal.SIGKILL)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 1, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err
    assert lines[0].startswith(f"rect-platoon: {tmp_path / 'traci_line.toml'}: failed after ")
    assert "SUMO exited mid-run (killed by signal 9)" in lines[0]
    s = strict_json(out / "summary.json")
    assert s["status"] == "failed" and not s["interrupted"] and s["formation_time_s"] is None
    assert "SUMO exited mid-run (killed by signal 9)" in s["error"]
    tr = whole_steps(out / "trajectories.csv")
    assert s["steps"] == tr.time_s.nunique() and math.isclose(tr.time_s.max(), s["end_time_s"])


def test_sumo_stopped_mid_run_fails_after_the_timeout(tmp_path):
    out = tmp_path / "out"
    proc = start_run(
        traci_scenario(tmp_path), "--out", out, "--duration", "400", "--sumo-timeout", "2"
    )
    wait_for_rows(proc, out / "trajectories.csv")
    sumo = sumo_of(proc)
    os.kill(sumo, signal.SIGSTOP)
    try:
        _, err = proc.communicate(timeout=60)
    finally:
        if Path(f"/proc/{sumo}").exists() and proc.poll() is None:
            os.kill(sumo, signal.SIGKILL)  # the test failed: leave no stopped SUMO behind
    assert proc.returncode == 1, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "SUMO did not answer within 2 s (--sumo-timeout)" in lines[0]
    assert not Path(f"/proc/{sumo}").exists()  # the stopped SUMO was killed and reaped
    s = strict_json(out / "summary.json")
    assert s["status"] == "failed" and "did not answer within 2 s" in s["error"]
    tr = whole_steps(out / "trajectories.csv")
    assert s["steps"] == tr.time_s.nunique()


# --- an error mid-run -----------------------------------------------------------------------


def raise_at_call(monkeypatch, n: int):
    """FormationController.step raises on its n-th call (our code, not SUMO's)."""
    step, calls = FormationController.step, []

    def failing(self, *args, **kw):
        calls.append(1)
        if len(calls) == n:
            raise FloatingPointError("injected\nsecond line")
        return step(self, *args, **kw)

    monkeypatch.setattr(FormationController, "step", failing)


def test_error_mid_run_fails_the_run_and_keeps_its_whole_steps(tmp_path, monkeypatch, capsys):
    raise_at_call(monkeypatch, 6)  # 5 whole steps, the 6th fails
    args = ["run", str(LINE), "--out", str(tmp_path), "--step", "0.1", "--duration", "5"]
    assert cli_module.main(args + ["--quiet", "--no-plots"]) == 1
    err = capsys.readouterr().err
    assert err == (
        f"rect-platoon: {LINE}: failed after 5 whole steps (t = 0.5 s): "
        f"FloatingPointError: injected; the whole steps are in {tmp_path}\n"
    )
    s = strict_json(tmp_path / "summary.json")
    assert s["status"] == "failed" and s["steps"] == 5 and s["end_time_s"] == 0.5
    assert s["error"].endswith("FloatingPointError: injected") and not s["interrupted"]
    assert s["formation_time_s"] is None
    tr = whole_steps(tmp_path / "trajectories.csv")
    assert sorted(tr.time_s.unique()) == pytest.approx([0.0, 0.1, 0.2, 0.3, 0.4, 0.5])


def test_the_library_raises_run_failed_with_the_summary(tmp_path, monkeypatch):
    raise_at_call(monkeypatch, 3)
    with pytest.raises(RunFailed) as e:
        kinematic_run(load(LINE).with_overrides(1, 2.0, 0.1), tmp_path)
    assert e.value.summary["status"] == "failed" and e.value.summary["steps"] == 2
    assert e.value.summary == strict_json(tmp_path / "summary.json")


def test_libsumo_watchdog_ends_a_step_that_hangs(tmp_path):
    """A step that does not return within the timeout: our Platoon.step made to hang (libsumo
    holds the GIL in its calls, so the watchdog is faulthandler's C thread, which ends the
    process). What is left says the run did not finish."""
    script = f"""
import time
from rect_platoon import cli, sumo_bridge
step, calls = sumo_bridge.Platoon.step, []
def hanging(self):
    calls.append(1)
    if len(calls) == 6:
        time.sleep(120)
    return step(self)
sumo_bridge.Platoon.step = hanging
cli.main(["run", {str(SUMO_LINE)!r}, "--out", {str(tmp_path)!r}, "--quiet", "--no-plots",
          "--duration", "400", "--sumo-timeout", "1"])
"""
    r = subprocess.run(
        [sys.executable, "-c", script], cwd=ROOT, capture_output=True, text=True, timeout=100
    )
    assert r.returncode == 1, r.stderr
    s = strict_json(tmp_path / "summary.json")
    assert s["status"] == "failed" and s["error"] == UNFINISHED
    dump = (tmp_path / "watchdog.txt").read_text()
    assert "Timeout" in dump and "in hanging" in dump
    tr = whole_steps(tmp_path / "trajectories.csv")
    assert tr.time_s.nunique() == 5


# --- summary.json is strict JSON ------------------------------------------------------------


def test_summary_json_never_holds_nan_or_infinity(tmp_path):
    import numpy as np

    write_summary(
        tmp_path,
        {
            "a": math.nan,
            "b": math.inf,
            "c": [1.0, -math.inf, np.float64(2.5)],
            "d": {"e": np.nan, "f": np.int64(3)},
            "g": np.array([1.0, np.nan]),
            "h": np.bool_(True),
        },
    )
    assert strict_json(tmp_path / "summary.json") == {
        "a": None,
        "b": None,
        "c": [1.0, None, 2.5],
        "d": {"e": None, "f": 3},
        "g": [1.0, None],
        "h": True,
    }


# --- damaged run folders --------------------------------------------------------------------


@pytest.fixture(scope="module")
def killed_run(tmp_path_factory):
    """A real run killed mid-run (SIGKILL: no handler runs), its CSV then cut in the middle
    of a step and of a line, as a run killed while writing leaves it. Returns the folder, the
    time of the cut step, the number of whole steps before it and the cut line's number."""
    out = tmp_path_factory.mktemp("killed")
    proc = start_run(LINE, "--out", out, "--duration", "400")
    wait_for_rows(proc, out / "trajectories.csv")
    proc.kill()
    proc.communicate(timeout=60)
    csv = out / "trajectories.csv"
    text = csv.read_text()
    lines = text[: text.rfind("\n") + 1].split("\n")[:-1]
    kept = lines[: len(lines) - N_LINE + 8]  # 8 rows of the last step are whole ...
    csv.write_text("\n".join(kept) + "\n" + lines[len(kept)][:40])  # ... the 9th is cut
    times = pd.read_csv(csv, skipfooter=1, engine="python").time_s
    return out, times.max(), times.nunique() - 1, len(kept) + 1


def test_a_killed_run_leaves_a_summary_that_says_so(killed_run):
    s = strict_json(killed_run[0] / "summary.json")
    assert s["status"] == "failed" and s["error"] == UNFINISHED and not s["interrupted"]
    assert s["scenario"] == "paper_line_obstacles" and s["n_agents"] == N_LINE
    assert "formation_time_s" not in s and "steps" not in s  # nothing it could not know


@pytest.mark.parametrize("command", ["plot", "report"])
def test_cut_off_csv_is_read_up_to_its_whole_steps(killed_run, tmp_path, command):
    source, cut_time, whole, cut_line = killed_run
    folder = tmp_path / "run"
    shutil.copytree(source, folder)
    csv = folder / "trajectories.csv"
    out = tmp_path / ("figs" if command == "plot" else "report.html")
    r = cli(command, folder, "--out", out)
    assert r.returncode == 0, r.stderr
    assert r.stderr.splitlines() == [
        f"rect-platoon: warning: {csv}: line {cut_line} is cut off and the last step "
        f"(time_s {cut_time:g}) has 8 of {N_LINE} rows (a run that did not finish?); "
        f"reading the {whole} whole steps before"
    ]
    if command == "report":
        page = out.read_text()
        assert "<b>The run failed</b>" in page and f"in {whole} recorded steps" in page
    else:
        assert len(list(out.glob("*.png"))) == 7


def test_from_the_api_the_cut_is_a_warning_and_the_rows_are_whole(killed_run):
    from rect_platoon.analysis.runs import DamagedRunWarning, load_run

    source, cut_time, whole, _ = killed_run
    with pytest.warns(DamagedRunWarning, match="is cut off"):
        run = load_run(source)
    assert run.present.all()  # every agent at every time kept: whole steps only
    assert run.time_s.size == whole and run.time_s[-1] < cut_time
    assert run.obstacles.time_s.max() <= run.time_s[-1]


def test_a_cut_in_the_middle_is_a_clean_error(killed_run, tmp_path):
    folder = tmp_path / "run"
    shutil.copytree(killed_run[0], folder)
    csv = folder / "trajectories.csv"
    lines = csv.read_text().split("\n")
    lines[5] = lines[5][:30]  # a line cut short with whole lines after it: not a cut-off end
    csv.write_text("\n".join(lines))
    r = cli("plot", folder, "--out", tmp_path / "figs")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1
    assert r.stderr.startswith(f"rect-platoon: {csv}: ") and "line 6" in r.stderr


@pytest.fixture(scope="module")
def whole_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("whole")
    kinematic_run(load(LINE).with_overrides(2, 1.0, 0.1), out)
    return out


@pytest.mark.parametrize(
    "key, value, expected",
    [
        ("formation_time_s", "soon", "formation_time_s: expected a number or null, got 'soon'"),
        ("scenario_file", 7, "scenario_file: expected a string or null, got 7"),
        ("net_file", ["a"], "net_file: expected a string or null, got ['a']"),
        ("seed", 1.5, "seed: expected an integer or null, got 1.5"),
        ("step_s", True, "step_s: expected a number or null, got True"),
        ("status", "done", "status: expected one of completed, interrupted, terminated, failed"),
    ],
)
@pytest.mark.parametrize("command", ["plot", "report"])
def test_wrong_types_in_summary_are_one_line(
    whole_run, tmp_path, capsys, key, value, expected, command
):
    folder = tmp_path / "run"
    shutil.copytree(whole_run, folder)
    s = json.loads((folder / "summary.json").read_text())
    s[key] = value
    (folder / "summary.json").write_text(json.dumps(s))
    capsys.readouterr()
    assert cli_module.main([command, str(folder), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"rect-platoon: {folder / 'summary.json'}: {expected}")
    assert err.count("\n") == 1 and not (tmp_path / "o").exists()


def test_wrong_types_in_summary_are_one_line_from_the_shell(whole_run, tmp_path):
    folder = tmp_path / "run"
    shutil.copytree(whole_run, folder)
    s = json.loads((folder / "summary.json").read_text())
    s["formation_time_s"] = "soon"
    (folder / "summary.json").write_text(json.dumps(s))
    for command in ("plot", "report"):
        r = cli(command, folder, "--out", tmp_path / command)
        assert r.returncode == 2 and r.stderr == (
            f"rect-platoon: {folder / 'summary.json'}: formation_time_s: "
            "expected a number or null, got 'soon'\n"
        )


def test_a_non_utf8_scenario_file_does_not_break_plot_or_report(whole_run, tmp_path, capsys):
    folder = tmp_path / "run"
    shutil.copytree(whole_run, folder)
    bad = tmp_path / "latin1.toml"
    bad.write_bytes('[scenario]\nname = "caf\u00e9"\n'.encode("latin-1"))
    s = json.loads((folder / "summary.json").read_text())
    s["scenario_file"] = str(bad)
    (folder / "summary.json").write_text(json.dumps(s))
    capsys.readouterr()
    assert cli_module.main(["report", str(folder), "--out", str(tmp_path / "report.html")]) == 0
    page = (tmp_path / "report.html").read_text()
    assert "Not a kinematic scenario file" in page and "utf-8" in page.lower()
    assert "caf\ufffd" in page  # the text as it reads, undecodable bytes marked
    assert cli_module.main(["plot", str(folder), "--out", str(tmp_path / "figs")]) == 0
    assert capsys.readouterr().err == ""


def test_sigterm_asks_for_a_stop_and_a_second_one_terminates_at_once():
    from rect_platoon.progress import Terminated, stop_at_step_end

    before = signal.signal(signal.SIGTERM, signal.SIG_DFL)  # as a plain process has it
    try:
        with stop_at_step_end() as stop:
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(0.01)  # the handler runs on the main thread's next bytecode
            assert stop.requested and stop.signal == signal.SIGTERM
            with pytest.raises(Terminated):
                stop.raise_stop()
            with pytest.raises(Terminated):
                os.kill(os.getpid(), signal.SIGTERM)
                time.sleep(1.0)
        assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL
    finally:
        signal.signal(signal.SIGTERM, before)


def test_error_mid_run_under_libsumo_fails_the_run_and_closes_sumo(tmp_path, monkeypatch):
    """An error from our controller mid-run in a SUMO run: the run fails with its whole steps
    and SUMO is closed the ordinary way, so a new libsumo run in this process works."""
    from rect_platoon.cosim import run as cosim_run

    scenario = load(SUMO_LINE).with_overrides(None, 2.0, 0.1)
    raise_at_call(monkeypatch, 6)
    with pytest.raises(RunFailed) as e:
        cosim_run(scenario, tmp_path / "a")
    assert "FloatingPointError: injected" in str(e.value) and "\n" not in str(e.value)
    s = strict_json(tmp_path / "a" / "summary.json")
    assert s["status"] == "failed" and s["error"] == str(e.value)
    tr = whole_steps(tmp_path / "a" / "trajectories.csv")
    assert s["steps"] == tr.time_s.nunique() and not (tmp_path / "a" / "watchdog.txt").exists()
    monkeypatch.undo()
    again = cosim_run(scenario, tmp_path / "b")
    assert again.summary["status"] == "completed"
