"""Hostile scenario files: a mutation table over every field of every shipped scenario.

Each case is one shipped file with one field changed (nan, inf, -inf, 0, -1, 1e308, 1e-300, a
wrong type, deleted), or one of the hand-made cases of issue 14, run as
``rect-platoon run F --out D --no-plots --quiet --duration 2``. Its outcome is one of

* ``clean error``: exit 2, exactly one line on stderr, starting ``rect-platoon: `` and naming
  the file, no traceback;
* ``valid run``: exit 0, every number of the CSVs finite where a number is expected,
  summary.json strict JSON, and the shapely oracle finds no overlap;
* ``traceback``, ``hang`` (not done within the timeout), ``wrong accept`` (exit 0 but the
  records break the above) or ``bad error`` (any other exit, or an error not on one line).

Kinematic cases, and every case the scenario checks reject, run in this process through
:func:`rect_platoon.cli.main` (a hang is cut by SIGALRM); a case that would start SUMO runs in
a process of its own (libsumo runs one simulation per process, and a hang inside SUMO cannot
be interrupted from Python). Used by tests/test_fuzz_inputs.py (a subset) and
scripts/fuzz_inputs.py (the whole table).
"""

from __future__ import annotations

import contextlib
import copy
import io
import json
import math
import signal
import subprocess
import sys
import time
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from oracle import min_gaps

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = sorted((ROOT / "scenarios").glob("*.toml"))
DURATION = "2"
DELETE = object()
MUTATIONS = {
    "nan": math.nan,
    "inf": math.inf,
    "-inf": -math.inf,
    "0": 0,
    "-1": -1,
    "1e308": 1e308,
    "1e-300": 1e-300,
    "wrong type": None,  # chosen per field: a string for a number, a number for a string
    "deleted": DELETE,
}
OUTCOMES = ("clean error", "valid run", "traceback", "hang", "wrong accept", "bad error")
# columns that must hold a finite number in every row (gaps are empty where nothing is near)
TRAJECTORY_NUMBERS = (
    "time_s",
    "x_m",
    "y_m",
    "heading_rad",
    "length_m",
    "width_m",
    "ref_x_m",
    "ref_y_m",
    "ref_heading_rad",
    "form_x_m",
    "form_y_m",
    "form_heading_rad",
)
OPTIONAL_NUMBERS = ("min_agent_gap_m", "min_obstacle_gap_m")
OBSTACLE_NUMBERS = {
    "rect": ("time_s", "x_m", "y_m", "heading_rad", "length_m", "width_m"),
    "circle": ("time_s", "x_m", "y_m", "radius_m"),
}


@dataclass(frozen=True)
class Case:
    """One hostile scenario: ``source`` with ``raw`` as its (changed) table."""

    source: Path
    field: str  # "section.key", "obstacles[k].key", or a hand-made case's name
    mutation: str
    raw: dict | None  # None: ``text`` is the file's content
    text: bytes | None = None

    @property
    def name(self) -> str:
        return f"{self.source.stem}:{self.field}={self.mutation}"


# ----- writing TOML -------------------------------------------------------------------------------
def _value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)  # a TOML basic string for what we write
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {v!r} as TOML")


def dumps(raw: dict) -> str:
    """A scenario table as TOML (tables of values, and the [[obstacles]] array)."""
    lines = []
    for section, table in raw.items():
        rows = table if isinstance(table, list) else [table]
        for row in rows:
            lines.append(f"[[{section}]]" if isinstance(table, list) else f"[{section}]")
            lines += [f"{k} = {_value(v)}" for k, v in row.items()]
    return "\n".join(lines) + "\n"


def _absolute(raw: dict, source: Path) -> dict:
    """Paths in the file made absolute, so that the changed copy can live anywhere."""
    raw = copy.deepcopy(raw)
    here = source.parent
    sc = raw.get("scenario")
    if isinstance(sc, dict) and isinstance(sc.get("extends"), str):
        sc["extends"] = str((here / sc["extends"]).resolve())
    sumo = raw.get("sumo")
    if isinstance(sumo, dict):

        def absolute(f):  # ${SUMO_HOME}/... is kept: it means the same anywhere
            return str((here / f).resolve()) if isinstance(f, str) and f[:1] != "$" else f

        for key in ("config_file", "net_file", "route_files", "additional_files"):
            v = sumo.get(key)
            if isinstance(v, str):
                sumo[key] = absolute(v)
            elif isinstance(v, list):
                sumo[key] = [absolute(f) for f in v]
    return raw


# ----- the table ----------------------------------------------------------------------------------
def _wrong_type(value):
    if isinstance(value, str):
        return 1.5
    if isinstance(value, list) and value and isinstance(value[0], str):
        return "x"
    return "x" if not isinstance(value, bool) else 1


def _fields(raw: dict):
    """(label, container, key) of every field of a parsed scenario file."""
    for section, table in raw.items():
        if isinstance(table, list):
            for k, row in enumerate(table):
                for key in row:
                    yield f"{section}[{k}].{key}", (section, k), key
        else:
            for key in table:
                yield f"{section}.{key}", (section, None), key


def _changed(raw, where, key, value) -> dict:
    raw = copy.deepcopy(raw)
    section, k = where
    table = raw[section] if k is None else raw[section][k]
    if value is DELETE:
        del table[key]
    else:
        table[key] = value
    return raw


def mutation_cases(sources=SCENARIOS) -> list[Case]:
    """Every field of every file, each with every mutation."""
    out = []
    for source in sources:
        raw = tomllib.loads(source.read_text())
        for label, where, key in _fields(raw):
            section, k = where
            old = raw[section][key] if k is None else raw[section][k][key]
            for name, value in MUTATIONS.items():
                if name == "wrong type":
                    value = _wrong_type(old)
                out.append(
                    Case(source, label, name, _absolute(_changed(raw, where, key, value), source))
                )
    return out


def _edit(source, field, mutation, change) -> Case:
    path = ROOT / "scenarios" / source
    raw = tomllib.loads(path.read_text())
    change(raw)
    return Case(path, field, mutation, _absolute(raw, path))


def _set(section, **values):
    return lambda raw: raw.setdefault(section, {}).update(values)


def _obstacle(k, **values):
    return lambda raw: raw["obstacles"][k].update(values)


def _duplicate_obstacle(raw):
    raw["obstacles"].append(dict(raw["obstacles"][0], x_m=150.0))


def handmade_cases() -> list[Case]:
    """Issue 14's own examples that one mutation of a present field does not make."""
    line, street, circle = (
        "paper_line_obstacles.toml",
        "street_parked_pedestrians.toml",
        ("sumo_paper_circle.toml"),
    )
    out = [
        _edit("paper_circle.toml", "agents.count", "100000", _set("agents", count=100000)),
        _edit("paper_circle.toml", "agents.count", "2000", _set("agents", count=2000)),
        _edit(
            "paper_circle.toml",
            "controller.min/max_substep_s",
            "1e-300",
            _set("controller", min_substep_s=1e-300, max_substep_s=1e-300),
        ),
        _edit("paper_circle.toml", "scenario.step_s", "1e-9", _set("scenario", step_s=1e-9)),
        _edit("paper_circle.toml", "scenario.duration_s", "1e7", _set("scenario", duration_s=1e7)),
        _edit(
            "paper_circle.toml",
            "controller.guard_fraction",
            "1",
            _set("controller", guard_fraction=1),
        ),
        _edit(
            "paper_circle.toml",
            "agents.max_speed_mps",
            "inf",
            _set("agents", max_speed_mps=math.inf),
        ),
        _edit(
            "paper_circle.toml", "agents.initial", "explicit", _set("agents", initial="explicit")
        ),
        _edit(line, "obstacles[0].vx_mps", "nan", _obstacle(0, vx_mps=math.nan)),
        _edit(line, "obstacles[0].vx_mps", "1e308", _obstacle(0, vx_mps=1e308)),
        _edit(line, "obstacles[0].kind", "['a']", _obstacle(0, kind=["a"])),
        _edit(line, "obstacles[0].id", "duplicate", _duplicate_obstacle),
        _edit(
            street,
            "sumo.sumo_args",
            "--remote-port 1",
            _set("sumo", sumo_args=["--remote-port", "1"]),
        ),
        _edit(
            street,
            "sumo.sumo_args",
            "--num-clients 2",
            _set("sumo", sumo_args=["--num-clients", "2"]),
        ),
        _edit(street, "sumo.sumo_args", "--bogus", _set("sumo", sumo_args=["--bogus"])),
        _edit(street, "sumo.sumo_args", "--version", _set("sumo", sumo_args=["--version"])),
        _edit(street, "sumo.api", "traci-gui", _set("sumo", api="traci-gui")),
        _edit(street, "sumo.api", "traci", _set("sumo", api="traci")),
        _edit(street, "sumo.depart_lane", "99", _set("sumo", depart_lane=99)),
        _edit(street, "sumo.path_lane_index", "99", _set("sumo", path_lane_index=99)),
        _edit(street, "sumo.route_edges", "[]", _set("sumo", route_edges=[])),
        _edit(circle, "sumo.route_edges", "[]", _set("sumo", route_edges=[])),
        _edit(circle, "sumo.route_edges", "unknown", _set("sumo", route_edges=["nope"])),
        _edit(circle, "sumo.route_edges", "unconnected", _set("sumo", route_edges=["WE", "WE"])),
        _edit(circle, "sumo.vtype", "unknown", _set("sumo", vtype="nope")),
        _edit(circle, "scenario.step_s", "1e6", _set("scenario", step_s=1e6)),
        _edit(circle, "scenario.step_s", "0.0015", _set("scenario", step_s=0.0015)),
        _edit(street, "scenario.step_s", "10", _set("scenario", step_s=10.0)),
        _edit(street, "scenario.step_s", "3600", _set("scenario", step_s=3600.0)),
        _edit(street, "formation.speed_mps", "-1", _set("formation", speed_mps=-1.0)),
        _edit(street, "sumo.route", "unknown", _set("sumo", route="nope")),
    ]
    utf = ROOT / "scenarios" / "paper_circle.toml"
    out.append(Case(utf, "file", "not UTF-8", None, b'[scenario]\nname = "caf\xe9"\n'))
    return out


def all_cases() -> list[Case]:
    return mutation_cases() + handmade_cases()


# ----- running and judging one case ---------------------------------------------------------------
class _Hang(BaseException):
    """Raised by SIGALRM inside a run that takes too long (not an Exception: nothing in the
    run may swallow it)."""


def write_case(case: Case, folder: Path) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    f = folder / "case.toml"
    f.write_bytes(case.text if case.raw is None else dumps(case.raw).encode())
    return f


def starts_sumo(f: Path) -> bool:
    """Whether the case gets past the scenario checks and is a SUMO scenario."""
    from rect_platoon.scenario import ScenarioError, load

    try:
        return load(f).with_overrides(duration_s=float(DURATION)).sumo is not None
    except ScenarioError:
        return False


def run_case(case: Case, folder: Path, timeout_s: float = 60.0) -> tuple[str, str]:
    """(outcome, detail) of one case, run in ``folder``."""
    f = write_case(case, folder)
    out = folder / "out"
    argv = ["run", str(f), "--out", str(out), "--no-plots", "--quiet", "--duration", DURATION]
    if starts_sumo(f):
        try:
            r = subprocess.run(
                [sys.executable, "-m", "rect_platoon", *argv],
                capture_output=True,
                text=True,
                timeout=timeout_s,
                cwd=folder,
            )
        except subprocess.TimeoutExpired:
            return "hang", f"not done in {timeout_s:g} s"
        code, err = r.returncode, r.stderr
        if "Traceback" in err:
            return "traceback", err.strip().splitlines()[-1]
    else:
        code, err = _in_process(argv, timeout_s)
        if isinstance(code, str):
            return code, err
    return judge(f, out, code, err)


def _in_process(argv, timeout_s):
    from rect_platoon.cli import main

    def alarm(signum, frame):
        raise _Hang

    err = io.StringIO()
    old = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, timeout_s)
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            code = main(argv)
    except _Hang:
        return "hang", f"not done in {timeout_s:g} s"
    except SystemExit as e:
        code = e.code
    except BaseException as e:  # noqa: BLE001 - what escapes main() is what a user sees
        return "traceback", f"{type(e).__name__}: {str(e)[:200]}"
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    return code, err.getvalue()


def judge(f: Path, out: Path, code, err: str) -> tuple[str, str]:
    """The outcome of a finished run from its exit code, its stderr and its records."""
    lines = err.strip().splitlines()
    if code == 2:
        one = (
            len(lines) == 1
            and lines[0].startswith("rect-platoon: ")
            and str(f) in lines[0]
            and "Traceback" not in err
        )
        return ("clean error" if one else "bad error"), (
            lines[0] if len(lines) == 1 else err[-300:]
        )
    if code != 0:
        return "bad error", f"exit {code}: {err[-300:]}"
    problem = records_problem(out)
    return ("wrong accept", problem) if problem else ("valid run", "")


def records_problem(out: Path) -> str | None:
    """What is wrong with a finished run's records, or None."""
    try:
        json.loads((out / "summary.json").read_text(), parse_constant=_no_constant)
    except (OSError, ValueError) as e:
        return f"summary.json: {e}"
    tr = pd.read_csv(out / "trajectories.csv")
    if not len(tr):
        return "trajectories.csv: no rows"
    for col in TRAJECTORY_NUMBERS:
        v = pd.to_numeric(tr[col], errors="coerce").to_numpy(dtype=float)
        if not np.all(np.isfinite(v)):
            return f"trajectories.csv: {col}: {int((~np.isfinite(v)).sum())} rows not finite"
    for col in OPTIONAL_NUMBERS:
        raw = tr[col]
        v = pd.to_numeric(raw, errors="coerce")
        if (raw.notna() & ~np.isfinite(v.fillna(np.nan))).any():
            return f"trajectories.csv: {col}: a value not finite"
    ob = pd.read_csv(out / "obstacles.csv")
    for kind, cols in OBSTACLE_NUMBERS.items():
        rows = ob[ob.kind == kind]
        for col in cols:
            v = pd.to_numeric(rows[col], errors="coerce").to_numpy(dtype=float)
            if not np.all(np.isfinite(v)):
                return f"obstacles.csv: {kind} {col}: not finite"
    aa, ao = min_gaps(out)
    if aa < 0 or ao < 0:
        return f"shapely: overlap (least agent gap {aa:g}, obstacle gap {ao:g})"
    return None


def _no_constant(name):
    raise ValueError(f"not JSON: {name}")


def run_table(cases, folder: Path, timeout_s=60.0, log=None) -> dict[str, list]:
    """Every case run; the cases by outcome (each with its detail)."""
    by = {o: [] for o in OUTCOMES}
    for k, case in enumerate(cases):
        t0 = time.monotonic()
        outcome, detail = run_case(case, folder / f"c{k}", timeout_s)
        by[outcome].append((case.name, detail, time.monotonic() - t0))
        if log is not None:
            took = time.monotonic() - t0
            log(f"{k + 1}/{len(cases)} {outcome:13s} {took:6.2f}s {case.name} {detail[:150]}")
    return by
