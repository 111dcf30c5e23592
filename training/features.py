"""Network input features and output decoding (the ONNX contract of docs/ARCHITECTURE.md), torch, batched.

Per frame, 223 input channels in this order:
  p (66): ``inv(G_root) * (pos_j - pos_root)`` for the 22 joints (joint-major xyz, cm, source skeleton);
  q (88): local quaternions (root: global), w >= 0 per joint and frame;
  r (3):  ``(x - x0, y, z - z0) / L(source)`` with (x0, z0) the clip's first-frame root;
  s (66): the target's canonical offsets (root row zero), cm, the same for every frame.
Outputs per frame (91): q^B (88, raw; normalised per joint after the network), r^B (3, in L(target)).
World root of the result: ``r^B * L(target) + (x0, 0, z0)``.

``L`` is the root length scale, chosen by the config's ``model.root_norm``: ``"hip"`` (the rest hip height,
leg length: a project departure from the paper, issue 11) or ``"height"`` (the body height H of Eq. 11-12, as
in the paper and in every model before issue 11). model.json records it as ``rootNormalisation``.

Self reference (``model.self_reference``, issue 19): the reference target of a source is the source's own
canonical offsets scaled to the target's size, ``offsets_source * L(target) / L(source)``
(``reference_offsets``, with the same L as r); ``with_target`` puts it in place of the s block.
"""

from __future__ import annotations

import torch

from .normalisation import (  # noqa: F401  (re-exported: the normalisation rule lives with the features)
    CLIP_BLOCKS,
    CLIP_LIMIT,
    INPUT_BLOCKS,
    OUTPUT_BLOCKS,
    STD_FLOOR_FRACTION,
    STD_TYPICAL_MIN,
    clip_limits,
    floor_std,
    raw_std,
)
from .contract import NUM_JOINTS, PARENTS
from .geometry.fk import forward_kinematics
from .geometry.height import root_scale
from .geometry.quaternion import qconj, qnormalize, qrot, standardize_quaternion

__all__ = [
    "INPUT_BLOCKS",
    "OUTPUT_BLOCKS",
    "NUM_INPUT",
    "NUM_OUTPUT",
    "SLICES",
    "origin_of",
    "local_positions",
    "build_features",
    "features_from_positions",
    "normalise",
    "denormalise",
    "edge_pad",
    "split_outputs",
    "reference_offsets",
    "with_target",
    "decode_outputs",
    "compute_normalisation",
    "STD_FLOOR_FRACTION",
    "STD_TYPICAL_MIN",
    "CLIP_LIMIT",
    "CLIP_BLOCKS",
    "raw_std",
    "floor_std",
    "clip_limits",
]

J = NUM_JOINTS
NUM_INPUT = sum(n for _, n in INPUT_BLOCKS)  # 223
NUM_OUTPUT = sum(n for _, n in OUTPUT_BLOCKS)  # 91


def _slices(blocks):
    out, o = {}, 0
    for name, n in blocks:
        out[name] = slice(o, o + n)
        o += n
    return out


SLICES = _slices(INPUT_BLOCKS)  # input channel ranges: p 0:66, q 66:154, r 154:157, s 157:223
OUT_SLICES = _slices(OUTPUT_BLOCKS)  # output channel ranges: q 0:88, r 88:91


def origin_of(root: torch.Tensor) -> torch.Tensor:
    """The feature origin ``(x0, 0, z0)`` from a clip's root trajectory ``(..., T, 3)`` -> ``(..., 3)``."""
    o = root[..., 0, :].clone()
    o[..., 1] = 0.0
    return o


def local_positions(positions: torch.Tensor, root_rotation: torch.Tensor) -> torch.Tensor:
    """``inv(G_root) (pos_j - pos_root)``: positions ``(..., T, J, 3)``, root_rotation ``(..., T, 4)`` -> ``(..., T, J, 3)``."""
    rel = positions - positions[..., :1, :]
    return qrot(qconj(root_rotation).unsqueeze(-2), rel)


def features_from_positions(
    positions: torch.Tensor,
    rotations: torch.Tensor,
    root: torch.Tensor,
    source_scale: torch.Tensor,
    offsets_target: torch.Tensor,
    origin: torch.Tensor,
) -> torch.Tensor:
    """Assemble the 223 channels when FK has already been run.

    positions ``(B, T, J, 3)`` world (cm), rotations ``(B, T, J, 4)`` local, root ``(B, T, 3)`` (cm),
    source_scale ``(B,)`` L(source) in cm (``root_scale``), offsets_target ``(B, J, 3)``, origin ``(B, 3)``
    -> ``(B, T, 223)``.
    """
    B, T = rotations.shape[:2]
    p = local_positions(positions, rotations[..., 0, :]).reshape(B, T, 3 * J)
    q = standardize_quaternion(rotations).reshape(B, T, 4 * J)
    r = (root - origin[:, None, :]) / source_scale[:, None, None]
    s = offsets_target.reshape(B, 1, 3 * J).expand(B, T, 3 * J)
    return torch.cat((p, q, r, s), dim=-1)


def build_features(
    rotations: torch.Tensor,
    root: torch.Tensor,
    offsets_source: torch.Tensor,
    offsets_target: torch.Tensor,
    origin: torch.Tensor | None = None,
    root_norm: str = "height",
) -> torch.Tensor:
    """Input features of a source motion for a target skeleton (un-normalised).

    rotations ``(B, T, J, 4)`` local unit quaternions (root global), root ``(B, T, 3)`` cm,
    offsets_source ``(B, J, 3)`` cm, offsets_target ``(B, J, 3)`` cm (root rows are ignored for s: zeroed),
    origin ``(B, 3)`` ``(x0, 0, z0)`` (default: the first frame of ``root``), root_norm (``geometry.height.ROOT_NORMS``)
    -> ``(B, T, 223)``.
    """
    if origin is None:
        origin = origin_of(root)
    positions, _ = forward_kinematics(PARENTS, offsets_source, rotations, root)
    tgt = offsets_target.clone()
    tgt[..., 0, :] = 0.0
    return features_from_positions(positions, rotations, root, root_scale(offsets_source, root_norm), tgt, origin)


def reference_offsets(offsets_source: torch.Tensor, offsets_target: torch.Tensor, root_norm: str = "height") -> torch.Tensor:
    """The self-reference target: the source's offsets at the target's size, ``offsets_source * L(target) /
    L(source)`` (``root_scale`` with ``root_norm``, the L of the r features), root row zero (as in s).
    offsets ``(B, J, 3)`` cm -> ``(B, J, 3)`` cm. For a target that is the source scaled uniformly this is
    the target (to float rounding)."""
    k = root_scale(offsets_target, root_norm) / root_scale(offsets_source, root_norm)
    ref = offsets_source * k[..., None, None]
    ref[..., 0, :] = 0.0
    return ref


def with_target(x: torch.Tensor, offsets: torch.Tensor) -> torch.Tensor:
    """Un-normalised features ``(B, T, 223)`` with the s block replaced by ``offsets`` ``(B, J, 3)`` cm (root row
    zeroed, as ``build_features`` does) -> ``(B, T, 223)``."""
    s = offsets.clone()
    s[..., 0, :] = 0.0
    B, T = x.shape[:2]
    return torch.cat((x[..., : SLICES["s"].start], s.reshape(B, 1, 3 * J).expand(B, T, 3 * J)), dim=-1)


def normalise(x: torch.Tensor, mean: torch.Tensor, std: torch.Tensor, clip: torch.Tensor | None = None) -> torch.Tensor:
    """``(x - mean) / std`` per channel, clamped to ``[-clip, clip]`` per channel when ``clip`` is given (the
    TypeScript ``normaliseFeatures`` computes the same); x ``(..., C)``, mean/std/clip ``(C,)``."""
    y = (x - mean) / std
    if clip is not None:
        y = torch.maximum(torch.minimum(y, clip), -clip)
    return y


def denormalise(x: torch.Tensor, mean: torch.Tensor, std: torch.Tensor) -> torch.Tensor:
    """The inverse of ``normalise`` (without the clamp): ``x * std + mean``; x ``(..., C)``, mean/std ``(C,)``."""
    return x * std + mean


def edge_pad(x: torch.Tensor, left: int, right: int, dim: int = 1) -> torch.Tensor:
    """Repeat the first frame ``left`` times and the last frame ``right`` times along ``dim`` (time):
    ``(B, T, C)`` -> ``(B, left + T + right, C)`` for ``dim=1``."""
    parts = []
    if left > 0:
        parts.append(x.narrow(dim, 0, 1).expand(*[left if d == dim % x.dim() else -1 for d in range(x.dim())]))
    parts.append(x)
    if right > 0:
        parts.append(
            x.narrow(dim, x.shape[dim] - 1, 1).expand(*[right if d == dim % x.dim() else -1 for d in range(x.dim())])
        )
    return torch.cat(parts, dim=dim) if len(parts) > 1 else x


def split_outputs(y: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Raw network output ``(B, T, 91)`` -> (raw quaternions ``(B, T, J, 4)``, r ``(B, T, 3)`` in target heights)."""
    B, T = y.shape[:2]
    return y[..., OUT_SLICES["q"]].reshape(B, T, J, 4), y[..., OUT_SLICES["r"]]


def decode_outputs(
    y: torch.Tensor, offsets_target: torch.Tensor, origin: torch.Tensor, root_norm: str = "height"
) -> tuple[torch.Tensor, torch.Tensor]:
    """Network output ``(B, T, 91)`` -> (unit rotations ``(B, T, J, 4)`` with w >= 0, root ``(B, T, 3)`` cm).

    offsets_target ``(B, J, 3)`` gives L(target) (``root_scale`` with ``root_norm``); origin ``(B, 3)`` is
    the source clip's ``(x0, 0, z0)``.
    """
    q_raw, r = split_outputs(y)
    rot = standardize_quaternion(qnormalize(q_raw))
    root = r * root_scale(offsets_target, root_norm)[:, None, None] + origin[:, None, :]
    return rot, root


@torch.no_grad()
def compute_normalisation(features: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Per-channel mean and std over all leading dims of ``(..., C)``; each std floored per block
    (``floor_std``)."""
    flat = features.reshape(-1, features.shape[-1]).double()
    mean = flat.mean(0)
    std = torch.as_tensor(floor_std(flat.std(0, unbiased=False).cpu().numpy()), dtype=torch.float64)
    return mean.float(), std.float()
