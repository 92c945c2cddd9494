"""``[sumo] config_file``: a user's .sumocfg gives SUMO its inputs and options, the scenario's
other [sumo] keys override them; run for real (libsumo) on one of SUMO's own shipped configs."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pandas as pd
import pytest
import sumo
from cli_helper import cli
from oracle import min_gaps

from rect_platoon.cosim import sumo_args
from rect_platoon.runner import run
from rect_platoon.scenario import ScenarioError, load
from rect_platoon.sumo_bridge import start

ROOT = Path(__file__).resolve().parents[1]
CROSS = ROOT / "scenarios" / "sumo_config_cross.toml"
GAME = Path(sumo.SUMO_HOME).resolve() / "tools" / "game"
OPEN = ROOT / "sumo_nets" / "open_area" / "open_area.net.xml"
STREET = ROOT / "sumo_nets" / "street" / "street.net.xml"


def test_config_file_runs_a_shipped_sumocfg_unchanged(tmp_path):
    config = GAME / "cross.sumocfg"
    before = config.read_bytes()
    s = load(CROSS).with_overrides(duration_s=10.0)
    # the inputs the run needs are read out of the config (its paths are relative to it)
    assert s.sumo["config_file"] == str(config)
    assert s.sumo["net_file"] == str(GAME / "cross" / "cross.net.xml")
    assert s.sumo["route_files"] == [str(GAME / "cross" / "cross.rou.xml")]
    assert s.sumo["additional_files"] == [str(GAME / "cross" / "cross.tls.add.xml")]  # given
    assert sumo_args(s, tmp_path)[:2] == ["-c", str(config)]
    summary = run(s, tmp_path).summary
    assert summary["status"] == "completed"
    assert summary["config_file"] == str(config)
    assert summary["net_file"] == str(GAME / "cross" / "cross.net.xml")
    aa, ao = min_gaps(tmp_path)  # shapely, on the CSVs
    assert aa > 0 and ao > 0
    assert summary["sumo_collision_count"] == 0 and summary["vehicles_lost"] == []
    assert len(summary["controlled_at_end"]) == 3
    # the config's own traffic (its flows' vehicles) ran and was seen
    seen = set(pd.read_csv(tmp_path / "obstacles.csv").obstacle_id)
    flows = {"1_right", "1_left", "1_horizontal", "2_right", "2_left", "2_horizontal"}
    assert any(v.split(".")[0] in flows for v in seen), seen
    # the agents followed the config's route 1_horizontal east along 1fi, 1si
    tr = pd.read_csv(tmp_path / "trajectories.csv")
    lead = tr[tr.agent_id == "agent0"]
    assert lead.x_m.iloc[-1] - lead.x_m.iloc[0] > 30.0
    assert config.read_bytes() == before


def _scenario(tmp_path, sumo_table: str, name="cfg") -> Path:
    path = tmp_path / f"{name}.toml"
    path.write_text(
        f"""
[scenario]
name = "{name}"
duration_s = 1.0
step_s = 0.5

[agents]
count = 1
initial = "sumo"

[formation]
kind = "line"
speed_mps = 1.0

[sumo]
route_edges = ["WE"]
{sumo_table}
"""
    )
    return path


def _config(folder: Path, body: str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "my.sumocfg"
    path.write_text(f"<configuration>{body}</configuration>")
    return path


def test_the_config_gives_the_inputs_and_options_the_scenario_keys_override(tmp_path):
    net = os.path.relpath(OPEN, tmp_path / "cfg")  # relative to the config's own folder
    config = _config(
        tmp_path / "cfg",
        f'<input><net-file value="{net}"/></input>'
        '<time><begin value="7"/><step-length value="1"/></time>'
        '<processing><max-depart-delay value="42"/></processing>',
    )
    s = load(_scenario(tmp_path, 'config_file = "cfg/my.sumocfg"'))
    assert s.sumo["net_file"] == str(OPEN) and s.sumo["from_config"] == ["net_file"]
    conn = start(sumo_args(s, tmp_path))
    try:
        # SUMO joins the config's folder and the relative path as they are
        assert Path(conn.simulation.getOption("net-file")).resolve() == OPEN
        assert conn.simulation.getTime() == 7.0  # the config's begin
        assert conn.simulation.getOption("max-depart-delay") == "42"  # the config's option
        assert conn.simulation.getDeltaT() == 0.5  # scenario.step_s wins over the config's
    finally:
        conn.close()
    # a net_file given too overrides the config's net (SUMO: the command line wins)
    s = load(
        _scenario(
            tmp_path,
            'config_file = "cfg/my.sumocfg"\nnet_file = "street.net.xml"'.replace(
                "street.net.xml", os.path.relpath(STREET, tmp_path)
            ),
        )
    )
    assert s.sumo["net_file"] == str(STREET) and s.sumo["from_config"] == []
    conn = start(sumo_args(s, tmp_path))
    try:
        assert Path(conn.simulation.getOption("net-file")).resolve() == STREET
        assert "W2C" in conn.edge.getIDList()
        assert conn.simulation.getTime() == 7.0  # the config's other options still hold
    finally:
        conn.close()
    assert config.exists()


@pytest.mark.parametrize(
    "table, config, expected",
    [
        ('config_file = "nope.sumocfg"', None, "sumo.config_file: no such file 'nope.sumocfg'"),
        ('config_file = "cfg/my.xml"', None, "expected a SUMO configuration file (.sumocfg)"),
        ('config_file = "cfg/my.sumocfg"', "<configuration><input>", "not valid XML"),
        (
            'config_file = "cfg/my.sumocfg"',
            "<configuration/>",
            "sumo.net_file: missing (sumo.config_file names no net-file)",
        ),
        (
            'config_file = "cfg/my.sumocfg"',
            '<configuration><input><net-file value="gone.net.xml"/></input></configuration>',
            "sumo.config_file: its net-file 'gone.net.xml' does not exist",
        ),
        ("config_file = 3", None, "sumo.config_file: got 3, expected a string"),
        (
            'net_file = "x"\nsumo_args = ["-c", "my.sumocfg"]',
            None,
            "sumo.sumo_args: got '-c', expected no -c (set sumo.config_file)",
        ),
    ],
)
def test_config_file_errors_are_one_line(tmp_path, table, config, expected):
    (tmp_path / "cfg").mkdir()
    if config is not None:
        (tmp_path / "cfg" / "my.sumocfg").write_text(config)
    (tmp_path / "cfg" / "my.xml").write_text("<configuration/>")
    path = _scenario(tmp_path, table)
    with pytest.raises(ScenarioError) as e:
        load(path)
    assert str(e.value).startswith(f"{path}: ") and expected in str(e.value), str(e.value)
    r = cli("run", path, "--out", tmp_path / "out", "--no-plots", "--quiet")
    assert r.returncode == 2 and r.stderr == f"rect-platoon: {e.value}\n", r.stderr


def test_sumo_home_prefix(tmp_path, monkeypatch):
    path = _scenario(tmp_path, 'config_file = "${SUMO_HOME}/tools/game/cross.sumocfg"')
    s = load(path)
    assert s.sumo["config_file"] == str(GAME / "cross.sumocfg")
    # without the eclipse-sumo wheel, the SUMO_HOME environment variable
    monkeypatch.setitem(sys.modules, "sumo", None)
    monkeypatch.setenv("SUMO_HOME", str(Path(sumo.SUMO_HOME)))
    assert load(path).sumo["config_file"] == str(GAME / "cross.sumocfg")
    monkeypatch.delenv("SUMO_HOME")
    with pytest.raises(
        ScenarioError,
        match=r"sumo.config_file: got '\$\{SUMO_HOME\}.*expected "
        "SUMO_HOME to be known",
    ):
        load(path)


def test_a_scenario_extending_one_with_a_config_keeps_its_paths(tmp_path):
    (tmp_path / "elsewhere").mkdir()
    path = tmp_path / "elsewhere" / "mine.toml"
    path.write_text(f'[scenario]\nextends = "{CROSS}"\nname = "mine"\n')
    s = load(path)
    assert s.sumo["config_file"] == str(GAME / "cross.sumocfg")
    assert s.sumo["additional_files"] == [str(GAME / "cross" / "cross.tls.add.xml")]
    assert s.sumo["net_file"] == str(GAME / "cross" / "cross.net.xml")
