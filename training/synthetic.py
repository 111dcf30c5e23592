"""Synthetic canonical skeletons and clips for tests and fixtures (no data files needed).

``BONE_LENGTHS_CM`` is the one table of synthetic bone lengths: the tests, tests/fixtures/make_shared_vectors.py
and tests/fixtures/make_tiny_model.py all build their skeletons from it.
"""

from __future__ import annotations

import math
import os

import numpy as np
import torch

from .contract import JOINTS
from .geometry.height import hip_height
from .geometry.quaternion import qmul_np, qnormalize_np, standardize_quaternion_np
from .skeleton import BONE_DIRECTIONS

__all__ = ["BONE_LENGTHS_CM", "make_synthetic_skeleton", "make_synthetic_clip", "write_synthetic_dataset"]

#: Length (cm) of each non-root joint's offset from its parent: a plausible adult of about 170 cm (H = 160 cm,
#: hip height 44 + 42 + 15 x 0.447 = 92.7 cm along the canonical directions).
BONE_LENGTHS_CM: dict[str, float] = {
    "Spine": 10.0, "Spine1": 11.0, "Spine2": 12.0, "Neck": 15.0, "Head": 11.0,
    "LeftUpLeg": 9.0, "LeftLeg": 44.0, "LeftFoot": 42.0, "LeftToeBase": 15.0,
    "RightUpLeg": 9.0, "RightLeg": 44.0, "RightFoot": 42.0, "RightToeBase": 15.0,
    "LeftShoulder": 13.0, "LeftArm": 12.0, "LeftForeArm": 28.0, "LeftHand": 25.0,
    "RightShoulder": 13.0, "RightArm": 12.0, "RightForeArm": 28.0, "RightHand": 25.0,
}  # fmt: skip


def make_synthetic_skeleton(scale: float = 1.0) -> np.ndarray:
    """The canonical T-pose skeleton of ``BONE_LENGTHS_CM`` times ``scale``: offsets ``(22, 3)`` float32 cm along
    the canonical bone directions (root row zero)."""
    off = np.zeros((len(JOINTS), 3), np.float32)
    for j, n in enumerate(JOINTS[1:], start=1):
        off[j] = BONE_DIRECTIONS[j].numpy() * BONE_LENGTHS_CM[n]
    return off * np.float32(scale)


def make_synthetic_clip(frames: int = 300, seed: int = 0, offsets: np.ndarray | None = None, fps: float = 30.0):
    """Random smooth motion: per-joint rotations from sums of slow sinusoids (about 0.4 rad), a slowly turning
    root that walks forward at the hip height with a small vertical bob.

    ``offsets`` ``(22, 3)`` cm (default: ``make_synthetic_skeleton`` scaled by a random factor in [0.85, 1.15])
    -> ``(rotations (F, 22, 4) float32 w >= 0, root (F, 3) float32 cm, offsets (22, 3) float32 cm)``.
    """
    rng = np.random.default_rng(seed)
    if offsets is None:
        offsets = make_synthetic_skeleton(float(rng.uniform(0.85, 1.15)))
    t = np.arange(frames) / fps
    J = len(JOINTS)
    aa = np.zeros((frames, J, 3))
    for _ in range(3):
        freq = rng.uniform(0.2, 1.5, size=(J, 3))
        phase = rng.uniform(0, 2 * math.pi, size=(J, 3))
        amp = rng.uniform(0.05, 0.25, size=(J, 3))
        aa += amp * np.sin(2 * math.pi * freq * t[:, None, None] + phase)
    yaw = 0.4 * np.sin(2 * math.pi * 0.05 * t + rng.uniform(0, 6.28)) + rng.uniform(-math.pi, math.pi)
    aa[:, 0] *= 0.3
    angle = np.linalg.norm(aa, axis=-1, keepdims=True)
    axis = aa / np.maximum(angle, 1e-9)
    q = np.concatenate((np.cos(angle / 2), np.sin(angle / 2) * axis), -1)
    qy = np.stack((np.cos(yaw / 2), np.zeros_like(yaw), np.sin(yaw / 2), np.zeros_like(yaw)), -1)
    q[:, 0] = qmul_np(qy, q[:, 0])
    q = standardize_quaternion_np(qnormalize_np(q)).astype(np.float32)
    speed = rng.uniform(30.0, 120.0)  # cm/s
    step = np.stack((np.sin(yaw), np.zeros_like(yaw), np.cos(yaw)), -1) * speed / fps
    root = np.cumsum(step, 0)
    hh = float(hip_height(torch.from_numpy(offsets)))
    root[:, 1] = hh + 2.0 * np.sin(2 * math.pi * 1.8 * t)
    root[:, 0] += rng.uniform(-100, 100)
    root[:, 2] += rng.uniform(-100, 100)
    return q, root.astype(np.float32), np.asarray(offsets, np.float32)


def write_synthetic_dataset(out_dir: str, sources=("synth_a.bvh", "synth_b.bvh"), frames: int = 300, seed: int = 0, fps: float = 30.0):
    """Write synthetic clips in the prepared-data format (``<stem>.npz``, docs/ARCHITECTURE.md), one per source
    name, ``frames`` frames at ``fps``, into ``out_dir``; returns the paths."""
    os.makedirs(out_dir, exist_ok=True)
    paths = []
    for i, src in enumerate(sources):
        rot, root, off = make_synthetic_clip(frames, seed + i, fps=fps)
        p = os.path.join(out_dir, os.path.splitext(os.path.basename(src))[0] + ".npz")
        np.savez(p, rotations=rot, root=root, offsets=off, fps=np.float32(fps), source=np.str_(src))
        paths.append(p)
    return paths
