"""Forward kinematics, torch and numpy, with the argument order of src/math/fk.ts ``forwardKinematics``.

``global_j = global_parent * local_j``, ``pos_j = pos_parent + qrot(global_parent, translation_j)``, where a
joint's translation is its rest offset (or its per-frame translation when ``translations`` is given); a root
(parent -1) takes its rotation as its global rotation and its position from ``root_positions``. Parents precede
their children (``parents[j] < j``). Lengths are in whatever unit the offsets are (cm everywhere in this package).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch

from .quaternion import _tensor, qmul, qrot

__all__ = ["forward_kinematics", "forward_kinematics_np", "rest_positions", "rest_positions_np"]


def forward_kinematics(
    parents: Sequence[int],
    offsets: torch.Tensor,
    rotations: torch.Tensor,
    root_positions: torch.Tensor,
    translations: torch.Tensor | None = None,
) -> tuple[torch.Tensor, torch.Tensor]:
    """World positions and rotations of every joint and frame.

    Args:
        parents: ``J`` parent indices, -1 for a root.
        offsets: ``(..., J, 3)`` rest offsets from each joint's parent (cm), the same for every frame; a root's
            row is not used.
        rotations: ``(..., F, J, 4)`` local unit quaternions (a root's: global).
        root_positions: ``(..., F, 3)`` world position of the root (cm).
        translations: optional ``(..., F, J, 3)`` per-frame translations (cm) used instead of ``offsets`` (a
            BVH joint with position channels); a root's row is not used.

    Returns:
        ``(positions (..., F, J, 3) cm, global rotations (..., F, J, 4))``.
    """
    bones = offsets.unsqueeze(-3) if translations is None else translations  # (..., 1 or F, J, 3)
    frame_shape = rotations.shape[:-2]
    pos: list[torch.Tensor] = []
    glob: list[torch.Tensor] = []
    for j, p in enumerate(int(p) for p in parents):
        if p < 0:
            pos.append(root_positions.expand(frame_shape + (3,)))
            glob.append(rotations[..., j, :])
            continue
        if p >= j:
            raise ValueError(f"forward_kinematics: joint {j}'s parent {p} does not precede it")
        pos.append(pos[p] + qrot(glob[p], bones[..., j, :]))
        glob.append(qmul(glob[p], rotations[..., j, :]))
    return torch.stack(pos, dim=-2), torch.stack(glob, dim=-2)


def forward_kinematics_np(parents, offsets, rotations, root_positions, translations=None) -> tuple[np.ndarray, np.ndarray]:
    """:func:`forward_kinematics` on numpy arrays, computed in float64 whatever the input dtype (the evaluation's
    and the BVH check's precision): ``(positions (..., F, J, 3) cm, global rotations (..., F, J, 4))``."""

    def f64(a):
        return _tensor(np.asarray(a, dtype=np.float64))

    pos, glob = forward_kinematics(
        parents, f64(offsets), f64(rotations), f64(root_positions), None if translations is None else f64(translations)
    )
    return pos.numpy(), glob.numpy()


def rest_positions(parents: Sequence[int], offsets: torch.Tensor) -> torch.Tensor:
    """Joint positions in the rest pose (identity rotations, roots at the origin): offsets ``(..., J, 3)`` cm ->
    ``(..., J, 3)`` cm (src/math/fk.ts ``restPositions``)."""
    pos: list[torch.Tensor] = []
    for j, p in enumerate(int(p) for p in parents):
        pos.append(torch.zeros_like(offsets[..., j, :]) if p < 0 else pos[p] + offsets[..., j, :])
    return torch.stack(pos, dim=-2)


def rest_positions_np(parents, offsets) -> np.ndarray:
    """:func:`rest_positions` on numpy arrays: ``(..., J, 3)`` cm -> ``(..., J, 3)`` cm."""
    return rest_positions(parents, _tensor(offsets)).numpy()
