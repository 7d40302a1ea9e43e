#!/usr/bin/python3
"""The fault detector's robustness to model error, from the robustness campaigns' runs.csv.

  fdi_robust_report.py --campaigns DIR --out DIR

DIR holds the outputs of the campaigns of scenarios/campaigns/robustness/ (each a
`suspd --campaign` output directory named after its spec file; scripts/fdi_robustness.sh makes
them). Writes OUT/robustness.md (every table, each target against its measured figure),
OUT/robustness-roc.png (the ROC curves, one per uncertainty level) and OUT/robustness.json
(the headline figures).

Counting, as scripts/fdi_report.py does: a fault run is **detected** when an alarm came at or
after the onset and none before it; **isolated right** when the sensors the detector ever
isolated are exactly the faulty one, or for a wheel sensor or a load cell exactly its corner's
pair (the two are not isolable from each other). A **false alarm** is an alarm episode in a
fault-free run. Needs numpy and matplotlib (Debian packages).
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

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
# The detector benchmark's own counting rules and table helpers: one definition of
# "isolated right" and of the delay quantiles for both reports.
from fdi_report import expected_isolation, ms, quantile, table  # noqa: E402

LEVELS = ["05", "10", "20"]
GROUPS = ["masses", "springs", "dampers", "tyres", "hydraulics"]
SENSORS = ["heave", "pitch", "roll", "wheel_fr", "wheel_fl", "wheel_rr", "wheel_rl", "spool_fr",
           "spool_fl", "spool_rr", "spool_rl", "force_fr", "force_fl", "force_rr", "force_rl"]
# The sensors whose breakdowns the target asks to isolate within 20 ms.
TARGET_SENSORS = ["heave", "pitch", "roll", "spool_fr", "spool_fl", "spool_rr", "spool_rl"]




def rows_of(campaigns, name, required=True):
    path = os.path.join(campaigns, name, "runs.csv")
    if not os.path.exists(path):
        if required:
            sys.exit(f"fdi_robust_report: {path}: missing; run scripts/fdi_robustness.sh first")
        return None
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def num(text):
    try:
        return float(text) if text not in ("", None) else math.nan
    except ValueError:
        return math.nan


def model_point(r):
    """'exact', or the one group that is off and its signed fraction: 'masses -10 %'."""
    for g in GROUPS:
        v = num(r.get("model.error." + g, ""))
        if math.isfinite(v) and v != 0.0:
            return f"{g} {100 * v:+.0f} %"
    return "exact"


class Outcome:
    def __init__(self, r):
        self.sensor, self.kind, self.magnitude = r["sensor"], r["kind"], r["magnitude"]
        self.onset = num(r["onset_s"])
        self.point = model_point(r)
        self.road, self.speed = r["road"], r["speed_m_s"]
        first = num(r["fdi_first_alarm_s"])
        self.early = math.isfinite(first) and first < self.onset - 1e-9
        self.detected = math.isfinite(first) and not self.early
        self.detection_delay = first - self.onset if self.detected else math.nan
        isolated = {s for s in r["fdi_isolated"].split(";") if s}
        self.isolated_right = self.detected and isolated == expected_isolation(self.sensor)
        iso = num(r["fdi_isolation_s"])
        self.isolation_delay = iso - self.onset if self.isolated_right and math.isfinite(iso) else math.nan
        self.ok = r["status"] == "ok"
        self.passive_fraction = num(r["passive_fraction"])






def against_passive(runs, head, key):
    """The run with the largest finite passive fraction and the runs not below passive, both
    also recorded in head under key."""
    worst = max(runs, key=lambda o: o.passive_fraction if math.isfinite(o.passive_fraction) else -1)
    over = [o for o in runs if not (o.passive_fraction < 1.0)]
    head[f"{key}_worst_passive_fraction"] = worst.passive_fraction
    head[f"{key}_rows_not_below_passive"] = len(over)
    return worst, over


def pct(n, d):
    return f"{100.0 * n / d:.1f} %" if d else "-"




def verdict(ok):
    return "**met**" if ok else "**missed**"


def false_alarms(rows):
    """(alarms, hours, per-point dict) over the fault-free rows."""
    alarms, hours, per = 0, 0.0, {}
    for r in rows:
        if r["role"] != "fault_free" or r["status"] != "ok":
            continue
        a, h = int(num(r["fdi_alarms"]) or 0), num(r["sim_s"]) / 3600.0
        alarms += a
        hours += h
        p = per.setdefault((model_point(r), r["road"], r["speed_m_s"]), [0, 0.0])
        p[0] += a
        p[1] += h
    return alarms, hours, per


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--campaigns", required=True)
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    head = {}
    md = ["# The fault detector under model error", "",
          "Made by `scripts/fdi_robustness.sh` from the campaigns of `scenarios/campaigns/robustness/`, "
          "run in-process by `suspd --campaign`. In every run the model the controller, the observer and "
          "the detector are built from (`model:`) is off from the car in one parameter group at a time "
          "(masses and inertias, springs, dampers, tyres, hydraulics; `model.error.<group>`), at each sign, "
          "and the detector is told the level it must cover (`model.uncertainty.<group>`); the sensors "
          "carry their realistic noise (`sensors.noise: realistic`) unless a table says otherwise. Fault "
          "tolerance is on, acting on the detector's isolations (`ftc.source: detector`). "
          "docs/fdi-robust.md describes the detector; docs/model-error.md the keys.", "",
          "A fault run is **detected** when an alarm came at or after the onset and none before it, and "
          "**isolated right** when the sensors the detector ever isolated are exactly the faulty one, or for "
          "a wheel sensor or a load cell exactly its corner's pair. A **false alarm** is an alarm episode in "
          "a fault-free run. Delays are from the onset, at the 10 kHz sample rate.", ""]

    targets = []

    # 1. False alarms per level.
    md += ["## False alarms in fault-free driving", "",
           "`false-alarms-LL`: ISO 8608 A-D at 15 and 25 m/s, 45 s per run, 11 model points (exact, then "
           "each group at -LL % and +LL %): 88 runs, 1.1 h per level.", ""]
    rows = []
    missing = []
    for lv in LEVELS:
        data = rows_of(a.campaigns, f"false-alarms-{lv}", required=False)
        if data is None:
            missing.append(f"false-alarms-{lv}")
            continue
        n, h, per = false_alarms(data)
        head[f"false_alarms_{lv}"] = n
        head[f"false_alarm_hours_{lv}"] = h
        worst = sorted(((v[0], k) for k, v in per.items()), reverse=True)[:3]
        worst_text = "; ".join(f"{k[0]}, {k[1]} {k[2]} m/s: {c}" for c, k in worst if c) or "none"
        rows.append((f"±{int(lv)} %", f"{h:.2f}", n, f"{n / h:.3g}" if h else "-", worst_text))
        if lv == "10":
            targets.append(("0 false alarms in 1 h, every group 10 % off (each sign), realistic noise, "
                            "ISO A-D", f"{n} in {h:.2f} h", verdict(n == 0 and h >= 1.0)))
    table(md, ["model error", "driven [h]", "false alarms", "per hour", "worst points (alarms)"], rows)

    # Per group at 10 %.
    data = rows_of(a.campaigns, "false-alarms-10", required=False) or []
    _, _, per = false_alarms(data)
    by_point = {}
    for (point, _road, _speed), (c, h) in per.items():
        b = by_point.setdefault(point, [0, 0.0])
        b[0] += c
        b[1] += h
    md += ["Per model point at ±10 % (all roads and speeds):", ""]
    table(md, ["model point", "driven [h]", "false alarms"],
          [(p, f"{v[1]:.2f}", v[0]) for p, v in sorted(by_point.items())])

    # 2. Detection and isolation per level and sensor.
    md += ["## Detection and isolation of breakdowns", "",
           "`detection-LL`: every sensor's breakdown at 0.3, 0.6 or 1.0 s, ISO 8608 A-D at 20 m/s, 2 s "
           "runs, 11 model points: 132 runs per sensor and level.", ""]
    for lv in LEVELS:
        data = rows_of(a.campaigns, f"detection-{lv}", required=False)
        if data is None:
            missing.append(f"detection-{lv}")
            continue
        runs = [Outcome(r) for r in data if r["role"] == "fault"]
        rows = []
        tgt_n = tgt_in20 = 0
        early_at_03 = isolated_at_03 = n_at_03 = 0
        for s in SENSORS:
            c = [o for o in runs if o.sensor == s]
            if not c:
                continue
            n = len(c)
            d = sum(o.detected for o in c)
            i = sum(o.isolated_right for o in c)
            within = sum(o.isolated_right and o.isolation_delay <= 0.020 + 1e-9 for o in c)
            early = sum(o.early for o in c)
            if s in TARGET_SENSORS:
                tgt_n += n
                tgt_in20 += within
            for o in c:
                if abs(o.onset - 0.3) < 1e-9:
                    n_at_03 += 1
                    isolated_at_03 += o.isolated_right and o.onset + o.isolation_delay < 0.35
            dd = [o.detection_delay for o in c]
            idl = [o.isolation_delay for o in c]
            rows.append((s, n, pct(d, n), pct(i, n), pct(within, n), early,
                         f"{ms(quantile(dd, 0.5))} / {ms(quantile(dd, 0.95))}",
                         f"{ms(quantile(idl, 0.5))} / {ms(quantile(idl, 0.95))}"))
        md += [f"### Model ±{int(lv)} %", ""]
        table(md, ["sensor", "runs", "detected", "isolated right", "isolated within 20 ms",
                   "alarm before onset", "detection delay median / p95 [ms]",
                   "isolation delay median / p95 [ms]"], rows)
        head[f"body_lvdt_isolated_20ms_{lv}"] = tgt_in20 / tgt_n if tgt_n else math.nan
        head[f"isolated_before_0.35_of_onset_0.3_{lv}"] = isolated_at_03 / n_at_03 if n_at_03 else math.nan
        if lv == "10":
            targets.append(("heave, pitch, roll and LVDT breakdowns isolated within 20 ms in >= 95 % of "
                            "runs (model 10 % off, noise)", pct(tgt_in20, tgt_n),
                            verdict(tgt_n and tgt_in20 >= 0.95 * tgt_n)))
            on03 = [o for o in runs if abs(o.onset - 0.3) < 1e-9 and o.sensor in TARGET_SENSORS]
            ok03 = sum(o.isolated_right and o.onset + o.isolation_delay < 0.35 for o in on03)
            targets.append(("a fault at 0.3 s isolated before 0.35 s (heave, pitch, roll, LVDT "
                            "breakdowns at 0.3 s, model 10 % off)", pct(ok03, len(on03)),
                            verdict(on03 and ok03 == len(on03))))

    # 3. ROC per level.
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    md += ["## The trade-off: ROC per uncertainty level", "",
           "`roc-LL`: every threshold scaled together (`fdi.threshold_scale` 0.25-4) with the model on two "
           "corners of the ±LL % box (masses +, dampers -, tyres +, hydraulics -, springs at each sign); "
           "fault-free runs give the false alarms per hour, offsets of 1× and 3× each sensor's fixed "
           "threshold from 1.0 s the detection rate (ISO A-D, 20 m/s, 5 s). `robustness-roc.png` draws it.",
           ""]
    key = "fdi.threshold_scale"
    rows = []
    for lv in LEVELS:
        data = rows_of(a.campaigns, f"roc-{lv}", required=False)
        if data is None:
            missing.append(f"roc-{lv}")
            continue
        scales = sorted({num(r[key]) for r in data if math.isfinite(num(r.get(key, "")))})
        xs, ys = [], []
        for sc in scales:
            at = [r for r in data if num(r[key]) == sc]
            n, h, _ = false_alarms(at)
            faults = [Outcome(r) for r in at if r["role"] == "fault"]
            det = sum(o.detected for o in faults)
            rate = det / len(faults) if faults else math.nan
            fa_h = n / h if h else math.nan
            xs.append(fa_h)
            ys.append(rate)
            rows.append((f"±{int(lv)} %", sc, n, f"{h:.3f}", f"{fa_h:.3g}", pct(det, len(faults))))
        ax.plot([max(x, 0.1) for x in xs], ys, marker="o", label=f"model ±{int(lv)} %")
        for x, y, sc in zip(xs, ys, scales):
            ax.annotate(f"{sc:g}", (max(x, 0.1), y), fontsize=7, xytext=(3, 3), textcoords="offset points")
    table(md, ["model error", "threshold scale", "false alarms", "driven [h]", "per hour", "offsets detected"],
          rows)
    ax.set_xscale("log")
    ax.set_xlabel("false alarms per hour (0 drawn at 0.1)")
    ax.set_ylabel("offsets detected")
    ax.set_title("Detector ROC under model error (labels: threshold scale)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(a.out, "robustness-roc.png"), dpi=110)

    # 4. Closed loop with the model 10 % off.
    data = rows_of(a.campaigns, "closed-loop-10")
    runs = [Outcome(r) for r in data if r["role"] == "fault"]
    worst, over = against_passive(runs, head, "closed_loop_10")
    md += ["## The closed loop with the model 10 % off", "",
           "`closed-loop-10`: the shipped sensor-fault matrix (every sensor × every kind from 0.5 s, the "
           "paper's road, 4 s), fault tolerance on, the model 10 % off one group at a time (each sign), "
           "no sensor noise (as the shipped matrix). The passive fraction of a run is its largest ratio of "
           "z̈, θ̈, φ̈ RMS to the passive car's over [0.5 s, end].", ""]
    rows = []
    for s in SENSORS:
        for k in sorted({o.kind for o in runs}):
            c = [o for o in runs if o.sensor == s and o.kind == k]
            if not c:
                continue
            w = max(c, key=lambda o: o.passive_fraction if math.isfinite(o.passive_fraction) else 9e9)
            rows.append((s, k, len(c), f"{w.passive_fraction:.3f}", w.point))
    table(md, ["sensor", "kind", "runs", "worst passive fraction", "at model point"], rows)
    targets.append(("with fault tolerance on, no row of the sensor-fault matrix worse than passive with "
                    "the model 10 % off", f"worst passive fraction {worst.passive_fraction:.3f} "
                    f"({worst.sensor} {worst.kind}, {worst.point}); {len(over)} of {len(runs)} rows >= 1",
                    verdict(not over)))

    # 4b. The random faults with every group of the model off at once (optional campaign).
    data = rows_of(a.campaigns, "monte-carlo-10", required=False)
    if data:
        runs = [Outcome(r) for r in data if r["role"] == "fault" and r["ftc"] == "on"]
        finite = [o for o in runs if math.isfinite(o.passive_fraction)]
        worst, over = against_passive(runs, head, "monte_carlo_10")
        md += ["## Random faults with the whole model off", "",
               "`monte-carlo-10`: the shipped monte-carlo campaign's random sensor faults (sensor, kind, "
               "magnitude, onset in [0.3, 2] s, permanent or 0.5 s or 1 s long), fault tolerance on, every "
               "parameter group of the model off at once by an error drawn uniformly in ±10 % for each run, "
               "the detector told of 10 %, no sensor noise. Passive fraction over [0.3 s, end].", ""]
        by_sensor = []
        for s_ in SENSORS:
            c = [o for o in finite if o.sensor == s_]
            if not c:
                continue
            w = max(c, key=lambda o: o.passive_fraction)
            by_sensor.append((s_, len(c), f"{w.passive_fraction:.3f}", w.kind))
        table(md, ["sensor", "runs (ftc on)", "worst passive fraction", "its kind"], by_sensor)
        targets.append(("with fault tolerance on, no row of the monte-carlo faults worse than passive with "
                        "every group of the model within 10 %", f"worst passive fraction "
                        f"{worst.passive_fraction:.3f} ({worst.sensor} {worst.kind}); {len(over)} of "
                        f"{len(runs)} rows >= 1", verdict(not over)))

    # 5. Extreme roads (optional campaign).
    data = rows_of(a.campaigns, "extreme-roads", required=False)
    if data:
        md += ["## Rough roads at the sensors' range limits", "",
               "`extreme-roads`: fault-free, ISO 8608 class E at 40 m/s and class F at 8 m/s, 60 s, the exact "
               "model, no noise: readings reach their range limits (the wheel velocity's ±5 m/s) and are "
               "held \"saturated, not valid\", never faults.", ""]
        rows = []
        for r in data:
            if r["role"] != "fault_free":
                continue
            rows.append((r["road"], r["speed_m_s"], f"{num(r['sim_s']):.0f}", r["fdi_alarms"],
                         r["fdi_alarm_samples"]))
            if r["road"].startswith("iso-E"):
                targets.append(("ISO E at 40 m/s, fault-free: 0 alarms", f"{r['fdi_alarms']} alarms in "
                                f"{num(r['sim_s']):.0f} s", verdict(r["fdi_alarms"] == "0")))
        table(md, ["road", "speed [m/s]", "driven [s]", "alarm episodes", "samples in alarm"], rows)

    summary = ["## Targets", ""]
    table(summary, ["target", "measured", ""], targets)
    # The targets go first, after the introduction.
    intro_end = md.index("## False alarms in fault-free driving")
    md = md[:intro_end] + summary + md[intro_end:]
    if missing:
        md += ["Not run for this page: " + ", ".join(f"`{m}`" for m in missing) +
               " (`scripts/fdi_robustness.sh --only NAME` runs one, then `--report-only`).", ""]
    md += ["Regenerate: `scripts/fdi_robustness.sh` (about 10 minutes on 2 cores); "
           "`scripts/fdi_robustness.sh --report-only` rewrites this page from `out/robustness/`.", ""]
    with open(os.path.join(a.out, "robustness.md"), "w") as f:
        f.write("\n".join(md))
    with open(os.path.join(a.out, "robustness.json"), "w") as f:
        json.dump(head, f, indent=1, sort_keys=True)
        f.write("\n")
    print(f"fdi_robust_report: wrote {a.out}/robustness.md, robustness-roc.png, robustness.json")


if __name__ == "__main__":
    main()
