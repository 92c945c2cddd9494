"""The plug-in's two other forms, with real SUMO: a TraCI step listener (SUMO calls it after
every simulationStep) and a context manager that closes it however the block ends, so that an
exception in a user's loop leaves the process able to run SUMO again."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from oracle import min_gaps
from test_plugin import _start  # what a user does: start SUMO, get a connection

from rect_platoon.core.formations import Formation
from rect_platoon.cosim import COLLISION_ARGS
from rect_platoon.recording import Recorder
from rect_platoon.sumo_bridge import Platoon, front_to_centre

ROOT = Path(__file__).resolve().parents[1]
OPEN = ROOT / "sumo_nets" / "open_area" / "open_area.net.xml"
ARGS = ["-n", str(OPEN), "--step-length", "0.1", *COLLISION_ARGS, "--no-step-log", "--no-warnings"]
# three slots in a line abreast, off the road, 20 m north of the open area's lane
FORM = dict(kind="line", n=3, origin_x_m=-100.0, origin_y_m=-280.0, first_offset_m=-6.0)


def _add_cars(conn, n=3):
    conn.route.add("r", ["WE"])
    conn.vehicletype.copy("DEFAULT_VEHTYPE", "agentX")
    conn.vehicletype.setLength("agentX", 3.0)
    conn.vehicletype.setWidth("agentX", 1.0)
    for k in range(n):
        conn.vehicle.add(f"a{k}", "r", typeID="agentX", departPos=str(200 - 10 * k))
    conn.simulationStep()


def _centres(conn, ids):
    out = []
    for v in ids:
        fx, fy = conn.vehicle.getPosition(v)
        x, y, _ = front_to_centre(fx, fy, conn.vehicle.getAngle(v), conn.vehicle.getLength(v))
        out.append((float(x), float(y)))
    return np.array(out)


@pytest.mark.parametrize("api", ["libsumo", "traci"])
def test_step_listener_drives_the_platoon(api, tmp_path):
    conn = _start(api, ARGS, f"listener_{api}")
    with_listener = None
    try:
        _add_cars(conn)
        form = Formation(**FORM)
        with Platoon(
            conn, form, vtype="agentX", sensing_range_m=15.0, recorder=Recorder(tmp_path)
        ) as platoon:
            with_listener = conn.addStepListener(platoon)
            assert with_listener is not None  # SUMO took it as a StepListener
            for _ in range(150):
                conn.simulationStep()  # SUMO calls platoon.step() after each
            steps = platoon.steps
            q = _centres(conn, platoon.ids)
            conn.removeStepListener(with_listener)
            summary = platoon.summary()
    finally:
        conn.close()
    assert steps == 150
    ref, _ = form.reference(0.0)
    assert np.hypot(*(q - ref[:, :2]).T).max() < 0.5  # they reached their off-road places
    assert summary["vehicles_lost"] == [] and summary["sumo_collision_count"] == 0
    aa, _ = min_gaps(tmp_path)  # shapely on the recorded CSV
    assert aa > 0


def test_context_manager_closes_on_an_exception_and_libsumo_runs_again(tmp_path):
    # libsumo runs one simulation per process: the whole story runs in a fresh one
    code = textwrap.dedent(
        f"""
        import sys
        sys.path.insert(0, {str(ROOT / "tests")!r})
        import libsumo
        import numpy as np
        from test_plugin_forms import ARGS, FORM, _add_cars
        from rect_platoon.core.formations import Formation
        from rect_platoon.recording import Recorder
        from rect_platoon.sumo_bridge import Platoon, sumo_binary

        def run(out, fail_at):
            libsumo.start([sumo_binary(), *ARGS])
            try:
                _add_cars(libsumo)
                with Platoon(libsumo, Formation(**FORM), vtype="agentX",
                             sensing_range_m=15.0, recorder=Recorder(out)) as platoon:
                    for k in range(60):
                        libsumo.simulationStep()
                        platoon.step()
                        if k == fail_at:
                            raise RuntimeError("the user's loop failed")
                    return platoon.steps
            finally:
                print("left in SUMO:", len(libsumo.vehicle.getIDList()))
                libsumo.close()

        try:
            run({str(tmp_path / "first")!r}, fail_at=40)  # the cars are off-road by then
        except RuntimeError as e:
            print("raised:", e)
        print("second run steps:", run({str(tmp_path / "second")!r}, fail_at=-1))
        """
    )
    r = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=300, cwd=ROOT
    )
    assert r.returncode == 0, r.stderr[-2000:]  # a segfault is -11
    assert "raised: the user's loop failed" in r.stdout
    # the with-block closed the platoon on the exception: its cars are out of SUMO
    assert r.stdout.splitlines()[0] == "left in SUMO: 0"
    assert "second run steps: 60" in r.stdout
    # the first run's records were closed with every step it made
    assert (tmp_path / "first" / "trajectories.csv").read_text().count("\n") == 1 + 41 * 3
