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
# the recipe's final iteration and friction cone: the four are evaluated on the physics they trained on
read -r ITERATIONS CONE < <("$BIN/python" -c "import sys; from forceloco.train.config import preset_config
c = preset_config(sys.argv[1]); print(c.iterations, c.env.friction_cone)" "$PRESET")

at_final() {  # is folder $1's checkpoint (a shipped model.pt, or a run's newest) at the final iteration?
  "$BIN/python" - "$1" "$ITERATIONS" <<'PY'
import sys
from pathlib import Path
from forceloco.train import checkpoint
try:
    final = checkpoint.load(Path(sys.argv[1]))["iteration"] == int(sys.argv[2])  # a folder: its latest
except checkpoint.CheckpointError:  # none yet, or cut short: train --resume deals with it
    final = False
sys.exit(0 if final else 1)
PY
}

drift() {  # the flags in which folder $1's config.json (a run's or a shipped one's) differs
  # from its preset as the code has it now, comma-separated; exits 1 when there are any
  "$BIN/python" - "$1" <<'PY'
import json, sys
from pathlib import Path
from forceloco.train.config import config_from_dict, preset_drift
flags = preset_drift(config_from_dict(json.loads((Path(sys.argv[1]) / "config.json").read_text())))
print(", ".join(flags))
sys.exit(1 if flags else 0)
PY
}

main() {  # the whole run in one function: bash parses it before it starts, so a checkout
  # that changes this file while a campaign runs (sessions apart) cannot derail it
  trained=()  # shipped only once all four are trained: $CKPTS never mixes two recipes
  for variant in ours dr ia oracle; do
    name="${variant}_${PRESET}_s$SEED"
    run="$LOGS/$name"
    if at_final "$CKPTS/$variant"; then
      if flags=$(drift "$CKPTS/$variant"); then
        echo "$variant: $CKPTS/$variant is the final checkpoint ($ITERATIONS iterations), skipped"
        continue
      fi  # shipped from an earlier recipe: the campaign trains it again
      echo "$variant: $CKPTS/$variant was trained with an earlier recipe ($flags): training it again"
    fi
    if compgen -G "$run/model_*.pt" > /dev/null; then
      if ! flags=$(drift "$run"); then
        echo "$run was trained with another recipe (not as its preset has them now: $flags);" \
          "move it aside or set LOGS to another folder" >&2
        exit 1
      fi
      at_final "$run" || "$BIN/forceloco" train --resume "$run" --no-progress
    else
      "$BIN/forceloco" train --variant "$variant" --preset "$PRESET" --seed "$SEED" --run-name "$name" \
        --log-root "$LOGS" --no-progress
    fi
    trained+=("$variant")
  done
  for variant in "${trained[@]}"; do
    name="${variant}_${PRESET}_s$SEED"
    command="forceloco train --variant $variant --preset $PRESET --seed $SEED --run-name $name"
    "$BIN/python" scripts/ship_checkpoint.py "$LOGS/$name" "$CKPTS/$variant" --command "$command"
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
