#!/usr/bin/env bash
# Carry unfinished training runs across machines that do not keep logs/ (a fresh clone per
# session): `save` copies each run's newest checkpoint (gzipped, with its config.json,
# metrics.csv and sessions.csv) from $LOGS into $STATE, to be committed; `restore` puts them
# back into $LOGS where the run folder there is missing or older, so that
# `scripts/reproduce.sh` resumes it bit for bit. A run that is finished and shipped to
# $CKPTS/<variant>/ (by reproduce.sh) or to $RUNS/<run>/final/ (by seeds.sh), the shipped
# config.json being the run's, needs neither: `save` skips it and removes its folder from
# $STATE; a finished pilot beside another shipped checkpoint is kept.
# `save RUN...` saves only the named run folders of $LOGS (e.g. a pilot, not a benchmark's run).
#   bash scripts/campaign_state.sh save [RUN...] | restore
set -euo pipefail
cd "$(dirname "$0")/.."
LOGS=${LOGS:-logs}
STATE=${STATE:-runs/campaign}
CKPTS=${CKPTS:-checkpoints}
RUNS=${RUNS:-runs}
BIN=${BIN:-.venv/bin}

newest() {  # the highest-numbered model_<iter>.pt[.gz] in folder $1, or nothing
  [ -d "$1" ] || return 0
  find "$1" -maxdepth 1 -name 'model_*.pt*' | sed -E 's/.*model_([0-9]+)\.pt.*/\1 &/' |
    sort -n | tail -1 | cut -d' ' -f2
}

iteration() { basename "$1" | sed -E 's/model_([0-9]+)\.pt.*/\1/'; }

final_and_shipped() {  # "<final iteration> <folder it is shipped to, or nothing>" from run
  # folder $1's config.json: $CKPTS/<variant>/ or $RUNS/<run>/final/ holding its model.pt and
  # the same config
  "$BIN/python" - "$1" "$CKPTS" "$RUNS" <<'PY'
import json, sys
from pathlib import Path
run, ckpts, runs = (Path(a) for a in sys.argv[1:])
config = json.loads((run / "config.json").read_text())
shipped = [
    folder
    for folder in (ckpts / config["variant"], runs / run.name / "final")
    if (folder / "model.pt").is_file()
    and (folder / "config.json").is_file()
    and json.loads((folder / "config.json").read_text()) == config
]
print(config["iterations"], *shipped[:1])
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
      out="$STATE/$name"; read -r final shipped < <(final_and_shipped "$run")
      if [ "$(iteration "$ckpt")" -ge "$final" ] && [ -n "$shipped" ]; then
        echo "$name: finished and shipped to $shipped, not saved"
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
