"""Formation references q_if(t) and their time derivatives (Section V and more).

A formation maps time to every agent's reference pose ``(x_m, y_m, phi_rad)`` and its rate.
Two families:

* translating shapes (line abreast, the paper's lattice, column, V, figure-eight, fixed
  points): offsets in the formation's own frame (x forward, y to the left) carried along the
  travel heading at ``speed_mps``; every agent's reference heading is the travel heading;
* rotating shapes (the paper's circle and multi-circle): the references turn about a centre.

The paper's trajectory parameter obeys sdot_if = -50 (s_if - s_od) + sdot_od [72], [74] with
s_if(0) = s_od(0) = 0, whose solution is s_if = s_od for all t; we use s = s_od directly.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

TRANSLATING = ("line", "lattice", "column", "v", "figure_eight", "points")
ROTATING = ("circle", "multicircle")
KINDS = TRANSLATING + ROTATING


@dataclass(frozen=True)
class Formation:
    """A formation reference for ``n`` agents.

    Parameters (each used by the kinds named):
    kind: one of :data:`KINDS`.
    speed_mps: travel speed of a translating shape (s_od = speed t).
    heading_rad: travel heading of a translating shape.
    origin_x_m, origin_y_m: where the shape's origin is at t = 0 (the centre for circles).
    spacing_m: line (lateral), column (longitudinal), v (along each arm).
    first_offset_m: line: lateral offset of agent 1 minus one spacing; None = -1.5 n, the
        paper's -3N/2 + 2i.
    inner_count, inner_radius_m, outer_radius_m: the paper's lattice (5, 10, 20).
    radius_m: circle radius; figure_eight half width.
    radius_step_m: multicircle: radius of agent i is radius_m + radius_step_m (i - 1).
    omega_radps: angular rate of a rotating shape (s_if = omega t).
    v_angle_rad: half opening angle of the V.
    points: kind "points": one (x_m, y_m, phi_rad) per agent, in the formation frame.
    """

    kind: str
    n: int
    speed_mps: float = 0.0
    heading_rad: float = 0.0
    origin_x_m: float = 0.0
    origin_y_m: float = 0.0
    spacing_m: float = 2.0
    first_offset_m: float | None = None
    inner_count: int = 5
    inner_radius_m: float = 10.0
    outer_radius_m: float = 20.0
    radius_m: float = 20.0
    radius_step_m: float = 3.0
    omega_radps: float = 0.5
    v_angle_rad: float = np.pi / 6
    points: tuple[tuple[float, float, float], ...] = field(default=())

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"kind: expected one of {', '.join(KINDS)}, got {self.kind!r}")
        if self.n < 1:
            raise ValueError(f"n: expected at least 1 agent, got {self.n}")
        for name in ("spacing_m", "radius_m", "inner_radius_m", "outer_radius_m"):
            if getattr(self, name) <= 0:
                raise ValueError(f"{name}: expected a positive length, got {getattr(self, name)}")
        if self.kind == "points" and len(self.points) != self.n:
            raise ValueError(f"points: expected {self.n} (x, y, phi) rows, got {len(self.points)}")
        object.__setattr__(self, "_offsets", self._shape_offsets())

    def _shape_offsets(self) -> np.ndarray:
        """(n, 3) poses of a translating shape in its own frame; unused for rotating shapes."""
        n = self.n
        i = np.arange(1, n + 1, dtype=float)
        off = np.zeros((n, 3))
        if self.kind == "line":
            first = -1.5 * n if self.first_offset_m is None else self.first_offset_m
            off[:, 1] = first + self.spacing_m * i
        elif self.kind == "lattice":
            # Section V: R0 is both a radius and a count in 4 pi (i-1) / R0.
            r0 = np.where(i <= self.inner_count, self.inner_radius_m, self.outer_radius_m)
            ang = 4 * np.pi * (i - 1) / r0 + np.pi
            off[:, 0] = -r0 * np.sin(ang)
            off[:, 1] = r0 * np.cos(ang)
        elif self.kind == "column":
            off[:, 0] = -self.spacing_m * (i - 1)
        elif self.kind == "v":
            k = np.ceil((i - 1) / 2)
            side = np.where((i % 2) == 0, 1.0, -1.0)  # agent 2 on the left, 3 on the right
            off[:, 0] = -k * self.spacing_m * np.cos(self.v_angle_rad)
            off[:, 1] = side * k * self.spacing_m * np.sin(self.v_angle_rad)
        elif self.kind == "figure_eight":
            # lemniscate of Gerono; the phase offset keeps two agents off the crossing point
            th = 2 * np.pi * (i - 1) / n + np.pi / (2 * n)
            off[:, 0] = self.radius_m * np.sin(th)
            off[:, 1] = self.radius_m / 2 * np.sin(2 * th)
        elif self.kind == "points":
            off[:] = np.asarray(self.points, dtype=float)
        return off

    def reference(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """q_if(t) and qdot_if(t), each of shape (n, 3)."""
        n = self.n
        q, qd = np.empty((n, 3)), np.empty((n, 3))
        if self.kind in ROTATING:
            s = self.omega_radps * t
            w = self.omega_radps
            if self.kind == "circle":
                ang = s + 2 * np.pi * np.arange(1, n + 1) / n
                r = np.full(n, self.radius_m)
            else:
                ang = np.full(n, s)
                r = self.radius_m + self.radius_step_m * np.arange(n)
            q[:, 0] = self.origin_x_m + r * np.cos(ang)
            q[:, 1] = self.origin_y_m + r * np.sin(ang)
            q[:, 2] = np.pi / 2 + ang
            qd[:, 0] = -r * w * np.sin(ang)
            qd[:, 1] = r * w * np.cos(ang)
            qd[:, 2] = w
            return q, qd
        c, s_ = np.cos(self.heading_rad), np.sin(self.heading_rad)
        travel = self.speed_mps * t
        off = self._offsets
        q[:, 0] = self.origin_x_m + (travel + off[:, 0]) * c - off[:, 1] * s_
        q[:, 1] = self.origin_y_m + (travel + off[:, 0]) * s_ + off[:, 1] * c
        q[:, 2] = self.heading_rad + off[:, 2]
        qd[:, 0] = self.speed_mps * c
        qd[:, 1] = self.speed_mps * s_
        qd[:, 2] = 0.0
        return q, qd
