#!/usr/bin/env bash
# suspd --record into a MAT file and into a CSV, the same run: every value equal, read by h5py
# (mat_vs_csv.py). And the comparison can fail: a run with another sprung mass differs.
#   mat_record.sh SUSPD DOMAIN   (CYCLONEDDS_URI as the other integration tests set it)
set -euo pipefail
suspd=$1 domain=$2
here=$(cd "$(dirname "$0")" && pwd)
scenario=$here/../../scenarios/paper/heave-fault-ftc.yaml
out=$(mktemp -d /tmp/suspftc_mat_record.XXXXXX)
trap 'rm -rf "$out"' EXIT
run() { "$suspd" --scenario "$scenario" --pace fast --until 2 --domain "$domain" --quiet "$@"; }
run --record "$out/run.csv"
run --record "$out/run.mat"
run --record "$out/run.bin" --format mat   # the format by --format, whatever the name
run --record "$out/heavier.mat" --set vehicle.sprung_mass_kg=1501
compare() { /usr/bin/python3 "$here/mat_vs_csv.py" "$@"; }
compare "$out/run.csv" "$out/run.mat" --meta source=suspd scenario=paper-heave-fault-ftc \
  scenario_file="$scenario"
compare "$out/run.csv" "$out/run.bin"
# "Differs" is exit 1 with the reader's count of differences; any other exit (2: bad usage)
# or a crash (Python's traceback also exits 1, without the count) is a broken check, not a
# difference.
rc=0
compare "$out/run.csv" "$out/heavier.mat" >"$out/differ.txt" 2>&1 || rc=$?
if [ "$rc" -ne 1 ] || ! grep -q ' difference(s) in [0-9]* values$' "$out/differ.txt"; then
  echo "mat_record: comparing a run with another sprung mass must exit 1 naming its differences;" \
    "it exited $rc:" >&2
  cat "$out/differ.txt" >&2
  exit 1
fi
tail -1 "$out/differ.txt"
echo "mat_record: the MAT records equal the CSV; a different run does not"
