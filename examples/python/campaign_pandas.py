#!/usr/bin/python3
"""A fault campaign from Python into pandas: heave and pitch sensor faults, fault tolerance off
and on, the heave acceleration's RMS relative to the fault-free run, and a bar plot.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/campaign_pandas.py [--out DIR]
"""
import argparse
import os

import pandas as pd

import suspftc

SPEC = """\
name: python-example
description: heave and pitch sensors, three fault kinds, fault tolerance off and on
base:
  scenario: {base}
  set: {{duration_s: 1.5}}
window_s: [0.5, end]
grid:
  sensors: [heave, pitch]
  kinds:
    breakdown: {{}}
    offset: {{value: [0.01]}}
    gain: {{value: [0.5]}}
  onsets_s: [0.5]
  ftc: [off, on]
"""


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="campaign-example", help="the campaign's folder")
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    spec = os.path.join(a.out, "spec.yaml")
    with open(spec, "w") as f:
        f.write(SPEC.format(base=suspftc.scenarios.path("paper/active")))
    res = suspftc.Campaign(spec).run(jobs=a.jobs, out=os.path.join(a.out, "runs"))
    df = res.to_pandas()
    faults = df[df["role"] == "fault"]
    table = faults.pivot_table(index=["sensor", "kind"], columns="ftc",
                               values="zdd_rms_m_s2")
    reference = df.loc[df["role"] == "fault_free", "zdd_rms_m_s2"].iloc[0]
    table = table / reference
    print("zdd RMS after the fault, relative to the fault-free run:")
    print(table.round(3).to_string())
    try:
        import matplotlib
        matplotlib.use("Agg")
        ax = table.plot.bar(figsize=(7, 3.5))
        ax.axhline(1.0, color="k", lw=0.8)
        ax.set_ylabel("zdd RMS / fault-free")
        ax.figure.tight_layout()
        ax.figure.savefig(os.path.join(a.out, "campaign.png"), dpi=120)
        print("wrote", os.path.join(a.out, "campaign.png"))
    except ImportError:
        print("no plot: apt-get install python3-matplotlib")


if __name__ == "__main__":
    main()
