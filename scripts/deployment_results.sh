#!/usr/bin/env bash
# A shipped checkpoint through the deployment path (export → onnxruntime → one simulated Go1),
# into the results that docs/deployment.md and the README quote: the sim-to-sim scenarios
# ($RESULTS/sim2sim/) and every leash trial ($RESULTS/leash_guidance/). A result that already
# names the checkpoint's current file as its source (by SHA-256) is kept, so a rerun goes on
# where an interrupted one stopped and a reshipped checkpoint gets all of them anew.
#   bash scripts/deployment_results.sh [checkpoints/ours]
set -euo pipefail
cd "$(dirname "$0")/.."
CKPT=${1:-checkpoints/ours}
BIN=${BIN:-.venv/bin}
RESULTS=${RESULTS:-docs/results}
TRIAL_SECONDS=${TRIAL_SECONDS:-20}   # each scenario and leash trial
EXPORT=out/deployment_results_export

# the results not yet made from the checkpoint's current file (or left incomplete)
FILES=(sim2sim/walk_1mps.json sim2sim/payload_5kg.json sim2sim/leash_turn180.json leash_guidance/summary.json)
if [ ! -e "$CKPT" ]; then
  echo "no checkpoint at $CKPT: give a shipped folder (checkpoints/ours) or a checkpoint file" >&2
  exit 2
fi
stale_files=$("$BIN/python" - "$CKPT" "$RESULTS" "${FILES[@]}" <<'PY'
import json, sys
from pathlib import Path
from forceloco.train import checkpoint
now = checkpoint.source(Path(sys.argv[1]))["sha256"]
for name in sys.argv[3:]:
    path = Path(sys.argv[2]) / name
    saved = json.loads(path.read_text()) if path.is_file() else {}
    if not isinstance(saved, dict):  # an older layout (a bare list of trials): made again
        saved = {}
    if not (saved.get("complete", True) and (saved.get("source") or {}).get("sha256") == now):
        print(name)
PY
)
if [ -z "$stale_files" ]; then
  echo "$RESULTS/sim2sim and $RESULTS/leash_guidance: made from $CKPT already"
  exit 0
fi
stale() { grep -qxF "$1" <<< "$stale_files"; }

scenario() {  # a result name, then its `deploy --sim` arguments
  local name=$1
  shift
  stale "sim2sim/$name.json" || return 0
  "$BIN/forceloco" deploy --onnx "$EXPORT" --sim "$@" --seconds "$TRIAL_SECONDS" \
    --json "$RESULTS/sim2sim/$name.json"
}

"$BIN/forceloco" export --checkpoint "$CKPT" --out "$EXPORT" > /dev/null
mkdir -p "$RESULTS/sim2sim"
scenario walk_1mps --command 1.0 0 0
scenario payload_5kg --command 0.5 0 0 --payload 5
scenario leash_turn180 --leash turn180
if stale leash_guidance/summary.json; then
  "$BIN/python" scripts/leash_report.py "$CKPT" "$RESULTS/leash_guidance" --seconds "$TRIAL_SECONDS"
fi
echo "wrote $RESULTS/sim2sim and $RESULTS/leash_guidance"
