"""training/metrics.py: cases with known answers, agreement with the torch code, and the shared test vectors."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest
import torch

from training import metrics as M
from training.contract import PARENTS
from training.geometry.fk import forward_kinematics_np
from training.geometry.height import FOOT_INDICES, height_np, hip_height_np

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures"


def _clip(frames=90, seed=0):
    from training.synthetic import make_synthetic_clip

    rot, root, off = make_synthetic_clip(frames, seed)
    return rot.astype(np.float64), root.astype(np.float64), off.astype(np.float64)


def test_numpy_height_and_hip_height_are_the_torch_ones():
    from training.geometry.height import height, hip_height

    _, _, off = _clip()
    t = torch.from_numpy(off)
    assert height_np(off) == float(height(t)) and hip_height_np(off) == float(hip_height(t))
    assert height_np(off.astype(np.float32)) == height_np(off)  # computed in float64 whatever the input
    # hand-worked: a skeleton whose every offset is one unit down the canonical bone directions
    dirs = np.array([d or [0, 0, 0] for d in M.CANONICAL["boneDirections"]], float)
    assert height_np(dirs) == pytest.approx(8.0)
    # hips -> LeftUpLeg (sideways) -> LeftLeg (down 1) -> LeftFoot (down 1) -> LeftToeBase (down 0.447)
    assert hip_height_np(dirs) == pytest.approx(2.4472136)


def test_features_match_training_features():
    from training.features import build_features

    rot, root, off = _clip(20, 1)
    _, _, off_b = _clip(2, 2)
    ref = build_features(*(torch.from_numpy(a)[None] for a in (rot, root, off, off_b)))[0].numpy()
    np.testing.assert_allclose(M.input_features(rot, root, off, off_b), ref, atol=1e-9)


@pytest.mark.parametrize("s", M.UNIFORM_SCALES)
def test_uniform_scale_copy_is_exact(s):
    rot, root, off = _clip()
    e_rot, e_root, off_s = M.scaled_exact(rot, root, off, s)
    c_rot, c_root = M.copy_retarget(rot, root, off, off_s)
    pos_c = forward_kinematics_np(PARENTS, off_s, c_rot, c_root)[0]
    pos_e = forward_kinematics_np(PARENTS, off_s, e_rot, e_root)[0]
    H = height_np(off_s)
    assert M.mse_h(pos_c, pos_e, H) < 1e-20
    assert M.mse_h_short(pos_c, pos_e, H) < 1e-20
    assert M.uniform_scale_error(pos_c, pos_e, H) < 1e-12
    # world positions of the exact answer are the source's scaled by s about the first frame's horizontal root
    o = M.origin_of(root)
    np.testing.assert_allclose(pos_e, o + (forward_kinematics_np(PARENTS, off, rot, root)[0] - o) * s, atol=1e-9)
    # copy back: no cycle error; scaling keeps the height-normalised smoothness
    b_rot, b_root = M.copy_retarget(c_rot, c_root, off_s, off)
    assert M.cycle_error(forward_kinematics_np(PARENTS, off, b_rot, b_root)[0], forward_kinematics_np(PARENTS, off, rot, root)[0], height_np(off)) < 1e-12
    assert M.smoothness(pos_c, H, forward_kinematics_np(PARENTS, off, rot, root)[0], height_np(off), 30.0) == pytest.approx(1.0, rel=1e-9)


def test_mse_h_known_values():
    rng = np.random.default_rng(0)
    ref = rng.normal(size=(250, 22, 3)) * 20
    H = 150.0
    # a global translation is aligned away
    assert M.mse_h(ref + np.array([5.0, -2.0, 7.0]), ref, H) == pytest.approx(0.0, abs=1e-20)
    # every joint but the root displaced by (3, 0, 4) (5 cm) in every frame: 21/22 * 25 / H
    p = ref.copy()
    p[:, 1:] += np.array([3.0, 0.0, 4.0])
    assert M.mse_h(p, ref, H) == pytest.approx(21 / 22 * 25 / H)
    assert M.mse_h_short(p, ref, H) == pytest.approx(21 / 22 * 25 / H)
    # short windows are aligned at their own first frame: a drift of 1 cm per frame in x of the whole body
    drift = ref + np.arange(250)[:, None, None] * np.array([1.0, 0.0, 0.0])
    long = np.mean(np.arange(250) ** 2) / H
    short = np.mean(np.arange(120) ** 2) / H  # two full windows [0,120), [120,240); the 10-frame tail is dropped
    assert M.mse_h(drift, ref, H) == pytest.approx(long)
    assert M.mse_h_short(drift, ref, H) == pytest.approx(short)
    # as src/metrics shortWindows: a tail of >= 30 frames is kept
    assert M._windows(250, 120) == [(0, 120), (120, 240)] and M._windows(100, 120) == [(0, 100)]
    assert M._windows(280, 120) == [(0, 120), (120, 240), (240, 280)]


def _feet(frames=31):
    """Positions [F, 22, 3]: body at 90 cm, every foot joint on the floor and still."""
    p = np.zeros((frames, 22, 3))
    p[:, :, 1] = 90.0
    for k, j in enumerate(FOOT_INDICES):
        p[:, j] = [10.0 * (k - 1.5), 2.0 + 6.0 * (k % 2 == 0), 0.0]
    return p


def test_foot_held_still_has_no_skate():
    p = _feet()
    H = 150.0
    c = M.foot_contacts(p, 30.0, H)
    assert c.shape == (31, 4) and c.all()
    sk = M.foot_skate(p, c, 30.0, H)
    assert sk["cmPerSecond"] == 0.0 and sk["heightsPerSecond"] == 0.0 and sk["contactFrames"] == 124


def test_sliding_foot_has_the_speed_it_slides_at():
    src = _feet()
    tgt = _feet()
    fps, H = 30.0, 150.0
    t = np.arange(src.shape[0])
    j = FOOT_INDICES[0]  # LeftFoot slides at 24 cm/s diagonally in the ground plane, and bobs up and down
    tgt[:, j, 0] += 24.0 / fps * t * 0.6
    tgt[:, j, 2] += 24.0 / fps * t * 0.8
    tgt[:, j, 1] += 0.5 * np.sin(t)  # vertical motion does not count as skate
    c = M.foot_contacts(src, fps, H)
    only_left = np.zeros_like(c)
    only_left[:, 0] = c[:, 0]
    sk = M.foot_skate(tgt, only_left, fps, H)
    assert sk["cmPerSecond"] == pytest.approx(24.0) and sk["heightsPerSecond"] == pytest.approx(24.0 / H)
    # over all four joints: one slides, three do not
    assert M.foot_skate(tgt, c, fps, H)["cmPerSecond"] == pytest.approx(6.0)
    # a source foot moving faster than the threshold (0.3 H/s = 45 cm/s), or lifted, is not in contact
    moving = src.copy()
    moving[:, j, 0] += 46.0 / fps * t
    assert not M.foot_contacts(moving, fps, H)[:, 0].any()
    slow = src.copy()
    slow[:, j, 0] += 44.0 / fps * t
    assert M.foot_contacts(slow, fps, H)[:, 0].all()
    lifted = src.copy()
    lifted[10:, j, 1] += 0.07 * H
    # frames 0..8 in contact; 9 and 10 see the step up in their central differences; 11.. are too high
    assert M.foot_contacts(lifted, fps, H)[:, 0].sum() == 9
    none = M.foot_skate(tgt, np.zeros_like(c), fps, H)
    assert none["cmPerSecond"] == 0.0 and none["contactFrames"] == 0


def test_contact_metrics_known_values():
    src = _feet()  # toes at 2 cm, feet at 8 cm, all in contact: floor 2 cm
    c = M.foot_contacts(src, 30.0, 150.0)
    assert M.floor_height(src) == pytest.approx(2.0) and M.target_floor(src, 1.5) == pytest.approx(3.0)
    # the copy of a uniform scaling: nothing below the floor, contacts as far from it as the source's (scaled)
    m = M.contact_metrics(src * 1.5, src, c, 1.5)
    assert m["footPenetrationCm"] == 0.0 and m["footBelowFloorFrac"] == 0.0
    assert m["contactHeightErrCm"] == pytest.approx(0.0, abs=1e-12) and m["contactFrames"] == 124
    # the whole body 3 cm lower: every frame 3 cm below; the toes (half the contacts) more than 1 cm below;
    # the toes 3 cm further from the floor, the feet 3 cm closer: no change in the mean distance
    low = src.copy()
    low[:, :, 1] -= 3.0
    m = M.contact_metrics(low, src, c, 1.0)
    assert m["footPenetrationCm"] == pytest.approx(3.0) and m["footPenetrationMaxCm"] == pytest.approx(3.0)
    assert m["footBelowFloorFrac"] == pytest.approx(0.5) and m["contactHeightErrCm"] == pytest.approx(0.0)
    # 0.9 cm lower is within the 1 cm tolerance; one frame 5 cm lower is the max
    low = src.copy()
    low[:, :, 1] -= 0.9
    low[7, :, 1] -= 4.1
    m = M.contact_metrics(low, src, c, 1.0)
    assert m["footBelowFloorFrac"] == pytest.approx(2 / 124) and m["footPenetrationMaxCm"] == pytest.approx(5.0)
    none = M.contact_metrics(src, src, np.zeros_like(c), 1.0)
    assert none["footBelowFloorFrac"] == 0.0 and none["contactHeightErrCm"] == 0.0 and none["contactFrames"] == 0


def test_knee_angles_and_pop():
    p = np.zeros((3, 22, 3))
    h, k, a = (M.JOINTS.index(n) for n in M.LEG_CHAINS[0])
    p[:, h] = [0.0, 90.0, 0.0]
    p[:, k] = [0.0, 50.0, 0.0]
    p[0, a] = [0.0, 10.0, 0.0]  # straight: 180
    p[1, a] = [0.0, 50.0, -40.0]  # bent at a right angle: 90
    p[2, a] = [0.0, 50.0 - 40.0 * np.cos(np.radians(30)), -40.0 * np.sin(np.radians(30))]  # 150
    right = [M.JOINTS.index(n) for n in M.LEG_CHAINS[1]]
    p[:, right[0]], p[:, right[1]], p[:, right[2]] = [0, 90, 0], [0, 50, 0], [0, 10, 0]
    np.testing.assert_allclose(M.knee_angles(p), [[180, 180], [90, 180], [150, 180]], atol=1e-9)
    assert M.knee_pop(p) == pytest.approx(90.0) and M.knee_pop(p[:1]) == 0.0


def test_smoothness_of_a_noisy_copy_is_worse():
    rot, root, off = _clip()
    pos = forward_kinematics_np(PARENTS, off, rot, root)[0]
    H = height_np(off)
    noisy = pos + np.random.default_rng(0).normal(0, 1.0, pos.shape)
    assert M.smoothness(noisy, H, pos, H, 30.0) > 2.0
    assert M.smoothness(pos, H, pos, H, 30.0) == pytest.approx(1.0)


def _shared_module():
    spec = importlib.util.spec_from_file_location("make_shared_vectors", FIXTURES / "make_shared_vectors.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _assert_same(a, b, path="$"):
    if isinstance(a, dict):
        assert isinstance(b, dict) and set(a) == set(b), path
        for k in a:
            _assert_same(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), path
        if a and not isinstance(a[0], (dict, str)):
            np.testing.assert_allclose(np.asarray(a, float), np.asarray(b, float), rtol=1e-12, atol=1e-12, err_msg=path)
        else:
            for k, (x, y) in enumerate(zip(a, b)):
                _assert_same(x, y, f"{path}[{k}]")
    elif isinstance(a, float) or isinstance(b, float):
        assert a == pytest.approx(b, rel=1e-12, abs=1e-12), path
    else:
        assert a == b, path


def test_shared_vectors_match_the_code():
    """tests/fixtures/shared_vectors.json is what the code computes now (rerun make_shared_vectors.py after a
    deliberate change of a definition, and the TypeScript suite must follow)."""
    stored = json.loads((FIXTURES / "shared_vectors.json").read_text())
    now = json.loads(json.dumps(_shared_module().build()))
    assert now["featuresCheckedAgainstTorch"] is True
    _assert_same(now, stored)
    # a few properties that the numbers must have
    assert stored["uniformScale"]["errorCopy"] < 1e-12
    assert stored["footSkate"]["cmPerSecond"] == pytest.approx(12.0)
    assert len(stored["features"][0]) == 223 and len(stored["motion"]["rotations"]) == 5
