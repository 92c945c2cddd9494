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
``[sumo]`` makes it a SUMO co-simulation (see :data:`SUMO_FIELDS`); file paths in it are
relative to the scenario file, or start with ``${SUMO_HOME}`` (SUMO's own folder: the
eclipse-sumo wheel's, else the SUMO_HOME environment variable). ``sumo.config_file``, a
.sumocfg, gives SUMO its net, routes, additionals and options; net_file, route_files,
additional_files and sumo_args given too override the config's (as SUMO's command line
overrides a configuration file). With it, ``agents.initial`` may be "sumo": the vehicles start
where SUMO inserts them.
``scenario.extends``: the path of a scenario this one builds on; its tables are merged key by
key (this file wins; an ``[[obstacles]]`` list here replaces the base's).

Every value goes through one rule table, :data:`FIELDS` (type, finiteness, range; see
:func:`check_field`), before anything runs: the file's, the command line's overrides
(:meth:`Scenario.with_overrides`) and every run of a sweep. Then the values that only make sense
together: the number of steps and sub-steps (at most :data:`MAX_STEPS`), a SUMO step in whole
milliseconds, the memory the swarm needs (:func:`memory_estimate_bytes`), unique obstacle ids,
SUMO options that would make SUMO wait for a client, agents that overlap at the start.
An error reads ``<file>: <section.field>: got <value>, expected <what>``.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .core.formations import KINDS, TRANSLATING, Formation
from .core.model import Agents, ControlParams, Obstacles
from .metrics import obstacle_gaps, pair_gaps
from .paths import is_plain_name, name_error


class ScenarioError(ValueError):
    """A scenario file that cannot be used; the message names the file and the field."""


# ----- what every field may hold --------------------------------------------------------------
# One table says, for every field of every section, its type and its range; every number a
# scenario file, a sweep or the command line gives goes through it before anything runs.
MAX_STEPS = 10_000_000  # outer steps of a run, and its nominal sub-steps (about hours of CPU)
MAX_COORD_M = 1e7  # |x|, |y| of any position (a k-d tree over 1e308 overflows)
MAX_ANGLE_RAD = 1e3  # |heading| (a few hundred turns; beyond, sin and cos lose all precision)
MAX_AGENTS = 100_000
MEMORY_LIMIT_BYTES = 4 * 2**30  # what a run may need by the estimate of memory_estimate_bytes
SUMO_MIN_STEP_S = 0.001  # SUMO counts time in milliseconds: its step is a multiple of this
SUMO_MAX_STEP_S = 10.0  # one SUMO step moves every vehicle once; its default is 1 s


@dataclass(frozen=True)
class Rule:
    """What one field may hold.

    ``kind``: "number" (finite, int or float), "integer", "text", "flag" (true or false),
    "texts" (a list of strings) or "rows" (a list of [x_m, y_m, heading_rad]). Numbers lie in
    [lo, hi] (``open_lo``/``open_hi`` exclude the ends); ``per_agent``: a list of one such number
    per agent is taken too; ``choices``: the strings a text may be; ``nonempty``: a list needs
    at least one item.
    """

    kind: str
    lo: float = -math.inf
    hi: float = math.inf
    open_lo: bool = False
    open_hi: bool = False
    unit: str = ""
    choices: tuple = ()
    per_agent: bool = False
    nonempty: bool = False

    def expected(self) -> str:
        """The rule in words, for the error message."""
        if self.kind in ("number", "integer"):
            text = _number_words(self)
            return f"{text} or a list of one per agent" if self.per_agent else text
        if self.kind == "text":
            if self.choices:
                return "one of " + ", ".join(repr(c) for c in self.choices)
            return "a string"
        if self.kind == "flag":
            return "true or false"
        if self.kind == "texts":
            return "a non-empty list of strings" if self.nonempty else "a list of strings"
        return (
            f"rows of [x_m, y_m, heading_rad], finite, |x_m|, |y_m| <= {MAX_COORD_M:g}, "
            f"|heading_rad| <= {MAX_ANGLE_RAD:g}"
        )

    def parse(self, value):
        """``value`` as the scenario holds it (numbers as float); ValueError if it breaks
        the rule."""
        if self.kind in ("number", "integer"):
            if self.per_agent and isinstance(value, list):
                if not value:
                    raise ValueError
                return [self._number(v) for v in value]
            return self._number(value)
        if self.kind == "text":
            if not isinstance(value, str) or (self.choices and value not in self.choices):
                raise ValueError
            return value
        if self.kind == "flag":
            if not isinstance(value, bool):
                raise ValueError
            return value
        if self.kind == "texts":
            ok = isinstance(value, list) and all(isinstance(v, str) for v in value)
            if not ok or (self.nonempty and not value):
                raise ValueError
            return list(value)
        return _rows(value)

    def _number(self, v):
        if isinstance(v, bool) or not isinstance(
            v, int if self.kind == "integer" else (int, float)
        ):
            raise ValueError
        if not math.isfinite(v):
            raise ValueError
        low_ok = v > self.lo if self.open_lo else v >= self.lo
        high_ok = v < self.hi if self.open_hi else v <= self.hi
        if not (low_ok and high_ok):
            raise ValueError
        return v if self.kind == "integer" else float(v)


def _number_words(rule: Rule) -> str:
    what = "an integer" if rule.kind == "integer" else "a finite number"
    unit = f" {rule.unit}" if rule.unit else ""
    lo, hi = (str(v) if isinstance(v, int) else f"{v:g}" for v in (rule.lo, rule.hi))
    if rule.lo == -rule.hi and not (rule.open_lo or rule.open_hi):
        return f"{what} with |value| <= {hi}{unit}"
    left = "(" if rule.open_lo else "["
    right = ")" if rule.open_hi else "]"
    return f"{what} in {left}{lo}, {hi}{right}{unit}"


def _rows(value) -> list:
    if not isinstance(value, list):
        raise ValueError
    out = []
    for row in value:
        if not isinstance(row, list) or len(row) != 3:
            raise ValueError
        x, y, h = (_COORD.parse(row[0]), _COORD.parse(row[1]), _ANGLE.parse(row[2]))
        out.append([x, y, h])
    return out


def _num(lo, hi, unit="", **kw) -> Rule:
    return Rule("number", lo, hi, unit=unit, **kw)


def _positive(hi, unit="", **kw) -> Rule:
    return Rule("number", 0.0, hi, open_lo=True, unit=unit, **kw)


_TEXT = Rule("text")
_FLAG = Rule("flag")
_TEXTS = Rule("texts")
_COORD = _num(-MAX_COORD_M, MAX_COORD_M, "m")
_ANGLE = _num(-MAX_ANGLE_RAD, MAX_ANGLE_RAD, "rad")
_SPEED = _num(-1e3, 1e3, "m/s")
# gains and distances far below the paper's switch the repulsion off in effect (measured:
# k_agent or b_agent = 1e-300 let two agents touch); 1e-12 and 1 mm still keep them apart
_GAIN = _num(1e-12, 1e12)
_DISTANCE = _num(1e-3, 1e3, "m")

SCENARIO_FIELDS = {
    "name": _TEXT,
    "duration_s": _positive(1e7, "s"),
    "step_s": _num(1e-4, 3600.0, "s"),
    "seed": Rule("integer", 0, 2**31 - 1),  # SUMO's --seed is a C int
    "record_every": Rule("integer", 1, MAX_STEPS),
    "extends": _TEXT,
}
AGENT_FIELDS = {
    "count": Rule("integer", 1, MAX_AGENTS),
    "length_m": _num(0.01, 1e3, "m", per_agent=True),
    "width_m": _num(0.01, 1e3, "m", per_agent=True),
    "comm_range_m": _positive(1e6, "m", per_agent=True),
    "sensing_range_m": _positive(1e6, "m", per_agent=True),
    "max_speed_mps": _positive(1e4, "m/s", per_agent=True),
    "max_turn_rate_radps": _positive(1e4, "rad/s", per_agent=True),
    "model": Rule("text", choices=("holonomic", "bicycle")),
    "wheelbase_m": _num(0.01, 1e3, "m", per_agent=True),
    "max_steer_rad": _positive(1.5, "rad", per_agent=True),  # below pi/2
    "max_accel_mps2": _positive(1e3, "m/s^2", per_agent=True),
    "max_decel_mps2": _positive(1e3, "m/s^2", per_agent=True),
    "gear_change_s": _num(0.0, 60.0, "s", per_agent=True),
    "reverse": _FLAG,
    "initial": Rule("text", choices=("paper", "circle", "explicit", "sumo")),
    "initial_radius_m": _positive(1e6, "m"),
    "poses": Rule("rows"),
}
FORMATION_FIELDS = {
    "kind": Rule("text", choices=(*KINDS, "antipodal")),
    "speed_mps": _SPEED,
    "heading_rad": _ANGLE,
    "origin_x_m": _COORD,
    "origin_y_m": _COORD,
    "spacing_m": _positive(1e4, "m"),
    "first_offset_m": _COORD,
    "inner_count": Rule("integer", 0, MAX_AGENTS),
    "inner_radius_m": _positive(1e6, "m"),
    "outer_radius_m": _positive(1e6, "m"),
    "radius_m": _positive(1e6, "m"),
    "radius_step_m": _num(0.0, 1e4, "m"),
    "omega_radps": _num(-100.0, 100.0, "rad/s"),
    "v_angle_rad": _num(0.0, math.pi, "rad"),
    "points": Rule("rows"),
}
CONTROLLER_FIELDS = {
    "c1": _GAIN,
    "k1": _GAIN,
    "c2": _GAIN,
    "k2": _GAIN,
    "k_agent": _GAIN,
    "a_agent": _num(0.0, 1e4, "m^2"),
    "b_agent": _num(1e-6, 1e4, "m^2"),
    "k_obstacle": _GAIN,
    "a_obstacle": _num(0.0, 1e4, "m^2"),
    "b_obstacle": _num(1e-6, 1e4, "m^2"),
    "smooth_order": Rule("integer", 1, 10),
    "mu_m": _DISTANCE,
    "mu_obstacle_m": _DISTANCE,
    "eps_m": _DISTANCE,
    "eta_m": _DISTANCE,
    "yield_rule": Rule("text", choices=("strict", "paper")),
    "agent_engagement": Rule("text", choices=("stuck", "distance")),
    "stall_time_s": _num(1e-3, 1e6, "s"),
    "stuck_distance_m": _DISTANCE,
    "lookahead_s": _num(1e-3, 1e4, "s"),
    "guard_fraction": _positive(1.0, open_hi=True),
    "max_substep_s": _num(1e-6, 3600.0, "s"),
    "min_substep_s": _num(1e-6, 3600.0, "s"),
    "kernel": Rule("text", choices=("auto", "numba", "numpy")),
    "car_heading_weight_m": _num(1e-3, 1e3, "m"),
    "push_corner_speed_mps": _num(1e-3, 1e4, "m/s"),
}
OBSTACLE_FIELDS = {
    "kind": Rule("text", choices=("rect", "circle")),
    "id": _TEXT,
    "x_m": _COORD,
    "y_m": _COORD,
    "heading_rad": _ANGLE,
    "length_m": _positive(1e5, "m"),
    "width_m": _positive(1e5, "m"),
    "radius_m": _positive(1e5, "m"),
    "vx_mps": _SPEED,
    "vy_mps": _SPEED,
}
SUMO_FIELDS = {
    "config_file": _TEXT,  # the user's .sumocfg: inputs and options (the keys below override)
    "net_file": _TEXT,  # the network (required unless config_file names one)
    "route_files": _TEXTS,  # SUMO route files (traffic, persons, parked cars, the vType)
    "additional_files": _TEXTS,  # SUMO additional files (parking areas, polygons)
    "sumo_args": _TEXTS,  # more SUMO command-line options, as a list of strings
    "api": Rule("text", choices=("libsumo", "traci", "traci-gui")),  # traci-gui: sumo-gui
    "vtype": _TEXT,  # the agents' vType: one in the route files, or made from agents.length_m
    "route": _TEXT,  # a route ID in the route files for the agents to depart on ...
    "route_edges": Rule("texts", nonempty=True),  # ... or the edges of that route
    "vehicle_prefix": _TEXT,  # agent IDs: prefix + index (default "agent")
    "vehicles": Rule("texts", nonempty=True),  # instead: these vehicles of the route files
    "depart_lane": Rule("integer", 0, 1000),  # lane index the agents depart on
    "depart_pos_m": _num(0.0, MAX_COORD_M, "m"),  # departPos of agent 0; the others behind it
    "depart_spacing_m": _positive(1e4, "m"),  # distance between consecutive departPos
    "follow_route": _FLAG,  # the formation moves along the route (a road-following reference)
    "path_lane_index": Rule("integer", 0, 1000),  # the lane the road-following path runs along
    "polygon_obstacles": _FLAG,  # SUMO's polygons are obstacles (default true)
    "fcd_output": _FLAG,  # write SUMO's FCD output (fcd.xml) into the run folder
    "timeout_s": _positive(1e5, "s"),  # a SUMO that does not answer in this long fails the run
}
FIELDS = {
    "scenario": SCENARIO_FIELDS,
    "agents": AGENT_FIELDS,
    "formation": FORMATION_FIELDS,
    "controller": CONTROLLER_FIELDS,
    "obstacles": OBSTACLE_FIELDS,
    "sumo": SUMO_FIELDS,
}
_OBSTACLE_KEYS = {
    "rect": ("kind", "id", "x_m", "y_m", "heading_rad", "length_m", "width_m", "vx_mps", "vy_mps"),
    "circle": ("kind", "id", "x_m", "y_m", "radius_m", "vx_mps", "vy_mps"),
}
_OPTIONAL_OBSTACLE_KEYS = ("kind", "id", "heading_rad", "vx_mps", "vy_mps")
_SECTIONS = tuple(FIELDS)
# SUMO options a scenario may not pass in sumo_args: they make SUMO wait for a TraCI client
# (a hang), print and quit instead of simulating, or contradict what the scenario sets
_FORBIDDEN_SUMO_ARGS = {
    "--remote-port": "SUMO would wait for a TraCI client",
    "--num-clients": "SUMO would wait for more TraCI clients",
    "-c": "set sumo.config_file",
    "--configuration-file": "set sumo.config_file",
    "--step-length": "set scenario.step_s",
    "--seed": "set scenario.seed",
    "-?": "SUMO would print its help and not simulate",
    "--help": "SUMO would print its help and not simulate",
    "-V": "SUMO would print its version and not simulate",
    "--version": "SUMO would print its version and not simulate",
    "-C": "SUMO would save its configuration and not simulate",
    "--save-configuration": "SUMO would save its configuration and not simulate",
    "--save-template": "SUMO would save a template and not simulate",
    "--save-schema": "SUMO would save a schema and not simulate",
}


def show(value, limit: int = 60) -> str:
    """A value as an error message shows it: repr, shortened."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def check_field(path, field: str, value, where: str | None = None):
    """The value of ``field`` ("section.key") checked against its rule, as the scenario holds
    it. A value that breaks the rule is a :class:`ScenarioError`
    ``path: where: got value, expected what`` (``where`` defaults to the field)."""
    section, _, key = field.partition(".")
    rule = FIELDS[section][key]
    try:
        return rule.parse(value)
    except ValueError:
        raise ScenarioError(
            f"{path}: {where or field}: got {show(value)}, expected {rule.expected()}"
        ) from None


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
        """The same scenario with command-line overrides (the random start redrawn for a seed);
        each is checked like the file's own value, the error naming its flag."""
        raw = {k: dict(v) if isinstance(v, dict) else v for k, v in self.raw.items()}
        sc = raw.setdefault("scenario", {})
        for flag, key, value in (
            ("--seed", "seed", seed),
            ("--duration", "duration_s", duration_s),
            ("--step", "step_s", step_s),
        ):
            if value is not None:
                where = f"{flag} (scenario.{key})"
                sc[key] = check_field(self.path, f"scenario.{key}", value, where=where)
        return build(raw, self.path)


def load(path, _seen=None) -> Scenario:
    """Read and validate a scenario file."""
    path = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError(f"{path}: no such scenario file") from None
    except OSError as e:
        raise ScenarioError(f"{path}: cannot read: {e.strerror}") from None
    except UnicodeDecodeError as e:
        raise ScenarioError(f"{path}: {not_utf8(e)}") from None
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


def not_utf8(e: UnicodeDecodeError) -> str:
    """What is wrong with a file that is not UTF-8 text, in words."""
    return f"not UTF-8 text (byte 0x{e.object[e.start]:02x} at offset {e.start}); TOML is UTF-8"


def _absolute_sumo_paths(raw: dict, path) -> None:
    table = raw.get("sumo")
    if not isinstance(table, dict):
        return
    here = Path(path).parent

    def absolute(f):
        return str((here / f).resolve()) if isinstance(f, str) and not _in_sumo_home(f) else f

    for key in ("config_file", "net_file", "route_files", "additional_files"):
        v = table.get(key)
        table[key] = [absolute(f) for f in v] if isinstance(v, list) else absolute(v)
        if v is None:
            del table[key]


def _merge(base: dict, top: dict) -> dict:
    out = {k: dict(v) if isinstance(v, dict) else v for k, v in base.items()}
    for k, v in top.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k].update(v)
        else:
            out[k] = v
    return out


def _check(path, section, table, rules, where=None):
    """Every key of a table checked against its rule; the values as the scenario holds them."""
    where = where or section
    if not isinstance(table, dict):
        raise ScenarioError(f"{path}: [{where}]: expected a table")
    out = {}
    for key, value in table.items():
        if key not in rules:
            raise ScenarioError(
                f"{path}: {where}.{key}: unknown key (expected one of {', '.join(sorted(rules))})"
            )
        out[key] = check_field(path, f"{section}.{key}", value, where=f"{where}.{key}")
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
    sc = _check(path, "scenario", raw.get("scenario", {}), SCENARIO_FIELDS)
    if not is_plain_name(sc.get("name", Path(path).stem)):  # it names the run folder
        raise ScenarioError(name_error(f"{path}: scenario.name", sc.get("name", Path(path).stem)))
    ag = _check(path, "agents", raw.get("agents", {}), AGENT_FIELDS)
    fo = _check(path, "formation", raw.get("formation", {}), FORMATION_FIELDS)
    co = _check(path, "controller", raw.get("controller", {}), CONTROLLER_FIELDS)
    sumo = _sumo(path, raw["sumo"]) if "sumo" in raw else None

    duration = sc.get("duration_s", 30.0)
    step = sc.get("step_s", 0.05)
    record_every = sc.get("record_every", 1)
    seed = sc.get("seed", 0)
    n = ag.get("count", 15)
    length = ag.get("length_m", 3.0)
    width = ag.get("width_m", 1.0)
    for key, value in ag.items():
        if isinstance(value, list) and AGENT_FIELDS[key].per_agent and len(value) != n:
            raise ScenarioError(
                f"{path}: agents.{key}: expected {n} values (agents.count), got {len(value)}"
            )
    _check_step_counts(path, duration, step, co.get("max_substep_s", 0.05), sumo is not None)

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
    else:  # "explicit"
        poses = ag.get("poses")
        initial = np.asarray(poses if poses is not None else [], dtype=float)
        if initial.shape != (n, 3):
            raise ScenarioError(
                f"{path}: agents.poses: got {show(poses)}, expected {n} rows of "
                "[x_m, y_m, heading_rad] (agents.count)"
            )

    kind = fo.pop("kind", "line")
    if kind == "antipodal" and initial is None:
        raise ScenarioError(f"{path}: formation.kind: 'antipodal' needs known initial poses")
    if kind == "antipodal":
        fo["points"] = [(-x, -y, h) for x, y, h in initial]
        kind = "points"
    if "points" in fo:
        fo["points"] = tuple(tuple(row) for row in fo["points"])
    try:
        formation = Formation(kind=kind, n=n, **fo)
    except (TypeError, ValueError) as e:
        raise ScenarioError(f"{path}: formation.{e}") from None

    if sumo is not None and sumo["follow_route"] and kind not in TRANSLATING:
        raise ScenarioError(
            f"{path}: formation.kind: a road-following formation is a translating shape "
            f"({', '.join(TRANSLATING)}), got {kind!r}"
        )
    if sumo is not None and sumo["follow_route"] and formation.speed_mps < 0:
        raise ScenarioError(
            f"{path}: formation.speed_mps: got {show(formation.speed_mps)}, expected a "
            "speed >= 0 (a road-following formation moves forward along its route)"
        )
    obstacles = _obstacles(path, raw.get("obstacles", []))
    _check_memory(path, agents, initial)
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


def _check_step_counts(path, duration_s, step_s, max_substep_s, sumo: bool) -> None:
    """The run must take a sane number of steps and sub-steps (step_s = 1e-9 hangs)."""
    ms = step_s / SUMO_MIN_STEP_S
    if sumo and (abs(ms - round(ms)) > 1e-6 or step_s > SUMO_MAX_STEP_S):
        raise ScenarioError(
            f"{path}: scenario.step_s: got {show(step_s)}, expected a multiple of "
            f"{SUMO_MIN_STEP_S:g} s (SUMO counts time in milliseconds) up to "
            f"{SUMO_MAX_STEP_S:g} s"
        )
    steps = math.ceil(duration_s / step_s - 1e-9)
    if steps > MAX_STEPS:
        raise ScenarioError(
            f"{path}: scenario.step_s: got {show(step_s)}, expected at least "
            f"{duration_s / MAX_STEPS:g} s (scenario.duration_s / step_s = {steps:.3g} steps, "
            f"at most {MAX_STEPS:.0e})"
        )
    # every step is cut into sub-steps of at most max_substep_s (a SUMO step is never shorter
    # than step_s; the kinematic run's last one may be)
    substeps = steps * math.ceil(min(step_s, duration_s) / max_substep_s - 1e-9)
    if substeps > MAX_STEPS:
        raise ScenarioError(
            f"{path}: controller.max_substep_s: got {show(max_substep_s)}, expected a longer "
            f"sub-step: the run would take {substeps:.3g} sub-steps (at most {MAX_STEPS:.0e}; "
            "or shorten scenario.duration_s)"
        )


# bytes a run needs per agent and per pair of agents within communication range: a controller
# step measured about 1 kB a pair (peak RSS, numpy kernel, 4000 and 20000 agents on a grid,
# 4e4 to 5e5 pairs); doubled for the neighbour list's margin and the records
BYTES_PER_AGENT = 10_000
BYTES_PER_PAIR = 2_000


def memory_estimate_bytes(agents: Agents, initial) -> float:
    """About the memory a run of these agents needs: the pairs within communication range at
    the start cost most (all pairs where the start is not known, as when SUMO places them)."""
    n = agents.n
    if initial is None:
        pairs = n * (n - 1) / 2
    else:
        pairs = _pairs_bound(np.asarray(initial)[:, :2], float(agents.comm_range_m.max()))
    return BYTES_PER_AGENT * n + BYTES_PER_PAIR * pairs


def _pairs_bound(xy: np.ndarray, radius_m: float) -> float:
    """At least the number of point pairs within ``radius_m``, in O(n log n) time and O(n)
    memory: the pairs of points in the same or neighbouring cells of a ``radius_m`` grid."""
    cell = np.floor((xy - xy.min(axis=0)) / radius_m).astype(np.int64)
    key = cell[:, 0] * (2**32) + cell[:, 1]
    cells, count = np.unique(key, return_counts=True)
    near = np.zeros(len(cells))
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            other = cells + dx * (2**32) + dy
            k = np.clip(np.searchsorted(cells, other), 0, len(cells) - 1)
            near += np.where(cells[k] == other, count[k], 0)
    return float((count * near).sum() - len(xy)) / 2


def _check_memory(path, agents: Agents, initial) -> None:
    need = memory_estimate_bytes(agents, initial)
    if need > MEMORY_LIMIT_BYTES:
        raise ScenarioError(
            f"{path}: agents.count: got {agents.n}, expected fewer agents (or fewer within "
            f"agents.comm_range_m of each other at the start): the run would need about "
            f"{need / 2**30:.3g} GiB (at most {MEMORY_LIMIT_BYTES / 2**30:g} GiB)"
        )


def _sumo(path, table) -> dict:
    """Validate [sumo]; resolve its file paths against the scenario file's folder."""
    t = _check(path, "sumo", table, SUMO_FIELDS)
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
    config = None
    if "config_file" in t:
        out["config_file"], config = _sumo_config(path, t["config_file"])
    if "net_file" not in t and not (config or {}).get("net_file"):
        why = " (sumo.config_file names no net-file)" if config is not None else ""
        raise ScenarioError(f"{path}: sumo.net_file: missing{why}")
    for arg in out["sumo_args"]:
        option = arg.partition("=")[0]
        if option in _FORBIDDEN_SUMO_ARGS:
            raise ScenarioError(
                f"{path}: sumo.sumo_args: got {show(arg)}, expected no {option} "
                f"({_FORBIDDEN_SUMO_ARGS[option]})"
            )
    for key in ("net_file", "route_files", "additional_files"):
        if key not in out:
            continue  # the net from the config
        files = [out[key]] if key == "net_file" else out[key]
        resolved = []
        for f in files:
            p = _sumo_path(path, f"sumo.{key}", here, f)
            if not p.is_file():
                raise ScenarioError(f"{path}: sumo.{key}: no such file {f!r} (looked for {p})")
            resolved.append(str(p))
        out[key] = resolved[0] if key == "net_file" else resolved
    # what the config gives and the table does not: SUMO reads it from the config, and the
    # run needs the files too (the net to draw, the route files to check vehicles against)
    out["from_config"] = [k for k in (config or {}) if k not in t]
    for key in out["from_config"]:
        out[key] = config[key]
    if "vehicles" in out:
        if "route" in out and "route_edges" in out:
            raise ScenarioError(f"{path}: sumo.route: expected at most one of route, route_edges")
    elif ("route" in out) == ("route_edges" in out):
        raise ScenarioError(f"{path}: sumo.route: expected exactly one of route, route_edges")
    return out


SUMO_HOME_PREFIX = "${SUMO_HOME}"
_CONFIG_INPUTS = {  # the .sumocfg options a run needs to know, by their long and short names
    "net-file": "net_file",
    "n": "net_file",
    "route-files": "route_files",
    "r": "route_files",
    "additional-files": "additional_files",
    "a": "additional_files",
}


def _in_sumo_home(f: str) -> bool:
    return f.startswith(SUMO_HOME_PREFIX)


def sumo_home() -> str | None:
    """SUMO's folder: the eclipse-sumo wheel's (the SUMO that runs), else $SUMO_HOME."""
    import os

    try:
        import sumo  # the eclipse-sumo wheel; not libsumo or traci

        return str(sumo.SUMO_HOME)
    except ImportError:
        return os.environ.get("SUMO_HOME") or None


def _sumo_path(path, field: str, here: Path, f: str) -> Path:
    """A file path of the [sumo] table: ``${SUMO_HOME}/...`` or relative to ``here``."""
    if not _in_sumo_home(f):
        return (here / f).resolve()
    home = sumo_home()
    if home is None:
        raise ScenarioError(
            f"{path}: {field}: got {show(f)}, expected SUMO_HOME to be known (install the "
            "eclipse-sumo wheel or set the SUMO_HOME environment variable)"
        )
    return (Path(home) / f.removeprefix(SUMO_HOME_PREFIX).lstrip("/\\")).resolve()


def _sumo_config(path, value: str) -> tuple[str, dict]:
    """sumo.config_file checked (a .sumocfg that exists and is XML) and resolved, with the
    input files it names (resolved against its own folder, as SUMO does; each must exist)."""
    import xml.etree.ElementTree as ET

    field = "sumo.config_file"
    p = _sumo_path(path, field, Path(path).parent, value)
    if p.suffix != ".sumocfg":
        raise ScenarioError(
            f"{path}: {field}: got {show(value)}, expected a SUMO configuration file (.sumocfg)"
        )
    if not p.is_file():
        raise ScenarioError(f"{path}: {field}: no such file {value!r} (looked for {p})")
    try:
        root = ET.parse(p).getroot()
    except ET.ParseError as e:
        raise ScenarioError(
            f"{path}: {field}: {value}: not valid XML ({e}), expected a SUMO configuration"
        ) from None
    except OSError as e:
        raise ScenarioError(f"{path}: {field}: cannot read {p}: {e.strerror}") from None
    inputs: dict = {}
    for el in root.iter():
        key = _CONFIG_INPUTS.get(el.tag)
        if key is None or el.get("value") is None:
            continue
        files = []
        for f in (x.strip() for x in el.get("value").split(",")):
            if not f:
                continue
            q = _sumo_path(path, field, p.parent, f)
            if not q.is_file():
                raise ScenarioError(
                    f"{path}: {field}: its {el.tag} {f!r} does not exist (looked for {q})"
                )
            files.append(str(q))
        inputs[key] = files[0] if key == "net_file" and files else files
    if inputs.get("net_file") == []:
        del inputs["net_file"]
    return str(p), inputs


def _obstacles(path, rows) -> Obstacles:
    if not isinstance(rows, list):
        raise ScenarioError(f"{path}: obstacles: expected an array of tables [[obstacles]]")
    rects, circles, rect_ids, circle_ids = [], [], [], []
    velocity = {"rect": [], "circle": []}
    first_of = {}
    for k, row in enumerate(rows):
        where = f"obstacles[{k}]"
        if not isinstance(row, dict):
            raise ScenarioError(f"{path}: {where}: expected a table")
        kind = row.get("kind")
        if not isinstance(kind, str) or kind not in _OBSTACLE_KEYS:
            raise ScenarioError(
                f"{path}: {where}.kind: got {show(kind)}, expected 'rect' or 'circle'"
            )
        rules = {key: OBSTACLE_FIELDS[key] for key in _OBSTACLE_KEYS[kind]}
        o = _check(path, "obstacles", row, rules, where=where)
        for key in _OBSTACLE_KEYS[kind]:
            if key not in o and key not in _OPTIONAL_OBSTACLE_KEYS:
                raise ScenarioError(f"{path}: {where}.{key}: missing")
        oid = o.get("id", f"{kind}{k}")
        if (kind, oid) in first_of:
            raise ScenarioError(
                f"{path}: {where}.id: got {show(oid)}, expected an id no other {kind} has "
                f"(obstacles[{first_of[kind, oid]}] has it)"
            )
        first_of[kind, oid] = k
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
