#!/usr/bin/env bash
# Every benchmark, one after another (never in parallel: two cores), JSON into benchmarks/results/.
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-.venv/bin}
mkdir -p benchmarks/results
"$BIN/forceloco" bench env --envs 1024 --steps 200 --json benchmarks/results/env_step.json
