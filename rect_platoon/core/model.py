"""The controller's inputs: parameters, agents and obstacles, validated on construction."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from .geometry import half_diagonal, point_rect


def _positive(name: str, value: float, strict: bool = True, finite: bool = True) -> None:
    """``value`` (a number or an array) must be positive (or >= 0), and finite unless not
    ``finite`` (inf then means no limit); nan never passes."""
    v = np.asarray(value, dtype=float)
    bad = not np.all(v > 0) if strict else not np.all(v >= 0)
    if bad or (finite and not np.all(np.isfinite(v))):
        kind = ("positive" if strict else "non-negative") + (" finite" if finite else "")
        raise ValueError(f"{name}: expected a {kind} number, got {value}")


@dataclass(frozen=True)
class ControlParams:
    """Every gain and threshold of FORMULAS.md, with the paper's Section V values as defaults.

    Gains: ``c1`` (C1 = c1 I), ``k1`` (K1 = k1 I), ``c2``, ``k2`` [27], [49].
    Collision potential beta [29]: ``k_agent``, ``a_agent``, ``b_agent`` (b in m^2: beta
    vanishes beyond a gap of sqrt(b)). Obstacle potential theta [32]: ``k_obstacle``,
    ``a_obstacle``, ``b_obstacle``. ``smooth_order`` is p of the smooth step h.
    Algorithm 1: safety distances ``mu_m`` (agents) and ``mu_obstacle_m``, ``eps_m`` (escape
    point reached), ``eta_m`` (margin of alpha_i [66] and r_e [71]).
    ``yield_rule``: "strict" (a lower-priority agent yields whenever a higher one goes round
    it) or "paper" (not while it is engaged with two or more agents, line 35).
    ``agent_engagement``: "stuck" (agents engage each other only once a tracking agent has
    stalled for ``stall_time_s``) or "distance" (the paper: whenever the gap is below mu_m and
    the other stands in the way). ``lookahead_s``: how far ahead along the formation's motion
    the goal of the escape frame and corridor lies (capped at alpha_i).
    Integrator: a sub-step may use at most ``guard_fraction`` of a clearance; sub-steps are at
    most ``max_substep_s`` and at least ``min_substep_s`` long (below that the guard scales the
    motion down instead of shortening the step).
    ``kernel``: "auto" (the compiled pair geometry where numba is installed), "numba" or
    "numpy" (the reference; both give the same commands to 1e-9).
    ``push_corner_speed_mps`` bounds the collision and obstacle potentials' heading push
    -c2 E_i: it turns agent i at most so fast that its corners move at this speed (Choice;
    near contact the barrier's slope makes the push hundreds of rad/s, which only shortens
    the sub-steps; ``inf`` restores the paper's unbounded push).
    Car-like agents: ``car_heading_weight_m`` is lambda of the law of
    :mod:`rect_platoon.core.vehicle` (how many metres of the centre's velocity error one
    rad/s of turn-rate error is worth).
    """

    c1: float = 1e4
    k1: float = 1e-4
    c2: float = 1e4
    k2: float = 1e-4
    k_agent: float = 1e-5
    a_agent: float = 0.0
    b_agent: float = 0.5
    k_obstacle: float = 1e-5
    a_obstacle: float = 0.0
    b_obstacle: float = 0.5
    smooth_order: int = 2
    mu_m: float = 0.8
    mu_obstacle_m: float = 0.8
    eps_m: float = 0.2
    eta_m: float = 0.6
    yield_rule: str = "strict"
    agent_engagement: str = "stuck"
    stall_time_s: float = 1.0
    stuck_distance_m: float = 0.5
    lookahead_s: float = 1.0
    guard_fraction: float = 0.5
    max_substep_s: float = 0.05
    min_substep_s: float = 1e-3
    kernel: str = "auto"
    car_heading_weight_m: float = 1.0
    push_corner_speed_mps: float = 10.0

    def __post_init__(self):
        for name in (
            "c1",
            "k1",
            "c2",
            "k2",
            "k_agent",
            "k_obstacle",
            "b_agent",
            "b_obstacle",
            "mu_m",
            "mu_obstacle_m",
            "eps_m",
            "eta_m",
            "max_substep_s",
            "min_substep_s",
            "stall_time_s",
            "lookahead_s",
            "stuck_distance_m",
            "car_heading_weight_m",
        ):
            _positive(name, getattr(self, name))
        _positive("push_corner_speed_mps", self.push_corner_speed_mps, finite=False)
        for name in ("a_agent", "a_obstacle"):
            _positive(name, getattr(self, name), strict=False)
        if self.a_agent >= self.b_agent:
            raise ValueError(f"a_agent: expected a_agent < b_agent [30], got {self.a_agent}")
        if self.a_obstacle >= self.b_obstacle:
            raise ValueError(
                f"a_obstacle: expected a_obstacle < b_obstacle [33], got {self.a_obstacle}"
            )
        if not isinstance(self.smooth_order, int) or self.smooth_order < 1:
            raise ValueError(f"smooth_order: expected an integer >= 1, got {self.smooth_order}")
        if self.yield_rule not in ("strict", "paper"):
            raise ValueError(f"yield_rule: expected 'strict' or 'paper', got {self.yield_rule!r}")
        if self.agent_engagement not in ("stuck", "distance"):
            raise ValueError(
                f"agent_engagement: expected 'stuck' or 'distance', got {self.agent_engagement!r}"
            )
        if self.kernel not in ("auto", "numba", "numpy"):
            raise ValueError(f"kernel: expected 'auto', 'numba' or 'numpy', got {self.kernel!r}")
        if not 0 < self.guard_fraction < 1:  # nan fails too
            raise ValueError(
                f"guard_fraction: expected a number in (0, 1), got {self.guard_fraction}"
            )
        if self.min_substep_s > self.max_substep_s:
            raise ValueError("min_substep_s: expected at most max_substep_s")


MODELS = ("holonomic", "bicycle")


def _per_agent(name: str, value, n: int) -> np.ndarray:
    return _read_only(np.broadcast_to(np.asarray(value, dtype=float), (n,)).copy())


def _read_only(arr: np.ndarray) -> np.ndarray:
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True)
class Agents:
    """The agents' fixed properties, one entry per agent; agent 0 has the highest priority.

    ``comm_range_m`` is R_i (neighbours whose centres are within it are seen),
    ``sensing_range_m`` is nu_i (obstacles whose nearest point is within it of the agent's
    centre are seen). Speed and turn-rate limits default to none.

    ``model``: "holonomic" (the paper's qdot = u [18]) or "bicycle" (a car: see
    :mod:`rect_platoon.core.vehicle`), one for all or one per agent. The bicycle's
    ``wheelbase_m`` (default 0.6 of the length; NaN means the default), ``max_steer_rad``
    (default 35 degrees), ``max_accel_mps2`` and ``max_decel_mps2`` (default none) and
    ``reverse`` (may it drive backwards; default yes) are unused by holonomic agents.
    ``keep_lane`` (car-like agents on a road; default no): the collision and obstacle potentials
    only slow the car (their push back along its heading; never sideways, never on into what is
    ahead), and Algorithm 1's escapes are not driven: the car waits behind what is in its way,
    on its formation reference (Choice: a car swerving round a pedestrian into the oncoming
    lane, where SUMO's traffic does not see it, was hit there; measured on SUMO's grid6).
    """

    length_m: np.ndarray
    width_m: np.ndarray
    comm_range_m: np.ndarray = field(default=10.0)
    sensing_range_m: np.ndarray = field(default=10.0)
    max_speed_mps: np.ndarray = field(default=np.inf)
    max_turn_rate_radps: np.ndarray = field(default=np.inf)
    model: tuple[str, ...] | str = "holonomic"
    wheelbase_m: np.ndarray = field(default=np.nan)
    max_steer_rad: np.ndarray = field(default=np.radians(35.0))
    max_accel_mps2: np.ndarray = field(default=np.inf)
    max_decel_mps2: np.ndarray = field(default=np.inf)
    reverse: np.ndarray = field(default=True)
    gear_change_s: np.ndarray = field(default=0.5)
    keep_lane: np.ndarray = field(default=False)

    def __post_init__(self):
        n = np.asarray(self.length_m).size
        for name in (
            "length_m",
            "width_m",
            "comm_range_m",
            "sensing_range_m",
            "max_speed_mps",
            "max_turn_rate_radps",
            "max_steer_rad",
            "max_accel_mps2",
            "max_decel_mps2",
        ):
            object.__setattr__(self, name, _per_agent(name, getattr(self, name), n))
            # a speed, turn-rate, accel or decel limit of inf is no limit (the default)
            _positive(name, getattr(self, name), finite=not name.startswith("max_"))
        gear = _per_agent("gear_change_s", self.gear_change_s, n)
        object.__setattr__(self, "gear_change_s", gear)
        _positive("gear_change_s", gear, strict=False)
        if np.any(self.max_steer_rad >= np.pi / 2):
            raise ValueError(f"max_steer_rad: expected angles below pi/2, got {self.max_steer_rad}")
        wheelbase = _per_agent("wheelbase_m", self.wheelbase_m, n).copy()
        wheelbase[np.isnan(wheelbase)] = 0.6 * self.length_m[np.isnan(wheelbase)]
        if not np.all(np.isfinite(wheelbase) & (wheelbase > 0)):
            raise ValueError(f"wheelbase_m: expected positive lengths, got {wheelbase}")
        wheelbase.setflags(write=False)
        object.__setattr__(self, "wheelbase_m", wheelbase)
        model = (self.model,) * n if isinstance(self.model, str) else tuple(self.model)
        if len(model) != n or any(m not in MODELS for m in model):
            raise ValueError(
                f"model: expected {' or '.join(map(repr, MODELS))} (one, or one per agent), "
                f"got {self.model!r}"
            )
        object.__setattr__(self, "model", model)
        for name in ("reverse", "keep_lane"):
            flag = np.broadcast_to(np.asarray(getattr(self, name), dtype=bool), (n,)).copy()
            flag.setflags(write=False)
            object.__setattr__(self, name, flag)

    # derived arrays, computed once (the fields are read-only arrays; the controller asks
    # for these in every sub-step)
    @cached_property
    def car(self) -> np.ndarray:
        """(n,) bool: which agents are car-like (the bicycle model)."""
        return _read_only(np.array([m == "bicycle" for m in self.model], dtype=bool))

    @cached_property
    def max_curvature_1pm(self) -> np.ndarray:
        """tan(max_steer) / L: the tightest turn a car-like agent can drive."""
        return _read_only(np.tan(self.max_steer_rad) / self.wheelbase_m)

    @property
    def n(self) -> int:
        return self.length_m.size

    @cached_property
    def half_diagonal_m(self) -> np.ndarray:
        return _read_only(half_diagonal(self.length_m, self.width_m))

    @cached_property
    def inscribed_m(self) -> np.ndarray:
        """The radius of the largest circle inside each rectangle: half its shorter side."""
        return _read_only(np.minimum(self.length_m, self.width_m) / 2)

    def check_ranges(self, params: ControlParams) -> None:
        """R_i and nu_i must reach past the safety distances, else a collision goes unseen."""
        r = self.half_diagonal_m
        need_r = r + r.max() + params.mu_m
        need_nu = r + params.mu_obstacle_m
        if np.any(self.comm_range_m <= need_r):
            i = int(np.argmax(self.comm_range_m <= need_r))
            raise ValueError(
                f"comm_range_m: agent {i} needs more than {need_r[i]:.3f} m "
                f"(two half-diagonals plus mu_m), got {self.comm_range_m[i]}"
            )
        if np.any(self.sensing_range_m <= need_nu):
            i = int(np.argmax(self.sensing_range_m <= need_nu))
            raise ValueError(
                f"sensing_range_m: agent {i} needs more than {need_nu[i]:.3f} m "
                f"(half-diagonal plus mu_obstacle_m), got {self.sensing_range_m[i]}"
            )


@dataclass(frozen=True)
class Obstacles:
    """Rectangular and circular obstacles at one instant.

    ``rects``: (M, 5) rows of x_m, y_m, heading_rad, length_m, width_m.
    ``circles``: (K, 3) rows of x_m, y_m, radius_m.
    ``rect_ids``/``circle_ids`` name them; ``*_sources`` say where each came from
    (scenario, parked, vehicle, pedestrian, polygon).
    ``rect_velocity``/``circle_velocity``: (M, 2) / (K, 2) vx_mps, vy_mps (default still).
    Within a step an obstacle is taken to keep its velocity; the guard bounds the sub-step so
    that it cannot close more than its share of any gap.
    """

    rects: np.ndarray = field(default_factory=lambda: np.zeros((0, 5)))
    circles: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    rect_ids: tuple[str, ...] = ()
    circle_ids: tuple[str, ...] = ()
    rect_sources: tuple[str, ...] = ()
    circle_sources: tuple[str, ...] = ()
    rect_velocity: np.ndarray | None = None
    circle_velocity: np.ndarray | None = None

    def __post_init__(self):
        rects = np.asarray(self.rects, dtype=float).reshape(-1, 5)
        circles = np.asarray(self.circles, dtype=float).reshape(-1, 3)
        object.__setattr__(self, "rects", rects)
        object.__setattr__(self, "circles", circles)
        for name, arr in (("rect_velocity", rects), ("circle_velocity", circles)):
            v = getattr(self, name)
            v = np.zeros((len(arr), 2)) if v is None else np.asarray(v, dtype=float)
            if v.shape != (len(arr), 2) or not np.all(np.isfinite(v)):
                raise ValueError(f"{name}: expected {len(arr)} finite rows of (vx_mps, vy_mps)")
            object.__setattr__(self, name, v)
        if not self.rect_ids:
            object.__setattr__(self, "rect_ids", tuple(f"rect{k}" for k in range(len(rects))))
        if not self.circle_ids:
            object.__setattr__(self, "circle_ids", tuple(f"circle{k}" for k in range(len(circles))))
        if not self.rect_sources:
            object.__setattr__(self, "rect_sources", ("scenario",) * len(rects))
        if not self.circle_sources:
            object.__setattr__(self, "circle_sources", ("scenario",) * len(circles))
        for kind in ("rect", "circle"):
            keys = getattr(self, f"{kind}_keys")
            if len(getattr(self, f"{kind}_ids")) != len(rects if kind == "rect" else circles):
                raise ValueError(f"{kind}_ids: expected one id per {kind}")
            if len(set(keys)) != len(keys):
                dup = next(k for k in keys if keys.count(k) > 1)
                raise ValueError(f"{kind}_ids: {dup[1]!r} ({dup[0]}) appears twice")
        for name, arr in (("rects", rects), ("circles", circles)):
            if not np.all(np.isfinite(arr)):
                row = arr[~np.isfinite(arr).all(axis=1)][0]
                raise ValueError(f"{name}: expected finite numbers, got the row {row}")
        if len(rects) and np.any(rects[:, 3:5] <= 0):
            raise ValueError("rects: expected positive length_m and width_m")
        if len(circles) and np.any(circles[:, 2] <= 0):
            raise ValueError("circles: expected positive radius_m")

    @property
    def rect_keys(self) -> tuple[tuple[str, str], ...]:
        """(source, id) of each rectangle: what names an obstacle from step to step."""
        return tuple(zip(self.rect_sources, self.rect_ids))

    @property
    def circle_keys(self) -> tuple[tuple[str, str], ...]:
        return tuple(zip(self.circle_sources, self.circle_ids))

    @property
    def speeds_mps(self) -> np.ndarray:
        """Speeds of the rectangles, then of the circles."""
        return np.hypot(*np.vstack([self.rect_velocity, self.circle_velocity]).T)

    def as_rects(self, rects=slice(None), circles=slice(None)) -> np.ndarray:
        """(m, 5) the rectangles ``rects`` (a mask or index; all by default), then the circles
        ``circles`` as their bounding squares (x, y, 0, 2 r, 2 r)."""
        c = self.circles[circles]
        squares = np.column_stack([c[:, :2], np.zeros(len(c)), 2 * c[:, 2], 2 * c[:, 2]])
        return np.vstack([self.rects[rects], squares])

    def within(self, x: float, y: float, range_m: float) -> tuple[np.ndarray, np.ndarray]:
        """Which rectangles and which circles come within ``range_m`` of the point (x, y)
        (their nearest point): two boolean masks."""
        rects = point_rect(x, y, *self.rects.T).dist <= range_m
        circles = np.hypot(self.circles[:, 0] - x, self.circles[:, 1] - y) - self.circles[:, 2]
        return rects, circles <= range_m

    def advanced(self, dt_s: float) -> "Obstacles":
        """The same obstacles dt_s later, each moved at its velocity (itself at dt_s = 0 or
        when nothing moves)."""
        if dt_s == 0 or not self.speeds_mps.any():
            return self
        rects, circles = self.rects.copy(), self.circles.copy()
        rects[:, :2] += dt_s * self.rect_velocity
        circles[:, :2] += dt_s * self.circle_velocity
        return dataclasses.replace(self, rects=rects, circles=circles)
