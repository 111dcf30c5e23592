#!/usr/bin/env bash
# Held-out evaluation of one training checkpoint, the measurement the shipping rule (training/README.md) reads:
#   1. export the checkpoint to a scratch bundle (the model the page and the CLI would run);
#   2. link the clips its config never trains on (python -m training evalset);
#   3. npm run evaluate on them: tdcn and copy, every preset target, uniform scales and proportion changes,
#      first 600 frames of each clip.
# Usage: bash scripts/heldout-eval.sh CHECKPOINT REPORT.json [--config training/configs/cpu.json] [--data DIR]
#   REPORT.json is the npm run evaluate report; feed it to scripts/shipping_rule.py.
set -euo pipefail
cd "$(dirname "$0")/.."
[ $# -ge 2 ] || { echo "usage: bash scripts/heldout-eval.sh CHECKPOINT REPORT.json [--config C] [--data DIR]" >&2; exit 2; }
CKPT=$1; REPORT=$2; shift 2
CONFIG=training/configs/cpu.json
DATA=.cache/data
while [ $# -gt 0 ]; do
  case "$1" in
    --config) CONFIG=$2; shift 2 ;;
    --data) DATA=$2; shift 2 ;;
    *) echo "heldout-eval: unknown option '$1'" >&2; exit 2 ;;
  esac
done
[ -f "$CKPT" ] || { echo "heldout-eval: no checkpoint at $CKPT" >&2; exit 1; }
PY=.venv/bin/python
export OMP_WAIT_POLICY=PASSIVE
SCRATCH=$(mktemp -d "${TMPDIR:-/tmp}/heldout.XXXXXX")
trap 'rm -rf "$SCRATCH"' EXIT
echo "== export $CKPT -> $SCRATCH/models/candidate" >&2
"$PY" -m training export --checkpoint "$CKPT" --name candidate --out "$SCRATCH/models" --sources "$DATA/SOURCES.json" \
  > "$SCRATCH/export.log" 2>&1 \
  || { tail -5 "$SCRATCH/export.log" >&2; exit 1; }
echo "== held-out clips of $CONFIG" >&2
# The selection of docs/results/evalset-default.json (the reports shipped so far): one file per held-out pattern,
# without the evaluation-only Boxing_Toes.bvh and the dance-short clips.
"$PY" -m training evalset --config "$CONFIG" --data "$DATA" --out "$SCRATCH/evalset" --per-pattern 1 \
  --skip Boxing_Toes.bvh --skip 'dataset-1_dance-short_*' >&2
echo "== npm run evaluate -> $REPORT" >&2
mkdir -p "$(dirname "$REPORT")"
npm run -s evaluate -- --sources "$SCRATCH/evalset" --methods tdcn,copy --targets presets --max-frames 600 \
  --model "$SCRATCH/models/candidate" --out "$REPORT" > "$SCRATCH/table.md"
cat "$SCRATCH/table.md"
# A model the library refuses is left out of the report with a reason: that is a failed measurement here.
"$PY" -c 'import json, sys; r = json.load(open(sys.argv[1])); err = (r.get("model") or {}).get("error")
sys.exit(f"heldout-eval: the network was not evaluated: {err}" if err or "tdcn" not in r.get("methods", {}) else 0)' "$REPORT"
