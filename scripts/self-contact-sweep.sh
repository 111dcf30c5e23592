#!/usr/bin/env bash
# The short measurement behind cpu_v2.json's self-contact weights (training/README.md, "The self-contact
# losses"): for each "self_penetration,hand_contact" pair, cpu_v2.json with those weights trained STEPS steps
# from scratch (same seed, so the same batches) and validated once at the end; prints one line per pair with
# the validation terms and the mean step time.
# Usage: bash scripts/self-contact-sweep.sh [STEPS] [PAIR ...]   (default 100 steps; 0,0 10,10 100,10 10,100)
set -euo pipefail
cd "$(dirname "$0")/.."
STEPS=${1:-100}
shift || true
PAIRS=("$@")
[ ${#PAIRS[@]} -eq 0 ] && PAIRS=(0,0 10,10 100,10 10,100)
TMP=$(mktemp -d /tmp/self-contact-sweep.XXXXXX)
for pair in "${PAIRS[@]}"; do
  sp=${pair%,*}; hc=${pair#*,}
  cfg="$TMP/sp${sp}_hc${hc}.json"
  cat > "$cfg" <<JSON
{"extends": "$PWD/training/configs/cpu_v2.json", "name": "sweep_sp${sp}_hc${hc}",
 "loss": {"weights": {"self_penetration": $sp, "hand_contact": $hc}},
 "train": {"val_every": $STEPS, "checkpoint_every": 0, "progress": false}}
JSON
  OMP_WAIT_POLICY=PASSIVE .venv/bin/python -m training train --config "$cfg" --out "$TMP/run_${sp}_${hc}" \
    --steps "$STEPS" --force 2>/dev/null
  .venv/bin/python - "$TMP/run_${sp}_${hc}/log.jsonl" "$sp" "$hc" <<'PY'
import json, sys
rows = [json.loads(line) for line in open(sys.argv[1])]
train = [r for r in rows if r.get("split") == "train"]
val = [r for r in rows if r.get("split") == "val"][-1]
keys = ["self_penetration", "hand_contact", "contact_velocity", "penetration", "cycle", "height", "adversarial"]
sec = sorted(r["sec"] for r in train[5:])
print(f"sp={sys.argv[2]} hc={sys.argv[3]} val " + " ".join(f"{k}={val[k]:.5g}" for k in keys)
      + f" | median step {sec[len(sec) // 2]:.3f} s")
PY
done
