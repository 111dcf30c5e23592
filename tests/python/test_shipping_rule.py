"""scripts/shipping_rule.py: the six criteria of training/README.md on npm-run-evaluate reports."""

from __future__ import annotations

import json
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "scripts"))

import shipping_rule as S  # noqa: E402


def report(skate, copy_skate, short, long, uniform, cycle, below=None, below_copy=None, presets=None):
    t = {"foot_skate_cm_s": skate, "mse_h_short": short, "mse_h_long": long, "uniform_scale_err": uniform, "cycle_err": cycle}
    c = {"foot_skate_cm_s": copy_skate, "mse_h_short": 0, "mse_h_long": 0, "uniform_scale_err": 0, "cycle_err": 0}
    if below is not None:
        t["foot_below_floor_frac"], c["foot_below_floor_frac"] = below, below_copy
    per = {f"preset:{k}": {"tdcn": {"foot_skate_cm_s": a}, "copy": {"foot_skate_cm_s": b}} for k, (a, b) in (presets or {}).items()}
    return {"methods": {"tdcn": t, "copy": c}, "per_target": per, "sources": [{"file": "a"}, {"file": "b"}], "options": {"sources": "d"}}


def test_criteria_numbers_and_verdict(tmp_path):
    old = report(10.4, 9.3, 1.9, 15.5, 0.0051, 0.010, presets={"child": (12.0, 8.0)})
    new = report(9.0, 9.3, 1.0, 1.1, 0.004, 0.009, below=0.05, below_copy=0.04, presets={"child": (8.5, 8.0), "tall": (9.0, 9.5)})
    rows = {r["criterion"]: r for r in S.criteria(new, old)}
    assert all(r["ok"] for r in rows.values()), rows
    assert rows["worst preset foot skate / copy <= 1.10"]["value"] == 8.5 / 8.0
    rows_old = {r["criterion"]: r for r in S.criteria(old, old)}
    assert not rows_old["foot skate < copy (cm/s)"]["ok"] and rows_old["foot_below_floor_frac <= copy + 0.02"]["ok"] is None
    assert rows_old["MSE_h long / short <= 1.2"]["value"] == 15.5 / 1.9
    a, b = tmp_path / "old.json", tmp_path / "new.json"
    a.write_text(json.dumps(old))
    b.write_text(json.dumps(new))
    out = tmp_path / "rule.json"
    assert S.main(["--today", f"old={a}", "--candidate", f"new={b}", "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["verdict"]["ship"] == "new" and doc["results"]["new"]["met"] == 6 and doc["verdict"]["allCriteriaMet"]
    assert doc["results"]["new"]["clips"] == 2
    # a candidate that is worse keeps today's model
    worse = report(11.0, 9.3, 1.0, 5.0, 0.01, 0.02)
    b.write_text(json.dumps(worse))
    assert S.main(["--today", f"old={a}", "--candidate", f"new={b}", "--json", str(out)]) == 0
    assert json.loads(out.read_text())["verdict"]["ship"] == "old"
