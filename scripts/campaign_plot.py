#!/usr/bin/python3
"""The criticality matrix of a campaign as a heat map: DIR/criticality.csv -> DIR/criticality.png.

    /usr/bin/python3 scripts/campaign_plot.py DIR

suspd --campaign and --merge run it when Debian's Python with matplotlib is there (the python3
on PATH may be another one, without matplotlib). One panel per fault-tolerance setting the
campaign ran; each cell's colour is its worst degradation (ratio to the fault-free run, log
scale), its text the ratio and the verdict's initial (n negligible, c compensated, d degraded,
C critical); a failed run shows as "fail".
"""
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.colors import LogNorm  # noqa: E402

SENSORS = ["heave", "pitch", "roll", "wheel_fr", "wheel_fl", "wheel_rr", "wheel_rl",
           "spool_fr", "spool_fl", "spool_rr", "spool_rl", "force_fr", "force_fl", "force_rr",
           "force_rl"]
KINDS = ["breakdown", "stuck", "offset", "gain", "drift", "noise", "outliers"]
INITIAL = {"negligible": "n", "compensated": "c", "degraded": "d", "critical": "C"}


def draw(folder):
    """The figure of folder/criticality.csv (None when it has no fault runs)."""
    with open(os.path.join(folder, "criticality.csv"), newline="") as f:
        rows = [r for r in csv.DictReader(f) if int(r["runs"]) > 0]
    if not rows:
        return None
    sensors = [s for s in SENSORS if any(r["sensor"] == s for r in rows)]
    kinds = [k for k in KINDS if any(r["kind"] == k for r in rows)]
    cell = {(r["sensor"], r["kind"]): r for r in rows}
    panels = [(col, title) for col, title in
              (("degradation_ftc_off", "FTC off"), ("degradation_ftc_on", "FTC on"))
              if any(r[col] for r in rows)]
    values = [float(r[c]) for r in rows for c, _ in panels if r[c]]
    lo = max(min(values + [1.0]), 1e-3)
    hi = max(values + [lo * 10])
    norm = LogNorm(vmin=min(lo, 0.9), vmax=max(hi, 2.0))

    # Sizes from the matrix, with a floor so that a 1 x 1 panel still holds its title and
    # labels; constrained layout places the labels, the panels and the colour bar so that none
    # overlaps another (the panels share the sensors: only the first one names them).
    panel_w = max(1.1 * len(kinds), 1.7)
    fig, axes = plt.subplots(1, len(panels), sharey=True, squeeze=False, layout="constrained",
                             figsize=(panel_w * len(panels) + 2.8,
                                      max(0.42 * len(sensors) + 2.2, 3.0)))
    image = None
    for n, (ax, (col, title)) in enumerate(zip(axes[0], panels)):
        grid = [[math.nan] * len(kinds) for _ in sensors]
        for i, s in enumerate(sensors):
            for j, k in enumerate(kinds):
                r = cell.get((s, k))
                if r and r[col]:
                    grid[i][j] = float(r[col])
        image = ax.imshow(grid, cmap="magma_r", norm=norm, aspect="auto")
        for i, s in enumerate(sensors):
            for j, k in enumerate(kinds):
                r = cell.get((s, k))
                if not r:
                    continue
                if not r[col]:
                    text = "fail" if int(r["failed"]) > 0 else ""
                else:
                    text = f"{float(r[col]):.3g}"
                # The verdict is the cell's (FTC on where the campaign ran it).
                text += "\n" + INITIAL.get(r["verdict"], "")
                v = grid[i][j]
                dark = not math.isnan(v) and norm(v) > 0.55
                ax.text(j, i, text, ha="center", va="center", fontsize=7,
                        color="white" if dark else "black")
        ax.set_xticks(range(len(kinds)), kinds, rotation=30, ha="right", rotation_mode="anchor")
        ax.set_yticks(range(len(sensors)), sensors)
        ax.tick_params(labelleft=n == 0)
        ax.set_title(title)
    fig.colorbar(image, ax=axes[0].tolist(), label="worst degradation (x fault-free)")
    name = os.path.basename(os.path.normpath(folder))
    fig.suptitle(f"criticality: {name}\n(n negligible, c compensated, d degraded, C critical)",
                 fontsize=9)
    return fig


def main(argv):
    if len(argv) != 2:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    folder = argv[1]
    fig = draw(folder)
    if fig is None:
        print(f"campaign_plot: {folder}/criticality.csv has no fault runs", file=sys.stderr)
        return 1
    out = os.path.join(folder, "criticality.png")
    fig.savefig(out, dpi=110, bbox_inches="tight")
    print(f"campaign_plot: wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
