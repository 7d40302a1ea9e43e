#!/usr/bin/env bash
# What a recording leaves after a full disk and after a SIGKILL, for suspd --record in every
# format: a file that its readers load (h5py for MAT 7.3, scipy for MAT 5, pandas for CSV),
# whole rows only, the stop said (exit 3, "# truncated: ..." in a CSV, meta.stopped in a MAT
# file), and never a crash at exit.
#   recording_failures.sh SUSPD SCENARIO DOMAIN   (CYCLONEDDS_URI as the other integration tests)
# The full disk is a 1 MiB tmpfs in a private mount namespace: skipped (77) where that cannot
# be made (not root, no unshare).
set -euo pipefail
suspd=$1 scenario=$2 domain=$3
out=$(mktemp -d /tmp/suspftc_rec_fail.XXXXXX)
trap 'rm -rf "$out"' EXIT
py=/usr/bin/python3

if ! unshare -m sh -c "mount -t tmpfs -o size=1m tmpfs '$out'" 2>/dev/null; then
  echo "recording_failures: no private tmpfs here (needs root and unshare -m)"
  exit 77
fi

# The full disk: each format on its own 1 MiB tmpfs, a run that needs 8 to 16 MiB.
full() {
  local name=$1
  shift
  mkdir -p "$out/$name.d"
  set +e
  # The tmpfs lives as long as the namespace: the file is copied out before it ends.
  unshare -m bash -c 'd=$1; shift
    mount -t tmpfs -o size=1m tmpfs "$d" || exit 90
    "$@"; rc=$?
    mkdir -p "$d.copy" && cp -a "$d"/. "$d.copy"/
    exit $rc' _ "$out/$name.d" timeout 60 "$suspd" --scenario "$scenario" --pace fast \
    --until 1 --publish-rate 1 --domain "$domain" --record "$out/$name.d/$name" "$@" \
    >"$out/$name.log" 2>&1
  local rc=$?
  set -e
  if [[ $rc -ne 3 ]]; then
    echo "recording_failures: $name on a full disk: exit $rc, expected 3 (139 is a crash)" >&2
    cat "$out/$name.log" >&2
    exit 1
  fi
  grep -q "stopped early" "$out/$name.log" || {
    echo "recording_failures: $name: the log does not say the recording stopped" >&2
    exit 1
  }
  if grep -q "recorded to" "$out/$name.log"; then
    echo "recording_failures: $name: 'recorded to' after a stopped recording" >&2
    exit 1
  fi
}
full run.mat
full run5.mat --format mat5
full run.csv

"$py" - "$out" <<'EOF'
import sys, h5py, numpy as np, pandas as pd, scipy.io
out = sys.argv[1]
def text(v):
    return "".join(chr(c) for c in np.asarray(v[()]).ravel(order="F")) if v.size else ""
f = h5py.File(f"{out}/run.mat.d.copy/run.mat", "r")
x, t = np.asarray(f["x"]).T, np.asarray(f["t"]).ravel()
stopped = text(f["meta"]["stopped"])
assert x.shape[0] >= 1000 and x.shape[0] % 1000 == 0, x.shape  # whole chunks
assert t[-1] == round((x.shape[0] - 1) * 1e-4, 4), t[-1]
assert "almost full" in stopped, stopped
m = scipy.io.loadmat(f"{out}/run5.mat.d.copy/run5.mat")
assert m["x"].shape[0] > 0 and m["t"].shape[0] == m["x"].shape[0], m["x"].shape
assert "almost full" in str(m["meta"]["stopped"][0, 0].item()), m["meta"]["stopped"]
lines = open(f"{out}/run.csv.d.copy/run.csv").read().split("\n")
assert lines[-1] == "" and lines[-2].startswith("# truncated: No space left on device after "), lines[-2][:80]
c = pd.read_csv(f"{out}/run.csv.d.copy/run.csv", comment="#")
assert len(c) > 100 and not c.iloc[-1].isna().any(), c.tail(1)
assert lines[-2].endswith(f" after {len(c)} rows"), (lines[-2], len(c))
print(f"full disk: MAT 7.3 {x.shape[0]} rows, MAT 5 {m['x'].shape[0]} rows, CSV {len(c)} rows, each whole")
EOF

# susp record on a full disk: a paused server, the recorder on its own 1 MiB tmpfs, matched
# (the status counts its reader), then the run. Exit 6, the file loads.
susp=$(dirname "$suspd")/../client/susp
"$suspd" --scenario "$scenario" --pace fast --until 1 --publish-rate 10000 --paused \
  --domain "$domain" --quiet &
server=$!
mkdir -p "$out/rec.d"
set +e
unshare -m bash -c 'd=$1; susp=$2; domain=$3
  mount -t tmpfs -o size=1m tmpfs "$d" || exit 90
  "$susp" --domain "$domain" --timeout 20 record --out "$d/rec.mat" --for 1 2>"$d.log" &
  rec=$!
  for _ in $(seq 1 300); do
    n=$("$susp" --domain "$domain" --timeout 10 --json status |
      sed -n "s/.*\"state_readers\": \([0-9]*\).*/\1/p")
    [[ ${n:-0} -ge 1 ]] && break
  done
  "$susp" --domain "$domain" --timeout 10 resume >/dev/null
  wait $rec; rc=$?
  mkdir -p "$d.copy" && cp -a "$d"/. "$d.copy"/
  exit $rc' _ "$out/rec.d" "$susp" "$domain"
rc=$?
set -e
wait $server || true
if [[ $rc -ne 7 ]]; then
  echo "recording_failures: susp record on a full disk: exit $rc, expected 7 (the file refused a write)" >&2
  cat "$out/rec.d.log" >&2
  exit 1
fi
"$py" - "$out" <<'EOF'
import sys, h5py, numpy as np
out = sys.argv[1]
f = h5py.File(f"{out}/rec.d.copy/rec.mat", "r")
x = np.asarray(f["x"]).T
assert x.shape[0] >= 1000 and x.shape[0] % 1000 == 0, x.shape
print(f"full disk under susp record: MAT 7.3 {x.shape[0]} rows, whole")
EOF

# SIGKILL: a long run recording; killed once the file holds a chunk (the file's size says it).
killed() {
  local name=$1 min_bytes=$2
  shift 2
  "$suspd" --scenario "$scenario" --pace fast --until 60 --publish-rate 1 --domain "$domain" \
    --quiet --record "$out/$name" "$@" &
  local pid=$!
  local deadline=$((SECONDS + 30))
  while [[ $(stat -c %s "$out/$name" 2>/dev/null || echo 0) -lt $min_bytes ]]; do
    if ((SECONDS > deadline)) || ! kill -0 $pid 2>/dev/null; then
      echo "recording_failures: $name never grew to $min_bytes bytes" >&2
      kill -9 $pid 2>/dev/null || true
      exit 1
    fi
    sleep 0.01  # the poll's period; the file's size is what is waited for
  done
  kill -9 $pid
  wait $pid || true
}
killed k.mat 4000000
killed k.csv 4000000
"$py" - "$out" <<'EOF'
import sys, h5py, numpy as np, pandas as pd
out = sys.argv[1]
f = h5py.File(f"{out}/k.mat", "r")
x = np.asarray(f["x"]).T
assert x.shape[0] >= 1000 and x.shape[0] % 1000 == 0, x.shape
steps = np.asarray(f["step"]).ravel()
assert (steps == np.arange(len(steps))).all()
# A kill while the writer's write() of a chunk is under way may leave that write part done
# (the kernel stops a write to a regular file between pages on a fatal signal): then the file
# ends in a line without its newline, which is all that may be partial. Every line with its
# newline is a whole row (docs/formats.md says so, and how to drop the partial one).
import io
raw = open(f"{out}/k.csv", "rb").read()
partial = b""
if not raw.endswith(b"\n"):
    cut = raw.rfind(b"\n") + 1
    raw, partial = raw[:cut], raw[cut:]
c = pd.read_csv(io.BytesIO(raw), comment="#")
assert len(c) >= 1000 and not c.iloc[-1].isna().any() and (c["step"] == range(len(c))).all()
assert partial.count(b",") < len(c.columns) - 1, "a line without its newline held a whole row"
print(f"SIGKILL: MAT 7.3 {x.shape[0]} rows, CSV {len(c)} rows, each whole and loadable"
      f"{' (and a partial last line of %d bytes, cut by the kill)' % len(partial) if partial else ''}")
EOF
echo "recording_failures: a full disk and a SIGKILL leave files that load"
