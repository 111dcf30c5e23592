"""Each loss term on cases with known answers."""

from __future__ import annotations

import math

import pytest
import torch

from training import losses as L
from training.contract import JOINTS, PARENTS
from training.geometry.fk import forward_kinematics
from training.geometry.height import height
from training.geometry.quaternion import qfrom_axis_angle, qfrom_yaw, qmul
from training.skeleton import TWIST_AXES
from training.synthetic import make_synthetic_clip

J = len(JOINTS)


def _identity(B=1, T=1):
    q = torch.zeros(B, T, J, 4)
    q[..., 0] = 1.0
    return q


def _clip(frames=40, seed=0):
    rot, root, off = make_synthetic_clip(frames, seed)
    return torch.from_numpy(rot)[None], torch.from_numpy(root)[None], torch.from_numpy(off)[None]


# ------------------------------------------------------------------------------------------------- twist


def test_twist_axes():
    assert torch.allclose(TWIST_AXES[JOINTS.index("LeftForeArm")], torch.tensor([1.0, 0.0, 0.0]))
    assert torch.allclose(TWIST_AXES[JOINTS.index("RightLeg")], torch.tensor([0.0, -1.0, 0.0]))
    assert torch.allclose(TWIST_AXES[JOINTS.index("Spine2")], torch.tensor([0.0, 1.0, 0.0]))  # first child Neck
    assert torch.allclose(TWIST_AXES[JOINTS.index("LeftToeBase")], torch.tensor([0.0, 0.0, 1.0]))  # leaf
    assert torch.all(TWIST_AXES[0] == 0)


@pytest.mark.parametrize("deg,costs", [(120.0, True), (80.0, False), (100.0, False), (-150.0, True)])
def test_twist_hinge(deg, costs):
    j = JOINTS.index("LeftForeArm")
    q = _identity()
    q[0, 0, j] = qfrom_axis_angle(TWIST_AXES[j], torch.tensor(math.radians(deg)))
    loss = L.twist_loss(q, alpha_deg=100.0)
    expected = math.radians(abs(deg) - 100.0) ** 2 / (J - 1) if costs else 0.0
    assert math.isclose(float(loss), expected, rel_tol=1e-4, abs_tol=1e-10)
    assert (float(loss) > 0) == costs


def test_twist_ignores_swing():
    j = JOINTS.index("LeftArm")  # bone axis +X
    swing = qfrom_axis_angle(torch.tensor([0.0, 0.0, 1.0]), torch.tensor(math.radians(150.0)))
    q = _identity()
    q[0, 0, j] = swing
    assert float(L.twist_loss(q)) == 0.0
    # swing * twist: the decomposition recovers the 120-degree twist
    twist = qfrom_axis_angle(TWIST_AXES[j], torch.tensor(math.radians(120.0)))
    q[0, 0, j] = qmul(swing, twist)
    ang = L.twist_angles(q)[0, 0, j - 1]
    assert math.isclose(float(ang), math.radians(120.0), rel_tol=1e-5)
    q.requires_grad_(True)
    L.twist_loss(q).backward()
    assert torch.isfinite(q.grad).all()


# ------------------------------------------------------------------------------------------------ height


def test_height_loss_zero_for_same_and_uniform_scale():
    rot, root, off = _clip()
    pos, _ = forward_kinematics(PARENTS, off, rot, root)
    assert float(L.height_loss(pos, off, pos, off, per_second=30.0)) == 0.0
    # the same motion on a skeleton scaled by 2 (root trajectory scaled too) has the same normalised velocities
    pos2, _ = forward_kinematics(PARENTS, off * 2, rot, root * 2)
    assert float(L.height_loss(pos, off, pos2, off * 2, per_second=30.0)) < 1e-8
    # a root that moves twice as fast (in heights) costs
    pos3, _ = forward_kinematics(PARENTS, off, rot, root * 2)
    assert float(L.height_loss(pos, off, pos3, off, per_second=30.0)) > 1e-4


def test_height_loss_known_value():
    """Root-only motion: root speed ratio known, joints static relative to root -> only the lambda_g term."""
    off = _clip()[2]
    H = float(height(off))
    T = 3
    rot = _identity(1, T)
    root_a = torch.tensor([[[0.0, 90.0, 0.0], [0.1 * H, 90.0, 0.0], [0.2 * H, 90.0, 0.0]]])
    root_b = torch.tensor([[[0.0, 90.0, 0.0], [0.3 * H, 90.0, 0.0], [0.6 * H, 90.0, 0.0]]])
    pa, _ = forward_kinematics(PARENTS, off, rot, root_a)
    pb, _ = forward_kinematics(PARENTS, off, rot, root_b)
    loss = L.height_loss(pa, off, pb, off, lambda_g=5.0, per_second=1.0, beta=1.0)
    # per frame root displacement 0.1 H vs 0.3 H: smooth-L1(0.2) = 0.5 * 0.04 = 0.02, times lambda_g = 5
    assert math.isclose(float(loss), 5.0 * 0.02, rel_tol=1e-3)


def test_disc_features_shape():
    rot, root, off = _clip(20)
    pos, _ = forward_kinematics(PARENTS, off, rot, root)
    f = L.disc_features(pos, off, 30.0)
    assert f.shape == (1, 19, 43)
    assert torch.allclose(f[0, :, 22:], (off[0, 1:].norm(dim=-1) / 100.0).expand(19, 21))


# ------------------------------------------------------------------------------------------- orientation


@pytest.mark.parametrize(
    "ya,yb,diff",
    [(179.0, -179.0, 2.0), (-179.0, 179.0, -2.0), (10.0, 40.0, 30.0), (0.0, 180.0, 180.0), (90.0, -90.0, 180.0)],
)
def test_orientation_wraps(ya, yb, diff):
    qa = qfrom_yaw(torch.tensor([math.radians(ya)]))
    qb = qfrom_yaw(torch.tensor([math.radians(yb)]))
    d = L.yaw_difference(qa, qb)
    assert math.isclose(abs(float(d)), math.radians(abs(diff)), abs_tol=1e-4)
    if abs(diff) < 180:
        assert math.isclose(float(d), math.radians(diff), abs_tol=1e-4)
    x = math.radians(abs(diff))
    expected = 0.5 * x * x if x < 1.0 else x - 0.5
    assert math.isclose(float(L.orientation_loss(qa, qb)), expected, rel_tol=1e-3)


def test_orientation_ignores_sign_and_pitch():
    qa = qfrom_yaw(torch.tensor([0.3]))
    pitch = qfrom_axis_angle(torch.tensor([1.0, 0.0, 0.0]), torch.tensor([0.4]))
    assert float(L.orientation_loss(qa, -qa)) < 1e-10  # q and -q: the same heading
    assert float(L.orientation_loss(qa, qmul(qa, pitch))) < 1e-10  # leaning forward keeps the heading


# ------------------------------------------------------------------------------------------- regulariser


def test_quat_norm_loss():
    q = torch.nn.functional.normalize(torch.randn(2, 5, J, 4), dim=-1)
    assert float(L.quat_norm_loss(q)) < 1e-10
    assert math.isclose(float(L.quat_norm_loss(torch.tensor([[2.0, 0.0, 0.0, 0.0]]))), 1.0)
    assert math.isclose(float(L.quat_norm_loss(torch.tensor([[0.0, 0.0, 3.0, 4.0], [1.0, 0.0, 0.0, 0.0]]))), 8.0)


# ---------------------------------------------------------------------------------------- cycle, adversarial


def test_motion_distance_and_cycle():
    rot, root, off = _clip()
    pos, _ = forward_kinematics(PARENTS, off, rot, root)
    h = height(off)
    r = root / h[:, None, None]
    assert float(L.cycle_loss(pos, rot, r, pos, -rot, r, h)) < 1e-10  # q and -q are the same rotation
    rot2 = rot.clone()
    rot2[..., 0, :] = qmul(qfrom_yaw(torch.tensor(0.5)), rot[..., 0, :])
    pos2, _ = forward_kinematics(PARENTS, off, rot2, root)
    d = L.motion_distance(pos, rot, r, pos2, rot2, r, h)
    # a yaw change of the root: p (in the root frame) unchanged, only the root quaternion differs
    qerr = ((rot[..., 0, :] - rot2[..., 0, :]) ** 2).sum(-1).mean() / (J * 4)
    assert math.isclose(float(d), float(qerr), rel_tol=1e-3)
    # in the normalised space: every channel divided by its scale
    std = torch.rand(223) + 0.5
    sc = L.distance_scale(std, floor=0.0)
    assert sc["p"].shape == (J, 3) and sc["q"].shape == (J, 4) and sc["r"].shape == (3,)
    dn = L.motion_distance(pos, rot, r, pos2, rot2, r, h, sc)
    qerr_n = (((rot[..., 0, :] - rot2[..., 0, :]) / sc["q"][0]) ** 2).sum(-1).mean() / (J * 4)
    assert math.isclose(float(dn), float(qerr_n), rel_tol=1e-3)
    std[66] = 1e-4  # a channel that barely varies is clamped to 0.1 x the block median
    assert float(L.distance_scale(std)["q"][0, 0]) >= 0.1 * float(std[66:154].median()) - 1e-7


def test_lsgan_and_adversarial_mix():
    ones, zeros = torch.ones(2, 5), torch.zeros(2, 5)
    assert float(L.lsgan_discriminator_loss(ones, zeros)) == 0.0
    assert float(L.lsgan_discriminator_loss(zeros, ones)) == 1.0
    assert torch.equal(L.lsgan_generator_loss(ones), torch.zeros(2))
    adv = torch.tensor([1.0, 2.0, 3.0, 4.0])
    rec = torch.tensor([10.0, 20.0, 30.0, 40.0])
    same = torch.tensor([True, False, True, False])
    assert float(L.adversarial_loss(adv, rec, same)) == (10 + 2 + 30 + 4) / 4
