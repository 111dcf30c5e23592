"""Quaternions: torch functions, and their numpy versions (``*_np``).

Conventions (the project's, docs/ARCHITECTURE.md, the same as src/math/quat.ts):
- a quaternion is ``(w, x, y, z)``, a tensor or array of shape ``(..., 4)``; a vector has shape ``(..., 3)``;
  every function broadcasts over the leading dimensions;
- the product is Hamilton's: ``qmul(a, b)`` is the rotation "first b, then a"
  (``qrot(qmul(a, b), v) == qrot(a, qrot(b, v))``); rotations are active and act on column vectors;
- rotations are unit quaternions unless a docstring says otherwise; angles are in radians (Euler angles of BVH
  channels in degrees);
- q and -q are the same rotation; the one standard form is w >= 0 (``standardize_quaternion``, as pytorch3d's).

The numpy functions are the torch ones applied to numpy arrays (as QuaterNet's common/quaternion.py does), so
each formula is written once; they keep the dtype of their inputs (float32 in, float32 out). Two functions
exist in numpy only, because only numpy data use them: ``qfrom_euler_np`` (reading BVH channels) and
``qslerp_np`` (resampling prepared clips); they use numpy's cos/sin/arccos, whose last bits differ from torch's,
so that prepared clips stay what they were.
"""

from __future__ import annotations

import math

import numpy as np
import torch

__all__ = [
    "qmul",
    "qconj",
    "qinv",
    "qrot",
    "qnormalize",
    "qidentity",
    "standardize_quaternion",
    "qfrom_axis_angle",
    "qangle",
    "qtwist_angle",
    "qyaw",
    "qfrom_yaw",
    "wrap_angle",
    "qmul_np",
    "qconj_np",
    "qrot_np",
    "qnormalize_np",
    "standardize_quaternion_np",
    "qfrom_euler_np",
    "qslerp_np",
]


# --------------------------------------------------------------------------------------------------- torch


def qmul(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Hamilton product. a ``(..., 4)``, b ``(..., 4)`` (broadcast) -> ``(..., 4)``."""
    aw, ax, ay, az = a.unbind(-1)
    bw, bx, by, bz = b.unbind(-1)
    return torch.stack(
        (
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ),
        dim=-1,
    )


def qconj(q: torch.Tensor) -> torch.Tensor:
    """Conjugate ``(..., 4)`` -> ``(..., 4)`` (the inverse of a unit quaternion)."""
    return q * q.new_tensor([1.0, -1.0, -1.0, -1.0])


def qinv(q: torch.Tensor, eps: float = 1e-12) -> torch.Tensor:
    """Inverse of any non-zero quaternion ``(..., 4)`` -> ``(..., 4)``."""
    return qconj(q) / (q * q).sum(-1, keepdim=True).clamp_min(eps)


def qrot(q: torch.Tensor, v: torch.Tensor) -> torch.Tensor:
    """Rotate vectors by unit quaternions (``q v q*``). q ``(..., 4)``, v ``(..., 3)`` (broadcast) -> ``(..., 3)``.

    ``t = 2 u x v``, ``v' = v + w t + u x t`` with ``u = (x, y, z)``: the formula of src/math/quat.ts ``qrotAt``,
    term by term, so float64 results agree with the TypeScript's to the last bit.
    """
    w = q[..., :1]
    u = q[..., 1:]
    t = 2.0 * _cross(u, v)
    return v + w * t + _cross(u, t)


def _cross(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Cross product with broadcasting over leading dims, ``(..., 3)`` x ``(..., 3)`` -> ``(..., 3)``."""
    ax, ay, az = a.unbind(-1)
    bx, by, bz = b.unbind(-1)
    return torch.stack((ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx), dim=-1)


def qnormalize(q: torch.Tensor, eps: float = 1e-8) -> torch.Tensor:
    """Normalise ``(..., 4)`` to unit norm (the norm is clamped to ``eps``: a zero quaternion stays zero)."""
    return q / q.norm(dim=-1, keepdim=True).clamp_min(eps)


def qidentity(*shape: int, dtype=torch.float32, device=None) -> torch.Tensor:
    """Identity quaternions of shape ``(*shape, 4)``."""
    q = torch.zeros(*shape, 4, dtype=dtype, device=device)
    q[..., 0] = 1.0
    return q


def standardize_quaternion(q: torch.Tensor) -> torch.Tensor:
    """The same rotations in the standard form w >= 0 (q -> -q where w < 0). ``(..., 4)`` -> ``(..., 4)``.

    A w of exactly 0 (or -0) is left as it is. Differentiable: the gradient flows through the chosen sign.
    """
    return torch.where(q[..., :1] < 0, -q, q)


def qfrom_axis_angle(axis: torch.Tensor, angle: torch.Tensor) -> torch.Tensor:
    """axis ``(..., 3)`` (any length > 0), angle ``(...)`` radians -> unit quaternion ``(..., 4)``."""
    axis = axis / axis.norm(dim=-1, keepdim=True).clamp_min(1e-12)
    half = 0.5 * angle
    return torch.cat((torch.cos(half)[..., None], torch.sin(half)[..., None] * axis), dim=-1)


def qangle(q: torch.Tensor, eps: float = 1e-7) -> torch.Tensor:
    """Rotation angle in [0, pi] radians of unit quaternions ``(..., 4)`` -> ``(...)``."""
    v = q[..., 1:].norm(dim=-1)
    return 2.0 * _safe_atan2(v, q[..., 0].abs(), eps)


def _safe_atan2(y: torch.Tensor, x: torch.Tensor, eps: float) -> torch.Tensor:
    """atan2 with a finite gradient at (0, 0): x is nudged by eps where both are (near) zero."""
    small = (y.abs() < eps) & (x.abs() < eps)
    x = torch.where(small, x + eps, x)
    return torch.atan2(y, x)


def qtwist_angle(q: torch.Tensor, axis: torch.Tensor, eps: float = 1e-7) -> torch.Tensor:
    """Twist angle (swing-twist decomposition, ``q = swing * twist``) of ``q`` about ``axis``.

    q ``(..., 4)`` unit, axis ``(..., 3)`` unit (in the frame the rotation is applied in, i.e. the joint's rest
    frame; broadcast) -> ``(...)`` the unsigned twist angle in [0, pi] radians. The twist is
    ``normalize(w, (v . a) a)``; its angle is ``2 atan2(|v . a|, |w|)``.
    """
    proj = (q[..., 1:] * axis).sum(-1)
    return 2.0 * _safe_atan2(proj.abs(), q[..., 0].abs(), eps)


def qyaw(q: torch.Tensor, forward=(0.0, 0.0, 1.0)) -> torch.Tensor:
    """Heading (yaw about +Y) of rotations ``(..., 4)`` -> ``(...)`` radians in (-pi, pi].

    The heading is the direction the rotated ``forward`` axis (the canonical character faces +Z) points
    in the horizontal plane: ``atan2(f_x, f_z)``. A pure rotation by angle a about +Y has yaw a.
    """
    f = qrot(q, q.new_tensor(forward).expand(q.shape[:-1] + (3,)))
    return torch.atan2(f[..., 0], f[..., 2])


def qfrom_yaw(yaw: torch.Tensor) -> torch.Tensor:
    """Rotation about +Y by ``yaw`` radians ``(...)`` -> ``(..., 4)``."""
    half = 0.5 * yaw
    z = torch.zeros_like(half)
    return torch.stack((torch.cos(half), z, torch.sin(half), z), dim=-1)


def wrap_angle(a: torch.Tensor) -> torch.Tensor:
    """Wrap angles (radians) to (-pi, pi]: ``a - 2 pi ceil((a - pi) / (2 pi))``; pi stays pi, -pi becomes pi."""
    two_pi = 2.0 * math.pi
    return a - two_pi * torch.ceil((a - math.pi) / two_pi).detach()


# --------------------------------------------------------------------------------------------------- numpy


def _tensor(a) -> torch.Tensor:
    """A numpy array (or nested list) as a CPU tensor of the same float dtype (integers become float64)."""
    a = np.asarray(a)
    if a.dtype.kind != "f":
        a = a.astype(np.float64)
    return torch.from_numpy(np.require(a, requirements=("C", "W")))


def qmul_np(a, b) -> np.ndarray:
    """:func:`qmul` on numpy arrays: a ``(..., 4)``, b ``(..., 4)`` (broadcast) -> ``(..., 4)``."""
    return qmul(_tensor(a), _tensor(b)).numpy()


def qconj_np(q) -> np.ndarray:
    """:func:`qconj` on numpy arrays: ``(..., 4)`` -> ``(..., 4)``."""
    return qconj(_tensor(q)).numpy()


def qrot_np(q, v) -> np.ndarray:
    """:func:`qrot` on numpy arrays: q ``(..., 4)``, v ``(..., 3)`` (broadcast) -> ``(..., 3)``."""
    return qrot(_tensor(q), _tensor(v)).numpy()


def qnormalize_np(q, eps: float = 1e-8) -> np.ndarray:
    """:func:`qnormalize` on numpy arrays: ``(..., 4)`` -> ``(..., 4)``."""
    return qnormalize(_tensor(q), eps).numpy()


def standardize_quaternion_np(q) -> np.ndarray:
    """:func:`standardize_quaternion` on numpy arrays: ``(..., 4)`` -> ``(..., 4)`` with w >= 0."""
    return standardize_quaternion(_tensor(q)).numpy()


def qfrom_euler_np(order: str, angles_deg) -> np.ndarray:
    """Quaternions of Euler angles ``(..., len(order))`` in degrees -> ``(..., 4)`` float64.

    ``order`` lists the axes in the order of the product: ``"ZYX"`` means ``R = Rz(a0) Ry(a1) Rx(a2)`` (a BVH
    joint's rotation channels in file order).
    """
    angles = np.asarray(angles_deg, dtype=np.float64)
    q = np.zeros(angles.shape[:-1] + (4,))
    q[..., 0] = 1.0
    for k, axis in enumerate(order.upper()):
        half = np.deg2rad(angles[..., k]) / 2.0
        r = np.zeros(angles.shape[:-1] + (4,))
        r[..., 0] = np.cos(half)
        r[..., 1 + "XYZ".index(axis)] = np.sin(half)
        q = qmul_np(q, r)
    return q


def qslerp_np(a, b, t) -> np.ndarray:
    """Shortest-path slerp from a to b at t: a, b ``(..., 4)``, t in [0, 1] (a number, or an array over a's
    leading axes, e.g. ``(K, 1)`` for ``(K, J, 4)``) -> ``(..., 4)`` float64.

    As src/math/quat.ts ``qslerpAt``: b is flipped to a's hemisphere; above a dot product of 0.9995 the
    interpolation is linear, then normalised.
    """
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    t = np.asarray(t, dtype=np.float64)
    d = np.sum(a * b, axis=-1, keepdims=True)
    b = np.where(d < 0, -b, b)
    d = np.abs(d)
    if t.ndim < a.ndim:
        t = t.reshape(t.shape + (1,) * (a.ndim - t.ndim))
    th = np.arccos(np.clip(d, -1.0, 1.0))
    sn = np.sin(th)
    lin = d > 0.9995
    safe = np.where(lin, 1.0, sn)
    s0 = np.where(lin, 1.0 - t, np.sin((1.0 - t) * th) / safe)
    s1 = np.where(lin, t, np.sin(t * th) / safe)
    q = s0 * a + s1 * b
    n = np.linalg.norm(q, axis=-1, keepdims=True)
    return q / np.where(n > 0, n, 1.0)
