#!/usr/bin/env bash
# A shipped checkpoint against the recipe's targets (docs/training.md, "Weight averaging"):
#   forceloco check; the Menagerie force sweep; Table IV survival with 1024 robots per case;
#   the spread of `forceloco check` and survival over the run's last five checkpoints; all on
#   the friction cone the checkpoint trained on (its env.friction_cone). It ends with the table
#   of the targets met (scripts/acceptance_table.py: DEST/acceptance/targets.{md,json}).
# Each step writes its files under DEST/acceptance/ and a rerun keeps those measured on the same
# checkpoint file (SHA-256) with the same settings ("kept …"), measuring the rest, so it goes on
# where an interrupted one stopped; the targets table shows figures measured on fewer robots or
# seconds than the defaults below as not judged.
#
#   bash scripts/acceptance.sh logs/ours_cpu_s7 checkpoints/ours
set -euo pipefail
cd "$(dirname "$0")/.."
RUN=$1
DEST=$2
BIN=${BIN:-.venv/bin}
SURVIVAL_ROBOTS=${SURVIVAL_ROBOTS:-1024}   # the paper's count
SPREAD_ROBOTS=${SPREAD_ROBOTS:-256}        # survival robots per case for each of the last five
CHECK_ROBOTS=${CHECK_ROBOTS:-64}           # forceloco check's walking robots …
CHECK_SECONDS=${CHECK_SECONDS:-30}         # … and seconds
FORCE_ROBOTS=${FORCE_ROBOTS:-16}           # forceloco check's robots per ±30 N case …
FORCE_SECONDS=${FORCE_SECONDS:-6}          # … and seconds
SURVIVAL_SECONDS=${SURVIVAL_SECONDS:-30}   # Table IV rollouts (the paper's 30 s)
SWEEP_SECONDS=${SWEEP_SECONDS:-10}         # each case of the force sweep
OUT="$DEST/acceptance"
mkdir -p "$OUT"
read -r variant cone < <("$BIN/python" -c 'import json, sys
from forceloco.train.config import config_from_dict
c = config_from_dict(json.load(open(sys.argv[1])))
print(c.variant, c.env.friction_cone)' "$DEST/config.json")

# check exits 1 when a bar is missed: record it, go on
"$BIN/forceloco" check "$DEST" --robots "$CHECK_ROBOTS" --seconds "$CHECK_SECONDS" --friction-cone "$cone" \
  --force-robots "$FORCE_ROBOTS" --force-seconds "$FORCE_SECONDS" --json "$OUT/check.json" --resume --no-progress |
  tee "$OUT/check.txt" || true
"$BIN/forceloco" export --checkpoint "$DEST" --out "out/acceptance_export_$variant" > /dev/null
"$BIN/forceloco" deploy --onnx "out/acceptance_export_$variant" --sim --sweep --seconds "$SWEEP_SECONDS" \
  --json "$OUT/sweep.json" --resume | tee "$OUT/sweep.md"
"$BIN/forceloco" evaluate --checkpoint "$variant=$DEST" --protocol survival \
  --survival-robots "$SURVIVAL_ROBOTS" --seconds "$SURVIVAL_SECONDS" --friction-cone "$cone" \
  --out "$OUT/survival" --resume --no-progress
rc=0  # refused (exit 2) when $RUN lacks some of the five: say so, go on
"$BIN/python" scripts/checkpoint_spread.py "$RUN" "$OUT/spread" --last 5 --survival-robots "$SPREAD_ROBOTS" \
  --survival-seconds "$SURVIVAL_SECONDS" --robots "$CHECK_ROBOTS" --seconds "$CHECK_SECONDS" \
  --force-robots "$FORCE_ROBOTS" --force-seconds "$FORCE_SECONDS" --friction-cone "$cone" || rc=$?
if [ "$rc" -eq 2 ] && [ -f "$OUT/spread/spread.json" ]; then
  echo "kept $OUT/spread/spread.json: $RUN does not hold the last five checkpoints to compare it with" >&2
elif [ "$rc" -eq 2 ]; then
  echo "the spread is not measured: rerun this script where $RUN holds its last five checkpoints" >&2
fi
[ "$rc" -eq 0 ] || [ "$rc" -eq 2 ] || exit "$rc"
"$BIN/python" scripts/acceptance_table.py "$DEST" --json "$OUT/targets.json" --md "$OUT/targets.md"
echo "wrote $OUT"
