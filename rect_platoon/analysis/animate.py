"""An animation of a run: the rectangles to scale, their q_if, trails, obstacles, network.

An agent that is escaping or yielding is outlined in its mode's colour (as in modes.png).

GIF through Pillow always; MP4 as well where matplotlib finds ffmpeg. matplotlib is imported
inside the functions.
"""

from __future__ import annotations

from contextlib import ExitStack
from pathlib import Path

import numpy as np

from ..core.geometry import vertices
from ..progress import Progress
from .plots import (
    MODE_COLOURS,
    _draw_network,
    _extent,
    _moving,
    agent_colours,
    draw_obstacles,
    new_figure,
)
from .runs import load_run

TRAIL_S = 6.0


def frame_indices(time_s: np.ndarray, fps: float, speed: float, max_frames: int) -> np.ndarray:
    """Recorded-time indices for the frames: ``speed`` x real time at ``fps``, at most
    ``max_frames`` (then evenly spread, and the animation plays faster)."""
    span = float(time_s[-1] - time_s[0])
    wanted = int(np.ceil(span * fps / speed)) + 1 if span > 0 else 1
    n = max(1, min(wanted, max_frames, time_s.size))
    targets = np.linspace(time_s[0], time_s[-1], n)
    return np.unique(np.searchsorted(time_s, targets - 1e-9).clip(0, time_s.size - 1))


def _obstacles_move(run) -> bool:
    ob = run.obstacles
    if ob.empty:
        return False
    spread = ob.groupby("obstacle_id")[["x_m", "y_m", "heading_rad"]].nunique()
    return bool((spread.to_numpy() > 1).any())


def animate(
    source,
    out=None,
    fps: float = 10.0,
    speed: float = 1.0,
    max_frames: int = 300,
    dpi: int = 80,
    follow: bool | None = None,
    quiet: bool = True,
) -> list[Path]:
    """Write ``out`` (default ``<run folder>/animation.gif``) and, with ffmpeg, the same as MP4.

    Parameters
    ----------
    fps, speed : frames per second, and simulated seconds per second of playback
    max_frames : at most this many frames (a long run then plays faster than ``speed``)
    follow : the view travels with the agents (default: when the formation travels farther
        than its own size); otherwise it is fixed over the whole run
    quiet : no progress bar (it shows only on a terminal anyway)

    Returns the files written.
    """
    from matplotlib.animation import FFMpegWriter, PillowWriter, writers
    from matplotlib.patches import Polygon

    run = load_run(source)
    out = Path(out) if out is not None else run.path / "animation.gif"
    out.parent.mkdir(parents=True, exist_ok=True)
    frames = frame_indices(run.time_s, fps, speed, max_frames)
    # playback: as many frames per second as keeps ``speed`` when frames were thinned
    span = float(run.time_s[-1] - run.time_s[0])
    play_fps = fps if len(frames) < 2 else max(1.0, min(fps, (len(frames) - 1) * speed / span))
    follow = _moving(run) if follow is None else follow
    colours = agent_colours(run.n_agents)

    x0, x1, y0, y1 = _extent(run, list(range(run.time_s.size)))
    if follow:
        f = run.q_form[:, :, :2]
        size = np.nanmax(np.nanmax(f, axis=1) - np.nanmin(f, axis=1), axis=0)
        half_w = 0.5 * float(size[0]) + 0.6 * float(size[1]) + 10.0
        half_h = 0.5 * float(size[1]) + 8.0
        half_w = max(half_w, half_h * 1.6)
        width_in, height_in = 9.0, 9.0 * half_h / half_w
    else:
        width_in = 8.0
        height_in = float(np.clip(8.0 * (y1 - y0) / (x1 - x0), 3.0, 8.0))
    fig = new_figure(width_in, height_in + 0.6)
    ax = fig.add_subplot()
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    if run.net_file is not None:
        _draw_network(ax, run.net_file)
    moving_obstacles = _obstacles_move(run)
    if not moving_obstacles:
        draw_obstacles(ax, run.obstacles_at(run.time_s[0]))
    agents = []
    forms = []
    trails = []
    for a in range(run.n_agents):
        p = Polygon(np.zeros((4, 2)), closed=True, facecolor=colours[a], edgecolor="black", lw=0.5)
        p.set_zorder(5)
        agents.append(ax.add_patch(p))
        g = Polygon(np.zeros((4, 2)), closed=True, fill=False, ls="--", lw=0.6, edgecolor="#333")
        g.set_zorder(4)
        forms.append(ax.add_patch(g))
        trails.append(ax.plot([], [], lw=0.8, color=colours[a], alpha=0.7, zorder=2)[0])
    title = ax.set_title("")
    dynamic = []
    trail_steps = 1
    if run.time_s.size > 1:
        trail_steps = max(1, int(round(TRAIL_S / max(np.median(np.diff(run.time_s)), 1e-9))))

    def draw(k: int) -> None:
        here = run.present[k]
        corners = vertices(run.q[k, :, 0], run.q[k, :, 1], run.q[k, :, 2],
                           run.length_m[k], run.width_m[k])  # fmt: skip
        ref = vertices(run.q_form[k, :, 0], run.q_form[k, :, 1], run.q_form[k, :, 2],
                       run.length_m[k], run.width_m[k])  # fmt: skip
        for a in range(run.n_agents):
            agents[a].set_visible(bool(here[a]))
            forms[a].set_visible(bool(here[a]) and bool(np.isfinite(run.q_form[k, a, 0])))
            if here[a]:
                agents[a].set_xy(corners[a])
                forms[a].set_xy(ref[a])
                # an avoiding agent's outline takes its mode's colour
                mode = run.mode[k, a]
                agents[a].set_edgecolor("black" if mode == "tracking" else MODE_COLOURS[mode])
                agents[a].set_linewidth(0.5 if mode == "tracking" else 1.8)
            xy = run.q[max(0, k - trail_steps) : k + 1, a, :2]
            trails[a].set_data(xy[:, 0], xy[:, 1])
        for artist in dynamic:
            artist.remove()
        dynamic.clear()
        if moving_obstacles:
            dynamic.extend(draw_obstacles(ax, run.obstacles_at(run.time_s[k])))
        if follow and here.any():
            cx, cy = np.nanmean(run.q[k, here, 0]), np.nanmean(run.q[k, here, 1])
            ax.set_xlim(cx - half_w, cx + half_w)
            ax.set_ylim(cy - half_h, cy + half_h)
        title.set_text(f"{run.name}   t = {run.time_s[k]:6.2f} s")

    paths = [out]
    writer_list = [PillowWriter(fps=play_fps)]
    if writers.is_available("ffmpeg"):
        paths.append(out.with_suffix(".mp4"))
        writer_list.append(FFMpegWriter(fps=play_fps))
    progress = Progress(len(frames), quiet, label=f"animate {run.name}", unit="frames")
    # lay the figure out once: a constrained layout on every frame would draw it twice
    draw(int(frames[0]))
    fig.canvas.draw()
    fig.set_layout_engine("none")
    with ExitStack() as stack:
        for w, p in zip(writer_list, paths):
            stack.enter_context(w.saving(fig, str(p), dpi))
        for n, k in enumerate(frames):
            draw(int(k))
            for w in writer_list:
                w.grab_frame()
            progress.show(n + 1)
    progress.done()
    return paths
