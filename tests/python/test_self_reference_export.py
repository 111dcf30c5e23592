"""The self-referenced graph: exported from a self-referenced checkpoint, built from a plain bundle by graph surgery
(training/selfref_graph.py), its step graph (training/stream.py), and evaluation through it (training/evaluate.py)."""

from __future__ import annotations

import copy
import json
import shutil
from pathlib import Path

import numpy as np
import onnx
import onnxruntime as ort
import pytest
import torch

from training.export import export_model
from training.features import SLICES
from training.model import build_generator, load_generator
from training.selfref_graph import SelfReferenceError, normalise_s, parity_reference, self_reference_bundle
from training.stream import check_stream, export_stream

REPO = Path(__file__).resolve().parents[2]


def _checkpoint(path: Path, self_reference: bool, seed: int = 0) -> Path:
    from training.train import DEFAULT_CONFIG

    torch.manual_seed(seed)
    cfg = copy.deepcopy(DEFAULT_CONFIG)
    cfg["model"].update(width=16, input_skip=True, self_reference=self_reference, root_norm="hip")
    g = build_generator(cfg)
    for m in g.modules():
        if isinstance(m, torch.nn.BatchNorm1d):
            m.running_mean.uniform_(-0.5, 0.5)
            m.running_var.uniform_(0.5, 2.0)
    torch.nn.init.normal_(g.head.weight, std=0.2)
    mean, std = torch.randn(223), torch.rand(223) + 0.5
    mean[SLICES["s"]] = torch.randn(66) * 10  # cm-like s statistics
    std[SLICES["s"]] = torch.rand(66) * 5 + 2
    g.set_normalisation(mean, std)
    torch.save({"config": cfg, "generator": g.state_dict(), "step": 3, "code_version": None}, path)
    return path


def _export(tmp_path: Path, ckpt: Path, name: str) -> Path:
    src = tmp_path / "SOURCES.json"
    src.write_text(json.dumps({"files": []}))
    return export_model(ckpt, name, tmp_path / "models", sources=src, prepared=tmp_path / "none", quiet=True)


def _torch_sr(ckpt: Path):
    """The checkpoint's generator, self-referenced in torch (the reference the graphs must equal)."""
    gen, _, norm = load_generator(ckpt)
    gen.self_reference = True
    return gen.eval(), norm


def _compare_to_torch(bundle: Path, ckpt: Path) -> float:
    gen, norm = _torch_sr(ckpt)
    sl = SLICES["s"]
    sess = ort.InferenceSession(str(bundle / "model.onnx"), providers=["CPUExecutionProvider"])
    assert [i.name for i in sess.get_inputs()] == ["x", "s_ref"]
    rng = np.random.default_rng(1)
    worst = 0.0
    for n, t in ((2, 11), (1, 40)):
        x = rng.normal(size=(n, t + 80, 223)).astype(np.float32)
        s_ref = (rng.normal(size=(n, 66)) * 15).astype(np.float32)
        x_ref = x.copy()
        x_ref[..., sl] = normalise_s(s_ref, norm["mean"][sl].astype(np.float32), norm["std"][sl].astype(np.float32), 10.0)[:, None]
        with torch.no_grad():
            want = gen(torch.from_numpy(x), torch.from_numpy(x_ref)).numpy()
        y = sess.run(["y"], {"x": x, "s_ref": s_ref})[0]
        worst = max(worst, float(np.abs(y - want).max()))
    return worst


def test_export_of_a_self_referenced_checkpoint(tmp_path):
    ckpt = _checkpoint(tmp_path / "sr.pt", True)
    d = _export(tmp_path, ckpt, "sr")
    meta = json.loads((d / "model.json").read_text())
    assert meta["selfReference"] is True and meta["onnx"]["referenceInput"] == "s_ref"
    assert meta["onnx"]["referenceShape"] == ["N", 66]
    assert "- self-referenced" in (d / "MODEL_CARD.md").read_text()
    assert _compare_to_torch(d, ckpt) < 1e-5
    parity = json.loads((d / "parity.json").read_text())
    assert parity["referenceShape"] == [1, 66]
    x = np.zeros(parity["inputShape"], np.float32)
    from training.export import PARITY, parity_input

    x = parity_input(**PARITY, pad_left=40, pad_right=40)
    sess = ort.InferenceSession(str(d / "model.onnx"), providers=["CPUExecutionProvider"])
    y = sess.run(["y"], {"x": x, "s_ref": parity_reference(1)})[0]
    assert np.abs(y.reshape(-1) - np.asarray(parity["output"])).max() < 1e-5


def test_surgery_on_a_plain_bundle_equals_the_torch_self_reference(tmp_path):
    ckpt = _checkpoint(tmp_path / "plain.pt", False)
    d = _export(tmp_path, ckpt, "plain")
    export_stream(d, quiet=True)
    plain_onnx = (d / "model.onnx").read_bytes()
    out = tmp_path / "models" / "plain-sr"
    rep = self_reference_bundle(d, out, quiet=True)
    assert (d / "model.onnx").read_bytes() == plain_onnx  # --out leaves the original alone
    assert rep["maxAbsDiff"] < 1e-5 and rep["identityMaxAbsDiff"] < 1e-5
    meta = json.loads((out / "model.json").read_text())
    assert meta["selfReference"] and meta["stream"]["referenceInput"] == "s_ref"
    assert _compare_to_torch(out, ckpt) < 1e-5
    # the step graph: batch-2 states, s_ref input, frame by frame equal to the full self-referenced graph
    step = onnx.load(str(out / "model-stream.onnx"))
    assert [i.name for i in step.graph.input][:2] == ["x", "s_ref"]
    assert all(s["shape"][0] == 2 for s in meta["stream"]["states"])
    err, scale = check_stream((out / "model.onnx").read_bytes(), step.SerializeToString(), meta["stream"]["states"], 40, 40, T=50)
    assert err < 1e-5 * scale
    assert "## Self reference" in (out / "MODEL_CARD.md").read_text()
    with pytest.raises(SelfReferenceError, match="already"):
        self_reference_bundle(out)


def test_surgery_refuses_a_graph_without_the_input_skip(tmp_path):
    shutil.copytree(REPO / "tests" / "fixtures" / "tiny-model", tmp_path / "tiny")
    meta = json.loads((tmp_path / "tiny" / "model.json").read_text())
    inits = {i.name for i in onnx.load(str(tmp_path / "tiny" / meta["onnx"]["file"])).graph.initializer}
    if "q_std" in inits:
        pytest.skip("the tiny fixture has the input skip")
    with pytest.raises(SelfReferenceError, match="input skip"):
        self_reference_bundle(tmp_path / "tiny", tmp_path / "out")
    assert not (tmp_path / "out").exists()


def test_evaluation_through_the_self_referenced_graph(tmp_path, synthetic_data_dir):
    """Torch and onnxruntime agree, and the uniform-scale error of the network is the copy's: zero."""
    from training.evaluate import OnnxRunner, TorchRunner, run_evaluation

    ckpt = _checkpoint(tmp_path / "checkpoint.pt", True)
    d = _export(tmp_path, ckpt, "sr")
    kw = dict(window=50, seen_frames=60, proportion_targets=1, max_frames=70, progress=False)
    t, o = TorchRunner(ckpt), OnnxRunner(d)
    assert t.self_reference and o.self_reference
    rep_t = run_evaluation(t, Path(synthetic_data_dir), t.config, 30.0, **kw)
    rep_o = run_evaluation(o, Path(synthetic_data_dir), o.config, 30.0, **kw)
    for a, b in zip(rep_t["pairs"], rep_o["pairs"]):
        assert a["network"]["mseLong"] == pytest.approx(b["network"]["mseLong"], rel=1e-3, abs=1e-6)
    moved = [p["network"]["mseLong"] for p in rep_t["pairs"]]
    assert max(moved) > 1e-6  # other proportions: the correction is not zero
    for u in rep_t["uniform"] + rep_o["uniform"]:
        assert u["network"] < 1e-4, u
