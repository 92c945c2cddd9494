"""Traffic benchmark: the platoon against SUMO's own drivers on SUMO's shipped example networks.

    python benchmarks/traffic.py [--smoke] [--out DIR]

(``--smoke``: one network, about 10 s of simulation, to check that the script runs;
tests/test_benchmarks.py.) A full run writes benchmarks/traffic_results.json.

For each network (SUMO's own game scenarios in the eclipse-sumo wheel, ``tools/game/``, run
from their .sumocfg with their own networks, signal programs and traffic) two runs are made,
identical up to the moment four cars depart in a column on a route through signalised
junctions (same seed, same inputs, same added parked cars and pedestrians):

* **sumo**: the four cars are driven by SUMO itself (Krauss, its junction and signal logic);
* **platoon**: the four cars are taken by :class:`rect_platoon.sumo_bridge.Platoon`, a column
  of four at 8 m/s along the route (``path_formation_for``), in a plain user loop as
  docs/sumo.md shows.

Each run goes in its own Python process (libsumo runs one simulation per process, and a crash
in one run must not end the benchmark: that row is reported failed with its one-line error).
Both runs sample the same things with TraCI after every step, into a run folder in the
project's format (``observed/``: trajectories.csv of the four cars' rectangles from SUMO's
poses, obstacles.csv of every other vehicle and person within 40 m of one of them), and every
figure is computed from those folders by one code path for both runs. Definitions:

distance made (m)
    progress along the route's centre line (``route_path``, the route's lane through SUMO's
    internal lanes) of each car's centre from its departure to the end (or its arrival),
    projected onto the line within a window round the last projection (so a route passing
    near itself cannot jump); leader = car 0, last = car 3.
junction standing (vehicle-s)
    the sum, over the four cars and the recorded steps, of the step length where the car moved
    less than 0.1 m/s (its centre's displacement over the step) and its front bumper (SUMO's
    position) lies inside the shape of a junction (``junction.getShape``). For a SUMO-driven
    car that is the same as being on an internal lane (SUMO puts a car on the junction's lane
    once its front is on it); the sumo run counts both, as a check.
collisions
    SUMO's ``simulation.getCollisions()`` each step, with ``--collision.action warn
    --collision.mingap-factor 0 --collision.check-junctions`` (physical overlap on lanes and
    in junctions, the project runner's options); each (collider, victim) pair counted once,
    as "controlled" when one of the four cars is in it, else "background".
emergency braking caused (events)
    a SUMO-driven vehicle other than the four decelerating harder than its vType's ``decel``
    (``vehicle.getAcceleration`` < -decel) with one of the four as its leader
    (``vehicle.getLeader`` within 100 m) at that step; a run of consecutive such steps of one
    vehicle is one event. SUMO's own "performs emergency braking" warnings (decel beyond the
    vType's emergencyDecel) are counted too, and attributed the same way.
splits, re-joins
    the column is split between cars k and k+1 when their distance along the route exceeds
    30 m (three spacings), re-joined when it is back under 15 m; counted over the 3 pairs.
slip, reversing, turns on the spot
    :func:`rect_platoon.analysis.measures.car_motion` on the observed rectangles (rear axle
    0.3 of the length behind the centre, the bicycle model's default wheelbase 0.6 L).
own decel max (m/s^2), own emergency warnings
    the four cars' own hardest braking, from their mean speed along the route over 0.5 s
    windows (the same for both runs), and SUMO's "performs emergency braking" warnings on the four
    themselves (SUMO's view of a moved car's speed).
least gaps (m)
    an independent shapely check over the observed rectangles: least distance between two of
    the four cars, and between one of them and any other vehicle (a rectangle) or person (a
    circle of radius hypot(length, width) / 2 round its centre); -1 = overlap.

What is added to each scenario, the same in both runs (an extra route file in a temporary
folder and TraCI calls): a vType ``platoon_car`` (4.5 m x 1.8 m, maxSpeed 10 m/s; in the sumo
run the four cars' maxSpeed is set to 8 m/s, the platoon's reference speed), the four cars
(departing at ``warmup_s`` on the route's first edge, 10 m apart, speed 0), two cars parked
(``<stop parking="true">``) on the right lane of two edges of the route, and pedestrians: at
the route's junctions that have crossings, persons walking across the route there (one every
6 s); on networks without sidewalks or crossings, one person on each of the route's second to
fourth edge walking along it on the road, facing the traffic, setting off at the end of the
warm-up. Signals left by the game on its "manual" program (phases of 10000 s that
the player switches) are put on the network's own cycling program in both runs.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "traffic_results.json"
SEED = 42
N_CARS = 4
SPACING_M = 10.0
SPEED_MPS = 8.0  # the platoon's reference speed; the SUMO-driven cars' maxSpeed
CAR_MAX_SPEED_MPS = 10.0  # the vType's: the controller's limit in the platoon run
CAR_LENGTH_M, CAR_WIDTH_M = 4.5, 1.8
SEEN_RANGE_M = 40.0
STAND_MPS = 0.1
SPLIT_M, REJOIN_M = 3 * SPACING_M, 1.5 * SPACING_M
CAR_IDS = tuple(f"platoon.{k}" for k in range(N_CARS))
COLLISION_ARGS = [
    "--collision.action", "warn", "--collision.mingap-factor", "0",
    "--collision.check-junctions", "--time-to-teleport", "-1",
]  # fmt: skip


@dataclass(frozen=True)
class Network:
    """One of SUMO's shipped scenarios and the route the four cars take through it."""

    name: str
    config: str  # relative to $SUMO_HOME/tools/game
    from_edge: str
    to_edge: str
    duration_s: float  # measured from the moment the four cars have all departed
    warmup_s: float = 60.0  # the scenario's own traffic fills the network first


NETWORKS = (
    Network("grid6", "grid6.sumocfg", "gneE28", "gneE29", duration_s=120.0),
    Network("square", "square.sumocfg", "left0A0", "B1top1", duration_s=120.0),
    Network("fkk_in", "fkk_in.sumocfg", "737320747#4", "726514449", duration_s=80.0),
)


# ----- the scenario: SUMO's config plus what we add ------------------------------------------
def game_dir() -> Path:
    import sumo

    return Path(sumo.SUMO_HOME) / "tools" / "game"


def config_inputs(cfg: Path) -> tuple[list[str], list[str], list[tuple[str, str]]]:
    """The config's route files and additional files (absolute), without the game's
    input_additional.add.xml (its outputs would be written into the installed folder), and its
    output options (redirected by the caller)."""
    root = ET.parse(cfg).getroot()

    def files(tag):
        el = root.find(f"input/{tag}")
        if el is None:
            return []
        return [str((cfg.parent / v.strip()).resolve()) for v in el.get("value").split(",")]

    adds = [a for a in files("additional-files") if not a.endswith("input_additional.add.xml")]
    outputs = [(el.tag, el.get("value")) for el in root.findall("output/*")]
    outputs = [(k, v) for k, v in outputs if k.endswith("-output")]
    return files("route-files"), adds, outputs


def sumo_args(net: Network, tmp: Path, extra_routes: Path | None) -> list[str]:
    cfg = game_dir() / net.config
    routes, adds, outputs = config_inputs(cfg)
    args = ["-c", str(cfg), "--seed", str(SEED), *COLLISION_ARGS, "--no-step-log"]
    args += ["--error-log", str(tmp / "warnings.txt")]
    if extra_routes is not None:
        routes = [*routes, str(extra_routes)]
    if routes:
        args += ["--route-files", ",".join(routes)]
    if adds:
        args += ["--additional-files", ",".join(adds)]
    for key, value in outputs:
        args += [f"--{key}", str(tmp / Path(value).name)]
    return args


def cycling_programs(conn) -> dict[str, str]:
    """The game's 'manual' signal programs (phases the player switches, 10000 s each) put on
    the network's own cycling program: {tls: program}. Applied in both runs."""
    out = {}
    for tls in conn.trafficlight.getIDList():
        logics = conn.trafficlight.getAllProgramLogics(tls)
        cycle = {lg.programID: sum(p.duration for p in lg.phases) for lg in logics}
        if cycle.get(conn.trafficlight.getProgram(tls), 0) < 1000:
            continue
        short = [p for p, c in sorted(cycle.items()) if c < 1000]
        if short:
            out[tls] = "0" if "0" in short else short[0]
            conn.trafficlight.setProgram(tls, out[tls])
    return out


def plan_route(conn, net: Network) -> dict:
    """The four cars' route (SUMO's findRoute), the lane they depart on, its signalised and
    crossing junctions, and where the parked cars and pedestrians go."""
    r = conn.simulation.findRoute(net.from_edge, net.to_edge, vType="platoon_car")
    edges = list(r.edges)
    if not edges:
        raise RuntimeError(f"{net.name}: no route from {net.from_edge} to {net.to_edge}")
    signalised = set()
    for tls in conn.trafficlight.getIDList():
        for link in conn.trafficlight.getControlledLinks(tls):
            for from_lane, _, _ in link:
                signalised.add(conn.edge.getToJunction(conn.lane.getEdgeID(from_lane)))
    nodes = [conn.edge.getToJunction(e) for e in edges[:-1]]
    crossings: dict[str, list[str]] = {}
    for e in conn.edge.getIDList():
        m = re.fullmatch(r":(.+)_c\d+", e)
        if m:
            crossings.setdefault(m.group(1), []).append(e)
    first = edges[0]
    lane = None
    for k in range(conn.edge.getLaneNumber(first)):  # the rightmost car lane that goes on
        links = conn.lane.getLinks(f"{first}_{k}")
        if car_lane(conn, f"{first}_{k}") and any(x[0].startswith(f"{edges[1]}_") for x in links):
            lane = k
            break
    if lane is None:
        raise RuntimeError(f"{net.name}: no car lane of {first} leads to {edges[1]}")
    return {
        "edges": edges,
        "length_m": float(r.length),
        "lane": lane,
        "signalised_junctions": [j for j in nodes if j in signalised],
        "crossing_junctions": [j for j in nodes if j in crossings],
    }


def car_lane(conn, lane) -> bool:
    allowed = conn.lane.getAllowed(lane)
    return ("passenger" in allowed or not allowed) and "passenger" not in conn.lane.getDisallowed(
        lane
    )


def right_car_lane(conn, edge) -> str:
    """The rightmost lane of an edge that cars may use (lane 0 may be a sidewalk)."""
    for k in range(conn.edge.getLaneNumber(edge)):
        if car_lane(conn, f"{edge}_{k}"):
            return f"{edge}_{k}"
    return f"{edge}_0"


def walks_across(conn, j, e_in, e_out) -> list[tuple[str, float, str, float]]:
    """Walks from the edge next to the route's outgoing arm on one side of the path to the one
    next to it on the other side, both ways: (from edge, pos, to edge, pos) near junction j."""
    cx, cy = conn.junction.getPosition(j)

    def arm(e):  # the edge's bearing from the junction's centre, and its position near j
        lane = f"{e}_0"
        shape = conn.lane.getShape(lane)
        at_j = conn.edge.getToJunction(e) == j
        x, y = shape[-1] if at_j else shape[0]
        pos = conn.lane.getLength(lane) - 1.0 if at_j else 1.0
        return math.atan2(y - cy, x - cx), pos

    def walkable(e):
        return any("pedestrian" in conn.lane.getAllowed(f"{e}_{k}")
                   for k in range(conn.edge.getLaneNumber(e)))  # fmt: skip

    around = [e for e in conn.edge.getIDList() if not e.startswith(":") and walkable(e)
              and j in (conn.edge.getToJunction(e), conn.edge.getFromJunction(e))]  # fmt: skip
    a_in, a_out = arm(e_in)[0], arm(e_out)[0]
    span = (a_in - a_out) % (2 * math.pi)  # counter-clockwise from the out arm to the in arm
    own = {e_in, e_out, reverse_edge(conn, e_in), reverse_edge(conn, e_out)}
    left, right = [], []
    for e in around:
        if e in own:
            continue  # the route's own arms
        a, pos = arm(e)
        r = (a - a_out) % (2 * math.pi)
        (left if r < span else right).append((r if r < span else 2 * math.pi - r, e, pos))
    if not left or not right:
        return []
    # the pair nearest to the out arm, one edge on each side, that SUMO can walk between
    pairs = [(ra + rb, (a, pa, b, pb)) for ra, a, pa in left for rb, b, pb in right]
    pairs += [(ra + rb, (b, pb, a, pa)) for ra, a, pa in left for rb, b, pb in right]
    for _, w in sorted(pairs):
        if walk_exists(conn, *w):
            return [w]
    return []


def walk_exists(conn, a, pa, b, pb) -> bool:
    try:
        stages = conn.simulation.findIntermodalRoute(a, b, departPos=pa, arrivalPos=pb)
    except Exception:  # SUMO says there is no way
        return False
    return any(len(st.edges) for st in stages)


def reverse_edge(conn, edge) -> str | None:
    """The edge running the other way between the same two junctions, if any."""
    a, b = conn.edge.getFromJunction(edge), conn.edge.getToJunction(edge)
    for e in conn.edge.getIDList():
        if not e.startswith(":") and conn.edge.getFromJunction(e) == b:
            if conn.edge.getToJunction(e) == a:
                return e
    return None


def extra_routes_xml(conn, net: Network, plan: dict) -> str:
    """The parked cars and pedestrians, as a route file (identical in both runs)."""
    edges = plan["edges"]
    out = ['<routes>',
           f'  <vType id="platoon_car" length="{CAR_LENGTH_M}" width="{CAR_WIDTH_M}" '
           f'maxSpeed="{CAR_MAX_SPEED_MPS}" speedFactor="1" speedDev="0"/>',
           f'  <vType id="parked_car" length="{CAR_LENGTH_M}" width="{CAR_WIDTH_M}"/>']  # fmt: skip
    parked = []
    for k, e in enumerate(edges[1:3]):  # the second and third edge of the route
        lane = right_car_lane(conn, e)
        length = conn.lane.getLength(lane)
        pos = round(min(length - 10.0, max(10.0, length * 0.5)), 1)
        out.append(
            f'  <vehicle id="parked.{k}" type="parked_car" depart="0" departPos="stop" '
            f'departLane="{lane.rsplit("_", 1)[1]}"><route edges="{e}"/><stop lane="{lane}" '
            f'endPos="{pos}" parking="true" duration="100000"/></vehicle>'
        )
        parked.append(f"{lane} at {pos} m")
    persons = []
    t_end = net.warmup_s + net.duration_s + 30.0
    walks = []
    if plan["crossing_junctions"]:
        # across the route's path at its junctions with crossings: between edges on either
        # side of the path there (the walk must cross the route's arm in or out of it)
        ends = [conn.edge.getToJunction(e) for e in edges[:-1]]
        for j in plan["crossing_junctions"]:
            k = ends.index(j)
            walks += walks_across(conn, j, edges[k], edges[k + 1])
        kind = "across the route at its junctions' crossings"
    else:
        # no sidewalks and no crossings: persons walk along the route's edges on the road,
        # facing the traffic (so each is met for a few seconds, not followed at walking pace)
        for e in edges[1:4]:
            length = conn.lane.getLength(f"{e}_0")
            walks.append((e, length - 1.0, e, 1.0))
        kind = (
            "along the route's edges on the road, facing the traffic (the network has no "
            "sidewalks or crossings)"
        )
    if walks:
        # crossings: one person every 6 s from 20 s before the warm-up ends; on the road: one
        # person on each of the three edges, setting off at the end of the warm-up
        period = 6.0 if plan["crossing_junctions"] else 0.0
        t = max(0.0, net.warmup_s - 20.0) if period else net.warmup_s
        n = 0
        while (t < t_end) if period else (n < len(walks)):
            fe, fp, te, tp = walks[n % len(walks)]
            edges_attr = f'from="{fe}" to="{te}"' if fe != te else f'edges="{fe}"'
            out.append(
                f'  <person id="walker.{n}" depart="{t:.1f}" departPos="{fp:.1f}">'
                f'<walk {edges_attr} arrivalPos="{tp:.1f}"/></person>'
            )
            n += 1
            t += period
        when = f"one every {period:.0f} s" if period else f"setting off at {t:.0f} s"
        persons = [f"{n} persons walking {kind}, {when}"]
    out.append("</routes>")
    plan["parked"] = parked
    plan["pedestrians"] = persons
    return "\n".join(out) + "\n"


# ----- one run (in its own process) ----------------------------------------------------------
def run_one(net: Network, mode: str, out_dir: Path) -> dict:
    """One run of one network: mode "sumo" (SUMO drives the four cars) or "platoon"."""
    from rect_platoon.core.formations import Formation
    from rect_platoon.core.model import Obstacles
    from rect_platoon.recording import Recorder, write_summary
    from rect_platoon.sumo_bridge import Platoon, front_to_centre, path_formation_for, start

    out_dir.mkdir(parents=True, exist_ok=True)
    tmp = out_dir / "sumo_files"  # the added route file, SUMO's warnings, the configs' outputs
    tmp.mkdir(exist_ok=True)
    # a first, short start to plan the route and write the additions (the same for both runs)
    conn = start(sumo_args(net, tmp, None))
    try:
        conn.vehicletype.copy("DEFAULT_VEHTYPE", "platoon_car")
        plan = plan_route(conn, net)
        extra = tmp / "added.rou.xml"
        text = extra_routes_xml(conn, net, plan)
        extra.write_text(text)
    finally:
        conn.close()
    conn = start(sumo_args(net, tmp, extra))
    platoon = None
    info = {"network": net.name, "mode": mode, **plan, "config": net.config}
    try:
        info["programs_set"] = cycling_programs(conn)
        dt = float(conn.simulation.getDeltaT())
        t_begin = float(conn.simulation.getTime())
        while conn.simulation.getTime() < t_begin + net.warmup_s - 1e-9:
            conn.simulationStep()
        edges = plan["edges"]
        conn.route.add("platoon_route", edges)
        first_lane = f"{edges[0]}_{plan['lane']}"
        leader_pos = conn.lane.getLength(first_lane) - 5.0
        if leader_pos < SPACING_M * (N_CARS - 1) + CAR_LENGTH_M:
            raise RuntimeError(f"the first lane {first_lane} is too short for the column")
        # the column departs together, at the end of the first lane, once that lane is empty
        # and nothing waits to be inserted on it (the same moment in both runs, which are
        # identical until then); otherwise SUMO inserts its own traffic between the cars
        waited = 0.0
        while conn.lane.getLastStepVehicleNumber(first_lane) or any(
            conn.vehicle.getRoute(v)[0] == edges[0] for v in conn.simulation.getPendingVehicles()
        ):
            conn.simulationStep()
            waited += dt
            if waited > 120.0:
                raise RuntimeError(f"the first lane {first_lane} was not clear within 120 s")
        info["clear_wait_s"] = waited
        for k, vid in enumerate(CAR_IDS):
            conn.vehicle.add(
                vid, "platoon_route", typeID="platoon_car", depart="now",
                departLane=str(plan["lane"]), departPos=f"{leader_pos - SPACING_M * k:.1f}",
                departSpeed="0",
            )  # fmt: skip
        waited = 0.0
        while True:  # both runs identical until the four have departed
            conn.simulationStep()
            waited += dt
            if set(CAR_IDS) <= set(conn.vehicle.getIDList()):
                break
            if waited > 60.0:
                raise RuntimeError("the four cars did not depart within 60 s of being added")
        info["depart_time_s"] = float(conn.simulation.getTime())
        info["depart_wait_s"] = waited
        if mode == "sumo":
            for vid in CAR_IDS:
                conn.vehicle.setMaxSpeed(vid, SPEED_MPS)
        else:
            fx, fy = conn.vehicle.getPosition(CAR_IDS[0])
            x, y, _ = front_to_centre(fx, fy, conn.vehicle.getAngle(CAR_IDS[0]), CAR_LENGTH_M)
            form = path_formation_for(
                conn, Formation("column", N_CARS, spacing_m=SPACING_M), edges, SPEED_MPS,
                lane_index=plan["lane"], leader_xy=(float(x), float(y)),
            )  # fmt: skip
            platoon = Platoon(
                conn, form, vehicles=list(CAR_IDS), comm_range_m=25.0, sensing_range_m=30.0,
                recorder=Recorder(out_dir / "platoon"),
            )  # fmt: skip
        observed = Recorder(out_dir / "observed")
        junctions = junction_shapes(conn)
        obs = Observer(conn, junctions)
        n_steps = round(net.duration_s / dt)
        t0 = float(conn.simulation.getTime())
        error = None
        try:
            for _ in range(n_steps + 1):
                if platoon is not None:
                    platoon.step()
                obs.sample(float(conn.simulation.getTime()) - t0, observed, Obstacles)
                conn.simulationStep()
        except Exception as e:  # the platoon failed mid-run: keep what was recorded
            from rect_platoon.outcome import one_line

            error = one_line(e)
        observed.close()
        info["sumo_end_time_s"] = float(conn.simulation.getTime())
        info["step_s"] = dt
        info["error"] = error
        if platoon is not None:
            info["platoon_summary"] = {
                k: platoon.summary()[k]
                for k in ("events", "vehicles_lost", "reference_held_s", "sumo_collision_count")
            }
            platoon.recorder.close()
            platoon.close()
            platoon = None
        info.update(obs.counts())
        write_summary(out_dir / "observed", {"backend": "sumo", "name": f"{net.name}-{mode}",
                                             "status": "completed" if error is None else "failed",
                                             "net_file": None})  # fmt: skip
        route_line = route_line_of(conn, edges, plan["lane"])
    finally:
        if platoon is not None:
            platoon.close()
        conn.close()
    info["warnings"] = sumo_warnings(tmp / "warnings.txt", obs.leader_at)  # complete once closed
    info.update(measure(out_dir / "observed", route_line, junctions, dt))
    return info


def junction_shapes(conn) -> list:
    import shapely

    shapes = []
    for j in conn.junction.getIDList():
        if j.startswith(":"):
            continue
        pts = conn.junction.getShape(j)
        if len(pts) >= 3:
            poly = shapely.Polygon(pts)
            if not poly.is_valid:
                poly = shapely.make_valid(poly)
            if poly.area > 0:
                shapes.append(poly)
    return shapes


def route_line_of(conn, edges, lane):
    from rect_platoon.sumo_bridge import route_path

    return route_path(conn, edges, lane)


class Observer:
    """What both runs sample after every step, with TraCI: the four cars' rectangles and the
    vehicles and persons near them (recorded), SUMO's collisions, hard braking behind them,
    and (sumo run) whether a standing car is on an internal lane."""

    def __init__(self, conn, junctions):
        self.conn = conn
        self.collisions: dict[tuple[str, str], dict] = {}
        self.hard: dict[str, float] = {}  # vehicle -> time of its last hard-braking step
        self.brake_events = {"controlled": 0, "other": 0}
        self.leader_at: dict[tuple[str, float], str] = {}
        self.size: dict[str, tuple[float, float, float]] = {}
        self.internal_standing_s = 0.0
        self._last_front: dict[str, tuple[float, float]] = {}
        self.dt = float(conn.simulation.getDeltaT())

    def _sizes(self, vid):
        s = self.size.get(vid)
        if s is None:
            v = self.conn.vehicle
            s = (float(v.getLength(vid)), float(v.getWidth(vid)), float(v.getDecel(vid)))
            self.size[vid] = s
        return s

    def sample(self, t, recorder, Obstacles):
        from rect_platoon.sumo_bridge import front_to_centre

        conn = self.conn
        now = float(conn.simulation.getTime())
        for c in conn.simulation.getCollisions():
            key = (c.collider, c.victim)
            if key not in self.collisions:
                self.collisions[key] = {
                    "time_s": now, "collider": c.collider, "victim": c.victim,
                    "type": c.type, "lane": c.lane,
                }  # fmt: skip
        present = set(conn.vehicle.getIDList())
        cars = [v for v in CAR_IDS if v in present]
        mine = set(CAR_IDS)
        others = [v for v in present if v not in mine]
        # hard braking of SUMO-driven vehicles, and who led them
        for v in others:
            length, width, decel = self._sizes(v)
            if conn.vehicle.getAcceleration(v) < -decel - 1e-6:
                lead = conn.vehicle.getLeader(v, 100.0)
                lead_id = lead[0] if lead and lead[0] else ""
                self.leader_at[(v, round(now, 3))] = lead_id
                if self.hard.get(v, -1e9) < now - self.dt * 1.5:  # a new event
                    self.brake_events["controlled" if lead_id in mine else "other"] += 1
                self.hard[v] = now
        if not cars:
            return
        fr = np.array([conn.vehicle.getPosition(v) for v in cars], dtype=float)
        ang = np.array([conn.vehicle.getAngle(v) for v in cars], dtype=float)
        x, y, h = front_to_centre(fr[:, 0], fr[:, 1], ang, CAR_LENGTH_M)
        q = np.column_stack([x, y, h])
        for k, v in enumerate(cars):  # the sumo run's check of the junction definition
            last = self._last_front.get(v)
            if last is not None and math.hypot(*(fr[k] - last)) < STAND_MPS * self.dt:
                if conn.vehicle.getLaneID(v).startswith(":"):
                    self.internal_standing_s += self.dt
            self._last_front[v] = (fr[k, 0], fr[k, 1])
        rects, rect_ids, rect_src = [], [], []
        for v in others:
            px, py = conn.vehicle.getPosition(v)
            if np.min(np.hypot(fr[:, 0] - px, fr[:, 1] - py)) > SEEN_RANGE_M:
                continue
            length, width, _ = self._sizes(v)
            cx, cy, ch = front_to_centre(px, py, conn.vehicle.getAngle(v), length)
            rects.append((cx, cy, ch, length, width))
            rect_ids.append(v)
            rect_src.append("parked" if conn.vehicle.isStoppedParking(v) else "vehicle")
        circles, circle_ids = [], []
        for p in conn.person.getIDList():
            px, py = conn.person.getPosition(p)
            if np.min(np.hypot(fr[:, 0] - px, fr[:, 1] - py)) > SEEN_RANGE_M:
                continue
            length, width = conn.person.getLength(p), conn.person.getWidth(p)
            cx, cy, _ = front_to_centre(px, py, conn.person.getAngle(p), length)
            circles.append((cx, cy, math.hypot(length, width) / 2))
            circle_ids.append(p)
        obstacles = Obstacles(
            rects=np.array(rects).reshape(-1, 5), circles=np.array(circles).reshape(-1, 3),
            rect_ids=tuple(rect_ids), circle_ids=tuple(circle_ids),
            rect_sources=tuple(rect_src), circle_sources=("pedestrian",) * len(circles),
        )  # fmt: skip
        n = len(cars)
        nan = np.full(n, np.nan)
        recorder.record(t, q, np.full(n, CAR_LENGTH_M), np.full(n, CAR_WIDTH_M), q, q,
                        ["tracking"] * n, nan, nan, obstacles, agent_ids=cars)  # fmt: skip

    def counts(self) -> dict:
        mine = set(CAR_IDS)
        ctrl = [c for c in self.collisions.values() if {c["collider"], c["victim"]} & mine]
        return {
            "collisions_controlled": len(ctrl),
            "collisions_background": len(self.collisions) - len(ctrl),
            "collisions_controlled_list": ctrl[:20],
            "hard_braking_caused": self.brake_events["controlled"],
            "hard_braking_other": self.brake_events["other"],
            "standing_on_internal_lane_vs": round(self.internal_standing_s, 3),
        }


def sumo_warnings(path: Path, leader_at) -> dict:
    """SUMO's 'performs emergency braking' warnings, attributed by the braking vehicle's
    leader at that time (recorded with the hard braking)."""
    text = path.read_text(errors="replace") if path.exists() else ""
    pat = re.compile(r"Vehicle '([^']+)' performs emergency braking.*?time=(\d+(?:\.\d+)?)")
    caused = other = own = 0
    for v, t in pat.findall(text):
        if v in CAR_IDS:  # SUMO's view of one of the four itself (moved ones included)
            own += 1
            continue
        lead = leader_at.get((v, round(float(t), 3)), "")
        if lead in CAR_IDS:
            caused += 1
        else:
            other += 1
    return {
        "emergency_braking_caused": caused,
        "emergency_braking_other": other,
        "emergency_braking_own": own,
    }


# ----- the figures, from a recorded folder ---------------------------------------------------
def progress_m(xy: np.ndarray, line) -> np.ndarray:
    """Arc length along ``line`` (shapely LineString) of each point of a car's track, each
    projected within a window round the last one."""
    from shapely import Point
    from shapely.ops import substring

    out = np.full(len(xy), np.nan)
    s = float(line.project(Point(*xy[0])))
    for k, p in enumerate(xy):
        a, b = max(0.0, s - 10.0), min(line.length, s + 60.0)
        s = a + float(substring(line, a, b).project(Point(*p)))
        out[k] = s
    return out


def measure(folder: Path, route_xy: np.ndarray, junctions, dt: float) -> dict:
    import shapely

    from rect_platoon.analysis import load_run
    from rect_platoon.analysis.measures import car_motion

    run = load_run(folder)
    line = shapely.LineString(route_xy)
    T, n = run.q.shape[:2]
    ids = list(run.agent_ids)
    prog = np.full((T, n), np.nan)
    dist = {}
    for k, vid in enumerate(ids):
        have = run.present[:, k]
        if have.any():
            prog[have, k] = progress_m(run.q[have, k, :2], line)
            p = prog[have, k]
            dist[vid] = float(p[-1] - p[0])
    # standing in a junction: front bumper inside a junction's shape, moving < 0.1 m/s
    tree = shapely.STRtree(junctions)
    heading = run.q[..., 2]
    front = run.q[..., :2] + 0.5 * run.length_m[..., None] * np.stack(
        [np.cos(heading), np.sin(heading)], axis=-1
    )
    step = np.diff(run.q[..., :2], axis=0)
    slow = np.hypot(step[..., 0], step[..., 1]) < STAND_MPS * np.diff(run.time_s)[:, None]
    slow &= run.present[1:] & run.present[:-1]
    standing_vs = 0.0
    for ti, k in zip(*np.nonzero(slow)):
        pt = shapely.Point(*front[ti + 1, k])
        if tree.query(pt, predicate="intersects").size:
            standing_vs += float(run.time_s[ti + 1] - run.time_s[ti])
    # splits and re-joins along the route
    splits = rejoins = 0
    for k in range(n - 1):
        gap = prog[:, k] - prog[:, k + 1]
        split = False
        for g in gap:
            if not np.isfinite(g):
                continue
            if not split and g > SPLIT_M:
                split, splits = True, splits + 1
            elif split and g < REJOIN_M:
                split, rejoins = False, rejoins + 1
    # the four cars' own braking: their mean speed along the route over 0.5 s windows (from the
    # progress above: a SUMO lane change, a sideways jump of a lane width, or a turnaround does
    # not count as speed; averaging over the window smooths the step-long glitches of SUMO's
    # poses where a lane's length differs from its drawn shape)
    w = max(1, round(0.5 / dt))
    v_route = (prog[w:] - prog[:-w]) / (w * dt)
    accel = (v_route[w:] - v_route[:-w]) / (w * dt)
    accel = np.where(np.isfinite(accel), accel, 0.0)
    motion = car_motion(run, 0.6 * CAR_LENGTH_M)
    slip = np.degrees(motion["slip_rad"])
    gaps = shapely_gaps(run)
    return {
        "duration_s": float(run.time_s[-1] - run.time_s[0]),
        "distance_m": dist,
        "leader_m": dist.get(CAR_IDS[0]),
        "last_m": dist.get(CAR_IDS[-1]),
        "junction_standing_vs": round(standing_vs, 3),
        "splits": splits,
        "rejoins": rejoins,
        "slip_p95_deg": float(np.percentile(slip, 95)) if slip.size else None,
        "slip_max_deg": float(slip.max()) if slip.size else None,
        "max_decel_mps2": float(max(0.0, -accel.min())) if accel.size else None,
        "reversing_samples": motion["reversing"],
        "turns_on_spot": motion["turns_on_spot"],
        "moving_samples": motion["moving"],
        **gaps,
    }


def _corners(x, y, phi, length, width):
    """The rectangle's four corners, written out here (the check shares no code with the core)."""
    c, s = np.cos(phi), np.sin(phi)
    out = [
        np.stack([x + a * length / 2 * c - b * width / 2 * s,
                  y + a * length / 2 * s + b * width / 2 * c], axis=-1)
        for a, b in ((1, 1), (1, -1), (-1, -1), (-1, 1))
    ]  # fmt: skip
    return np.stack(out, axis=-2)


def shapely_gaps(run) -> dict:
    """Least car-car and car-other distances by shapely over every recorded step (-1: overlap),
    and the number of steps with an overlap of a car with something."""
    import shapely

    ob = run.obstacles
    by_t = dict(tuple(ob.groupby("time_s"))) if len(ob) else {}
    min_cc, min_co, overlap_steps, worst = np.inf, np.inf, 0, None
    for ti, t in enumerate(run.time_s):
        have = run.present[ti]
        q = run.q[ti, have]
        polys = shapely.polygons(_corners(q[:, 0], q[:, 1], q[:, 2], CAR_LENGTH_M, CAR_WIDTH_M))
        hit = False
        i, j = np.triu_indices(len(polys), 1)
        if i.size:
            d = shapely.distance(polys[i], polys[j])
            d[shapely.intersects(polys[i], polys[j])] = -1.0
            min_cc = min(min_cc, float(d.min()))
            hit |= bool((d < 0).any())
        o = by_t.get(t)
        if o is not None and len(o):
            rect = o[o.kind == "rect"]
            shapes = list(shapely.polygons(_corners(rect.x_m.to_numpy(), rect.y_m.to_numpy(),
                          rect.heading_rad.to_numpy(), rect.length_m.to_numpy(),
                          rect.width_m.to_numpy())))  # fmt: skip
            circ = o[o.kind == "circle"]
            shapes += [shapely.Point(a, b).buffer(r, quad_segs=16) for a, b, r in
                       zip(circ.x_m, circ.y_m, circ.radius_m)]  # fmt: skip
            names = list(rect.obstacle_id) + list(circ.obstacle_id)
            shapes = np.array(shapes, dtype=object)
            for p in polys:
                d = shapely.distance(p, shapes)
                d = np.where(shapely.intersects(p, shapes), -1.0, d)
                k = int(np.argmin(d))
                if d[k] < min_co:
                    min_co, worst = float(d[k]), (float(t), names[k])
                hit |= bool((d < 0).any())
        overlap_steps += hit
    fin = lambda v: float(v) if np.isfinite(v) else None  # noqa: E731
    return {"min_gap_cars_m": fin(min_cc), "min_gap_others_m": fin(min_co),
            "nearest_other": worst, "overlap_steps": int(overlap_steps)}  # fmt: skip


# ----- the benchmark: every network, both modes, each in its own process ---------------------
def child(args) -> int:
    """One run in this process: the network as JSON (its Network fields), the mode, the folder."""
    net = Network(**json.loads(args.network))
    info = run_one(net, args.mode, Path(args.folder))
    (Path(args.folder) / "metrics.json").write_text(json.dumps(info, indent=1, default=str))
    return 0


def run_in_process(net: Network, mode: str, folder: Path) -> dict:
    """One run in a fresh Python process; a run that raises or crashes is a row with
    ``failed``: its last line of error output (or the signal that ended it)."""
    spec = json.dumps(asdict(net))
    cmd = [sys.executable, str(Path(__file__).resolve()), "--child", spec, mode, str(folder)]
    t = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, env=os.environ)
    wall = time.perf_counter() - t
    metrics = folder / "metrics.json"
    if r.returncode != 0 or not metrics.exists():
        lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
        why = lines[-1].strip() if lines else f"exit code {r.returncode}"
        if r.returncode < 0:
            why = f"crashed (signal {-r.returncode}); last words: {why}"
        return {"network": net.name, "mode": mode, "failed": why, "wall_s": wall}
    info = json.loads(metrics.read_text())
    info["wall_s"] = wall
    if info.get("error"):
        info["failed"] = info["error"]
    return info


COLUMNS = (
    ("leader_m", "leader m", "{:.0f}"),
    ("last_m", "last m", "{:.0f}"),
    ("junction_standing_vs", "jct stand veh-s", "{:.1f}"),
    ("collisions_controlled", "coll ctrl", "{}"),
    ("collisions_background", "coll bg", "{}"),
    ("hard_braking_caused", "hard brake caused", "{}"),
    ("emergency_braking_caused", "emerg brake caused", "{}"),
    ("max_decel_mps2", "own decel max m/s2", "{:.1f}"),
    ("emergency_braking_own", "own emerg warn", "{}"),
    ("splits", "splits", "{}"),
    ("rejoins", "rejoins", "{}"),
    ("slip_p95_deg", "slip p95 deg", "{:.2f}"),
    ("slip_max_deg", "slip max deg", "{:.1f}"),
    ("reversing_samples", "reversing", "{}"),
    ("turns_on_spot", "on-spot turns", "{}"),
    ("min_gap_cars_m", "gap cars m", "{:.2f}"),
    ("min_gap_others_m", "gap others m", "{:.2f}"),
)


def cell(info, key, fmt) -> str:
    v = info.get(key)
    if v is None and key.startswith("emergency_"):
        v = (info.get("warnings") or {}).get(key)
    return "-" if v is None else fmt.format(v)


def must_show(p: dict, s: dict) -> dict:
    """The issue's targets for the platoon on one network: {target: met}."""
    ratio = lambda a, b: (a / b) if a is not None and b else None  # noqa: E731
    lead = ratio(p.get("leader_m"), s.get("leader_m"))
    last = ratio(p.get("last_m"), s.get("last_m"))
    return {
        "the run completed without an error": not p.get("failed"),
        "0 veh-s standing in a junction": p.get("junction_standing_vs") == 0,
        "0 SUMO collisions with a controlled car": p.get("collisions_controlled") == 0,
        "0 emergency brakings caused": p.get("hard_braking_caused") == 0
        and (p.get("warnings") or {}).get("emergency_braking_caused") == 0,
        "leader >= 90 % of SUMO's": lead is not None and lead >= 0.9,
        "last car >= 85 % of SUMO's": last is not None and last >= 0.85,
        "slip p95 <= 5 deg": (p.get("slip_p95_deg") or 0) <= 5,
        "slip max <= 10 deg": (p.get("slip_max_deg") or 0) <= 10,
        "no reversing": p.get("reversing_samples") == 0,
        "no turn on the spot": p.get("turns_on_spot") == 0,
        "no overlap (shapely)": p.get("overlap_steps") == 0,
    }


def print_table(rows: list[dict]) -> None:
    head = ["network", "run"] + [c[1] for c in COLUMNS]
    table = [head]
    for info in rows:
        if info.get("failed") and "leader_m" not in info:
            table.append([info["network"], info["mode"], f"FAILED: {info['failed']}"])
            continue
        table.append([info["network"], info["mode"]] + [cell(info, *c[::2]) for c in COLUMNS])
    widths = [max(len(r[i]) for r in table if len(r) > i and len(r) == len(head))
              for i in range(len(head))]  # fmt: skip
    for r in table:
        if len(r) != len(head):
            print("  ".join(r))
        else:
            print("  ".join(v.rjust(w) for v, w in zip(r, widths)))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--smoke", action="store_true", help="one network, ~10 s of simulation")
    ap.add_argument("--out", default=None, help="run folders (default: a temporary folder)")
    ap.add_argument(
        "--networks", nargs="*", default=None, choices=[n.name for n in NETWORKS],
        help="a subset of the networks",
    )  # fmt: skip
    ap.add_argument(
        "--child", nargs=3, metavar=("NETWORK", "MODE", "FOLDER"), help=argparse.SUPPRESS
    )
    a = ap.parse_args(argv)
    if a.child:
        a.network, a.mode, a.folder = a.child
        return child(a)
    nets = list(NETWORKS)
    if a.networks:
        nets = [n for n in nets if n.name in a.networks]
    if a.smoke:
        nets = [Network(**{**asdict(nets[0]), "duration_s": 10.0, "warmup_s": 5.0})]
    scratch = None if a.out else tempfile.TemporaryDirectory(prefix="traffic_bench_")
    out = Path(a.out) if a.out else Path(scratch.name)
    try:
        return _benchmark(a, nets, out)
    finally:
        if scratch is not None:
            scratch.cleanup()


def _benchmark(a, nets, out: Path) -> int:
    t_all = time.perf_counter()
    rows, per_net = [], {}
    for net in nets:
        pair = {}
        for mode in ("sumo", "platoon"):
            info = run_in_process(net, mode, out / net.name / mode)
            pair[mode] = info
            rows.append(info)
            print(f"# {net.name} {mode}: {info.get('failed') or 'ok'} ({info['wall_s']:.0f} s)",
                  file=sys.stderr, flush=True)  # fmt: skip
        per_net[net.name] = pair
    wall = time.perf_counter() - t_all
    print(f"Traffic benchmark: {N_CARS} cars in a column at {SPEED_MPS:g} m/s, the platoon "
          f"(Platoon) against the same cars driven by SUMO; run folders in "
          f"{out if a.out else 'a temporary folder (--out DIR keeps them)'}")  # fmt: skip
    for net in nets:
        s = per_net[net.name]["sumo"]
        print(f"  {net.name}: {net.config}, route {len(s.get('edges', []))} edges "
              f"{s.get('length_m', 0):.0f} m, signalised junctions "
              f"{s.get('signalised_junctions')}, {net.duration_s:g} s after departure")  # fmt: skip
    print()
    print_table(rows)
    print()
    print("platoon / SUMO-driven distance, and the issue's targets for the platoon:")
    summary = {}
    for net in nets:
        p, s = per_net[net.name]["platoon"], per_net[net.name]["sumo"]
        lr = (p.get("leader_m") or 0) / s["leader_m"] if s.get("leader_m") else None
        cr = (p.get("last_m") or 0) / s["last_m"] if s.get("last_m") else None
        targets = must_show(p, s) if "leader_m" in p else {}
        met = sum(targets.values())
        fmt = lambda r: "-" if r is None else f"{r:.2f}"  # noqa: E731
        missed = ", ".join(k for k, v in targets.items() if not v)
        print(f"  {net.name}: leader {fmt(lr)}, last car {fmt(cr)}; targets met "
              f"{met}/{len(targets)}" + (f" (not: {missed})" if missed else ""))  # fmt: skip
        summary[net.name] = {"leader_ratio": lr, "last_ratio": cr, "targets": targets}
    print(f"\nwall time {wall:.0f} s")
    if a.smoke or len(nets) < len(NETWORKS):
        print(f"not written: {RESULTS.relative_to(ROOT)} holds the full run of every network")
    else:
        RESULTS.write_text(json.dumps({"wall_s": wall, "networks": per_net, "ratios": summary},
                                      indent=1, default=str) + "\n")  # fmt: skip
        print(f"written {RESULTS.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
