#!/usr/bin/env bash
# The fault detector's benchmark (docs/concepts.md, "Fault detection"): runs the five fdi-* campaigns of
# scenarios/campaigns/ with suspsim campaign into out/campaigns/NAME, then
# scripts/fdi_report.py writes docs/fdi/benchmark.md, roc.png and benchmark.json (or --out DIR).
# About 3 minutes of wall time on 2 cores. Needs a build (build/ or $BUILD_DIR).
#   scripts/fdi_benchmark.sh [--jobs N] [--out DIR] [--report-only]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build_dir=${BUILD_DIR:-$root/build}
jobs=()
out="$root/docs/fdi"
report_only=0
while (($#)); do
  case "$1" in
    --jobs) jobs=(--jobs "$2"); shift 2 ;;
    --out) out=$2; shift 2 ;;
    --report-only) report_only=1; shift ;;
    *) echo "fdi_benchmark.sh: unknown option $1; expected --jobs N, --out DIR or --report-only" >&2; exit 2 ;;
  esac
done
cd "$root"
if ((!report_only)); then
  for name in fdi-benchmark fdi-roc fdi-roc-false-alarms fdi-false-alarms fdi-closed-loop; do
    echo "fdi_benchmark.sh: $name"
    "$build_dir/server/suspsim" campaign "scenarios/campaigns/$name.yaml" \
      --out "out/campaigns/$name" --no-plot "${jobs[@]}"
  done
fi
/usr/bin/python3 "$root/scripts/fdi_report.py" --campaigns out/campaigns --out "$out"
