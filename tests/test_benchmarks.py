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
    assert {
        "scale.py",
        "recorder.py",
        "report_bench.py",
        "sweep_throughput.py",
        "plugin_step.py",
    } <= names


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
