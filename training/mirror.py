"""Mirroring canonical motion across the body's sagittal plane (x -> -x in the canonical frame), numpy.

The left/right map is the contract's (contract/canonical.json ``mirror``, ``contract.MIRROR_JOINTS``); the
TypeScript twin is src/skeleton/mirror.ts (tests/fixtures/shared_vectors.json pins both).

With the reflection ``M = diag(-1, 1, 1)``, a motion's mirror image has world positions ``p'[m(j)] = M p[j]``
(``m`` the left/right map). FK gives exactly that when
- each joint takes its mirror joint's local rotation conjugated by M: ``R' = M R M``, which for a quaternion
  ``(w, x, y, z)`` is ``(w, x, -y, -z)`` (the rotation axis is a pseudo-vector: its x is kept, y and z flip);
- the skeleton's offsets are swapped and reflected: ``o'[m(j)] = M o[j]``;
- the root position (and any point, e.g. the features' origin) has its x negated.
Mirroring twice is the identity. Used by the mirror augmentation (training/data.py ``data.mirror_prob``).
"""

from __future__ import annotations

import numpy as np

from .contract import FOOT_JOINTS, JOINTS, MIRROR_JOINTS

__all__ = ["MIRROR_JOINTS", "FOOT_MIRROR", "mirror_rotations", "mirror_points", "mirror_offsets", "mirror_motion",
           "mirror_contacts"]

#: The foot contact columns (LeftFoot, LeftToeBase, RightFoot, RightToeBase) in their mirrored order.
FOOT_MIRROR: list[int] = [FOOT_JOINTS.index(JOINTS[MIRROR_JOINTS[JOINTS.index(n)]]) for n in FOOT_JOINTS]
_QSIGN = np.array([1.0, 1.0, -1.0, -1.0])
_XSIGN = np.array([-1.0, 1.0, 1.0])


def _joints_last(a: np.ndarray, width: int, what: str) -> np.ndarray:
    a = np.asarray(a)
    if a.ndim < 2 or a.shape[-2:] != (len(JOINTS), width):
        raise ValueError(f"{what}: expected (..., {len(JOINTS)}, {width}), got {a.shape}")
    return a


def mirror_rotations(rotations) -> np.ndarray:
    """Local rotations ``(..., 22, 4)`` (w, x, y, z; the root's global) -> the mirrored motion's, same shape and
    dtype: joint j takes joint ``MIRROR_JOINTS[j]``'s quaternion with y and z negated."""
    r = _joints_last(rotations, 4, "mirror_rotations")
    return (r[..., MIRROR_JOINTS, :] * _QSIGN.astype(r.dtype)).astype(r.dtype)


def mirror_points(points) -> np.ndarray:
    """Points ``(..., 3)`` (root positions, the features' origin) with x negated."""
    p = np.asarray(points)
    if p.shape[-1:] != (3,):
        raise ValueError(f"mirror_points: expected (..., 3), got {p.shape}")
    return (p * _XSIGN.astype(p.dtype)).astype(p.dtype)


def mirror_offsets(offsets) -> np.ndarray:
    """The mirrored skeleton: rest offsets ``(..., 22, 3)`` cm swapped left/right and x negated."""
    o = _joints_last(offsets, 3, "mirror_offsets")
    return mirror_points(o[..., MIRROR_JOINTS, :])


def mirror_motion(rotations, root, offsets) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A canonical clip mirrored: (rotations ``(F, 22, 4)``, root ``(F, 3)`` cm, offsets ``(22, 3)`` cm) -> the
    same three mirrored; FK of the result is the reflected FK of the input with the joints swapped."""
    return mirror_rotations(rotations), mirror_points(root), mirror_offsets(offsets)


def mirror_contacts(contacts) -> np.ndarray:
    """Foot contacts ``(..., 4)`` (LeftFoot, LeftToeBase, RightFoot, RightToeBase) of the mirrored motion."""
    c = np.asarray(contacts)
    if c.shape[-1:] != (len(FOOT_JOINTS),):
        raise ValueError(f"mirror_contacts: expected (..., {len(FOOT_JOINTS)}), got {c.shape}")
    return c[..., FOOT_MIRROR]
