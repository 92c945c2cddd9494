"""The analysis layer on real runs: loading, d*_i [73], and what the figures contain.

The runs are short kinematic runs of the paper's scenarios, made once per test session. The
figures are inspected as matplotlib objects: the artists carry gids naming what they are.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import shapely
from oracle import corners

from rect_platoon.analysis import distance_representative, load_run, tracking_errors
from rect_platoon.analysis.measures import (
    formation_time_s,
    min_gaps_over_time,
    mode_segments,
    run_metrics,
)
from rect_platoon.analysis.runs import Run, RunFolderError, from_frames
from rect_platoon.kinematic import run as kinematic_run
from rect_platoon.recording import TRAJECTORY_COLUMNS
from rect_platoon.scenario import load

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"
OPEN_AREA = ROOT / "sumo_nets" / "open_area" / "open_area.net.xml"


@pytest.fixture(scope="session")
def line_run(tmp_path_factory):
    """The line past the obstacles for 16 s at 0.2 s: obstacles met, escaping and yielding."""
    out = tmp_path_factory.mktemp("line")
    sc = load(SCENARIOS / "paper_line_obstacles.toml").with_overrides(0, 16.0, 0.2)
    return kinematic_run(sc, out)


@pytest.fixture(scope="session")
def lattice_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("lattice")
    return kinematic_run(load(SCENARIOS / "paper_lattice.toml").with_overrides(1, 4.0, 0.1), out)


def gids(artists, gid):
    return [a for a in artists if a.get_gid() == gid]


# --- loading ----------------------------------------------------------------------------------


def test_every_source_kind_loads_the_same(line_run):
    by_result = load_run(line_run)
    by_folder = load_run(str(line_run.out_dir))
    by_csv = load_run(line_run.out_dir / "trajectories.csv")
    by_frame = load_run(by_result.to_frame())
    for other in (by_folder, by_csv, by_frame):
        np.testing.assert_array_equal(other.q, by_result.q)
        np.testing.assert_array_equal(other.q_form, by_result.q_form)
        np.testing.assert_array_equal(other.mode, by_result.mode)
    assert load_run(by_result) is by_result
    assert by_result.n_agents == 15 and by_result.time_s.size == 81
    assert by_result.backend == "kinematic" and by_result.name == "paper_line_obstacles"
    assert list(by_result.to_frame().columns) == list(TRAJECTORY_COLUMNS)
    # the frame is the CSV, number for number
    raw = pd.read_csv(line_run.out_dir / "trajectories.csv")
    pd.testing.assert_frame_equal(by_result.to_frame(), raw, check_dtype=False)


def test_arrays_are_the_csv(line_run):
    run = load_run(line_run)
    raw = pd.read_csv(line_run.out_dir / "trajectories.csv")
    row = raw[(raw.agent_id == "agent7") & (raw.time_s == 8.0)].iloc[0]
    k, a = run.index_at(8.0), run.agent_ids.index("agent7")
    assert tuple(run.q[k, a]) == (row.x_m, row.y_m, row.heading_rad)
    assert tuple(run.q_ref[k, a]) == (row.ref_x_m, row.ref_y_m, row.ref_heading_rad)
    assert run.mode[k, a] == row["mode"]


# --- d*_i [73] against an independent computation -----------------------------------------


def independent_dstar(csv_path) -> dict:
    """d*_i from the CSV with shapely and plain loops: {(time_s, agent_id): d*}."""
    tr = pd.read_csv(csv_path)
    out = {}
    for t, g in tr.groupby("time_s"):
        g = g.reset_index(drop=True)
        polys = [
            shapely.Polygon(corners(r.x_m, r.y_m, r.heading_rad, r.length_m, r.width_m))
            for r in g.itertuples()
        ]
        n = len(polys)
        for i in range(n):
            prod = 1.0
            for j in range(n):
                if j != i:
                    prod *= polys[i].distance(polys[j])
            out[(t, g.agent_id[i])] = prod ** (1.0 / (n - 1))
    return out


def test_distance_representative_equals_an_independent_computation(line_run):
    run = load_run(line_run)
    d = distance_representative(run)
    ref = independent_dstar(line_run.out_dir / "trajectories.csv")
    assert len(ref) == d.size
    for (t, aid), want in ref.items():
        got = d[run.index_at(t), run.agent_ids.index(aid)]
        assert got == pytest.approx(want, rel=1e-9, abs=1e-12)


def test_distance_representative_is_zero_on_contact_and_nan_when_absent():
    # three unit squares: 0 and 1 overlap, 2 is 3 m from 1 and 3.5 m from 0; 3 enters later
    rows = []
    poses = {"a0": (0.0, 0.0), "a1": (0.5, 0.0), "a2": (4.5, 0.0), "a3": (20.0, 0.0)}
    for t in (0.0, 1.0):
        for aid, (x, y) in poses.items():
            if aid == "a3" and t == 0.0:
                continue
            rows.append(dict(zip(TRAJECTORY_COLUMNS, (
                t, aid, x, y, 0.0, 1.0, 1.0, x, y, 0.0, x, y, 0.0, "tracking", np.nan, np.nan,
            ))))  # fmt: skip
    run = from_frames(pd.DataFrame(rows))
    d = distance_representative(run)
    assert d[0, 0] == 0.0 and d[0, 1] == 0.0
    assert d[0, 2] == pytest.approx(np.sqrt(3.0 * 3.5))  # two others at t = 0
    assert np.isnan(d[0, 3])
    assert d[1, 2] == pytest.approx((3.0 * 3.5 * 14.5) ** (1 / 3))  # three others at t = 1


def test_gaps_and_errors_from_the_csv(line_run):
    run = load_run(line_run)
    raw = pd.read_csv(line_run.out_dir / "trajectories.csv")
    agent_gap, obstacle_gap = min_gaps_over_time(run)
    np.testing.assert_allclose(agent_gap, raw.groupby("time_s").min_agent_gap_m.min())
    np.testing.assert_allclose(obstacle_gap, raw.groupby("time_s").min_obstacle_gap_m.min())
    # the least pair distance of [14] is the runner's per-agent least gap
    d = distance_representative(run)
    assert np.all(d >= agent_gap[:, None] - 1e-9)
    e = tracking_errors(run, "formation")
    np.testing.assert_allclose(e[..., 0], run.q[..., 0] - run.q_form[..., 0])
    assert np.all(np.abs(e[..., 2]) <= np.pi)
    m = run_metrics(run)
    assert m["min_agent_gap_m"] == pytest.approx(run.summary["min_agent_gap_m"], abs=1e-8)
    assert m["escaping_agent_s"] > 0


def test_formation_time_from_the_rows_matches_the_runner(tmp_path):
    sc = load(SCENARIOS / "paper_circle.toml").with_overrides(1, 8.0, 0.1)
    run = load_run(kinematic_run(sc, tmp_path))
    assert formation_time_s(run) == pytest.approx(run.summary["formation_time_s"])


def test_mode_segments_cover_the_run(line_run):
    run = load_run(line_run)
    dt = run.time_s[1] - run.time_s[0]
    for k, segs in enumerate(mode_segments(run)):
        assert segs[0][0] == run.time_s[0]
        assert segs[-1][1] == pytest.approx(run.time_s[-1] + dt / 2)
        assert all(a[1] == pytest.approx(b[0]) for a, b in zip(segs, segs[1:]))
        modes = [m for _, _, m in segs]
        assert all(a != b for a, b in zip(modes, modes[1:]))
        assert set(modes) == set(run.mode[:, k])


# --- bad input (the API; the command line is in test_analysis_cli.py) -----------------------


def write_csv(folder: Path, frame: pd.DataFrame) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    frame.to_csv(folder / "trajectories.csv", index=False)
    return folder


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda f: f.drop(columns=["ref_x_m", "mode"]), "missing columns ref_x_m, mode"),
        (lambda f: f.assign(colour="red"), "unknown column colour"),
        (lambda f: f.iloc[:0], "no rows (an empty run)"),
        (lambda f: f.assign(x_m=["a"] + list(f.x_m[1:])), "column x_m: not a number on line 2"),
        (lambda f: f.assign(mode=["drifting"] + list(f["mode"][1:])), "unknown value 'drifting'"),
        (lambda f: pd.concat([f, f.iloc[:1]]), "appears twice"),
    ],
)
def test_bad_csv_is_named(line_run, tmp_path, change, message):
    frame = change(pd.read_csv(line_run.out_dir / "trajectories.csv"))
    folder = write_csv(tmp_path / "bad", frame)
    with pytest.raises(RunFolderError) as e:
        load_run(folder)
    text = str(e.value)
    assert text.startswith(str(folder / "trajectories.csv") + ": ") and message in text
    assert "\n" not in text


def test_bad_folders_are_named(tmp_path):
    with pytest.raises(RunFolderError, match="no such run folder"):
        load_run(tmp_path / "nope")
    with pytest.raises(RunFolderError, match=r"not a run folder \(no trajectories.csv\)"):
        load_run(tmp_path)
    (tmp_path / "trajectories.csv").write_text("")
    with pytest.raises(RunFolderError, match="empty file"):
        load_run(tmp_path)


def test_bad_summary_and_obstacles_are_named(line_run, tmp_path):
    folder = tmp_path / "run"
    shutil.copytree(line_run.out_dir, folder)
    (folder / "summary.json").write_text("{not json")
    with pytest.raises(RunFolderError, match="summary.json: not valid JSON"):
        load_run(folder)
    (folder / "summary.json").write_text("{}")
    ob = pd.read_csv(folder / "obstacles.csv").drop(columns=["source"])
    ob.to_csv(folder / "obstacles.csv", index=False)
    with pytest.raises(RunFolderError, match="obstacles.csv: missing column source"):
        load_run(folder)
    (folder / "obstacles.csv").unlink()  # a run without obstacles.csv: no obstacles
    assert load_run(folder).obstacles.empty


# --- figures ----------------------------------------------------------------------------------


def agent_patches(ax):
    return gids(ax.patches, "agent")


def test_snapshot_panels_draw_every_agent_at_each_time(lattice_run):
    from rect_platoon.analysis.plots import plot_snapshots

    run = load_run(lattice_run)
    fig = plot_snapshots(run, times=[0.0, 1.0, 2.0, 4.0])
    axes = [ax for ax in fig.axes if ax.get_visible()]
    assert len(axes) == 4
    for ax, t in zip(axes, [0.0, 1.0, 2.0, 4.0]):
        patches = agent_patches(ax)
        assert len(patches) == 15
        assert len(gids(ax.patches, "formation")) == 15
        assert len(gids(ax.lines, "trail")) == 15
        # the patches are the recorded rectangles at that time
        k = run.index_at(t)
        want = corners(run.q[k, :, 0], run.q[k, :, 1], run.q[k, :, 2], 3.0, 1.0)
        got = np.array([p.get_xy()[:4] for p in patches])
        np.testing.assert_allclose(got, want, atol=1e-9)
        assert ax.get_title() == f"t = {t:g} s"
    # the axes cover every rectangle and trail drawn
    every = corners(run.q[..., 0], run.q[..., 1], run.q[..., 2], 3.0, 1.0).reshape(-1, 2)
    for ax in axes:
        (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
        assert x0 <= every[:, 0].min() and every[:, 0].max() <= x1
        assert y0 <= every[:, 1].min() and every[:, 1].max() <= y1


def test_snapshot_overlay_of_a_travelling_formation(line_run):
    from rect_platoon.analysis.plots import plot_snapshots

    run = load_run(line_run)
    fig = plot_snapshots(run)  # auto: the line travels, so one axes
    (ax,) = fig.axes
    times = [0.0, 3.2, 6.4, 9.6, 12.8, 16.0]
    assert len(agent_patches(ax)) == 15 * len(times)
    assert len(gids(ax.patches, "formation")) == 15 * len(times)
    assert len(gids(ax.patches, "obstacle")) == 5
    xs = np.concatenate([p.get_xy()[:, 0] for p in agent_patches(ax)])
    ys = np.concatenate([p.get_xy()[:, 1] for p in agent_patches(ax)])
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    assert x0 <= xs.min() and xs.max() <= x1 and y0 <= ys.min() and ys.max() <= y1
    assert x0 <= run.q[..., 0].min() and run.q[..., 0].max() <= x1


def test_curves_have_one_line_per_agent_over_the_run(line_run):
    from rect_platoon.analysis.plots import plot_distance_representative, plot_tracking_errors

    run = load_run(line_run)
    d = distance_representative(run)
    (ax,) = plot_distance_representative(run).axes
    lines = gids(ax.lines, "agent")
    assert len(lines) == 15
    np.testing.assert_allclose(lines[3].get_ydata(), d[:, 3])
    assert ax.get_xlim() == (0.0, 16.0)
    lo, hi = ax.get_ylim()
    assert lo <= np.nanmin(d) and np.nanmax(d) <= hi
    for against in ("reference", "formation"):
        fig = plot_tracking_errors(run, against)
        e = tracking_errors(run, against)
        assert len(fig.axes) == 3
        for c, ax in enumerate(fig.axes):
            lines = gids(ax.lines, "agent")
            assert len(lines) == 15
            np.testing.assert_allclose(np.array([ln.get_ydata() for ln in lines]).T, e[..., c])
            lo, hi = ax.get_ylim()
            assert lo <= e[..., c].min() and e[..., c].max() <= hi
            assert ax.get_xlim() == (0.0, 16.0)


def test_gap_plot_has_the_zero_line_and_the_least_gaps(line_run):
    from rect_platoon.analysis.plots import plot_gaps

    run = load_run(line_run)
    raw = pd.read_csv(line_run.out_dir / "trajectories.csv")
    fig = plot_gaps(run)
    assert len(fig.axes) == 2
    for ax, gid, column in zip(
        fig.axes, ("agent_gap", "obstacle_gap"), ("min_agent_gap_m", "min_obstacle_gap_m")
    ):
        (zero,) = gids(ax.lines, "zero")
        assert set(zero.get_ydata()) == {0.0}
        (curve,) = gids(ax.lines, gid)
        want = raw.groupby("time_s")[column].min().to_numpy()
        np.testing.assert_allclose(curve.get_ydata(), want)
        lo, hi = ax.get_ylim()
        assert lo < 0.0 and np.nanmax(want) <= hi  # empty while nothing is in range


def test_mode_timeline_has_a_row_per_agent(line_run):
    from rect_platoon.analysis.plots import plot_modes

    run = load_run(line_run)
    (ax,) = plot_modes(run).axes
    bars = [c for c in ax.collections if str(c.get_gid()).startswith("mode:")]
    assert {c.get_gid() for c in bars} == {"mode:tracking", "mode:escaping", "mode:yielding"}
    # every agent's row is covered from start to end, once
    covered = np.zeros(15)
    for c in bars:
        for path in c.get_paths():
            v = path.vertices
            row = int(round(v[:, 1].mean()))
            covered[row] += v[:, 0].max() - v[:, 0].min()
    dt = run.time_s[1] - run.time_s[0]
    np.testing.assert_allclose(covered, 16.0 + dt / 2)
    assert [t.get_text() for t in ax.get_yticklabels()] == list(run.agent_ids)


def test_paper_figure_layout(lattice_run, line_run):
    from rect_platoon.analysis.plots import paper_figure

    fig = paper_figure(lattice_run)
    scene, *curves = fig.axes
    assert len(curves) == 4 and all(len(gids(ax.lines, "agent")) == 15 for ax in curves)
    formed = lattice_run.summary["formation_time_s"] is not None
    assert len(agent_patches(scene)) == 15 * (3 if formed else 2)  # start, formed, end
    fig = paper_figure(line_run)
    assert len(agent_patches(fig.axes[0])) == 15 * 6


def test_write_figures_and_run_writes_them(lattice_run, tmp_path):
    from rect_platoon.analysis.plots import STANDARD_FIGURES, write_figures

    paths = write_figures(lattice_run, tmp_path)
    assert [p.stem for p in paths] == list(STANDARD_FIGURES)
    assert all(p.stat().st_size > 5000 and p.read_bytes()[:4] == b"\x89PNG" for p in paths)


# --- runs with agents that come and go (a SUMO run), and a SUMO network -------------------


def test_agents_absent_for_a_while(line_run):
    from rect_platoon.analysis.plots import plot_distance_representative, plot_snapshots

    frame = load_run(line_run).to_frame()
    frame = frame[~((frame.agent_id == "agent3") & (frame.time_s < 5.0))]
    run = load_run(frame)
    assert run.agent_ids[-1] == "agent3"  # agents in order of appearance
    k = run.index_at(2.0)
    assert not run.present[k, -1] and np.isnan(distance_representative(run)[k, -1])
    fig = plot_snapshots(run, times=[2.0, 8.0], layout="panels")
    assert [len(agent_patches(ax)) for ax in fig.axes if ax.get_visible()] == [14, 15]
    assert len(gids(plot_distance_representative(run).axes[0].lines, "agent")) == 15


def sumo_run_folder(line_run, folder: Path, net_file: str, scenario_file=None) -> Path:
    shutil.copytree(line_run.out_dir, folder)
    s = json.loads((folder / "summary.json").read_text())
    s.update(backend="sumo", net_file=net_file)
    if scenario_file is not None:
        s["scenario_file"] = str(scenario_file)
    (folder / "summary.json").write_text(json.dumps(s))
    return folder


def test_net_file_is_found_absolute_or_beside_the_scenario(line_run, tmp_path):
    absolute = load_run(sumo_run_folder(line_run, tmp_path / "a", str(OPEN_AREA)))
    assert absolute.net_file == OPEN_AREA
    scen = tmp_path / "scen" / "street.toml"
    (scen.parent / "nets").mkdir(parents=True)
    scen.write_text("# a SUMO scenario\n")
    shutil.copy(OPEN_AREA, scen.parent / "nets" / "open.net.xml")
    relative = load_run(sumo_run_folder(line_run, tmp_path / "b", "nets/open.net.xml", scen))
    assert relative.net_file == (scen.parent / "nets" / "open.net.xml").resolve()
    missing = load_run(sumo_run_folder(line_run, tmp_path / "c", "nope.net.xml", scen))
    assert missing.net_file is None


def test_snapshots_draw_the_sumo_network_underneath(line_run, tmp_path):
    from rect_platoon.analysis.plots import plot_snapshots

    run = load_run(sumo_run_folder(line_run, tmp_path / "sumo", str(OPEN_AREA)))
    (ax,) = plot_snapshots(run).axes
    (road,) = gids(ax.collections, "road")
    (poly,) = road.get_paths()
    # the open area's one lane, as sumolib reads it: 600 m long, its own width wide
    import sumolib

    (lane,) = sumolib.net.readNet(str(OPEN_AREA)).getEdge("WE").getLanes()
    (x0, y0), (x1, _) = lane.getShape()
    w = lane.getWidth()
    assert shapely.Polygon(poly.vertices).area == pytest.approx((x1 - x0) * w, rel=1e-6)
    assert poly.vertices[:, 0].min() == pytest.approx(x0)
    assert poly.vertices[:, 1].max() == pytest.approx(y0 + w / 2)
    assert road.get_zorder() < min(p.get_zorder() for p in agent_patches(ax))
    assert len(agent_patches(ax)) == 15 * 6


def test_sidewalks_and_crossings_in_distinct_colours(tmp_path):
    """A four-arm junction built by netconvert with sidewalks and crossings guessed."""
    import subprocess

    from matplotlib.colors import to_hex

    from rect_platoon.analysis.network import classify_lane, draw_network
    from rect_platoon.analysis.plots import new_figure

    nodes = tmp_path / "x.nod.xml"
    edges = tmp_path / "x.edg.xml"
    nodes.write_text(
        '<nodes><node id="c" x="0" y="0" type="priority"/>'
        + "".join(
            f'<node id="{n}" x="{x}" y="{y}"/>'
            for n, x, y in (("n", 0, 60), ("s", 0, -60), ("e", 60, 0), ("w", -60, 0))
        )  # fmt: skip
        + "</nodes>"
    )
    edges.write_text(
        "<edges>"
        + "".join(
            f'<edge id="{a}{b}" from="{a}" to="{b}" numLanes="1" speed="10"/>'
            for a, b in (
                ("n", "c"),
                ("c", "n"),
                ("s", "c"),
                ("c", "s"),
                ("e", "c"),
                ("c", "e"),
                ("w", "c"),
                ("c", "w"),
            )
        )  # fmt: skip
        + "</edges>"
    )
    net = tmp_path / "x.net.xml"
    subprocess.run(
        ["netconvert", "-n", nodes, "-e", edges, "-o", net, "--sidewalks.guess",
         "--crossings.guess", "--no-warnings"],
        check=True, capture_output=True,
    )  # fmt: skip
    fig = new_figure(4, 4)
    ax = fig.add_subplot()
    drawn = draw_network(ax, net)
    assert {"road", "sidewalk", "crossing", "junction"} <= set(drawn)
    assert len(drawn["sidewalk"].get_paths()) == 8 and len(drawn["crossing"].get_paths()) >= 4
    colours = {k: to_hex(drawn[k].get_facecolor()[0]) for k in ("road", "sidewalk", "crossing")}
    assert len(set(colours.values())) == 3
    assert classify_lane("", {"pedestrian"}) == "sidewalk"
    assert classify_lane("", {"pedestrian", "passenger"}) == "road"
    assert classify_lane("crossing", {"pedestrian"}) == "crossing"


# --- animation, report, comparison ------------------------------------------------------------


def test_animation_frames(lattice_run, tmp_path):
    from PIL import Image

    from rect_platoon.analysis.animate import animate, frame_indices

    paths = animate(lattice_run, tmp_path / "a.gif", max_frames=6, dpi=40)
    assert paths[0] == tmp_path / "a.gif"
    with Image.open(paths[0]) as im:
        assert im.n_frames == 6
    t = np.arange(0, 10.01, 0.05)
    assert len(frame_indices(t, fps=10, speed=1, max_frames=500)) == 101
    assert len(frame_indices(t, fps=10, speed=2, max_frames=500)) == 51
    idx = frame_indices(t, fps=10, speed=1, max_frames=20)
    assert len(idx) == 20 and idx[0] == 0 and idx[-1] == t.size - 1


def test_report_is_one_self_contained_page(line_run, tmp_path):
    import re

    from rect_platoon.analysis.plots import STANDARD_FIGURES
    from rect_platoon.analysis.report import write_report

    out = write_report(line_run, tmp_path / "r.html")
    page = out.read_text()
    images = re.findall(r'<img alt="([a-z_]+)" src="data:image/png;base64,', page)
    assert images == list(STANDARD_FIGURES)
    assert not re.search(r'src="(?!data:)', page) and "<link" not in page
    assert "paper_line_obstacles" in page and "kinematic" in page
    assert "min_agent_gap_m" in page and "k_agent" in page  # summary and parameters
    assert len(re.findall(r"<td>agent\d+</td>", page)) == 15  # one row per agent


def test_compare_puts_runs_side_by_side(line_run, lattice_run):
    from rect_platoon.analysis.compare import compare_table
    from rect_platoon.analysis.plots import plot_compare_errors, plot_compare_gaps

    table = compare_table([line_run, lattice_run])
    assert table.shape[1] == 2
    assert table.loc["scenario"].tolist() == ["paper_line_obstacles", "paper_lattice"]
    assert table.loc["min_obstacle_gap_m"].iloc[1] is None
    fig = plot_compare_gaps([line_run, lattice_run], ["line", "lattice"])
    agent_ax, obstacle_ax = fig.axes
    assert len(gids(agent_ax.lines, "agent_gap")) == 2 and gids(agent_ax.lines, "zero")
    assert len(gids(obstacle_ax.lines, "obstacle_gap")) == 1  # the lattice has no obstacles
    assert agent_ax.get_xlim() == (0.0, 16.0)
    fig = plot_compare_errors([line_run, lattice_run], ["line", "lattice"])
    assert all(len(gids(ax.lines, "run")) == 2 for ax in fig.axes)


def test_run_is_a_frozen_result(line_run):
    run = load_run(line_run)
    assert isinstance(run, Run)
    with pytest.raises(AttributeError):
        run.name = "other"
