"""An independent collision oracle: shapely distances over a run's CSV files.

Only the vertex formula [1]-[4] is shared with the controller; every distance and every
overlap test is shapely's.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import shapely


def corners(x, y, phi, length, width):
    """Vertices [1]-[4] written out here again, so the oracle shares no code with the core."""
    x, y, phi, length, width = (np.asarray(v, dtype=float) for v in (x, y, phi, length, width))
    c, s = np.cos(phi), np.sin(phi)
    out = []
    for sb, sa in ((1, 1), (1, -1), (-1, -1), (-1, 1)):
        out.append(
            np.stack(
                [
                    x + sb * length / 2 * c - sa * width / 2 * s,
                    y + sb * length / 2 * s + sa * width / 2 * c,
                ],
                axis=-1,
            )
        )
    return np.stack(out, axis=-2)


def min_gaps(run_dir) -> tuple[float, float]:
    """Least agent-agent and agent-obstacle distance over every recorded step (-1 = overlap)."""
    run_dir = Path(run_dir)
    tr = pd.read_csv(run_dir / "trajectories.csv")
    ob = pd.read_csv(run_dir / "obstacles.csv")
    obs_by_t = dict(tuple(ob.groupby("time_s"))) if len(ob) else {}
    min_aa, min_ao = np.inf, np.inf
    for t, g in tr.groupby("time_s"):
        polys = shapely.polygons(corners(g.x_m, g.y_m, g.heading_rad, g.length_m, g.width_m))
        i, j = np.triu_indices(len(polys), 1)
        if i.size:
            d = shapely.distance(polys[i], polys[j])
            d[shapely.intersects(polys[i], polys[j])] = -1.0
            min_aa = min(min_aa, float(d.min()))
        o = obs_by_t.get(t)
        if o is None:
            continue
        for row in o.itertuples():
            if row.kind == "rect":
                shape = shapely.Polygon(
                    corners(row.x_m, row.y_m, row.heading_rad, row.length_m, row.width_m)
                )
                d = shapely.distance(polys, shape)
            else:
                shape = shapely.Point(row.x_m, row.y_m).buffer(row.radius_m, quad_segs=64)
                d = shapely.distance(polys, shapely.Point(row.x_m, row.y_m)) - row.radius_m
            d = np.where(shapely.intersects(polys, shape), -1.0, d)
            min_ao = min(min_ao, float(d.min()))
    return min_aa, min_ao
