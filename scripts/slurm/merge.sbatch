#!/usr/bin/env bash
# The merge after an array job (queued by scripts/slurm/submit with --dependency=afterok on the
# array, so it runs only when every task succeeded):
#   KIND=batch: RESULTS_DIR/batch_*.jsonl -> report.json, report.md, report.xml (JUnit), gated
#               against BASELINE when it is set (exit 1 on a regression: the job fails);
#   KIND=synth: RESULTS_DIR/shard_*       -> RESULTS_DIR/set, one Cornell-layout set.
#SBATCH --job-name=simgrasp-merge
#SBATCH --cpus-per-task=1
#SBATCH --output=simgrasp-merge_%j.out
set -euo pipefail
: "${SIMGRASP:?set SIMGRASP to the simgrasp binary}" "${RESULTS_DIR:?}" "${KIND:?batch or synth}"
case "$KIND" in
  batch)
    args=(--json "$RESULTS_DIR/report.json" --markdown "$RESULTS_DIR/report.md" --junit "$RESULTS_DIR/report.xml")
    if [ -n "${BASELINE:-}" ]; then args+=(--baseline "$BASELINE"); fi
    exec "$SIMGRASP" merge "$RESULTS_DIR"/batch_*.jsonl "${args[@]}"
    ;;
  synth)
    exec "$SIMGRASP" merge --synth "$RESULTS_DIR/set" "$RESULTS_DIR"/shard_*
    ;;
  *)
    echo "KIND must be batch or synth, not '$KIND'" >&2
    exit 2
    ;;
esac
