"""Car-like agents: the kinematic bicycle, its exact motion over a sub-step, and the law that
turns the paper's commanded velocity [49] into a speed and a curvature.

The model (a rear-axle kinematic bicycle). The agent's state stays the rectangle's centre and
heading, q = (x, y, phi). Its two axles sit symmetrically about the centre, ``L`` (the
wheelbase) apart, so the rear axle is at p - (L/2) e(phi), e(phi) = (cos phi, sin phi). The
inputs are the signed speed v of the rear axle along the heading and the steering angle delta;
the curvature of the rear axle's path is kappa = tan(delta) / L, bounded by
kappa_max = tan(delta_max) / L:

    rear' = v e(phi),   phi' = v kappa          (no slip at the rear axle)

The centre's velocity is then v e(phi) + (L/2) v kappa e_perp(phi): in a turn the centre moves
atan(kappa L / 2) off its heading, as any real car's centre does; the rear axle never slips.
With v = 0 nothing moves: no turn on the spot.

Exact motion over a sub-step. With kappa held, the rear axle runs along a circle whatever the
speed profile; after a distance s the heading has turned by kappa s and the rear axle has moved
along the chord s sinc(kappa s / 2) in the direction phi + kappa s / 2. Every point of the body
turns about the instantaneous centre of rotation, so no point travels farther than

    S = |s| (sqrt(1 + (kappa L / 2)^2) + |kappa| r)            (r the half-diagonal)

(the centre lies sqrt(1/kappa^2 + L^2/4) from that centre of rotation and turns through
|kappa s|; a corner lies at most r farther). :func:`swept_bound_m` is that bound; the guard of
``controller.py`` holds S_i + S_j <= f g_ij with it, so the no-collision argument of the
holonomic agents carries over to the arcs word for word.

The law (Choice; our own, stated with what is proved and what is only measured). The paper's
law [49] commands the centre's velocity w = (u_x, u_y) and a turn rate u_phi. A car can only
realise the twists (v e + omega (L/2) e_perp, omega) with |omega| <= kappa_max |v|. We take
the nearest one in the weighted least-squares sense,

    min  |v e + omega l e_perp - w|^2 + lambda^2 (omega - u_phi)^2,   l = L/2,
    s.t. |omega| <= kappa_max |v|   (and v >= 0 where reversing is not allowed),

a convex quadratic over the union of two convex cones (forward and reverse), solved in closed
form: the unconstrained minimiser where it is feasible, else the best of the cones' boundary
rays. Where [49]'s command is feasible the car does exactly what the holonomic agent would.
Proved (linearising about a reference moving straight ahead at v_r > 0 with a lateral error
e_y and heading error e_phi, gains c1 k1 = c2 k2 = k): the error dynamics have trace < 0 and
determinant k l v_r / (l^2 + lambda^2) > 0, so a car following a reference that moves forward
converges to it locally. For a reference standing still the determinant is 0: no smooth
time-invariant law can park a car (Brockett's condition), and this one only measurably does so
by manoeuvring (forward and back where reversing is allowed). Everything else (curvature
saturation, the obstacle terms, Algorithm 1) is measured, not proved.
"""

from __future__ import annotations

import numpy as np

from .geometry import vertices
from .reeds_shepp import curvature_ahead, first_run, shortest


def rear_axle(q: np.ndarray, wheelbase_m) -> np.ndarray:
    """(n, 2) rear-axle positions of centre poses q (n, 3)."""
    half = 0.5 * np.asarray(wheelbase_m, dtype=float)
    return q[:, :2] - half[..., None] * np.column_stack([np.cos(q[:, 2]), np.sin(q[:, 2])])


def swept_bound_m(distance_m, curvature_1pm, wheelbase_m, half_diagonal_m) -> np.ndarray:
    """The farthest any point of the rectangle travels while its rear axle runs ``distance_m``
    along an arc of ``curvature_1pm`` (see the module docstring)."""
    s = np.abs(distance_m)
    k = np.abs(curvature_1pm)
    return s * (np.sqrt(1.0 + (0.5 * wheelbase_m * k) ** 2) + k * half_diagonal_m)


def arc_motion(q: np.ndarray, distance_m, curvature_1pm, wheelbase_m) -> np.ndarray:
    """Centre poses after the rear axle has run ``distance_m`` (signed) along an arc of
    ``curvature_1pm`` (1/m, positive to the left), exactly."""
    q = np.asarray(q, dtype=float)
    s = np.asarray(distance_m, dtype=float)
    turn = s * np.asarray(curvature_1pm, dtype=float)
    rear = rear_axle(q, wheelbase_m)
    mid = q[:, 2] + 0.5 * turn
    chord = s * np.sinc(turn / (2 * np.pi))  # sin(turn/2) / (turn/2), stable at 0
    heading = q[:, 2] + turn
    half = 0.5 * np.asarray(wheelbase_m, dtype=float)
    out = np.empty_like(q)
    out[:, 0] = rear[:, 0] + chord * np.cos(mid) + half * np.cos(heading)
    out[:, 1] = rear[:, 1] + chord * np.sin(mid) + half * np.sin(heading)
    out[:, 2] = heading
    return out


# nearest_twist's hysteresis: the kept gear's least share of the best twist's saving, and
# the least gap at which a gear is kept at all (the caller's, FormationController._car_twist)
KEEP_GEAR_SHARE = 0.05
KEEP_GEAR_GAP_M = 0.1


def nearest_twist(
    u,
    heading_rad,
    wheelbase_m,
    max_curvature_1pm,
    heading_weight_m,
    reverse,
    keep_gear=None,
    push=None,
):
    """The car-like twist nearest the commanded one (the module docstring's problem).

    u: (n, 3) the paper's command [49] for the centre (u_x, u_y, u_phi). Returns the rear
    axle's signed speed v (n,) and the curvature kappa (n,) with |kappa| <= max_curvature_1pm
    (kappa is 0 where v is 0). ``reverse`` (n,) bool: may the agent drive backwards.
    ``keep_gear`` (n,) of +1, -1 or 0 (none): a hysteresis. A car keeps driving that way
    while the nearest twist that way saves at least KEEP_GEAR_SHARE of what the best twist
    saves (of the cost of standing still) and, where ``push`` (n, 3) is given (the collision
    and obstacle potentials' push, -grad V), does not drive against the push (first order:
    push . twist >= 0); otherwise the other way is taken as without it. Why: near a standoff
    (a neighbour's push against the goal term along the heading) the two ways cost about the
    same and the choice flipped back and forth, each flip a gear change stood out; the cars
    stood while their slots ran on (tests/test_vehicle.py). Without the share, a car pushed
    hard across its heading kept creeping the old way, its corner closing on the neighbour
    to a touch. Within KEEP_GEAR_GAP_M of contact the caller keeps no gear (the first order
    is no guide there: three cars in a knot closed to a touch with the share and the push
    test both kept; the push test holds for the sum of the pushes, not for each).
    """
    u = np.asarray(u, dtype=float)
    c, s = np.cos(heading_rad), np.sin(heading_rad)
    a = c * u[:, 0] + s * u[:, 1]  # along the heading
    b = -s * u[:, 0] + c * u[:, 1]  # across it
    w = u[:, 2]
    n = len(a)
    lev = 0.5 * np.broadcast_to(np.asarray(wheelbase_m, dtype=float), (n,))
    lam2 = np.broadcast_to(np.asarray(heading_weight_m, dtype=float), (n,)) ** 2
    km = np.broadcast_to(np.asarray(max_curvature_1pm, dtype=float), (n,))
    rev = np.broadcast_to(np.asarray(reverse, dtype=bool), (n,))

    def cost(v, om):  # over (n, candidates)
        return (
            (v - a[:, None]) ** 2
            + (om * lev[..., None] - b[:, None]) ** 2
            + lam2[..., None] * (om - w[:, None]) ** 2
        )

    # candidates: the unconstrained minimiser, the four boundary half-rays, the apex
    cand_v = np.zeros((n, 6))
    cand_k = np.zeros((n, 6))
    ok = np.zeros((n, 6), dtype=bool)
    v0 = a
    om0 = (lev * b + lam2 * w) / (lev**2 + lam2)
    feasible = (np.abs(om0) <= km * np.abs(v0)) & ((v0 >= 0) | rev)
    cand_v[:, 0] = v0
    with np.errstate(divide="ignore", invalid="ignore"):
        cand_k[:, 0] = np.where(v0 != 0, om0 / v0, 0.0)
    ok[:, 0] = feasible
    col = 1
    for sign_k in (1.0, -1.0):
        kk = sign_k * km  # omega = kk v on this line
        v_line = (a + kk * lev * b + lam2 * kk * w) / (1.0 + kk**2 * lev**2 + lam2 * kk**2)
        for forward in (True, False):
            v = np.maximum(v_line, 0.0) if forward else np.minimum(v_line, 0.0)
            cand_v[:, col] = v
            cand_k[:, col] = np.where(v != 0, kk, 0.0)
            ok[:, col] = True if forward else rev
            col += 1
    ok[:, 5] = True  # standing still
    j = np.where(ok, cost(cand_v, cand_v * cand_k), np.inf)
    rows = np.arange(n)
    if keep_gear is not None:
        gear = np.broadcast_to(np.asarray(keep_gear, dtype=float), (n,))
        same = np.sign(cand_v) == gear[:, None]
        j_same = np.where(same, j, np.inf)
        kept = np.argmin(j_same, axis=1)
        gain_kept = j[:, 5] - j_same[rows, kept]
        gain_best = j[:, 5] - np.min(j, axis=1)
        keep = (gain_kept > 0) & (gain_kept >= KEEP_GEAR_SHARE * gain_best)
        if push is not None:
            push = np.asarray(push, dtype=float)
            vk, kk = cand_v[rows, kept], cand_k[rows, kept]
            om = vk * kk
            along_push = (
                push[:, 0] * (vk * c - om * lev * s)
                + push[:, 1] * (vk * s + om * lev * c)
                + push[:, 2] * om
            )
            keep &= along_push >= 0
        j = np.where(keep[:, None] & ~same & (cand_v != 0), np.inf, j)
    best = np.argmin(j, axis=1)
    return cand_v[rows, best], cand_k[rows, best]


def turn_about(u, q, q_ref, q_ref_dot, v, kappa, max_curvature_1pm, max_speed_mps):
    """A car that may not reverse and whose nearest twist (v, kappa) stands still though its
    command u does not (what it follows, at q_ref moving at q_ref_dot, is behind it) turns
    about, unless what it follows comes towards it (its velocity has a component towards the
    car at q): full lock towards the side the command points to, at the command's speed
    (within max_speed_mps). Returns (v, kappa), unchanged where the car moves, its command
    is zero or it waits.

    Choice. Standing, such a car waits for ever when what it follows stays behind it: a car
    outside the paper's circle facing outwards, whose slot runs round inside, behind it
    (tests/test_vehicle.py). No smooth law has this case: the nearest twist is continuous,
    and at v = 0 a car cannot turn. A car ahead of a slot that comes along behind it waits
    for it instead (turned about, it drove a loop).
    """
    u = np.asarray(u, dtype=float)
    speed = np.hypot(u[:, 0], u[:, 1])
    away = np.sum((q[:, :2] - q_ref[:, :2]) * q_ref_dot[:, :2], axis=1) <= 0
    stands = (v == 0) & (speed > 0) & away
    if not stands.any():
        return v, kappa
    heading = q[:, 2]
    side = np.cos(heading) * u[:, 1] - np.sin(heading) * u[:, 0]
    v = np.where(stands, np.minimum(speed, max_speed_mps), v)
    kappa = np.where(stands, np.where(side < 0, -1.0, 1.0) * max_curvature_1pm, kappa)
    return v, kappa


def limited_speed(v_now, v_want, h, max_speed, max_accel, max_decel) -> np.ndarray:
    """The rear axle's speed at the end of a sub-step of length h, its speed held within
    max_speed, its change within max_accel (speeding up) and max_decel (slowing down); it
    reaches zero before it changes direction (never through zero within one sub-step)."""
    v_want = np.minimum(np.maximum(v_want, -max_speed), max_speed)
    up = max_accel * h
    down = max_decel * h
    pos, neg = v_now > 0, v_now < 0
    hi = np.where(pos, v_now + up, np.where(neg, np.minimum(v_now + down, 0.0), up))
    lo = np.where(pos, np.maximum(v_now - down, 0.0), np.where(neg, v_now - up, -up))
    return np.minimum(np.maximum(v_want, lo), hi)


PARK_LATERAL_TOL_M = 0.05  # a parked car is done within this of its slot's line ...
PARK_HEADING_TOL_RAD = 0.02  # ... and this of its heading
PARK_REACH = 3.0  # parking starts within this many least turning radii of the slot
PARK_CREEP_MPS = 0.5  # the least speed of a parking car more than 10 cm from where it goes
PARK_LEAST_MPS = 0.05  # ... and its least speed before a change of direction
PARK_CUSP_COST = 0.5  # a change of direction costs as much as this many radii driven
PARK_BLOCKED_RADII = 1.0  # a plan does not back into a neighbour this close behind


FREE_WAY_BAND_M = 0.2  # the free way ahead and behind is this much wider than the car, each side


def free_way_m(q, length_m, width_m, others, skip=None) -> np.ndarray:
    """How far each car (n, its centre pose q, its length and width) can drive straight ahead
    and straight back before its front or its rear meets one of ``others`` (m, 5: x, y,
    heading, length, width): (n, 2) metres, inf where nothing is in the way. ``skip`` (n,)
    names each car's own row of ``others`` (or -1). Measured on 16 points round each other
    rectangle (its corners and three points on each side between them), within a band
    FREE_WAY_BAND_M wider than the car on either side: a planning aid, not a guarantee (the
    guard keeps the cars apart)."""
    q = np.asarray(q, dtype=float)
    others = np.asarray(others, dtype=float).reshape(-1, 5)
    n = len(q)
    if not len(others):
        return np.full((n, 2), np.inf)
    corners = vertices(*others.T)  # (m, 4, 2)
    nxt = np.roll(corners, -1, axis=1)
    w = np.array([0.0, 0.25, 0.5, 0.75])[None, None, :, None]
    pts = (corners[:, :, None, :] * (1 - w) + nxt[:, :, None, :] * w).reshape(len(others), 16, 2)
    c, s = np.cos(q[:, 2])[:, None, None], np.sin(q[:, 2])[:, None, None]
    dx = pts[None, :, :, 0] - q[:, None, None, 0]
    dy = pts[None, :, :, 1] - q[:, None, None, 1]
    along, across = c * dx + s * dy, -s * dx + c * dy  # (n, m, 16)
    half_l = 0.5 * np.asarray(length_m, dtype=float)[:, None, None]
    band = np.abs(across) < 0.5 * np.asarray(width_m, dtype=float)[:, None, None] + FREE_WAY_BAND_M
    if skip is not None:
        band &= np.arange(len(others))[None, :, None] != np.asarray(skip)[:, None, None]
    ahead = np.where(band & (along > -half_l), along - half_l, np.inf)
    behind = np.where(band & (along < half_l), -along - half_l, np.inf)
    free = np.column_stack([ahead.min(axis=(1, 2)), behind.min(axis=(1, 2))])
    return np.maximum(free, 0.0)


def park(
    q,
    q_slot,
    wheelbase_m,
    max_curvature_1pm,
    state,
    gain_1ps,
    max_decel_mps2=np.inf,
    free_m=None,
    look_s=0.05,
):
    """Park car-like agents into standing slots along the shortest way a car can drive there.

    A standing reference cannot be reached by any smooth time-invariant law (Brockett), so
    this one plans (Choice). With the slot's rear axle r_d, its heading phi_d and the car's
    rear axle r, let xi and eta be r - r_d along and across the slot's line,
    psi = phi - phi_d and R = 1 / kappa_max the least turning radius.

    - Not lined up (|eta| >= PARK_LATERAL_TOL_M or |psi| >= PARK_HEADING_TOL_RAD): the car
      drives the first run of the shortest Reeds-Shepp path from its rear axle's pose to the
      slot's (core/reeds_shepp.py: arcs of radius R and straights, forwards and backwards),
      planned again at every call. A receding horizon: the rest of such a path is the best
      path from where the car has got to, so the plan holds as it is driven, and a car the
      potentials pushed aside gets a new one.
      - Shortest in time rather than length: a change of direction costs PARK_CUSP_COST R (a
        gear change stands), and so does setting off against the way the car moves (state).
      - ``free_m`` (n, 2, :func:`free_way_m`): the way behind, with something within
        PARK_BLOCKED_RADII R on it, is blocked; a path backing into it farther than the room
        there is taken only if every path does (the car does not back into the one behind).
      - Speed v = gain d + PARK_CREEP_MPS min(|d| / 0.1, 1) sign d + PARK_LEAST_MPS sign d,
        within what ``max_decel_mps2`` can stop in, d the signed distance left before the
        path's next change of direction: it gets there in finite time and passes it by at
        most PARK_LEAST_MPS times a sub-step, which the next plan drives back.
      - Curvature: the path's mean over the next ``look_s`` seconds of driving at v (the
        longest sub-step), so that a piece of a few millimetres does not steer a whole one.
    - Lined up: it drives along the slot's line to the slot, v = -gain xi (at least
      PARK_CREEP_MPS until 10 cm from it), either way, steering with the vector-field law
      kappa = -sigma (2 / R) (psi - psi_d), psi_d = -sigma atan(eta / R) (sigma the
      direction of motion; linearised per metre driven, eta'' + (2/R) eta' + (2/R^2) eta = 0
      forwards and backwards), which keeps it lined up.

    (Until stop 17 a car drove in along the slot's line with that law from anywhere near
    and, come to its slot not lined up, backed up 2 (R + |eta|), about 5 m, and drove in
    again: a car on its slot 0.64 rad off drove 17 m in 8 s.)

    An agent starts parking within PARK_REACH * R of its slot and goes on until it is twice
    as far; farther agents drive to the slot with the general law. state: (n,) int, 0 not
    parking, 1 forwards, 2 backwards (the caller keeps it between calls). Returns the rear
    axle's wanted speed (n,), its curvature (n,) and the new state (0 where the general law
    drives).
    """
    lev = 0.5 * np.asarray(wheelbase_m, dtype=float)
    km = np.asarray(max_curvature_1pm, dtype=float)
    radius = 1.0 / km
    e = np.column_stack([np.cos(q[:, 2]), np.sin(q[:, 2])])
    ed = np.column_stack([np.cos(q_slot[:, 2]), np.sin(q_slot[:, 2])])
    rear = q[:, :2] - lev[:, None] * e
    rear_d = q_slot[:, :2] - lev[:, None] * ed
    d = rear - rear_d
    xi = d[:, 0] * ed[:, 0] + d[:, 1] * ed[:, 1]
    eta = -d[:, 0] * ed[:, 1] + d[:, 1] * ed[:, 0]
    psi = np.angle(np.exp(1j * (q[:, 2] - q_slot[:, 2])))
    state = np.asarray(state, dtype=int)
    dist = np.hypot(xi, eta)
    reach = dist / (PARK_REACH * radius)
    near = np.where(state > 0, reach < 2.0, reach < 1.0)  # hysteresis: no chatter at the edge
    done = (np.abs(eta) < PARK_LATERAL_TOL_M) & (np.abs(psi) < PARK_HEADING_TOL_RAD)
    plan = near & ~done

    # lined up: along the line to the slot, either way, keeping to the line
    v = -gain_1ps * xi - PARK_CREEP_MPS * np.clip(xi / 0.1, -1.0, 1.0)
    sigma = np.where(v < 0, -1.0, 1.0)
    psi_d = -sigma * np.arctan(eta / radius)
    kappa = np.clip(-sigma * (2.0 / radius) * np.angle(np.exp(1j * (psi - psi_d))), -km, km)
    if plan.any():
        if free_m is not None:
            # the way behind counts as blocked where a neighbour is within PARK_BLOCKED_RADII
            # R on it; the way ahead never does (a car drives up to what is ahead as the
            # potentials let it, as on the general law; blocked ahead too, plans flipped
            # between forwards and backwards as the car turned and a neighbour came into and
            # out of the band ahead of it, and it stood)
            behind = np.asarray(free_m, dtype=float)[:, 1]
            blocked = np.column_stack(
                [np.full(len(behind), np.inf),
                 np.where(behind < PARK_BLOCKED_RADII * radius, behind, np.inf)]
            )  # fmt: skip
        start = np.column_stack([rear[plan], q[plan, 2]])
        goal = np.column_stack([rear_d[plan], q_slot[plan, 2]])
        was = state[plan]
        way = np.where(was == 2, -1.0, np.where(was == 1, 1.0, 0.0))
        lengths, curvatures = shortest(
            start, goal, radius[plan], PARK_CUSP_COST * radius[plan], way,
            None if free_m is None else blocked[plan],
        )  # fmt: skip
        _, run = first_run(lengths, curvatures)
        speed = (
            gain_1ps * np.abs(run)
            + PARK_CREEP_MPS * np.minimum(np.abs(run) / 0.1, 1.0)
            + PARK_LEAST_MPS
        )
        stop = np.sqrt(2.0 * np.broadcast_to(max_decel_mps2, state.shape)[plan] * np.abs(run))
        v[plan] = np.sign(run) * np.minimum(speed, np.maximum(stop, PARK_LEAST_MPS))
        # the curvature over the way the next sub-step drives (at most look_s long)
        kappa[plan] = curvature_ahead(lengths, curvatures, np.abs(v[plan]) * look_s + 1e-3)
    return v, kappa, np.where(near, np.where(v < 0, 2, 1), 0)
