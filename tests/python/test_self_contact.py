"""training/metrics.py self-contact: segment distance, limb-body penetration and hand-contact preservation, on
cases with known answers (the shared vectors pin the same numbers for TypeScript)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from training import metrics as M
from training.contract import JOINTS, PARENTS
from training.geometry.fk import forward_kinematics_np
from training.geometry.height import height_np, hip_height_np
from training.synthetic import make_synthetic_skeleton

J = {n: i for i, n in enumerate(JOINTS)}


def _seg(p1, q1, p2, q2):
    return float(M.segment_distance(np.array(p1, float), np.array(q1, float), np.array(p2, float), np.array(q2, float)))


@pytest.mark.parametrize(("p1", "q1", "p2", "q2", "d"), [
    ((0, 0, 0), (10, 0, 0), (5, 3, 0), (15, 3, 0), 3.0),  # parallel, overlapping
    ((0, 0, 0), (1, 0, 0), (3, 4, 0), (5, 4, 0), math.sqrt(20)),  # parallel, disjoint: end to start
    ((0, 0, 0), (1, 0, 0), (5, 4, 0), (3, 4, 0), math.sqrt(20)),  # the same, reversed
    ((-1, 0, 0), (1, 0, 0), (0, -1, 2), (0, 1, 2), 2.0),  # crossing, skew
    ((0, 0, 0), (0, 0, 0), (3, 4, 0), (3, 4, 0), 5.0),  # two points
    ((0, 5, 0), (0, 5, 0), (-1, 0, 0), (1, 0, 0), 5.0),  # a point over a segment
    ((-1, 0, 0), (1, 0, 0), (4, 4, 0), (4, 4, 0), 5.0),  # a point beyond a segment's end
    ((0, 0, 0), (10, 0, 0), (0, 1, 0), (10, 1 + 1e-9, 0), 1.0),  # nearly parallel
    ((0, 0, 0), (2, 0, 0), (1, 0, 0), (3, 0, 0), 0.0),  # collinear, overlapping
])
def test_segment_distance_known_values(p1, q1, p2, q2, d):
    assert _seg(p1, q1, p2, q2) == pytest.approx(d, abs=1e-9)
    assert _seg(p2, q2, p1, q1) == pytest.approx(d, abs=1e-9)


def test_segment_distance_is_the_minimum_over_both_segments():
    rng = np.random.default_rng(3)
    u = np.linspace(0, 1, 401)
    for _ in range(20):
        p1, q1, p2, q2 = rng.normal(0, 10, (4, 3))
        a = p1 + u[:, None] * (q1 - p1)
        b = p2 + u[:, None] * (q2 - p2)
        brute = np.linalg.norm(a[:, None] - b[None], axis=-1).min()
        d = _seg(p1, q1, p2, q2)
        assert d <= brute + 1e-9 and brute - d < 0.05 * np.linalg.norm(q1 - p1 + q2 - p2) / 400 + 1e-6


def _tpose(off):
    rot = np.zeros((1, len(JOINTS), 4))
    rot[..., 0] = 1.0
    return forward_kinematics_np(PARENTS, off, rot, np.array([[0.0, hip_height_np(off), 0.0]]))[0]


def test_pairs_follow_the_rule():
    names = [(M.CAPSULES[i]["name"], M.CAPSULES[k]["name"]) for i, k in M.PENETRATION_PAIRS]
    assert ("leftShin", "rightShin") in names and ("pelvis", "leftForearm") in names
    assert ("leftHand", "rightHand") in names and ("head", "rightUpperArm") in names
    for excluded in [("pelvis", "leftThigh"), ("chest", "leftThigh"), ("leftThigh", "rightThigh"),
                     ("leftThigh", "rightShin"), ("chest", "leftUpperArm"), ("leftForearm", "leftThigh")]:
        assert excluded not in names and excluded[::-1] not in names, excluded
    for i, k in M.PENETRATION_PAIRS:
        assert "body" in {M.CAPSULES[i]["group"], M.CAPSULES[k]["group"]} or M.CAPSULES[i]["group"] != M.CAPSULES[k]["group"]
    assert [M.CAPSULES[i]["name"] for i, _ in M.HAND_CONTACT_PAIRS[:1]] == ["leftHand"]


def test_tpose_does_not_penetrate():
    off = make_synthetic_skeleton().astype(np.float64)
    m = M.penetration_metrics(_tpose(off), height_np(off))
    assert m == {"meanCm": 0.0, "maxCm": 0.0, "frameFrac": 0.0, "worstPair": None}


def shin_case():
    """T-pose of the synthetic skeleton with the right leg moved across so its shin is parallel to the left shin,
    D cm from it (D = 20, 6, 8 over three frames): the only tested pair that can touch is the two shins (thigh pairs
    are neighbours), so the depth is 2 r_shin - D when positive."""
    off = make_synthetic_skeleton().astype(np.float64)
    H = height_np(off)
    base = _tpose(off)[0]
    right = [J[n] for n in ("RightUpLeg", "RightLeg", "RightFoot", "RightToeBase")]
    frames = []
    for D in (20.0, 6.0, 8.0):
        p = base.copy()
        p[right, 0] += (base[J["LeftLeg"], 0] - base[J["RightLeg"], 0]) - D
        frames.append(p)
    r = next(c["radius"] for c in M.CAPSULES if c["name"] == "leftShin") * H
    depth = [max(0.0, 2 * r - D) for D in (20.0, 6.0, 8.0)]
    return np.stack(frames), H, depth


def test_two_shins_at_a_known_distance():
    pos, H, depth = shin_case()
    assert depth[0] == 0 and depth[1] > depth[2] > 0
    np.testing.assert_allclose(M.penetration_depths(pos, H), depth, atol=1e-9)
    m = M.penetration_metrics(pos, H)
    assert m["meanCm"] == pytest.approx(sum(depth) / 3, abs=1e-9)
    assert m["maxCm"] == pytest.approx(depth[1], abs=1e-9) and m["frameFrac"] == pytest.approx(2 / 3)
    assert m["worstPair"] == "leftShin-rightShin"


def clap_case(arm_scale: float, uniform: float = 1.0, frames: int = 21):
    """A clap on the synthetic skeleton: both arms straight and level, swung forward and in so that the tips of the
    hand capsules are g/2 from the midline (g = 42, 38, ..., 2, ..., 42 cm), copied onto the skeleton with the arms
    scaled by ``arm_scale`` (and everything by ``uniform``). Returns the source and copy positions, heights, hip
    heights and the analytic hand-hand surface gaps of both (the hand segments are mirror images in one level
    plane: their distance is 2 max(0, x_tip))."""
    off = make_synthetic_skeleton().astype(np.float64)
    tgt = off.copy()
    for n in ("LeftArm", "LeftForeArm", "LeftHand", "RightArm", "RightForeArm", "RightHand"):
        tgt[J[n]] *= arm_scale
    tgt *= uniform
    H, Ht = height_np(off), height_np(tgt)
    hand = next(c for c in M.CAPSULES if c["name"] == "leftHand")
    rest = _tpose(off)[0]
    sx = rest[J["LeftArm"], 0]
    reach = np.linalg.norm(rest[J["LeftHand"]] - rest[J["LeftArm"]]) + hand["extend"] * H
    g = np.abs(np.arange(frames) - frames // 2) * 4.0 + 2.0
    cos_phi = (g / 2 - sx) / reach
    phi = np.arccos(cos_phi)  # the arm's direction (cos phi, 0, sin phi): forward (+z) and in
    rot = np.zeros((frames, len(JOINTS), 4))
    rot[..., 0] = 1.0
    # rotation about +y by theta takes +x to (cos theta, 0, -sin theta): left arm theta = -phi, right arm +phi
    rot[:, J["LeftArm"]] = np.stack([np.cos(-phi / 2), 0 * phi, np.sin(-phi / 2), 0 * phi], -1)
    rot[:, J["RightArm"]] = np.stack([np.cos(phi / 2), 0 * phi, np.sin(phi / 2), 0 * phi], -1)
    rot[:, J["RightArm"]] *= np.sign(rot[:, J["RightArm"], :1])
    root = np.tile([[0.0, hip_height_np(off), 0.0]], (frames, 1))
    src = forward_kinematics_np(PARENTS, off, rot, root)[0]
    c_rot, c_root = M.copy_retarget(rot, root, off, tgt)
    out = forward_kinematics_np(PARENTS, tgt, c_rot, c_root)[0]
    rest_t = _tpose(tgt)[0]
    reach_t = np.linalg.norm(rest_t[J["LeftHand"]] - rest_t[J["LeftArm"]]) + hand["extend"] * Ht
    x_tip_t = rest_t[J["LeftArm"], 0] + reach_t * cos_phi
    gap_s = g - 2 * hand["radius"] * H
    gap_t = 2 * np.maximum(0.0, x_tip_t) - 2 * hand["radius"] * Ht
    return src, out, (H, Ht), (hip_height_np(off), hip_height_np(tgt)), gap_s, gap_t


def test_clap_kept_on_a_same_proportion_target():
    src, out, (H, Ht), (hs, ht), gap_s, _ = clap_case(1.0, uniform=1.2)
    m = M.hand_contact_metrics(out, Ht, ht, src, H, hs)
    contact = gap_s < M.HAND_CONTACT * H
    assert 0 < contact.sum() < len(gap_s)
    assert m["contactFrames"] == m["contactPairs"] == int(contact.sum())  # only the hands come close
    assert m["error"] == pytest.approx(0.0, abs=1e-9)


def test_clap_broken_on_a_longer_armed_target():
    src, out, (H, Ht), (hs, ht), gap_s, gap_t = clap_case(1.3)
    m = M.hand_contact_metrics(out, Ht, ht, src, H, hs)
    contact = gap_s < M.HAND_CONTACT * H
    expected = float(np.abs(gap_t / ht - gap_s / hs)[contact].mean())
    assert m["contactFrames"] == int(contact.sum())
    assert expected > 0.01 and m["error"] == pytest.approx(expected, abs=1e-9)
    # the longer arms pass through each other: the copy penetrates where the source does not
    assert M.penetration_metrics(out, Ht)["maxCm"] > M.penetration_metrics(src, H)["maxCm"]


def test_no_source_contact_is_none():
    off = make_synthetic_skeleton().astype(np.float64)
    p = _tpose(off)
    m = M.hand_contact_metrics(p, height_np(off), hip_height_np(off), p, height_np(off), hip_height_np(off))
    assert m == {"error": None, "contactFrames": 0, "contactPairs": 0}
