"""training/export.py (ONNX parity and the bundle files) and training/evaluate.py on a tiny random generator."""

from __future__ import annotations

import copy
import hashlib
import json
from pathlib import Path

import numpy as np
import onnx
import onnxruntime as ort
import pytest
import torch

from training.export import ExportError, export_model, main_export
from training.model import build_generator
from training.losses import LOSS_TERMS


def _tiny_checkpoint(path: Path, width=16, causal=False, input_skip=False, step=7, seed=0) -> Path:
    from training.train import DEFAULT_CONFIG

    torch.manual_seed(seed)
    cfg = copy.deepcopy(DEFAULT_CONFIG)
    cfg["model"].update(width=width, causal=causal, input_skip=input_skip)
    g = build_generator(cfg)
    for m in g.modules():  # non-trivial BatchNorm statistics, so that folding is exercised
        if isinstance(m, torch.nn.BatchNorm1d):
            m.running_mean.uniform_(-0.5, 0.5)
            m.running_var.uniform_(0.5, 2.0)
            m.weight.data.uniform_(0.5, 1.5)
            m.bias.data.uniform_(-0.2, 0.2)
    if input_skip:
        torch.nn.init.normal_(g.head.weight, std=0.1)
    g.set_normalisation(torch.randn(223), torch.rand(223) + 0.5)
    torch.save({"config": cfg, "generator": g.state_dict(), "step": step, "code_version": None}, path)
    return path


def _sources(tmp: Path) -> Path:
    doc = {"files": [
        {"file": "test.bvh", "sha256": "53c9" + "0" * 60, "licence": "CC BY-NC-ND 4.0 (Ubisoft La Forge, LAFAN1)", "dataset": "LAFAN1", "use": "train"},
        {"file": "01_01.bvh", "sha256": "1d9e" + "0" * 60, "licence": "free for research and commercial use (CMU)", "dataset": "CMU", "use": "train"},
    ]}  # fmt: skip
    p = tmp / "SOURCES.json"
    p.write_text(json.dumps(doc))
    return p


def _parity(model_dir: Path, ckpt: Path, lengths=(1, 53), batch=(2, 1)):
    from training.model import load_generator

    gen, _, _ = load_generator(ckpt)
    sess = ort.InferenceSession(str(model_dir / "model.onnx"), providers=["CPUExecutionProvider"])
    meta = json.loads((model_dir / "model.json").read_text())
    pl, pr = meta["padLeft"], meta["padRight"]
    rng = np.random.default_rng(5)
    for n, t in zip(batch, lengths):
        x = rng.normal(size=(n, t + pl + pr, 223)).astype(np.float32)
        y = sess.run(["y"], {"x": x})[0]
        with torch.no_grad():
            ref = gen(torch.from_numpy(x)).numpy()
        assert y.shape == (n, t, 91) and y.dtype == np.float32
        assert np.abs(y - ref).max() <= 1e-5 * max(1.0, np.abs(ref).max())


def test_export_tiny_generator(tmp_path):
    ckpt = _tiny_checkpoint(tmp_path / "checkpoint.pt")
    (tmp_path / "log.jsonl").write_text(
        "\n".join(json.dumps({"step": s, "split": "train", "total": 1.0 / s, **{k: 0.5 / s for k in LOSS_TERMS}, "disc": 0.25, "sec": 0.5})
                  for s in range(1, 8)) + "\n"
    )
    metrics = tmp_path / "eval.json"
    metrics.write_text(json.dumps({"summary": {"scenarios": {"all": {"pairs": 1, "network": {"mseShort": 1.5}, "copy": {"mseShort": 0.0}}},
                                               "uniformScale": {"0.5": {"network": 0.1, "copy": 0.0}}}, "definitions": {}}))
    out = tmp_path / "models"
    rc = main_export(["--checkpoint", str(ckpt), "--name", "tiny", "--out", str(out), "--metrics", str(metrics),
                      "--sources", str(_sources(tmp_path)), "--prepared", str(tmp_path / "none")])
    assert rc == 0
    d = out / "tiny"
    assert {p.name for p in d.iterdir()} >= {"model.onnx", "model.json", "MODEL_CARD.md", "loss_curve.png"}
    _parity(d, ckpt)

    meta = json.loads((d / "model.json").read_text())
    for k in ("format", "formatVersion", "name", "joints", "parents", "fps", "receptiveField", "pad", "inputBlocks",
              "outputBlocks", "normalisation", "height", "onnx", "training", "metrics"):
        assert k in meta, k
    assert meta["format"] == "tdcn-retarget-model" and meta["formatVersion"] == 1 and meta["name"] == "tiny"
    assert len(meta["joints"]) == 22 and meta["parents"][0] == -1 and meta["fps"] == 30
    assert meta["receptiveField"] == 81 and meta["pad"] == 40 and meta["padLeft"] == meta["padRight"] == 40
    assert [b["name"] for b in meta["inputBlocks"]] == ["p", "q", "r", "s"]
    assert sum(b["size"] for b in meta["inputBlocks"]) == 223 and sum(b["size"] for b in meta["outputBlocks"]) == 91
    assert len(meta["normalisation"]["mean"]) == 223 and min(meta["normalisation"]["std"]) > 0
    assert meta["height"]["joints"][0] == "Spine"
    o = meta["onnx"]
    assert (o["file"], o["input"], o["output"], o["inputLayout"], o["outputLayout"]) == ("model.onnx", "x", "y", "NTC", "NTC")
    assert o["opset"] >= 17
    assert o["sha256"] == hashlib.sha256((d / "model.onnx").read_bytes()).hexdigest()  # loadBundle checks it
    t = meta["training"]
    assert t["steps"] == 7 and t["config"]["model"]["width"] == 16 and t["codeVersion"]
    assert [e["file"] for e in t["data"]] == ["test.bvh", "01_01.bvh"] and all(e["sha256"] and e["licence"] for e in t["data"])
    assert meta["metrics"]["scenarios"]["all"]["network"]["mseShort"] == 1.5

    card = (d / "MODEL_CARD.md").read_text()
    assert "non-commercial" in card.lower() and "CC BY-NC-ND 4.0" in card and "loss_curve.png" in card
    assert "steps: 7" in card and "3.5 s" in card and "python -m training prepare" in card and "1.5" in card

    # the graph: dynamic N and T, float32, explicit pads, no shape arithmetic
    m = onnx.load(str(d / "model.onnx"))
    assert max(op.version for op in m.opset_import if op.domain in ("", "ai.onnx")) >= 17
    (inp,), (outp,) = m.graph.input, m.graph.output
    assert inp.name == "x" and outp.name == "y"
    dims = [x.dim_param or x.dim_value for x in inp.type.tensor_type.shape.dim]
    assert isinstance(dims[0], str) and isinstance(dims[1], str) and dims[2] == 223
    assert inp.type.tensor_type.elem_type == onnx.TensorProto.FLOAT
    ops = {n.op_type for n in m.graph.node}
    assert "Conv" in ops and not ops & {"Shape", "Gather", "BatchNormalization", "Dropout", "Pad"}
    for n in m.graph.node:
        if n.op_type == "Conv":
            attrs = {a.name: a for a in n.attribute}
            assert "pads" in attrs and list(attrs["pads"].ints) == [0, 0]


@pytest.mark.parametrize("causal,input_skip", [(True, False), (False, True)])
def test_export_variants(tmp_path, causal, input_skip):
    ckpt = _tiny_checkpoint(tmp_path / "c.pt", causal=causal, input_skip=input_skip)
    d = export_model(ckpt, "v", tmp_path / "models", sources=_sources(tmp_path), prepared=tmp_path / "none", quiet=True)
    meta = json.loads((d / "model.json").read_text())
    assert (meta["padLeft"], meta["padRight"]) == ((80, 0) if causal else (40, 40))
    _parity(d, ckpt)
    assert "metrics" not in meta and not (d / "loss_curve.png").exists()


def test_evaluate_torch_and_onnx_agree(tmp_path, synthetic_data_dir):
    from training.evaluate import OnnxRunner, TorchRunner, markdown, run_evaluation
    from training.metrics import nan_to_none

    ckpt = _tiny_checkpoint(tmp_path / "checkpoint.pt")
    d = export_model(ckpt, "tiny", tmp_path / "models", sources=_sources(tmp_path), prepared=tmp_path / "none", quiet=True)
    kw = dict(window=50, seen_frames=60, proportion_targets=1, max_frames=70, progress=False)
    t = TorchRunner(ckpt)
    rep_t = run_evaluation(t, Path(synthetic_data_dir), t.config, 30.0, **kw)
    o = OnnxRunner(d)
    rep_o = run_evaluation(o, Path(synthetic_data_dir), o.config, 30.0, **kw)
    assert len(rep_t["pairs"]) == len(rep_o["pairs"]) > 5
    motions = {p["motion"] for p in rep_t["pairs"]}
    skels = {p["skeleton"] for p in rep_t["pairs"]}
    assert motions == {"seen", "unseen"} and skels == {"seen", "unseen"}
    for a, b in zip(rep_t["pairs"], rep_o["pairs"]):
        assert a["network"]["mseLong"] == pytest.approx(b["network"]["mseLong"], rel=1e-3, abs=1e-6)
        assert a["copy"]["mseLong"] == 0.0 and a["copy"]["cycle"] < 1e-12
    for a, b in zip(rep_t["uniform"], rep_o["uniform"]):
        assert a["copy"] < 1e-12 and a["network"] == pytest.approx(b["network"], rel=1e-3)
    s = rep_t["summary"]
    assert "all" in s["scenarios"] and set(s["uniformScale"]) == {"0.5", "0.8", "1.25", "1.5"}
    table = markdown(nan_to_none(rep_t))
    assert "| scenario |" in table and "uniform scale" in table
    json.dumps(nan_to_none(rep_t), allow_nan=False)


def test_windowed_inference_equals_whole_clip(tmp_path):
    from training.evaluate import TorchRunner

    t = TorchRunner(_tiny_checkpoint(tmp_path / "checkpoint.pt"))
    x = np.random.default_rng(0).normal(size=(130, 223))
    np.testing.assert_allclose(t.infer(x, window=17), t.infer(x, window=1000), atol=1e-5)


def test_export_writes_torch_parity_vectors(tmp_path):
    """parity.json holds the torch output on the formula input; the exported graph reproduces it."""
    import onnxruntime as ort

    from training.export import PARITY, parity_input

    ckpt = _tiny_checkpoint(tmp_path / "p.pt")
    d = export_model(ckpt, "p", tmp_path / "models", sources=_sources(tmp_path), prepared=tmp_path / "none", quiet=True)
    doc = json.loads((d / "parity.json").read_text())
    assert doc["input"] == PARITY and doc["outputShape"] == [1, PARITY["T"], 91]
    meta = json.loads((d / "model.json").read_text())
    x = parity_input(**PARITY, pad_left=meta["padLeft"], pad_right=meta["padRight"])
    assert list(x.shape) == doc["inputShape"]
    (y,) = ort.InferenceSession(str(d / "model.onnx"), providers=["CPUExecutionProvider"]).run(["y"], {"x": x})
    ref = np.asarray(doc["output"], dtype=np.float32).reshape(y.shape)
    assert np.abs(y - ref).max() <= 1e-5 * max(1.0, float(np.abs(ref).max()))


def test_card_summary_is_written_from_the_numbers():
    from training.model_card import summary_paragraph

    def ev(net_skate, copy_skate, net_smooth=1.0, cycle=0.01):
        sc = {"network": {"footSkateCmPerSecond": net_skate, "smoothness": net_smooth, "cycle": cycle},
              "copy": {"footSkateCmPerSecond": copy_skate, "smoothness": 1.1, "cycle": 0.0}}
        return {"scenarios": {"a": {**sc, "network": {**sc["network"], "footSkateCmPerSecond": net_skate - 1}},
                              "b": sc, "all": sc}}

    worse = " ".join(summary_paragraph(3000, 256, ev(12.4, 10.6), None))
    assert "is higher than the classical copy's (12.4 vs 10.6 cm/s; lower in 0 of 2 scenarios)" in worse
    assert "smoother" in worse and "ablation" not in worse
    better = " ".join(summary_paragraph(8000, 256, ev(9.0, 10.6, net_smooth=1.2), None))
    assert "is lower than the classical copy's (9 vs 10.6 cm/s; lower in 2 of 2 scenarios)" in better
    assert "less smooth" in better
    ab = {**ev(14.2, 10.6, cycle=0.0155), "source": "docs/results/evaluate-a3-3000.json", "steps": 3000}
    with_ab = " ".join(summary_paragraph(3000, 256, ev(12.4, 10.6, cycle=0.0111), ab))
    assert "docs/results/evaluate-a3-3000.json" in with_ab and "trained for the same 3000 steps" in with_ab
    assert "foot skate 12.4 vs 14.2 (lower)" in with_ab and "cycle error 0.0111 vs 0.0155 (lower)" in with_ab
    other = " ".join(summary_paragraph(8000, 256, ev(12.4, 10.6), {**ab, "steps": 3000}))
    assert "trained for 3000 steps" in other


def test_export_of_an_earlier_snapshot_counts_only_its_part_of_the_log(tmp_path):
    ckpt = _tiny_checkpoint(tmp_path / "checkpoint-7.pt", step=7)
    (tmp_path / "log.jsonl").write_text(  # the run trained on to step 12 after this snapshot
        "\n".join(json.dumps({"step": s, "split": "train", "total": 1.0 / s, **{k: 0.5 / s for k in LOSS_TERMS}, "disc": 0.25, "sec": 0.5})
                  for s in range(1, 13)) + "\n"
    )
    (tmp_path / "losses.png").write_bytes(b"not the snapshot's curve")
    d = export_model(ckpt, "snap", tmp_path / "models", sources=_sources(tmp_path), prepared=tmp_path / "none", quiet=True)
    card = (d / "MODEL_CARD.md").read_text()
    assert "steps: 7" in card and "3.5 s of step compute time" in card
    assert (d / "loss_curve.png").read_bytes()[:4] == b"\x89PNG"  # drawn from steps 1..7, not the run's plot
    # the bundle carries the log up to the snapshot: every loss per step, readable from the repository
    steps = [json.loads(x)["step"] for x in (d / "log.jsonl").read_text().splitlines()]
    assert steps == list(range(1, 8))


def test_card_rule_section_and_root_normalisation(tmp_path):
    ckpt = _tiny_checkpoint(tmp_path / "checkpoint.pt", input_skip=True)
    rule = {"results": {"new": {"clips": 3, "sources": "held-out", "met": 1, "criteria": [
        {"criterion": "foot skate < copy (cm/s)", "value": 8.0, "limit": 9.0, "ok": True, "margin": -1.0},
        {"criterion": "MSE_h long / short <= 1.2", "value": 1.5, "limit": 1.2, "ok": False, "margin": 0.3},
        {"criterion": "foot_below_floor_frac <= copy + 0.02", "value": None, "limit": None, "ok": None, "margin": None},
    ]}}, "verdict": {"ship": "new", "why": "more criteria met"}}  # fmt: skip
    rp = tmp_path / "rule.json"
    rp.write_text(json.dumps(rule))
    d = export_model(ckpt, "x", tmp_path / "models", sources=_sources(tmp_path), prepared=tmp_path / "none", quiet=True,
                     rule_path=rp, rule_model="new", notes=["Tried: a short run."])
    card = (d / "MODEL_CARD.md").read_text()
    assert "| MSE_h long / short <= 1.2 | 1.5 | 1.2 | **no** | 0.3 |" in card
    assert "| foot_below_floor_frac <= copy + 0.02 | - | - | not measured | - |" in card
    assert "1 of 6 criteria hold" in card and "Tried: a short run." in card
    assert json.loads((d / "model.json").read_text())["rootNormalisation"] == "height"
    with pytest.raises(ExportError, match="no model 'other'"):
        export_model(ckpt, "y", tmp_path / "models", sources=_sources(tmp_path), prepared=tmp_path / "none",
                     quiet=True, rule_path=rp, rule_model="other")


def test_training_data_refuses_a_file_without_sha256(tmp_path):
    """A training file with no hash in SOURCES.json and none to compute fails the export, naming the file
    (the library refuses a model.json whose training.data lacks one)."""
    from training.export import training_data

    prepared = tmp_path / "prepared"
    prepared.mkdir()
    (prepared / "index.json").write_text(json.dumps({"files": {"a": {"status": "ok", "source": "a.bvh"},
                                                               "b": {"status": "ok", "source": "b.bvh"}}}))
    sources = tmp_path / "SOURCES.json"
    sources.write_text(json.dumps({"files": [{"file": "a.bvh", "sha256": "ab" * 32, "licence": "MIT"}]}))
    with pytest.raises(ExportError, match="b.bvh has no sha256"):
        training_data({"data": {}}, prepared, sources, tmp_path / "nowhere")
    (tmp_path / "data").mkdir()
    (tmp_path / "data" / "b.bvh").write_text("HIERARCHY\n")
    rows = training_data({"data": {}}, prepared, sources, tmp_path / "data")
    assert [r["sha256"] for r in rows] == ["ab" * 32, hashlib.sha256(b"HIERARCHY\n").hexdigest()]


def test_training_data_counts_a_subfolder_clip_only_for_a_config_naming_it(tmp_path):
    """An AMC clip prepared into asfamc/ is a training file of a config with data.subfolders ["asfamc"] only."""
    from training.export import training_data

    prepared = tmp_path / "prepared"
    prepared.mkdir()
    (prepared / "index.json").write_text(json.dumps({"files": {
        "01_01": {"status": "ok", "source": "01_01.bvh", "file": "01_01.npz"},
        "asfamc/01_01": {"status": "ok", "source": "01_01.amc", "file": "asfamc/01_01.npz"}}}))
    sources = tmp_path / "SOURCES.json"
    sources.write_text(json.dumps({"files": [{"file": "01_01.bvh", "sha256": "ab" * 32, "licence": "CMU"},
                                             {"file": "01_01.amc", "sha256": "cd" * 32, "licence": "CMU"}]}))
    assert [r["file"] for r in training_data({"data": {}}, prepared, sources)] == ["01_01.bvh"]
    rows = training_data({"data": {"subfolders": ["asfamc"]}}, prepared, sources)
    assert [(r["file"], r["sha256"]) for r in rows] == [("01_01.bvh", "ab" * 32), ("01_01.amc", "cd" * 32)]
