#!/usr/bin/env bash
# suspd and the scipy peer (closed_loop_scipy.py) on the paper-active scenario, side by side
# in one run: alternating C++, Python, C++, Python, ... N times each, so that both see the
# same machine load. Prints every run's wall time, the medians, their ratio, and the body
# acceleration RMS and peaks of both (suspd's from one more, untimed, recorded run).
#
#   scripts/peer/compare.sh [N]          N runs of each (default 3)
#
# Environment:
#   BUILD_DIR  where suspd was built (default: build/ of this checkout)
#   UNTIL      simulated seconds (default 4)
#   FRACTION   |P_d| limit as a fraction of Ps, given to both (default 0.9; suspd's default
#              was 1.0 before it changed to 0.9, so it is passed explicitly)
#
# suspd runs with its default solver (bs32, rtol 1e-6), --pace fast, one state published per
# second. "wall" is what each program reports for its own loop (suspd's "done: ... s wall",
# the peer's solve loop); "process" is the whole process, start-up and imports included;
# "cpu" is the process's user + sys time (suspd's DDS threads included).
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
n=${1:-3}
build_dir=${BUILD_DIR:-$root/build}
until_s=${UNTIL:-4}
fraction=${FRACTION:-0.9}
suspd=$build_dir/server/suspd
peer=$root/scripts/peer/closed_loop_scipy.py
scenario=$root/scenarios/paper/active.yaml
export CYCLONEDDS_URI=${CYCLONEDDS_URI:-file://$root/scripts/dds-loopback.xml}

[[ -x $suspd ]] || { echo "compare: no $suspd; build it first (scripts/build.sh)" >&2; exit 2; }
/usr/bin/python3 -c 'import scipy' 2>/dev/null ||
  { echo "compare: the system Python has no scipy (apt-get install python3-scipy)" >&2; exit 2; }

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# Runs "$@" with its output to $log; sets pc to "process-wall cpu" [s] (cpu = user + sys, all
# threads: on a shared machine it moves less with the load than the wall time does). Runs in
# this shell, not a subshell, so that a failing run ends the script.
timed() {
  local TIMEFORMAT='%R %U %S' r u s
  { time "$@" >"$log" 2>&1; } 2>"$log.time" || { cat "$log" >&2; echo "compare: $1 failed" >&2; exit 1; }
  read -r r u s <"$log.time"
  pc=$(awk -v r="$r" -v u="$u" -v s="$s" 'BEGIN { printf "%.3f %.3f", r, u + s }')
}

# One run of each; appends "wall process cpu" to $tmp/<cpp|py>.times and prints it.
run_cpp() {  # $1: run index
  local log=$tmp/cpp.$1.log pc wall
  timed "$suspd" --scenario "$scenario" --pace fast --until "$until_s" --publish-rate 1 \
    --vehicle "peer-compare-$$" --set controller.smc.pressure_limit_fraction="$fraction"
  wall=$(sed -n 's/.*done: t = .* s in \([0-9.]*\) s wall.*/\1/p' "$log")
  [[ -n $wall ]] || { cat "$log" >&2; echo "compare: no 'done:' line from suspd" >&2; exit 1; }
  echo "$wall $pc" >>"$tmp/cpp.times"
  printf '  run %d  C++ suspd     wall %8.3f s  process %8.3f s  cpu %8.3f s\n' "$1" $wall $pc
}

run_py() {  # $1: run index
  local log=$tmp/py.$1.json pc wall
  timed /usr/bin/python3 "$peer" --until "$until_s" --pressure-limit-fraction "$fraction" --json
  wall=$(/usr/bin/python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["wall_s"])' "$log")
  echo "$wall $pc" >>"$tmp/py.times"
  printf '  run %d  Python scipy  wall %8.3f s  process %8.3f s  cpu %8.3f s\n' "$1" $wall $pc
}

echo "compare: paper-active, ${until_s} s simulated, P_d limit ${fraction} Ps, ${n} runs each, alternating"
echo "compare: load average before: $(cut -d' ' -f1-3 /proc/loadavg) on $(nproc) cores"
: >"$tmp/cpp.times"
: >"$tmp/py.times"
for ((i = 1; i <= n; i++)); do
  run_cpp "$i"
  run_py "$i"
done
echo "compare: load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
# suspd's summary prints the RMS to 3 decimals; one more, untimed, run records every sample
# so that the RMS can be compared at full precision (the recorder would cost wall time).
"$suspd" --scenario "$scenario" --pace fast --until "$until_s" --publish-rate 1 \
  --vehicle "peer-compare-$$" --set controller.smc.pressure_limit_fraction="$fraction" \
  --record "$tmp/cpp.csv" >"$tmp/cpp.record.log" 2>&1 || { cat "$tmp/cpp.record.log" >&2; exit 1; }

/usr/bin/python3 - "$tmp" "$n" "$until_s" <<'EOF'
import json, re, statistics, sys
tmp, n, until = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
def medians(name):
    rows = [tuple(map(float, l.split())) for l in open(f"{tmp}/{name}.times")]
    return [statistics.median(col) for col in zip(*rows)]
mcw, mcp, mcc = medians("cpp")
mpw, mpp, mpc = medians("py")
print(f"median wall     C++ {mcw:.3f} s (RTF {until / mcw:.2f})   Python {mpw:.3f} s (RTF {until / mpw:.3f})"
      f"   ratio Python/C++ {mpw / mcw:.1f}x")
print(f"median process  C++ {mcp:.3f} s               Python {mpp:.3f} s"
      f"               ratio Python/C++ {mpp / mcp:.1f}x")
print(f"median cpu      C++ {mcc:.3f} s               Python {mpc:.3f} s"
      f"               ratio Python/C++ {mpc / mcc:.1f}x")

# Accelerations: suspd's summary line, the peer's JSON. Each is deterministic; check it.
pat = re.compile(r"RMS zdd ([-\d.]+) m/s\^2, thetadd ([-\d.]+) rad/s\^2, phidd ([-\d.]+) rad/s\^2; "
                 r"peaks ([-\d.]+), ([-\d.]+), ([-\d.]+)")
def cpp_acc(i):
    for line in open(f"{tmp}/cpp.{i}.log"):
        m = pat.search(line)
        if m:
            return [float(g) for g in m.groups()]
    sys.exit("compare: no 'body accelerations' line in suspd's summary")
def py_acc(i):
    r = json.load(open(f"{tmp}/py.{i}.json"))
    axes = ("heave_m_s2", "pitch_rad_s2", "roll_rad_s2")
    return [r["rms"][a] for a in axes] + [r["peak"][a] for a in axes]
c = [cpp_acc(i) for i in range(1, n + 1)]
p = [py_acc(i) for i in range(1, n + 1)]
for name, v in (("C++", c), ("Python", p)):
    if any(x != v[0] for x in v):
        print(f"note: the {name} accelerations differ between runs")
c, p = c[0], p[0]
# The recorded run, at full precision; the summary's rounded figures must match it.
import numpy as np
with open(f"{tmp}/cpp.csv") as f:
    header = f.readline().strip().split(",")
acc = np.genfromtxt(f"{tmp}/cpp.csv", delimiter=",", skip_header=1,
                    usecols=[header.index(k) for k in ("zdd", "thetadd", "phidd")])
cr = list(np.sqrt(np.mean(acc**2, axis=0))) + list(np.max(np.abs(acc), axis=0))
if any(abs(a - b) > 0.0005 + 1e-9 for a, b in zip(cr, c)):
    print("note: the recorded C++ run differs from the timed ones' summary")
print(f"body accelerations over {len(acc)} samples:")
print("                          RMS zdd  RMS thdd  RMS phdd   peak zdd peak thdd peak phdd")
print("  C++ suspd (rtol 1e-6) " + " ".join(f"{x:9.4f}" for x in cr))
print("  Python LSODA          " + " ".join(f"{x:9.4f}" for x in p))
print("  Python / C++ - 1      " + " ".join(f"{100 * (b / a - 1):+8.2f}%" for a, b in zip(cr, p)))
EOF
