#!/usr/bin/env bash
# The fault detector's robustness benchmark (docs/fdi/robustness.md): runs every campaign of
# scenarios/campaigns/robustness/ with suspsim campaign into out/robustness/NAME, then
# scripts/fdi_robust_report.py writes docs/fdi/robustness.md, robustness-roc.png and
# robustness.json (or --out DIR). About 10 minutes of wall time on 2 cores. Needs a build
# (build/ or $BUILD_DIR).
#   scripts/fdi_robustness.sh [--jobs N] [--out DIR] [--report-only] [--only NAME]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build_dir=${BUILD_DIR:-$root/build}
jobs=()
out="$root/docs/fdi"
report_only=0
only=""
while (($#)); do
  case "$1" in
    --jobs) jobs=(--jobs "$2"); shift 2 ;;
    --out) out=$2; shift 2 ;;
    --report-only) report_only=1; shift ;;
    --only) only=$2; shift 2 ;;
    *) echo "fdi_robustness.sh: unknown option $1; expected --jobs N, --out DIR, --report-only or --only NAME" >&2; exit 2 ;;
  esac
done
cd "$root"
if ((!report_only)); then
  for spec in scenarios/campaigns/robustness/*.yaml; do
    name=$(basename "$spec" .yaml)
    [[ -n $only && $name != "$only" ]] && continue
    echo "fdi_robustness.sh: $name"
    "$build_dir/server/suspsim" campaign "$spec" --out "out/robustness/$name" --no-plot "${jobs[@]}"
  done
fi
/usr/bin/python3 "$root/scripts/fdi_robust_report.py" --campaigns out/robustness --out "$out"
