# Sourced by reproduce.sh and seeds.sh: the recipe's runs, trained to the end resumably.
# Needs BIN, PRESET and LOGS; sets ITERATIONS and CONE, the preset's final iteration and
# friction cone (the variants are evaluated on the physics they trained on).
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

shipped() {  # is folder $2 the final checkpoint of variant $1 with the recipe as the code has
  # it now? Says which; one shipped from an earlier recipe is trained again
  local flags
  at_final "$2" || return 1
  if flags=$(drift "$2"); then
    echo "$1: $2 is the final checkpoint ($ITERATIONS iterations), skipped"
    return 0
  fi
  echo "$1: $2 was trained with an earlier recipe ($flags): training it again"
  return 1
}

train_run() {  # train $LOGS/<variant $1>_<preset>_s<seed $2> to the final iteration: a started
  # run resumes, a finished one is left alone, a run folder of another recipe is refused
  local name="$1_${PRESET}_s$2" flags
  local run="$LOGS/$name"
  if compgen -G "$run/model_*.pt" > /dev/null; then
    if ! flags=$(drift "$run"); then
      echo "$run was trained with another recipe (not as its preset has them now: $flags);" \
        "move it aside or set LOGS to another folder" >&2
      exit 1
    fi
    at_final "$run" || "$BIN/forceloco" train --resume "$run" --no-progress
  else
    "$BIN/forceloco" train --variant "$1" --preset "$PRESET" --seed "$2" --run-name "$name" \
      --log-root "$LOGS" --no-progress
  fi
}

ship_run() {  # ship $LOGS/<variant $1>_<preset>_s<seed $2>'s final checkpoint to folder $3, unpicked
  local name="$1_${PRESET}_s$2"
  "$BIN/python" scripts/ship_checkpoint.py "$LOGS/$name" "$3" \
    --command "forceloco train --variant $1 --preset $PRESET --seed $2 --run-name $name"
}
