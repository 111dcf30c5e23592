"""The shared contract of the Python package and the TypeScript library: ``contract/canonical.json`` (the
canonical skeleton) and ``contract/protocol.json`` (feature blocks, evaluation protocol).

This is the only Python module that reads them (src/contract.ts is the only TypeScript one); every other module
imports these names from here. Lengths are in cm, heights are H(s) (docs/ARCHITECTURE.md).
"""

from __future__ import annotations

import json
from pathlib import Path

#: The folder holding canonical.json and protocol.json.
CONTRACT_DIR = Path(__file__).resolve().parents[1] / "contract"
CANONICAL_PATH = CONTRACT_DIR / "canonical.json"
PROTOCOL_PATH = CONTRACT_DIR / "protocol.json"

#: The parsed canonical.json (do not mutate).
CANONICAL: dict = json.loads(CANONICAL_PATH.read_text(encoding="utf-8"))
#: The parsed protocol.json (do not mutate).
PROTOCOL: dict = json.loads(PROTOCOL_PATH.read_text(encoding="utf-8"))

#: The 22 canonical joint names in index order, and each one's parent index (-1 for the root).
JOINTS: list[str] = list(CANONICAL["joints"])
PARENTS: list[int] = [int(p) for p in CANONICAL["parents"]]
NUM_JOINTS: int = len(JOINTS)
if NUM_JOINTS != int(PROTOCOL["jointCount"]):
    raise ValueError(f"contract: canonical.json has {NUM_JOINTS} joints, protocol.json's jointCount is "
                     f"{PROTOCOL['jointCount']}")
#: Joints whose rest offset lengths add up to the height H(s).
HEIGHT_JOINTS: list[str] = list(CANONICAL["heightJoints"])
#: The four foot and toe joints in the order of contact arrays ``(F, 4)``: left foot, left toe, right foot, right toe.
FOOT_JOINTS: list[str] = [*CANONICAL["footJoints"]["left"], *CANONICAL["footJoints"]["right"]]



def _mirror_map() -> list[int]:
    """The left/right map (canonical.json ``mirror.pairs``) as an index permutation ``(22,)``, checked: a joint in
    at most one pair, the map preserves the tree (``parent(m(j)) = m(parent(j))``), and every unpaired joint and
    every pair is mirror-symmetric in the T-pose (bone direction x -> -x)."""
    where = "contract/canonical.json mirror.pairs"
    m = list(range(NUM_JOINTS))
    seen: set[str] = set()
    for k, pair in enumerate(CANONICAL["mirror"]["pairs"]):
        if len(pair) != 2:
            raise ValueError(f"{where}[{k}]: expected two joint names, got {pair!r}")
        for n in pair:
            if n not in JOINTS:
                raise ValueError(f"{where}[{k}]: unknown joint {n!r}")
            if n in seen:
                raise ValueError(f"{where}[{k}]: joint {n!r} is in two pairs")
            seen.add(n)
        a, b = JOINTS.index(pair[0]), JOINTS.index(pair[1])
        m[a], m[b] = b, a
    dirs = CANONICAL["boneDirections"]
    for j in range(NUM_JOINTS):
        p, pm = PARENTS[j], PARENTS[m[j]]
        if (p < 0) != (pm < 0) or (p >= 0 and m[p] != pm):
            raise ValueError(f"{where}: {JOINTS[j]} -> {JOINTS[m[j]]} does not preserve the parents")
        if dirs[j] is not None:
            d, e = dirs[j], dirs[m[j]]
            if max(abs(d[0] + e[0]), abs(d[1] - e[1]), abs(d[2] - e[2])) > 1e-6:
                raise ValueError(f"{where}: {JOINTS[j]} -> {JOINTS[m[j]]}: bone directions {d} and {e} are not mirror images")
    return m


#: The left/right map: ``MIRROR_JOINTS[j]`` is the joint j becomes in a mirrored motion (itself on the midline).
MIRROR_JOINTS: list[int] = _mirror_map()

#: The network's per-frame input blocks ``(name, channels)`` in order (p, q, r, s), and its output blocks (q, r).
INPUT_BLOCKS: list[tuple[str, int]] = [(b["name"], int(b["size"])) for b in PROTOCOL["features"]["inputBlocks"]]
OUTPUT_BLOCKS: list[tuple[str, int]] = [(b["name"], int(b["size"])) for b in PROTOCOL["features"]["outputBlocks"]]

_E = PROTOCOL["evaluation"]
#: Frames per window of MSE_h "short", and the shortest tail window kept.
SHORT_WINDOW: int = int(_E["shortWindow"])
SHORT_MIN_TAIL: int = int(_E["shortMinTail"])
#: A clip's floor: this percentile (sorted, index floor(q (F - 1))) of a foot joint's y over the clip.
FLOOR_PERCENTILE: float = float(_E["floorPercentile"])
#: Foot contact: speed below this many heights per second ...
CONTACT_SPEED: float = float(_E["contactSpeed"])
#: ... and height less than this many heights above the joint's floor (FLOOR_PERCENTILE of its y).
CONTACT_HEIGHT: float = float(_E["contactHeight"])
#: A contacting joint further than this below the target floor counts in ``footBelowFloorFrac`` (cm).
BELOW_FLOOR_TOLERANCE_CM: float = float(_E["belowFloorToleranceCm"])
#: The uniform scales of the uniform-scale error.
UNIFORM_SCALES: tuple[float, ...] = tuple(float(s) for s in _E["uniformScales"])
#: The self-contact model: capsules on the canonical bones (dicts with name, group ``body``/``left``/``right``,
#: from, to, extend and radius; lengths in heights H), the neighbour distance in bones (pairs this close are never
#: tested), the two hand capsules' names and the hand-contact threshold (heights).
CAPSULES: list[dict] = [dict(c) for c in _E["selfContact"]["capsules"]]
CAPSULE_NEIGHBOUR_HOPS: int = int(_E["selfContact"]["neighbourHops"])
HAND_CAPSULES: list[str] = list(_E["selfContact"]["hands"])
HAND_CONTACT: float = float(_E["selfContact"]["handContact"])

__all__ = [
    "CONTRACT_DIR", "CANONICAL_PATH", "PROTOCOL_PATH", "CANONICAL", "PROTOCOL", "JOINTS", "PARENTS", "NUM_JOINTS",
    "HEIGHT_JOINTS", "FOOT_JOINTS", "MIRROR_JOINTS", "INPUT_BLOCKS", "OUTPUT_BLOCKS", "SHORT_WINDOW", "SHORT_MIN_TAIL",
    "FLOOR_PERCENTILE", "CONTACT_SPEED", "CONTACT_HEIGHT", "BELOW_FLOOR_TOLERANCE_CM", "UNIFORM_SCALES",
    "CAPSULES", "CAPSULE_NEIGHBOUR_HOPS", "HAND_CAPSULES", "HAND_CONTACT",
]
