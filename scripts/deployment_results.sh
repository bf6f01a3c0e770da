#!/usr/bin/env bash
# A shipped checkpoint through the deployment path (export → onnxruntime → one simulated Go1),
# into the results that docs/deployment.md and the README quote: the sim-to-sim scenarios
# ($RESULTS/sim2sim/) and every leash trial ($RESULTS/leash_guidance/). Each step runs with
# --resume: a result (or leash trial) measured on the checkpoint's current file (by SHA-256)
# with the same settings is kept, so a rerun goes on where an interrupted one stopped, and a
# reshipped checkpoint or another TRIAL_SECONDS gets all of them anew.
#   bash scripts/deployment_results.sh [checkpoints/ours]
set -euo pipefail
cd "$(dirname "$0")/.."
CKPT=${1:-checkpoints/ours}
BIN=${BIN:-.venv/bin}
RESULTS=${RESULTS:-docs/results}
TRIAL_SECONDS=${TRIAL_SECONDS:-20}   # each scenario and leash trial
EXPORT=out/deployment_results_export

if [ ! -e "$CKPT" ]; then
  echo "no checkpoint at $CKPT: give a shipped folder (checkpoints/ours) or a checkpoint file" >&2
  exit 2
fi
scenario() {  # a result name, then its `deploy --sim` arguments
  local name=$1
  shift
  "$BIN/forceloco" deploy --onnx "$EXPORT" --sim "$@" --seconds "$TRIAL_SECONDS" \
    --json "$RESULTS/sim2sim/$name.json" --resume
}

"$BIN/forceloco" export --checkpoint "$CKPT" --out "$EXPORT" > /dev/null
mkdir -p "$RESULTS/sim2sim"
scenario walk_1mps --command 1.0 0 0
scenario payload_5kg --command 0.5 0 0 --payload 5
scenario leash_turn180 --leash turn180
"$BIN/python" scripts/leash_report.py "$CKPT" "$RESULTS/leash_guidance" --seconds "$TRIAL_SECONDS" --resume
echo "$RESULTS/sim2sim and $RESULTS/leash_guidance: made from $CKPT"
