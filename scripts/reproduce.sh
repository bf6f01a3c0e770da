#!/usr/bin/env bash
# The paper's comparison (§IV) on two cores, resumably: train Ours, DR, IA and Oracle with the
# one cpu recipe (same seed and budget), ship each to checkpoints/<variant>/ (final checkpoint,
# no picking), then evaluate all four together into docs/results/comparison/.
# Rerun it after an interruption: finished variants are skipped, a started run is resumed,
# and evaluation skips the protocols already written (--resume).
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-.venv/bin}
SEED=${SEED:-7}                 # the pilots' seed: a pilot of the final preset is the Ours run
LOGS=${LOGS:-logs}
ROBOTS=${ROBOTS:-64}            # per sweep condition (paper: 4096)
SURVIVAL_ROBOTS=${SURVIVAL_ROBOTS:-1024}   # per survival case (the paper's count)
ITERATIONS=$("$BIN/python" -c "from forceloco.train.config import preset_config; print(preset_config('cpu').iterations)")

shipped_final() {  # is checkpoints/$1 the recipe's final checkpoint?
  "$BIN/python" - "$1" "$ITERATIONS" <<'PY'
import sys
from pathlib import Path
from forceloco.train import checkpoint
path = Path("checkpoints") / sys.argv[1] / "model.pt"
sys.exit(0 if path.is_file() and checkpoint.load(path)["iteration"] == int(sys.argv[2]) else 1)
PY
}

same_recipe() {  # does run folder $1 hold the cpu preset as the code has it now?
  "$BIN/python" - "$1" <<'PY'
import json, sys
from pathlib import Path
from forceloco.train.config import config_from_dict, preset_drift
run = Path(sys.argv[1])
drift = preset_drift(config_from_dict(json.loads((run / "config.json").read_text())))
if drift:
    sys.exit(f"{run} was trained with another recipe ({', '.join(drift)} differ from its preset "
             "now); move it aside or set LOGS to another folder")
PY
}

for variant in ours dr ia oracle; do
  run="$LOGS/${variant}_cpu_s$SEED"
  command="forceloco train --variant $variant --preset cpu --seed $SEED --run-name ${variant}_cpu_s$SEED"
  if shipped_final "$variant"; then
    echo "$variant: checkpoints/$variant is the final checkpoint ($ITERATIONS iterations), skipped"
    continue
  fi
  if compgen -G "$run/model_*.pt" > /dev/null; then
    same_recipe "$run"
    "$BIN/forceloco" train --resume "$run" --no-progress
  else
    "$BIN/forceloco" train --variant "$variant" --preset cpu --seed "$SEED" --run-name "${variant}_cpu_s$SEED" \
      --log-root "$LOGS" --no-progress
  fi
  "$BIN/python" scripts/ship_checkpoint.py "$run" "checkpoints/$variant" --command "$command"
done

"$BIN/forceloco" evaluate \
  --checkpoint ours=checkpoints/ours --checkpoint dr=checkpoints/dr \
  --checkpoint ia=checkpoints/ia --checkpoint oracle=checkpoints/oracle \
  --protocol all --robots "$ROBOTS" --survival-robots "$SURVIVAL_ROBOTS" \
  --out docs/results/comparison --resume --no-progress
echo "wrote docs/results/comparison/report.md and summary.json"
