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

from dataclasses import dataclass, field, fields

import numpy as np

from . import kernels
from .geometry import point_rect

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
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name not in ("kind", "n", "points") and v is not None and not np.isfinite(v):
                raise ValueError(f"{f.name}: expected a finite number, got {v}")
        if not np.all(np.isfinite(np.asarray(self.points, dtype=float))):
            raise ValueError("points: expected finite (x, y, phi) rows")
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


@dataclass(frozen=True)
class Subset:
    """The references of some of a formation's agents: ``slots[a]`` is agent a's place in
    ``base`` (a co-simulation controls the vehicles that are there, in their own slots)."""

    base: object  # anything with .n and .reference(t)
    slots: tuple[int, ...]

    def __post_init__(self):
        if any(not 0 <= s < self.base.n for s in self.slots):
            raise ValueError(f"slots: expected indices below {self.base.n}, got {self.slots}")
        # the slots as an index, once (from the tuple it costs about 40 us at N = 1000)
        object.__setattr__(self, "_index", np.asarray(self.slots, dtype=int))

    @property
    def n(self) -> int:
        return len(self.slots)

    def reference(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        q, qd = self.base.reference(t)
        return q[self._index], qd[self._index]


def path_curvature(points) -> np.ndarray:
    """Discrete curvature at a polyline's inner vertices (its turn over the mean length of the
    two segments that meet there), in 1/m."""
    p = np.asarray(points, dtype=float)
    d = np.diff(p, axis=0)
    seg = np.hypot(d[:, 0], d[:, 1])
    turn = np.abs(np.diff(np.unwrap(np.arctan2(d[:, 1], d[:, 0]))))
    return turn / np.maximum(0.5 * (seg[:-1] + seg[1:]), 1e-12)


# how far apart the samples of a slot's lane are that first_blockers checks, m
LANE_SAMPLE_M = 0.5


def smooth_path(points, max_curvature_1pm: float, step_m: float = 0.5, max_rounds=20000):
    """The polyline resampled every ``step_m`` and smoothed until its curvature is at most
    ``max_curvature_1pm`` (a car's tightest turn) everywhere.

    Choice: local Laplacian smoothing. Each round moves every vertex whose curvature is over
    the limit half-way to the midpoint of its neighbours; the ends stay. A kink becomes a curve
    of the allowed radius that cuts the corner (a lane shift of 3.3 m over 3 m of road becomes
    an S of about 9 m); where the path already turns within the limit it is left as it is
    (resampled). A hairpin tighter than the limit (a turnaround at a network's fringe) cannot
    be smoothed so, the smoothing only shrinks it: once 200 rounds take less than 1 % off the
    path's total excess curvature, it is left as it is then. Returns the (m, 2) polyline.
    """
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    seg = np.hypot(*np.diff(p, axis=0).T)
    p = p[np.concatenate([[True], seg > 1e-9])]
    if len(p) < 3 or not np.isfinite(max_curvature_1pm):
        return p
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(p, axis=0).T))])
    m = max(2, int(np.ceil(arc[-1] / step_m)) + 1)
    s = np.linspace(0.0, arc[-1], m)
    p = np.column_stack([np.interp(s, arc, p[:, 0]), np.interp(s, arc, p[:, 1])])
    limit = 0.98 * max_curvature_1pm  # a margin for the resampling of the result
    worst = np.inf
    for k in range(max_rounds):
        kappa = path_curvature(p)
        over = kappa > limit
        if not over.any():
            break
        if k % 200 == 0:  # a hairpin tighter than the limit only shrinks: stop trying
            excess = float(np.sum(kappa[over] - limit))
            if excess > 0.99 * worst:
                break
            worst = excess
        mid = 0.5 * (p[:-2] + p[2:])
        p[1:-1][over] += 0.5 * (mid[over] - p[1:-1][over])
    return p


class PathFormation:
    """A translating shape carried along a path (a road) instead of a straight line.

    The shape's offsets (x forward along the path, y to the left, phi relative to the path's
    heading) are those of ``shape`` (a translating :class:`Formation`); its origin moves along
    the polyline ``path_xy`` at ``speed_mps`` from arc length ``start_m``, and stops when its
    foremost agent's reference reaches the path's end. Agent i's reference is the path point at
    arc length s + x_i, moved y_i along the path's left normal there.

    The path's heading is made continuous (Choice: a polyline's heading jumps at every
    vertex): it is each segment's heading, turned linearly in arc length to the next one's over
    ``blend_m`` either side of their vertex (less where a segment is shorter: then it turns
    between the segments' midpoints, as along a lane's curve through a junction); it is that
    heading that carries the lateral offset and is every agent's heading reference. Before the
    start and past the end the path goes on straight. qdot is exact for this curve.
    """

    def __init__(
        self,
        shape: Formation,
        path_xy,
        speed_mps: float,
        start_m: float = 0.0,
        links=(),
        blend_m: float = 2.0,
        lanes=(),
    ):
        if shape.kind not in TRANSLATING:
            raise ValueError(f"kind: a path carries a translating shape, got {shape.kind!r}")
        if not speed_mps >= 0:
            raise ValueError(f"speed_mps: expected a non-negative speed, got {speed_mps}")
        p = np.asarray(path_xy, dtype=float).reshape(-1, 2)
        seg = np.hypot(*np.diff(p, axis=0).T) if len(p) > 1 else np.zeros(0)
        p = p[np.concatenate([[True], seg > 1e-9])]  # drop repeated points
        if len(p) < 2:
            raise ValueError("path_xy: expected at least two distinct points")
        d = np.diff(p, axis=0)
        self.n = shape.n
        self.links = tuple(links)  # (arc_m, label): where the path crosses a junction
        # (arc_m where it starts, label, speed limit m/s): the lanes the path runs on, in order
        self.lanes = tuple(lanes)
        # per slot: how far the centre is ahead of the point on the path (see reference)
        self.axle_ahead_m = np.zeros(self.n)
        self.offsets = shape._offsets.copy()
        self.speed_mps = float(speed_mps)
        self.start_m = float(start_m)
        self.points = p
        self.seg_len = np.hypot(d[:, 0], d[:, 1])
        self.arc = np.concatenate([[0.0], np.cumsum(self.seg_len)])  # arc length at vertices
        self.length_m = float(self.arc[-1])
        self.seg_dir = d / self.seg_len[:, None]
        self.seg_heading = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
        # heading knots: the heading turns from one segment's to the next's over at most
        # blend_m either side of their common vertex (at most half of either segment)
        w = np.minimum(blend_m, np.minimum(self.seg_len[:-1], self.seg_len[1:]) / 2)
        inner = self.arc[1:-1]
        ks = np.empty(2 * len(inner))
        kh = np.empty(2 * len(inner))
        ks[0::2], ks[1::2] = inner - w, inner + w
        kh[0::2], kh[1::2] = self.seg_heading[:-1], self.seg_heading[1:]
        if not len(inner):
            ks, kh = np.array([0.0]), self.seg_heading[:1]
        # where a segment is at most 2 blend_m long its two knots are both its midpoint, and
        # rounding may put the second an ulp before the first; np.interp and searchsorted
        # need them in order (out of order, numpy's interp depends on where its search
        # guessed: measured, up to 1e-13 rad apart on the same arcs), so they are made so
        # (both have the segment's heading: nothing else changes)
        ks = np.maximum.accumulate(ks)
        self.knot_s, self.knot_h = ks, kh
        # each slot's reference has its own arc length and speed (a road reference splits
        # and re-forms: :class:`rect_platoon.sumo_bridge.route.YieldingReference`); together
        # they stop when the foremost reaches the end, each its offset short of it
        x = self.offsets[:, 0]
        self.stop_m = max(self.start_m, self.length_m - float(x.max()))
        self.slot_stop_m = self.stop_m + x
        self._t_k = 0.0
        self._s_k = self.start_m + x
        self._v_k = np.full(self.n, self.speed_mps)
        self._arcs_at = None  # (t, s, v) of the last arcs_m: a step asks for them often
        # (s, q, dq/ds, dh/ds) of the last reference: a step asks for it thrice, twice at
        # the same arcs (before and after the road sets the speeds, which move only qdot)
        self._ref_at = None

    def arcs_m(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """(n,) arc lengths of the slots' references at time t, and their rates (new arrays:
        the caller's to change)."""
        cached = self._arcs_at
        if cached is not None and cached[0] == t:
            return cached[1].copy(), cached[2].copy()
        s = self._s_k + self._v_k * (t - self._t_k)
        end = s >= self.slot_stop_m
        s, v = np.where(end, self.slot_stop_m, s), np.where(end, 0.0, self._v_k)
        self._arcs_at = (t, s, v)
        return s.copy(), v.copy()

    def origin_m(self, t: float) -> tuple[float, float]:
        """Arc length of the shape's origin at time t (where the foremost slot's offset puts
        it), and its rate."""
        s, v = self.arcs_m(t)
        k = int(np.argmax(self.offsets[:, 0]))
        return float(s[k] - self.offsets[k, 0]), float(v[k])

    def set_axle_ahead(self, t: float, slots, ahead_m) -> None:
        """From time t on, the centres of ``slots`` are ``ahead_m`` ahead of their points on
        the path (see :meth:`reference`); their centres stay where they are at t (their arcs
        move back by the change)."""
        slots = np.asarray(slots, dtype=int)
        s, _ = self.arcs_m(t)
        change = np.asarray(ahead_m, dtype=float) - self.axle_ahead_m[slots]
        s[slots] -= change
        self._s_k, self._t_k = s, t
        self.axle_ahead_m[slots] += change
        self._ref_at = self._arcs_at = None

    def set_speed(self, t: float, speed_mps: float) -> None:
        """From time t on, every slot's reference moves at ``speed_mps`` (a co-simulation
        slows the reference for what stands on the road ahead; see :meth:`clear_distance_m`)."""
        self.set_speeds(t, np.full(self.n, speed_mps, dtype=float))

    def set_speeds(self, t: float, speeds_mps) -> None:
        """From time t on, slot i's reference moves at ``speeds_mps[i]`` along the path."""
        v = np.asarray(speeds_mps, dtype=float)
        if v.shape != (self.n,):
            v = np.broadcast_to(v, (self.n,))
        if not np.all(v >= 0):  # nan fails too
            raise ValueError(f"speed_mps: expected non-negative speeds, got {v}")
        self._s_k, _ = self.arcs_m(t)
        self._t_k = t
        self._v_k = v.copy()
        self._arcs_at = None

    def clear_distance_m(
        self, t, rects, circles, half_width_m, lookahead_m, stops_m=(), step_m=LANE_SAMPLE_M
    ):
        """How far ahead along the path each slot's reference has a free lane.

        The lane of slot i is the path at its lateral offset, ``half_width_m`` to either side;
        it is blocked where a rectangle (rows x, y, heading, length, width) or a circle (x, y,
        radius) whose centre is ahead of the slot's reference comes within ``half_width_m`` of
        it. ``stops_m``: arc lengths of stop lines (a red signal) that every slot not yet past
        them stops at. Returns (n,) distances (``lookahead_m`` where nothing blocks), sampled
        every ``step_m``.
        """
        free, _ = self.first_blockers(t, rects, circles, half_width_m, lookahead_m, step_m=step_m)
        s_slot, _ = self.arcs_m(t)
        for a in stops_m:
            before = s_slot <= a
            free = np.where(before, np.minimum(free, a - s_slot), free)
        return free

    def first_blockers(
        self,
        t,
        rects,
        circles,
        half_width_m,
        lookahead_m,
        rect_velocity=None,
        circle_velocity=None,
        step_m=LANE_SAMPLE_M,
        ref=None,
        mask=None,
    ):
        """The first thing in each slot's lane (see :meth:`clear_distance_m`): (n,) distances
        along the path to it (``lookahead_m`` where nothing blocks) and its velocity's
        component along the path there (0 where nothing blocks, or its velocity is not
        given). ``ref``: the slots' reference poses at t, if the caller has them already.
        ``mask``: (obstacles, n) bool, which obstacle may block which slot (rectangles first,
        then circles; default all)."""
        k, h = self.blocked_samples(t, rects, circles, half_width_m, lookahead_m, step_m, ref, mask)
        rects = np.asarray(rects, dtype=float).reshape(-1, 5)
        circles = np.asarray(circles, dtype=float).reshape(-1, 3)
        velocity = np.concatenate([
            np.zeros((len(rects), 2)) if rect_velocity is None else np.asarray(rect_velocity),
            np.zeros((len(circles), 2)) if circle_velocity is None else np.asarray(circle_velocity),
        ])  # fmt: skip
        samples = h.shape[1]
        first = k.min(axis=0, initial=samples)
        speed = np.zeros(self.n)
        if len(k):
            who = np.argmin(k, axis=0)  # the first blocker of each slot (the lowest index on ties)
            at = np.minimum(first, samples - 1)
            hh = h[np.arange(self.n), at]
            speed = velocity[who, 0] * np.cos(hh) + velocity[who, 1] * np.sin(hh)
        return self.free_m(first, samples, step_m, lookahead_m), np.where(
            first < samples, speed, 0.0
        )

    @staticmethod
    def free_m(first, samples, step_m, lookahead_m):
        """The distance to the first blocked sample ``first`` of ``samples`` (one every
        ``step_m``): ``lookahead_m`` where none is."""
        return np.where(first < samples, first * step_m, lookahead_m)

    def blocked_samples(self, t, rects, circles, half_width_m, lookahead_m,
                        step_m=LANE_SAMPLE_M, ref=None, mask=None):  # fmt: skip
        """Of :meth:`first_blockers`, per obstacle: (obstacles, n) the first sample of each
        slot's lane (one every ``step_m`` ahead of its reference's arc, up to ``lookahead_m``)
        that the obstacle blocks (the sample count where it blocks none), and (n, samples) the
        path's heading at each sample."""
        s_slot, _ = self.arcs_m(t)
        ahead = np.arange(step_m, lookahead_m + step_m / 2, step_m)
        s = s_slot[:, None] + ahead[None, :]  # (n, m)
        px, py, h = self.lane_line(s, self.offsets[:, 1][:, None])
        # only what is ahead of a slot's reference blocks it: a vehicle beside or behind it
        # (queued behind the platoon, waiting in the junction it turns through) does not
        if ref is None:
            ref, _ = self.reference(t)
        rects = np.asarray(rects, dtype=float).reshape(-1, 5)
        circles = np.asarray(circles, dtype=float).reshape(-1, 3)
        if kernels.HAVE_NUMBA:  # the operations below, compiled, stopping at the first
            return kernels.first_blocked(px, py, rects, circles, ref, half_width_m, mask), h
        fwd = np.stack([np.cos(ref[:, 2]), np.sin(ref[:, 2])], axis=-1)
        # every obstacle against every slot's lane samples at once: (obstacles, slots, samples)
        rect_d = point_rect(px[None], py[None], *rects.T[:, :, None, None]).dist
        circle_d = np.hypot(
            px[None] - circles[:, 0, None, None], py[None] - circles[:, 1, None, None]
        )
        dist = np.concatenate(
            [rect_d.reshape(-1, *px.shape), (circle_d - circles[:, 2, None, None])]
        )
        centres = np.concatenate([rects[:, :2], circles[:, :2]])
        ahead_of = ((centres[:, None, :] - ref[None, :, :2]) * fwd[None]).sum(axis=2) > 0
        blocked = (dist < half_width_m) & ahead_of[:, :, None]
        if mask is not None:
            blocked &= np.asarray(mask, dtype=bool)[:, :, None]
        k = np.where(blocked.any(axis=2), np.argmax(blocked, axis=2), len(ahead))
        return k, h

    def lane_line(self, s, y):
        """Points at arc lengths ``s`` of the line ``y`` to the left of the path (a slot's lane
        at its lateral offset; broadcast together), as x, y arrays, and the path's heading
        there."""
        c, _ = self.centre_at(s)
        h, _ = self.heading_at(s)
        return c[..., 0] - y * np.sin(h), c[..., 1] + y * np.cos(h), h

    def heading_at(self, s):
        """The continuous path heading at arc lengths s, and its derivative d heading / ds."""
        s = np.asarray(s, dtype=float)
        ks, kh = self.knot_s, self.knot_h
        if kernels.HAVE_NUMBA:  # the same operations, one compiled loop
            heading, slope = kernels.path_headings(s.reshape(-1), ks, kh)
            return heading.reshape(s.shape), slope.reshape(s.shape)
        heading = np.interp(s, ks, kh)
        if len(ks) < 2:
            return heading, np.zeros(s.shape)
        k = np.minimum(np.maximum(np.searchsorted(ks, s, side="right") - 1, 0), len(ks) - 2)
        span = ks[k + 1] - ks[k]
        inside = (s >= ks[0]) & (s < ks[-1]) & (span > 0)
        slope = np.where(inside, (kh[k + 1] - kh[k]) / np.where(span > 0, span, 1.0), 0.0)
        return heading, slope

    def centre_at(self, s):
        """Points of the polyline at arc lengths s (straight on beyond both ends), and d/ds."""
        s = np.asarray(s, dtype=float)
        if kernels.HAVE_NUMBA:  # the same operations, one compiled loop
            c, u = kernels.path_centres(s.reshape(-1), self.arc, self.points, self.seg_dir)
            return c.reshape(s.shape + (2,)), u.reshape(s.shape + (2,))
        k = np.searchsorted(self.arc, s, side="right") - 1  # np.clip is slow on small arrays
        k = np.minimum(np.maximum(k, 0), len(self.seg_len) - 1)
        u = self.seg_dir[k]
        return self.points[k] + (s - self.arc[k])[..., None] * u, u

    def _poses(self, s):
        """The slots' poses (n, 3) at their arcs s, and their rates along the path: d(x, y)/ds
        (n, 2) and d heading/ds (n,) (see :meth:`reference`)."""
        y, a = self.offsets[:, 1], self.axle_ahead_m
        if kernels.HAVE_NUMBA:  # the operations below (centre_at, heading_at too), compiled
            return kernels.path_poses(
                s, y, a, self.offsets[:, 2], self.arc, self.points, self.seg_dir, self.knot_s,
                self.knot_h,
            )  # fmt: skip
        c, dc = self.centre_at(s)
        h, dh = self.heading_at(s)
        e = np.stack([np.cos(h), np.sin(h)], axis=-1)
        normal = np.stack([-np.sin(h), np.cos(h)], axis=-1)
        # d normal / ds = -e dh/ds, d e / ds = normal dh/ds
        xy = c + y[:, None] * normal + a[:, None] * e
        dxy = dc + (a[:, None] * normal - y[:, None] * e) * dh[:, None]
        return np.column_stack([xy, h + self.offsets[:, 2]]), dxy, dh

    def reference(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """q_if(t) and qdot_if(t), each of shape (n, 3).

        A slot with an ``axle_ahead_m`` a > 0 (a car's half wheelbase) has its rear axle on
        the path (at its lateral offset) and its centre a ahead of it along the path's
        heading: the reference then moves as a kinematic bicycle does (its rear axle along
        the path, without slip up to the heading's blend at the path's vertices: half a
        vertex's turn on the line, more for a slot offset to the inside of a tight curve), so
        that a car can follow it closely."""
        s, sdot = self.arcs_m(t)
        cached = self._ref_at
        if cached is not None and cached[0].tobytes() == s.tobytes():
            _, q, dxy, dh = cached  # the poses and their rates along the path hang on s alone
        else:
            q, dxy, dh = self._poses(s)
            self._ref_at = (s.copy(), q, dxy, dh)
        qd = np.column_stack([dxy * sdot[:, None], dh * sdot])
        return q.copy(), qd
