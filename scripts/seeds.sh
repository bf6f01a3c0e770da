#!/usr/bin/env bash
# More training seeds for the comparison (docs/training.md, "More seeds"): train each of
# $VARIANTS again with seed $SEED and the recipe of reproduce.sh, ship its final checkpoint,
# unpicked, to $RUNS/<variant>_<preset>_s<seed>/final, evaluate it there with every protocol
# and the comparison's settings beside the other three shipped checkpoints (their parts are
# copied from $OUT, made by reproduce.sh, so only the new checkpoint is measured), and after
# each one tabulate every seed in $OUT and $RUNS/*/final/comparison* with
# scripts/seed_table.py into $SEEDS_OUT. Rerun it after an interruption: a shipped seed is
# not trained again, a started run resumes, an evaluation keeps the parts it has (--resume).
#   SEED=8 VARIANTS="dr oracle" nohup bash scripts/seeds.sh > logs/seeds.out 2>&1 &
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-.venv/bin}
SEED=${SEED:-8}
VARIANTS=${VARIANTS:-ours dr ia oracle}
PRESET=${PRESET:-cpu}
LOGS=${LOGS:-logs}
CKPTS=${CKPTS:-checkpoints}
RUNS=${RUNS:-runs}
OUT=${OUT:-docs/results/comparison}
SEEDS_OUT=${SEEDS_OUT:-docs/results/seeds}
ROBOTS=${ROBOTS:-64}
SURVIVAL_ROBOTS=${SURVIVAL_ROBOTS:-1024}
EVAL_SECONDS=${EVAL_SECONDS:-30}
source scripts/recipe_runs.sh   # ITERATIONS, CONE, shipped, train_run, ship_run

main() {  # one function, read whole before it starts (as reproduce.sh)
  shopt -s nullglob
  for variant in $VARIANTS; do
    final="$RUNS/${variant}_${PRESET}_s$SEED/final"
    if ! shipped "$variant" "$final"; then
      train_run "$variant" "$SEED"
      ship_run "$variant" "$SEED" "$final"
    fi
    checkpoints=()
    for method in ours dr ia oracle; do
      if [ "$method" = "$variant" ]; then
        checkpoints+=(--checkpoint "$method=$final")
        continue
      fi
      checkpoints+=(--checkpoint "$method=$CKPTS/$method")
      for part in "$OUT"/*/"$method.json"; do  # the shipped one's parts, kept by --resume
        protocol=$(basename "$(dirname "$part")")
        if [ ! -f "$final/comparison/$protocol/$method.json" ]; then
          mkdir -p "$final/comparison/$protocol"
          cp "$part" "$final/comparison/$protocol/"
        fi
      done
    done
    "$BIN/forceloco" evaluate "${checkpoints[@]}" --protocol all \
      --robots "$ROBOTS" --survival-robots "$SURVIVAL_ROBOTS" --seconds "$EVAL_SECONDS" \
      --friction-cone "$CONE" --out "$final/comparison" --resume --no-progress
    "$BIN/python" scripts/seed_table.py "$OUT" "$RUNS"/*_"${PRESET}"_s*/final/comparison* \
      --out "$SEEDS_OUT" > /dev/null
    echo "wrote $final/comparison/report.md and $SEEDS_OUT/seeds.md"
  done
}

main "$@"; exit
