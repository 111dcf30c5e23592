"""Issue 11: the root length scale (``model.root_norm``), the contact losses, the adversarial balancing options,
``data.include`` and glob splits."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from training import metrics as M
from training.contract import JOINTS, PARENTS
from training.data import MotionDataset, load_clips, split_clips
from training.features import build_features, decode_outputs
from training.geometry.fk import forward_kinematics, forward_kinematics_np
from training.geometry.height import FOOT_INDICES, height, height_np, hip_height, root_scale
from training.losses import contact_losses, height_loss
from training.synthetic import make_synthetic_clip, make_synthetic_skeleton
from training.train import Trainer, load_config


def _clip(seed=0, frames=90, offsets=None):
    rot, root, off = make_synthetic_clip(frames, seed, offsets=offsets)
    return torch.from_numpy(rot)[None], torch.from_numpy(root)[None], torch.from_numpy(off)[None]


def _long_legs(off: torch.Tensor) -> torch.Tensor:
    """The same skeleton with 1.4x longer legs: the hip-height ratio differs from the H ratio."""
    o = off.clone()
    for name in ("LeftLeg", "LeftFoot", "RightLeg", "RightFoot"):
        o[..., JOINTS.index(name), :] *= 1.4
    return o


# ---------------------------------------------------------------------------------------------- root norm


@pytest.mark.parametrize("root_norm", ["hip", "height"])
def test_root_channels_use_the_chosen_length(root_norm):
    rot, root, off = _clip()
    off_b = _long_legs(off)
    x = build_features(rot, root, off, off_b, root_norm=root_norm)
    L = hip_height(off) if root_norm == "hip" else height(off)
    origin = root[:, 0].clone()
    origin[:, 1] = 0
    assert torch.allclose(x[0, :, 154:157], (root[0] - origin) / L, atol=1e-5)
    # the numpy implementation of the evaluation agrees
    ref = M.input_features(rot[0].numpy(), root[0].numpy(), off[0].numpy(), off_b[0].numpy(), root_norm=root_norm)
    assert np.allclose(x[0].numpy(), ref, atol=1e-4)
    with pytest.raises(ValueError, match="root_norm"):
        root_scale(off, "legs")


def test_hip_norm_identity_output_is_the_copy_root():
    """A network that passes r through unchanged puts the root where the copy does (hip-height ratio) with
    ``root_norm = "hip"``, and at the H ratio with ``"height"`` (the issue-11 finding)."""
    rot, root, off = _clip()
    off_b = _long_legs(off)
    _, c_root = M.copy_retarget(rot[0].numpy(), root[0].numpy(), off[0].numpy(), off_b[0].numpy())
    for rn, close in (("hip", True), ("height", False)):
        x = build_features(rot, root, off, off_b, root_norm=rn)
        y = torch.cat((x[..., 66:154], x[..., 154:157]), -1)
        origin = root[:, 0].clone()
        origin[:, 1] = 0
        _, r = decode_outputs(y, off_b, origin, rn)
        err = float(np.abs(r[0].numpy() - c_root).max())
        assert (err < 1e-3) == close, (rn, err)


def test_height_loss_root_term_is_zero_for_the_copy_with_hip_norm():
    rot, root, off = _clip()
    off_b = _long_legs(off)
    pos_a, _ = forward_kinematics(PARENTS, off, rot, root)
    _, c_root = M.copy_retarget(rot[0].numpy(), root[0].numpy(), off[0].numpy(), off_b[0].numpy())
    pos_b, _ = forward_kinematics(PARENTS, off_b, rot, torch.from_numpy(c_root).float()[None])
    # joints only (lambda_g = 0) vs with the root term: the root term vanishes with "hip", not with "height"
    joints = float(height_loss(pos_a, off, pos_b, off_b, 0.0, 30.0, root_norm="hip"))
    hip = float(height_loss(pos_a, off, pos_b, off_b, 5.0, 30.0, root_norm="hip"))
    h = float(height_loss(pos_a, off, pos_b, off_b, 5.0, 30.0, root_norm="height"))
    assert hip == pytest.approx(joints, abs=1e-6)
    assert h > joints + 1e-4


# ------------------------------------------------------------------------------------------------ contacts


def _planted_clip(frames=60):
    """Source: the root moves but the left foot joint is pinned (its contacts are where the evaluation finds
    them); output on a uniformly scaled skeleton = the copy."""
    off = torch.from_numpy(make_synthetic_skeleton())[None]
    rot = torch.zeros(1, frames, 22, 4)
    rot[..., 0] = 1
    root = torch.zeros(1, frames, 3)
    root[..., 1] = float(hip_height(off))
    return rot, root, off


def test_contact_losses_zero_for_a_scaled_copy_and_measure_skate_and_depth():
    rot, root, off = _planted_clip()
    pos_a, _ = forward_kinematics(PARENTS, off, rot, root)
    contacts = torch.from_numpy(M.foot_contacts(pos_a[0].numpy(), 30.0, float(height(off))))[None]
    assert contacts.all()  # standing still on the floor: every foot joint is in contact
    floor = pos_a[0, :, FOOT_INDICES, 1].min(-1).values.quantile(0.05)[None]
    off_b = off * 1.3
    pos_b, _ = forward_kinematics(PARENTS, off_b, rot, root * 1.3)
    out = contact_losses(pos_a, off, pos_b, off_b, contacts, floor, 30.0)
    assert all(float(v) < 1e-6 for v in out.values()), out
    # sliding the output forward at 13 cm/s over the clip: contact_velocity is that speed in target heights/s
    slide = torch.zeros_like(pos_b)
    slide[..., 2] = torch.arange(pos_b.shape[1])[None, :, None] * (13.0 / 30.0)
    out = contact_losses(pos_a, off, pos_b + slide, off_b, contacts, floor, 30.0)
    assert float(out["contact_velocity"]) == pytest.approx(13.0 / float(height(off_b)), rel=1e-3)
    # sinking the output 5 cm: penetration and contact height are 5 cm in target heights
    sink = torch.zeros_like(pos_b)
    sink[..., 1] = -5.0
    out = contact_losses(pos_a, off, pos_b + sink, off_b, contacts, floor, 30.0)
    hb = float(height(off_b))
    above = pos_b[..., FOOT_INDICES, 1] - floor * 1.3  # cm above the target floor before sinking
    assert float(out["penetration"]) == pytest.approx(float(torch.relu(5.0 - above).mean()) / hb, rel=1e-3)
    assert float(out["penetration"]) > 0
    assert float(out["contact_height"]) == pytest.approx(5.0 / hb, rel=1e-3)
    # floating 5 cm: no penetration, same contact height error
    out = contact_losses(pos_a, off, pos_b - sink, off_b, contacts, floor, 30.0)
    assert float(out["penetration"]) == 0.0 and float(out["contact_height"]) == pytest.approx(5.0 / hb, rel=1e-3)


def test_clips_carry_the_evaluation_contacts(synthetic_data_dir):
    clips = load_clips(synthetic_data_dir)
    c = clips[0]
    pos = forward_kinematics_np(PARENTS, c.offsets, c.rotations, c.root)[0]
    assert np.array_equal(c.contacts, M.foot_contacts(pos, c.fps, height_np(c.offsets)))
    assert c.floor == pytest.approx(M.floor_height(pos))
    ds = MotionDataset(synthetic_data_dir, {}, 40, 40)
    b = ds.sample_batch(3, np.random.default_rng(0))
    assert b["contacts"].shape == (3, 161, 4) and b["contacts"].dtype == torch.bool and b["floor"].shape == (3,)


def test_include_and_glob_split(synthetic_data_dir):
    ds = MotionDataset(synthetic_data_dir, {"include": ["01_*.bvh"], "split": {"val_whole": ["*_03.bvh"]}}, 40, 40)
    assert sorted(c.source for c in ds.clips) == ["01_01.bvh", "01_03.bvh"]
    assert [s.clip.source for s in ds.splits["val"]] == ["01_03.bvh"]
    with pytest.raises(ValueError, match="matches none"):
        MotionDataset(synthetic_data_dir, {"include": ["nothing_*.bvh"]}, 40, 40)
    sp = split_clips(load_clips(synthetic_data_dir), {"unseen_skeleton": ["test[3]*"]})
    assert [s.clip.source for s in sp["unseen_skeleton"]] == ["test3.bvh"]


# ------------------------------------------------------------------------------------------- adversarial


@pytest.mark.parametrize(
    "extra",
    [
        {"adversarial": {"real_label": 0.9}},
        {"adversarial": {"disc_every": 2}},
        {"adversarial": {"r1_gamma": 1.0}},
        {"model": {"disc_spectral_norm": True}},
    ],
    ids=["label-smoothing", "disc-every-2", "r1", "spectral-norm"],
)
def test_balancing_options_train_and_log(synthetic_data_dir, tmp_path, extra):
    over = {
        "name": "t", "model": {"width": 32, "disc_width": 16, "root_norm": "hip", "input_skip": True},
        "loss": {"weights": {"contact_velocity": 1.0, "contact_height": 1.0, "penetration": 10.0}},
        "train": {"batch_size": 4, "norm_items": 8, "val_every": 0, "progress": False},
        "data": {"val_items": 4},
    }
    cfg = load_config(None, over)
    cfg = load_config(None, {**over, **{k: {**cfg.get(k, {}), **v} for k, v in extra.items()}})
    tr = Trainer(cfg, synthetic_data_dir, str(tmp_path), log_to_file=False)
    tr.compute_normalisation()
    d0 = [p.detach().clone() for p in tr.D.parameters()]
    recs = [tr.train_step(tr.data.sample_batch(4, tr.rng)) for _ in range(2)]
    for k in ("contact_velocity", "contact_height", "penetration", "adv_gen", "disc", "d_real", "d_fake"):
        assert all(np.isfinite(r[k]) for r in recs), k
    moved = any(not torch.equal(a, b.detach()) for a, b in zip(d0, tr.D.parameters()))
    assert moved
    if "r1_gamma" in extra.get("adversarial", {}):
        assert recs[0]["r1"] > 0
    if extra.get("model", {}).get("disc_spectral_norm"):
        assert not any(isinstance(m, torch.nn.BatchNorm1d) for m in tr.D.modules())
    v = tr.validate()
    assert v is not None and np.isfinite(v["total"]) and "contact_velocity" in v


def test_disc_every_skips_discriminator_updates(synthetic_data_dir, tmp_path):
    cfg = load_config(None, {
        "model": {"width": 32, "disc_width": 16}, "adversarial": {"disc_every": 2},
        "train": {"batch_size": 4, "norm_items": 8, "val_every": 0, "progress": False},
    })  # fmt: skip
    tr = Trainer(cfg, synthetic_data_dir, str(tmp_path), log_to_file=False)
    tr.compute_normalisation()
    tr.train_step(tr.data.sample_batch(4, tr.rng))  # step 0: update
    d1 = [p.detach().clone() for p in tr.D.parameters()]
    tr.train_step(tr.data.sample_batch(4, tr.rng))  # step 1: no update
    assert all(torch.equal(a, b.detach()) for a, b in zip(d1, tr.D.parameters()))


def test_subfolders_and_an_extension_glob(synthetic_data_dir, tmp_path):
    """data.subfolders loads <dir>/<name>/*.npz too (the AMC clips of prepare), and a glob with an extension
    ("*.amc") names source files only (its stem "*" must not match every clip)."""
    import shutil

    shutil.copytree(synthetic_data_dir, tmp_path / "d")
    with np.load(tmp_path / "d" / "01_01.npz") as z:
        arrays = {k: z[k] for k in z.files}
    (tmp_path / "d" / "asfamc").mkdir()
    np.savez(tmp_path / "d" / "asfamc" / "01_01.npz", **{**arrays, "source": np.array("01_01.amc")})
    plain = MotionDataset(str(tmp_path / "d"), {}, 40, 40)
    assert "01_01.amc" not in [c.source for c in plain.clips]  # not without data.subfolders
    ds = MotionDataset(str(tmp_path / "d"), {"subfolders": ["asfamc"], "include": ["*.amc", "test.bvh"]}, 40, 40)
    assert sorted((c.name, c.source) for c in ds.clips) == [("asfamc/01_01", "01_01.amc"), ("test", "test.bvh")]
    held = MotionDataset(str(tmp_path / "d"), {"subfolders": ["asfamc"], "include": ["*.amc", "test.bvh"],
                                               "split": {"val_whole": ["01_01.bvh"]}}, 40, 40)
    assert [s.clip.source for s in held.splits["val"]] == ["01_01.amc"]  # the same take, held out by its stem
    with pytest.raises(FileNotFoundError, match="nosuch"):
        MotionDataset(str(tmp_path / "d"), {"subfolders": ["nosuch"]}, 40, 40)
