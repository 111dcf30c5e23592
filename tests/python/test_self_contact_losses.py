"""The self-contact losses of training/losses.py on cases with known answers, checked against the metrics of
training/metrics.py (the same capsules, pairs and threshold)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from training import losses as L
from training import metrics as M
from training.contract import CAPSULES, JOINTS, PARENTS
from training.geometry.fk import forward_kinematics
from training.geometry.height import height, hip_height
from training.geometry.quaternion import qfrom_axis_angle
from training.synthetic import make_synthetic_skeleton

CAP = {c["name"]: i for i, c in enumerate(CAPSULES)}


def _pose(angles: dict[str, tuple[tuple[float, float, float], float]], scale=1.0, dtype=torch.float64):
    """FK of the synthetic skeleton (x scale) with the named joints rotated (axis, degrees): ((1, 1, J, 3), offsets
    (1, J, 3))."""
    off = torch.from_numpy(make_synthetic_skeleton(scale)).to(dtype)[None]
    rot = torch.zeros(1, 1, len(JOINTS), 4, dtype=dtype)
    rot[..., 0] = 1
    for n, (axis, deg) in angles.items():
        rot[0, 0, JOINTS.index(n)] = qfrom_axis_angle(torch.tensor(axis, dtype=dtype), torch.tensor(math.radians(deg), dtype=dtype))
    root = torch.tensor([[[0.0, float(hip_height(off)), 0.0]]], dtype=dtype)
    return forward_kinematics(PARENTS, off, rot, root)[0], off


def test_segment_distance_matches_the_metric():
    rng = np.random.default_rng(0)
    pts = rng.normal(0, 10, (200, 4, 3))
    pts[:20, 1] = pts[:20, 0]  # points
    pts[20:40, 3] = pts[20:40, 2] + (pts[20:40, 1] - pts[20:40, 0])  # parallel
    want = M.segment_distance(pts[:, 0], pts[:, 1], pts[:, 2], pts[:, 3])
    got = L.segment_distance(*(torch.from_numpy(pts[:, i]) for i in range(4))).numpy()
    np.testing.assert_allclose(got, want, atol=1e-5)


def test_two_crossing_capsules_overlap_by_the_right_depth():
    H = 100.0
    starts = torch.zeros(1, 1, len(CAPSULES), 3, dtype=torch.float64)
    starts[..., :, 0] = torch.arange(len(CAPSULES), dtype=torch.float64) * 1000  # every capsule far from the others
    ends = starts.clone()
    ends[..., 1] += 1
    c, f = CAP["chest"], CAP["leftForearm"]
    starts[0, 0, c], ends[0, 0, c] = torch.tensor([0.0, 0, 0]), torch.tensor([0.0, 10, 0])
    starts[0, 0, f], ends[0, 0, f] = torch.tensor([-5.0, 5, 3]), torch.tensor([5.0, 5, 3])
    gap = L.capsule_overlap(starts, ends, torch.tensor([H], dtype=torch.float64), [(c, f), (c, CAP["rightForearm"])])
    r = CAPSULES[c]["radius"] + CAPSULES[f]["radius"]  # 0.095 H: 9.5 cm
    assert float(gap[0, 0, 0]) == pytest.approx(3.0 / H - r, abs=1e-7)  # -0.065: 6.5 cm deep
    assert float(gap[0, 0, 1]) > 1.0  # far apart: a positive gap, no overlap


def _numpy_penetration_sum(pos, H):
    """Sum over PENETRATION_PAIRS of max(0, r1 + r2 - d) / H per frame with the metric's own functions."""
    p = pos.detach().numpy()[0]
    r = M.capsule_radii(H)
    need = np.array([r[i] + r[k] for i, k in M.PENETRATION_PAIRS])
    d = M._pair_distances(M.capsule_segments(p, H), M.PENETRATION_PAIRS)
    return (np.maximum(0.0, need - d) / H).sum(axis=1).mean(), M.penetration_metrics(p, H)["maxCm"]


# the left forearm folded across the chest: the elbow bent 150 degrees about +y (the hand comes forward, across)
INTO_CHEST = {"LeftArm": ((0.0, 1.0, 0.0), -60.0), "LeftForeArm": ((0.0, 1.0, 0.0), -150.0)}


def test_penetration_hinge_known_answer_and_zero_when_apart():
    tpose, off = _pose({})
    H = float(height(off))
    assert _numpy_penetration_sum(tpose, H)[1] == 0.0  # the T-pose overlaps nowhere
    bent, _ = _pose(INTO_CHEST)
    want, max_cm = _numpy_penetration_sum(bent, H)
    assert max_cm > 1.0  # the metric sees the forearm in the chest
    out = L.self_contact_losses(tpose, off, bent, off)
    assert float(out["self_penetration"]) == pytest.approx(want, rel=1e-6)
    assert float(L.self_contact_losses(tpose, off, tpose, off)["self_penetration"]) == 0.0
    # the source's own overlap is not penalised: B = A costs nothing
    assert float(L.self_contact_losses(bent, off, bent, off)["self_penetration"]) == 0.0


def _arms(deg, scale=1.0):
    return _pose({"LeftArm": ((0.0, 1.0, 0.0), -deg), "RightArm": ((0.0, 1.0, 0.0), deg)}, scale)


def _clap_degrees():
    """The arm yaw (degrees, both arms forward and in) at which the hand surfaces of the synthetic skeleton are
    closest: hands meeting in front of the chest (a grid search)."""
    def gap(deg):
        pos, off = _arms(deg)
        return abs(float(L.capsule_overlap(*L.capsule_segments(pos, height(off)), height(off), [M.HAND_CONTACT_PAIRS[0]])))
    return min(np.arange(95.0, 125.0, 0.25), key=gap)


def test_a_kept_hand_contact_costs_nothing_and_a_lost_one_costs_the_metric():
    deg = _clap_degrees()
    src, off = _arms(deg)
    H, hip = float(height(off)), float(hip_height(off))
    rep = M.hand_contact_metrics(src.numpy()[0], H, hip, src.numpy()[0], H, hip)
    assert rep["contactPairs"] >= 1
    big, off_big = _arms(deg, 1.3)  # the same pose on the skeleton x 1.3: every gap x 1.3, the hip height too
    assert float(L.self_contact_losses(src, off, big, off_big)["hand_contact"]) == pytest.approx(0.0, abs=1e-6)
    apart, _ = _arms(deg - 15.0)  # arms opened 15 degrees: the hands part
    got = float(L.self_contact_losses(src, off, apart, off)["hand_contact"])
    want = M.hand_contact_metrics(apart.numpy()[0], H, hip, src.numpy()[0], H, hip)["error"]
    assert want > 0.05 and got == pytest.approx(want, abs=1e-5)  # the smooth |x|: 1e-6 below
    # no source contact (the T-pose): 0
    tpose, _ = _pose({})
    assert float(L.self_contact_losses(tpose, off, apart, off)["hand_contact"]) == 0.0


@pytest.mark.parametrize("pose", [{}, INTO_CHEST])
def test_gradients_are_finite(pose):
    src, off = _arms(_clap_degrees())
    pos, off_b = _pose(pose, dtype=torch.float32)
    pos = pos.clone().requires_grad_(True)  # the T-pose has collinear and parallel capsules
    out = L.self_contact_losses(src.float(), off.float(), pos, off_b)
    (out["self_penetration"] + out["hand_contact"]).backward()
    assert torch.isfinite(pos.grad).all()
    if pose:
        assert pos.grad.abs().sum() > 0


def test_the_trainer_weights_and_logs_them(synthetic_data_dir, tmp_path):
    """train.py's loss section: both terms in the log whatever their weights, in the total only when weighted,
    and with both weights 0 no graph through them (so switching them off also saves the backward pass)."""
    from training.train import Trainer, load_config

    def cfg(w):
        return load_config(None, {
            "name": "t", "model": {"width": 16, "disc_width": 8}, "data": {"val_items": 4, "mirror_prob": 0.5},
            "loss": {"weights": {"self_penetration": w, "hand_contact": w}},
            "train": {"batch_size": 4, "norm_items": 8, "checkpoint_every": 1000, "val_every": 0, "progress": False}})

    batch = None
    outs = {}
    for w in (0.0, 10.0):
        tr = Trainer(cfg(w), synthetic_data_dir, str(tmp_path / f"w{w}"), log_to_file=False)
        tr.compute_normalisation()
        batch = batch or tr.data.sample_batch(4, np.random.default_rng(0))
        outs[w] = tr.forward_losses(batch, tr.G, tr.D)
        rec = tr.train_step(batch)
        assert all(math.isfinite(rec[k]) for k in L.SELF_CONTACT_TERMS)
    off, on = outs[0.0], outs[10.0]
    assert not off["self_penetration"].requires_grad and on["self_penetration"].requires_grad
    extra = 10.0 * (on["self_penetration"] + on["hand_contact"])
    assert float((on["total"] - off["total"]).detach()) == pytest.approx(float(extra.detach()), rel=1e-4, abs=1e-6)
