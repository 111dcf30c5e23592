"""Generator / discriminator shapes and receptive fields, BatchNorm folding, quaternions, FK and features."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from training import features as Fe
from training.model import (
    DISC_NUM_FEATURES,
    Discriminator,
    Generator,
    export_generator,
    fold_batchnorm,
    load_generator,
    receptive_field,
)
from training.contract import JOINTS, PARENTS
from training.geometry.fk import forward_kinematics
from training.geometry.height import height, hip_height
from training.geometry.quaternion import qfrom_axis_angle, qfrom_yaw, qmul, qrot, qyaw, wrap_angle

J = len(JOINTS)


def _influence(net, T_in: int, t_out: int, channels: int) -> np.ndarray:
    """Input frames whose change moves output frame t_out (gradient-based, eval mode)."""
    net.eval()
    x = torch.randn(1, T_in, channels, requires_grad=True)
    y = net(x)
    y = y[:, t_out].sum() if y.dim() == 3 else y[:, t_out].sum()
    (g,) = torch.autograd.grad(y, x)
    return np.nonzero(g.abs().sum(-1)[0].numpy() > 0)[0]


# --------------------------------------------------------------------------------------------- networks


def test_generator_shapes_and_receptive_field():
    g = Generator(width=32)
    assert g.receptive_field() == 81 and g.pad_left == 40 and g.pad_right == 40
    x = torch.randn(2, 81 + 6, 223)
    y = g(x)
    assert y.shape == (2, 7, 91)
    frames = _influence(g, 81 + 6, 3, 223)
    assert frames.min() == 3 and frames.max() == 3 + 80  # output 3 sees inputs 3..83 = its frame +-40


def test_causal_generator_sees_only_the_past():
    g = Generator(width=32, causal=True)
    assert g.receptive_field() == 81 and g.pad_left == 80 and g.pad_right == 0
    T = 5
    assert g(torch.randn(1, T + 80, 223)).shape == (1, T, 91)
    frames = _influence(g, T + 80, 2, 223)
    # output 2 corresponds to input frame 2 + 80 and sees only frames up to it
    assert frames.max() == 2 + 80 and frames.min() == 2


def test_discriminator_receptive_fields():
    assert receptive_field((2, 4, 8)) == 31 and receptive_field((3, 9, 27)) == 81
    d = Discriminator(width=16)
    assert d.receptive_field() == 31
    assert d(torch.randn(3, 30 + 10, DISC_NUM_FEATURES)).shape == (3, 10)
    frames = _influence(d, 40, 4, DISC_NUM_FEATURES)
    assert frames.min() == 4 and frames.max() == 4 + 30
    d81 = Discriminator(width=16, receptive_field=81)  # ablation A4
    assert d81.receptive_field() == 81
    assert d81(torch.randn(2, 85, DISC_NUM_FEATURES)).shape == (2, 5)
    with pytest.raises(ValueError):
        Discriminator(width=16, receptive_field=27)


@pytest.mark.parametrize("skip,causal", [(False, False), (True, False), (False, True)])
def test_batchnorm_folding_matches_eval(skip, causal):
    g = Generator(width=48, input_skip=skip, causal=causal)
    g.set_normalisation(torch.randn(223) * 0.1, torch.rand(223) + 0.5)
    g.train()
    with torch.no_grad():  # non-trivial running statistics and affine parameters
        for _ in range(3):
            g(torch.randn(4, 100, 223) * 2 + 0.5)
        for m in g.modules():
            if isinstance(m, torch.nn.BatchNorm1d):
                m.weight.uniform_(0.5, 1.5)
                m.bias.uniform_(-0.3, 0.3)
    x = torch.randn(2, 81 + 20, 223)
    ref = g.eval()(x)
    folded = fold_batchnorm(g)
    assert not any(isinstance(m, torch.nn.BatchNorm1d) for m in folded.modules())
    out = folded(x)
    assert torch.allclose(out, ref, atol=1e-5, rtol=0), float((out - ref).abs().max())
    assert torch.allclose(export_generator(g)(x), ref, atol=1e-5, rtol=0)
    assert g.training is False  # the original is untouched (apart from eval() above)


def test_load_generator_roundtrip(tmp_path):
    cfg = {"model": {"width": 32, "input_skip": True}, "train": {}, "name": "t"}
    g = Generator(width=32, input_skip=True)
    g.set_normalisation(torch.arange(223.0) * 0.01, torch.full((223,), 2.0))
    torch.save({"step": 7, "generator": g.state_dict(), "config": cfg}, tmp_path / "c.pt")
    g2, cfg2, norm = load_generator(tmp_path / "c.pt")
    assert cfg2["_checkpoint"]["step"] == 7 and not g2.training
    assert norm["mean"].shape == (223,) and np.allclose(norm["std"], 2.0)
    x = torch.randn(1, 90, 223)
    assert torch.allclose(g2(x), g.eval()(x))


# ----------------------------------------------------------------------------------------- quaternions


def test_quaternion_basics():
    qz = qfrom_axis_angle(torch.tensor([0.0, 0.0, 1.0]), torch.tensor(math.pi / 2))
    assert torch.allclose(qrot(qz, torch.tensor([1.0, 0.0, 0.0])), torch.tensor([0.0, 1.0, 0.0]), atol=1e-6)
    qx = qfrom_axis_angle(torch.tensor([1.0, 0.0, 0.0]), torch.tensor(0.7))
    v = torch.randn(5, 3)
    assert torch.allclose(qrot(qmul(qz, qx), v), qrot(qz, qrot(qx, v)), atol=1e-5)
    for deg in (0.0, 30.0, 179.0, -179.0, -90.0):
        assert math.isclose(float(qyaw(qfrom_yaw(torch.tensor(math.radians(deg))))), math.radians(deg), abs_tol=1e-5)
    a = torch.tensor([math.pi, -math.pi, 3 * math.pi, 0.1, -4.0])
    w = wrap_angle(a)
    assert torch.allclose(w, torch.tensor([math.pi, math.pi, math.pi, 0.1, -4.0 + 2 * math.pi]), atol=1e-6)


# ------------------------------------------------------------------------------------------ skeleton, FK


def _simple_offsets() -> torch.Tensor:
    from training.synthetic import make_synthetic_skeleton

    return torch.from_numpy(make_synthetic_skeleton())


def test_height_and_hip_height():
    off = _simple_offsets()
    # heightJoints: Spine 10, Spine1 11, Spine2 12, Neck 15, Head 11, LeftLeg 44, LeftFoot 42, LeftToeBase 15
    assert math.isclose(float(height(off)), 160.0, rel_tol=1e-6)
    # rest pose: hips -> foot = 44 + 42 down, toe 15 * 0.447 further down
    assert math.isclose(float(hip_height(off)), 44 + 42 + 15 * 0.4472136, rel_tol=1e-5)


def test_fk_against_manual_chain():
    off = _simple_offsets()
    rot = torch.zeros(1, 1, J, 4)
    rot[..., 0] = 1.0
    lul = JOINTS.index("LeftUpLeg")
    rot[0, 0, lul] = qfrom_axis_angle(torch.tensor([0.0, 0.0, 1.0]), torch.tensor(math.pi / 2))
    root = torch.tensor([[[1.0, 2.0, 3.0]]])
    pos, glob = forward_kinematics(PARENTS, off, rot, root)
    ll, lf = JOINTS.index("LeftLeg"), JOINTS.index("LeftFoot")
    assert PARENTS[ll] == lul and PARENTS[lf] == ll
    # LeftUpLeg at root + (9, 0, 0); its 90-degree turn about +Z maps (0, -44, 0) -> (44, 0, 0)
    assert torch.allclose(pos[0, 0, lul], torch.tensor([10.0, 2.0, 3.0]), atol=1e-5)
    assert torch.allclose(pos[0, 0, ll], torch.tensor([54.0, 2.0, 3.0]), atol=1e-4)
    assert torch.allclose(pos[0, 0, lf], torch.tensor([96.0, 2.0, 3.0]), atol=1e-4)
    assert torch.allclose(glob[0, 0, lf], rot[0, 0, lul], atol=1e-6)


# ------------------------------------------------------------------------------------------- features


def test_features_hand_worked():
    """Two frames: root turned 90 degrees about +Y, LeftUpLeg turned 90 degrees about +Z, a root move."""
    off_a = _simple_offsets()
    off_b = off_a * 1.5
    rot = torch.zeros(1, 2, J, 4)
    rot[..., 0] = 1.0
    yaw = qfrom_yaw(torch.tensor(math.pi / 2))
    rot[0, :, 0] = yaw
    lul, ll = JOINTS.index("LeftUpLeg"), JOINTS.index("LeftLeg")
    rot[0, :, lul] = qfrom_axis_angle(torch.tensor([0.0, 0.0, 1.0]), torch.tensor(math.pi / 2))
    rot[0, 1, JOINTS.index("Head")] = -rot[0, 1, JOINTS.index("Head")]  # w < 0: same rotation, flipped in q
    root = torch.tensor([[[10.0, 90.0, 20.0], [13.0, 91.0, 24.0]]])
    x = Fe.build_features(rot, root, off_a[None], off_b[None])
    assert x.shape == (1, 2, 223) and Fe.NUM_INPUT == 223
    H = 160.0
    p = x[0, :, Fe.SLICES["p"]].reshape(2, J, 3)
    q = x[0, :, Fe.SLICES["q"]].reshape(2, J, 4)
    r = x[0, :, Fe.SLICES["r"]]
    s = x[0, :, Fe.SLICES["s"]].reshape(2, J, 3)
    # p is in the root's frame: the root's yaw cancels; LeftUpLeg at (9,0,0), LeftLeg at (9+44, 0, 0)
    assert torch.allclose(p[:, 0], torch.zeros(2, 3), atol=1e-5)
    assert torch.allclose(p[:, lul], torch.tensor([9.0, 0.0, 0.0]).expand(2, 3), atol=1e-4)
    assert torch.allclose(p[:, ll], torch.tensor([53.0, 0.0, 0.0]).expand(2, 3), atol=1e-4)
    assert torch.allclose(p[:, JOINTS.index("Head")], torch.tensor([0.0, 59.0, 0.0]).expand(2, 3), atol=1e-4)
    # q: the root's global rotation, the others local, w >= 0
    assert torch.allclose(q[:, 0], yaw.expand(2, 4), atol=1e-6)
    assert torch.allclose(q[1, JOINTS.index("Head")], torch.tensor([1.0, 0.0, 0.0, 0.0]))
    # r: (x - x0, y, z - z0) / H(source)
    assert torch.allclose(r, torch.tensor([[0.0, 90.0, 0.0], [3.0, 91.0, 4.0]]) / H, atol=1e-6)
    # s: the target offsets, root row zero, every frame
    assert torch.allclose(s, off_b.expand(2, J, 3))


def test_decode_outputs():
    off = _simple_offsets()[None]
    y = torch.zeros(1, 3, 91)
    y[..., 0:88:4] = 2.0  # w = 2 for every joint: normalised to identity
    y[0, 1, 4:8] = torch.tensor([-1.0, 0.0, 0.0, 0.0])  # Spine, frame 1: -identity -> identity (w >= 0)
    y[..., 88:] = torch.tensor([0.1, 0.5, -0.2])
    origin = torch.tensor([[100.0, 0.0, -50.0]])
    rot, root = Fe.decode_outputs(y, off, origin)
    assert torch.allclose(rot, torch.tensor([1.0, 0.0, 0.0, 0.0]).expand(1, 3, J, 4))
    assert torch.allclose(root[0, 0], torch.tensor([100.0 + 16.0, 80.0, -50.0 - 32.0]), atol=1e-4)


def test_edge_pad():
    x = torch.arange(6.0).reshape(1, 3, 2)
    y = Fe.edge_pad(x, 2, 1)
    assert y.shape == (1, 6, 2)
    assert torch.equal(y[0, :, 0], torch.tensor([0.0, 0.0, 0.0, 2.0, 4.0, 4.0]))


def test_shared_vectors_fk_features_height():
    """The cross-language fixture (tests/fixtures/shared_vectors.json, read by the TypeScript suite too)."""
    import json
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "fixtures" / "shared_vectors.json"
    if not path.exists():
        pytest.skip("shared_vectors.json not generated yet")
    d = json.loads(path.read_text())
    assert d["joints"] == JOINTS and d["parents"] == PARENTS
    off_a = torch.tensor(d["skeletonA"]["offsets"], dtype=torch.float64)
    off_b = torch.tensor(d["skeletonB"]["offsets"], dtype=torch.float64)
    rot = torch.tensor(d["motion"]["rotations"], dtype=torch.float64)[None]
    root = torch.tensor(d["motion"]["root"], dtype=torch.float64)[None]
    assert math.isclose(float(height(off_a)), d["heightA"], rel_tol=1e-9)
    assert math.isclose(float(hip_height(off_b)), d["hipHeightB"], rel_tol=1e-9)
    pos, _ = forward_kinematics(PARENTS, off_a, rot, root)
    assert torch.allclose(pos[0], torch.tensor(d["motion"]["positions"], dtype=torch.float64), atol=1e-9)
    x = Fe.build_features(rot, root, off_a[None], off_b[None])
    assert torch.allclose(x[0], torch.tensor(d["features"], dtype=torch.float64), atol=1e-9)
