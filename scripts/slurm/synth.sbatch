#!/usr/bin/env bash
# One shard of a synth set, as one task of a Slurm array job (`simgrasp synth --shard auto`): each
# task writes its own folder, RESULTS_DIR/shard_<array index>; the merge joins them into one
# Cornell-layout set, byte for byte what one unsharded run writes.
#
# Read from the environment:
#   SIMGRASP      the simgrasp binary
#   SCENES        the scene library folder
#   IMAGES        images in the whole set
#   RESULTS_DIR   where the shard folders go
#   SEED          the seed (default 0)
#   SYNTH_FLAGS   more `synth` flags, e.g. "--candidates 20 --view top"
# A killed task resumes from its folder's synth.jsonl when its index is resubmitted.
#SBATCH --job-name=simgrasp-synth
#SBATCH --cpus-per-task=1
#SBATCH --output=simgrasp-synth_%A_%a.out
set -euo pipefail
: "${SIMGRASP:?set SIMGRASP to the simgrasp binary}" "${SCENES:?}" "${IMAGES:?}" "${RESULTS_DIR:?}"
mkdir -p "$RESULTS_DIR"
# shellcheck disable=SC2086 # SYNTH_FLAGS is a list of flags
exec "$SIMGRASP" synth --scenes "$SCENES" --images "$IMAGES" --seed "${SEED:-0}" \
  --shard auto --jobs "${SLURM_CPUS_PER_TASK:-1}" \
  --out "$RESULTS_DIR/shard_${SLURM_ARRAY_TASK_ID}" ${SYNTH_FLAGS:-}
