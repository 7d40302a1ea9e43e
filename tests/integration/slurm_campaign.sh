#!/bin/bash
# The shipped sensor-fault campaign on a real one-node Slurm cluster (scripts/slurm-local.sh):
# scripts/slurm-campaign.sh as a job array of 4 shards and a merge job that depends on it;
# runs.csv, summary.md and criticality.csv byte for byte those of the local unsharded run.
# Before the cluster, a task killed mid-shard (as a requeue would) leaves no shard folder, only
# its partial one, and the task run again resumes it. Every wait is bounded; the cluster is
# stopped and the scratch folder removed on any exit.
#   slurm_campaign.sh SUSPSIM SOURCE_DIR
# Exit 77 (skipped) without sbatch or without root.
set -euo pipefail
suspsim=$(realpath "$1")
src=$(realpath "$2")
command -v sbatch >/dev/null || { echo "skipped: no sbatch (apt-get install slurm-wlm munge; scripts/setup.sh)"; exit 77; }
[[ $(id -u) == 0 ]] || { echo "skipped: a local slurmd runs jobs as root; run as root"; exit 77; }
# Slurm 22.05 resolves no address in a network namespace with loopback only (scripts/slurm-local.sh).
ip -4 -o addr show scope global 2>/dev/null | grep -q . ||
  { echo "skipped: no network interface but loopback (e.g. unshare -n): Slurm cannot resolve addresses there"; exit 77; }
spec=$src/scenarios/campaigns/sensor-faults.yaml
job=$src/scripts/slurm-campaign.sh
cluster=$src/scripts/slurm-local.sh
scratch=$(mktemp -d /tmp/suspftc-slurm.XXXXXX)
cleanup() {
  "$cluster" stop "$scratch/cluster" || true
  rm -rf "$scratch"
}
trap cleanup EXIT
trap 'exit 1' TERM INT  # so that the EXIT trap stops the cluster on a timeout's signal too
fail() { echo "FAIL: $*" >&2; for f in "$scratch"/logs/* "$scratch"/cluster/log/*; do [[ -f $f ]] && { echo "--- $f"; tail -20 "$f"; }; done >&2; exit 1; }
export SUSPSIM=$suspsim

# The local, unsharded run: what the cluster must reproduce.
"$suspsim" campaign "$spec" --out "$scratch/local" --jobs 2 --no-plot >"$scratch/local.log" 2>&1 ||
  { cat "$scratch/local.log"; fail "the local run"; }

# A requeued task: the first attempt killed once it has finished rows, the second resumes.
mkdir -p "$scratch/logs" "$scratch/requeue"
SLURM_ARRAY_TASK_ID=1 SLURM_ARRAY_TASK_COUNT=4 SLURM_CPUS_PER_TASK=1 \
  setsid "$job" "$spec" "$scratch/requeue" >"$scratch/logs/attempt1" 2>&1 &
pid=$!
journal=$scratch/requeue/.shard1.partial/runs.partial.csv
for _ in $(seq 600); do  # 60 s at most for three rows
  [[ -f $journal && $(wc -l <"$journal") -ge 4 ]] && break
  kill -0 $pid 2>/dev/null || break
  sleep 0.1
done
[[ -f $journal && $(wc -l <"$journal") -ge 4 ]] || fail "the first attempt wrote no rows"
kill -KILL -- -$pid
wait $pid 2>/dev/null || true
[[ ! -e $scratch/requeue/shard1 ]] || fail "a killed task left a shard folder"
SLURM_ARRAY_TASK_ID=1 SLURM_ARRAY_TASK_COUNT=4 SLURM_CPUS_PER_TASK=2 \
  "$job" "$spec" "$scratch/requeue" >"$scratch/logs/attempt2" 2>&1 || fail "the second attempt"
grep -q "resumed" "$scratch/logs/attempt2" || fail "the second attempt did not resume"
[[ -f $scratch/requeue/shard1/runs.csv && ! -e $scratch/requeue/.shard1.partial ]] ||
  fail "the resumed shard was not renamed into place"
SLURM_ARRAY_TASK_ID=1 SLURM_ARRAY_TASK_COUNT=4 "$job" "$spec" "$scratch/requeue" \
  >"$scratch/logs/attempt3" 2>&1 || fail "the third attempt"
grep -q "complete already" "$scratch/logs/attempt3" || fail "a requeue of a complete shard ran again"

# A free controller port (and the next one, slurmd's), so that clusters side by side differ.
port=${SLURM_LOCAL_PORT:-}
if [[ -z $port ]]; then
  for p in $(seq 16817 2 16999); do
    if ! ss -Htln "( sport = :$p or sport = :$((p + 1)) )" | grep -q .; then port=$p; break; fi
  done
fi
[[ -n $port ]] || fail "no free port pair in 16817-17000"
conf=$(SLURM_LOCAL_PORT=$port "$cluster" start "$scratch/cluster") || fail "the cluster did not start"
eval "$conf"
export SLURM_CONF

cd "$scratch"
out=$scratch/slurm
jid=$(sbatch --parsable --array=0-3 --cpus-per-task=1 -o "$scratch/logs/shard-%a.log" \
  "$job" "$spec" "$out") || fail "sbatch of the array"
# --wait: sbatch returns when the merge job ends, with its exit code; a failed shard cancels
# the merge (--kill-on-invalid-dep). Bounded: 150 s.
timeout 150 sbatch --wait --parsable --dependency=afterok:"$jid" --kill-on-invalid-dep=yes \
  -o "$scratch/logs/merge.log" "$job" --merge "$out" >/dev/null || fail "the merge job (array $jid)"
for f in runs.csv summary.md criticality.csv; do
  cmp "$scratch/local/$f" "$out/merged/$f" || fail "$f differs from the local run's"
done
ls -a "$out" | grep -q partial && fail "a partial shard folder is left"
echo "slurm campaign: $(($(wc -l <"$out/merged/runs.csv") - 1)) rows from 4 array tasks equal the local run's"
