#!/usr/bin/python3
"""Fig. 9 of the paper: the heave sensor breaks down at 0.5 s; the body's heave acceleration
without fault tolerance and with it (the observer's estimate replaces the broken sensor).

    PYTHONPATH=build/python /usr/bin/python3 examples/python/fig9_heave_ftc.py [--out DIR]
"""
import argparse, os
import suspftc

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("--out", default=".", help="folder of fig9.png (default: here)")
out = ap.parse_args().out
runs = {name: suspftc.run(suspftc.scenarios.paper(name), until=4.0, rate=1000)
        for name in ("active", "heave-fault", "heave-fault-ftc")}
for name, rec in runs.items():
    after = rec.t >= 0.5
    rms = (rec["zdd"][after] ** 2).mean() ** 0.5
    print(f"{name:16s} zdd RMS after 0.5 s: {rms:.3f} {rec.units['zdd']}")
try:
    import matplotlib.pyplot as plt
except ImportError:
    raise SystemExit("no plot: apt-get install python3-matplotlib")
for name, rec in runs.items():
    plt.plot(rec.t, rec["zdd"], label=name, lw=0.8)
plt.axvline(0.5, color="k", ls=":"); plt.xlabel("t [s]"); plt.ylabel("zdd [m/s^2]")
plt.legend(); plt.title("Heave sensor breakdown at 0.5 s (Fig. 9)")
os.makedirs(out, exist_ok=True); plt.savefig(os.path.join(out, "fig9.png"), dpi=120)
print("wrote", os.path.join(out, "fig9.png"))
