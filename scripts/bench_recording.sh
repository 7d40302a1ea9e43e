#!/usr/bin/env bash
# What recording costs: suspd --pace fast --until T on the paper's active car, without a
# recorder and with each format, whole-process wall time (start to exit, the file closed)
# side by side, REPEAT times interleaved; the table gives the median of each.
#   scripts/bench_recording.sh [BUILD_DIR] [REPEAT] [UNTIL_S] [OTHER_SUSPD]
#   (defaults: build 5 4)
# OTHER_SUSPD: a second suspd (another build) run in the same rounds, interleaved with the
# first, for an A/B in the same minutes; its rows are marked "B".
# "RTF ratio" is suspd's own real-time factor with the recorder over the one without, both of
# the same binary and the same rounds: what a recording costs the loop (targets: >= 0.8
# binary, >= 0.5 CSV). On a shared machine the ratio holds better than the absolute figures.
# The files go to $TMPDIR (default /tmp), removed after each run: on a tmpfs that measures
# the recorder, on a disk the disk too.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build} repeat=${2:-5} until_s=${3:-4} other=${4:-}
scenario=$root/scenarios/paper/active.yaml
tmp=$(mktemp -d "${TMPDIR:-/tmp}/suspftc_bench_rec.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
formats=(none csv mat mat5)
binaries=(A)
declare -A suspds=([A]=$build/server/suspd)
if [[ -n $other ]]; then
  binaries+=(B)
  suspds[B]=$other
fi
declare -A walls rtfs sizes cpus
TIMEFORMAT='%3U %3S' # bash's time: the process's user and system CPU
for ((i = 0; i < repeat; i++)); do
  for f in "${formats[@]}"; do
    for b in "${binaries[@]}"; do
      case $f in
        none) rec=() ;;
        csv) rec=(--record "$tmp/run.csv") ;;
        mat) rec=(--record "$tmp/run.mat") ;;
        mat5) rec=(--record "$tmp/run5.mat" --format mat5) ;;
      esac
      start=$(date +%s%N)
      { time "${suspds[$b]}" --scenario "$scenario" --pace fast --until "$until_s" \
        --publish-rate 1 --domain 0 "${rec[@]}" >"$tmp/log" 2>&1; } 2>"$tmp/cpu"
      end=$(date +%s%N)
      cpus[$b$f]+="$(awk '{print $1 + $2}' "$tmp/cpu") "
      walls[$b$f]+="$(((end - start) / 1000)) "
      rtfs[$b$f]+="$(sed -n 's/.*real-time factor \([0-9.]*\) while running.*/\1/p' "$tmp/log" | head -1) "
      if [[ $f != none ]]; then sizes[$b$f]=$(stat -c %s "${rec[1]}"); rm -f "${rec[1]}"; fi
    done
  done
done
median() { tr ' ' '\n' | grep -v '^$' | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
printf "suspd --pace fast --until %s (paper active car, 10 kHz), median of %d, files in %s\n" \
  "$until_s" "$repeat" "${TMPDIR:-/tmp}"
[[ -n $other ]] && printf "A: %s\nB: %s\n" "${suspds[A]}" "${suspds[B]}"
printf "%-7s %10s %12s %14s %10s %8s %9s %12s\n" format "wall (s)" "process RTF" "suspd's RTF" \
  "RTF ratio" cost "CPU (s)" "file (MB)"
for b in "${binaries[@]}"; do
  base=$(echo "${walls[${b}none]}" | median)
  base_rtf=$(echo "${rtfs[${b}none]}" | median)
  for f in "${formats[@]}"; do
    w=$(echo "${walls[$b$f]}" | median)
    c=$(echo "${cpus[$b$f]}" | median)
    r=$(echo "${rtfs[$b$f]}" | median)
    name=$f
    [[ -n $other ]] && name="$b $f"
    awk -v w="$w" -v b="$base" -v r="$r" -v r0="$base_rtf" -v u="$until_s" -v f="$name" \
      -v s="${sizes[$b$f]:-0}" -v c="$c" 'BEGIN {
      printf "%-7s %10.3f %12.1f %14.1f %10.2f %7.0f%% %9.3f %12.1f\n", f, w / 1e6, u / (w / 1e6),
        r, r / r0, 100 * (w - b) / w, c, s / 1e6 }'
  done
done
echo "cost: the share of the recorded run's wall time that the recording adds (0% for none);"
echo "CPU: the process's user + system time, all its threads (what a loaded machine shares out)"
