#!/usr/bin/env bash
# Carry unfinished training runs across machines that do not keep logs/ (a fresh clone per
# session): `save` copies each run's newest checkpoint (gzipped, with its config.json,
# metrics.csv and sessions.csv) from $LOGS into $STATE, to be committed; `restore` puts them
# back into $LOGS where the run folder there is missing or older, so that
# `scripts/reproduce.sh` resumes it bit for bit. A run that is finished and shipped to
# $CKPTS/<variant>/ (the shipped config.json is the run's) needs neither: `save` skips it and
# removes its folder from $STATE; a finished pilot beside another shipped checkpoint is kept.
# `save RUN...` saves only the named run folders of $LOGS (e.g. a pilot, not a benchmark's run).
#   bash scripts/campaign_state.sh save [RUN...] | restore
set -euo pipefail
cd "$(dirname "$0")/.."
LOGS=${LOGS:-logs}
STATE=${STATE:-runs/campaign}
CKPTS=${CKPTS:-checkpoints}
BIN=${BIN:-.venv/bin}

newest() {  # the highest-numbered model_<iter>.pt[.gz] in folder $1, or nothing
  [ -d "$1" ] || return 0
  find "$1" -maxdepth 1 -name 'model_*.pt*' | sed -E 's/.*model_([0-9]+)\.pt.*/\1 &/' |
    sort -n | tail -1 | cut -d' ' -f2
}

iteration() { basename "$1" | sed -E 's/model_([0-9]+)\.pt.*/\1/'; }

variant_and_final() {  # "<variant> <final iteration> <shipped: yes|no>" from run folder $1's
  # config.json; shipped: $CKPTS/<variant>/config.json holds the same config
  "$BIN/python" - "$1/config.json" "$CKPTS" <<'PY'
import json, sys
from pathlib import Path
config = json.loads(Path(sys.argv[1]).read_text())
shipped = Path(sys.argv[2]) / config["variant"] / "config.json"
same = shipped.is_file() and json.loads(shipped.read_text()) == config
print(config["variant"], config["iterations"], "yes" if same else "no")
PY
}

case "${1:-}" in
  save)
    shift
    runs=("$LOGS"/*/)
    if [ $# -gt 0 ]; then
      runs=()
      for name in "$@"; do
        [ -d "$LOGS/$name" ] || { echo "no run folder $LOGS/$name to save" >&2; exit 2; }
        runs+=("$LOGS/$name/")
      done
    fi
    for run in "${runs[@]}"; do
      run=${run%/}; name=$(basename "$run"); ckpt=$(newest "$run")
      [ -n "$ckpt" ] && [ -f "$run/config.json" ] || continue
      out="$STATE/$name"; read -r variant final shipped < <(variant_and_final "$run")
      if [ "$(iteration "$ckpt")" -ge "$final" ] && [ "$shipped" = yes ] && [ -f "$CKPTS/$variant/model.pt" ]; then
        echo "$name: finished and shipped to $CKPTS/$variant, not saved"
        [ ! -d "$out" ] || { rm -rf "$out"; echo "$name: removed $out"; }
        continue
      fi
      old=$(newest "$out")
      if [ -n "$old" ] && [ "$(iteration "$old")" -ge "$(iteration "$ckpt")" ]; then
        echo "$name: $out already holds iteration $(iteration "$old")"; continue
      fi
      mkdir -p "$out"
      rm -f "$out"/model_*.pt.gz
      gzip -c "$ckpt" > "$out/$(basename "$ckpt").gz"
      cp "$run/config.json" "$run/metrics.csv" "$out/"
      [ ! -f "$run/sessions.csv" ] || cp "$run/sessions.csv" "$out/"
      echo "$name: saved iteration $(iteration "$ckpt") to $out"
    done
    ;;
  restore)
    for out in "$STATE"/*/; do
      out=${out%/}; name=$(basename "$out"); saved=$(newest "$out")
      [ -n "$saved" ] || continue
      run="$LOGS/$name"; have=$(newest "$run")
      if [ -n "$have" ] && [ "$(iteration "$have")" -ge "$(iteration "$saved")" ]; then
        echo "$name: $run already at iteration $(iteration "$have")"; continue
      fi
      mkdir -p "$run"
      gunzip -c "$saved" > "$run/$(basename "$saved" .gz)"
      cp "$out/config.json" "$out/metrics.csv" "$run/"
      [ ! -f "$out/sessions.csv" ] || cp "$out/sessions.csv" "$run/"
      echo "$name: restored iteration $(iteration "$saved") to $run"
    done
    ;;
  *)
    echo "usage: bash scripts/campaign_state.sh save [RUN...] | restore" >&2
    exit 2
    ;;
esac
