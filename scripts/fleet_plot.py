#!/usr/bin/python3
"""The realtime fleet curve: bench_service --only fleet's fleet.csv -> a PNG.

    /usr/bin/python3 scripts/fleet_plot.py FLEET_CSV OUT_PNG

Two panels against the number of vehicles in one suspd (--vehicles N): the daemon's CPU in
cores (the machine has the number of cores the bench ran on), and the worst vehicle's
real-time factor with the overruns in % of the published samples. One line per publish rate;
hollow markers where the fleet did not keep real time (RTF < 0.99 or overruns > 0.1 %),
labelled with their overruns.
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(argv):
    if len(argv) != 3:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    rows = list(csv.DictReader(open(argv[1])))
    by_rate = {}
    for r in rows:
        by_rate.setdefault(int(r["rate_hz"]), []).append(r)
    fig, (cpu, rtf) = plt.subplots(1, 2, figsize=(11, 4.2))
    for rate, rs in sorted(by_rate.items()):
        n = [int(r["vehicles"]) for r in rs]
        keeps = [r["keeps_real_time"] == "1" for r in rs]
        label = f"states at {rate} Hz"
        line = cpu.plot(n, [float(r["cores"]) for r in rs], "-", label=label)[0]
        rtf.plot(n, [float(r["worst_rtf"]) for r in rs], "-", color=line.get_color(), label=label)
        for i, k in enumerate(keeps):
            face = line.get_color() if k else "none"
            cpu.plot(n[i], float(rs[i]["cores"]), "o", color=line.get_color(), mfc=face)
            rtf.plot(n[i], float(rs[i]["worst_rtf"]), "o", color=line.get_color(), mfc=face)
            if not k:  # where it fails: by how much
                rtf.annotate(f'{float(rs[i]["overrun_pct"]):.2g} %',
                             (n[i], float(rs[i]["worst_rtf"])), textcoords="offset points",
                             xytext=(4, -12), fontsize=8, color=line.get_color())
    cpu.set_xlabel("vehicles in one suspd")
    cpu.set_ylabel("suspd CPU [cores]")
    cpu.set_title("CPU")
    cpu.grid(alpha=0.3)
    cpu.legend()
    rtf.axhline(0.99, color="grey", lw=0.8, ls="--")
    rtf.set_xlabel("vehicles in one suspd")
    rtf.set_ylabel("worst vehicle's real-time factor")
    rtf.set_title("real time (labels: overruns, % of published samples, where over 0.1 %)")
    rtf.grid(alpha=0.3)
    fig.suptitle("suspd --vehicles N, realtime pacing (filled: keeps real time)")
    fig.tight_layout()
    fig.savefig(argv[2], dpi=110)
    print(f"wrote {argv[2]}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
