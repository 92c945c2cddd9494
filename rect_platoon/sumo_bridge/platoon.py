"""The plug-in: :class:`Platoon` controls a group of SUMO vehicles as a formation.

A user creates it on their own, already started libsumo or traci connection, says which
vehicles it controls, and calls :meth:`Platoon.step` once after every ``simulationStep`` (or
registers it as a step listener). The headless runner (:mod:`rect_platoon.cosim`) uses the
same object. Each step reads SUMO (:mod:`.conventions`), gathers the obstacles
(:mod:`.obstacles`), applies the road rules to the reference (:mod:`.route`), runs the core,
writes SUMO and records.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import chain

import numpy as np

from ..core.controller import FormationController, warm_up
from ..core.formations import Subset
from ..core.geometry import rect_rect_distance
from ..core.model import Agents, ControlParams, Obstacles
from ..metrics import FormationClock, formation_errors
from ..outcome import COMPLETED, FAILED, finish, one_line, status_of
from ..recording import Recorder, write_summary
from .api import (
    VAR_ANGLE,
    VAR_POSITION,
    StepListener,
    SumoError,
    direct,
    is_libsumo,
    sumo_exceptions,
)
from .conventions import front_to_centre, read_poses, read_sizes, write_poses
from .obstacles import Surroundings
from .route import DEFAULT_WHEELBASE_M, STOP_LINE_MARGIN_M, YieldingReference, net_file

# Choice: how far ahead the road rules look at where long vehicles' bodies will swing, and at
# what spacing (a bus's swing through a bend takes 1-2 s at town speeds)
SWING_HORIZON_S = 3.0
SWING_STEP_S = 0.25

OWNER_PARAMETER = "rect_platoon.platoon"  # a controlled vehicle's SUMO parameter: its platoon
# a SUMO collision between rectangles farther apart than this is an artefact of its lane model
LANE_ONLY_GAP_M = 0.05
HAND_BACK_SPEED_MPS = 3.0  # at the end of the route, behind a car handed back (see _hand_back)


# ----- the plug-in --------------------------------------------------------------------------------
@dataclass
class Event:
    """Something that happened to a controlled vehicle: picked up, dropped, put back."""

    time_s: float
    vehicle_id: str
    what: str

    def __str__(self):
        return f"t = {self.time_s:.2f} s: {self.vehicle_id}: {self.what}"


class Platoon(StepListener):
    """The controller as a plug-in for a running SUMO (libsumo or traci).

    Three ways to use it: call :meth:`step` after each ``simulationStep`` in your loop; or
    register it as a step listener, ``conn.addStepListener(platoon)`` (SUMO's own plug-in
    convention, as simpla does), and SUMO calls it after every ``simulationStep``; either way
    preferably inside ``with Platoon(...) as platoon:``, which closes it (the controlled
    vehicles removed, the recorder closed) however the block ends, an exception included,
    so that the next SUMO run in the same process starts clean.

    Parameters
    ----------
    conn : the ``libsumo`` or ``traci`` module, or a traci connection, already started.
    formation : the formation reference for ``formation.n`` slots, an object with ``n`` and
        ``reference(t)`` (:class:`~rect_platoon.core.formations.Formation`, ``PathFormation``);
        t counts from the first :meth:`step`. Vehicles take the slots in the order they are
        listed (``vehicles``) or first seen (``prefix``, ``vtype``); slot 0 has the highest
        priority. More vehicles than slots are left to SUMO (logged once).
    params : the controller's gains and thresholds.
    vehicles, prefix, vtype : which vehicles to control (exactly one): a list of IDs, an ID
        prefix, or a vType ID. Listed vehicles must be known to SUMO (running or waiting to
        depart), else :class:`SumoError` (``check_known=False`` skips that, for vehicles that
        SUMO loads later); any of them is picked up when it departs.
    comm_range_m, sensing_range_m : R_i and nu_i (one number or one per slot).
    max_speed_mps : per slot; None takes each vehicle's own vType maxSpeed.
    max_turn_rate_radps : per slot; None is no limit (a SUMO vType has no turn-rate limit).
    obstacles : scenario obstacles (static or constant-velocity, in the core's convention);
        they are also added to SUMO as polygons so that sumo-gui shows them.
    polygon_obstacles : whether the polygons in SUMO (from the additional files) are
        obstacles; ``polygon_types`` restricts them to those types.
    recorder : a :class:`~rect_platoon.recording.Recorder` to write trajectories.csv and
        obstacles.csv as the run goes, or None.
    summary_file : with a recorder, write summary.json (:meth:`summary` and how the run
        ended: ``status`` "failed" with the error when the ``with`` block ended in one) into
        its folder when closed, so that ``rect-platoon plot`` and ``report`` read the run as
        any other, its network drawn (``net_file``). The headless runner writes its own
        (False).
    read : how poses are read: "calls" (getPosition, getAngle), "subscriptions" (one result
        per step), or "auto": subscriptions over traci, calls with libsumo (measured faster).
    gather : how persons are read: "context" (a context subscription on a POI the bridge
        moves with the platoon, ``rect_platoon:persons-...``, removed when closed) or "calls"
        (``person.getIDList`` and a getter per person and value); the obstacles are the same
        (see :class:`~rect_platoon.sumo_bridge.obstacles.Surroundings`).
    yield_on_road : for a road-following formation (one with ``set_speed``, a
        :class:`PathFormation`): every slot's reference drives along the route as a car
        (Choice: the paper's reference ignores what is ahead), keeping the road rules of
        :class:`~rect_platoon.sumo_bridge.route.YieldingReference`: its place in the column,
        a safe speed behind what is in its lane (``headway_s``, ``standstill_gap_m``, anything
        within half a vehicle width plus ``lane_margin_m`` of its line), junctions entered
        only when its own link lets it and it can leave them, split and re-form, and a stop
        before the end of the route, where each car is then handed back to SUMO (its route
        set to the rest of the formation's, its speed and lane-change modes restored) to
        arrive. So a platoon queues behind slower traffic and waits for crossing pedestrians
        instead of going round them through the oncoming lane.
    car_like : drive the vehicles as cars (the bicycle model of
        :mod:`rect_platoon.core.vehicle`: no slip, curvature within tan(35 deg) / wheelbase,
        the vType's accel and decel, no reversing; on roads they keep their lane:
        ``Agents.keep_lane``). The wheelbase is the vType's parameter
        ``wheelbase`` if it has one, else 2.7 m (at most 0.9 of the length). Default: on
        roads (``yield_on_road``), yes; off road, the paper's holonomic agents.
    log : called with each :class:`Event` (default: nothing).
    name : this platoon's name (default: one unique in this process). Several platoons may
        run in one simulation, each its own ``Platoon`` (its own formation object and
        recorder folder): each sees the others' vehicles as traffic, and a vehicle is
        controlled by the first that picks it up, which marks it in SUMO (the vehicle
        parameter :data:`OWNER_PARAMETER`); the others leave it alone (logged once).
    """

    def __init__(
        self,
        conn,
        formation,
        params: ControlParams | None = None,
        *,
        vehicles=None,
        prefix: str | None = None,
        vtype: str | None = None,
        comm_range_m=10.0,
        sensing_range_m=10.0,
        max_speed_mps=None,
        max_turn_rate_radps=None,
        obstacles: Obstacles | None = None,
        polygon_obstacles: bool = True,
        polygon_types=None,
        recorder: Recorder | None = None,
        log=None,
        yield_on_road: bool = True,
        headway_s: float = 1.0,
        standstill_gap_m: float = 2.0,
        lane_margin_m: float = 0.5,
        check_known: bool = True,
        read: str = "auto",
        gather: str = "context",
        summary_file: bool = True,
        name: str | None = None,
        car_like: bool | None = None,
    ):
        if sum(x is not None for x in (vehicles, prefix, vtype)) != 1:
            raise ValueError("vehicles, prefix, vtype: expected exactly one of them")
        self.conn = conn
        self.name = name or f"platoon-{id(self):x}"
        self.formation = formation
        self.params = params or ControlParams()
        self.n_slots = formation.n
        self._per_slot = {
            "comm_range_m": np.broadcast_to(np.asarray(comm_range_m, float), (self.n_slots,)),
            "sensing_range_m": np.broadcast_to(np.asarray(sensing_range_m, float), (self.n_slots,)),
            "max_speed_mps": None
            if max_speed_mps is None
            else np.broadcast_to(np.asarray(max_speed_mps, float), (self.n_slots,)),
            "max_turn_rate_radps": np.broadcast_to(
                np.asarray(np.inf if max_turn_rate_radps is None else max_turn_rate_radps, float),
                (self.n_slots,),
            ),
        }
        self.prefix, self.vtype = prefix, vtype
        self.listed = list(vehicles) if vehicles is not None else None
        if self.listed is not None:
            if len(self.listed) > self.n_slots:
                raise ValueError(
                    f"vehicles: {len(self.listed)} listed, the formation has {self.n_slots} slots"
                )
            if check_known:
                self._check_known(self.listed)
        self.recorder = recorder
        self.log = log or (lambda event: None)
        self.errors = sumo_exceptions()
        if read not in ("auto", "calls", "subscriptions"):
            raise ValueError(f"read: expected 'auto', 'calls' or 'subscriptions', got {read!r}")
        # measured (benchmarks/scale.py): over traci's socket a subscription saves a round
        # trip per value; in libsumo the calls are as cheap, and need no bookkeeping
        self._subscribe = read == "subscriptions" or (read == "auto" and not is_libsumo(conn))
        self.yield_on_road = yield_on_road and hasattr(formation, "set_speed")
        self.road = YieldingReference(formation, headway_s, standstill_gap_m, lane_margin_m)
        self.car_like = self.yield_on_road if car_like is None else bool(car_like)
        self._accel: dict[str, float] = {}
        self._decel: dict[str, float] = {}
        self._speed_at_pick_up: dict[str, float] = {}
        self._wheelbase: dict[str, float] = {}
        self.handed_back: list[str] = []
        self._edges: list[tuple[float, str]] | None = None  # see _route_edges
        self._slot_of: dict[str, int] = {}
        self._read_q: tuple[list[str], np.ndarray] = ([], np.zeros((0, 3)))
        self._prev_read: tuple[list[str], np.ndarray] = ([], np.zeros((0, 3)))

        self.ids: list[str] = []  # controlled now, in slot order
        self._controlled: set[str] = set()
        self.slots: list[int] = []
        self.length_m = np.zeros(0)
        self.width_m = np.zeros(0)
        self._limits: dict[str, float] = {}
        self.controller: FormationController | None = None
        self.events: list[Event] = []
        self.dropped: set[str] = set()
        self._over: set[str] = set()
        self._not_wanted: set[str] = set()
        self._last_q: tuple[list[str], np.ndarray] = ([], np.zeros((0, 3)))
        self.t0: float | None = None
        self.t = 0.0
        self.steps = 0
        self.substeps = 0
        self.clock = FormationClock()
        self.min_agent_gap_m = np.inf
        self.min_obstacle_gap_m = np.inf
        self.sumo_collisions: dict[tuple[str, str], dict] = {}
        self.sumo_lane_only_collisions: dict[tuple[str, str], dict] = {}
        self.background_collisions: set[tuple[str, str]] = set()  # among other traffic only
        self.obstacles_seen: dict[tuple[str, str], str] = {}
        self.last_command = None
        self.net_file = net_file(conn)  # for the summary: plots draw the network
        self.summary_file = summary_file
        self._ending: tuple[str, str | None] = (COMPLETED, None)
        self._summary_written = False
        self.surroundings = Surroundings(
            conn,
            obstacles if obstacles is not None else Obstacles(),
            polygon_obstacles,
            polygon_types,
            read=gather,
        )
        # numba's kernels load on their first call, 170-370 ms once a process: here, before
        # the user's loop, rather than in the first step
        warm_up(self.params)

    # ----- set-up -------------------------------------------------------------------------
    def _check_known(self, ids):
        known = set(self.conn.vehicle.getIDList()) | set(self.conn.simulation.getPendingVehicles())
        known |= set(self.conn.simulation.getLoadedIDList())
        unknown = [v for v in ids if v not in known]
        if unknown:
            raise SumoError(f"vehicles: unknown vehicle ID {unknown[0]!r} (not in the simulation)")

    # ----- the step -----------------------------------------------------------------------
    def step(self, t=0) -> bool:
        """One control step: read, gather, control, write. Call it after simulationStep (as a
        step listener SUMO does, with its ``t``, which is not needed: the time is SUMO's).
        Returns True: a step listener stays registered."""
        self._step()
        return True

    def __enter__(self) -> "Platoon":
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        """Close however the block ends; an exception goes on to the caller (and, with a
        recorder, the summary says how the block ended)."""
        if exc is not None:
            status = status_of(exc)
            self._ending = (status, one_line(exc) if status == FAILED else None)
        try:
            if self.recorder is not None:
                self.recorder.close()
        finally:
            try:
                self.close()
            except self.errors:  # SUMO is gone already: nothing is left to remove
                pass
        return False

    def _step(self) -> None:
        conn = self.conn
        now = float(conn.simulation.getTime())
        dt = float(conn.simulation.getDeltaT())
        if self.t0 is None:
            self.t0 = now
        t = now - self.t0
        self.t = t
        self._collect_collisions(now)
        present = set(conn.vehicle.getIDList())
        self._pick_up(present, t)
        q = self._read_controlled(present, t)
        if not self.ids:
            self.steps += 1
            return
        if self.yield_on_road:
            read = (list(self.ids), q)
            self._hand_back(t, q, dt)
            self._prev_read, self._read_q = self._read_q, read
            if len(self.ids) < len(read[0]):
                q = q[[read[0].index(v) for v in self.ids]]
            if not self.ids:
                self.steps += 1
                return
        obstacles = self._gather(present, q, t)
        if self.yield_on_road:
            self._regulate_reference(t, dt, obstacles, q)
        cmd_q, substeps, first = self._control(t, q, dt, obstacles)
        self.substeps += substeps
        self.steps += 1
        self._observe(t, q, first, obstacles)
        failed = write_poses(conn, self.ids, cmd_q, self.length_m, self.errors)
        self._last_q = (list(self.ids), cmd_q)  # where each was sent, for the put-back
        for vid in failed:
            self._drop(vid, t, "removed from the simulation")

    def _collect_collisions(self, now):
        """SUMO's collisions this step that involve one of this platoon's vehicles, each
        (collider, victim) pair once (the others, among other traffic only, are counted in
        ``background_collisions``). SUMO checks on its own lane model: a car placed with
        moveToXY is mapped onto a lane, and two cars mapped onto one (internal) lane "collide"
        once their extents along it overlap, however far apart they are across it
        (SUMO_NOTES). A collision between two vehicles whose rectangles (SUMO's own poses now)
        are more than :data:`LANE_ONLY_GAP_M` apart is kept apart, in
        ``sumo_lane_only_collisions`` with that gap; the others are collisions."""
        for c in self.conn.simulation.getCollisions():
            key = (c.collider, c.victim)
            if not self._ours(c.collider) and not self._ours(c.victim):
                self.background_collisions.add(key)
                continue
            if key in self.sumo_collisions or key in self.sumo_lane_only_collisions:
                continue
            row = {
                "time_s": now,
                "collider": c.collider,
                "victim": c.victim,
                "type": c.type,
                "lane": c.lane,
            }
            gap = self._rectangle_gap(c.collider, c.victim)
            if gap is not None and gap > LANE_ONLY_GAP_M:
                self.sumo_lane_only_collisions[key] = {**row, "gap_m": gap}
            else:
                self.sumo_collisions[key] = {**row, "gap_m": gap}

    def _ours(self, vid) -> bool:
        """Is (or was) ``vid`` a vehicle this platoon controls?"""
        return vid in self._controlled or vid in self.dropped

    def _rectangle_gap(self, a, b) -> float | None:
        """The distance between two vehicles' rectangles as SUMO has them now (None when one
        is not a vehicle SUMO still has)."""
        try:
            q = read_poses(self.conn, [a, b])
            length, width = read_sizes(self.conn, [a, b])
        except self.errors:
            return None
        d = rect_rect_distance(*q[0], length[0], width[0], *q[1], length[1], width[1])
        return float(d.dist)

    def _wanted(self, vid) -> bool:
        if vid in self.dropped or vid in self._controlled or vid in self._not_wanted:
            return False
        if self.listed is not None:
            ok = vid in self.listed
        elif self.prefix is not None:
            ok = vid.startswith(self.prefix)
        else:
            ok = self.conn.vehicle.getTypeID(vid) == self.vtype
        if not ok:
            self._not_wanted.add(vid)
        return ok

    def _pick_up(self, present, t):
        """Take control of the vehicles that have departed (new ones take free slots)."""
        fresh = present - self._controlled - self._not_wanted - self.dropped
        new = [v for v in sorted(fresh) if self._wanted(v)]
        if self.listed is not None:
            new.sort(key=self.listed.index)
        if not new:
            return
        conn = self.conn
        free = [s for s in range(self.n_slots) if s not in self.slots]
        old_ids, old_slots = list(self.ids), list(self.slots)
        for vid in new:
            owner = conn.vehicle.getParameter(vid, OWNER_PARAMETER)
            if owner and owner != self.name:
                self._not_wanted.add(vid)
                self._event(t, vid, f"not controlled: platoon {owner!r} controls it")
                continue
            if self.listed is not None:
                slot = self.listed.index(vid)
            elif free:
                slot = free.pop(0)
            else:
                if vid not in self._over:
                    self._over.add(vid)
                    self._event(t, vid, "not controlled: every formation slot is taken")
                continue
            if conn.vehicle.isStoppedParking(vid):
                continue  # moveToXY is ignored while parking: take it when it drives
            conn.vehicle.setParameter(vid, OWNER_PARAMETER, self.name)
            conn.vehicle.setSpeedMode(vid, 0)
            conn.vehicle.setLaneChangeMode(vid, 0)
            if self._subscribe:
                conn.vehicle.subscribe(vid, (VAR_POSITION, VAR_ANGLE))
            self._limits[vid] = float(conn.vehicle.getMaxSpeed(vid))
            self._accel[vid] = float(conn.vehicle.getAccel(vid))
            self._decel[vid] = float(conn.vehicle.getDecel(vid))
            self._speed_at_pick_up[vid] = max(float(conn.vehicle.getSpeed(vid)), 0.0)
            self._wheelbase[vid] = self._wheelbase_of(vid)
            if self.yield_on_road:
                self._end_at_stop(vid, t)
            self.ids.append(vid)
            self.slots.append(slot)
            self._event(t, vid, f"picked up (slot {slot})")
        self._rebuild(old_ids, old_slots)

    def _end_at_stop(self, vid, t) -> None:
        """A vehicle with a stop on the formation's route (a parking area, a bus stop, a
        stop on the lane): the column's route ends before it (its front
        :data:`STOP_LINE_MARGIN_M` before the stop's start), where the cars are handed back to
        SUMO to drive on to their stops. (Measured before this: moved through a parking area,
        the cars counted as parked there in SUMO while the platoon drove them on to the end
        of the lane, where SUMO then kept them standing on the lane.)"""
        f = self.formation
        starts = {}
        for arc, edge in self._route_edges():
            starts.setdefault(edge, arc)
        for stop in self.conn.vehicle.getStops(vid):
            edge = stop.lane.rpartition("_")[0]
            if edge not in starts:
                continue
            end = starts[edge] + float(stop.startPos) - STOP_LINE_MARGIN_M
            if end > f.arcs_m(t)[0].max() and end < self.road.end_m:
                self.road.end_m = end
                where = stop.stoppingPlaceID or "on the lane"
                self._event(
                    t,
                    vid,
                    f"the column ends before its stop at {stop.lane} {stop.startPos:.1f} m "
                    f"({where})",
                )
            break  # its next stop only

    def _route_edges(self) -> list[tuple[float, str]]:
        """The formation's route as (arc where it starts, edge) of its normal lanes, in order
        (cached: the route does not change)."""
        if self._edges is None:
            self._edges = [
                (arc, lane.rpartition("_")[0])
                for arc, lane, _ in getattr(self.formation, "lanes", ())
                if not lane.startswith(":")
            ]
        return self._edges

    def _rebuild(self, old_ids, old_slots):
        """A new controller for the vehicles now controlled, carrying over Algorithm 1 state."""
        order = np.argsort(self.slots, kind="stable")
        self.ids = [self.ids[k] for k in order]
        self.slots = [self.slots[k] for k in order]
        self._controlled = set(self.ids)
        if self.ids == old_ids:
            return
        if not self.ids:
            self.controller = None
            return
        length, width = read_sizes(self.conn, self.ids)
        slots = np.asarray(self.slots)
        ps = self._per_slot
        speed = (
            np.array([self._limits[v] for v in self.ids])
            if ps["max_speed_mps"] is None
            else ps["max_speed_mps"][slots]
        )
        car = {}
        if self.car_like:
            car = dict(
                model="bicycle",
                wheelbase_m=np.minimum([self._wheelbase[v] for v in self.ids], 0.9 * length),
                max_accel_mps2=[self._accel[v] for v in self.ids],
                max_decel_mps2=[self._decel[v] for v in self.ids],
                reverse=False,
                keep_lane=self.yield_on_road,
            )
        agents = Agents(
            length,
            width,
            comm_range_m=ps["comm_range_m"][slots],
            sensing_range_m=ps["sensing_range_m"][slots],
            max_speed_mps=speed,
            max_turn_rate_radps=ps["max_turn_rate_radps"][slots],
            **car,
        )
        if self.car_like and hasattr(self.formation, "axle_ahead_m"):
            # a car's reference runs its rear axle along the road (see PathFormation)
            self.formation.set_axle_ahead(self.t, slots, 0.5 * agents.wheelbase_m)
        formation = Subset(self.formation, tuple(int(s) for s in slots))
        old_of_new = [old_ids.index(v) if v in old_ids else -1 for v in self.ids]
        if self.controller is None:
            self.controller = FormationController(self.params, agents, formation)
        else:
            self.controller = self.controller.with_agents(agents, formation, old_of_new)
        self.length_m, self.width_m = length, width

    def _wheelbase_of(self, vid) -> float:
        """The vType's ``wheelbase`` parameter, else :data:`DEFAULT_WHEELBASE_M`."""
        vtype = self.conn.vehicle.getTypeID(vid)
        text = self.conn.vehicletype.getParameter(vtype, "wheelbase")
        try:
            value = float(text)
        except ValueError:
            return DEFAULT_WHEELBASE_M
        if not (np.isfinite(value) and value > 0):
            raise SumoError(f"vType {vtype!r}: wheelbase: expected a positive length, got {text!r}")
        return value

    def _read_controlled(self, present, t) -> np.ndarray:
        """Centre poses of the controlled vehicles; drops the ones SUMO no longer has."""
        conn = self.conn
        n = len(self.ids)
        front: list = [(0.0, 0.0)] * n
        angle: list = [0.0] * n
        put_back = np.zeros(n, dtype=bool)
        gone = []
        results = conn.vehicle.getAllSubscriptionResults() if self._subscribe else None
        get_position, get_angle = direct(conn.vehicle.getPosition), direct(conn.vehicle.getAngle)
        missing = []
        if results is None and present.issuperset(self.ids):  # the usual case, at C speed
            front = np.fromiter(chain.from_iterable(map(get_position, self.ids)), float, 2 * n)
            angle = np.fromiter(map(get_angle, self.ids), float, n)
        else:
            results = results or {}
            for k, vid in enumerate(self.ids):
                if vid not in present:
                    missing.append(k)
                elif vid in results:
                    front[k], angle[k] = results[vid][VAR_POSITION], results[vid][VAR_ANGLE]
                else:
                    front[k], angle[k] = get_position(vid), get_angle(vid)
        for k in missing:
            vid = self.ids[k]
            try:
                get_position(vid)  # raises if SUMO no longer has it
                # off-road and not moved in the last step (the user's loop skipped us): SUMO
                # parks it out of the network until the next move. Put it back.
                if vid not in self._last_q[0]:
                    raise self.errors[0](f"Vehicle '{vid}' is not in the network")
                put_back[k] = True
                self._event(t, vid, "was not moved for a step; put back where it was")
            except self.errors:
                gone.append(vid)
        front, angle = np.array(front, dtype=float).reshape(n, 2), np.array(angle, dtype=float)
        x, y, h = front_to_centre(front[:, 0], front[:, 1], angle, self.length_m)
        q = np.column_stack([x, y, h])
        for k in np.flatnonzero(put_back):
            last_ids, last_q = self._last_q
            q[k] = last_q[last_ids.index(self.ids[k])]
        if gone:
            keep = [k for k, v in enumerate(self.ids) if v not in gone]
            for vid in gone:
                self._drop(vid, t, "left the simulation (arrived or removed)", rebuild=False)
            old_ids, old_slots = list(self.ids), list(self.slots)
            self.ids = [old_ids[k] for k in keep]
            self.slots = [old_slots[k] for k in keep]
            q = q[keep]
            self._rebuild(old_ids, old_slots)
        return q

    def _drop(self, vid, t, why, rebuild=True):
        self.dropped.add(vid)
        self._event(t, vid, f"dropped: {why}")
        if rebuild and vid in self.ids:
            old_ids, old_slots = list(self.ids), list(self.slots)
            k = self.ids.index(vid)
            del self.ids[k], self.slots[k]
            self._rebuild(old_ids, old_slots)

    def _event(self, t, vid, what):
        e = Event(t, vid, what)
        self.events.append(e)
        self.log(e)

    # ----- obstacles and the road ---------------------------------------------------------
    def _gather(self, present, q, t) -> Obstacles:
        """Everything an agent may sense (see :class:`.obstacles.Surroundings`), noted in
        ``obstacles_seen``."""
        reach = self.controller.agents.sensing_range_m
        if self.yield_on_road:  # the road rules look farther ahead than the agents sense
            look = self.road.lookahead_m(float(self.length_m.max()), self._least("_decel"))
            reach = np.maximum(reach, look + self.length_m)
        obstacles = self.surroundings.gather(present - self._controlled, q, reach, t)
        for key in obstacles.rect_keys + obstacles.circle_keys:
            self.obstacles_seen.setdefault(key, key[0])
        return obstacles

    def _least(self, name) -> float:
        return min(getattr(self, name)[v] for v in self.ids)

    def _regulate_reference(self, t, dt, obstacles: Obstacles, q) -> None:
        """The road-following reference keeps the road rules (see yield_on_road)."""
        before_ids, before_q = self._prev_read  # the cars' speeds over the last step
        speed = [
            np.hypot(*(q[k, :2] - before_q[before_ids.index(v), :2])) / dt
            if v in before_ids and dt > 0
            else 0.0
            for k, v in enumerate(self.ids)
        ]
        events = self.road.regulate(
            self.conn,
            t,
            dt,
            obstacles,
            self.slots,
            self.length_m,
            self.width_m,
            [self._accel[v] for v in self.ids],
            [self._decel[v] for v in self.ids],
            self.controller.agents.max_speed_mps,
            [self._speed_at_pick_up[v] for v in self.ids],
            self._controlled,
            q,
            speed,
            self.surroundings.swings(obstacles, SWING_HORIZON_S, SWING_STEP_S),
        )
        for slot, what in events:
            self._event(t, self.ids[self.slots.index(slot)], what)

    def _hand_back(self, t, q, dt) -> None:
        """At the end of the route each car goes back to SUMO (its route the rest of the
        formation's from the edge it is on, SUMO's default speed and lane-change modes) to
        arrive: the foremost of a column once it stands at the end, each car behind a car
        handed back once its reference is slower than :data:`HAND_BACK_SPEED_MPS` (SUMO's
        driver then follows the car ahead as it does any). A car inside a junction waits until
        it is on a road."""
        f = self.formation
        edges = [edge for _, edge in self._route_edges()]
        if not edges:
            return
        s, v = f.arcs_m(t)
        before_ids, before_q = self._read_q  # the poses read a step ago
        handed_slots = [self._slot_of[h] for h in self.handed_back]
        still = set(self.slots)
        done = []
        for k in np.argsort([-f.offsets[slot, 0] for slot in self.slots], kind="stable"):
            vid, slot = self.ids[k], self.slots[k]
            x, y = f.offsets[slot, :2]
            in_column = lambda other: (  # noqa: E731
                f.offsets[other, 0] > x and abs(f.offsets[other, 1] - y) < self.width_m[k]
            )
            if any(in_column(other) for other in still):
                continue  # a controlled car ahead of it: it goes first
            if any(in_column(h) for h in handed_slots):
                if v[slot] > HAND_BACK_SPEED_MPS:
                    continue
            else:
                front = s[slot] + f.axle_ahead_m[slot] + self.length_m[k] / 2
                if self.road.end_m - front > 1.5 or v[slot] > 0.05 or vid not in before_ids:
                    continue
                if np.hypot(*(q[k, :2] - before_q[before_ids.index(vid), :2])) > 0.3 * dt:
                    continue  # still moving
            road = self.conn.vehicle.getRoadID(vid)
            if road not in edges:
                continue  # in a junction (or off the road): not yet
            conn = self.conn
            conn.vehicle.setRoute(vid, edges[edges.index(road) :])
            conn.vehicle.setSpeedMode(vid, 31)
            conn.vehicle.setLaneChangeMode(vid, 1621)
            if self._subscribe:
                conn.vehicle.unsubscribe(vid)
            done.append(vid)
            still.discard(slot)
            handed_slots.append(slot)
        for vid in done:
            self._slot_of[vid] = self.slots[self.ids.index(vid)]
            self.handed_back.append(vid)
            self._drop(vid, t, "handed back to SUMO at the end of the route")

    @property
    def reference_speed_mps(self) -> float:
        return self.road.speed_mps

    @property
    def reference_held_s(self) -> float:
        """Time the road reference ran below its speed."""
        return self.road.held_s

    # ----- control and records ------------------------------------------------------------
    def _control(self, t, q, dt, obstacles):
        ctl = self.controller
        first = ctl.command(t, q, obstacles)
        q_new, _, substeps = ctl.step(t, q, dt, obstacles, first=first)
        return q_new, substeps, first

    def _observe(self, t, q, cmd, obstacles):
        agents = self.controller.agents
        agent_gap, obstacle_gap = cmd.agent_gap_m, cmd.obstacle_gap_m
        self.min_agent_gap_m = min(self.min_agent_gap_m, float(agent_gap.min(initial=np.inf)))
        self.min_obstacle_gap_m = min(
            self.min_obstacle_gap_m, float(obstacle_gap.min(initial=np.inf))
        )
        if len(self.ids) == self.n_slots:
            self.clock.update(t, q, cmd.q_formation)
        else:
            self.clock.formed_since = None
        self.last_command = cmd
        self.last_q = q
        if self.recorder is not None:
            self.recorder.record_command(t, q, agents, cmd, obstacles, agent_ids=self.ids)

    def close(self) -> None:
        """Remove the controlled vehicles from SUMO (one simulationStep makes it take effect);
        call it before closing the connection.

        Measured with libsumo 1.28: closing while a vehicle is off-road (moved by moveToXY
        with keepRoute=2 away from every lane) and then starting SUMO again in the same process
        segfaults in the new run's first simulationStep. Removing them first avoids it.
        With a recorder (and ``summary_file``) summary.json is written first.
        """
        if self.recorder is not None and self.summary_file and not self._summary_written:
            self._summary_written = True
            write_summary(self.recorder.out_dir, finish(self.summary(), *self._ending))
        for vid in self.ids:
            try:
                if self._subscribe:
                    self.conn.vehicle.unsubscribe(vid)
                self.conn.vehicle.remove(vid)
            except self.errors:
                pass
        self.surroundings.close()
        self.conn.simulationStep()
        self.ids, self.slots, self._controlled = [], [], set()
        self.controller = None

    def summary(self) -> dict:
        """The run's figures in the schema of the kinematic backend, plus SUMO's own."""
        out = {
            "backend": "sumo",
            "platoon": self.name,
            "net_file": self.net_file,  # the network SUMO loaded
            "n_agents": self.n_slots,
            "controlled_at_end": list(self.ids),
            "steps": self.steps,
            "substeps": self.substeps,
            "end_time_s": self.t,
            "sumo_start_time_s": self.t0,  # SUMO's clock at t = 0 of the records
            "formation_time_s": self.clock.formed_since,
            "min_agent_gap_m": _finite(self.min_agent_gap_m),
            "min_obstacle_gap_m": _finite(self.min_obstacle_gap_m),
            "sumo_collision_count": len(self.sumo_collisions),
            "sumo_collisions": list(self.sumo_collisions.values()),
            "sumo_lane_only_collisions": list(self.sumo_lane_only_collisions.values()),
            "sumo_background_collision_count": len(self.background_collisions),
            "events": [str(e) for e in self.events],
            "vehicles_lost": sorted(self.dropped - set(self.handed_back)),
            "obstacles_seen": _count(self.obstacles_seen.values()),
            "reference_held_s": self.reference_held_s,
            # the road rules (YieldingReference): splits and re-joins of the column, harder
            # braking than a vType's decel that a safe speed forced on a reference, and the
            # cars handed back to SUMO at the end of the route
            "splits": self.road.splits,
            "rejoins": self.road.rejoins,
            "reference_forced_brakings": self.road.forced_brakings,
            "handed_back": list(self.handed_back),
        }
        if self.last_command is not None and self.ids:
            pos, head = formation_errors(self.last_q, self.last_command.q_formation)
            out["final_max_position_error_m"] = float(pos.max())
            out["final_max_heading_error_rad"] = float(head.max())
            out["final_position_errors_m"] = {v: float(p) for v, p in zip(self.ids, pos)}
        return out


def _finite(v: float):
    return v if np.isfinite(v) else None


def _count(values) -> dict:
    out: dict[str, int] = {}
    for v in values:
        out[v] = out.get(v, 0) + 1
    return out
