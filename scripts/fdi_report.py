#!/usr/bin/python3
"""The fault detector's benchmark, from the runs.csv of the fdi-* campaigns.

  fdi_report.py --campaigns DIR --out DIR

DIR holds fdi-benchmark/, fdi-roc/, fdi-roc-false-alarms/, fdi-false-alarms/ and
fdi-closed-loop/, each a `suspd --campaign` output (scripts/fdi_benchmark.sh makes them).
Writes OUT/benchmark.md (every table), OUT/roc.png and OUT/benchmark.json (the headline
figures). A run counts as detected when the detector alarmed at or after the fault's onset and
not before it (an alarm before it is a false alarm); as isolated right when the sensors it ever
isolated are exactly the faulty one, or, for a wheel sensor or a load cell, exactly its
corner's pair (docs/concepts.md, "Fault detection": the two are not isolable from each other).
Needs numpy and matplotlib (Debian packages).
"""
import argparse
import csv
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

SENSORS = ["heave", "pitch", "roll", "wheel_fr", "wheel_fl", "wheel_rr", "wheel_rl", "spool_fr",
           "spool_fl", "spool_rr", "spool_rl", "force_fr", "force_fl", "force_rr", "force_rl"]


def expected_isolation(sensor):
    """The set the README says the detector isolates for a fault of `sensor`."""
    if sensor.startswith("wheel_") or sensor.startswith("force_"):
        corner = sensor.split("_")[1]
        return {"wheel_" + corner, "force_" + corner}
    return {sensor}


def rows_of(path):
    if not os.path.exists(path):
        sys.exit(f"fdi_report: {path}: missing; run scripts/fdi_benchmark.sh first")
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def num(text):
    return float(text) if text not in ("", None) else math.nan


class Outcome:
    """What the detector did in one fault row."""

    def __init__(self, r):
        self.sensor, self.kind, self.magnitude = r["sensor"], r["kind"], r["magnitude"]
        self.onset = num(r["onset_s"])
        first = num(r["fdi_first_alarm_s"])
        self.early = math.isfinite(first) and first < self.onset - 1e-9
        self.detected = math.isfinite(first) and not self.early
        self.detection_delay = first - self.onset if self.detected else math.nan
        isolated = {s for s in r["fdi_isolated"].split(";") if s}
        self.isolated_right = self.detected and isolated == expected_isolation(self.sensor)
        iso = num(r["fdi_isolation_s"])
        self.isolation_delay = iso - self.onset if self.isolated_right and math.isfinite(iso) else math.nan
        self.ok = r["status"] == "ok"


def quantile(values, q):
    v = [x for x in values if math.isfinite(x)]
    return float(np.quantile(v, q)) if v else math.nan


def ms(x):
    return "-" if not math.isfinite(x) else f"{1e3 * x:.1f}"


def pct(n, d):
    return f"{100.0 * n / d:.0f} %" if d else "-"


def magnitude_value(label):
    """'value=0.002' -> 0.002 (for sorting and the 95 % table)."""
    try:
        return float(label.split("=", 1)[1])
    except (IndexError, ValueError):
        return math.nan


def table(lines, header, rows):
    lines += ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(x) for x in r) + " |" for r in rows]
    lines.append("")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--campaigns", required=True)
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    path = lambda name: os.path.join(a.campaigns, name, "runs.csv")  # noqa: E731
    head = {}
    md = ["# The fault detector's benchmark", "",
          "Made by `scripts/fdi_benchmark.sh` from five campaigns (`scenarios/campaigns/fdi-*.yaml`), "
          "run in-process by `suspd --campaign`: the detector of `estimation/fault_detector.hpp` with its "
          "default tuning, in the loop (fault tolerance on, `ftc.source: detector`) unless a table says "
          "otherwise. A fault run counts as **detected** when an alarm came at or after the onset and none "
          "before it, and as **isolated right** when the sensors the detector ever isolated are exactly the "
          "faulty one, or for a wheel sensor or a load cell exactly its corner's pair (README, \"Fault "
          "detection\"). Delays are from the onset, at the 10 kHz sample rate.", ""]

    # 1. Detection per sensor x kind x magnitude (fdi-benchmark).
    runs = [Outcome(r) for r in rows_of(path("fdi-benchmark")) if r["role"] == "fault"]
    kinds = []
    for o in runs:
        if o.kind not in kinds:
            kinds.append(o.kind)
    md += ["## Detection and isolation per sensor, kind and magnitude", "",
           "`fdi-benchmark`: each cell is 20 runs (ISO 8608 A-D at 20 m/s × onsets 0.6-1.4 s, 2 s runs).", ""]
    rows, smallest = [], []
    all_bs = {"runs": 0, "detected": 0, "isolated": 0}
    det_delays, iso_delays = [], []
    for s in SENSORS:
        for k in kinds:
            cell = [o for o in runs if o.sensor == s and o.kind == k]
            mags = sorted({o.magnitude for o in cell}, key=lambda m: (magnitude_value(m), m))
            for m in mags:
                c = [o for o in cell if o.magnitude == m]
                n, d = len(c), sum(o.detected for o in c)
                i = sum(o.isolated_right for o in c)
                early = sum(o.early for o in c)
                failed = sum(not o.ok for o in c)
                dd = [o.detection_delay for o in c]
                idl = [o.isolation_delay for o in c]
                if k in ("breakdown", "stuck"):
                    all_bs["runs"] += n
                    all_bs["detected"] += d
                    all_bs["isolated"] += i
                det_delays += dd
                iso_delays += idl
                rows.append((s, k, m or "-", n, pct(d, n), pct(i, n), n - d - early, early, failed,
                             f"{ms(quantile(dd, 0.5))} / {ms(quantile(dd, 0.95))}",
                             f"{ms(quantile(idl, 0.5))} / {ms(quantile(idl, 0.95))}"))
            if k in ("offset", "gain"):
                # For a gain the fault grows as it departs from 1: the list runs 0.99 .. 0.8.
                ordered = mags if k == "offset" else sorted(mags, key=lambda m: -magnitude_value(m))
                found = None
                for m in ordered:
                    c = [o for o in cell if o.magnitude == m]
                    if c and sum(o.detected for o in c) >= 0.95 * len(c):
                        found = m
                        break
                smallest.append((s, k, found or f"none up to {ordered[-1]}" if ordered else "-"))
    table(md, ["sensor", "kind", "magnitude", "runs", "detected", "isolated right", "missed",
               "alarm before onset", "failed", "detection delay median / p95 [ms]",
               "isolation delay median / p95 [ms]"], rows)
    head["breakdown_stuck_runs"] = all_bs["runs"]
    head["breakdown_stuck_detected"] = all_bs["detected"]
    head["breakdown_stuck_isolated_right"] = all_bs["isolated"]
    head["detection_delay_median_ms"] = 1e3 * quantile(det_delays, 0.5)
    head["detection_delay_p95_ms"] = 1e3 * quantile(det_delays, 0.95)
    head["isolation_delay_median_ms"] = 1e3 * quantile(iso_delays, 0.5)
    head["isolation_delay_p95_ms"] = 1e3 * quantile(iso_delays, 0.95)
    md += ["## The smallest magnitude detected in 95 % of cases", "",
           "Per sensor and kind, the smallest offset (in the sensor group's units, on both states it "
           "gives) and the gain nearest 1 that the detector found in at least 19 of 20 runs.", ""]
    table(md, ["sensor", "kind", "smallest magnitude detected in >= 95 %"], smallest)
    md += [f"Breakdowns and stuck readings: {all_bs['detected']} of {all_bs['runs']} detected, "
           f"{all_bs['isolated']} isolated right. All kinds and magnitudes: detection delay median "
           f"{head['detection_delay_median_ms']:.1f} ms, p95 {head['detection_delay_p95_ms']:.1f} ms; "
           f"isolation delay median {head['isolation_delay_median_ms']:.1f} ms, p95 "
           f"{head['isolation_delay_p95_ms']:.1f} ms (over the runs detected, and isolated right).", ""]

    # 2. False alarms per hour of fault-free driving (fdi-false-alarms, the default tuning).
    fa = [r for r in rows_of(path("fdi-false-alarms")) if r["role"] == "fault_free"]
    md += ["## False alarms in fault-free driving", "",
           "`fdi-false-alarms`: the active car on ISO 8608 A-D at 15 and 25 m/s, 450 s each, the detector "
           "in the loop (it arms at 0.5 s).", ""]
    rows, total_h, total_alarms = [], 0.0, 0
    for r in fa:
        h = num(r["sim_s"]) / 3600.0
        total_h += h
        total_alarms += int(r["fdi_alarms"])
        rows.append((r["road"], r["speed_m_s"], f"{num(r['sim_s']):.0f}", r["fdi_alarms"], r["fdi_alarm_samples"]))
    table(md, ["road", "speed [m/s]", "driven [s]", "alarms", "samples in alarm"], rows)
    head["false_alarm_hours"] = total_h
    head["false_alarms"] = total_alarms
    md += [f"**{total_alarms} false alarms in {total_h:.2f} h** of fault-free driving: "
           f"{total_alarms / total_h if total_h else math.nan:.3g} per hour.", ""]

    # 3. ROC: detection (fdi-roc) against false alarms (fdi-roc-false-alarms) per threshold scale,
    # one curve per fault size (1/20 and 1/5 of each sensor's default threshold: the first and
    # second of its group's magnitudes).
    key = "fdi.threshold_scale"
    roc_runs = [r for r in rows_of(path("fdi-roc")) if r["role"] == "fault"]
    roc_fa = rows_of(path("fdi-roc-false-alarms"))
    scales = sorted({num(r[key]) for r in roc_runs})
    sizes = {}
    for r in roc_runs:
        sizes.setdefault(r["sensor"], set()).add(magnitude_value(r["magnitude"]))
    rank = {s: sorted(v) for s, v in sizes.items()}
    size_names = ["1/20 of the threshold", "1/5 of the threshold"]
    rows, curves = [], {n: [] for n in size_names}
    for sc in scales:
        free = [r for r in roc_fa if r["role"] == "fault_free" and num(r[key]) == sc]
        hours = sum(num(r["sim_s"]) for r in free) / 3600.0
        alarms = sum(int(r["fdi_alarms"]) for r in free)
        rate = alarms / hours if hours else math.nan
        cells = []
        for j, name in enumerate(size_names):
            f = [Outcome(r) for r in roc_runs if num(r[key]) == sc
                 and rank[r["sensor"]].index(magnitude_value(r["magnitude"])) == j]
            det = sum(o.detected for o in f) / len(f) if f else math.nan
            iso = sum(o.isolated_right for o in f) / len(f) if f else math.nan
            curves[name].append((sc, rate, det, iso))
            cells += [f"{100 * det:.1f} % / {100 * iso:.1f} %"]
        rows.append((f"{sc:g}", *cells, f"{hours:.3f}", alarms, f"{rate:.3g}"))
    md += ["## ROC: every threshold scaled together", "",
           "`fdi-roc`: offsets of 1/20 and 1/5 of each sensor's default threshold on each of the 15 "
           "sensors (ISO A-D at 20 m/s, 3 onsets: 180 runs per size and scale); `fdi-roc-false-alarms`: "
           "8 minutes of fault-free driving per scale (ISO A-D at 15 and 25 m/s). "
           "`fdi.threshold_scale` multiplies every threshold; 1 is the default.", "", "![ROC](roc.png)", ""]
    table(md, ["threshold scale"] + [f"offset {n}: detected / isolated right" for n in size_names]
          + ["fault-free hours", "false alarms", "false alarms / h"], rows)
    # Left: the ROC itself (false alarms per hour against detection, one point per scale);
    # right: both against the scale, where the points the ROC piles up at 0 false alarms part.
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 5))
    for (name, pts), style in zip(curves.items(), ["o-", "s-"]):
        x = [max(p[1], 0.0) for p in pts]
        ax.plot(x, [100 * p[2] for p in pts], style, label=f"offset {name}: detected")
        ax.plot(x, [100 * p[3] for p in pts], style[0] + ":", alpha=0.6, label=f"offset {name}: isolated right")
        bx.semilogx([p[0] for p in pts], [100 * p[2] for p in pts], style, label=f"offset {name}: detected")
        bx.semilogx([p[0] for p in pts], [100 * p[3] for p in pts], style[0] + ":", alpha=0.6,
                    label=f"offset {name}: isolated right")
    ax.set_xscale("symlog", linthresh=1.0)
    ax.set_xlabel("false alarms per hour of fault-free driving (ISO A-D, 15 and 25 m/s)")
    ax.set_ylabel("fault runs (%)")
    ax.set_ylim(-2, 105)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    ax.set_title("ROC as every threshold is scaled × 0.01 .. 4")
    first = next(iter(curves.values()))
    fx = bx.twinx()
    fx.semilogx([p[0] for p in first], [p[1] for p in first], "k^--", label="false alarms / h (right)")
    fx.set_ylabel("false alarms per hour")
    bx.axvline(1.0, color="grey", lw=0.8)
    bx.set_xlabel("fdi.threshold_scale (1: the default)")
    bx.set_ylabel("fault runs (%)")
    bx.set_ylim(-2, 105)
    bx.grid(alpha=0.3)
    lines = bx.get_legend_handles_labels()
    more = fx.get_legend_handles_labels()
    bx.legend(lines[0] + more[0], lines[1] + more[1], loc="center right", fontsize=8)
    bx.set_title("Detection and false alarms against the scale")
    fig.tight_layout()
    fig.savefig(os.path.join(a.out, "roc.png"), dpi=110)
    plt.close(fig)
    head["roc"] = {name: [{"threshold_scale": p[0], "false_alarms_per_h": p[1], "detected": p[2],
                           "isolated_right": p[3]} for p in pts] for name, pts in curves.items()}

    # 4. The closed loop: no FTC, FTC on ground truth, FTC on the detector (fdi-closed-loop).
    cl = [r for r in rows_of(path("fdi-closed-loop")) if r["role"] == "fault"]
    md += ["## The closed loop with the detector acting", "",
           "`fdi-closed-loop`: the paper's road, each sensor with each of the 7 kinds at `sensor-faults`' "
           "magnitudes from 0.5 s; RMS over 1-4 s as a ratio to the fault-free car, the worst of the 7 "
           "kinds, without fault tolerance, with it told by ground truth (the paper's assumption, the upper "
           "bound) and with it told by the detector.", ""]
    rows = []
    worst_gap = 0.0
    for s in SENSORS:
        cells = []
        for metric in ["zdd_rms_m_s2_vs_ref", "thetadd_rms_rad_s2_vs_ref", "phidd_rms_rad_s2_vs_ref"]:
            def worst(pred):
                v = [num(r[metric]) for r in cl if r["sensor"] == s and pred(r)]
                return max(v) if v else math.nan
            off = worst(lambda r: r["ftc"] == "off" and r["ftc.source"] == "truth")
            truth = worst(lambda r: r["ftc"] == "on" and r["ftc.source"] == "truth")
            det = worst(lambda r: r["ftc"] == "on" and r["ftc.source"] == "detector")
            worst_gap = max(worst_gap, det / truth - 1.0 if truth else 0.0)
            cells.append(f"{off:.3g} / {truth:.3g} / {det:.3g}")
        rows.append((s, *cells))
    table(md, ["sensor", "RMS zdd: off / truth / detector", "RMS thetadd: off / truth / detector",
               "RMS phidd: off / truth / detector"], rows)
    head["closed_loop_worst_detector_vs_truth"] = worst_gap
    md += [f"The detector's closed loop is at most {100 * worst_gap:.1f} % worse than ground truth's in any "
           "sensor and axis (worst kind).", ""]

    with open(os.path.join(a.out, "benchmark.md"), "w") as f:
        f.write("\n".join(md))
    with open(os.path.join(a.out, "benchmark.json"), "w") as f:
        json.dump(head, f, indent=1)
    print(f"fdi_report: breakdown/stuck {all_bs['detected']}/{all_bs['runs']} detected, "
          f"{all_bs['isolated']} isolated right; {total_alarms} false alarms in {total_h:.2f} h; "
          f"wrote {a.out}/benchmark.md, roc.png")


if __name__ == "__main__":
    main()
