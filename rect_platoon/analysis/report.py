"""A run report: one self-contained HTML page (figures embedded as PNG data).

The page holds the scenario (its file as it reads now, and the parameters it builds to), the
summary the runner wrote, what the recorded rows say, a per-agent table and the figures.
"""

from __future__ import annotations

import base64
import dataclasses
import html
import io
import time
from pathlib import Path

import numpy as np

from .measures import distance_representative, mode_time_s, run_metrics, tracking_errors
from .plots import standard_figures
from .runs import Run, display_path, load_run

FIGURE_CAPTIONS = {
    "paper": "The paper's layout (Fig. 4 to 8): (a) snapshots, (b) distance representative "
    "d*_i [73], (c-e) tracking errors against q_id.",
    "snapshots": "Snapshots: the rectangles to scale, q_if dashed, trails, escape points.",
    "distance_representative": "d*_i = (prod_{j != i} d_ij)^(1/(N-1)) [73], one line per agent.",
    "errors_reference": "Tracking errors against q_id, the reference tracked then (an escape "
    "point while escaping).",
    "errors_formation": "Tracking errors against q_if, the formation reference.",
    "gaps": "The least gaps over all agents; below zero would be a collision.",
    "modes": "The avoidance mode of every agent (Algorithm 1).",
}

_CSS = """
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 1200px; color: #222; }
h1 { font-size: 1.5em; } h2 { font-size: 1.2em; border-bottom: 1px solid #ccc; }
table { border-collapse: collapse; font-size: 0.9em; margin: 0.5em 0 1em; }
td, th { border: 1px solid #ccc; padding: 2px 8px; text-align: left; }
th { background: #f2f2f2; } td.num { text-align: right; font-variant-numeric: tabular-nums; }
pre { background: #f7f7f7; padding: 0.8em; overflow-x: auto; font-size: 0.85em; }
figure { margin: 1em 0; } figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 0.9em; color: #555; } .note { color: #666; font-size: 0.9em; }
.cols { display: flex; gap: 2em; flex-wrap: wrap; }
"""


def _fmt(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        if not np.isfinite(v):
            return str(v)
        return f"{v:.4g}" if abs(v) >= 1e-3 or v == 0 else f"{v:.2e}"
    if isinstance(v, (list, tuple)):
        return ", ".join(_fmt(x) for x in v)
    return str(v)


def _table(rows, header=None) -> str:
    out = ["<table>"]
    if header:
        out.append("<tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in header) + "</tr>")
    for row in rows:
        cells = []
        for k, v in enumerate(row):
            number = isinstance(v, (int, float)) and not isinstance(v, bool)
            cls = ' class="num"' if k > 0 and number else ""
            cells.append(f"<td{cls}>{html.escape(_fmt(v))}</td>")
        out.append("<tr>" + "".join(cells) + "</tr>")
    out.append("</table>")
    return "\n".join(out)


def _png(fig, dpi: int) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def _scenario_section(run: Run) -> str:
    s = run.summary
    path = run.scenario_file
    parts = []
    named = s.get("scenario_file")
    if path is None:
        where = f"{named} (not found now)" if named else "not recorded"
        parts.append(f'<p class="note">Scenario file: {html.escape(where)}.</p>')
        return "\n".join(parts)
    parts.append(
        f"<p>Scenario file: <code>{html.escape(display_path(path))}</code> "
        '<span class="note">(as it reads now)</span></p>'
    )
    text = path.read_text(errors="replace")
    parts.append(f"<pre>{html.escape(text)}</pre>")
    try:
        from ..scenario import ScenarioError, load

        sc = load(path).with_overrides(s.get("seed"), s.get("duration_s"), s.get("step_s"))
    except (ScenarioError, OSError, ValueError) as e:  # ValueError: not UTF-8, say
        reason = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        parts.append(f'<p class="note">Not a kinematic scenario file ({html.escape(reason)}).</p>')
        return "\n".join(parts)
    params = dataclasses.asdict(sc.params)
    formation = {k: v for k, v in dataclasses.asdict(sc.formation).items() if k != "points"}
    agents = {
        "count": sc.agents.n,
        "length_m": sorted(set(np.round(sc.agents.length_m, 6).tolist())),
        "width_m": sorted(set(np.round(sc.agents.width_m, 6).tolist())),
        "comm_range_m": sorted(set(np.round(np.atleast_1d(sc.agents.comm_range_m), 6).tolist())),
        "sensing_range_m": sorted(
            set(np.round(np.atleast_1d(sc.agents.sensing_range_m), 6).tolist())
        ),
        "obstacles": len(sc.obstacles.rect_ids) + len(sc.obstacles.circle_ids),
    }
    parts.append("<p>Parameters as the scenario builds them (defaults included):</p>")
    parts.append('<div class="cols">')
    for title, d in (("controller", params), ("formation", formation), ("agents", agents)):
        parts.append(f"<div><b>{title}</b>" + _table(sorted(d.items())) + "</div>")
    parts.append("</div>")
    return "\n".join(parts)


def _ending(s: dict) -> str:
    """How the run ended, when it did not complete (summary ``status`` and ``error``)."""
    status = s.get("status") or ("interrupted" if s.get("interrupted") else None)
    said = {"interrupted": "was interrupted", "terminated": "was terminated", "failed": "failed"}
    if status not in said:
        return ""
    error = f": {s['error']}" if s.get("error") else ""
    return f" <b>The run {said[status]}</b>{html.escape(error)}."


def _agent_table(run: Run) -> str:
    e = tracking_errors(run, "formation")
    d = distance_representative(run)
    modes = mode_time_s(run)
    rows = []
    for a, aid in enumerate(run.agent_ids):
        seen = np.flatnonzero(run.present[:, a])
        last = seen[-1]
        gap_a = run.agent_gap_m[:, a]
        gap_o = run.obstacle_gap_m[:, a]
        rows.append(
            (
                aid,
                float(np.hypot(e[last, a, 0], e[last, a, 1])),
                float(abs(e[last, a, 2])),
                float(np.nanmin(gap_a)) if np.isfinite(gap_a).any() else None,
                float(np.nanmin(gap_o)) if np.isfinite(gap_o).any() else None,
                float(d[last, a]) if np.isfinite(d[last, a]) else None,
                float(modes["escaping"][a]),
                float(modes["yielding"][a]),
            )
        )
    header = (
        "agent",
        "final |p - p_if| (m)",
        "final |phi - phi_if| (rad)",
        "least agent gap (m)",
        "least obstacle gap (m)",
        "final d* (m)",
        "escaping (s)",
        "yielding (s)",
    )
    return _table(rows, header)


def write_report(source, out=None, dpi: int = 90) -> Path:
    """Write the report of a run (default ``<run folder>/report.html``); returns its path."""
    t0 = time.perf_counter()
    run = load_run(source)
    out = Path(out) if out is not None else run.path / "report.html"
    out.parent.mkdir(parents=True, exist_ok=True)
    s = run.summary
    figures = standard_figures(run)
    images = {name: _png(fig, dpi) for name, fig in figures.items()}
    summary_rows = sorted((k, v) for k, v in s.items() if k != "final_position_errors_m")
    if "final_position_errors_m" in s:
        summary_rows.append(("final_position_errors_m", s["final_position_errors_m"]))
    measured = run_metrics(run)
    title = f"{run.name}: run report"
    body = [
        f"<h1>{html.escape(title)}</h1>",
        "<p>"
        f"Backend <b>{html.escape(run.backend)}</b>, {run.n_agents} agents, "
        f"t = {run.time_s[0]:g} to {run.time_s[-1]:g} s in {run.time_s.size} recorded steps. "
        f"Run folder <code>{html.escape(display_path(run.path))}</code>." + _ending(s) + "</p>",
        "<h2>Scenario</h2>",
        _scenario_section(run),
    ]
    if run.net_file is not None:
        body.append(f"<p>SUMO network: <code>{html.escape(display_path(run.net_file))}</code></p>")
    elif s.get("net_file"):
        body.append(f'<p class="note">SUMO network {html.escape(s["net_file"])} not found.</p>')
    body += [
        "<h2>Summary</h2>",
        '<div class="cols"><div><b>summary.json</b> (the runner, every step)',
        _table(summary_rows) if summary_rows else '<p class="note">no summary.json</p>',
        "</div><div><b>from the recorded rows</b>",
        _table(sorted(measured.items())),
        "</div></div>",
        "<h2>Agents</h2>",
        _agent_table(run),
        "<h2>Figures</h2>",
    ]
    for name, data in images.items():
        body.append(
            f'<figure id="{name}"><img alt="{name}" src="data:image/png;base64,{data}">'
            f"<figcaption>{html.escape(FIGURE_CAPTIONS.get(name, name))}</figcaption></figure>"
        )
    body.append(
        f'<p class="note">Written by rect_platoon in {time.perf_counter() - t0:.1f} s. '
        "Schema: rect_platoon.recording; equations: the paper's numbers in brackets.</p>"
    )
    page = (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        f"<title>{html.escape(title)}</title><style>{_CSS}</style></head><body>\n"
        + "\n".join(body)
        + "\n</body></html>\n"
    )
    out.write_text(page)
    return out
