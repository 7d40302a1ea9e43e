#!/usr/bin/env bash
# What recording costs: suspd --pace fast --until T on the paper's active car, without a
# recorder and with each format, whole-process wall time (start to exit, the file closed)
# side by side, REPEAT times interleaved; the table gives the median of each.
#   scripts/bench_recording.sh [BUILD_DIR] [REPEAT] [UNTIL_S]     (defaults: build 5 4)
# The files go to $TMPDIR (default /tmp), removed after each run: on a tmpfs that measures
# the recorder, on a disk the disk too.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build} repeat=${2:-5} until_s=${3:-4}
suspd=$build/server/suspd
scenario=$root/scenarios/paper/active.yaml
tmp=$(mktemp -d "${TMPDIR:-/tmp}/suspftc_bench_rec.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
formats=(none csv mat mat5)
declare -A walls rtfs sizes
for ((i = 0; i < repeat; i++)); do
  for f in "${formats[@]}"; do
    case $f in
      none) rec=() ;;
      csv) rec=(--record "$tmp/run.csv") ;;
      mat) rec=(--record "$tmp/run.mat") ;;
      mat5) rec=(--record "$tmp/run5.mat" --format mat5) ;;
    esac
    start=$(date +%s%N)
    "$suspd" --scenario "$scenario" --pace fast --until "$until_s" --publish-rate 1 \
      --domain 0 "${rec[@]}" >"$tmp/log" 2>&1
    end=$(date +%s%N)
    walls[$f]+="$(((end - start) / 1000)) "
    rtfs[$f]+="$(sed -n 's/.*real-time factor \([0-9.]*\) while running.*/\1/p' "$tmp/log" | head -1) "
    if [[ $f != none ]]; then sizes[$f]=$(stat -c %s "${rec[1]}"); rm -f "${rec[1]}"; fi
  done
done
median() { tr ' ' '\n' | grep -v '^$' | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
base=$(echo "${walls[none]}" | median)
printf "suspd --pace fast --until %s (paper active car, 10 kHz), median of %d, files in %s\n" \
  "$until_s" "$repeat" "${TMPDIR:-/tmp}"
printf "%-6s %10s %12s %14s %10s %12s\n" format "wall (s)" "process RTF" "suspd's RTF" "cost" "file (MB)"
for f in "${formats[@]}"; do
  w=$(echo "${walls[$f]}" | median)
  r=$(echo "${rtfs[$f]}" | median)
  awk -v w="$w" -v b="$base" -v r="$r" -v u="$until_s" -v f="$f" -v s="${sizes[$f]:-0}" 'BEGIN {
    printf "%-6s %10.3f %12.1f %14.1f %9.0f%% %12.1f\n", f, w / 1e6, u / (w / 1e6), r,
      100 * (w - b) / w, s / 1e6 }'
done
echo "cost: the share of the recorded run's wall time that the recording adds (0% for none)"
