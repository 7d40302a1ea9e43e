#!/usr/bin/env bash
# The paper's experiments through the real service: suspd on loopback DDS, driven by the real
# clients (susp record, susp inject at t = 0.5 s, susp ftc), then figures, tables and a report
# computed from the recorded CSVs (scripts/paper_report.py).
#
#   scripts/paper_demo.sh [--fast] [--secure] [--out DIR] [--no-build]
#     --fast      fast pacing (the test uses it); default: realtime, as a user would watch it
#     --secure    DDS Security on: a PKI in DIR/pki (scripts/make-pki.sh, kept across runs);
#                 suspd joins as suspd, the recorder and status as viewer, the commands as
#                 operator; the same commands, the same figures
#     --out DIR   output folder (default out/paper); the CSVs land in DIR/csv
#     --no-build  use the binaries in $BUILD_DIR (default build/) as they are
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
pace=realtime
out="$root/out/paper"
build=1
secure=0
while (($#)); do
  case "$1" in
    --fast) pace=fast ;;
    --secure) secure=1 ;;
    --out) out=$2; shift ;;
    --no-build) build=0 ;;
    *) echo "paper_demo: unknown option $1 (expected --fast, --secure, --out DIR, --no-build)" >&2; exit 2 ;;
  esac
  shift
done
if ((build)); then
  "$root/scripts/setup.sh"
  "$root/scripts/build.sh"
fi
bin=${BUILD_DIR:-$root/build}
suspd="$bin/server/suspd"
susp="$bin/client/susp"
mkdir -p "$out/csv"
out=$(cd "$out" && pwd)
export CYCLONEDDS_URI=${CYCLONEDDS_URI:-file://$root/scripts/dds-loopback.xml}
domain=${SUSPFTC_DEMO_DOMAIN:-$((40 + RANDOM % 150))}
scen="$root/scenarios/paper"
# Who runs what: with --secure each process joins as its identity (SUSPFTC_IDENTITY), from the
# PKI in SUSPFTC_SECURITY_DIR; without, the variables stay unset and nothing changes.
as_server=() as_viewer=() as_operator=()
if ((secure)); then
  "$root/scripts/make-pki.sh" "$out/pki" >/dev/null
  export SUSPFTC_SECURITY_DIR="$out/pki"
  as_server=(env SUSPFTC_IDENTITY=suspd)
  as_viewer=(env SUSPFTC_IDENTITY=viewer)
  as_operator=(env SUSPFTC_IDENTITY=operator)
  echo "[security] DDS Security on: PKI $out/pki (suspd, viewer: record and status, operator: commands)"
fi

# One experiment: a paused server, a recorder subscribed before the start, the commands, resume.
#   run NAME SCENARIO [susp arguments, ';'-separated commands ...]
run() {
  local name=$1 scenario=$2; shift 2
  local log="$out/csv/$name.server.log"
  "${as_server[@]}" "$suspd" --scenario "$scenario" --pace "$pace" --publish-rate 1000 --until 4 --paused \
    --domain "$domain" --quiet >"$log" 2>&1 &
  local server=$!
  "${as_viewer[@]}" "$susp" --domain "$domain" --timeout 20 record --out "$out/csv/$name.csv" --for 4 2>"$out/csv/$name.record.log" &
  local recorder=$!
  "${as_viewer[@]}" "$susp" --domain "$domain" --timeout 20 status >/dev/null
  sleep 0.5  # the recorder matches the state stream before the run starts
  local cmd
  for cmd in "$@"; do
    # shellcheck disable=SC2086
    "${as_operator[@]}" "$susp" --domain "$domain" --timeout 10 $cmd >>"$out/csv/$name.commands.log"
  done
  "${as_operator[@]}" "$susp" --domain "$domain" --timeout 10 resume >/dev/null
  wait "$recorder"
  wait "$server"
}

steps=(
  "passive|passive suspension (Fig. 4 baseline)|$scen/passive.yaml|"
  "active|sliding-mode cascade, fault-free (Figs. 4-5)|$scen/active.yaml|"
  "heave-fault|heave sensor breakdown at 0.5 s, no compensation (Fig. 6)|$scen/active.yaml|inject --sensor heave --kind breakdown --at 0.5"
  "force-fault|front-right load cell breakdown at 0.5 s (Fig. 7)|$scen/active.yaml|inject --sensor force_fr --kind breakdown --at 0.5"
  "observer|observer from a 0.05 m / 0.5 m/s initial error (Fig. 8)|$scen/observer.yaml|"
  "heave-fault-ftc|heave breakdown at 0.5 s with fault tolerance on, told by ground truth as the paper assumes (Fig. 9)|$scen/active.yaml|ftc on --source truth;inject --sensor heave --kind breakdown --at 0.5"
  "heave-fault-fdi|the same with fault tolerance acting on the fault detector alone (Fig. 9's twin)|$scen/active.yaml|ftc on --source detector;inject --sensor heave --kind breakdown --at 0.5"
)
n=${#steps[@]}
i=0
for s in "${steps[@]}"; do
  i=$((i + 1))
  IFS='|' read -r name what scenario cmds <<<"$s"
  echo "[$i/$n] $what: suspd ($pace, domain $domain) + susp record${cmds:+ + susp ${cmds//;/ + susp }}"
  IFS=';' read -r -a cmd_list <<<"$cmds"
  run "$name" "$scenario" "${cmd_list[@]}"
  echo "      $(tail -n 1 "$out/csv/$name.record.log" | sed 's/^susp record: //')"
done
echo "[report] figures, tables and claims from the CSVs"
/usr/bin/python3 "$root/scripts/paper_report.py" --csv "$out/csv" --out "$out" ${PAPER_REPORT_ARGS:-}
echo "report: $out/report.md"
