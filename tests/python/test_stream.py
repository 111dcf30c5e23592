"""The streaming step graph (training/stream.py): frame-by-frame output equals the full graph's."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import onnx
import pytest
import torch

from training.export import export_onnx
from training.model import Generator
from training.stream import StreamExportError, build_stream_model, check_stream, export_stream

REPO = Path(__file__).resolve().parents[2]


def _full_graph(tmp_path: Path, causal: bool, input_skip: bool) -> tuple[bytes, int, int]:
    torch.manual_seed(3)
    gen = Generator(width=16, causal=causal, input_skip=input_skip).eval()
    with torch.no_grad():  # a non-trivial last layer even with the input skip (it starts at zero)
        for m in gen.modules():
            if isinstance(m, torch.nn.Conv1d):
                m.weight.normal_(0, 0.15)
            if isinstance(m, torch.nn.BatchNorm1d):
                m.bias.normal_(0, 0.1)
                m.running_mean.normal_(0, 0.1)
    path = tmp_path / "model.onnx"
    export_onnx(gen, path)
    return path.read_bytes(), int(gen.pad_left), int(gen.pad_right)


@pytest.mark.parametrize("causal,input_skip", [(False, True), (True, True), (False, False), (True, False)])
def test_step_graph_matches_full_graph(tmp_path, causal, input_skip):
    full, pl, pr = _full_graph(tmp_path, causal, input_skip)
    assert (pl, pr) == ((80, 0) if causal else (40, 40))
    model, states = build_stream_model(onnx.load_from_string(full), pl, pr)
    names = [s["input"] for s in states]
    assert names[:4] == ["s0", "s1", "s2", "s3"] and (("s4" in names) == (input_skip and not causal))
    assert [s["shape"][1] for s in states[:4]] == [2, 6, 18, 54]
    err, scale = check_stream(full, model.SerializeToString(), states, pl, pr, T=60)
    assert err < 1e-5 * scale


def test_wrong_pads_refused(tmp_path):
    full, _, _ = _full_graph(tmp_path, False, False)
    with pytest.raises(StreamExportError, match="receptive field"):
        build_stream_model(onnx.load_from_string(full), 40, 41)


def test_export_stream_writes_bundle_entry(tmp_path):
    src = REPO / "tests" / "fixtures" / "tiny-model"
    dest = tmp_path / "tiny"
    shutil.copytree(src, dest)
    entry = export_stream(dest, quiet=True)
    meta = json.loads((dest / "model.json").read_text())
    assert meta["stream"] == entry and (dest / "model-stream.onnx").is_file()
    assert entry["delay"] == 40 and entry["parityMaxAbsDiff"] < 1e-5
    # everything else in model.json unchanged
    old = json.loads((src / "model.json").read_text())
    meta.pop("stream")
    assert meta == old


def test_shipped_default_stream_graph_is_its_model():
    """public/models/default/model-stream.onnx was built from that bundle's model.onnx (same bytes)."""
    import hashlib

    d = REPO / "public" / "models" / "default"
    meta = json.loads((d / "model.json").read_text())
    s = meta["stream"]
    assert s["builtFrom"]["sha256"] == hashlib.sha256((d / "model.onnx").read_bytes()).hexdigest()
    assert s["sha256"] == hashlib.sha256((d / s["file"]).read_bytes()).hexdigest()
    full = (d / "model.onnx").read_bytes()
    err, scale = check_stream(full, (d / s["file"]).read_bytes(), s["states"], meta["padLeft"], meta["padRight"], T=30)
    assert np.isfinite(err) and err < 1e-5 * scale


@pytest.mark.parametrize("causal", [False, True])
def test_export_model_with_stream(tmp_path, causal):
    """``export --stream``: model-stream.onnx beside model.onnx, listed in model.json, built from that model.onnx."""
    import hashlib

    from training.export import export_model
    from tests.python.test_export import _sources, _tiny_checkpoint

    ckpt = _tiny_checkpoint(tmp_path / "c.pt", causal=causal, input_skip=True)
    d = export_model(ckpt, "s", tmp_path / "models", sources=_sources(tmp_path), prepared=tmp_path / "none", quiet=True,
                     stream=True)
    meta = json.loads((d / "model.json").read_text())
    s = meta["stream"]
    assert s["file"] == "model-stream.onnx" and s["delay"] == (0 if causal else 40)
    assert s["builtFrom"]["sha256"] == hashlib.sha256((d / "model.onnx").read_bytes()).hexdigest()
    assert s["builtFrom"]["sha256"] == meta["onnx"]["sha256"]
    assert [st["input"] for st in s["states"]] == (["s0", "s1", "s2", "s3"] if causal else ["s0", "s1", "s2", "s3", "s4"])
    assert s["parityMaxAbsDiff"] < 1e-5
