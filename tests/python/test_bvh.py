"""training/bvh.py, the numpy BVH reader, with the geometry layer's FK and Euler angles (real files, hand-worked
cases, Euler orders)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from training.bvh import (
    UNIT_SCALES,
    BvhError,
    local_transforms,
    parse_bvh,
    position_channels_relative,
    read_bvh,
)
from training.geometry.fk import forward_kinematics_np
from training.geometry.quaternion import qfrom_euler_np, qmul_np, qrot_np

DATA = Path(__file__).resolve().parents[2] / ".cache" / "data"

REAL = [
    # file, joints, frames, frame time
    ("test.bvh", 22, 7184, 0.033333),
    ("test2.bvh", 22, 3945, 0.033333),
    ("test3.bvh", 19, 3089, 0.041667),
    ("01_01.bvh", 31, 2752, 0.0083333),
    ("01_03.bvh", 31, 4511, 0.0083333),
]


def forward_kinematics(bvh, position_channels: str = "auto"):
    """(world positions ``(F, J, 3)``, global rotations ``(F, J, 4)``) of every joint of a parsed file."""
    rotations, translations = local_transforms(bvh, position_channels)
    return forward_kinematics_np(bvh.parents, bvh.offsets, rotations, translations[:, 0], translations)


def _need(name: str) -> Path:
    p = DATA / name
    if not p.is_file():
        pytest.skip(f"{p} is missing: run `python -m training fetch`")
    return p


@pytest.mark.parametrize("name,joints,frames,frame_time", REAL)
def test_real_files(name, joints, frames, frame_time):
    b = read_bvh(_need(name))
    assert b.joint_count == joints
    assert b.frame_count == frames
    assert b.frame_time == pytest.approx(frame_time)
    assert b.motion.shape == (frames, sum(len(c) for c in b.channels))
    assert all(b.parents[j] < j for j in range(1, joints)) and b.parents[0] == -1


def test_real_file_details():
    lafan = read_bvh(_need("test.bvh"))
    assert lafan.names[:5] == ["Hips", "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToe"]
    assert lafan.channels[0] == ["Xposition", "Yposition", "Zposition", "Zrotation", "Yrotation", "Xrotation"]
    # LAFAN1's root OFFSET is its first frame: the position channels replace it ("auto" reads them absolute)
    pos, _ = forward_kinematics(lafan)
    np.testing.assert_allclose(pos[:, 0], lafan.motion[:, :3])
    rigify = read_bvh(_need("test3.bvh"), scale=UNIT_SCALES["m"])
    # the Rigify root writes channels about zero next to a 0.718 m OFFSET: relative (added)
    assert position_channels_relative(rigify, 0)
    assert forward_kinematics(rigify)[0][:, 0, 1].mean() == pytest.approx(71.8188 - 0.9525, abs=0.01)
    assert rigify.channels[rigify.index("shoulder.L")][3:] == ["Yrotation", "Xrotation", "Zrotation"]
    assert rigify.end_sites[rigify.index("face")] is not None
    # position channels on non-root joints, scaled like the offsets (metres -> cm)
    assert rigify.offsets[rigify.index("shin.L")][1] == pytest.approx(-32.9597)
    _, trans = local_transforms(rigify)
    j = rigify.index("shin.L")
    np.testing.assert_allclose(trans[:, j], rigify.motion[:, rigify.channel_start[j] : rigify.channel_start[j] + 3])
    cmu = read_bvh(_need("01_01.bvh"), scale=UNIT_SCALES["cmu"])
    assert cmu.fps == pytest.approx(120.0, rel=1e-4)
    assert UNIT_SCALES["cmu"] == pytest.approx(2.54 / 0.45)
    # a standing CMU subject: hips roughly a metre up
    assert 80 < forward_kinematics(cmu)[0][0, 0, 1] < 120


HAND = """HIERARCHY
ROOT A
{
  OFFSET 100 200 300
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT B
  {
    OFFSET 10 0 0
    CHANNELS 3 Zrotation Yrotation Xrotation
    JOINT C
    {
      OFFSET 0 5 0
      CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
      End Site
      {
        OFFSET 0 0 2
      }
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.05
1 2 3 90 0 0   0 90 0   0 7 0 0 0 0
1 2 3 90 90 0  0 0 0    0 5 0 0 0 0
"""


def test_fk_hand_worked():
    b = parse_bvh(HAND)
    assert b.names == ["A", "B", "C"] and list(b.parents) == [-1, 0, 1]
    np.testing.assert_allclose(b.end_sites[2], [0, 0, 2])
    assert b.end_sites[0] is None and b.fps == pytest.approx(20.0)
    pos, glob = forward_kinematics(b, position_channels="absolute")
    # frame 0: A at its position channels (not the OFFSET); R_A = Rz(90): B = A + (0, 10, 0);
    # G_B = Rz(90) Ry(90); C's position channels (0, 7, 0) replace its offset: Ry(90) keeps it, Rz(90) -> (-7, 0, 0)
    np.testing.assert_allclose(pos[0], [[1, 2, 3], [1, 12, 3], [-6, 12, 3]], atol=1e-12)
    # frame 1: R_A = Rz(90) Rx(90) (file order): (10, 0, 0) -> (0, 10, 0); (0, 5, 0) -> Rx: (0, 0, 5) -> Rz: (0, 0, 5)
    np.testing.assert_allclose(pos[1], [[1, 2, 3], [1, 12, 3], [1, 12, 8]], atol=1e-12)
    # the other order would put C at (-4, 12, 3): the product order matters
    s = math.sqrt(0.5)
    np.testing.assert_allclose(glob[1, 0], qmul_np([s, 0, 0, s], [s, s, 0, 0]), atol=1e-12)
    # scale multiplies offsets and position channels, not angles
    b2 = parse_bvh(HAND, scale=2.0)
    np.testing.assert_allclose(forward_kinematics(b2, "absolute")[0], 2 * pos, atol=1e-12)
    np.testing.assert_allclose(b2.end_sites[2], [0, 0, 4])


def test_position_channel_modes():
    b = parse_bvh(HAND)
    # auto: A's frame-0 channels (1, 2, 3) are closer to zero than to its OFFSET (100, 200, 300): relative, added
    # to the OFFSET; C's (0, 7, 0) are closer to its OFFSET (0, 5, 0): absolute, replacing it
    assert position_channels_relative(b, 0) and not position_channels_relative(b, 2)
    pos = forward_kinematics(b)[0]
    np.testing.assert_allclose(pos[0, 0], [101, 202, 303])
    np.testing.assert_allclose(pos[0, 2] - pos[0, 1], [-7, 0, 0], atol=1e-12)
    rel = forward_kinematics(b, "relative")[0]
    np.testing.assert_allclose(rel[0, 2] - rel[0, 1], [-12, 0, 0], atol=1e-12)  # (0, 5 + 7, 0) rotated by Rz(90)
    with pytest.raises(ValueError):
        forward_kinematics(b, "sideways")


def test_extra_frame_lines_are_ignored():
    b = parse_bvh(HAND.replace("Frames: 2", "Frames: 1"))
    assert b.frame_count == 1 and b.warnings and "ignored" in b.warnings[0]


def test_channel_subsets_and_root_without_positions():
    text = """HIERARCHY
ROOT Hips
{
  OFFSET 0 90 0
  CHANNELS 2 Yposition Yrotation
  JOINT Spine
  {
    OFFSET 0 10 0
    CHANNELS 1 Xrotation
    End Site
    {
      OFFSET 0 10 0
    }
  }
}
MOTION
Frames: 1
Frame Time: 0.0333333
95 90 90
"""
    b = parse_bvh(text)
    pos, _ = forward_kinematics(b)
    # root: x and z from the OFFSET, y from its channel
    np.testing.assert_allclose(pos[0, 0], [0, 95, 0])
    # Spine offset (0, 10, 0) rotated by Ry(90): unchanged
    np.testing.assert_allclose(pos[0, 1], [0, 105, 0], atol=1e-12)


@pytest.mark.parametrize("order", ["XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX", "ZX", "Y"])
def test_euler_matches_matrices(order):
    rng = np.random.default_rng(7)
    ang = rng.uniform(-180, 180, (20, len(order)))

    def rot(axis, deg):
        c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
        return {
            "X": np.array([[1, 0, 0], [0, c, -s], [0, s, c]]),
            "Y": np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]),
            "Z": np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]),
        }[axis]

    q = qfrom_euler_np(order, ang)
    v = rng.normal(size=3)
    for k in range(len(ang)):
        R = np.eye(3)
        for a, d in zip(order, ang[k]):
            R = R @ rot(a, d)  # file order = order of the product
        np.testing.assert_allclose(qrot_np(q[k], v), R @ v, atol=1e-12)


def test_errors_name_the_line():
    bad = HAND.replace("CHANNELS 3 Zrotation Yrotation Xrotation", "CHANNELS 3 Zrotation Yrotation Wrotation")
    with pytest.raises(BvhError) as e:
        parse_bvh(bad, file_name="bad.bvh")
    assert e.value.line == 9 and "Wrotation" in str(e.value) and "bad.bvh" in str(e.value)
    truncated = HAND.rsplit("\n", 2)[0] + "\n"
    with pytest.raises(BvhError, match="2 frames"):
        parse_bvh(truncated)
    with pytest.raises(BvhError, match="HIERARCHY"):
        parse_bvh("MOTION\n")
