"""The whole hostile-input table (issue 14): every field of every shipped scenario mutated,
plus the issue's hand-made cases; prints the counts by outcome and every case that is not a
clean error or a valid run. tests/test_fuzz_inputs.py runs a subset of the same table.

    python scripts/fuzz_inputs.py [--timeout 60] [--only SUBSTRING] [--verbose]

Exit code 0 when every case is a clean error or a valid run.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from fuzz_table import OUTCOMES, all_cases, run_table  # noqa: E402


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--timeout", type=float, default=60.0, help="per case, s (default 60)")
    p.add_argument("--only", default=None, help="only the cases whose name contains this")
    p.add_argument("--verbose", action="store_true", help="one line per case as it ends")
    args = p.parse_args()
    cases = [c for c in all_cases() if args.only is None or args.only in c.name]
    t0 = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="fuzz_inputs_") as tmp:
        by = run_table(cases, Path(tmp), args.timeout, log=print if args.verbose else None)
    print(f"\n{len(cases)} cases in {time.monotonic() - t0:.0f} s\n")
    print("| outcome | count |\n|---|---|")
    for o in OUTCOMES:
        print(f"| {o} | {len(by[o])} |")
    bad = [(o, c) for o in OUTCOMES[2:] for c in by[o]]
    for o, (name, detail, _) in bad:
        print(f"{o}: {name}: {detail}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
