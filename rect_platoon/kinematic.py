"""The kinematic backend: the closed loop qdot = u integrated by the project, no SUMO."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .core.controller import FormationController
from .metrics import FormationClock, formation_errors
from .progress import Progress, stop_at_step_end
from .recording import Recorder
from .scenario import Scenario


@dataclass(frozen=True)
class RunResult:
    """Where a run wrote its files, and its summary."""

    out_dir: Path
    summary: dict


def run(scenario: Scenario, out_dir, quiet: bool = True, record_format: str = "csv") -> RunResult:
    """Run a scenario headless; trajectories and obstacles are written as the run goes.

    An interrupt (Ctrl-C) stops the run cleanly: what was recorded stays, summary.json says
    ``"interrupted": true``, and the KeyboardInterrupt is raised again for the caller. The
    first Ctrl-C stops it after the step it is in (a second one at once). ``record_format``:
    "csv" or "parquet" (see :class:`~rect_platoon.recording.Recorder`).
    """
    with stop_at_step_end() as stop:
        return _run(scenario, out_dir, quiet, stop, record_format)


def _run(scenario: Scenario, out_dir, quiet: bool, stop, record_format="csv") -> RunResult:
    out_dir = Path(out_dir)
    agents, obstacles = scenario.agents, scenario.obstacles
    controller = FormationController(scenario.params, agents, scenario.formation)
    recorder = Recorder(out_dir, [f"agent{k}" for k in range(agents.n)], format=record_format)
    clock = FormationClock()
    q = scenario.initial.copy()
    steps = math.ceil(scenario.duration_s / scenario.step_s - 1e-9)
    wall0 = time.perf_counter()
    progress = Progress(scenario.duration_s, quiet, label=f"run {scenario.name}")
    min_agent, min_obstacle = np.inf, np.inf
    substeps = 0
    interrupted = False
    t = 0.0
    cmd = controller.command(0.0, q, obstacles)
    done = 0

    def observe(t, q, cmd, force=False):
        nonlocal min_agent, min_obstacle
        agent_gap, obstacle_gap = cmd.agent_gap_m, cmd.obstacle_gap_m
        min_agent = min(min_agent, float(agent_gap.min(initial=np.inf)))
        min_obstacle = min(min_obstacle, float(obstacle_gap.min(initial=np.inf)))
        clock.update(t, q, cmd.q_formation)
        if force or done % scenario.record_every == 0:
            recorder.record_command(t, q, agents, cmd, obstacles)

    try:
        observe(t, q, cmd, force=True)
        for done in range(1, steps + 1):
            dt = min(scenario.step_s, scenario.duration_s - t)
            q, _, ns = controller.step(t, q, dt, obstacles)
            obstacles = obstacles.advanced(dt)
            substeps += ns
            t = done * scenario.step_s if done < steps else scenario.duration_s
            # the record at time t shows the pose at t against the references at t
            cmd = controller.command(t, q, obstacles)
            observe(t, q, cmd, force=done == steps)
            progress.show(t)
            if stop.requested:
                raise KeyboardInterrupt
    except KeyboardInterrupt:
        interrupted = True
    finally:
        progress.done()
        recorder.close()
        q_form, _ = scenario.formation.reference(t)
        pos, head = formation_errors(q, q_form)
        summary = {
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
            "final_max_position_error_m": float(pos.max()),
            "final_max_heading_error_rad": float(head.max()),
            "final_position_errors_m": [float(v) for v in pos],
            "wall_time_s": time.perf_counter() - wall0,
            "interrupted": interrupted,
        }
        recorder.write_summary(summary)
    if interrupted:
        raise KeyboardInterrupt
    return RunResult(out_dir, summary)


def _finite(v: float):
    return v if np.isfinite(v) else None
