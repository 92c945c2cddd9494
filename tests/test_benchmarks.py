"""Benchmarks cannot rot: every script in benchmarks/ runs in its smoke mode (tiny N, one
repeat) and must finish cleanly. A new benchmark is found by the glob; one without a
``--smoke`` flag fails here (argparse exits 2 on the unknown flag)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = sorted((ROOT / "benchmarks").glob("*.py"))


def test_the_benchmarks_are_found():
    names = {p.name for p in SCRIPTS}
    expected = {"scale.py", "recorder.py", "report_bench.py", "sweep_throughput.py"}
    expected |= {"crowds.py", "crowd_floor.py", "traffic.py", "plugin_step.py"}
    assert expected <= names


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.name)
def test_benchmark_runs_in_smoke_mode(script):
    r = subprocess.run(
        [sys.executable, str(script), "--smoke"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert r.returncode == 0, f"{script.name} --smoke failed:\n{r.stderr[-3000:]}"
    assert "Traceback" not in r.stderr
    assert any(ch.isdigit() for ch in r.stdout), f"{script.name} printed no figures"


def test_traffic_benchmark_reports_a_failed_run_and_goes_on(tmp_path, capsys):
    """A run that fails (here: a route from an edge the network does not have) is a row
    marked failed with its one-line error, in a separate process; the table still prints."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("traffic", ROOT / "benchmarks" / "traffic.py")
    traffic = importlib.util.module_from_spec(spec)
    sys.modules["traffic"] = traffic  # its dataclasses look their module up there
    try:
        spec.loader.exec_module(traffic)
    finally:
        del sys.modules["traffic"]
    net = traffic.Network("grid6", "grid6.sumocfg", "no_such_edge", "gneE29", 5.0, 5.0)
    info = traffic.run_in_process(net, "platoon", tmp_path / "run")
    assert "no_such_edge" in info["failed"] and "\n" not in info["failed"]
    traffic.print_table([info])
    assert "FAILED" in capsys.readouterr().out


def test_plugin_step_times_the_import_itself():
    """The fresh process's import figure is the import's: it once read 0.0 ms because the
    benchmark's own set-up had imported the bridge before the clock started."""
    r = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "plugin_step.py"), "--smoke"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert r.returncode == 0, r.stderr[-3000:]
    imports = [line.split(":")[1].split("/") for line in r.stdout.splitlines() if "import:" in line]
    assert imports, r.stdout
    for wall, cpu in imports:
        assert float(wall) > 10.0 and float(cpu) > 10.0  # numpy, scipy, shapely, numba: 100s of ms
