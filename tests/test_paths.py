"""Nothing is written or deleted outside the run folder or the sweep folder, whatever the names
in the files; and SUMO's TraCI server is ours alone (real SUMO, traci).

Each hostile case runs from a working folder four levels inside ``tmp_path``, so that a name
climbing out of ``runs/`` (or an absolute name pointing into ``tmp_path``) would land in the
snapshot of ``tmp_path`` taken before and after.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import psutil
import pytest
from oracle import min_gaps

from rect_platoon import cli
from rect_platoon.paths import PLAIN_NAME, is_inside, is_plain_name
from rect_platoon.sumo_bridge import SumoError, start
from rect_platoon.sweep import SweepError, load_sweep, run_sweep
from rect_platoon.sweep.execute import run_one

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"
CIRCLE = SCENARIOS / "paper_circle.toml"


def _hostile(tmp_path) -> list[str]:
    return [
        "../../ESCAPED",
        "../../../../../ESCAPED",
        str(tmp_path / "ABSOLUTE"),
        "a/b",
        "a\\b",
        "..",
        ".",
        "",
        "   ",
        "c:escaped",
        "nul\x00byte",
        "new\nline",
    ]


def _tree(root: Path) -> set[str]:
    """Every file, folder and link under ``root`` (links not followed)."""
    out = set()
    for d, dirs, files in os.walk(root):
        for n in dirs + files:
            out.add(os.path.relpath(os.path.join(d, n), root))
    return out


@pytest.fixture
def cwd(tmp_path, monkeypatch):
    here = tmp_path / "w1" / "w2" / "w3" / "w4"
    here.mkdir(parents=True)
    monkeypatch.chdir(here)
    return here


def _scenario(folder: Path, name, duration_s=0.2) -> Path:
    f = folder / "s.toml"
    f.write_text(
        f'[scenario]\nextends = "{CIRCLE}"\nname = {json.dumps(name)}\n'
        f"duration_s = {duration_s}\n[agents]\ncount = 3\n"
    )
    return f


def test_plain_names():
    for ok in ("paper_circle", "run 1", "a.b", ".hidden", "x-1f0c9a3b2d4e", "élan"):
        assert is_plain_name(ok), ok
    for bad in ("../x", "/x", "a/b", "a\\b", "..", ".", "", " ", "a..b", "c:x", "a\x00b", 5, None):
        assert not is_plain_name(bad), bad


def test_is_inside(tmp_path):
    (tmp_path / "root" / "child").mkdir(parents=True)
    (tmp_path / "out").mkdir()
    (tmp_path / "root" / "link").symlink_to(tmp_path / "out")
    root = tmp_path / "root"
    assert is_inside(root, root / "child") and is_inside(root, root / "new" / "deeper")
    assert not is_inside(root, root) and not is_inside(root, root / ".." / "out")
    assert not is_inside(root, root / "link") and not is_inside(root, tmp_path / "out")


def test_hostile_scenario_names_are_one_line_errors_and_write_nothing(tmp_path, cwd, capsys):
    for name in _hostile(tmp_path):
        f = _scenario(tmp_path, name)
        before = _tree(tmp_path)
        for out in ([], ["--out", str(cwd / "given")]):  # rejected with --out too: one rule
            assert cli.main(["run", str(f), "--quiet", "--no-plots", *out]) == 2, name
            err = capsys.readouterr().err.strip().splitlines()
            assert err == [f"rect-platoon: {f}: scenario.name: got {name!r}, expected {PLAIN_NAME}"]
        assert _tree(tmp_path) == before, name


def test_a_plain_name_runs_into_runs_name_only(tmp_path, cwd, capsys):
    f = _scenario(tmp_path, "my run")
    before = _tree(tmp_path)
    assert cli.main(["run", str(f), "--quiet", "--no-plots"]) == 0
    new = _tree(tmp_path) - before
    assert new == {"w1/w2/w3/w4/runs"} | {p for p in new if p.startswith("w1/w2/w3/w4/runs/my run")}
    assert (cwd / "runs" / "my run" / "summary.json").is_file()


def test_a_file_stem_that_is_not_a_plain_name_is_refused(tmp_path, cwd, capsys):
    f = tmp_path / "..toml"  # no scenario.name: the name is the stem, "."
    f.write_text("[scenario]\nduration_s = 0.2\n")
    before = _tree(tmp_path)
    assert cli.main(["run", str(f), "--quiet", "--no-plots"]) == 2
    assert "scenario.name: got '.'" in capsys.readouterr().err
    assert _tree(tmp_path) == before


def _sweep_file(folder: Path, sweep_name, group_name, params="") -> Path:
    f = folder / "sw.toml"
    f.write_text(
        f"[sweep]\nname = {json.dumps(sweep_name)}\ntimeout_s = 120\n"
        f'[params]\n"scenario.duration_s" = 0.2\n{params}'
        f'[[group]]\nname = {json.dumps(group_name)}\nbase = "{CIRCLE}"\n'
        f'[group.params]\n"agents.count" = 2\n[group.agents_layout]\narea_m = [-20, 20, -20, 20]\n'
    )
    return f


def test_hostile_sweep_and_group_names_are_one_line_errors_and_write_nothing(tmp_path, cwd, capsys):
    cases = [(n, "g", "sweep.name") for n in _hostile(tmp_path)]
    cases += [("s", n, "group[0].name") for n in _hostile(tmp_path)]
    for sweep_name, group_name, field in cases:
        f = _sweep_file(tmp_path, sweep_name, group_name)
        before = _tree(tmp_path)
        assert cli.main(["sweep", str(f), "--quiet", "--workers", "1"]) == 2, (
            sweep_name,
            group_name,
        )
        err = capsys.readouterr().err.strip().splitlines()
        bad = sweep_name if field == "sweep.name" else group_name
        assert err == [f"rect-platoon: {f}: {field}: got {bad!r}, expected {PLAIN_NAME}"]
        assert _tree(tmp_path) == before, (sweep_name, group_name)


def test_a_sweep_overriding_scenario_name_is_refused_before_it_runs(tmp_path, cwd, capsys):
    f = _sweep_file(tmp_path, "s", "g", params='"scenario.name" = "../../../../X"\n')
    before = _tree(tmp_path)
    assert cli.main(["sweep", str(f), "--quiet", "--workers", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "scenario.name: got '../../../../X'" in err[0]
    assert _tree(tmp_path) == before


def test_a_sweep_writes_and_deletes_only_inside_its_folder(tmp_path, cwd):
    sweep = load_sweep(_sweep_file(tmp_path, "s", "g"))
    (run,) = sweep.runs
    # a victim outside, where a runs/ link out of the sweep folder would lead
    victim = tmp_path / "victim"
    (victim / run.run_id).mkdir(parents=True)
    (victim / run.run_id / "keep.txt").write_text("mine")
    out = cwd / "sweep"
    out.mkdir()
    (out / "runs").symlink_to(victim)
    before = _tree(tmp_path)
    with pytest.raises(SweepError, match="leads out of the sweep folder"):
        run_sweep(sweep, out, workers=1, quiet=True)
    assert _tree(tmp_path) == before
    # the same with the run's own folder a link out: refused, the victim kept
    (out / "runs").unlink()
    (out / "runs").mkdir()
    (out / "runs" / run.run_id).symlink_to(victim / run.run_id)
    with pytest.raises(SweepError, match="leads out of"):
        run_sweep(sweep, out, workers=1, quiet=True)
    # and a task handed such a folder directly (a Dask task is one) deletes nothing
    with pytest.raises(SweepError, match="nothing deleted"):
        run_one(run.to_dict(), str(out / "runs" / run.run_id), 60)
    with pytest.raises(SweepError, match="nothing deleted"):
        run_one(run.to_dict(), str(out / "runs" / ".."), 60)  # would be the sweep folder
    assert (victim / run.run_id / "keep.txt").read_text() == "mine"
    # a plain sweep into a real folder runs, and everything new is inside it
    (out / "runs" / run.run_id).unlink()
    before = _tree(tmp_path)
    result = run_sweep(sweep, out, workers=1, quiet=True)
    assert list(result.table.status) == ["ok"]
    new = _tree(tmp_path) - before
    assert new and all(p.startswith("w1/w2/w3/w4/sweep/") for p in new), new
    assert (victim / run.run_id / "keep.txt").read_text() == "mine"


# ----- the TraCI server -------------------------------------------------------------------------
def _sumo_args(tmp_path, **extra):
    lines = [
        "[scenario]",
        f'extends = "{SCENARIOS / "sumo_paper_circle.toml"}"',
        "duration_s = 1.0",
        "[sumo]",
        *(f"{k} = {json.dumps(v)}" for k, v in extra.items()),
    ]
    f = tmp_path / "sumo.toml"
    f.write_text("\n".join(lines) + "\n")
    return f


def _sumo_children():
    return [
        p
        for p in psutil.Process().children(recursive=True)
        if any("--remote-port" in a for a in p.cmdline())
    ]


def test_traci_sumo_takes_one_client_and_stops_listening(tmp_path):
    net = ROOT / "sumo_nets" / "open_area" / "open_area.net.xml"
    conn = start(["-n", str(net), "--no-step-log"], api="traci", label="paths_test")
    try:
        procs = _sumo_children()
        assert procs, "no SUMO process with a TraCI server"
        for p in procs:  # the wheel's `sumo` is a Python launcher of the binary: both
            args = p.cmdline()
            assert args[args.index("--num-clients") + 1] == "1", args
        conn.simulationStep()
        listening = [
            c for p in procs for c in p.net_connections(kind="tcp") if c.status == "LISTEN"
        ]
        assert listening == []  # connected: nobody else can connect
    finally:
        conn.close()  # no vehicles: nothing off-road to remove first


def test_a_traci_run_works(tmp_path, capsys):
    f = _sumo_args(tmp_path, api="traci")
    out = tmp_path / "out"
    assert cli.main(["run", str(f), "--out", str(out), "--quiet", "--no-plots"]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["steps"] == 11 and not s["interrupted"]  # t = 0 and ten 0.1 s steps
    assert len(s["controlled_at_end"]) == 15 and s["sumo_collision_count"] == 0
    aa, _ = min_gaps(out)  # shapely, on the CSVs
    assert aa > 0


@pytest.mark.parametrize(
    "api, option", [("libsumo", ["--remote-port", "1"]), ("traci", ["--num-clients=2"])]
)
def test_traci_server_options_in_sumo_args_are_one_line_errors(tmp_path, capsys, api, option):
    # libsumo with --remote-port would wait for a client for ever; traci would get it twice
    f = _sumo_args(tmp_path, api=api, sumo_args=option)
    assert cli.main(["run", str(f), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    # the scenario's own check names it first; start() refuses it too, for library users
    assert len(err) == 1 and f"sumo.sumo_args: got '{option[0]}', expected no " in err[0]
    with pytest.raises(SumoError):
        start(["-n", "x.net.xml", *option], api=api)
