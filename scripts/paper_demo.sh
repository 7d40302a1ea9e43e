#!/usr/bin/env bash
# The paper's experiments through the real service: suspd on loopback DDS, driven by the real
# clients (susp record, susp inject at t = 0.5 s, susp ftc), then figures, tables and a report
# computed from the recorded CSVs (scripts/paper_report.py).
#
#   scripts/paper_demo.sh [--fast] [--secure] [--tyre both|linear|unilateral] [--out DIR] [--no-build]
#     --fast      fast pacing (the test uses it); default: realtime, as a user would watch it
#     --tyre T    both (default): every run with the scenarios' own tyre (linear: the paper's)
#                 into DIR/csv, then again with vehicle.tyre_contact=unilateral (a tyre that
#                 leaves the road) into DIR/csv-unilateral; the report sets the two side by
#                 side. linear or unilateral: that tyre only, into DIR/csv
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
tyres=(both)
while (($#)); do
  case "$1" in
    --fast) pace=fast ;;
    --secure) secure=1 ;;
    --tyre)
      case "$2" in
        both | linear | unilateral) tyres=("$2") ;;
        *) echo "paper_demo: --tyre $2: expected both, linear or unilateral" >&2; exit 2 ;;
      esac
      shift ;;
    --out) out=$2; shift ;;
    --no-build) build=0 ;;
    *) echo "paper_demo: unknown option $1 (expected --fast, --secure, --tyre T, --out DIR, --no-build)" >&2; exit 2 ;;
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
mkdir -p "$out"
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
# Its files go to $csv, the tyre's --set (if any) is $tyre_args. suspd logs its summary (the
# body accelerations and road holding) into NAME.server.log: the report reads road holding there.
#   run NAME SCENARIO SERVER_ARGS [susp arguments, ';'-separated commands ...]
run() {
  local name=$1 scenario=$2 server_args=$3; shift 3
  local log="$csv/$name.server.log"
  local sargs=()  # split on blanks, never globbed ("[4,4,4]" is a bracket expression)
  [[ -n $server_args$tyre_args ]] && read -r -a sargs <<<"$server_args $tyre_args"
  "${as_server[@]}" "$suspd" --scenario "$scenario" --pace "$pace" --publish-rate 1000 --until 4 --paused \
    --domain "$domain" "${sargs[@]}" >"$log" 2>&1 &
  local server=$!
  "${as_viewer[@]}" "$susp" --domain "$domain" --timeout 20 record --out "$csv/$name.csv" --for 4 2>"$csv/$name.record.log" &
  local recorder=$!
  # Readiness: the server's state writer has matched the recorder's reader (its status counts
  # it; `susp status` subscribes no state of its own), so the recording starts at step 0. A
  # volatile sample written before that would never reach it. Each poll is a round trip of its
  # own; 100 of them unanswered is the declared failure.
  local polls=0
  until "${as_viewer[@]}" "$susp" --domain "$domain" --timeout 20 --json status 2>/dev/null |
    grep -q '"state_readers": [1-9]'; do
    if ((++polls >= 100)); then
      echo "paper_demo: $name: the recorder's reader never matched the server's state writer" >&2
      exit 1
    fi
  done
  local cmd
  for cmd in "$@"; do
    # shellcheck disable=SC2086
    "${as_operator[@]}" "$susp" --domain "$domain" --timeout 10 $cmd >>"$csv/$name.commands.log"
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
# Fig. 7 over the layer-1 switching gain K1 (the scenarios' is 7): the same fault.
for k1 in 4 6 8 10; do
  steps+=("force-fault-k1-$k1|the same load cell breakdown at K1 = $k1 (Fig. 7's K1 sweep)|$scen/active.yaml|inject --sensor force_fr --kind breakdown --at 0.5|--set controller.smc.k1=[$k1,$k1,$k1]")
done
# Every step with one tyre: TYRE (linear, unilateral; "" the scenarios' own) into DIR.
run_all() {
  local tyre=$1
  csv=$2
  tyre_args=${tyre:+--set vehicle.tyre_contact=$tyre}
  mkdir -p "$csv"
  local n=${#steps[@]} i=0 s
  for s in "${steps[@]}"; do
    i=$((i + 1))
    IFS='|' read -r name what scenario cmds server_args <<<"$s"
    echo "[${tyre:-linear} $i/$n] $what: suspd${server_args:+ $server_args}${tyre_args:+ $tyre_args} ($pace, domain $domain) + susp record${cmds:+ + susp ${cmds//;/ + susp }}"
    IFS=';' read -r -a cmd_list <<<"$cmds"
    run "$name" "$scenario" "$server_args" "${cmd_list[@]}"
    echo "      $(tail -n 1 "$csv/$name.record.log" | sed 's/^susp record: //')"
  done
}
report_args=()
case ${tyres[0]} in
  both)
    run_all "" "$out/csv"
    run_all unilateral "$out/csv-unilateral"
    report_args=(--unilateral-csv "$out/csv-unilateral") ;;
  *) run_all "${tyres[0]}" "$out/csv" ;;
esac
echo "[report] figures, tables and claims from the CSVs"
# shellcheck disable=SC2086
/usr/bin/python3 "$root/scripts/paper_report.py" --csv "$out/csv" --out "$out" "${report_args[@]}" ${PAPER_REPORT_ARGS:-}
echo "report: $out/report.md"
