#!/usr/bin/env bash
# The README's main command: set up, build (Release), then run the paper's fault-free
# experiment headless: the passive and the active (sliding-mode) car on the paper's road,
# each writing its CSV into out/paper/ (or $OUT_DIR).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/setup.sh"
"$root/scripts/build.sh"
out=${OUT_DIR:-$root/out/paper}
mkdir -p "$out"
suspd="${BUILD_DIR:-$root/build}/server/suspd"
# Loopback-only DDS unless the user has their own Cyclone configuration.
export CYCLONEDDS_URI=${CYCLONEDDS_URI:-file://$root/scripts/dds-loopback.xml}
for name in passive active; do
  echo "== scenarios/paper/$name.yaml"
  "$suspd" --scenario "$root/scenarios/paper/$name.yaml" --pace fast --until 4 --record "$out/$name.csv"
done
echo "demo: CSVs written to $out (columns: see README, 'CSV columns')"
