"""docs/street_crossing.png: the SUMO street run (seed 0, 0.1 s) at the first zebra.

python scripts/street_figure.py [--out docs/street_crossing.png]
"""

from __future__ import annotations

import argparse
import tempfile

from rect_platoon.analysis.plots import plot_snapshots
from rect_platoon.runner import run
from rect_platoon.scenario import load


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default="docs/street_crossing.png")
    a = p.parse_args()
    with tempfile.TemporaryDirectory() as d:
        result = run(load("scenarios/street_parked_pedestrians.toml"), d)
        fig = plot_snapshots(result, times=[19, 25, 31], layout="overlay")
        ax = fig.axes[0]
        ax.set_xlim(120, 260)  # the parked cars before the zebra at x = 200, and past it
        ax.set_ylim(-14, 14)
        fig.set_size_inches(11, 3.6)
        fig.savefig(a.out, dpi=90)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
