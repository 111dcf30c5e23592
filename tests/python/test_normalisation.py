"""The input-normalisation rule (training/normalisation.py) and the bundle rewrite (training/renormalise.py)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import onnx
import onnxruntime as ort
import pytest
import torch
from onnx import TensorProto, helper, numpy_helper

from training.features import compute_normalisation, normalise
from training.normalisation import CLIP_LIMIT, INPUT_BLOCKS, STD_FLOOR_FRACTION, clip_limits, floor_std, raw_std
from training.renormalise import renormalise_bundle

REPO = Path(__file__).resolve().parents[2]
SHIPPED = REPO / "public" / "models" / "default"
SLICES = {"p": slice(0, 66), "q": slice(66, 154), "r": slice(154, 157), "s": slice(157, 223)}


def test_floor_is_per_block_and_idempotent():
    rng = np.random.default_rng(0)
    std = np.concatenate([rng.uniform(5, 20, 66), rng.uniform(0.05, 0.5, 88), rng.uniform(0.5, 1.5, 3), rng.uniform(2, 10, 66)])
    std[[3, 5, 160]] = [1e-5, 0.0, 2e-6]
    out = floor_std(std)
    for name, sl in SLICES.items():
        block = std[sl]
        typical = np.median(block[block >= 0.02 * block.max()])
        assert out[sl].min() >= STD_FLOOR_FRACTION * typical * (1 - 1e-12), name
    assert np.array_equal(floor_std(out), out)
    assert np.array_equal(out[std > 0.5], std[std > 0.5])  # varying channels untouched


def test_shipped_floor_touches_only_noise_and_constant_channels():
    meta = json.loads((SHIPPED / "model.json").read_text())
    std = np.asarray(meta["normalisation"]["std"], np.float64)
    assert meta["normalisation"]["stdFloor"]["fraction"] == STD_FLOOR_FRACTION
    assert meta["normalisation"]["clip"] == {"limit": CLIP_LIMIT, "blocks": ["p", "s"]}
    assert np.array_equal(floor_std(std), std)
    for name in ("p", "s"):
        # the floor of p and s (cm): well above float noise, well below every channel that varies in training
        assert 0.04 < std[SLICES[name]].min() < 0.2


def test_raw_std_reads_the_old_mark():
    assert raw_std([1.0, 2.0, 1e-6]).tolist() == [0.0, 2.0, 1e-6]


def test_compute_normalisation_floors():
    x = torch.randn(500, 223, dtype=torch.float64) * 10
    x[:, 3] = 1e-7 * torch.randn(500, dtype=torch.float64)  # noise-level channel
    x[:, 0] = 0.0  # constant channel
    mean, std = compute_normalisation(x)
    assert float(std[3]) == pytest.approx(float(std[0]))
    assert float(std[3]) > 0.05


def test_normalise_clamps_p_and_s_only():
    x = torch.full((2, 223), 1e3)
    y = normalise(x, torch.zeros(223), torch.ones(223), torch.as_tensor(clip_limits(), dtype=torch.float32))
    assert float(y[:, SLICES["p"]].max()) == CLIP_LIMIT and float(y[:, SLICES["s"]].max()) == CLIP_LIMIT
    assert float(y[:, SLICES["q"]].min()) == 1e3 and float(y[:, SLICES["r"]].min()) == 1e3


def _skip_graph(path: Path, q_std: np.ndarray, r_std: np.ndarray, pad: int = 40) -> None:
    """A graph holding the input skip's copy of the normalisation, as training/export.py writes it:
    y = concat(x_q * q_std + q_mean, x_r * r_std + r_mean) over the centre frames."""
    c = lambda name, v: numpy_helper.from_array(np.asarray(v), name)  # noqa: E731
    inits = [c("q_std", q_std.astype(np.float32)), c("q_mean", np.zeros(88, np.float32)),
             c("r_std", r_std.astype(np.float32)), c("r_mean", np.zeros(3, np.float32)),
             c("t0", np.array([pad], np.int64)), c("t1", np.array([-pad], np.int64)), c("ax1", np.array([1], np.int64)),
             c("q0", np.array([66], np.int64)), c("q1", np.array([154], np.int64)), c("r1", np.array([157], np.int64)),
             c("ax2", np.array([2], np.int64))]
    nodes = [helper.make_node("Slice", ["x", "t0", "t1", "ax1"], ["xc"]),
             helper.make_node("Slice", ["xc", "q0", "q1", "ax2"], ["xq"]),
             helper.make_node("Slice", ["xc", "q1", "r1", "ax2"], ["xr"]),
             helper.make_node("Mul", ["xq", "q_std"], ["mq"]), helper.make_node("Add", ["mq", "q_mean"], ["q"]),
             helper.make_node("Mul", ["xr", "r_std"], ["mr"]), helper.make_node("Add", ["mr", "r_mean"], ["r"]),
             helper.make_node("Concat", ["q", "r"], ["y"], axis=2)]
    g = helper.make_graph(nodes, "skip", [helper.make_tensor_value_info("x", TensorProto.FLOAT, ["N", "L", 223])],
                          [helper.make_tensor_value_info("y", TensorProto.FLOAT, ["N", "T", 91])], inits)
    onnx.save(helper.make_model(g, opset_imports=[helper.make_opsetid("", 17)]), str(path))


def test_renormalise_rewrites_model_json_and_the_graph_consistently(tmp_path):
    meta = json.loads((SHIPPED / "model.json").read_text())
    std = np.asarray(meta["normalisation"]["std"], np.float64)
    std[SLICES["p"].start + 3] = 1.1e-5  # an old-style bundle: noise-level and constant channels
    std[SLICES["s"].start] = 1.0
    std[SLICES["q"].start + 8] = 1e-6  # a q channel below the floor: the graph's copy must follow
    for k in ("stdFloor", "clip"):
        meta["normalisation"].pop(k, None)
    meta["normalisation"]["std"] = std.tolist()
    meta["onnx"]["sha256"] = "0" * 64
    (tmp_path / "model.json").write_text(json.dumps(meta))
    (tmp_path / "MODEL_CARD.md").write_text("# card\n\n## Model\n\nx\n\n## Training\n\ny\n")
    _skip_graph(tmp_path / "model.onnx", std[SLICES["q"]], std[SLICES["r"]])

    rep = renormalise_bundle(tmp_path)
    assert rep["graphChanged"] and SLICES["q"].start + 8 in rep["changed"]
    new = json.loads((tmp_path / "model.json").read_text())
    got = np.asarray(new["normalisation"]["std"])
    assert np.array_equal(got, floor_std(raw_std(std)))
    graph = {i.name: numpy_helper.to_array(i) for i in onnx.load(str(tmp_path / "model.onnx")).graph.initializer}
    assert np.array_equal(graph["q_std"], got[SLICES["q"]].astype(np.float32))
    assert np.array_equal(graph["r_std"], got[SLICES["r"]].astype(np.float32))
    import hashlib

    assert new["onnx"]["sha256"] == hashlib.sha256((tmp_path / "model.onnx").read_bytes()).hexdigest()
    parity = json.loads((tmp_path / "parity.json").read_text())
    assert parity["reference"] == "onnxruntime"
    from training.export import PARITY, parity_input

    x = parity_input(**PARITY, pad_left=new["padLeft"], pad_right=new["padRight"])
    y = ort.InferenceSession(str(tmp_path / "model.onnx"), providers=["CPUExecutionProvider"]).run(["y"], {"x": x})[0]
    assert np.allclose(np.asarray(parity["output"]), y.reshape(-1))
    card = (tmp_path / "MODEL_CARD.md").read_text()
    assert card.index("## Input normalisation") < card.index("## Training") and "without retraining" in card

    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    assert renormalise_bundle(tmp_path)["changed"] == []
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before


def test_shipped_bundle_is_renormalised_and_its_graph_agrees(tmp_path):
    dest = tmp_path / "default"
    shutil.copytree(SHIPPED, dest)
    before = {p.name: p.read_bytes() for p in dest.iterdir()}
    rep = renormalise_bundle(dest)
    assert rep == {"changed": [], "graphChanged": False}
    assert {p.name: p.read_bytes() for p in dest.iterdir()} == before
    meta = json.loads((SHIPPED / "model.json").read_text())
    std = np.asarray(meta["normalisation"]["std"], np.float32)
    graph = {i.name: numpy_helper.to_array(i) for i in onnx.load(str(SHIPPED / "model.onnx")).graph.initializer}
    assert np.array_equal(graph["q_std"], std[SLICES["q"]]) and np.array_equal(graph["r_std"], std[SLICES["r"]])
    assert [n for n, _ in INPUT_BLOCKS] == ["p", "q", "r", "s"]
