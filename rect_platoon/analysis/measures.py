"""What the figures show, computed from a :class:`~rect_platoon.analysis.runs.Run`'s arrays.

The distances are the core's own [14] (:func:`rect_platoon.core.geometry.rect_rect_distance`,
exact and signed), so the analysis measures what the controller was held to.
"""

from __future__ import annotations

import numpy as np

from ..core.geometry import rect_rect_distance
from ..core.potentials import wrap_angle
from ..metrics import FORMATION_HEADING_TOL_RAD, FORMATION_POSITION_TOL_M
from .runs import MODES, Run

# pairs x times evaluated at once: bounds the memory of the vectorised distance
_CHUNK_PAIR_TIMES = 200_000


def pair_incidence(n: int):
    """The pairs i < j of n agents and their (P, n) incidence matrix (1 at i and at j)."""
    i, j = np.triu_indices(n, k=1)
    m = np.zeros((i.size, n))
    m[np.arange(i.size), i] = 1.0
    m[np.arange(i.size), j] = 1.0
    return i, j, m


def pair_distances(run: Run, time_index=slice(None)):
    """Signed d_ij [14] of every pair i < j at the given times: (i, j, d) with d (T', P).

    NaN where either agent is absent.
    """
    i, j = np.triu_indices(run.n_agents, k=1)
    q, L, W = run.q[time_index], run.length_m[time_index], run.width_m[time_index]
    d = rect_rect_distance(
        q[:, i, 0], q[:, i, 1], q[:, i, 2], L[:, i], W[:, i],
        q[:, j, 0], q[:, j, 1], q[:, j, 2], L[:, j], W[:, j],
    ).dist  # fmt: skip
    d = np.where(run.present[time_index][:, i] & run.present[time_index][:, j], d, np.nan)
    return i, j, d


def distance_representative(run: Run) -> np.ndarray:
    """d*_i = (prod_{j != i} d_ij)^(1/(N-1)) [73] at every recorded time: (T, N).

    The product runs over every other agent present at that time (all N - 1 of them in a
    kinematic run), computed as the exponential of the mean log distance. **Choice:** where
    some d_ij <= 0 (touching or overlapping; the paper's product has no real root of a
    negative factor) d*_i is 0. NaN where the agent is absent or alone.
    """
    T, n = run.q.shape[:2]
    _, _, incidence = pair_incidence(n)
    log_sum = np.zeros((T, n))
    count = np.zeros((T, n))
    contact = np.zeros((T, n))
    step = max(1, _CHUNK_PAIR_TIMES // max(1, incidence.shape[0]))
    for start in range(0, T, step):
        sl = slice(start, min(T, start + step))
        _, _, d = pair_distances(run, sl)
        known = np.isfinite(d)
        apart = known & (d > 0)
        log_sum[sl] = np.where(apart, np.log(np.where(apart, d, 1.0)), 0.0) @ incidence
        count[sl] = known @ incidence
        contact[sl] = (known & ~apart) @ incidence
    with np.errstate(invalid="ignore", divide="ignore"):
        out = np.exp(log_sum / count)
    out[contact > 0] = 0.0
    out[(count == 0) | ~run.present] = np.nan
    return out


def tracking_errors(run: Run, against: str = "reference") -> np.ndarray:
    """(T, N, 3): x_i - x_*, y_i - y_*, wrap(phi_i - phi_*) in m, m, rad.

    ``against="reference"`` is q_id, the reference tracked then (the paper's Fig. 4c-e; an
    escape point while escaping); ``"formation"`` is q_if.
    """
    if against not in ("reference", "formation"):
        raise ValueError(f"against: expected 'reference' or 'formation', got {against!r}")
    target = run.q_ref if against == "reference" else run.q_form
    e = run.q - target
    e[..., 2] = wrap_angle(e[..., 2])
    return e


def formation_error_norms(run: Run) -> tuple[np.ndarray, np.ndarray]:
    """The worst agent's |p_i - p_if| (m) and |wrap(phi_i - phi_if)| (rad) at each time: (T,)."""
    e = tracking_errors(run, "formation")
    pos = np.hypot(e[..., 0], e[..., 1])
    return _nanmax(pos), _nanmax(np.abs(e[..., 2]))


def min_gaps_over_time(run: Run) -> tuple[np.ndarray, np.ndarray]:
    """The least agent-agent and agent-obstacle gap over all agents at each time: (T,), (T,).

    From the runner's own per-agent columns; NaN where there is nothing to be near.
    """
    return _nanreduce(run.agent_gap_m, np.min), _nanreduce(run.obstacle_gap_m, np.min)


def _nanmax(a: np.ndarray) -> np.ndarray:
    return _nanreduce(a, np.max)


def _nanreduce(a: np.ndarray, reduce) -> np.ndarray:
    """``reduce`` over agents (axis 1) of the finite values; NaN at times with none."""
    finite = np.isfinite(a)
    fill = np.inf if reduce is np.min else -np.inf
    out = reduce(np.where(finite, a, fill), axis=1)
    return np.where(finite.any(axis=1), out, np.nan)


def mode_segments(run: Run) -> list[list[tuple[float, float, str]]]:
    """Per agent, the runs of one mode: (start_s, end_s, mode); a run lasts until the next row.

    The last recorded row lasts half a step (or nothing, for a single row), so a mode that
    shows only at one time is still visible.
    """
    t = run.time_s
    dt = np.diff(t)
    ends = np.append(t[1:], t[-1] + (dt[-1] / 2 if dt.size else 0.0))
    out = []
    for k in range(run.n_agents):
        segs: list[tuple[float, float, str]] = []
        for idx in range(t.size):
            m = run.mode[idx, k]
            if not m:
                continue
            if segs and segs[-1][2] == m and segs[-1][1] == t[idx]:
                segs[-1] = (segs[-1][0], ends[idx], m)
            else:
                segs.append((t[idx], ends[idx], m))
        out.append(segs)
    return out


def mode_time_s(run: Run) -> dict[str, np.ndarray]:
    """Time each agent spent in each mode: {mode: (N,) seconds}."""
    totals = {m: np.zeros(run.n_agents) for m in MODES}
    for k, segs in enumerate(mode_segments(run)):
        for start, end, m in segs:
            totals[m][k] += end - start
    return totals


def formation_time_s(
    run: Run,
    position_tol_m: float = FORMATION_POSITION_TOL_M,
    heading_tol_rad: float = FORMATION_HEADING_TOL_RAD,
):
    """From when every present agent stays within the tolerances of q_if to the end (the
    runner's rule, over the recorded rows); None if never."""
    e = tracking_errors(run, "formation")
    ok = (np.hypot(e[..., 0], e[..., 1]) <= position_tol_m) & (np.abs(e[..., 2]) <= heading_tol_rad)
    ok = np.where(run.present, ok, True).all(axis=1)
    if not ok[-1]:
        return None
    bad = np.flatnonzero(~ok)
    return float(run.time_s[bad[-1] + 1] if bad.size else run.time_s[0])


def run_metrics(run: Run) -> dict:
    """What the recorded rows say about the run, whatever summary.json says or lacks."""
    agent_gap, obstacle_gap = min_gaps_over_time(run)
    e = tracking_errors(run, "formation")
    last = run.present[-1]
    pos = np.hypot(e[-1, last, 0], e[-1, last, 1])
    modes = mode_time_s(run)
    d = distance_representative(run)

    def least(v):
        return float(np.nanmin(v)) if np.any(np.isfinite(v)) else None

    return {
        "recorded_times": int(run.time_s.size),
        "start_time_s": float(run.time_s[0]),
        "end_time_s": float(run.time_s[-1]),
        "n_agents": run.n_agents,
        "formation_time_s": formation_time_s(run),
        "min_agent_gap_m": least(agent_gap),
        "min_obstacle_gap_m": least(obstacle_gap),
        "final_max_position_error_m": float(pos.max()) if pos.size else None,
        "final_max_heading_error_rad": float(np.abs(e[-1, last, 2]).max()) if pos.size else None,
        "least_distance_representative_m": least(d),
        "escaping_agent_s": float(modes["escaping"].sum()),
        "yielding_agent_s": float(modes["yielding"].sum()),
    }


def car_motion(run: Run, wheelbase_m, min_speed_mps: float = 0.5) -> dict:
    """How car-like the recorded motion is, measured at the rear axle (the point of the
    bicycle model that cannot slip; its axles sit wheelbase_m apart about the centre).

    Between consecutive records the rear axle's displacement d is compared with the headings
    the agent had over that interval. With no slip, d points along (or, reversing, against)
    one of them (the mean value theorem), so **slip** is how far d's direction lies outside
    the interval between the two recorded headings (0 for any no-slip motion whose heading
    turns one way within the interval). **Curvature** is 2 sin(|dphi| / 2) / |d|, a lower
    bound of the largest curvature on the way (Schur's comparison theorem), exact on an arc.
    Intervals where the rear axle moved slower than min_speed_mps are left out of slip and
    curvature, and so are the intervals at a change of direction (the interval's way along
    the heading has another sign than the one before or after it): a car that stops and backs
    up within one recorded interval has driven two arcs the records cannot tell apart.
    **Turn on the spot**: the heading changed by more than 0.05 rad while the rear axle moved
    less than 1 cm, away from a change of direction. Returns numpy arrays of the measured
    intervals and counts (``direction_changes`` counts the sign changes).
    """
    return motion_measures(run.time_s, run.q, run.present, wheelbase_m, min_speed_mps)


def motion_measures(time_s, q, present, wheelbase_m, min_speed_mps: float = 0.5) -> dict:
    """:func:`car_motion` on arrays: times (T,), poses (T, N, 3), present (T, N) bool (for
    instance every pose a run's sub-steps produced, one agent at a time)."""
    n_agents = q.shape[1]
    wheelbase = np.broadcast_to(np.asarray(wheelbase_m, dtype=float), (n_agents,))
    e = np.stack([np.cos(q[..., 2]), np.sin(q[..., 2])], axis=-1)
    rear = q[..., :2] - 0.5 * wheelbase[None, :, None] * e
    dt = np.diff(time_s)[:, None]
    d = np.diff(rear, axis=0)
    dist = np.hypot(d[..., 0], d[..., 1])
    dphi = wrap_angle(np.diff(q[..., 2], axis=0))
    both = present[1:] & present[:-1]
    with np.errstate(invalid="ignore", divide="ignore"):
        speed = dist / dt
        along = np.arctan2(d[..., 1], d[..., 0])
        off0 = wrap_angle(along - q[:-1, :, 2])
        backwards = np.abs(off0) > np.pi / 2
        off0 = np.where(backwards, wrap_angle(off0 + np.pi), off0)
        # the interval of headings visited, relative to the first: [min(0, dphi), max(0, dphi)]
        lo, hi = np.minimum(0.0, dphi), np.maximum(0.0, dphi)
        slip = np.maximum(0.0, np.maximum(lo - off0, off0 - hi))
        curvature = 2 * np.sin(np.abs(dphi) / 2) / dist
    sign = np.where(backwards, -1, 1)
    flip = np.zeros_like(both)
    change = (sign[1:] != sign[:-1]) & both[1:] & both[:-1] & (dist[1:] > 1e-9) & (dist[:-1] > 1e-9)
    flip[1:] |= change
    flip[:-1] |= change
    moving = both & (speed > min_speed_mps) & ~flip
    on_spot = both & (np.abs(dphi) > 0.05) & (dist < 0.01) & ~flip
    # direction changes: sign changes along each agent's moving intervals, standing ones skipped
    changes = 0
    for a in range(n_agents):
        s_a = sign[:, a][both[:, a] & (dist[:, a] > 1e-6)]
        changes += int(np.sum(s_a[1:] != s_a[:-1]))
    return {
        "direction_changes": changes,
        "slip_rad": slip[moving],
        "curvature_1pm": curvature[moving],
        "reversing": int(np.sum(backwards & moving)),
        "moving": int(np.sum(moving)),
        "turns_on_spot": int(np.sum(on_spot)),
    }


class SubstepTrace:
    """Every pose a run's sub-steps produced, agent by agent: a FormationController's
    ``on_substep`` (or kinematic.run's). A record interval may hold several arcs (an S-bend
    within one step), whose chord :func:`car_motion` cannot tell from a slip; every sub-step
    of a car is one arc, so :meth:`motion` measures the motion itself.

        trace = SubstepTrace(scenario.initial)
        run(scenario, out_dir, on_substep=trace)
        slip = trace.motion(scenario.agents.wheelbase_m)["slip_rad"]
    """

    def __init__(self, q0):
        n = len(q0)
        self.parts = [(np.arange(n), np.zeros(n), np.array(q0, dtype=float))]

    def __call__(self, clock, q, rows):
        idx = np.flatnonzero(rows)
        self.parts.append((idx, clock[idx].copy(), q[idx].copy()))

    def motion(self, wheelbase_m) -> dict:
        """Slip (rad) and curvature (1/m) of every moving sub-step, all agents together."""
        idx, t, q = (np.concatenate(x) for x in zip(*self.parts))
        slip, curvature = [], []
        for a in range(len(self.parts[0][0])):
            mine = idx == a  # appended in the order of the agent's own clock
            m = motion_measures(
                t[mine], q[mine][:, None, :], np.ones((int(mine.sum()), 1), dtype=bool),
                wheelbase_m[a],
            )  # fmt: skip
            slip.append(m["slip_rad"])
            curvature.append(m["curvature_1pm"])
        return {"slip_rad": np.concatenate(slip), "curvature_1pm": np.concatenate(curvature)}
