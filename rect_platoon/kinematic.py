"""The kinematic backend: the closed loop qdot = u integrated by the project, no SUMO."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .core.controller import FormationController
from .metrics import FormationClock, formation_errors
from .outcome import (
    COMPLETED,
    FAILED,
    finish,
    one_line,
    reraise,
    status_of,
    unfinished,
)
from .progress import Progress, stop_at_step_end
from .recording import Recorder, write_summary
from .scenario import Scenario


@dataclass(frozen=True)
class RunResult:
    """Where a run wrote its files, and its summary."""

    out_dir: Path
    summary: dict


def run(
    scenario: Scenario, out_dir, quiet: bool = True, record_format: str = "csv", on_substep=None
) -> RunResult:
    """Run a scenario headless; trajectories and obstacles are written as the run goes.

    However the run ends, every whole step recorded stays and summary.json says how it ended
    (``status``, ``error``; see :mod:`rect_platoon.outcome`). Ctrl-C or SIGTERM stops the run
    after the step it is in (a second one at once): ``"status": "interrupted"`` or
    ``"terminated"``, and KeyboardInterrupt (or :class:`~rect_platoon.progress.Terminated`) is
    raised again for the caller. An error mid-run ends it as ``"failed"`` and raises
    :class:`~rect_platoon.outcome.RunFailed` with the one-line reason. ``record_format``:
    "csv" or "parquet" (see :class:`~rect_platoon.recording.Recorder`). ``on_substep``: the
    controller's observer of every sub-step (:class:`FormationController`'s ``on_substep``).
    """
    with stop_at_step_end() as stop:
        return _run(scenario, out_dir, quiet, stop, record_format, on_substep)


def _run(
    scenario: Scenario, out_dir, quiet: bool, stop, record_format="csv", on_substep=None
) -> RunResult:
    out_dir = Path(out_dir)
    agents, obstacles = scenario.agents, scenario.obstacles
    controller = FormationController(scenario.params, agents, scenario.formation)
    controller.on_substep = on_substep
    recorder = Recorder(out_dir, [f"agent{k}" for k in range(agents.n)], format=record_format)
    clock = FormationClock()
    q = scenario.initial.copy()
    steps = math.ceil(scenario.duration_s / scenario.step_s - 1e-9)
    wall0 = time.perf_counter()
    progress = Progress(scenario.duration_s, quiet, label=f"run {scenario.name}")
    min_agent, min_obstacle = np.inf, np.inf
    substeps = 0
    status, error = COMPLETED, None
    t = 0.0
    done = 0  # whole steps: stepped, and recorded where recording is due

    def observe(t, q, cmd, force=False):
        nonlocal min_agent, min_obstacle
        agent_gap, obstacle_gap = cmd.agent_gap_m, cmd.obstacle_gap_m
        min_agent = min(min_agent, float(agent_gap.min(initial=np.inf)))
        min_obstacle = min(min_obstacle, float(obstacle_gap.min(initial=np.inf)))
        clock.update(t, q, cmd.q_formation)
        if force or done % scenario.record_every == 0:
            recorder.record_command(t, q, agents, cmd, obstacles)

    def summary():
        s = {
            "scenario": scenario.name,
            "scenario_file": scenario.path,
            "backend": "kinematic",
            "seed": scenario.seed,
            "n_agents": agents.n,
            "step_s": scenario.step_s,
            "duration_s": scenario.duration_s,
            "end_time_s": t,
            "steps": done,
            "substeps": substeps,
            "formation_time_s": clock.formed_since,
            "min_agent_gap_m": _finite(min_agent),
            "min_obstacle_gap_m": _finite(min_obstacle),
            "final_max_position_error_m": None,
            "final_max_heading_error_rad": None,
            "final_position_errors_m": None,
            "wall_time_s": time.perf_counter() - wall0,
        }
        try:  # the errors at the last whole step; a run that failed may not have them
            q_form, _ = scenario.formation.reference(t)
            pos, head = formation_errors(q, q_form)
            s["final_max_position_error_m"] = float(pos.max())
            s["final_max_heading_error_rad"] = float(head.max())
            s["final_position_errors_m"] = [float(v) for v in pos]
        except Exception:  # noqa: BLE001 - recorded as null; the run's error says why
            pass
        return s

    # what a process that dies before the end leaves: a summary that says it did not finish
    write_summary(out_dir, unfinished(summary()))
    try:
        cmd = controller.command(0.0, q, obstacles)
        observe(t, q, cmd, force=True)
        for k in range(1, steps + 1):
            dt = min(scenario.step_s, scenario.duration_s - t)
            # the Command recorded at t is the step's first (Algorithm 1 is stateful: evaluated
            # again at the same t it would move on twice in one step)
            q_new, _, ns = controller.step(t, q, dt, obstacles, first=cmd)
            obstacles_new = obstacles.advanced(dt)
            t_new = k * scenario.step_s if k < steps else scenario.duration_s
            # the record at time t shows the pose at t against the references at t
            cmd = controller.command(t_new, q_new, obstacles_new)
            done, q, obstacles, t = k, q_new, obstacles_new, t_new
            substeps += ns
            observe(t, q, cmd, force=done == steps)
            progress.show(t)
            if stop.requested:
                stop.raise_stop()
    except KeyboardInterrupt as e:  # Ctrl-C or SIGTERM: recorded, then raised again
        status = status_of(e)
    except Exception as e:  # noqa: BLE001 - any error mid-run: recorded, then RunFailed
        status, error = FAILED, f"failed after {done} whole steps (t = {t:g} s): {one_line(e)}"
    finally:
        progress.done()
        recorder.close()
        result = finish(summary(), status, error)
        recorder.write_summary(result)
    reraise(status, error, out_dir, result)
    return RunResult(out_dir, result)


def _finite(v: float):
    return v if np.isfinite(v) else None
