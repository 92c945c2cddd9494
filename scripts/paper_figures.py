"""The paper's four figures as the project draws them from its own runs: docs/fig_*.png.

    python scripts/paper_figures.py [--out docs] [--runs runs/paper_figures]

Each scenario in scenarios/ runs as its file says (seed 1, 0.05 s steps; the line for 35 s,
the span of the paper's Fig. 8), then :func:`rect_platoon.analysis.plots.paper_figure` draws
it. The PNGs are palette-quantised to stay small.
"""

from __future__ import annotations

import argparse
import io
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FIGURES = {
    # scenario: (output name, duration override, title)
    "paper_lattice": ("fig4_lattice", None, "lattice, as the paper's Fig. 4"),
    "paper_circle": ("fig5_circle", None, "circle, as the paper's Fig. 5"),
    "paper_multicircle": ("fig6_multicircle", None, "multi-circle, as the paper's Fig. 6"),
    "paper_line_obstacles": ("fig7_8_line_obstacles", 35.0, "line past five obstacles, as "
                             "the paper's Figs. 7-8"),
}  # fmt: skip


def save_small_png(fig, path: Path, dpi: int = 100) -> None:
    from PIL import Image

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    buf.seek(0)
    img = Image.open(buf).convert("RGB").quantize(colors=128, method=Image.Quantize.MEDIANCUT)
    img.save(path, optimize=True)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "docs"))
    ap.add_argument("--runs", default=str(ROOT / "runs" / "paper_figures"))
    args = ap.parse_args()
    from rect_platoon.analysis.plots import paper_figure
    from rect_platoon.kinematic import run
    from rect_platoon.scenario import load

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for name, (fig_name, duration, title) in FIGURES.items():
        sc = load(ROOT / "scenarios" / f"{name}.toml").with_overrides(duration_s=duration)
        result = run(sc, Path(args.runs) / name)
        s = result.summary
        fig = paper_figure(result, title=f"{name}: {title} (seed {sc.seed}, {sc.step_s:g} s steps)")
        path = out / f"{fig_name}.png"
        save_small_png(fig, path)
        print(
            f"{path}: formation {s['formation_time_s']} s, least agent gap "
            f"{s['min_agent_gap_m']:.3f} m, least obstacle gap {s['min_obstacle_gap_m']}, "
            f"{path.stat().st_size / 1024:.0f} kB"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
