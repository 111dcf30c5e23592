"""Self reference (model.self_reference, issue 19 item 1): ``copy + D(x) - D(x_ref)`` is the copy, whatever the
weights, where the target has the source's proportions (itself, or itself scaled uniformly), and moves elsewhere."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from training import features as Fe
from training.contract import PARENTS
from training.geometry.fk import forward_kinematics
from training.geometry.height import root_scale
from training.model import Generator, PairedDropout, build_generator, load_generator
from training.synthetic import make_synthetic_clip, make_synthetic_skeleton
from training.train import Trainer, load_config

ROOT_NORM = "hip"


def _random_generator(seed: int = 5) -> Generator:
    """A self-referenced generator with random weights everywhere (head included), non-trivial BatchNorm
    statistics and a normalisation that is not the identity."""
    torch.manual_seed(seed)
    g = Generator(width=32, input_skip=True, self_reference=True)
    torch.nn.init.normal_(g.head.weight, std=0.3)
    torch.nn.init.normal_(g.head.bias, std=0.3)
    g.set_normalisation(torch.randn(223) * 0.3, torch.rand(223) * 2 + 0.5)
    g.train()
    with torch.no_grad():
        for _ in range(3):
            x = torch.randn(4, 100, 223) * 2 + 0.5
            g(x, x.flip(0))
    return g


def _features(offsets_src: np.ndarray, offsets_tgt: np.ndarray, frames: int = 90, seed: int = 2):
    """Un-normalised features of a synthetic clip on ``offsets_src`` for ``offsets_tgt`` and the reference
    features, edge-padded by 40 frames: ``(1, frames + 80, 223)`` each, plus (rotations, root, origin)."""
    rot, root, _ = make_synthetic_clip(frames, seed=seed, offsets=offsets_src)
    rot, root = torch.from_numpy(rot)[None], torch.from_numpy(root)[None]
    src, tgt = torch.from_numpy(offsets_src)[None], torch.from_numpy(offsets_tgt)[None]
    x = Fe.build_features(rot, root, src, tgt, root_norm=ROOT_NORM)
    x_ref = Fe.with_target(x, Fe.reference_offsets(src, tgt, ROOT_NORM))
    return Fe.edge_pad(x, 40, 40), Fe.edge_pad(x_ref, 40, 40), (rot, root, Fe.origin_of(root))


def _run(g: Generator, x: torch.Tensor, x_ref: torch.Tensor) -> torch.Tensor:
    clip = torch.as_tensor(Fe.clip_limits(), dtype=torch.float32)
    n = lambda v: Fe.normalise(v, g.in_mean, g.in_std, clip)  # noqa: E731
    return g(n(x), n(x_ref))


@pytest.mark.parametrize("scale", [1.0, 0.8, 1.25])
@pytest.mark.parametrize("mode", ["eval", "train"])
def test_same_proportions_give_the_copy_exactly(scale, mode):
    g = _random_generator()
    g.train(mode == "train")  # train: BatchNorm on the 2N batch and paired dropout masks
    src = make_synthetic_skeleton(1.1)
    x, x_ref, (rot, root, origin) = _features(src, src * np.float32(scale))
    clip = torch.as_tensor(Fe.clip_limits(), dtype=torch.float32)
    with torch.no_grad():
        y = _run(g, x, x_ref)
        copy = g.copy_output(Fe.normalise(x, g.in_mean, g.in_std, clip))
    assert y.shape == (1, 90, 91)
    assert float((y - copy).abs().max()) < 1e-5
    # and the copy is the source scaled: decoded world positions = scale x the source's about the origin
    tgt = torch.from_numpy(src * np.float32(scale))[None]
    q, r = Fe.decode_outputs(y, tgt, origin, ROOT_NORM)
    pos_t, _ = forward_kinematics(PARENTS, tgt, q, r)
    pos_s, _ = forward_kinematics(PARENTS, torch.from_numpy(src)[None], rot, root)
    o = origin[:, None, None, :]
    assert float(((pos_t - o) - scale * (pos_s - o)).abs().max()) < 1e-3  # cm, on a 170 cm body


def test_other_proportions_move_the_output():
    g = _random_generator().eval()
    src = make_synthetic_skeleton(1.0)
    tgt = src.copy()
    tgt[7:9] *= 1.3  # longer left shin and foot
    tgt[15:18] *= 0.8  # shorter left arm
    x, x_ref, _ = _features(src, tgt)
    clip = torch.as_tensor(Fe.clip_limits(), dtype=torch.float32)
    with torch.no_grad():
        y = _run(g, x, x_ref)
        copy = g.copy_output(Fe.normalise(x, g.in_mean, g.in_std, clip))
        unref = Generator(width=32, input_skip=True)
        unref.load_state_dict(g.state_dict())
        plain = unref.eval()(Fe.normalise(x, g.in_mean, g.in_std, clip))
    moved = float((y - copy).abs().mean())
    assert moved > 1e-2, moved
    assert not torch.allclose(y, plain, atol=1e-3)  # the reference pass is subtracted, not ignored


def test_reference_offsets_keep_proportions_and_take_the_targets_size():
    src = torch.from_numpy(make_synthetic_skeleton(1.0))[None]
    tgt = src.clone()
    tgt[:, 7:9] *= 1.4
    ref = Fe.reference_offsets(src, tgt, ROOT_NORM)
    assert torch.allclose(root_scale(ref, ROOT_NORM), root_scale(tgt, ROOT_NORM), rtol=1e-6)
    k = root_scale(tgt, ROOT_NORM) / root_scale(src, ROOT_NORM)
    assert torch.allclose(ref[:, 1:], src[:, 1:] * k, rtol=1e-6) and float(ref[:, 0].abs().max()) == 0.0
    assert torch.allclose(Fe.reference_offsets(src, src * 0.8, ROOT_NORM)[:, 1:], src[:, 1:] * 0.8, rtol=1e-6)


def test_paired_dropout_shares_the_mask_only_when_paired():
    d = PairedDropout(0.5).train()
    x = torch.ones(4, 8, 50)
    y = d(x)
    assert not torch.equal(y[:2], y[2:])
    d.paired = True
    y = d(x)
    assert torch.equal(y[:2], y[2:]) and float((y == 0).float().mean()) > 0.2


def test_the_calls_are_checked():
    g = Generator(width=16, input_skip=True, self_reference=True).eval()
    x = torch.randn(1, 85, 223)
    with pytest.raises(ValueError, match="x_ref"):
        g(x)
    with pytest.raises(ValueError, match="shape"):
        g(x, x[:, :-1])
    with pytest.raises(ValueError, match="self_reference"):
        Generator(width=16, input_skip=True)(x, x)
    with pytest.raises(ValueError, match="input_skip"):
        Generator(width=16, self_reference=True)
    assert build_generator({"model": {"width": 16, "input_skip": True, "self_reference": True}}).self_reference
    assert not build_generator({"model": {"width": 16}}).self_reference  # old configs unchanged


def test_checkpoints_load_with_and_without_the_flag(tmp_path):
    g = _random_generator().eval()
    cfg = {"model": {"width": 32, "input_skip": True, "self_reference": True}, "train": {}, "name": "t"}
    torch.save({"step": 3, "generator": g.state_dict(), "config": cfg}, tmp_path / "sr.pt")
    g2, _, _ = load_generator(tmp_path / "sr.pt")
    assert g2.self_reference
    x = torch.randn(1, 90, 223)
    xr = x.clone()
    xr[..., Fe.SLICES["s"]] += 0.5
    assert torch.allclose(g2(x, xr), g(x, xr), atol=1e-6)
    # the state dict has the keys of a model without self reference: an old checkpoint loads into either
    old = {"model": {"width": 32, "input_skip": True}, "train": {}, "name": "t"}
    torch.save({"step": 3, "generator": g.state_dict(), "config": old}, tmp_path / "old.pt")
    g3, _, _ = load_generator(tmp_path / "old.pt")
    assert not g3.self_reference and g3(x).shape == (1, 10, 91)


def _sr_config() -> dict:
    return load_config(
        None,
        {
            "name": "sr",
            "model": {"width": 32, "disc_width": 16, "input_skip": True, "self_reference": True, "root_norm": ROOT_NORM},
            "optim": {"lr": 1e-3},
            "train": {"batch_size": 4, "norm_items": 16, "checkpoint_every": 1000, "val_every": 0, "progress": False},
            "data": {"val_items": 4},
        },
    )


def test_trainer_passes_the_reference_in_both_passes(synthetic_data_dir, tmp_path):
    tr = Trainer(_sr_config(), synthetic_data_dir, str(tmp_path), log_to_file=False)
    tr.compute_normalisation()
    with torch.no_grad():
        torch.nn.init.normal_(tr.G.head.weight, std=0.3)  # a correction that is not zero
    tr.G.eval()
    b = tr.data.sample_batch(4, tr.rng)
    off = b["offsets_a"]
    x = Fe.build_features(b["rotations"], b["root"], off, off * 0.8, b["origin"], ROOT_NORM)
    clip = torch.as_tensor(Fe.clip_limits(), dtype=torch.float32)
    with torch.no_grad():
        y = tr._gen(tr.G, x, off, off * 0.8)  # A -> B onto A scaled uniformly: the copy
        copy = tr.G.copy_output(Fe.normalise(x, tr.G.in_mean, tr.G.in_std, clip))
        pl = tr.G.pad_left
        w = Fe.with_target(x[:, pl : pl + 5], off * 1.25)
        y_pad = tr._gen(tr.G, w, off, off * 1.25, pad=True)  # the cycle's path: edge-padded window
        copy_pad = tr.G.copy_output(Fe.normalise(Fe.edge_pad(w, 40, 40), tr.G.in_mean, tr.G.in_std, clip))
    assert float((y - copy).abs().max()) < 1e-5
    assert y_pad.shape == (4, 5, 91) and float((y_pad - copy_pad).abs().max()) < 1e-5
    rec = tr.train_step(tr.data.sample_batch(4, tr.rng))
    assert all(np.isfinite(v) for v in rec.values())
