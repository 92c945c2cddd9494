"""Recorder benchmark: a recorded SUMO step against SUMO's own I/O floor, CSV and Parquet.

    python benchmarks/recorder.py [--n 1000] [--steps 200] [--smoke]

In libsumo, N off-road vehicles (benchmarks/scale.py's layout and set-up), one run prints the
mean CPU ms per step over ``--steps`` steps of:

* the floor: simulationStep plus getPosition, getAngle and moveToXY for every vehicle;
* the bridge step: ``Platoon.step()`` plus simulationStep, no recording;
* the recorded bridge step, recording to CSV, and to Parquet (closing the recorder included);
* of that, the time spent in the recorder (``Recorder.record`` calls and its close);

and the ratios to the floor. Means, not medians: the Parquet recorder writes in some steps
only (a part file about every second), and the mean includes those. ``--smoke``: N = 20, five
steps. With an older tree first on PYTHONPATH it measures that tree's recorder (one without
``format`` for CSV only).
"""

from __future__ import annotations

import argparse
import inspect
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
import scale  # noqa: E402  (the SUMO set-up and layout of the scale benchmark)


class TimedRecorder:
    """A Recorder whose record_command and close calls add up their CPU time."""

    def __init__(self, recorder):
        self.recorder, self.cpu_s = recorder, 0.0

    def record_command(self, *args, **kwargs):
        t = time.process_time()
        self.recorder.record_command(*args, **kwargs)
        self.cpu_s += time.process_time() - t

    def close(self):
        t = time.process_time()
        self.recorder.close()
        self.cpu_s += time.process_time() - t


def mean_ms(fn, steps: int, warmup: int = 3, after=None) -> float:
    """Mean CPU time of one call over ``steps`` calls (and ``after()`` once), ms."""
    for _ in range(warmup):
        fn()
    t = time.process_time()
    for _ in range(steps):
        fn()
    if after is not None:
        after()
    return (time.process_time() - t) / steps * 1e3


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, default=1000, help="vehicles (default 1000)")
    p.add_argument("--steps", type=int, default=200, help="steps a case (default 200)")
    p.add_argument("--smoke", action="store_true", help="N = 20, five steps: does it run?")
    a = p.parse_args()
    n, steps = (20, 5) if a.smoke else (a.n, a.steps)

    from rect_platoon.recording import Recorder

    formats = ["csv"]
    if "format" in inspect.signature(Recorder).parameters:
        formats.append("parquet")
    try:  # the recorder imports Arrow when it first records: not a step's cost
        import pyarrow.compute  # noqa: F401
        import pyarrow.parquet  # noqa: F401
    except ImportError:
        pass
    floor, bridge, _, close = scale.sumo_cases(n, "libsumo", "calls")
    fig = {}
    try:
        fig["floor"] = mean_ms(floor, steps)
        fig["bridge"] = mean_ms(bridge, steps)
        for fmt in formats:
            with tempfile.TemporaryDirectory() as tmp:
                rec = TimedRecorder(Recorder(tmp, **({"format": fmt} if fmt != "csv" else {})))
                bridge.platoon.recorder = rec
                try:
                    fig[f"recorded, {fmt}"] = mean_ms(bridge, steps, warmup=0, after=rec.close)
                finally:
                    bridge.platoon.recorder = None
                fig[f"of which recorder, {fmt}"] = rec.cpu_s / steps * 1e3
                if fmt == "csv":  # every row is there
                    rows = len(open(Path(tmp) / "trajectories.csv").readlines()) - 1
                    if rows != n * steps:
                        raise SystemExit(f"recorded {rows} rows, expected {n * steps}")
    finally:
        close()
    print(f"libsumo, N = {n} off-road vehicles, mean CPU ms per step over {steps} steps")
    for name, v in fig.items():
        print(f"{name:>24} {v:9.3f} ms  {v / fig['floor']:6.2f} x the floor")
    for fmt in formats:
        ratio = fig[f"recorded, {fmt}"] / fig["floor"]
        print(f"recorded bridge step, {fmt} / floor = {ratio:.2f} (goal <= 2)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
