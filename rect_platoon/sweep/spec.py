"""Sweep files (TOML): validation and deterministic expansion into run specs.

A sweep names one or more groups, each a base scenario, the parameters to vary and a number
of runs; every run is a dict of overrides applied to the base scenario's raw table (dotted
keys: ``"scenario.step_s"``, ``"agents.count"``, ``"controller.k_agent"``) plus generated
layouts (random initial poses, obstacles, pedestrian flows). The same file always expands to
the same runs, with the same run IDs (a hash of the group, the base and the overrides)::

    [sweep]
    name = "demo"
    seed = 1              # all random draws come from it (and the group's name, run index)
    timeout_s = 300       # per run: a run still going then is killed and recorded as failed

    [params]              # shared by every group (a group's own win)
    "scenario.duration_s" = 10.0

    [[group]]
    name = "circle"
    base = "../paper_circle.toml"   # relative to this file
    runs = 5              # per grid point (default 1)
    [group.params]
    "scenario.step_s" = [0.05, 0.5]                  # a list: a grid axis
    "controller.k_agent" = { range = [1e-5, 3e-5, 1e-5] }   # a grid axis, stop included
    "agents.count" = { randint = [2, 15] }           # random draws, bounds included
    "controller.mu_m" = { uniform = [0.6, 1.0] }     # also loguniform
    "scenario.seed" = { choice = [1, 2, 3], weights = [1, 1, 2] }
    "formation.points" = { value = [[0, 0, 0]] }     # a fixed list value
    [group.agents_layout]   # random initial poses: agents.initial = "explicit"
    area_m = [-40, 40, -40, 40]   # x_min, x_max, y_min, y_max: every corner inside
    min_gap_m = 0.5
    [group.obstacle_layout]  # random rect and circle obstacles (before the agents)
    count = [0, 5]
    area_m = [30, 60, -25, 25]
    [group.pedestrians]      # SUMO: random <personFlow>s in a route file of the run folder
    flows = [0, 3]
    walks = [["W2C", "C2W", 196, 8]]   # from edge, to edge, departPos, arrivalPos

Grid axes multiply; ``runs`` random draws are made at every grid point. Errors are
:class:`SweepError`, one line naming the file and the field.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..paths import is_plain_name, name_error
from ..scenario import FIELDS, Scenario, ScenarioError, build, check_field, load, not_utf8
from .layouts import LayoutError, random_obstacles, random_poses

RANDOM_KINDS = ("uniform", "loguniform", "randint", "choice")
GRID_KINDS = ("range",)
_SWEEP_KEYS = {"name", "seed", "timeout_s"}
_GROUP_KEYS = {"name", "base", "runs", "params", "agents_layout", "obstacle_layout", "pedestrians"}
_AGENTS_LAYOUT_KEYS = {"area_m", "min_gap_m", "heading_rad", "max_tries"}
_OBSTACLE_LAYOUT_KEYS = {
    "count",
    "area_m",
    "rect_length_m",
    "rect_width_m",
    "circle_radius_m",
    "circle_share",
    "min_gap_m",
    "max_tries",
}
_PEDESTRIAN_KEYS = {"flows", "period_s", "begin_s", "end_s", "walks"}
# run-spec keys that are not dotted scenario keys: generated inputs, handled by the runner
PERSON_FLOWS = "sumo.person_flows"


class SweepError(ValueError):
    """A sweep file that cannot be used; the message names the file and the field."""


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep: where it comes from and what it changes.

    ``overrides`` maps dotted scenario keys to values (JSON-able); ``params`` is what the
    results table shows of them (the drawn values; generated layouts as counts)."""

    run_id: str
    index: int
    group: str
    base: str  # absolute path of the base scenario file
    overrides: dict
    params: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {
            "run_id": self.run_id,
            "index": self.index,
            "group": self.group,
            "base": self.base,
            "overrides": self.overrides,
            "params": self.params,
        }

    @classmethod
    def from_dict(cls, d: dict) -> RunSpec:
        return cls(d["run_id"], d["index"], d["group"], d["base"], d["overrides"], d["params"])


@dataclass(frozen=True)
class Sweep:
    path: str
    name: str
    seed: int
    timeout_s: float
    runs: tuple[RunSpec, ...]


def load_sweep(path) -> Sweep:
    """Read, validate and expand a sweep file (every base scenario is loaded and checked)."""
    path = str(path)
    try:
        raw = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise SweepError(f"{path}: no such sweep file") from None
    except OSError as e:
        raise SweepError(f"{path}: cannot read: {e.strerror}") from None
    except UnicodeDecodeError as e:
        raise SweepError(f"{path}: {not_utf8(e)}") from None
    except tomllib.TOMLDecodeError as e:
        raise SweepError(f"{path}: not valid TOML: {e}") from None
    for key in raw:
        if key not in ("sweep", "params", "group"):
            raise SweepError(f"{path}: [{key}]: unknown section (expected sweep, params, group)")
    sw = _table(path, "sweep", raw.get("sweep", {}), _SWEEP_KEYS)
    name = sw.get("name", Path(path).stem)
    if not is_plain_name(name):  # it names the default sweep folder
        raise SweepError(name_error(f"{path}: sweep.name", name))
    seed = sw.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise SweepError(f"{path}: sweep.seed: expected a non-negative integer, got {seed!r}")
    timeout = sw.get("timeout_s", 600.0)
    if isinstance(timeout, bool) or not isinstance(timeout, (int, float)) or not timeout > 0:
        raise SweepError(f"{path}: sweep.timeout_s: expected a positive number, got {timeout!r}")
    shared = _table(path, "params", raw.get("params", {}), None)
    groups = raw.get("group")
    if not isinstance(groups, list) or not groups:
        raise SweepError(f"{path}: group: expected one or more [[group]] tables")
    runs: list[RunSpec] = []
    names = set()
    for g_index, g in enumerate(groups):
        where = f"group[{g_index}]"
        g = _table(path, where, g, _GROUP_KEYS)
        g_name = g.get("name", f"group{g_index}")
        if not is_plain_name(g_name):  # it begins the run IDs, the run folders' names
            raise SweepError(name_error(f"{path}: {where}.name", g_name))
        if not isinstance(g_name, str) or not g_name or g_name in names:
            raise SweepError(f"{path}: {where}.name: expected a unique name, got {g_name!r}")
        names.add(g_name)
        runs += _expand_group(path, where, g_name, g, shared, seed, start=len(runs))
    return Sweep(path, str(name), seed, float(timeout), tuple(runs))


def _table(path, where, t, keys):
    if not isinstance(t, dict):
        raise SweepError(f"{path}: {where}: expected a table")
    if keys is not None:
        for key in t:
            if key not in keys:
                expected = ", ".join(sorted(keys))
                raise SweepError(f"{path}: {where}.{key}: unknown key (expected one of {expected})")
    return t


def _number(path, where, v, integer=False):
    ok = isinstance(v, int) if integer else isinstance(v, (int, float))
    if isinstance(v, bool) or not ok or not math.isfinite(v):
        kind = "an integer" if integer else "a number"
        raise SweepError(f"{path}: {where}: expected {kind}, got {v!r}")
    return v


def _interval(path, where, v, integer=False, positive=False):
    """``[lo, hi]`` (or one number: lo = hi)."""
    if not isinstance(v, list):
        v = [v, v]
    if len(v) != 2:
        raise SweepError(f"{path}: {where}: expected [low, high], got {v!r}")
    lo, hi = (_number(path, where, x, integer) for x in v)
    if lo > hi or (positive and not lo > 0):
        raise SweepError(f"{path}: {where}: expected {'0 < ' if positive else ''}low <= high")
    return lo, hi


def _area(path, where, v):
    if not isinstance(v, list) or len(v) != 4:
        raise SweepError(f"{path}: {where}: expected [x_min, x_max, y_min, y_max], got {v!r}")
    a = [_number(path, where, x) for x in v]
    if not (a[0] < a[1] and a[2] < a[3]):
        raise SweepError(f"{path}: {where}: expected x_min < x_max and y_min < y_max")
    return tuple(float(x) for x in a)


def _axis(path, where, v):
    """A parameter's spec -> ("fixed", value) | ("grid", values) | ("random", (kind, args))."""
    if isinstance(v, list):
        if not v:
            raise SweepError(f"{path}: {where}: expected a non-empty list of values")
        return "grid", list(v)
    if not isinstance(v, dict):
        return "fixed", v
    if len(v) == 1 and "value" in v:
        return "fixed", v["value"]
    kinds = [k for k in v if k in RANDOM_KINDS + GRID_KINDS]
    extra = set(v) - set(kinds) - ({"weights"} if "choice" in v else set())
    if len(kinds) != 1 or extra:
        raise SweepError(
            f"{path}: {where}: expected one of value, range, {', '.join(RANDOM_KINDS)} "
            f"(choice may have weights), got {sorted(v)}"
        )
    kind = kinds[0]
    args = v[kind]
    if kind == "range":
        if not isinstance(args, list) or len(args) != 3:
            raise SweepError(f"{path}: {where}.range: expected [start, stop, step], got {args!r}")
        start, stop, step = (_number(path, f"{where}.range", x) for x in args)
        if not step > 0 or stop < start:
            raise SweepError(f"{path}: {where}.range: expected step > 0 and stop >= start")
        count = int(math.floor((stop - start) / step + 1e-9)) + 1
        integer = all(isinstance(x, int) for x in args)
        values = [start + k * step for k in range(count)]
        return "grid", [int(x) if integer else round(float(x), 12) for x in values]
    if kind == "choice":
        if not isinstance(args, list) or not args:
            raise SweepError(f"{path}: {where}.choice: expected a non-empty list")
        w = v.get("weights")
        if w is not None:
            if not isinstance(w, list) or len(w) != len(args):
                raise SweepError(f"{path}: {where}.weights: expected {len(args)} numbers")
            w = [_number(path, f"{where}.weights", x) for x in w]
            if any(x < 0 for x in w) or not sum(w) > 0:
                raise SweepError(f"{path}: {where}.weights: expected non-negative, not all 0")
        return "random", (kind, (list(args), w))
    lo, hi = _interval(
        path, f"{where}.{kind}", args, integer=kind == "randint", positive=kind == "loguniform"
    )
    return "random", (kind, (lo, hi))


def _draw(rng, kind, args):
    if kind == "uniform":
        return float(rng.uniform(args[0], args[1]))
    if kind == "loguniform":
        return float(math.exp(rng.uniform(math.log(args[0]), math.log(args[1]))))
    if kind == "randint":
        return int(rng.integers(args[0], args[1] + 1))
    values, w = args
    p = None if w is None else np.asarray(w, dtype=float) / sum(w)
    return values[int(rng.choice(len(values), p=p))]


def _group_rng(seed: int, group: str, index: int) -> np.random.Generator:
    tag = int.from_bytes(hashlib.sha256(group.encode()).digest()[:8], "little")
    return np.random.default_rng([seed, tag, index])


def _set(raw: dict, key: str, value) -> None:
    """Set a dotted key (``section.key``; ``obstacles`` is the whole obstacle list)."""
    if key == "obstacles":
        raw["obstacles"] = copy.deepcopy(value)
        return
    section, _, name = key.partition(".")
    raw.setdefault(section, {})[name] = copy.deepcopy(value)


def _get(raw: dict, key: str, default=None):
    section, _, name = key.partition(".")
    t = raw.get(section)
    return t.get(name, default) if isinstance(t, dict) else default


def _expand_group(path, where, name, g, shared, seed, start) -> list[RunSpec]:
    if "base" not in g or not isinstance(g["base"], str):
        raise SweepError(f"{path}: {where}.base: expected the path of a scenario file")
    base = str((Path(path).parent / g["base"]).resolve())
    try:
        base_sc = load(base)
    except ScenarioError as e:
        raise SweepError(f"{path}: {where}.base: {e}") from None
    runs = g.get("runs", 1)
    if isinstance(runs, bool) or not isinstance(runs, int) or runs < 1:
        raise SweepError(f"{path}: {where}.runs: expected a positive integer, got {runs!r}")
    params = {**shared, **_table(path, f"{where}.params", g.get("params", {}), None)}
    axes = {}
    for key, v in params.items():
        section = key.partition(".")[0]
        if key != "obstacles" and (section not in _SECTIONS_OK or "." not in key):
            raise SweepError(
                f"{path}: {where}.params.{key}: expected 'obstacles' or a dotted key "
                f"'section.key' with section one of {', '.join(_SECTIONS_OK)}"
            )
        axes[key] = _axis(path, f"{where}.params.{key}", v)
    agents_layout = _agents_layout(path, f"{where}.agents_layout", g.get("agents_layout"))
    obstacle_layout = _obstacle_layout(path, f"{where}.obstacle_layout", g.get("obstacle_layout"))
    pedestrians = _pedestrians(path, f"{where}.pedestrians", g.get("pedestrians"))
    if pedestrians is not None and base_sc.sumo is None:
        raise SweepError(f"{path}: {where}.pedestrians: the base scenario has no [sumo] table")
    grid_keys = [k for k, (kind, _) in axes.items() if kind == "grid"]
    grid = list(itertools.product(*(axes[k][1] for k in grid_keys)))
    out = []
    for point in grid:
        for _ in range(runs):
            index = start + len(out)
            rng = _group_rng(seed, name, index - start)
            ov, shown = {}, {}
            for key, (kind, v) in axes.items():
                if kind == "fixed":
                    ov[key] = v
                elif kind == "grid":
                    ov[key] = point[grid_keys.index(key)]
                    shown[key] = ov[key]
                else:
                    ov[key] = _draw(rng, *v)
                    shown[key] = ov[key]
            raw = copy.deepcopy(base_sc.raw)
            for key, v in ov.items():
                _set(raw, key, v)
            try:
                if obstacle_layout is not None:
                    obs = random_obstacles(rng, **obstacle_layout)
                    ov["obstacles"] = obs
                    shown["obstacle_count"] = len(obs)
                    _set(raw, "obstacles", obs)
                if agents_layout is not None:
                    n = _get(raw, "agents.count", 15)
                    poses = random_poses(
                        rng,
                        n,
                        _get(raw, "agents.length_m", 3.0),
                        _get(raw, "agents.width_m", 1.0),
                        obstacles=raw.get("obstacles", []),
                        **agents_layout,
                    )
                    ov["agents.initial"] = "explicit"
                    ov["agents.poses"] = poses
                layout_error = None
            except LayoutError as e:
                layout_error = str(e)
            if pedestrians is not None:
                flows = _person_flows(rng, pedestrians)
                ov[PERSON_FLOWS] = flows
                shown["pedestrian_flows"] = len(flows)
            if "agents.count" not in shown:
                shown["agents.count"] = _get(raw, "agents.count", 15)
            if "scenario.step_s" not in shown:
                shown["scenario.step_s"] = _get(raw, "scenario.step_s", 0.05)
            ident = json.dumps(
                {"group": name, "base": Path(base).name, "overrides": ov}, sort_keys=True
            )
            run_id = f"{name}-{hashlib.sha1(ident.encode()).hexdigest()[:12]}"
            if layout_error is not None:
                ov["layout_error"] = layout_error
            out.append(RunSpec(run_id, index, name, base, ov, shown))
    # every run is checked as its scenario file would be, before any run starts: each value
    # against its field's rule (naming the sweep's own field), then the whole scenario
    for run in out:
        try:
            for key in axes:
                section, _, name = key.partition(".")
                if name in FIELDS.get(section, {}):
                    check_field(path, key, run.overrides[key], where=f"{where}.params.{key}")
        except ScenarioError as e:
            raise SweepError(str(e)) from None
        if "layout_error" in run.overrides:
            continue
        raw = copy.deepcopy(base_sc.raw)
        for key, v in run.overrides.items():
            if key != PERSON_FLOWS:
                _set(raw, key, v)
        try:
            build(raw, base)
        except ScenarioError as e:
            raise SweepError(f"{path}: {where} (run {run.run_id}): {e}") from None
    return out


_SECTIONS_OK = ("scenario", "agents", "formation", "controller", "sumo")


def _layout_table(path, where, t, keys):
    """A layout table: only ``keys``, and an ``area_m`` to draw in."""
    t = _table(path, where, t, keys)
    if "area_m" not in t:
        raise SweepError(f"{path}: {where}.area_m: missing")
    return t


def _agents_layout(path, where, t):
    if t is None:
        return None
    t = _layout_table(path, where, t, _AGENTS_LAYOUT_KEYS)
    return {
        "area_m": _area(path, f"{where}.area_m", t["area_m"]),
        "min_gap_m": float(_number(path, f"{where}.min_gap_m", t.get("min_gap_m", 0.5))),
        "heading_rad": _interval(
            path, f"{where}.heading_rad", t.get("heading_rad", [-math.pi, math.pi])
        ),
        "max_tries": int(_number(path, f"{where}.max_tries", t.get("max_tries", 2000), True)),
    }


def _obstacle_layout(path, where, t):
    if t is None:
        return None
    t = _layout_table(path, where, t, _OBSTACLE_LAYOUT_KEYS)
    share = _number(path, f"{where}.circle_share", t.get("circle_share", 0.5))
    if not 0 <= share <= 1:
        raise SweepError(f"{path}: {where}.circle_share: expected a number from 0 to 1")
    return {
        "count": _interval(path, f"{where}.count", t.get("count", [0, 5]), integer=True),
        "area_m": _area(path, f"{where}.area_m", t["area_m"]),
        "rect_length_m": _interval(
            path, f"{where}.rect_length_m", t.get("rect_length_m", [1.0, 8.0]), positive=True
        ),
        "rect_width_m": _interval(
            path, f"{where}.rect_width_m", t.get("rect_width_m", [1.0, 8.0]), positive=True
        ),
        "circle_radius_m": _interval(
            path, f"{where}.circle_radius_m", t.get("circle_radius_m", [0.5, 4.0]), positive=True
        ),
        "circle_share": float(share),
        "min_gap_m": float(_number(path, f"{where}.min_gap_m", t.get("min_gap_m", 2.0))),
        "max_tries": int(_number(path, f"{where}.max_tries", t.get("max_tries", 2000), True)),
    }


def _pedestrians(path, where, t):
    if t is None:
        return None
    t = _table(path, where, t, _PEDESTRIAN_KEYS)
    walks = t.get("walks")
    ok = isinstance(walks, list) and walks
    ok = ok and all(
        isinstance(w, list)
        and len(w) == 4
        and all(isinstance(e, str) for e in w[:2])
        and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in w[2:])
        for w in walks
    )
    if not ok:
        raise SweepError(
            f"{path}: {where}.walks: expected [[from_edge, to_edge, depart_pos_m, "
            f"arrival_pos_m], ...]"
        )
    return {
        "flows": _interval(path, f"{where}.flows", t.get("flows", [0, 3]), integer=True),
        "period_s": _interval(
            path, f"{where}.period_s", t.get("period_s", [3.0, 15.0]), positive=True
        ),
        "begin_s": _interval(path, f"{where}.begin_s", t.get("begin_s", [0.0, 5.0])),
        "end_s": float(_number(path, f"{where}.end_s", t.get("end_s", 60.0))),
        "walks": [list(w) for w in walks],
    }


def _person_flows(rng, p) -> list[dict]:
    n = int(rng.integers(p["flows"][0], p["flows"][1] + 1))
    flows = []
    for k in range(n):
        frm, to, dpos, apos = p["walks"][int(rng.integers(len(p["walks"])))]
        begin = round(float(rng.uniform(*p["begin_s"])), 3)
        flows.append(
            {
                "id": f"sweep_flow_{k}",
                "from": frm,
                "to": to,
                "depart_pos_m": float(dpos),
                "arrival_pos_m": float(apos),
                "begin_s": begin,
                "end_s": max(p["end_s"], begin + 1.0),
                "period_s": round(float(rng.uniform(*p["period_s"])), 3),
            }
        )
    return flows


def person_flows_xml(flows: list[dict]) -> str:
    """A SUMO route file with one ``<personFlow>`` per flow."""
    lines = ['<?xml version="1.0" encoding="UTF-8"?>', "<routes>"]
    for f in sorted(flows, key=lambda f: f["begin_s"]):
        lines.append(
            f'    <personFlow id="{f["id"]}" begin="{f["begin_s"]!r}" end="{f["end_s"]!r}" '
            f'period="{f["period_s"]!r}" departPos="{f["depart_pos_m"]!r}">'
        )
        lines.append(
            f'        <walk from="{f["from"]}" to="{f["to"]}" arrivalPos="{f["arrival_pos_m"]!r}"/>'
        )
        lines.append("    </personFlow>")
    lines.append("</routes>")
    return "\n".join(lines) + "\n"


def build_run(run: RunSpec, run_dir) -> Scenario:
    """The scenario of one run (person flows are written into ``run_dir`` first)."""
    if "layout_error" in run.overrides:
        raise LayoutError(run.overrides["layout_error"])
    raw = copy.deepcopy(load(run.base).raw)
    for key, v in run.overrides.items():
        if key == PERSON_FLOWS:
            f = Path(run_dir).resolve() / "person_flows.rou.xml"  # the base's folder is not ours
            f.parent.mkdir(parents=True, exist_ok=True)
            f.write_text(person_flows_xml(v))
            _set(raw, "sumo.route_files", list(_get(raw, "sumo.route_files", [])) + [str(f)])
        else:
            _set(raw, key, v)
    # the base's own sumo paths are relative to the base file: build against its path
    return build(raw, run.base)
