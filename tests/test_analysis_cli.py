"""``rect-platoon plot | animate | report | compare`` and ``run``'s figures, end to end.

Bad input is one line ``rect-platoon: <path>: <what is wrong>`` on stderr and exit code 2.
"""

from __future__ import annotations

import shutil
import subprocess
import sys

import pandas as pd
import pytest
from cli_helper import LINE, ROOT, cli

from rect_platoon.cli import main
from rect_platoon.kinematic import run as kinematic_run
from rect_platoon.scenario import load

SCHEMA = " (schema: rect_platoon.recording)"


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    kinematic_run(load(LINE).with_overrides(2, 3.0, 0.1), out)
    return out


def test_run_writes_the_figures_unless_told_not_to(tmp_path):
    r = cli("run", LINE, "--out", tmp_path / "a", "--duration", "1", "--step", "0.25")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "a" / "paper.png").exists() and (tmp_path / "a" / "gaps.png").exists()
    assert r.stderr == ""  # not a terminal: no progress bar
    r = cli("run", LINE, "--out", tmp_path / "b", "--duration", "1", "--step", "0.25", "--no-plots")
    assert r.returncode == 0, r.stderr
    assert not list((tmp_path / "b").glob("*.png"))


def test_plot_report_animate_compare(run_dir, tmp_path):
    r = cli("plot", run_dir, "--out", tmp_path / "figs")
    assert r.returncode == 0, r.stderr
    assert len(list((tmp_path / "figs").glob("*.png"))) == 7
    r = cli("report", run_dir, "--out", tmp_path / "report.html")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "report.html").read_text().count("data:image/png;base64,") == 7
    r = cli("animate", run_dir, "--out", tmp_path / "a.gif", "--max-frames", "4", "--quiet")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "a.gif").read_bytes()[:6] == b"GIF89a"
    other = tmp_path / "other"
    shutil.copytree(run_dir, other)
    r = cli("compare", run_dir, other, "--out", tmp_path / "cmp")
    assert r.returncode == 0, r.stderr
    assert "min_agent_gap_m" in r.stdout and "formation_time_s" in r.stdout
    table = pd.read_csv(tmp_path / "cmp" / "compare.csv", index_col="metric")
    assert table.shape[1] == 2
    assert (tmp_path / "cmp" / "compare_gaps.png").exists()


def test_bad_input_from_the_shell_is_one_line(tmp_path):
    r = cli("report", tmp_path / "nope")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.strip() == f"rect-platoon: {tmp_path / 'nope'}: no such run folder or CSV file"


def _bad_folder(run_dir, tmp_path, edit):
    folder = tmp_path / "bad"
    shutil.copytree(run_dir, folder)
    edit(folder / "trajectories.csv")
    return folder


def _drop(*cols):
    def edit(p):
        pd.read_csv(p).drop(columns=list(cols)).to_csv(p, index=False)

    return edit


def _add(col):
    def edit(p):
        pd.read_csv(p).assign(**{col: 1.0}).to_csv(p, index=False)

    return edit


def _header_only(p):
    p.write_text(p.read_text().splitlines()[0] + "\n")


@pytest.mark.parametrize(
    "edit, what",
    [
        (_drop("heading_rad", "form_y_m"), f"missing columns heading_rad, form_y_m{SCHEMA}"),
        (_drop("mode"), f"missing column mode{SCHEMA}"),
        (_add("speed_mps"), f"unknown column speed_mps{SCHEMA}"),
        (lambda p: p.write_text(""), "empty file (no header line)"),
        (_header_only, "no rows (an empty run)"),
    ],
)
@pytest.mark.parametrize("command", ["plot", "report", "animate", "compare"])
def test_bad_csv_is_one_line_and_exit_2(run_dir, tmp_path, capsys, edit, what, command):
    folder = _bad_folder(run_dir, tmp_path, edit)
    args = [command, str(folder)] + ([str(run_dir)] if command == "compare" else [])
    assert main(args + ["--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err == f"rect-platoon: {folder / 'trajectories.csv'}: {what}\n"
    assert not (tmp_path / "out").exists()


def test_no_run_folder(tmp_path, capsys):
    assert main(["plot", str(tmp_path)]) == 2
    assert capsys.readouterr().err == (
        f"rect-platoon: {tmp_path}: not a run folder (no trajectories.csv)\n"
    )
    assert main(["compare", str(tmp_path)]) == 2
    assert "two or more" in capsys.readouterr().err


def test_bad_animate_options(run_dir, capsys):
    assert main(["animate", str(run_dir), "--fps", "0"]) == 2
    assert capsys.readouterr().err.startswith("rect-platoon: --fps: expected a positive")


class _Tty:
    """A terminal stand-in for the progress bar."""

    def __init__(self, tty=True):
        self.text, self.tty = "", tty

    def isatty(self):
        return self.tty

    def write(self, s):
        self.text += s

    def flush(self):
        pass


def test_progress_bar_only_on_a_terminal_and_not_quiet():
    from rect_platoon.progress import Progress

    cases = ((_Tty(), False, True), (_Tty(), True, False), (_Tty(tty=False), False, False))
    for stream, quiet, shown in cases:
        p = Progress(10.0, quiet, label="run x", stream=stream)
        for t in (0.0, 2.5, 2.501, 10.0):
            p.show(t)
        p.done()
        assert bool(stream.text) == shown
    drawn = cases[0][0].text
    # one redraw per new percent (2.501 s is still 25 %), ending on a new line
    assert drawn.count("\r") == 3 and drawn.endswith("100 %  10.00 / 10.00 s\n")
    assert "run x [#######" in drawn


def test_run_shows_a_progress_bar_on_a_terminal(tmp_path):
    import os
    import pty

    master, slave = pty.openpty()
    try:
        r = subprocess.run(
            [sys.executable, "-m", "rect_platoon", "run", str(LINE), "--out", str(tmp_path),
             "--duration", "1", "--step", "0.25", "--no-plots"],
            stdout=subprocess.PIPE, stderr=slave, cwd=ROOT, check=False, timeout=120,
        )  # fmt: skip
    finally:
        os.close(slave)
    seen = b""
    while True:
        try:
            chunk = os.read(master, 65536)
        except OSError:
            break
        if not chunk:
            break
        seen += chunk
    os.close(master)
    assert r.returncode == 0
    text = seen.decode()
    assert "run paper_line_obstacles [" in text and "100 %" in text
