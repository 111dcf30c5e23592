"""The canonical 22-joint skeleton (the contract's: training/contract.py) and torch forward kinematics.

Conventions (docs/ARCHITECTURE.md): centimetres, Y up, the character faces +Z, its left is +X.
``global_j = global_parent * local_j``, ``pos_j = pos_parent + rotate(global_parent, offset_j)``; the root's
rotation is global and its position is given per frame.
"""

from __future__ import annotations

import torch

from .contract import CANONICAL, CANONICAL_PATH, FOOT_JOINTS, HEIGHT_JOINTS, JOINTS, NUM_JOINTS, PARENTS
from .quaternion import qmul, qrot

__all__ = [
    "CANONICAL_PATH",
    "CANONICAL",
    "JOINTS",
    "PARENTS",
    "NUM_JOINTS",
    "HEIGHT_JOINTS",
    "HEIGHT_INDICES",
    "FOOT_INDICES",
    "BONE_DIRECTIONS",
    "TWIST_AXES",
    "children",
    "forward_kinematics",
    "height",
    "hip_height",
    "bone_lengths",
    "rest_positions",
]

HEIGHT_INDICES: list[int] = [JOINTS.index(n) for n in HEIGHT_JOINTS]
FOOT_INDICES: list[int] = [JOINTS.index(n) for n in FOOT_JOINTS]

assert NUM_JOINTS == 22 and PARENTS[0] == -1
assert all(0 <= PARENTS[j] < j for j in range(1, NUM_JOINTS)), "parents must precede children"


def children(j: int) -> list[int]:
    """Children of joint j in joint order."""
    return [c for c in range(NUM_JOINTS) if PARENTS[c] == j]


# Canonical T-pose direction of each joint's offset from its parent ([J, 3], root row zero).
BONE_DIRECTIONS: torch.Tensor = torch.tensor(
    [d if d is not None else [0.0, 0.0, 0.0] for d in CANONICAL["boneDirections"]], dtype=torch.float32
)


def _twist_axes() -> torch.Tensor:
    """The bone axis of each joint's own segment in its (canonical T-pose) local frame, ``[J, 3]``.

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


def forward_kinematics(
    rotations: torch.Tensor, offsets: torch.Tensor, root: torch.Tensor | None = None
) -> tuple[torch.Tensor, torch.Tensor]:
    """Batched FK.

    rotations ``[..., T, J, 4]`` local unit quaternions (root: global);
    offsets ``[..., J, 3]`` (or ``[J, 3]``) rest offsets in cm, broadcast over T;
    root ``[..., T, 3]`` world root positions (None: the root stays at the origin).
    Returns (positions ``[..., T, J, 3]``, global rotations ``[..., T, J, 4]``).
    """
    J = rotations.shape[-2]
    off = offsets.unsqueeze(-3)  # [..., 1, J, 3]
    glob: list[torch.Tensor] = [rotations[..., 0, :]]
    if root is None:
        pos: list[torch.Tensor] = [torch.zeros_like(rotations[..., 0, :3])]
    else:
        pos = [root.expand(rotations.shape[:-2] + (3,))]
    for j in range(1, J):
        p = PARENTS[j]
        pos.append(pos[p] + qrot(glob[p], off[..., j, :]))
        glob.append(qmul(glob[p], rotations[..., j, :]))
    return torch.stack(pos, dim=-2), torch.stack(glob, dim=-2)


def height(offsets: torch.Tensor) -> torch.Tensor:
    """H(s): sum of the offset lengths of the height joints. offsets ``[..., J, 3]`` -> ``[...]`` (cm)."""
    return offsets[..., HEIGHT_INDICES, :].norm(dim=-1).sum(-1)


def rest_positions(offsets: torch.Tensor) -> torch.Tensor:
    """Joint positions in the rest pose (identity rotations, root at the origin). ``[..., J, 3]`` -> same."""
    pos = [torch.zeros_like(offsets[..., 0, :])]
    for j in range(1, offsets.shape[-2]):
        pos.append(pos[PARENTS[j]] + offsets[..., j, :])
    return torch.stack(pos, dim=-2)


def hip_height(offsets: torch.Tensor) -> torch.Tensor:
    """Rest-pose ``y(Hips) - min y(feet and toes)``. offsets ``[..., J, 3]`` -> ``[...]`` (cm)."""
    pos = rest_positions(offsets)
    return pos[..., 0, 1] - pos[..., FOOT_INDICES, 1].min(dim=-1).values


def bone_lengths(offsets: torch.Tensor) -> torch.Tensor:
    """Lengths of the non-root offsets. ``[..., J, 3]`` -> ``[..., J - 1]`` (cm)."""
    return offsets[..., 1:, :].norm(dim=-1)
