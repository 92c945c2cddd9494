"""The sweep's collision check: shapely distances over a run folder's CSV files.

Independent of the controller: only the vertex formula [1]-[4] is written out again here;
every distance and every overlap test is shapely's (the same logic as tests/oracle.py).
Touching counts as overlap.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import shapely


def corners(x, y, phi, length, width) -> np.ndarray:
    """(..., 4, 2) vertices [1]-[4] of rectangles (centre, heading, length along it)."""
    x, y, phi, length, width = (np.asarray(v, dtype=float) for v in (x, y, phi, length, width))
    c, s = np.cos(phi), np.sin(phi)
    out = [
        np.stack(
            [
                x + sb * length / 2 * c - sa * width / 2 * s,
                y + sb * length / 2 * s + sa * width / 2 * c,
            ],
            axis=-1,
        )
        for sb, sa in ((1, 1), (1, -1), (-1, -1), (-1, 1))
    ]
    return np.stack(out, axis=-2)


def shapely_gaps(run_dir) -> dict:
    """Least agent-agent and agent-obstacle distance (m) over every recorded step, and
    whether any pair overlapped (agents or agent and obstacle). Gaps are None where there is
    nothing to measure; 0.0 where shapes intersect."""
    run_dir = Path(run_dir)
    tr = pd.read_csv(run_dir / "trajectories.csv")
    ob_path = run_dir / "obstacles.csv"
    ob = pd.read_csv(ob_path) if ob_path.is_file() and ob_path.stat().st_size else None
    obs_by_t = dict(tuple(ob.groupby("time_s"))) if ob is not None and len(ob) else {}
    min_aa, min_ao = np.inf, np.inf
    overlap_aa = overlap_ao = False
    for t, g in tr.groupby("time_s"):
        polys = shapely.polygons(corners(g.x_m, g.y_m, g.heading_rad, g.length_m, g.width_m))
        i, j = np.triu_indices(len(polys), 1)
        if i.size:
            min_aa = min(min_aa, float(shapely.distance(polys[i], polys[j]).min()))
            overlap_aa |= bool(shapely.intersects(polys[i], polys[j]).any())
        o = obs_by_t.get(t)
        if o is None:
            continue
        rect = (o.kind == "rect").to_numpy()
        if rect.any():
            r = o[rect]
            shapes = shapely.polygons(corners(r.x_m, r.y_m, r.heading_rad, r.length_m, r.width_m))
            min_ao = min(min_ao, float(shapely.distance(polys[:, None], shapes[None, :]).min()))
            overlap_ao |= bool(shapely.intersects(polys[:, None], shapes[None, :]).any())
        if (~rect).any():
            c = o[~rect]
            centres = shapely.points(c.x_m.to_numpy(), c.y_m.to_numpy())
            radius = c.radius_m.to_numpy(dtype=float)
            d = shapely.distance(polys[:, None], centres[None, :]) - radius[None, :]
            min_ao = min(min_ao, float(np.maximum(d, 0.0).min()))
            overlap_ao |= bool((d <= 0).any())
    return {
        "shapely_agent_gap_m": float(min_aa) if np.isfinite(min_aa) else None,
        "shapely_obstacle_gap_m": float(min_ao) if np.isfinite(min_ao) else None,
        "overlap_agents": overlap_aa,
        "overlap_obstacles": overlap_ao,
        "overlap": overlap_aa or overlap_ao,
    }
