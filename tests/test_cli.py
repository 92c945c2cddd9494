"""The command line: a real run, bad input (one line, exit 2, no traceback), interruption."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time

import pandas as pd
import pytest
from cli_helper import LINE, ROOT, cli

from rect_platoon.recording import OBSTACLE_COLUMNS, TRAJECTORY_COLUMNS


def test_run_writes_the_schema(tmp_path):
    r = cli("run", LINE, "--out", tmp_path, "--duration", "2", "--step", "0.1", "--seed", "3")
    assert r.returncode == 0, r.stderr
    tr = pd.read_csv(tmp_path / "trajectories.csv")
    ob = pd.read_csv(tmp_path / "obstacles.csv")
    assert tuple(tr.columns) == TRAJECTORY_COLUMNS and tuple(ob.columns) == OBSTACLE_COLUMNS
    assert len(tr) == 15 * 21 and tr.time_s.max() == pytest.approx(2.0)
    assert len(ob) == 5 * 21 and set(ob.kind) == {"rect", "circle"}
    assert set(tr["mode"]) <= {"tracking", "escaping", "yielding"}
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["steps"] == 20 and s["seed"] == 3 and not s["interrupted"]


def _bad(tmp_path, text):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    return p, cli("run", p, "--out", tmp_path / "out")


@pytest.mark.parametrize(
    "text, field",
    [
        ("[agents]\ncount = 3\ncolour = 'red'\n", "agents.colour"),
        ("[controller]\nc1 = 'big'\n", "controller.c1"),
        ("[agents]\nlength_m = -3.0\n", "agents.length_m"),
        (
            "[agents]\ncount = 2\ninitial = 'explicit'\nposes = [[0, 0, 0], [1, 0, 0]]\n",
            "agents.initial",
        ),
        (
            "[[obstacles]]\nkind = 'rect'\nx_m = 0\ny_m = 0\nlength_m = 2\nwidth_m = 0\n",
            "obstacles[0].width_m",
        ),
        ("[scenario]\nstep_s = 0\n", "scenario.step_s"),
        ("[agents]\ncount = 2\nlength_m = [3.0]\n", "agents.length_m"),
        ("[agents]\ncount = 2\nwidth_m = [1.0, -1.0]\n", "agents.width_m"),
        ("[agents]\ncomm_range_m = 3.0\n", "agents.comm_range_m"),
        ("[formation]\nkind = 'blob'\n", "formation.kind"),
        (
            "[agents]\ncount = 1\ninitial = 'explicit'\nposes = [[0, 0, 0]]\n"
            "[[obstacles]]\nkind = 'circle'\nx_m = 1.0\ny_m = 0.0\nradius_m = 1.0\n",
            "overlaps obstacle circle0",
        ),
        ("[scenery]\nx = 1\n", "[scenery]"),
        ("[agents\n", "not valid TOML"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, text, field):
    p, r = _bad(tmp_path, text)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr
    assert str(p) in lines[0] and field in lines[0]
    assert not (tmp_path / "out").exists()


def test_missing_file(tmp_path):
    r = cli("run", tmp_path / "nope.toml")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1
    assert "nope.toml" in r.stderr and "no such scenario file" in r.stderr


def test_interrupt_keeps_what_was_recorded(tmp_path):
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "rect_platoon",
            "run",
            str(LINE),
            "--out",
            str(tmp_path),
            "--duration",
            "400",
        ],
        cwd=ROOT,
        # a shell's background job (a CI run started with &) ignores SIGINT, and the run
        # would inherit that: Python then installs no KeyboardInterrupt at all
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    csv = tmp_path / "trajectories.csv"
    deadline = time.time() + 60
    while time.time() < deadline and (not csv.exists() or csv.stat().st_size < 20000):
        time.sleep(0.2)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and "Traceback" not in err
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["interrupted"] and 0 < s["end_time_s"] < 400
    tr = pd.read_csv(csv)
    assert len(tr) >= 15 and len(tr) % 15 == 0  # whole steps only


def test_first_ctrl_c_asks_for_a_stop_and_the_second_interrupts():
    import os

    from rect_platoon.progress import stop_at_step_end

    # as in an interactive session (a background job, CI started with &, ignores SIGINT)
    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with stop_at_step_end() as stop:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.01)  # the handler runs on the main thread's next bytecode
            assert stop.requested  # and nothing was raised
            with pytest.raises(KeyboardInterrupt):
                os.kill(os.getpid(), signal.SIGINT)
                time.sleep(1.0)
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    finally:
        signal.signal(signal.SIGINT, before)
