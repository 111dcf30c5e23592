"""Body height and hip height of canonical skeletons (src/skeleton/height.ts), and the root length scale.

- ``height(offsets)`` H(s): the sum of the rest offset lengths of the contract's ``heightJoints`` (Spine,
  Spine1, Spine2, Neck, Head, LeftLeg, LeftFoot, LeftToeBase), cm.
- ``hip_height(offsets)``: in the rest pose (identity rotations), ``y(Hips) - min y(LeftFoot, LeftToeBase,
  RightFoot, RightToeBase)``, cm.
- ``root_scale(offsets, root_norm)`` L(s): the length the network's root channels are measured in, the hip
  height (``"hip"``) or H (``"height"``); model.json records the choice as ``rootNormalisation``.

Offsets are canonical: ``(..., 22, 3)`` cm in the contract's joint order (the root row is not used).
"""

from __future__ import annotations

import numpy as np
import torch

from ..contract import FOOT_JOINTS, HEIGHT_JOINTS, JOINTS, PARENTS
from .fk import rest_positions
from .quaternion import _tensor

__all__ = [
    "HEIGHT_INDICES", "FOOT_INDICES", "ROOT_NORMS",
    "height", "hip_height", "root_scale", "height_np", "hip_height_np", "root_scale_np",
]

#: Canonical indices of the height joints, and of the four foot and toe joints (contact order).
HEIGHT_INDICES: list[int] = [JOINTS.index(n) for n in HEIGHT_JOINTS]
FOOT_INDICES: list[int] = [JOINTS.index(n) for n in FOOT_JOINTS]
#: The root length scales ``model.root_norm`` may name.
ROOT_NORMS = ("hip", "height")


def height(offsets: torch.Tensor) -> torch.Tensor:
    """H(s): offsets ``(..., 22, 3)`` cm -> ``(...)`` cm."""
    return offsets[..., HEIGHT_INDICES, :].norm(dim=-1).sum(-1)


def hip_height(offsets: torch.Tensor) -> torch.Tensor:
    """Rest-pose ``y(Hips) - min y(feet and toes)``: offsets ``(..., 22, 3)`` cm -> ``(...)`` cm."""
    pos = rest_positions(PARENTS, offsets)
    return pos[..., 0, 1] - pos[..., FOOT_INDICES, 1].min(dim=-1).values


def root_scale(offsets: torch.Tensor, root_norm: str = "height") -> torch.Tensor:
    """L(s): offsets ``(..., 22, 3)`` cm -> ``(...)`` cm, ``hip_height`` for ``"hip"``, ``height`` for ``"height"``."""
    if root_norm == "hip":
        return hip_height(offsets)
    if root_norm == "height":
        return height(offsets)
    raise ValueError(f"model.root_norm must be one of {ROOT_NORMS}, got {root_norm!r}")


def _f64(offsets) -> torch.Tensor:
    return _tensor(np.asarray(offsets, dtype=np.float64))


def height_np(offsets) -> float:
    """:func:`height` of one skeleton given as a numpy array ``(22, 3)`` cm, in float64 -> cm."""
    return float(height(_f64(offsets)))


def hip_height_np(offsets) -> float:
    """:func:`hip_height` of one skeleton given as a numpy array ``(22, 3)`` cm, in float64 -> cm."""
    return float(hip_height(_f64(offsets)))


def root_scale_np(offsets, root_norm: str = "height") -> float:
    """:func:`root_scale` of one skeleton given as a numpy array ``(22, 3)`` cm, in float64 -> cm."""
    return float(root_scale(_f64(offsets), root_norm))
