"""scripts/results.py: the RESULTS.md tables are written from the evaluation JSONs (no numbers typed in)."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("results_script", ROOT / "scripts" / "results.py")
results = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(results)


def _ev(skate: float, cycle: float, uniform: float, copy_skate: float = 10.6) -> dict:
    net = {"mseShort": 2.0, "mseLong": 9.0, "footSkateCmPerSecond": skate, "cycle": cycle, "smoothness": 1.05}
    cp = {"mseShort": 0.0, "mseLong": 0.0, "footSkateCmPerSecond": copy_skate, "cycle": 0.0, "smoothness": 1.1}
    scen = {name: {"pairs": 1, "network": net, "copy": cp, "sourceSkateCmPerSecond": 4.0} for name, _ in results.SCENARIOS}
    scen["all"] = {"pairs": 4, "network": net, "copy": cp, "sourceSkateCmPerSecond": 4.0}
    return {"summary": {"scenarios": scen}, "split": {},
            "sources": [{"name": "a", "motion": "seen"}, {"name": "b", "motion": "unseen"}],
            "uniform": [{"source": "a", "scale": 0.5, "copy": 0.0, "network": uniform},
                        {"source": "b", "scale": 1.5, "copy": 0.0, "network": uniform}]}


def test_budget_table_rows_come_from_the_jsons():
    lines = results.budget_section([("3000", _ev(12.4, 0.0111, 0.006, copy_skate=10.2), _ev(14.2, 0.0155, 0.013, copy_skate=9.9)),
                                    ("8000", _ev(11.0, 0.02, 0.01), _ev(40.6, 0.0886, 0.048))])
    text = "\n".join(lines)
    assert "foot skate 10.2 cm/s" in text  # the copy's value, from the first budget's default JSON
    assert "| 3000 | default | 2 | 9 | 12.4 | 0.0111 | 1.05 | 0.006 |" in text
    assert "| 8000 | A3 (no height loss) | 2 | 9 | 40.6 | 0.0886 | 1.05 | 0.048 |" in text
    assert sum(1 for line in lines if line.startswith("| 3000") or line.startswith("| 8000")) == 4


def test_main_writes_the_budget_section_and_rejects_a_bad_spec(tmp_path):
    d, a = tmp_path / "d.json", tmp_path / "a.json"
    d.write_text(json.dumps(_ev(12.4, 0.0111, 0.006)))
    a.write_text(json.dumps(_ev(14.2, 0.0155, 0.013)))
    model = tmp_path / "model"
    model.mkdir()
    (model / "model.json").write_text(json.dumps({"name": "m", "training": {"steps": 3000, "config": {"model": {"width": 256}}}}))
    out = tmp_path / "RESULTS.md"
    rc = results.main(["--default", str(model), "--default-json", str(d), "--ablation-json", str(a),
                       "--budget", f"3000={d},{a}", "--out", str(out), "--json-dir", str(tmp_path / "j")])
    assert rc == 0
    text = out.read_text()
    assert "## Default and A3 at each training budget" in text and "| 3000 | A3 (no height loss) |" in text
    with pytest.raises(SystemExit, match="STEPS=DEFAULT_JSON,A3_JSON"):
        results.main(["--default", str(model), "--default-json", str(d), "--budget", "3000", "--out", str(out)])


def test_main_writes_the_ablation_section_from_the_rule_markdown(tmp_path):
    d = tmp_path / "d.json"
    d.write_text(json.dumps(_ev(12.4, 0.0111, 0.006)))
    model = tmp_path / "model"
    model.mkdir()
    (model / "model.json").write_text(json.dumps({"name": "m", "training": {"steps": 2000, "config": {"model": {"width": 128}}}}))
    abl = tmp_path / "ablations.md"
    abl.write_text("| criterion | default-2000 | root_height-2000 |\n|---|---|---|\n| criteria met | 3 of 6 | 2 of 6 |\n")
    out = tmp_path / "RESULTS.md"
    rc = results.main(["--default", str(model), "--default-json", str(d), "--ablations", str(abl),
                       "--ablation-note", "Root in H: worse on 4 criteria.", "--out", str(out), "--json-dir", str(tmp_path / "j")])
    assert rc == 0
    text = out.read_text()
    i = text.index("## Ablations of the issue-11 switches")
    assert "| criteria met | 3 of 6 | 2 of 6 |" in text[i:] and "Root in H: worse on 4 criteria." in text[i:]
    rc = results.main(["--default", str(model), "--default-json", str(d), "--out", str(out), "--json-dir", str(tmp_path / "j")])
    assert rc == 0 and "## Ablations" not in out.read_text()
