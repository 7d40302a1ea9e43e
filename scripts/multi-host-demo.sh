#!/usr/bin/env bash
# Daemons on several hosts, one DDS domain, with the real processes: three simulated hosts
# (network namespaces on a bridge, scripts/netns-hosts.sh), each with its own hostname.
#   host 1 serves car1 and car2 (one suspd, --vehicles), host 2 serves car3;
#   a client on host 3 lists every vehicle with its host, records car1 (host 1) and car3
#   (host 2), injects a fault into car3 and finds it acknowledged and in car3's stream from
#   the acknowledged step on, and none in car1's;
#   a second server of car1, started on host 2, refuses naming host 1.
# It checks what it shows and exits non-zero when a check fails.
# Usage: scripts/multi-host-demo.sh [BUILD_DIR [SOURCE_DIR [DOMAIN]]] (default ./build, the
# checkout, domain 179). Needs root (network namespaces): exits 77 (skipped) without it.
# Every wait is bounded.
set -euo pipefail
src_default=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$src_default/build}
src=${2:-$src_default}
domain=${3:-179}
suspd="$build/server/suspd"
susp="$build/client/susp"

if [[ $(id -u) -ne 0 ]] || ! command -v ip >/dev/null; then
  echo "multi-host: needs root and ip(8) for network namespaces; skipped"
  exit 77
fi

prefix="smh$$"  # this run's hosts: ${prefix}1..3 (interface names stay under 16 characters)
# Root in a container may still lack the rights to make network namespaces: say so, skip.
if ! ip netns add "${prefix}probe" 2>/dev/null; then
  echo "multi-host: cannot create network namespaces here (needs CAP_SYS_ADMIN and CAP_NET_ADMIN); skipped"
  exit 77
fi
ip netns del "${prefix}probe"
work=$(mktemp -d /tmp/suspftc_multi_host.XXXXXX)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -KILL "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  "$src/scripts/netns-hosts.sh" down 3 "$prefix" || true
}
trap cleanup EXIT
fail() {
  echo "multi-host: FAILED: $*" >&2
  for f in "$work"/*.log; do echo "--- $f" >&2; tail -5 "$f" >&2; done
  exit 1
}

"$src/scripts/netns-hosts.sh" up 3 "$prefix"
export CYCLONEDDS_URI="file://$src/scripts/dds-netns.xml"
# "On host i": in its network namespace, with its own hostname (a UTS namespace of its own).
# Each step execs the next, so a background job's pid is the program's own.
on() {
  local host=$1
  shift
  ip netns exec "$prefix$host" unshare -u bash -c 'hostname "$0" && exec "$@"' "host$host" "$@"
}
serve() {  # serve HOST ID[,ID...]: one suspd for the vehicles
  (exec ip netns exec "$prefix$1" unshare -u bash -c 'hostname "$0" && exec "$@"' "host$1" \
    "$suspd" --scenario "$src/scenarios/paper/active.yaml" --until inf --pace realtime \
    --publish-rate 1000 --vehicles "$2" --domain "$domain" >"$work/suspd_${2//,/_}.log" 2>&1) &
  pids+=($!)
}
serve 1 car1,car2  # both vehicles in one process
serve 2 car3

# Every vehicle, from host 3, with the host that serves it.
listed=""
for _ in $(seq 1 40); do
  listed=$(on 3 "$susp" --domain "$domain" --timeout 1 --json status --all 2>/dev/null || true)
  if python3 - "$listed" <<'EOF'
import json, sys
try:
    rows = json.loads(sys.argv[1])
except ValueError:
    sys.exit(1)
sys.exit(0 if sorted(r["vehicle"] for r in rows) == ["car1", "car2", "car3"] else 1)
EOF
  then break; fi
done
python3 - "$listed" <<'EOF' || fail "status --all from host 3 did not list car1, car2 (host1) and car3 (host2): $listed"
import json, sys
rows = {r["vehicle"]: r for r in json.loads(sys.argv[1])}
want = {"car1": "host1", "car2": "host1", "car3": "host2"}
assert {v: rows[v]["server_host"] for v in want} == want, rows
EOF
on 3 "$susp" --domain "$domain" status --all
echo "multi-host: host 3 lists car1 and car2 on host1, car3 on host2"

# Records from both hosts, started before the fault so that its step is inside them.
record() {  # record VEHICLE
  (exec ip netns exec "${prefix}3" unshare -u bash -c 'hostname host3 && exec "$@"' record \
    "$susp" --domain "$domain" --vehicle "$1" --timeout 20 record --out "$work/$1.csv" \
    --for 10 >"$work/record_$1.log" 2>&1) &
  eval "record_$1=$!"
}
record car1
record car3
for v in car1 car3; do
  timeout 20 bash -c "until grep -q 'susp record: recording' '$work/record_$v.log'; do sleep 0.05; done" ||
    fail "the recorder of $v on host 3 did not start"
done
# Each recorder reads the whole state topic: car3's writer counts both before the fault goes
# in (a recorder says "recording" once it matched a state writer, maybe car1's).
matched=0
for _ in $(seq 1 200); do
  if on 3 "$susp" --domain "$domain" --vehicle car3 --timeout 2 --json status 2>/dev/null |
    grep -q '"state_readers": [2-9]'; then
    matched=1
    break
  fi
  sleep 0.05
done
((matched)) || fail "car3's state writer did not count the two recorders"

# The fault at once: it falls inside the 10 s records unless the command takes seconds to find
# car3 (it has, on this machine: docs/susp.md, "Several hosts").
ack=$(on 3 "$susp" --domain "$domain" --vehicle car3 --timeout 20 inject --sensor heave \
  --kind breakdown --at now 2>&1) || fail "inject into car3 from host 3: $ack"
echo "multi-host: $ack"
step=$(sed -n 's/.*step \([0-9]*\)).*/\1/p' <<<"$ack")
[[ -n $step ]] || fail "no effect step in the acknowledgement: $ack"

wait "$record_car1" || fail "the recorder of car1 failed"
wait "$record_car3" || fail "the recorder of car3 failed"
python3 - "$work/car1.csv" "$work/car3.csv" "$step" <<'EOF' || fail "the records do not show the fault as acknowledged"
import csv, sys
def rows(path):
    with open(path) as f:
        lines = [l for l in f if not l.startswith("#")]
        comments = open(path).read().splitlines()
    return list(csv.DictReader(lines)), [c for c in comments if c.startswith("#")]
car1, c1 = rows(sys.argv[1])
car3, c3 = rows(sys.argv[2])
step = int(sys.argv[3])
for name, r, c in (("car1", car1, c1), ("car3", car3, c3)):
    assert len(r) == 10000, f"{name}: {len(r)} rows for 10 s at 1 kHz"
    assert "# gaps: none" in c, f"{name}: {c}"
assert all(x["faults"] == "none" for x in car1), "car1 got a fault"
# The fault shows from the first published sample at or after the acknowledged step (1 kHz
# publishing: every 10th step), never before it, and on every row after.
steps = [int(x["step"]) for x in car3]
assert steps[0] < step <= steps[-1], f"step {step} is outside the record {steps[0]}..{steps[-1]}"
for x in car3:
    want = "heave:breakdown" if int(x["step"]) >= step else "none"
    assert x["faults"] == want, f"car3 step {x['step']}: {x['faults']}, expected {want}"
print(f"multi-host: car3's record shows heave:breakdown from the acknowledged step {step}; "
      f"car1 ({len(car1)} rows) and car3 ({len(car3)} rows) without a gap")
EOF

# One server per vehicle id across hosts.
set +e
on 2 "$suspd" --scenario "$src/scenarios/paper/active.yaml" --vehicle car1 --domain "$domain" \
  >"$work/suspd_car1_again.log" 2>&1
rc=$?
set -e
[[ $rc -eq 4 ]] || fail "a second server of car1 on host 2 exited $rc, expected 4"
# Either it found car1's server within its claim window and refused before writing anything,
# or (discovery slower than --claim-wait on a loaded machine) it claimed, then found the
# earlier claim and gave the vehicle up: both exit 4 naming the server on host 1.
refusal=$(grep -o "vehicle 'car1' is already served on domain $domain by suspd pid [0-9]* on host 'host1'\|vehicle 'car1' is also served on domain $domain by suspd pid [0-9]* on host 'host1'.*gives it up" \
  "$work/suspd_car1_again.log") || fail "the refusal does not name host1: $(cat "$work/suspd_car1_again.log")"
echo "multi-host: a second car1 server on host2 exited 4: $refusal"

for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
for p in "${pids[@]}"; do
  rc=0
  wait "$p" || rc=$?
  [[ $rc -eq 0 ]] || fail "a server ended with $rc on SIGTERM, expected 0"
done
pids=()
rm -rf "$work"
echo "multi-host: passed"
