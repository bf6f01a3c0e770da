#!/usr/bin/env bash
# Every benchmark, one after another (never in parallel: two cores), JSON into benchmarks/results/.
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-.venv/bin}
mkdir -p benchmarks/results
"$BIN/forceloco" bench env --envs 1024 --steps 200 --json benchmarks/results/env_step.json
# the learner benchmark compares against rsl-rl-lib (the [rsl] extra, installed by make setup)
"$BIN/forceloco" bench learn --envs 4096 --steps 24 --json benchmarks/results/ppo_update.json
"$BIN/forceloco" bench train --envs 1024 --iterations 5 --json benchmarks/results/train_iteration.json
"$BIN/forceloco" bench precision --envs 256 --iterations 40 --json benchmarks/results/precision.json
"$BIN/forceloco" bench deploy --checkpoint checkpoints/ours --steps 5000 --json benchmarks/results/deploy_tick.json
