#!/usr/bin/python3
"""Plots the work-precision study written by tests/bench/work_precision.

    ./build/tests/bench/work_precision --out out/work-precision.csv
    scripts/work_precision.py out/work-precision.csv docs/work-precision.png

One panel per scenario: the largest relative error of the twelve body-acceleration statistics
(RMS and peak of z'', theta'', phi'' over 0-4 s and 0.25-4 s) against CVODE at rtol 1e-10,
against the wall time of the 4 s run; one line per method, its points the settings (rtol, or
the RK4 step). Errors below 1e-7 are drawn at 1e-7: that is the reference's own accuracy.
The passive-unilateral panel (the passive car on the unilateral tyre, its front wheels in the
air for over a third of the run) also counts the error of the four airborne fractions
(err_airborne): the target is that it and the twelve statistics stay within 1 % of CVODE.
"""
import csv
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

FLOOR = 1e-7
STYLE = {"bs32": ("o-", "tab:blue"), "dopri5": ("s-", "tab:green"),
         "cvode": ("^-", "tab:red"), "rk4": ("d--", "tab:gray")}


def main(src, dst):
    rows = list(csv.DictReader(open(src)))
    scenarios = list(dict.fromkeys(r["scenario"] for r in rows))
    fig, axes = plt.subplots(1, len(scenarios), figsize=(4.2 * len(scenarios), 4.2), squeeze=False)
    for ax, sc in zip(axes[0], scenarios):
        lines = defaultdict(list)
        for r in rows:
            if r["scenario"] == sc and r["ok"] == "1":
                # err_airborne: 0 with the linear tyre (a CSV from before the column has none).
                err = max(float(r["max_rel_error"]), float(r.get("err_airborne") or 0.0))
                lines[r["method"]].append((float(r["wall_s"]), max(err, FLOOR), r["setting"]))
        for method, pts in lines.items():
            marker, color = STYLE.get(method, (".-", None))
            xs, ys, labels = zip(*pts)
            ax.loglog(xs, ys, marker, color=color, label=method, ms=5)
            for x, y, lab in pts:
                ax.annotate(lab, (x, y), fontsize=6, xytext=(3, 2), textcoords="offset points")
        ax.axhline(1e-2, color="k", lw=0.6, ls=":")
        ax.set_title(sc)
        ax.set_xlabel("wall time of the 4 s run (s)")
        ax.grid(True, which="both", lw=0.3)
    axes[0][0].set_ylabel("max relative error of RMS/peak z'', θ'', φ'' (and airborne fractions)")
    axes[0][0].legend(fontsize=8)
    fig.suptitle("Work-precision: error against CVODE rtol 1e-10 (dotted: 1 %)")
    fig.tight_layout()
    fig.savefig(dst, dpi=110)
    print(f"work_precision: {dst}")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit("usage: scripts/work_precision.py IN.csv OUT.png")
    main(sys.argv[1], sys.argv[2])
