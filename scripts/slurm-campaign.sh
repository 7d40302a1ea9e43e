#!/bin/bash
# A campaign as a Slurm job array: each task runs one shard, a dependent job merges them
# (docs/campaigns-cluster.md). The output folder must be on a file system every node sees.
#   jid=$(sbatch --parsable --array=0-15 --cpus-per-task=8 scripts/slurm-campaign.sh SPEC OUT)
#   sbatch --dependency=afterok:$jid --kill-on-invalid-dep=yes scripts/slurm-campaign.sh --merge OUT
# Task I of N (SLURM_ARRAY_TASK_ID, SLURM_ARRAY_TASK_COUNT) runs shard I/N with
# SLURM_CPUS_PER_TASK worker threads into OUT/.shardI.partial, resuming what a killed or
# requeued attempt left there, and renames it to OUT/shardI once complete: OUT/shardI is never
# half a shard, and a requeued task whose shard is there already does nothing. The merge job
# combines OUT/shard* into OUT/merged (it checks that every shard is there, once).
# suspsim is $SUSPSIM, else the one on PATH. Exit codes: suspsim's (0 done, 2 bad spec, folder
# or options, 130 stopped by a signal: the task may be requeued and resumes).
#SBATCH --job-name=suspftc-campaign
#SBATCH --cpus-per-task=1
set -euo pipefail
suspsim=${SUSPSIM:-suspsim}
if [[ ${1:-} == --merge ]]; then
  out=${2:?usage: slurm-campaign.sh --merge OUT}
  shopt -s nullglob
  shards=("$out"/shard*)
  ((${#shards[@]})) || { echo "slurm-campaign: no $out/shard* folders to merge" >&2; exit 2; }
  exec "$suspsim" merge "${shards[@]}" --out "$out/merged"
fi
spec=${1:?usage: slurm-campaign.sh SPEC OUT (as a task of sbatch --array=0-N-1)}
out=${2:?usage: slurm-campaign.sh SPEC OUT}
i=${SLURM_ARRAY_TASK_ID:?not a task of a job array: submit with sbatch --array=0-N-1}
n=${SLURM_ARRAY_TASK_COUNT:?not a task of a job array: submit with sbatch --array=0-N-1}
jobs=${SLURM_CPUS_PER_TASK:-1}
final=$out/shard$i
partial=$out/.shard$i.partial
mkdir -p "$out"
if [[ -d $final ]]; then
  echo "slurm-campaign: $final is complete already (a requeued task): nothing to do"
  exit 0
fi
resume=()
[[ -d $partial ]] && resume=(--resume)
"$suspsim" campaign "$spec" --out "$partial" --shard "$i/$n" --jobs "$jobs" --no-plot "${resume[@]}"
# rename(2) of the folder: it appears whole or not at all.
mv -T "$partial" "$final"
echo "slurm-campaign: shard $i/$n complete in $final"
