#!/usr/bin/env bash
# One shard of a physics batch, as one task of a Slurm array job: shard = array index minus the
# array's first index, of the array's task count (`simgrasp batch --shard auto`), one results file
# per task in a folder on a shared file system. Submit it with scripts/slurm/submit, which also
# queues the merge (scripts/slurm/merge.sbatch) to run once every task has succeeded.
#
# Read from the environment (sbatch exports the submitting shell's):
#   SIMGRASP      the simgrasp binary (a path every node sees)
#   SCENES        the scene library folder
#   TRIALS        trials per scene
#   RESULTS_DIR   where each task writes batch_<array index>.jsonl
#   SEED          the batch seed (default 0)
#   BATCH_FLAGS   more `batch` flags, e.g. "--model models/synth-tiny --perturb standard"
# A failed or killed task is rerun by resubmitting its index (scripts/slurm/submit --only-index):
# its results file resumes, so only its unfinished trials run.
#SBATCH --job-name=simgrasp-batch
#SBATCH --cpus-per-task=1
#SBATCH --output=simgrasp-batch_%A_%a.out
set -euo pipefail
: "${SIMGRASP:?set SIMGRASP to the simgrasp binary}" "${SCENES:?}" "${TRIALS:?}" "${RESULTS_DIR:?}"
mkdir -p "$RESULTS_DIR"
# shellcheck disable=SC2086 # BATCH_FLAGS is a list of flags
exec "$SIMGRASP" batch --scenes "$SCENES" --trials-per-scene "$TRIALS" --seed "${SEED:-0}" \
  --shard auto --jobs "${SLURM_CPUS_PER_TASK:-1}" \
  --results "$RESULTS_DIR/batch_${SLURM_ARRAY_TASK_ID}.jsonl" ${BATCH_FLAGS:-}
