#!/usr/bin/env bash
# Held-out evaluation of one training checkpoint in both graphs, plain and self-referenced (the same weights):
#   export the checkpoint to OUTDIR/plain, `python -m training self-reference` it into OUTDIR/selfref, link the
#   clips its config never trains on, and run npm run evaluate on each (the command of scripts/heldout-eval.sh).
# Usage: bash scripts/heldout-eval-bundle.sh CHECKPOINT OUTDIR [--config C] [--data DIR]
#   writes OUTDIR/{plain,selfref}/ (bundles) and OUTDIR/report-{plain,selfref}.json; feed those to
#   scripts/shipping_rule.py.
set -euo pipefail
cd "$(dirname "$0")/.."
[ $# -ge 2 ] || { echo "usage: bash scripts/heldout-eval-bundle.sh CHECKPOINT OUTDIR [--config C] [--data DIR]" >&2; exit 2; }
CKPT=$1; OUT=$2; shift 2
CONFIG=training/configs/cpu.json
DATA=.cache/data
while [ $# -gt 0 ]; do
  case "$1" in
    --config) CONFIG=$2; shift 2 ;;
    --data) DATA=$2; shift 2 ;;
    *) echo "heldout-eval-bundle: unknown option '$1'" >&2; exit 2 ;;
  esac
done
[ -f "$CKPT" ] || { echo "heldout-eval-bundle: no checkpoint at $CKPT" >&2; exit 1; }
PY=.venv/bin/python
export OMP_WAIT_POLICY=PASSIVE
mkdir -p "$OUT"
rm -rf "$OUT/plain" "$OUT/selfref" "$OUT/evalset"
"$PY" -m training export --checkpoint "$CKPT" --name plain --out "$OUT" --sources "$DATA/SOURCES.json" > "$OUT/export.log" 2>&1 \
  || { tail -5 "$OUT/export.log" >&2; exit 1; }
if grep -q '"selfReference": true' "$OUT/plain/model.json"; then
  echo "heldout-eval-bundle: the checkpoint was trained with self reference: only its own graph is evaluated" >&2
  mv "$OUT/plain" "$OUT/selfref"
else
  "$PY" -m training self-reference --bundle "$OUT/plain" --out "$OUT/selfref" > "$OUT/selfref.log" 2>&1 \
    || { tail -5 "$OUT/selfref.log" >&2; exit 1; }
fi
"$PY" -m training evalset --config "$CONFIG" --data "$DATA" --out "$OUT/evalset" --per-pattern 1 \
  --skip Boxing_Toes.bvh --skip 'dataset-1_dance-short_*' >&2
for g in plain selfref; do
  [ -d "$OUT/$g" ] || continue
  npm run -s evaluate -- --sources "$OUT/evalset" --methods tdcn,copy --targets presets --max-frames 600 \
    --model "$OUT/$g" --out "$OUT/report-$g.json" > "$OUT/table-$g.md"
  echo "== $g: $OUT/report-$g.json" >&2
done
