"""scripts/results_json.py: the one-line-per-row layout of docs/results (tools/eval/results-json.ts in TypeScript)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "scripts"))

import results_json as R  # noqa: E402

# The value and lines of tests/evaluate.test.ts ("results-json"): both languages break the lines alike.
VALUE = {"format": "x", "methods": {"copy": {"mse": 0, "per_joint": {"Hips": 0.5}}, "empty": {}},
         "clips": [{"file": "a.bvh", "per_joint": [1, 2]}, {"file": "b.bvh", "ok": True}], "scales": [0.5, 1.5]}
TEXT = """{
 "format": "x",
 "methods": {
  "copy": {
   "mse": 0,
   "per_joint": {"Hips": 0.5}
  },
  "empty": {}
 },
 "clips": [
  {"file": "a.bvh", "per_joint": [1, 2]},
  {"file": "b.bvh", "ok": true}
 ],
 "scales": [0.5, 1.5]
}"""


def test_rows_and_scalar_containers_take_one_line_each():
    assert R.dumps(VALUE) == TEXT
    assert json.loads(R.dumps(VALUE)) == VALUE


def test_main_rewrites_a_file_without_changing_its_values(tmp_path):
    f = tmp_path / "r.json"
    f.write_text(json.dumps(VALUE, indent=1))
    assert R.main([str(f)]) == 0
    assert f.read_text() == TEXT + "\n"


def test_the_committed_results_are_in_the_layout():
    """The reports, evaluations and shipping-rule verdicts in docs/results: one line per row (the writers'
    layout; a file written otherwise, e.g. by `python -m training evaluate`, is fixed by scripts/results_json.py)."""
    files = [p for p in sorted((REPO / "docs" / "results").glob("*.json")) if p.name.startswith(("report", "evaluate-", "rule-"))]
    assert files
    for p in files:
        text = p.read_text()
        assert text.count("\n") == R.dumps(json.loads(text)).count("\n") + 1, f"{p.name}: run scripts/results_json.py on it"
