"""Running the command line the way a user does: ``python -m rect_platoon ...`` from the
repository root, in its own process."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LINE = ROOT / "scenarios" / "paper_line_obstacles.toml"


def cli(*args, **kw):
    return subprocess.run(
        [sys.executable, "-m", "rect_platoon", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=ROOT,
        check=False,
        **kw,
    )
