#!/usr/bin/env bash
# Runs the shipped fault campaigns (scenarios/campaigns/*.yaml) with suspsim campaign, each into
# out/campaigns/NAME, and copies each summary.md and criticality.png to docs/campaigns/NAME/
# (runs.csv stays in out/: it is large and made again in a minute). Needs a build (build/ or
# $BUILD_DIR). Options: --jobs N (default: one per core), --only NAME.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build_dir=${BUILD_DIR:-$root/build}
jobs=()
only=""
while (($#)); do
  case "$1" in
    --jobs) jobs=(--jobs "$2"); shift 2 ;;
    --only) only="$2"; shift 2 ;;
    *) echo "campaigns.sh: unknown option $1; expected --jobs N or --only NAME" >&2; exit 2 ;;
  esac
done
cd "$root"
for spec in scenarios/campaigns/*.yaml; do
  name=$(basename "$spec" .yaml)
  [[ -z "$only" || "$only" == "$name" ]] || continue
  echo "campaigns.sh: $name"
  "$build_dir/server/suspsim" campaign "$spec" --out "out/campaigns/$name" "${jobs[@]}"
  mkdir -p "docs/campaigns/$name"
  cp "out/campaigns/$name/summary.md" "docs/campaigns/$name/"
  [[ -f "out/campaigns/$name/criticality.png" ]] && cp "out/campaigns/$name/criticality.png" "docs/campaigns/$name/"
done
echo "campaigns.sh: summaries in docs/campaigns/"
