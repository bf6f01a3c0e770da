#!/usr/bin/env bash
# For a machine with an NVIDIA GPU: env steps/s at N = 1024 and 4096 on both backends, one
# training iteration on each, and the projected wall time of the paper preset (4096 envs ×
# 2000 iterations); JSON into benchmarks/results/gpu/. Needs `pip install -e '.[gpu]'`.
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-.venv/bin}
OUT=benchmarks/results/gpu
DEVICE=${DEVICE:-cuda}
mkdir -p "$OUT"
"$BIN/python" -c "import torch, warp; assert torch.cuda.is_available(), 'no CUDA device for torch'; warp.init()"
for n in 1024 4096; do
  "$BIN/forceloco" bench env --envs "$n" --steps 200 --json "$OUT/env_mujoco_$n.json"
  "$BIN/forceloco" bench env --envs "$n" --steps 200 --backend warp --device "$DEVICE" --json "$OUT/env_warp_$n.json"
done
"$BIN/forceloco" bench train --envs 4096 --iterations 3 --json "$OUT/train_mujoco_4096.json"
"$BIN/forceloco" bench train --envs 4096 --iterations 3 --backend warp --device "$DEVICE" --json "$OUT/train_warp_4096.json"
"$BIN/python" - "$OUT" <<'PY'
import json, sys
from pathlib import Path
out = Path(sys.argv[1])
rows = {}
for name in ("mujoco", "warp"):
    it = json.loads((out / f"train_{name}_4096.json").read_text())
    seconds = it["collect_s"] + it["update_s"]
    rows[name] = {"iteration_s": seconds, "paper_preset_hours": 2000 * seconds / 3600}
    print(f"{name}: one 4096 × 24 iteration {seconds:.2f} s → paper preset (2000 iterations) {2000 * seconds / 3600:.2f} h")
(out / "projection.json").write_text(json.dumps(rows, indent=2) + "\n")
PY
