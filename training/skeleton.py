"""Tables of the canonical 22-joint skeleton (the contract's: training/contract.py): children, T-pose bone
directions, twist axes, bone lengths.

Conventions (docs/ARCHITECTURE.md): centimetres, Y up, the character faces +Z, its left is +X. Forward
kinematics and heights are in training/geometry/.
"""

from __future__ import annotations

import torch

from .contract import CANONICAL, CANONICAL_PATH, HEIGHT_JOINTS, JOINTS, NUM_JOINTS, PARENTS

__all__ = [
    "CANONICAL_PATH",
    "CANONICAL",
    "JOINTS",
    "PARENTS",
    "NUM_JOINTS",
    "HEIGHT_JOINTS",
    "BONE_DIRECTIONS",
    "TWIST_AXES",
    "children",
    "bone_lengths",
]

assert NUM_JOINTS == 22 and PARENTS[0] == -1
assert all(0 <= PARENTS[j] < j for j in range(1, NUM_JOINTS)), "parents must precede children"


def children(j: int) -> list[int]:
    """Children of joint j in joint order."""
    return [c for c in range(NUM_JOINTS) if PARENTS[c] == j]


# Canonical T-pose direction of each joint's offset from its parent, (J, 3) unit vectors (root row zero).
BONE_DIRECTIONS: torch.Tensor = torch.tensor(
    [d if d is not None else [0.0, 0.0, 0.0] for d in CANONICAL["boneDirections"]], dtype=torch.float32
)


def _twist_axes() -> torch.Tensor:
    """The bone axis of each joint's own segment in its (canonical T-pose) local frame, ``(J, 3)``.

    A joint with children: the direction of its first child's offset (Spine2 -> Neck). A leaf: its
    ``leafDirections`` entry. The root's row is zero (its rotation is global and has no twist limit).
    """
    axes = torch.zeros(NUM_JOINTS, 3)
    leaf = CANONICAL.get("leafDirections", {})
    for j in range(1, NUM_JOINTS):
        ch = children(j)
        if ch:
            axes[j] = BONE_DIRECTIONS[ch[0]]
        elif JOINTS[j] in leaf:
            axes[j] = torch.tensor(leaf[JOINTS[j]], dtype=torch.float32)
        else:
            axes[j] = BONE_DIRECTIONS[j]
    n = axes.norm(dim=-1, keepdim=True)
    return torch.where(n > 0, axes / n.clamp_min(1e-12), axes)


TWIST_AXES: torch.Tensor = _twist_axes()


def bone_lengths(offsets: torch.Tensor) -> torch.Tensor:
    """Lengths of the non-root offsets. ``(..., J, 3)`` -> ``(..., J - 1)`` (cm)."""
    return offsets[..., 1:, :].norm(dim=-1)
