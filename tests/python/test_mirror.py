"""training/mirror.py and the mirror augmentation: known answers (mirror twice = identity, FK of the mirror =
the reflected, swapped FK; the contract's map), and data.mirror_prob in training/data.py."""

from __future__ import annotations

import numpy as np
import pytest

from training.contract import JOINTS, MIRROR_JOINTS, PARENTS
from training.data import MotionDataset, load_clips
from training.geometry.fk import forward_kinematics_np
from training.geometry.quaternion import qnormalize_np
from training.mirror import FOOT_MIRROR, mirror_contacts, mirror_motion, mirror_offsets, mirror_rotations
from training.synthetic import make_synthetic_clip

REFLECT = np.array([-1.0, 1.0, 1.0])


def _asymmetric(seed=0, frames=30):
    """A synthetic clip on a skeleton whose left and right differ (so a swap that is wrong shows)."""
    rng = np.random.default_rng(seed)
    rot, root, off = make_synthetic_clip(frames, seed)
    off = off * (1 + 0.3 * rng.uniform(-1, 1, off.shape)).astype(np.float32)
    rot = qnormalize_np(rot + 0.3 * rng.normal(size=rot.shape)).astype(np.float32)
    root = root + rng.normal(0, 20, root.shape).astype(np.float32)
    return rot.astype(np.float64), root.astype(np.float64), off.astype(np.float64)


def test_the_map_swaps_left_and_right_and_keeps_the_midline():
    for j, n in enumerate(JOINTS):
        m = JOINTS[MIRROR_JOINTS[j]]
        if n.startswith("Left"):
            assert m == "Right" + n[4:]
        elif n.startswith("Right"):
            assert m == "Left" + n[5:]
        else:
            assert m == n
    assert FOOT_MIRROR == [2, 3, 0, 1]


def test_mirror_twice_is_the_identity():
    rot, root, off = _asymmetric()
    back = mirror_motion(*mirror_motion(rot, root, off))
    for a, b in zip(back, (rot, root, off)):
        np.testing.assert_array_equal(a, b)


def test_fk_of_the_mirror_is_the_reflected_swapped_fk():
    rot, root, off = _asymmetric(1)
    pos = forward_kinematics_np(PARENTS, off, rot, root)[0]
    mpos = forward_kinematics_np(PARENTS, *(lambda r, t, o: (o, r, t))(*mirror_motion(rot, root, off)))[0]
    want = pos[:, MIRROR_JOINTS] * REFLECT
    assert np.abs(mpos - want).max() < 1e-4  # cm


def test_a_known_quaternion_and_offset():
    rot = np.zeros((1, 22, 4))
    rot[..., 0] = 1
    la = JOINTS.index("LeftArm")
    rot[0, la] = [0.5, 0.5, 0.5, 0.5]
    m = mirror_rotations(rot)
    np.testing.assert_array_equal(m[0, JOINTS.index("RightArm")], [0.5, 0.5, -0.5, -0.5])
    np.testing.assert_array_equal(m[0, la], [1, 0, 0, 0])
    off = np.zeros((22, 3))
    off[JOINTS.index("LeftHand")] = [25, 1, 2]
    np.testing.assert_array_equal(mirror_offsets(off)[JOINTS.index("RightHand")], [-25, 1, 2])
    np.testing.assert_array_equal(mirror_contacts(np.array([True, False, False, False])), [False, False, True, False])


def test_bad_shapes_are_named():
    with pytest.raises(ValueError, match="mirror_rotations"):
        mirror_rotations(np.zeros((3, 21, 4)))


def test_mirror_prob_mirrors_source_and_skeleton_together(synthetic_data_dir):
    clips = load_clips(synthetic_data_dir)
    cfg = {"mirror_prob": 1.0, "random_yaw": False, "scale_range": [1.0, 1.0], "same_prob": 1.0}
    ds = MotionDataset(None, cfg, 10, 10, clips=clips)
    item = ds.sample_item(np.random.default_rng(0))
    plain = MotionDataset(None, {**cfg, "mirror_prob": 0.0}, 10, 10, clips=clips)
    # the same window: the mirror draw comes after the segment and window draws
    ref = plain.sample_item(np.random.default_rng(0))
    np.testing.assert_allclose(item["rotations"], mirror_rotations(ref["rotations"]))
    np.testing.assert_allclose(item["root"], ref["root"] * REFLECT)
    np.testing.assert_allclose(item["offsets_a"], mirror_offsets(ref["offsets_a"]))
    np.testing.assert_allclose(item["offsets_b"], item["offsets_a"])  # same_prob 1: B = the mirrored A
    np.testing.assert_array_equal(item["contacts"], ref["contacts"][:, FOOT_MIRROR])
    assert item["floor"] == ref["floor"]


def test_mirror_prob_zero_samples_what_it_did(synthetic_data_dir):
    clips = load_clips(synthetic_data_dir)
    a = MotionDataset(None, {}, 10, 10, clips=clips).sample_batch(4, np.random.default_rng(5))
    b = MotionDataset(None, {"mirror_prob": 0.0}, 10, 10, clips=clips).sample_batch(4, np.random.default_rng(5))
    for k in a:
        assert np.array_equal(a[k].numpy(), b[k].numpy())
    with pytest.raises(ValueError, match="mirror_prob"):
        MotionDataset(None, {"mirror_prob": 1.5}, 10, 10, clips=clips)


def test_the_shared_vector_is_this_code():
    """tests/fixtures/shared_vectors.json ``mirror`` (which tests/mirror.test.ts checks the TypeScript side
    against) is what training/mirror.py computes today."""
    import json
    from pathlib import Path

    v = json.loads((Path(__file__).resolve().parents[1] / "fixtures" / "shared_vectors.json").read_text())
    m = v["mirror"]
    rot, root, off = mirror_motion(np.array(v["motion"]["rotations"]), np.array(v["motion"]["root"]), np.array(m["offsets"]))
    assert m["map"] == list(MIRROR_JOINTS)
    np.testing.assert_allclose(rot, m["rotations"], atol=1e-12)
    np.testing.assert_allclose(root, m["root"], atol=1e-12)
    np.testing.assert_allclose(off, m["mirroredOffsets"], atol=1e-12)
    np.testing.assert_allclose(forward_kinematics_np(PARENTS, off, rot, root)[0], m["positions"], atol=1e-9)
