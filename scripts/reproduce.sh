#!/usr/bin/env bash
# The paper's comparison (§IV) on two cores, resumably: train Ours, DR, IA and Oracle with the
# one cpu recipe (same seed and budget), ship the four to checkpoints/<variant>/ once all are
# trained (final checkpoint, no picking), evaluate them together into
# docs/results/comparison/, then check the shipped Ours against the recipe's targets, with
# the spread of its run's last five checkpoints (scripts/acceptance.sh), and run it through
# the deployment path (scripts/deployment_results.sh: sim-to-sim, leash trials).
# Rerun it after an interruption: shipped variants are skipped, a started run is resumed, a
# finished one is shipped without training, and evaluation keeps each protocol's parts
# already made for the same checkpoint and settings (--resume). The variables below change
# where it writes and how much it evaluates (tests/test_reproduce.py runs it on the smoke
# preset in a temporary folder).
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-.venv/bin}
SEED=${SEED:-7}                 # the pilots' seed: a pilot of the final preset is the Ours run
PRESET=${PRESET:-cpu}
LOGS=${LOGS:-logs}
CKPTS=${CKPTS:-checkpoints}
OUT=${OUT:-docs/results/comparison}
ROBOTS=${ROBOTS:-64}            # per sweep condition (paper: 4096)
SURVIVAL_ROBOTS=${SURVIVAL_ROBOTS:-1024}   # per survival case (the paper's count)
EVAL_SECONDS=${EVAL_SECONDS:-30}           # sweep and survival rollouts (the paper's 30 s)
source scripts/recipe_runs.sh   # ITERATIONS, CONE, shipped, train_run, ship_run

main() {  # the whole run in one function: bash parses it before it starts, so a checkout
  # that changes this file while a campaign runs (sessions apart) cannot derail it
  trained=()  # shipped only once all four are trained: $CKPTS never mixes two recipes
  for variant in ours dr ia oracle; do
    shipped "$variant" "$CKPTS/$variant" && continue
    train_run "$variant" "$SEED"
    trained+=("$variant")
  done
  for variant in "${trained[@]}"; do
    ship_run "$variant" "$SEED" "$CKPTS/$variant"
  done

  "$BIN/forceloco" evaluate \
    --checkpoint ours="$CKPTS/ours" --checkpoint dr="$CKPTS/dr" \
    --checkpoint ia="$CKPTS/ia" --checkpoint oracle="$CKPTS/oracle" \
    --protocol all --robots "$ROBOTS" --survival-robots "$SURVIVAL_ROBOTS" \
    --seconds "$EVAL_SECONDS" --friction-cone "$CONE" --out "$OUT" --resume --no-progress
  echo "wrote $OUT/report.md and summary.json"
  bash scripts/acceptance.sh "$LOGS/ours_${PRESET}_s$SEED" "$CKPTS/ours"
  bash scripts/deployment_results.sh "$CKPTS/ours"
}

main "$@"; exit
