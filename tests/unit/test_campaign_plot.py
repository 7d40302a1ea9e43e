#!/usr/bin/python3
"""scripts/campaign_plot.py lays out matrices of 1 x 1 up to 15 x 7, with one panel (FTC off
or on) and with two: no label box (tick labels, titles, the colour bar's label and ticks, the
title of the figure) overlaps another, or another panel, and every one is inside the figure.
Rendered with Debian's matplotlib (Agg), from criticality.csv files written here."""
import csv
import itertools
import os
import sys
import tempfile

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts"))
import campaign_plot  # noqa: E402


def write_matrix(folder, sensors, kinds, panels):
    os.makedirs(folder)
    with open(os.path.join(folder, "criticality.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["sensor", "kind", "runs", "failed", "degradation_ftc_off",
                    "degradation_ftc_on", "passive_fraction", "verdict"])
        for i, s in enumerate(campaign_plot.SENSORS[:sensors]):
            for j, k in enumerate(campaign_plot.KINDS[:kinds]):
                d = 1.0 + 3.7 * ((i * 7 + j) % 11)
                w.writerow([s, k, 2, 0, f"{d:.3g}" if "off" in panels else "",
                            f"{1 + 0.01 * j:.3g}" if "on" in panels else "", 0.4, "critical"])


def label_boxes(fig):
    """(axes index, what, bbox) of every label of the figure, in display units."""
    renderer = fig.canvas.get_renderer()
    out = []
    for n, ax in enumerate(fig.axes):
        texts = [("title", ax.title), ("xlabel", ax.xaxis.label), ("ylabel", ax.yaxis.label)]
        # The ticks drawn: those inside the view (a log colour bar lists decades beyond it).
        for axis, side in ((ax.xaxis, "xtick "), (ax.yaxis, "ytick ")):
            for tick in axis._update_ticks():
                for t in (tick.label1, tick.label2):
                    texts.append((side + t.get_text(), t))
        for what, t in texts:
            if t.get_visible() and t.get_text():
                out.append((n, what, t.get_window_extent(renderer)))
    out.append((-1, "suptitle", fig._suptitle.get_window_extent(renderer)))
    return out


def check(fig, name):
    fig.canvas.draw()
    problems = []
    boxes = label_boxes(fig)
    figure = fig.bbox
    panels = [(n, ax.get_window_extent()) for n, ax in enumerate(fig.axes)]
    for (n, what, b) in boxes:
        if b.x0 < figure.x0 - 1 or b.x1 > figure.x1 + 1 or b.y0 < figure.y0 - 1 or \
                b.y1 > figure.y1 + 1:
            problems.append(f"{name}: {what} of axes {n} leaves the figure")
        for m, p in panels:
            if m != n and b.overlaps(p):
                problems.append(f"{name}: {what} of axes {n} overlaps axes {m}")
    for (n, a, b), (m, c, d) in itertools.combinations(boxes, 2):
        if b.overlaps(d):
            problems.append(f"{name}: {a} (axes {n}) overlaps {c} (axes {m})")
    return problems


def main():
    problems = []
    with tempfile.TemporaryDirectory() as tmp:
        for sensors, kinds in [(1, 1), (1, 7), (2, 3), (15, 1), (15, 7)]:
            for panels in (["off", "on"], ["on"]):
                name = f"m{sensors}x{kinds}-{'-'.join(panels)}"
                folder = os.path.join(tmp, name)
                write_matrix(folder, sensors, kinds, panels)
                fig = campaign_plot.draw(folder)
                problems += check(fig, name)
                campaign_plot.plt.close(fig)
    for p in problems:
        print("FAIL:", p)
    print(f"campaign_plot layout: {len(problems)} overlaps in 10 figures")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
