"""Scenario files (TOML): reading, validation, and building the core's objects.

Every parameter of FORMULAS.md is settable; an unknown key, a wrong type or a bad value raises
:class:`ScenarioError` naming the file and the field. The sections:

``[scenario]`` name, duration_s, step_s, seed, record_every (steps between recorded rows).
``[agents]`` count, length_m, width_m, comm_range_m, sensing_range_m, max_speed_mps,
max_turn_rate_radps (each one number, or a list with one per agent: a mixed fleet),
model ("holonomic", the paper's, or "bicycle", a car) with the bicycle's wheelbase_m,
max_steer_rad, max_accel_mps2, max_decel_mps2, gear_change_s (numbers or lists) and reverse
(true/false),
initial ("paper", "circle" or "explicit"), initial_radius_m (circle),
poses (explicit: one [x_m, y_m, heading_rad] per agent).
``[formation]`` kind and the fields of :class:`rect_platoon.core.formations.Formation`
(kind "antipodal": each agent's reference is the point opposite its start, through the origin).
``[controller]`` the fields of :class:`rect_platoon.core.model.ControlParams`.
``[[obstacles]]`` kind "rect" (x_m, y_m, heading_rad, length_m, width_m) or "circle"
(x_m, y_m, radius_m), optional id, optional vx_mps, vy_mps (a constant velocity).
``[sumo]`` makes it a SUMO co-simulation (see :data:`SUMO_KEYS`); file paths in it are
relative to the scenario file. With it, ``agents.initial`` may be "sumo": the vehicles start
where SUMO inserts them.
``scenario.extends``: the path of a scenario this one builds on; its tables are merged key by
key (this file wins; an ``[[obstacles]]`` list here replaces the base's).
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .core.formations import TRANSLATING, Formation
from .core.model import Agents, ControlParams, Obstacles
from .metrics import obstacle_gaps, pair_gaps
from .paths import is_plain_name, name_error


class ScenarioError(ValueError):
    """A scenario file that cannot be used; the message names the file and the field."""


_SCENARIO_KEYS = {
    "name": str,
    "duration_s": float,
    "step_s": float,
    "seed": int,
    "record_every": int,
    "extends": str,
}
SUMO_KEYS = {
    "net_file": str,  # the network (required)
    "route_files": list,  # SUMO route files (traffic, persons, parked cars, the vType)
    "additional_files": list,  # SUMO additional files (parking areas, polygons)
    "sumo_args": list,  # more SUMO command-line options, as a list of strings
    "api": str,  # "libsumo" (default), "traci", or "traci-gui" (sumo-gui through traci)
    "vtype": str,  # the agents' vType: one in the route files, or made from agents.length_m
    "route": str,  # a route ID in the route files for the agents to depart on ...
    "route_edges": list,  # ... or the edges of that route
    "vehicle_prefix": str,  # agent IDs: prefix + index (default "agent")
    "vehicles": list,  # instead: control these vehicles of the route files (in slot order)
    "depart_lane": int,  # lane index the agents depart on
    "depart_pos_m": float,  # departPos of agent 0; the others behind it
    "depart_spacing_m": float,  # distance between consecutive agents' departPos
    "follow_route": bool,  # the formation moves along the route (a road-following reference)
    "path_lane_index": int,  # the lane the road-following path runs along
    "polygon_obstacles": bool,  # SUMO's polygons are obstacles (default true)
    "fcd_output": bool,  # write SUMO's FCD output (fcd.xml) into the run folder
    "timeout_s": float,  # a SUMO that does not answer in this long fails the run (default 60)
}


class _PerAgent:
    """Marks a field given as one number for every agent or a list of one per agent."""


PER_AGENT = _PerAgent
_AGENT_KEYS = {
    "count": int,
    "length_m": PER_AGENT,
    "width_m": PER_AGENT,
    "comm_range_m": PER_AGENT,
    "sensing_range_m": PER_AGENT,
    "max_speed_mps": PER_AGENT,
    "max_turn_rate_radps": PER_AGENT,
    "model": str,
    "wheelbase_m": PER_AGENT,
    "max_steer_rad": PER_AGENT,
    "max_accel_mps2": PER_AGENT,
    "max_decel_mps2": PER_AGENT,
    "reverse": bool,
    "gear_change_s": PER_AGENT,
    "initial": str,
    "initial_radius_m": float,
    "poses": list,
}
_OBSTACLE_KEYS = {
    "rect": {
        "kind": str,
        "id": str,
        "x_m": float,
        "y_m": float,
        "heading_rad": float,
        "length_m": float,
        "width_m": float,
        "vx_mps": float,
        "vy_mps": float,
    },
    "circle": {
        "kind": str,
        "id": str,
        "x_m": float,
        "y_m": float,
        "radius_m": float,
        "vx_mps": float,
        "vy_mps": float,
    },
}
_OPTIONAL_OBSTACLE_KEYS = ("kind", "id", "heading_rad", "vx_mps", "vy_mps")
_SECTIONS = ("scenario", "agents", "formation", "controller", "obstacles", "sumo")


def _field_types(cls) -> dict[str, type]:
    out = {}
    for f in dataclasses.fields(cls):
        t = f.type if isinstance(f.type, str) else getattr(f.type, "__name__", str(f.type))
        if "tuple" in t:
            out[f.name] = list
        elif t.startswith("int"):
            out[f.name] = int
        elif t.startswith("str"):
            out[f.name] = str
        else:
            out[f.name] = float
    return out


_FORMATION_KEYS = {k: v for k, v in _field_types(Formation).items() if k != "n"}
_CONTROLLER_KEYS = _field_types(ControlParams)


@dataclass(frozen=True)
class Scenario:
    """A validated scenario, ready to run."""

    path: str
    name: str
    duration_s: float
    step_s: float
    seed: int
    record_every: int
    params: ControlParams
    agents: Agents
    formation: Formation
    obstacles: Obstacles
    initial: np.ndarray | None  # (n, 3) x_m, y_m, heading_rad; None: where SUMO puts them
    raw: dict
    sumo: dict | None = None  # the validated [sumo] table, paths resolved; None: kinematic

    def with_overrides(self, seed=None, duration_s=None, step_s=None) -> Scenario:
        """The same scenario with command-line overrides (the random start redrawn for a seed)."""
        raw = {k: dict(v) if isinstance(v, dict) else v for k, v in self.raw.items()}
        sc = raw.setdefault("scenario", {})
        if seed is not None:
            sc["seed"] = seed
        if duration_s is not None:
            sc["duration_s"] = duration_s
        if step_s is not None:
            sc["step_s"] = step_s
        return build(raw, self.path)


def load(path, _seen=None) -> Scenario:
    """Read and validate a scenario file."""
    path = str(path)
    try:
        text = Path(path).read_text()
    except FileNotFoundError:
        raise ScenarioError(f"{path}: no such scenario file") from None
    except OSError as e:
        raise ScenarioError(f"{path}: cannot read: {e.strerror}") from None
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ScenarioError(f"{path}: not valid TOML: {e}") from None
    base = raw.get("scenario", {}).get("extends") if isinstance(raw.get("scenario"), dict) else None
    if base is not None:
        if not isinstance(base, str):
            raise ScenarioError(f"{path}: scenario.extends: expected a file path, got {base!r}")
        base_path = Path(path).parent / base
        if _seen is not None and str(base_path.resolve()) in _seen:
            raise ScenarioError(f"{path}: scenario.extends: {base} extends itself")
        seen = (_seen or set()) | {str(Path(path).resolve())}
        base_raw = load(base_path, _seen=seen).raw
        _absolute_sumo_paths(base_raw, base_path)  # a base's files are relative to the base
        raw = _merge(base_raw, raw)
        raw["scenario"].pop("extends", None)
    return build(raw, path)


def _absolute_sumo_paths(raw: dict, path) -> None:
    table = raw.get("sumo")
    if not isinstance(table, dict):
        return
    here = Path(path).parent
    for key in ("net_file", "route_files", "additional_files"):
        v = table.get(key)
        if isinstance(v, str):
            table[key] = str((here / v).resolve())
        elif isinstance(v, list):
            table[key] = [str((here / f).resolve()) if isinstance(f, str) else f for f in v]


def _merge(base: dict, top: dict) -> dict:
    out = {k: dict(v) if isinstance(v, dict) else v for k, v in base.items()}
    for k, v in top.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k].update(v)
        else:
            out[k] = v
    return out


def _check(path, section, table, keys):
    if not isinstance(table, dict):
        raise ScenarioError(f"{path}: [{section}]: expected a table")
    out = {}
    for key, value in table.items():
        where = f"{path}: {section}.{key}"
        if key not in keys:
            raise ScenarioError(f"{where}: unknown key (expected one of {', '.join(sorted(keys))})")
        want = keys[key]
        if want is PER_AGENT:
            items = value if isinstance(value, list) else [value]
            if not items or any(
                isinstance(v, bool) or not isinstance(v, (int, float)) for v in items
            ):
                raise ScenarioError(
                    f"{where}: expected a number or a list of one number per agent, got {value!r}"
                )
            value = [float(v) for v in items] if isinstance(value, list) else float(value)
        elif want is float:
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ScenarioError(f"{where}: expected a number, got {value!r}")
            value = float(value)
        elif want is int:
            if isinstance(value, bool) or not isinstance(value, int):
                raise ScenarioError(f"{where}: expected an integer, got {value!r}")
        elif not isinstance(value, want):
            raise ScenarioError(f"{where}: expected a {want.__name__}, got {value!r}")
        out[key] = value
    return out


def _paper_initial(n: int, rng) -> np.ndarray:
    """Section V: q_i(0) = [R0 sin(2 pi (i-1)/R0 + pi), R0 cos(...), 2 pi + U(0, 1)]."""
    i = np.arange(1, n + 1)
    r0 = np.where(i <= 5, 10.0, 20.0)
    ang = 2 * np.pi * (i - 1) / r0 + np.pi
    return np.column_stack([r0 * np.sin(ang), r0 * np.cos(ang), 2 * np.pi + rng.uniform(0, 1, n)])


def build(raw: dict, path: str = "<scenario>") -> Scenario:
    """Validate a parsed scenario table and build the core's objects from it."""
    for section in raw:
        if section not in _SECTIONS:
            raise ScenarioError(
                f"{path}: [{section}]: unknown section (expected one of {', '.join(_SECTIONS)})"
            )
    sc = _check(path, "scenario", raw.get("scenario", {}), _SCENARIO_KEYS)
    if not is_plain_name(sc.get("name", Path(path).stem)):  # it names the run folder
        raise ScenarioError(name_error(f"{path}: scenario.name", sc.get("name", Path(path).stem)))
    ag = _check(path, "agents", raw.get("agents", {}), _AGENT_KEYS)
    fo = _check(path, "formation", raw.get("formation", {}), _FORMATION_KEYS)
    co = _check(path, "controller", raw.get("controller", {}), _CONTROLLER_KEYS)

    def positive(section, table, key, default=None):
        v = table.get(key, default)
        bad = v is None or any(not x > 0 for x in (v if isinstance(v, list) else [v]))
        if bad:
            raise ScenarioError(f"{path}: {section}.{key}: expected a positive number, got {v!r}")
        return v

    duration = positive("scenario", sc, "duration_s", 30.0)
    step = positive("scenario", sc, "step_s", 0.05)
    record_every = positive("scenario", sc, "record_every", 1)
    seed = sc.get("seed", 0)
    n = positive("agents", ag, "count", 15)
    length = positive("agents", ag, "length_m", 3.0)
    width = positive("agents", ag, "width_m", 1.0)
    for key, value in ag.items():
        if isinstance(value, list) and _AGENT_KEYS[key] is PER_AGENT and len(value) != n:
            raise ScenarioError(
                f"{path}: agents.{key}: expected {n} values (agents.count), got {len(value)}"
            )
    for key in (
        "comm_range_m",
        "sensing_range_m",
        "max_speed_mps",
        "max_turn_rate_radps",
        "wheelbase_m",
        "max_steer_rad",
        "max_accel_mps2",
        "max_decel_mps2",
        "initial_radius_m",
    ):
        if key in ag:
            positive("agents", ag, key)

    try:
        params = ControlParams(**co)
    except (TypeError, ValueError) as e:
        raise ScenarioError(f"{path}: controller.{e}") from None

    try:
        agents = Agents(
            np.broadcast_to(np.asarray(length, dtype=float), (n,)),
            np.broadcast_to(np.asarray(width, dtype=float), (n,)),
            comm_range_m=ag.get("comm_range_m", 10.0),
            sensing_range_m=ag.get("sensing_range_m", 10.0),
            max_speed_mps=ag.get("max_speed_mps", np.inf),
            max_turn_rate_radps=ag.get("max_turn_rate_radps", np.inf),
            model=ag.get("model", "holonomic"),
            wheelbase_m=ag.get("wheelbase_m", np.nan),
            max_steer_rad=ag.get("max_steer_rad", np.radians(35.0)),
            max_accel_mps2=ag.get("max_accel_mps2", np.inf),
            max_decel_mps2=ag.get("max_decel_mps2", np.inf),
            reverse=ag.get("reverse", True),
            gear_change_s=ag.get("gear_change_s", 0.5),
        )
        agents.check_ranges(params)
    except ValueError as e:
        raise ScenarioError(f"{path}: agents.{e}") from None

    sumo = _sumo(path, raw["sumo"]) if "sumo" in raw else None
    if sumo is not None and "vehicles" in sumo:
        if len(sumo["vehicles"]) != n:
            got = len(sumo["vehicles"])
            raise ScenarioError(
                f"{path}: sumo.vehicles: expected {n} IDs (agents.count), got {got}"
            )
        if ag.get("initial", "paper") != "sumo":
            raise ScenarioError(
                f"{path}: agents.initial: vehicles of the route files start where SUMO puts "
                "them: expected 'sumo'"
            )
    rng = np.random.default_rng(seed)
    initial_kind = ag.get("initial", "paper")
    if initial_kind == "sumo":
        if sumo is None:
            raise ScenarioError(f"{path}: agents.initial: 'sumo' needs a [sumo] section")
        initial = None
    elif initial_kind == "paper":
        initial = _paper_initial(n, rng)
    elif initial_kind == "circle":
        r = ag.get("initial_radius_m", 30.0)
        ang = 2 * np.pi * np.arange(n) / n
        initial = np.column_stack([r * np.cos(ang), r * np.sin(ang), ang + np.pi])
    elif initial_kind == "explicit":
        poses = ag.get("poses")
        try:
            initial = np.asarray(poses, dtype=float)
        except (TypeError, ValueError):
            initial = None
        if initial is None or initial.shape != (n, 3) or not np.all(np.isfinite(initial)):
            raise ScenarioError(
                f"{path}: agents.poses: expected {n} rows of [x_m, y_m, heading_rad], got {poses!r}"
            )
    else:
        raise ScenarioError(
            f"{path}: agents.initial: expected 'paper', 'circle', 'explicit' or 'sumo', "
            f"got {initial_kind!r}"
        )

    kind = fo.pop("kind", "line")
    if kind == "antipodal" and initial is None:
        raise ScenarioError(f"{path}: formation.kind: 'antipodal' needs known initial poses")
    if kind == "antipodal":
        fo["points"] = [(-x, -y, h) for x, y, h in initial]
        kind = "points"
    if "points" in fo:
        try:
            fo["points"] = tuple(tuple(float(v) for v in row) for row in fo["points"])
        except (TypeError, ValueError):
            raise ScenarioError(
                f"{path}: formation.points: expected rows of [x_m, y_m, heading_rad]"
            ) from None
    try:
        formation = Formation(kind=kind, n=n, **fo)
    except (TypeError, ValueError) as e:
        raise ScenarioError(f"{path}: formation.{e}") from None

    if sumo is not None and sumo["follow_route"] and kind not in TRANSLATING:
        raise ScenarioError(
            f"{path}: formation.kind: a road-following formation is a translating shape "
            f"({', '.join(TRANSLATING)}), got {kind!r}"
        )
    obstacles = _obstacles(path, raw.get("obstacles", []))
    if initial is not None:
        _check_initial_overlaps(path, initial, agents, obstacles)
    return Scenario(
        path,
        sc.get("name", Path(path).stem),
        duration,
        step,
        seed,
        record_every,
        params,
        agents,
        formation,
        obstacles,
        initial,
        raw,
        sumo,
    )


def _sumo(path, table) -> dict:
    """Validate [sumo]; resolve its file paths against the scenario file's folder."""
    t = _check(path, "sumo", table, SUMO_KEYS)
    here = Path(path).parent
    out = {
        "route_files": [],
        "additional_files": [],
        "sumo_args": [],
        "api": "libsumo",
        "vtype": "rect_agent",
        "vehicle_prefix": "agent",
        "depart_lane": 0,
        "depart_pos_m": 10.0,
        "depart_spacing_m": 10.0,
        "follow_route": False,
        "path_lane_index": 0,
        "polygon_obstacles": True,
        "fcd_output": False,
        "timeout_s": 60.0,
        **t,
    }
    if "net_file" not in t:
        raise ScenarioError(f"{path}: sumo.net_file: missing")
    for key in ("route_files", "additional_files", "sumo_args", "route_edges"):
        if key in out and not all(isinstance(v, str) for v in out[key]):
            raise ScenarioError(f"{path}: sumo.{key}: expected a list of strings")
    for key in ("net_file", "route_files", "additional_files"):
        files = [out[key]] if key == "net_file" else out[key]
        resolved = []
        for f in files:
            p = (here / f).resolve()
            if not p.is_file():
                raise ScenarioError(f"{path}: sumo.{key}: no such file {f!r} (looked for {p})")
            resolved.append(str(p))
        out[key] = resolved[0] if key == "net_file" else resolved
    if out["api"] not in ("libsumo", "traci", "traci-gui"):
        raise ScenarioError(
            f"{path}: sumo.api: expected 'libsumo', 'traci' or 'traci-gui', got {out['api']!r}"
        )
    if "vehicles" in out:
        if not out["vehicles"] or not all(isinstance(v, str) for v in out["vehicles"]):
            raise ScenarioError(f"{path}: sumo.vehicles: expected a list of vehicle IDs")
        if "route" in out and "route_edges" in out:
            raise ScenarioError(f"{path}: sumo.route: expected at most one of route, route_edges")
    elif ("route" in out) == ("route_edges" in out):
        raise ScenarioError(f"{path}: sumo.route: expected exactly one of route, route_edges")
    if out["depart_spacing_m"] <= 0:
        raise ScenarioError(f"{path}: sumo.depart_spacing_m: expected a positive distance")
    if not (math.isfinite(out["timeout_s"]) and out["timeout_s"] > 0):
        raise ScenarioError(
            f"{path}: sumo.timeout_s: expected a positive finite number of seconds, "
            f"got {out['timeout_s']}"
        )
    return out


def _obstacles(path, rows) -> Obstacles:
    if not isinstance(rows, list):
        raise ScenarioError(f"{path}: obstacles: expected an array of tables [[obstacles]]")
    rects, circles, rect_ids, circle_ids = [], [], [], []
    velocity = {"rect": [], "circle": []}
    for k, row in enumerate(rows):
        where = f"obstacles[{k}]"
        if not isinstance(row, dict):
            raise ScenarioError(f"{path}: {where}: expected a table")
        kind = row.get("kind")
        if kind not in _OBSTACLE_KEYS:
            raise ScenarioError(f"{path}: {where}.kind: expected 'rect' or 'circle', got {kind!r}")
        o = _check(path, where, row, _OBSTACLE_KEYS[kind])
        need = [key for key in _OBSTACLE_KEYS[kind] if key not in _OPTIONAL_OBSTACLE_KEYS]
        for key in need:
            if key not in o:
                raise ScenarioError(f"{path}: {where}.{key}: missing")
        for key in ("length_m", "width_m", "radius_m"):
            if key in o and not o[key] > 0:
                raise ScenarioError(
                    f"{path}: {where}.{key}: expected a positive number, got {o[key]!r}"
                )
        oid = o.get("id", f"{kind}{k}")
        velocity[kind].append([o.get("vx_mps", 0.0), o.get("vy_mps", 0.0)])
        if kind == "rect":
            rects.append(
                [o["x_m"], o["y_m"], o.get("heading_rad", 0.0), o["length_m"], o["width_m"]]
            )
            rect_ids.append(oid)
        else:
            circles.append([o["x_m"], o["y_m"], o["radius_m"]])
            circle_ids.append(oid)
    return Obstacles(
        np.array(rects).reshape(-1, 5),
        np.array(circles).reshape(-1, 3),
        tuple(rect_ids),
        tuple(circle_ids),
        rect_velocity=np.array(velocity["rect"]).reshape(-1, 2),
        circle_velocity=np.array(velocity["circle"]).reshape(-1, 2),
    )


def _check_initial_overlaps(path, q, agents: Agents, obstacles: Obstacles) -> None:
    i, j, d = pair_gaps(q, agents)
    bad = np.flatnonzero(d <= 0)
    if bad.size:
        k = bad[0]
        raise ScenarioError(
            f"{path}: agents.initial: agents {i[k]} and {j[k]} overlap at the start "
            f"(gap {d[k]:.3f} m)"
        )
    gaps, ids = obstacle_gaps(q, agents, obstacles)
    hit = np.argwhere(gaps <= 0)
    if hit.size:
        a, k = hit[0]
        raise ScenarioError(
            f"{path}: agents.initial: agent {a} overlaps obstacle {ids[k]} at the start"
        )
