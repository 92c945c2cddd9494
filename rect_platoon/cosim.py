"""The headless SUMO runner: a scenario with a ``[sumo]`` table, run through the plug-in.

It starts SUMO with the scenario's network, routes and additional files, adds the agents as
SUMO vehicles, lets them depart onto their lane, places them at the scenario's initial poses
(unless ``agents.initial = "sumo"``), and then calls :meth:`Platoon.step` after every
simulationStep: the same code path as a user's own loop. Nothing here imports libsumo.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

from .kinematic import RunResult
from .outcome import COMPLETED, FAILED, finish, one_line, reraise, status_of, unfinished
from .progress import Progress, stop_at_step_end
from .recording import Recorder, write_summary
from .scenario import Scenario
from .sumo_bridge import (
    Platoon,
    StepWatchdog,
    SumoError,
    abandon,
    path_formation_for,
    read_poses,
    start,
    sumo_errors,
    sumo_failure,
    write_poses,
)

DEFAULT_TIMEOUT_S = 60.0  # how long SUMO may take to answer (sumo.timeout_s, --sumo-timeout)
DEPART_TIMEOUT_S = 60.0  # how long the agents may take to depart before the run gives up
# collisions are reported and counted (physical overlap only, junctions too), never resolved
COLLISION_ARGS = (
    "--collision.action",
    "warn",
    "--collision.mingap-factor",
    "0",
    "--collision.check-junctions",
)


def sumo_args(scenario: Scenario, out_dir: Path) -> list[str]:
    """SUMO's command line (without the binary) for a scenario.

    With ``sumo.config_file`` it starts with ``-c`` and the config's own inputs are left to
    SUMO; the inputs the scenario gives as well, and every option after them, override the
    config's (SUMO lets the command line override a configuration file).
    """
    s = scenario.sumo
    args = ["-c", s["config_file"]] if "config_file" in s else []
    from_config = s.get("from_config", ())
    if "net_file" not in from_config:
        args += ["-n", s["net_file"]]
    if s["route_files"] and "route_files" not in from_config:
        args += ["-r", ",".join(s["route_files"])]
    if s["additional_files"] and "additional_files" not in from_config:
        args += ["-a", ",".join(s["additional_files"])]
    args += [
        "--step-length",
        repr(scenario.step_s),
        "--seed",
        str(scenario.seed),
        *COLLISION_ARGS,
        "--time-to-teleport",
        "-1",
        "--no-step-log",
        "--no-warnings",
    ]
    if s["fcd_output"]:
        args += ["--fcd-output", str(out_dir / "fcd.xml")]
    return args + list(s["sumo_args"])


def _add_agents(conn, scenario: Scenario) -> list[str]:
    """The agents as SUMO vehicles, departing now on the scenario's route, slot 0 in front."""
    s, agents = scenario.sumo, scenario.agents
    route = s.get("route")
    if route is None:
        route = "rect_platoon_route"
        with sumo_errors("sumo.route_edges"):
            conn.route.add(route, s["route_edges"])
    elif route not in conn.route.getIDList():
        raise SumoError(f"sumo.route: route {route!r} is not in the route files")
    types = set(conn.vehicletype.getIDList())
    ids = []
    for k in range(agents.n):
        vtype = s["vtype"]
        if vtype not in types or vtype == "rect_agent":
            # a vType per size, made from the scenario's agents
            vtype = f"rect_agent_{agents.length_m[k]:g}x{agents.width_m[k]:g}"
            if vtype not in types:
                with sumo_errors("agents.length_m, agents.width_m"):
                    conn.vehicletype.copy("DEFAULT_VEHTYPE", vtype)
                    conn.vehicletype.setLength(vtype, float(agents.length_m[k]))
                    conn.vehicletype.setWidth(vtype, float(agents.width_m[k]))
                types.add(vtype)
        vid = f"{s['vehicle_prefix']}{k}"
        pos = s["depart_pos_m"] - k * s["depart_spacing_m"]
        if pos < 0:
            raise SumoError(
                f"sumo.depart_pos_m: agent {k} would depart at {pos:g} m, before its lane starts"
            )
        where = (
            f"sumo.depart_lane, depart_pos_m (agent {vid!r}: lane {s['depart_lane']}, {pos:g} m)"
        )
        with sumo_errors(where):
            conn.vehicle.add(
                vid,
                route,
                typeID=vtype,
                depart="now",
                departLane=str(s["depart_lane"]),
                departPos=repr(pos),
                departSpeed="0",
            )
        ids.append(vid)
    return ids


def _wait_for_departure(conn, ids, timeout_s=DEPART_TIMEOUT_S):
    t_end = conn.simulation.getTime() + timeout_s
    while True:
        conn.simulationStep()
        missing = set(ids) - set(conn.vehicle.getIDList())
        if not missing:
            return
        if conn.simulation.getTime() >= t_end:
            raise SumoError(
                f"sumo.depart_pos_m: agents {sorted(missing)} could not depart in "
                f"{timeout_s:g} s (lane full, no room at the departPos, or departing later)"
            )


def _check_in_route_files(ids, route_files) -> None:
    """Every listed vehicle must be defined in the route files (a vehicle or a trip)."""
    import xml.etree.ElementTree as ET

    known = set()
    for f in route_files:
        try:
            root = ET.parse(f).getroot()
        except ET.ParseError as e:
            raise SumoError(f"sumo.route_files: {f}: not valid XML: {e}") from None
        known |= {el.get("id") for el in root.iter() if el.tag in ("vehicle", "trip")}
    for vid in ids:
        if vid not in known:
            raise SumoError(f"sumo.vehicles: unknown vehicle ID {vid!r} (not in the route files)")


def run(
    scenario: Scenario, out_dir, quiet: bool = True, log=None, record_format: str = "csv"
) -> RunResult:
    """Run a SUMO scenario headless; the records are written as the run goes, in
    ``record_format`` "csv" or "parquet" (see :class:`~rect_platoon.recording.Recorder`).

    Raises :class:`SumoError` if SUMO cannot start or the agents cannot depart. Once the
    agents run, every ending is recorded in summary.json (``status``, ``error``; see
    :mod:`rect_platoon.outcome`) with every whole step kept: Ctrl-C and SIGTERM stop the run
    after the step they come in and are raised again (KeyboardInterrupt,
    :class:`~rect_platoon.progress.Terminated`); an error mid-run, SUMO's process exiting
    or SUMO not answering within ``sumo.timeout_s`` raises
    :class:`~rect_platoon.outcome.RunFailed` with the one-line reason. Under traci the
    timeout is the socket's; under libsumo a :class:`StepWatchdog` ends the process (exit
    code 1, the summary written before the loop says the run did not finish).
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    s = scenario.sumo
    timeout_s = s.get("timeout_s", DEFAULT_TIMEOUT_S)
    conn = start(
        sumo_args(scenario, out_dir),
        api=s["api"],
        timeout_s=timeout_s if s["api"] != "libsumo" else None,
    )
    recorder = None
    platoon = None
    watchdog = None
    status, error, sumo_gone = COMPLETED, None, False
    whole, t_whole = 0, 0.0  # the steps recorded whole, and the time of the last
    wall0 = time.perf_counter()
    progress = Progress(scenario.duration_s, quiet, label=f"run {scenario.name}")
    try:
        # start-up: whatever SUMO refuses here is one line naming SUMO's reason
        with sumo_errors("sumo (starting the run)"):
            if "vehicles" in s:  # the route files' own vehicles
                ids = list(s["vehicles"])
                _check_in_route_files(ids, s["route_files"])
                _wait_for_departure(conn, ids[:1], timeout_s=scenario.duration_s)
            else:
                ids = _add_agents(conn, scenario)
                _wait_for_departure(conn, ids)
            for vid in ids[:1] if "vehicles" in s else ids:
                conn.vehicle.setSpeedMode(vid, 0)
                conn.vehicle.setLaneChangeMode(vid, 0)
            if scenario.initial is not None:
                write_poses(conn, ids, scenario.initial, scenario.agents.length_m)
                conn.simulationStep()
            formation = scenario.formation
            if s["follow_route"]:
                if "route" in s:
                    edges = list(conn.route.getEdges(s["route"]))
                elif "route_edges" in s:
                    edges = list(s["route_edges"])
                else:  # the route of the first listed vehicle
                    edges = list(conn.vehicle.getRoute(ids[0]))
                formation = path_formation_for(
                    conn,
                    formation,
                    edges,
                    formation.speed_mps,
                    s["path_lane_index"],
                    leader_xy=tuple(read_poses(conn, ids[:1])[0, :2]),
                )
            recorder = Recorder(out_dir, format=record_format)
            ag = scenario.agents
            given = scenario.raw.get("agents", {})
            platoon = Platoon(
                conn,
                formation,
                scenario.params,
                vehicles=ids,
                check_known="vehicles" not in s,  # checked against the route files instead
                comm_range_m=ag.comm_range_m,
                sensing_range_m=ag.sensing_range_m,
                max_speed_mps=ag.max_speed_mps if "max_speed_mps" in given else None,
                max_turn_rate_radps=ag.max_turn_rate_radps,
                obstacles=scenario.obstacles,
                polygon_obstacles=s["polygon_obstacles"],
                recorder=recorder,
                log=log,
                summary_file=False,  # the runner writes its own summary.json
            )
        steps = math.ceil(scenario.duration_s / scenario.step_s - 1e-9)
        # what a process that dies before the end leaves: a summary that says it did not finish
        write_summary(out_dir, unfinished(_summary(scenario, platoon, wall0)))
        if s["api"] == "libsumo":
            watchdog = StepWatchdog(timeout_s, out_dir / "watchdog.txt")
        with stop_at_step_end() as stop:
            for k in range(steps + 1):
                platoon.step()  # reads, records and controls at the time SUMO is at now
                whole, t_whole = k + 1, platoon.t
                if watchdog is not None:
                    watchdog.beat()
                progress.show(platoon.t)
                if stop.requested:
                    stop.raise_stop()
                if k < steps:
                    conn.simulationStep()
    except KeyboardInterrupt as e:
        status = status_of(e)
    except Exception as e:
        if platoon is None:  # starting: SumoError (exit 2) and the like, no run to record
            status = FAILED
            raise
        if platoon.steps > whole:  # the failing step got as far as its record
            whole, t_whole = platoon.steps, platoon.t
        said = sumo_failure(conn, e, timeout_s)
        reason, sumo_gone = said if said is not None else (one_line(e), False)
        status = FAILED
        error = f"failed after {whole} whole steps (t = {t_whole:g} s): {reason}"
    finally:
        progress.done()
        if recorder is not None:
            recorder.close()
        summary = _summary(scenario, platoon, wall0)
        if platoon is not None and status != COMPLETED:
            summary["steps"], summary["end_time_s"] = whole, t_whole
        summary = finish(summary, status, error)
        if platoon is not None:
            write_summary(out_dir, summary)
        if watchdog is not None:
            watchdog.beat(force=True)  # closing SUMO is watched too
        _close(conn, platoon, sumo_gone)
        if watchdog is not None:
            watchdog.stop()
    reraise(status, error, out_dir, summary)
    return RunResult(out_dir, summary)


def _summary(scenario: Scenario, platoon, wall0: float) -> dict:
    summary = {
        "scenario": scenario.name,
        "scenario_file": scenario.path,
        "net_file": scenario.sumo["net_file"],
        **({"config_file": scenario.sumo["config_file"]} if "config_file" in scenario.sumo else {}),
        "seed": scenario.seed,
        "step_s": scenario.step_s,
        "duration_s": scenario.duration_s,
        "wall_time_s": time.perf_counter() - wall0,
    }
    if platoon is not None:
        summary.update(platoon.summary())
        summary["n_agents"] = scenario.agents.n
        summary["net_file"] = scenario.sumo["net_file"]  # the same file, as the scenario says
    return summary


def _close(conn, platoon, sumo_gone: bool) -> None:
    """Close SUMO; one that died or stopped answering is abandoned (killed) instead."""
    if not sumo_gone:
        try:
            if platoon is not None:
                platoon.close()  # see Platoon.close: closing with off-road vehicles
            else:
                for vid in conn.vehicle.getIDList():
                    conn.vehicle.remove(vid)
                conn.simulationStep()
            conn.close()
            return
        except Exception:  # noqa: BLE001 - SUMO may already be gone; the records are kept
            pass
    abandon(conn)
