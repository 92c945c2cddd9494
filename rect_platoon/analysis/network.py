"""A SUMO network as polygons to draw under a run: roads, sidewalks, crossings, junctions.

sumolib reads the .net.xml (with pedestrian connections, so crossings and walking areas are
there); each lane becomes its centre line buffered by half its width. Coordinates are SUMO's
network coordinates, which are the coordinates a SUMO run records.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
import shapely

# what each kind is drawn as: face colour, and the kind's place from bottom to top
STYLE = {
    "junction": ("#9a9a9a", 0),
    "road": ("#b4b4b4", 1),
    "sidewalk": ("#e3d3ad", 2),
    "walkingarea": ("#e3d3ad", 2),
    "crossing": ("#f4f4f4", 3),
}


@dataclass(frozen=True)
class NetworkShapes:
    """Polygons (lists of (k, 2) vertex arrays, network coordinates in m) by kind."""

    road: list
    sidewalk: list
    crossing: list
    walkingarea: list
    junction: list

    def by_kind(self) -> dict[str, list]:
        return {k: getattr(self, k) for k in STYLE}


def _lane_polygon(shape, width_m: float):
    line = shapely.LineString(shape)
    if line.length == 0:
        return None
    poly = line.buffer(width_m / 2, cap_style="flat", join_style="mitre", mitre_limit=3.0)
    if poly.is_empty:
        return None
    poly = poly if poly.geom_type == "Polygon" else max(poly.geoms, key=lambda g: g.area)
    return np.asarray(poly.exterior.coords)


def classify_lane(function: str, permissions) -> str:
    """The kind a lane is drawn as, from its edge's function and the lane's vehicle classes.

    A sidewalk is a lane that only pedestrians may use; crossings and walking areas are
    SUMO's special pedestrian edges; everything else (internal lanes too) is road.
    """
    if function in ("crossing", "walkingarea"):
        return function
    if set(permissions) == {"pedestrian"}:
        return "sidewalk"
    return "road"


@lru_cache(maxsize=4)
def read_network(net_file: str) -> NetworkShapes:
    """Read a SUMO network into polygons (cached: a report draws it several times)."""
    import sumolib

    net = sumolib.net.readNet(str(net_file), withPedestrianConnections=True)
    out = {k: [] for k in STYLE}
    for edge in net.getEdges(withInternal=True):
        function = edge.getFunction()
        for lane in edge.getLanes():
            kind = classify_lane(function, lane.getPermissions())
            shape = lane.getShape()
            if kind == "walkingarea" and len(shape) >= 3:
                # a walking area's lane shape is its outline
                out[kind].append(np.asarray(shape, dtype=float))
                continue
            poly = _lane_polygon(shape, lane.getWidth())
            if poly is not None:
                out[kind].append(poly)
    for node in net.getNodes():
        shape = node.getShape()
        if len(shape) >= 3:
            out["junction"].append(np.asarray(shape, dtype=float)[:, :2])
    return NetworkShapes(**out)


def draw_network(ax, net_file) -> dict:
    """Draw the network on a matplotlib axes underneath everything; returns {kind: collection}.

    Each collection's gid is its kind ("road", "sidewalk", "crossing", ...).
    """
    from matplotlib.collections import PolyCollection

    shapes = read_network(str(Path(net_file).resolve()))
    drawn = {}
    for kind, polys in shapes.by_kind().items():
        if not polys:
            continue
        colour, layer = STYLE[kind]
        coll = PolyCollection(
            polys,
            facecolors=colour,
            edgecolors="#7a7a7a" if kind != "crossing" else "#9a9a9a",
            linewidths=0.3,
            hatch="---" if kind == "crossing" else None,
            zorder=-10 + layer,
        )
        coll.set_gid(kind)
        ax.add_collection(coll, autolim=False)
        drawn[kind] = coll
    return drawn
