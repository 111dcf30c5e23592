#!/usr/bin/env bash
# Regenerate every published figure from the two trained runs, in dependency order:
#   1. python -m training evaluate on the default run and the A3 ablation at every budget (checkpoint-S.pt
#      snapshots, S in --budgets), side by side, into docs/results/evaluate-{default,a3}-S.json (laid out one line
#      per row by scripts/results_json.py);
#   2. export the default run's checkpoint-<ship>.pt to public/models/default with its evaluation and the
#      same-budget A3 one (the model card's numbers);
#   3. npm run evaluate on every clip in .cache/data (tdcn, copy, foot-locked, three.js) with plots;
#   4. scripts/results.py -> docs/RESULTS.md (main tables at the shipped budget, one row pair per budget);
#   5. npm run bench -> docs/PERFORMANCE.md (skip with --no-bench; run it on a quiet machine).
# Usage: bash scripts/refresh-results.sh --budgets "3000 8000" --ship 3000 [--no-bench]
#        [--default-run DIR] [--ablation-run DIR]
set -euo pipefail
cd "$(dirname "$0")/.."

DEFAULT_RUN=training/runs/cpu
ABLATION_RUN=training/runs/cpu_no_height
BUDGETS=""
SHIP=""
BENCH=1
while [ $# -gt 0 ]; do
  case "$1" in
    --default-run) DEFAULT_RUN=$2; shift 2 ;;
    --ablation-run) ABLATION_RUN=$2; shift 2 ;;
    --budgets) BUDGETS=$2; shift 2 ;;
    --ship) SHIP=$2; shift 2 ;;
    --no-bench) BENCH=0; shift ;;
    *) echo "refresh-results: unknown option '$1'" >&2; exit 2 ;;
  esac
done
[ -n "$BUDGETS" ] && [ -n "$SHIP" ] || { echo "usage: bash scripts/refresh-results.sh --budgets \"3000 8000\" --ship 3000 [--no-bench]" >&2; exit 2; }
case " $BUDGETS " in *" $SHIP "*) ;; *) echo "refresh-results: --ship $SHIP is not one of --budgets '$BUDGETS'" >&2; exit 2 ;; esac
PY=.venv/bin/python
for s in $BUDGETS; do
  for run in "$DEFAULT_RUN" "$ABLATION_RUN"; do
    [ -f "$run/checkpoint-$s.pt" ] || { echo "refresh-results: no $run/checkpoint-$s.pt (copy the run's checkpoint.pt there at step $s)" >&2; exit 1; }
  done
done
export OMP_WAIT_POLICY=PASSIVE
mkdir -p docs/results

BUDGET_ARGS=()
for s in $BUDGETS; do
  echo "== 1. paper-protocol evaluation at $s steps (default and A3, one core each)"
  "$PY" -m training evaluate --checkpoint "$DEFAULT_RUN/checkpoint-$s.pt" --out "docs/results/evaluate-default-$s.json" > /dev/null &
  p1=$!
  "$PY" -m training evaluate --checkpoint "$ABLATION_RUN/checkpoint-$s.pt" --out "docs/results/evaluate-a3-$s.json" > /dev/null &
  p2=$!
  wait $p1
  wait $p2
  "$PY" scripts/results_json.py "docs/results/evaluate-default-$s.json" "docs/results/evaluate-a3-$s.json"  # one line per row
  BUDGET_ARGS+=(--budget "$s=docs/results/evaluate-default-$s.json,docs/results/evaluate-a3-$s.json")
done

echo "== 2. export the default model ($SHIP steps) with its measured metrics"
"$PY" -m training export --checkpoint "$DEFAULT_RUN/checkpoint-$SHIP.pt" --name default \
  --metrics "docs/results/evaluate-default-$SHIP.json" --ablation-metrics "docs/results/evaluate-a3-$SHIP.json"

echo "== 3. any-folder evaluation with the three.js peer, and plots"
npm run -s evaluate -- --sources .cache/data --out docs/results/report.json --plots docs > /dev/null

echo "== 4. docs/RESULTS.md"
"$PY" scripts/results.py --default public/models/default --ablation "$ABLATION_RUN/checkpoint-$SHIP.pt" \
  --default-json "docs/results/evaluate-default-$SHIP.json" --ablation-json "docs/results/evaluate-a3-$SHIP.json" \
  --report docs/results/report.json "${BUDGET_ARGS[@]}"

if [ "$BENCH" = 1 ]; then
  echo "== 5. docs/PERFORMANCE.md"
  npm run -s bench -- --out docs/PERFORMANCE.md --json docs/results/bench.json
fi
echo "refresh-results: done; check git diff docs public/models/default"
