"""The training loop on synthetic data: learning, checkpoint/resume, signals, CLI, ablation configs, dataset."""

from __future__ import annotations

import json
import os
import signal
from pathlib import Path

import numpy as np
import pytest
import torch

from training.data import MotionDataset, load_clips, proportion_change, split_clips
from training.model import export_generator, load_generator
from training.train import Trainer, load_config, main_train

REPO = Path(__file__).resolve().parents[2]


def small_config(**model) -> dict:
    m = {"width": 32, "disc_width": 16}
    m.update(model)
    return load_config(
        None,
        {
            "name": "test",
            "model": m,
            "optim": {"lr": 1e-3},
            "train": {"batch_size": 4, "norm_items": 16, "checkpoint_every": 1000, "val_every": 0, "progress": False},
            "data": {"val_items": 4},
        },
    )


def _trainer(data_dir, out, cfg=None, **kw) -> Trainer:
    tr = Trainer(cfg or small_config(), data_dir, str(out), **kw)
    tr.compute_normalisation()
    return tr


# ------------------------------------------------------------------------------------------------ dataset


def test_split_and_batches(synthetic_data_dir):
    clips = load_clips(synthetic_data_dir)
    sp = split_clips(clips, load_config(None)["data"]["split"])
    by = {k: sorted((s.clip.source, s.start, s.end) for s in v) for k, v in sp.items()}
    assert by["unseen_skeleton"] == [("test3.bvh", 0, 240)]
    assert ("01_03.bvh", 0, 240) in by["val"] and ("test.bvh", 192, 240) in by["val"]
    assert ("test2.bvh", 192, 240) in by["val"]
    assert sorted(by["train"]) == [("01_01.bvh", 0, 240), ("test.bvh", 0, 192), ("test2.bvh", 0, 192)]
    ds = MotionDataset(synthetic_data_dir, {}, 40, 40)
    b = ds.sample_batch(6, np.random.default_rng(0))
    assert b["rotations"].shape == (6, 161, 22, 4) and b["root"].shape == (6, 161, 3)
    assert b["offsets_a"].shape == (6, 22, 3) and b["same"].dtype == torch.bool
    assert torch.allclose(b["rotations"].norm(dim=-1), torch.ones(6, 161, 22), atol=1e-5)
    assert torch.all(b["offsets_b"][:, 0] == 0)
    same = b["same"]
    assert torch.equal(b["offsets_a"][same], b["offsets_b"][same])
    val = MotionDataset(None, {}, 40, 40, split="val", clips=ds.clips)
    v1 = val.fixed_batches(5, 4, seed=9)
    v2 = val.fixed_batches(5, 4, seed=9)
    assert [x["rotations"].shape[0] for x in v1] == [4, 1]
    assert torch.equal(v1[0]["rotations"], v2[0]["rotations"])


def test_proportion_change_ranges():
    from training.synthetic import make_synthetic_skeleton

    off = make_synthetic_skeleton()
    rng = np.random.default_rng(1)
    for _ in range(20):
        o = proportion_change(off, rng, 0.8, 1.25)
        ratio = np.linalg.norm(o[1:], axis=1) / np.linalg.norm(off[1:], axis=1)
        assert np.all(ratio >= 0.8 - 1e-6) and np.all(ratio <= 1.25 + 1e-6)
        assert np.allclose(ratio[7 - 1], ratio[11 - 1])  # LeftLeg / RightLeg (joints 7, 11) share a factor
        o = proportion_change(off, rng, 0.6, 1.6, exclude=(0.8, 1.25))
        ratio = np.linalg.norm(o[1:], axis=1) / np.linalg.norm(off[1:], axis=1)
        assert np.all((ratio <= 0.8 + 1e-6) | (ratio >= 1.25 - 1e-6))


# ---------------------------------------------------------------------------------------------- training


def test_loss_falls_on_one_batch(synthetic_data_dir, tmp_path):
    tr = _trainer(synthetic_data_dir, tmp_path)
    batch = tr.data.sample_batch(4, tr.rng)
    losses = [tr.train_step(batch)["total"] for _ in range(30)]
    assert all(np.isfinite(losses))
    assert np.mean(losses[-3:]) < 0.7 * np.mean(losses[:3]), losses


def test_checkpoint_resume_restores_step_and_rng(synthetic_data_dir, tmp_path):
    straight = _trainer(synthetic_data_dir, tmp_path / "a", log_to_file=False)
    straight.run(4)
    first = _trainer(synthetic_data_dir, tmp_path / "b", log_to_file=False)
    first.run(2)
    path = first.save_checkpoint()
    resumed = Trainer(small_config(), synthetic_data_dir, str(tmp_path / "b"), log_to_file=False)
    resumed.load_checkpoint(path)
    assert resumed.step == 2
    assert resumed.rng.bit_generator.state == first.rng.bit_generator.state
    assert torch.equal(resumed.G.in_mean, first.G.in_mean)
    resumed.run(4)
    assert resumed.step == 4
    for (n, a), (_, b) in zip(straight.G.state_dict().items(), resumed.G.state_dict().items()):
        assert torch.allclose(a, b, atol=1e-6), n
    for (n, a), (_, b) in zip(straight.D.state_dict().items(), resumed.D.state_dict().items()):
        assert torch.allclose(a, b, atol=1e-6), n


def test_sigterm_saves_a_checkpoint(synthetic_data_dir, tmp_path):
    tr = _trainer(synthetic_data_dir, tmp_path)
    before = signal.getsignal(signal.SIGTERM)
    orig = tr.train_step

    def step_then_signal(batch):
        rec = orig(batch)
        if tr.step == 2:
            os.kill(os.getpid(), signal.SIGTERM)
        return rec

    tr.train_step = step_then_signal
    tr.run(50)
    assert tr.step == 2
    ck = torch.load(tmp_path / "checkpoint.pt", weights_only=False)
    assert ck["step"] == 2
    assert signal.getsignal(signal.SIGTERM) == before  # the handler is restored


@pytest.mark.parametrize(
    "model,bf16",
    [({"causal": True}, False), ({"disc_receptive_field": 81}, False), ({"input_skip": True}, True)],
    ids=["causal-A5", "disc81-A4", "skip-bf16"],
)
def test_variants_train(synthetic_data_dir, tmp_path, model, bf16):
    cfg = small_config(**model)
    cfg["train"]["bf16"] = bf16
    tr = _trainer(synthetic_data_dir, tmp_path, cfg, log_to_file=False)
    assert tr.D.receptive_field() == model.get("disc_receptive_field", 31)
    if model.get("causal"):
        assert (tr.G.pad_left, tr.G.pad_right) == (80, 0)
        assert tr.data.length == 80 + 81
    rec = tr.train_step(tr.data.sample_batch(4, tr.rng))
    assert all(np.isfinite(v) for v in rec.values())
    v = tr.validate()
    assert v is not None and np.isfinite(v["total"])


def test_cli_train_resume_and_load(synthetic_data_dir, tmp_path):
    cfg = small_config()
    cfg["train"].update({"checkpoint_every": 2, "val_every": 2})
    cfg_path = tmp_path / "cfg.json"
    cfg_path.write_text(json.dumps(cfg))
    out = tmp_path / "run"
    args = ["--config", str(cfg_path), "--data", synthetic_data_dir, "--out", str(out)]
    assert main_train(args + ["--steps", "3"]) == 0
    assert (out / "checkpoint.pt").exists() and (out / "losses.png").exists() and (out / "config.json").exists()
    assert main_train(args + ["--steps", "3"]) == 2  # refuses to overwrite without --resume / --force
    assert main_train(args + ["--steps", "5", "--resume"]) == 0
    lines = [json.loads(x) for x in (out / "log.jsonl").read_text().splitlines()]
    train_steps = [r["step"] for r in lines if r["split"] == "train"]
    assert train_steps == [1, 2, 3, 4, 5]
    assert {"cycle", "twist", "height", "adversarial", "quat_norm", "orientation", "disc", "total"} <= set(lines[0])
    assert any(r["split"] == "val" for r in lines)
    g, conf, norm = load_generator(out / "checkpoint.pt")
    assert conf["_checkpoint"]["step"] == 5 and conf["model"]["width"] == 32
    assert norm["mean"].shape == (223,) and np.all(norm["std"] > 0)
    x = torch.randn(1, 80 + 9, 223)
    y = g(x)
    assert y.shape == (1, 9, 91)
    assert torch.allclose(export_generator(g)(x), y, atol=1e-5)


def test_shipped_configs():
    names = {"paper.json", "cpu.json", "cpu_no_height.json"}
    cfgs = {n: load_config(str(REPO / "training" / "configs" / n)) for n in names}
    assert cfgs["paper.json"]["model"]["width"] == 1024 and cfgs["paper.json"]["train"]["batch_size"] == 128
    for c in cfgs.values():
        w = c["loss"]["weights"]
        assert c["optim"]["lr"] == 1e-4 and c["optim"]["betas"] == [0.5, 0.999]
        assert (w["cycle"], w["twist"], w["adversarial"], w["quat_norm"], w["orientation"]) == (1, 10, 1, 0.1, 1)
    assert cfgs["paper.json"]["loss"]["weights"]["height"] == 10 and cfgs["cpu.json"]["loss"]["weights"]["height"] == 10
    assert cfgs["cpu_no_height.json"]["loss"]["weights"]["height"] == 0
    a, b = dict(cfgs["cpu.json"]), dict(cfgs["cpu_no_height.json"])
    assert a["train"]["steps"] == b["train"]["steps"] and a["model"] == b["model"]
