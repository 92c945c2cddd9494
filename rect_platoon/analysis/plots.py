"""The paper's figures and the run's safety figures, drawn from a run (folder, CSV or result).

matplotlib is imported inside the functions (shapely's ``plotting.py`` does the same), so the
core and the runner never load it. Figures are plain ``matplotlib.figure.Figure`` objects on
the Agg canvas: no pyplot state, no display needed. Every function returns the Figure; the
artists carry a gid saying what they are (``"agent"``, ``"formation"``, ``"obstacle"``,
``"trail"``, ``"zero"``, ...), which is what the tests count.

Conventions: positions are rectangle centres in m, headings radians counter-clockwise from +x
(the schema's); rectangles are drawn to scale with equal axes.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from ..core.geometry import vertices
from ..metrics import FORMATION_HEADING_TOL_RAD, FORMATION_POSITION_TOL_M
from .measures import (
    distance_representative,
    formation_error_norms,
    min_gaps_over_time,
    mode_segments,
    tracking_errors,
)
from .runs import MODES, Run, load_run

MODE_COLOURS = {"tracking": "#4c9a2a", "escaping": "#f28e2b", "yielding": "#d62728"}
OBSTACLE_COLOUR = "#6b6b6b"
ERROR_LABELS = (
    ("x", "x_i - x_{*} (m)"),
    ("y", "y_i - y_{*} (m)"),
    ("phi", "phi_i - phi_{*} (rad)"),
)
STANDARD_FIGURES = (
    "paper",
    "snapshots",
    "distance_representative",
    "errors_reference",
    "errors_formation",
    "gaps",
    "modes",
)


def new_figure(width_in: float, height_in: float):
    """A Figure on the Agg canvas (no pyplot, no display)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width_in, height_in), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def agent_colours(n: int) -> list:
    """One colour per agent, the same in every figure of a run."""
    from matplotlib import colormaps

    cmap = colormaps["tab20" if n <= 20 else "turbo"]
    if n <= 20:
        return [cmap(k % 20) for k in range(n)]
    return [cmap(v) for v in np.linspace(0.05, 0.95, n)]


# --- snapshots --------------------------------------------------------------------------------


def _moving(run: Run) -> bool:
    """Does the formation travel farther than its own size (then snapshots share one axes)?"""
    centre = np.nanmean(run.q_form[:, :, :2], axis=1)
    travel = float(np.hypot(*(centre[-1] - centre[0])))
    f0 = run.q_form[0, :, :2]
    size = float(np.nanmax(np.nanmax(f0, axis=0) - np.nanmin(f0, axis=0)))
    return travel > 1.5 * (size + float(np.nanmax(run.length_m)))


def default_times(run: Run, layout: str) -> list[float]:
    """Snapshot times: six spread over a travelling run; else the start, the way to formation
    (a third and two thirds of the formation time, or of the run) and the end."""
    t0, t1 = float(run.time_s[0]), float(run.time_s[-1])
    if layout == "overlay":
        chosen = np.linspace(t0, t1, 6)
    else:
        tf = run.summary.get("formation_time_s")
        tf = float(tf) if tf is not None and t0 < float(tf) < t1 else t1
        chosen = [t0, t0 + (tf - t0) / 3, t0 + 2 * (tf - t0) / 3, t1]
    idx = sorted({run.index_at(t) for t in chosen})
    return [float(run.time_s[k]) for k in idx]


def _corners(q, length, width):
    return vertices(q[:, 0], q[:, 1], q[:, 2], length, width)


def draw_agents(ax, run: Run, k: int, colours, alpha: float = 0.9, label_time: bool = False):
    """The agents' rectangles at time index k (gid "agent"); returns the patches."""
    from matplotlib.patches import Polygon

    here = np.flatnonzero(run.present[k])
    corners = _corners(run.q[k, here], run.length_m[k, here], run.width_m[k, here])
    patches = []
    for a, c in zip(here, corners):
        p = Polygon(
            c, closed=True, facecolor=colours[a], edgecolor="black", lw=0.5, alpha=alpha, zorder=5
        )
        p.set_gid("agent")
        ax.add_patch(p)
        patches.append(p)
        # the front edge (vertices 1 and 2 [1]-[2]) in black shows the heading
        front = ax.plot(c[:2, 0], c[:2, 1], color="black", lw=1.2, alpha=alpha, zorder=6)[0]
        front.set_gid("agent_front")
    if label_time and here.size:
        top = corners[..., 1].max()
        ax.text(
            float(np.mean(run.q[k, here, 0])), top + 1.0, f"t = {run.time_s[k]:g} s",
            ha="center", va="bottom", fontsize=8, zorder=7,
        )  # fmt: skip
    return patches


def draw_formation(ax, run: Run, k: int):
    """q_if at time index k as dashed outlines of the agents' rectangles (gid "formation")."""
    from matplotlib.patches import Polygon

    here = np.flatnonzero(run.present[k] & np.isfinite(run.q_form[k, :, 0]))
    corners = _corners(run.q_form[k, here], run.length_m[k, here], run.width_m[k, here])
    for c in corners:
        p = Polygon(c, closed=True, fill=False, edgecolor="#333333", lw=0.7, ls="--", zorder=4)
        p.set_gid("formation")
        ax.add_patch(p)
    return corners


def draw_escape_points(ax, run: Run, k: int):
    """Where escaping agents are heading (q_id while not tracking), gid "escape_point"."""
    busy = np.flatnonzero(run.present[k] & (run.mode[k] != "tracking"))
    for a in busy:
        x, y = run.q[k, a, :2]
        rx, ry = run.q_ref[k, a, :2]
        ln = ax.plot([x, rx], [y, ry], ls=":", lw=0.8, color=MODE_COLOURS[run.mode[k, a]])[0]
        ln.set_gid("escape_path")
        mk = ax.plot([rx], [ry], marker="x", ms=4, color=MODE_COLOURS[run.mode[k, a]])[0]
        mk.set_gid("escape_point")


def draw_obstacles(ax, rows):
    """Obstacle rows of obstacles.csv (rect or circle), gid "obstacle"."""
    from matplotlib.patches import Circle, Polygon

    out = []
    for r in rows.itertuples(index=False):
        if r.kind == "rect":
            c = vertices(r.x_m, r.y_m, r.heading_rad, r.length_m, r.width_m)
            p = Polygon(c, closed=True, facecolor=OBSTACLE_COLOUR, edgecolor="black", lw=0.5)
        else:
            p = Circle((r.x_m, r.y_m), r.radius_m, facecolor=OBSTACLE_COLOUR, edgecolor="black")
        p.set_gid("obstacle")
        p.set_zorder(3)
        p.set_alpha(0.85)
        ax.add_patch(p)
        out.append(p)
    return out


def draw_trails(ax, run: Run, k_end: int, colours):
    """Each agent's centre path from the start to time index k_end, gid "trail"."""
    for a in range(run.n_agents):
        xy = run.q[: k_end + 1, a, :2]
        ln = ax.plot(xy[:, 0], xy[:, 1], lw=0.8, color=colours[a], alpha=0.7, zorder=2)[0]
        ln.set_gid("trail")


def _extent(run: Run, ks) -> tuple[float, float, float, float]:
    """Bounding box of everything a snapshot at the indices ks draws, with a margin."""
    pts = []
    for k in ks:
        here = run.present[k]
        pts.append(_corners(run.q[k, here], run.length_m[k, here], run.width_m[k, here]))
        ok = here & np.isfinite(run.q_form[k, :, 0])
        pts.append(_corners(run.q_form[k, ok], run.length_m[k, ok], run.width_m[k, ok]))
    trail = run.q[: max(ks) + 1, :, :2]
    pts = np.concatenate([p.reshape(-1, 2) for p in pts] + [trail.reshape(-1, 2)])
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    margin = 0.04 * float(np.max(hi - lo)) + 2.0
    return lo[0] - margin, hi[0] + margin, lo[1] - margin, hi[1] + margin


def _draw_network(ax, net_file) -> bool:
    """Draw a SUMO network underneath; False (and a warning) when sumolib is missing."""
    try:
        from .network import draw_network

        draw_network(ax, net_file)
    except ImportError:
        warnings.warn(
            "sumolib is not installed (pip install 'rect_platoon[sumo]'): "
            f"the network {net_file} is not drawn",
            stacklevel=3,
        )
        return False
    return True


def _draw_scene(ax, run, ks, colours, network, spread=True):
    """Network, obstacles, trails, q_if, escape points and agents at the time indices ks.

    ``spread``: the snapshots stand apart (a travelling formation), so each gets its time
    label and its q_if; otherwise they overlap, and only the last one's q_if is drawn.
    """
    net = run.net_file if network else None
    if net is not None and not _draw_network(ax, net):
        net = None
    x0, x1, y0, y1 = _extent(run, ks)
    # moving obstacles: each snapshot's; static ones once
    seen = set()
    for k in ks:
        rows = run.obstacles_at(run.time_s[k])
        if not rows.empty:
            key = tuple(map(tuple, rows[["obstacle_id", "x_m", "y_m"]].astype(str).to_numpy()))
            if key not in seen:
                seen.add(key)
                draw_obstacles(ax, rows)
    draw_trails(ax, run, max(ks), colours)
    for n, k in enumerate(ks):
        alpha = 0.3 + 0.6 * n / (len(ks) - 1) if len(ks) > 1 else 0.9
        if spread or k == ks[-1]:
            draw_formation(ax, run, k)
        draw_escape_points(ax, run, k)
        draw_agents(ax, run, k, colours, alpha=alpha, label_time=spread and len(ks) > 1)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    return net


def _scene_legend(ax, drawn_net: bool, has_obstacles: bool):
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    handles = [
        Patch(facecolor="#9ecae1", edgecolor="black", label="agent (front edge black)"),
        Patch(fill=False, edgecolor="#333333", ls="--", label="formation reference q_if"),
        Line2D([], [], color="#888888", lw=0.8, label="trail"),
        Line2D([], [], color=MODE_COLOURS["escaping"], marker="x", ls=":", label="escape point"),
    ]
    if has_obstacles:
        handles.append(Patch(facecolor=OBSTACLE_COLOUR, label="obstacle"))
    if drawn_net:
        from .network import STYLE

        for kind in ("road", "sidewalk", "crossing"):
            handles.append(Patch(facecolor=STYLE[kind][0], edgecolor="#7a7a7a", label=kind))
    ax.legend(handles=handles, loc="best", fontsize=7, framealpha=0.85)


def plot_snapshots(source, times=None, layout: str = "auto", network: bool = True):
    """The rectangles at chosen times, with obstacles, q_if, trails (the paper's Fig. 4a, 7).

    Parameters
    ----------
    source : a run folder, trajectories CSV, run result or :class:`Run`
    times : times in s (each snapped to the nearest recorded one); default: see
        :func:`default_times`
    layout : ``"overlay"`` (all times on one axes, earlier ones fainter: a travelling
        formation, Fig. 7), ``"panels"`` (one axes per time) or ``"auto"`` (overlay when the
        formation travels farther than its own size)
    network : draw a SUMO run's network (summary ``net_file``) underneath
    """
    run = load_run(source)
    if layout == "auto":
        layout = "overlay" if _moving(run) else "panels"
    if layout not in ("overlay", "panels"):
        raise ValueError(f"layout: expected 'auto', 'overlay' or 'panels', got {layout!r}")
    times = default_times(run, layout) if times is None else list(times)
    ks = sorted({run.index_at(t) for t in times})
    colours = agent_colours(run.n_agents)
    has_obstacles = not run.obstacles.empty
    if layout == "overlay":
        x0, x1, y0, y1 = _extent(run, ks)
        width = 11.0
        height = float(np.clip(width * (y1 - y0) / (x1 - x0) + 1.0, 3.5, 9.0))
        fig = new_figure(width, height)
        ax = fig.add_subplot()
        net = _draw_scene(ax, run, ks, colours, network, spread=_moving(run))
        ax.set_aspect("equal", adjustable="box")
        ax.set_title(
            f"{run.name}: snapshots at t = {', '.join(f'{run.time_s[k]:g}' for k in ks)} s"
        )
        _scene_legend(ax, net is not None, has_obstacles)
        return fig
    cols = min(len(ks), 4)
    rows = int(np.ceil(len(ks) / cols))
    x0, x1, y0, y1 = _extent(run, ks)
    side = 3.6
    fig = new_figure(side * cols, side * rows * (y1 - y0) / (x1 - x0) + 0.9)
    axes = fig.subplots(rows, cols, sharex=True, sharey=True, squeeze=False).ravel()
    net = None
    for ax, k in zip(axes, ks):
        net = _draw_scene(ax, run, [k], colours, network)
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        ax.set_aspect("equal", adjustable="box")
        ax.set_title(f"t = {run.time_s[k]:g} s", fontsize=10)
        ax.label_outer()
    for ax in axes[len(ks) :]:
        ax.set_visible(False)
    _scene_legend(axes[0], net is not None, has_obstacles)
    fig.suptitle(f"{run.name}: snapshots")
    return fig


# --- curves over time -------------------------------------------------------------------------


def _agent_lines(ax, t, values, run: Run, colours):
    for a in range(run.n_agents):
        ln = ax.plot(t, values[:, a], lw=0.9, color=colours[a], label=run.agent_ids[a])[0]
        ln.set_gid("agent")
    ax.set_xlim(float(t[0]), float(t[-1]) if t[-1] > t[0] else float(t[0]) + 1.0)
    ax.grid(True, lw=0.3, alpha=0.6)


def plot_distance_representative(source, ax=None):
    """d*_i [73] over time, one line per agent (the paper's Fig. 4b)."""
    run = load_run(source)
    fig, ax = _fig_ax(ax, 7.0, 3.6)
    d = distance_representative(run)
    _agent_lines(ax, run.time_s, d, run, agent_colours(run.n_agents))
    ax.set_xlabel("t (s)")
    ax.set_ylabel("d*_i (m)")
    ax.set_title("distance representative d*_i [73]", fontsize=10)
    if run.n_agents <= 20:
        ax.legend(fontsize=6, ncol=5, loc="best")
    return fig


def _fig_ax(ax, w, h):
    if ax is not None:
        return ax.figure, ax
    fig = new_figure(w, h)
    return fig, fig.add_subplot()


def plot_tracking_errors(source, against: str = "reference", axes=None):
    """x_i - x_*, y_i - y_*, phi_i - phi_* over time, one line per agent (Fig. 4c-e).

    ``against="reference"`` is q_id (the reference tracked then, as the paper plots);
    ``"formation"`` is q_if.
    """
    run = load_run(source)
    e = tracking_errors(run, against)
    sub = "id" if against == "reference" else "if"
    colours = agent_colours(run.n_agents)
    if axes is None:
        fig = new_figure(7.0, 7.0)
        axes = fig.subplots(3, 1, sharex=True)
    else:
        fig = axes[0].figure
    for c, (ax, (_, label)) in enumerate(zip(axes, ERROR_LABELS)):
        _agent_lines(ax, run.time_s, e[..., c], run, colours)
        ax.set_ylabel(label.replace("*", sub), fontsize=9)
    axes[-1].set_xlabel("t (s)")
    what = "q_id (the reference tracked)" if against == "reference" else "q_if (formation)"
    axes[0].set_title(f"tracking errors against {what}", fontsize=10)
    return fig


def plot_gaps(source):
    """The least agent-agent and agent-obstacle gap over time, each with its zero line."""
    run = load_run(source)
    fig = new_figure(7.0, 5.0)
    axes = fig.subplots(2, 1, sharex=True)
    _gap_axes(axes, [run], [run.name], single=True)
    return fig


def _gap_axes(axes, runs, labels, single=False):
    from matplotlib import colormaps

    colours = colormaps["tab10"]
    titles = ("least agent-agent gap", "least agent-obstacle gap")
    t_lo, t_hi = np.inf, -np.inf
    for ax, which, title in zip(axes, (0, 1), titles):
        drawn = False
        g_lo, g_hi = 0.0, 1.0
        for n, (run, label) in enumerate(zip(runs, labels)):
            g = min_gaps_over_time(run)[which]
            t_lo, t_hi = min(t_lo, run.time_s[0]), max(t_hi, run.time_s[-1])
            if not np.any(np.isfinite(g)):
                continue
            g_lo, g_hi = min(g_lo, float(np.nanmin(g))), max(g_hi, float(np.nanmax(g)))
            colour = "#1f77b4" if single else colours(n % 10)
            ln = ax.plot(run.time_s, g, lw=1.0, color=colour, label=label)[0]
            ln.set_gid("agent_gap" if which == 0 else "obstacle_gap")
            drawn = True
        ax.axhline(0.0, color="black", lw=1.0, gid="zero")
        if not drawn:
            ax.text(0.5, 0.5, "none in this run", transform=ax.transAxes, ha="center")
        ax.set_ylabel("gap (m)")
        ax.set_title(title + " (0 = contact; linear below 1 m, log above)", fontsize=10)
        ax.grid(True, lw=0.3, alpha=0.6)
        # symlog: what matters is near zero, yet an obstacle gap starts tens of metres away
        ax.set_yscale("symlog", linthresh=1.0, linscale=1.5)
        ax.set_ylim(g_lo - 0.1, g_hi * 1.3)
        if not single and drawn:
            ax.legend(fontsize=7)
    axes[-1].set_xlim(float(t_lo), float(t_hi) if t_hi > t_lo else float(t_lo) + 1.0)
    axes[-1].set_xlabel("t (s)")


def plot_modes(source):
    """Each agent's avoidance mode over time (tracking / escaping / yielding) as a timeline."""
    from matplotlib.patches import Patch

    run = load_run(source)
    fig = new_figure(7.0, 1.2 + 0.25 * run.n_agents)
    ax = fig.add_subplot()
    for a, segs in enumerate(mode_segments(run)):
        for m in MODES:
            spans = [(s, e - s) for s, e, mm in segs if mm == m]
            if spans:
                ax.broken_barh(spans, (a - 0.4, 0.8), facecolors=MODE_COLOURS[m], gid=f"mode:{m}")
    ax.set_yticks(range(run.n_agents), run.agent_ids, fontsize=7)
    ax.set_ylim(run.n_agents - 0.5, -0.5)
    ax.set_xlim(float(run.time_s[0]), float(run.time_s[-1]) if run.time_s.size > 1 else 1.0)
    ax.set_xlabel("t (s)")
    ax.set_title("avoidance mode per agent", fontsize=10)
    fig.legend(
        handles=[Patch(facecolor=MODE_COLOURS[m], label=m) for m in MODES],
        loc="outside lower center", ncol=3, fontsize=8,
    )  # fmt: skip
    return fig


# --- the paper's composite figure and the standard set --------------------------------------


def paper_figure(source, times=None, title: str | None = None):
    """The paper's figure layout: (a) snapshots, (b) d*_i, (c) heading, (d) x, (e) y errors.

    The errors are against q_id, as the paper plots them.
    """
    run = load_run(source)
    moving = _moving(run)
    if times is None and moving:
        times = default_times(run, "overlay")
    elif times is None:
        # start, formed (if it did), end: they overlap, so earlier ones are drawn fainter
        tf = run.summary.get("formation_time_s")
        times = [run.time_s[0], run.time_s[-1]] + ([float(tf)] if tf is not None else [])
    ks = sorted({run.index_at(t) for t in times})
    x0, x1, y0, y1 = _extent(run, ks)
    wide = (x1 - x0) > 2.0 * (y1 - y0)
    colours = agent_colours(run.n_agents)
    if wide:
        fig = new_figure(13.0, 8.0)
        grid = fig.add_gridspec(2, 4, height_ratios=[1.25, 1.0])
        scene = fig.add_subplot(grid[0, :])
        curves = [fig.add_subplot(grid[1, c]) for c in range(4)]
    else:
        fig = new_figure(13.0, 6.5)
        grid = fig.add_gridspec(2, 3, width_ratios=[1.35, 1.0, 1.0])
        scene = fig.add_subplot(grid[:, 0])
        curves = [fig.add_subplot(grid[r, c]) for r in range(2) for c in (1, 2)]
    net = _draw_scene(scene, run, ks, colours, network=True, spread=moving)
    scene.set_aspect("equal", adjustable="box")
    times_txt = ", ".join(f"{run.time_s[k]:g}" for k in ks)
    order = "" if moving else " (earlier fainter)"
    scene.set_title(f"(a) snapshots at t = {times_txt} s{order}, trails, q_if dashed", fontsize=10)
    _scene_legend(scene, net is not None, not run.obstacles.empty)
    d = distance_representative(run)
    e = tracking_errors(run, "reference")
    series = [
        (d, "(b) distance representative d*_i (m)"),
        (e[..., 2], "(c) phi_i - phi_id (rad)"),
        (e[..., 0], "(d) x_i - x_id (m)"),
        (e[..., 1], "(e) y_i - y_id (m)"),
    ]
    for ax, (values, label) in zip(curves, series):
        _agent_lines(ax, run.time_s, values, run, colours)
        ax.set_title(label, fontsize=10)
        ax.set_xlabel("t (s)")
    fig.suptitle(title or f"{run.name} ({run.backend}, {run.n_agents} agents)")
    return fig


def standard_figures(source) -> dict:
    """The figures ``rect-platoon plot`` writes: {name: Figure} in :data:`STANDARD_FIGURES`."""
    run = load_run(source)
    return {
        "paper": paper_figure(run),
        "snapshots": plot_snapshots(run),
        "distance_representative": plot_distance_representative(run),
        "errors_reference": plot_tracking_errors(run, "reference"),
        "errors_formation": plot_tracking_errors(run, "formation"),
        "gaps": plot_gaps(run),
        "modes": plot_modes(run),
    }


def write_figures(source, out_dir=None, dpi: int = 110) -> list[Path]:
    """Write the standard figures as PNG into ``out_dir`` (default: the run folder)."""
    run = load_run(source)
    out = Path(out_dir) if out_dir is not None else run.path
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for name, fig in standard_figures(run).items():
        path = out / f"{name}.png"
        fig.savefig(path, dpi=dpi)
        written.append(path)
    return written


# --- several runs on the same axes ------------------------------------------------------------


def plot_compare_gaps(sources, labels=None):
    """The least agent-agent and agent-obstacle gaps of several runs on the same axes."""
    runs = [load_run(s) for s in sources]
    fig = new_figure(7.5, 5.5)
    axes = fig.subplots(2, 1, sharex=True)
    _gap_axes(axes, runs, labels or [r.name for r in runs])
    return fig


def plot_compare_errors(sources, labels=None):
    """The worst agent's position and heading error against q_if, several runs on one axes."""
    from matplotlib import colormaps

    runs = [load_run(s) for s in sources]
    labels = labels or [r.name for r in runs]
    colours = colormaps["tab10"]
    fig = new_figure(7.5, 5.5)
    axes = fig.subplots(2, 1, sharex=True)
    t_lo, t_hi = np.inf, -np.inf
    for n, (run, label) in enumerate(zip(runs, labels)):
        pos, head = formation_error_norms(run)
        for ax, v in zip(axes, (pos, head)):
            ln = ax.plot(run.time_s, v, lw=1.0, color=colours(n % 10), label=label)[0]
            ln.set_gid("run")
        t_lo, t_hi = min(t_lo, run.time_s[0]), max(t_hi, run.time_s[-1])
    for ax, tol in zip(axes, (FORMATION_POSITION_TOL_M, FORMATION_HEADING_TOL_RAD)):
        ax.axhline(tol, color="black", lw=0.8, ls=":", gid="tolerance")
    axes[0].set_ylabel("max_i |p_i - p_if| (m)")
    axes[1].set_ylabel("max_i |phi_i - phi_if| (rad)")
    axes[0].set_title("worst formation error (dotted: the formation-time tolerance)", fontsize=10)
    for ax in axes:
        ax.grid(True, lw=0.3, alpha=0.6)
        ax.set_yscale("symlog", linthresh=0.01)
        ax.legend(fontsize=7)
    axes[-1].set_xlim(float(t_lo), float(t_hi) if t_hi > t_lo else float(t_lo) + 1.0)
    axes[-1].set_xlabel("t (s)")
    return fig
