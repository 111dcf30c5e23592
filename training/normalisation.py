"""Input normalisation rule shared by training, export, evaluation and the bundle rewrite (numpy only).

``(x - mean) / std`` per channel, with every std floored per feature block (``floor_std``) and the normalised
p and s blocks clamped to ``[-CLIP_LIMIT, CLIP_LIMIT]`` (``clip_limits``). model.json records both
(``normalisation.stdFloor``, ``normalisation.clip``); the TypeScript ``normaliseFeatures`` applies the clamp.
"""

from __future__ import annotations

import numpy as np

#: The network's input blocks in order (docs/ARCHITECTURE.md, "Network features"): p, q, r, s; and its outputs.
from .contract import INPUT_BLOCKS, OUTPUT_BLOCKS  # noqa: F401  (re-exported with the normalisation rule)

#: Each input channel's std is floored at this fraction of its block's typical std (below). Channels that
#: hardly vary in training (the canonical Spine offset's x is 0 +- 2e-6 cm on every training rig) would
#: otherwise turn a rig unlike the training rigs (Spine x = -0.1 cm) into tens of thousands of stds.
STD_FLOOR_FRACTION = 0.01
#: A block's typical std is the median std of its channels whose std is at least this fraction of the block's
#: largest (so constant and noise-level channels do not count, and flooring twice changes nothing).
STD_TYPICAL_MIN = 0.02
#: Normalised inputs of the blocks in CLIP_BLOCKS are clamped to [-CLIP_LIMIT, CLIP_LIMIT]. Only p and s (cm,
#: unbounded for an unusual rig): q is bounded by construction and r is a trajectory; both are added back to
#: the output by the graph's input skip, so clamping them would move the result. The largest |z| in p and s
#: on every real clip in the tests onto every preset at 0.5-1.5x is 8.0, below the limit.
CLIP_LIMIT = 10.0
CLIP_BLOCKS = ("p", "s")


def raw_std(stored) -> np.ndarray:
    """The std of a normalisation stored by the rule before the floor (std < 1e-6 stored as exactly 1) with
    those channels back at 0, float64 ``(C,)``. A std that is exactly 1.0 is taken as that mark."""
    std = np.asarray(stored, np.float64).copy()
    std[std == 1.0] = 0.0
    return std


def floor_std(std, blocks=INPUT_BLOCKS, fraction: float = STD_FLOOR_FRACTION,
              typical_min: float = STD_TYPICAL_MIN) -> np.ndarray:
    """Per-channel std ``(C,)`` floored per block: ``max(std, fraction * typical)`` with ``typical`` the median
    std of the block's channels whose std is at least ``typical_min`` times the block's largest (a block with
    no varying channel gets 1). Idempotent. -> float64 ``(C,)``, every entry > 0."""
    std = np.asarray(std, np.float64)
    out = std.copy()
    o = 0
    for _, n in blocks:
        block = std[o : o + n]
        top = float(block.max()) if n else 0.0
        varying = block[block >= typical_min * top] if top > 0 else block[:0]
        floor = fraction * float(np.median(varying)) if varying.size else 1.0
        out[o : o + n] = np.maximum(block, floor)
        o += n
    return out


def clip_limits(blocks=INPUT_BLOCKS, clipped=CLIP_BLOCKS, limit: float = CLIP_LIMIT) -> np.ndarray:
    """Per-channel clamp limits ``(C,)`` of the normalised input: ``limit`` on the clipped blocks, inf elsewhere."""
    out, o = [], 0
    for name, n in blocks:
        out += [limit if name in clipped else np.inf] * n
        o += n
    return np.asarray(out, np.float64)


