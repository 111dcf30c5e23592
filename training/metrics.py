"""The evaluation protocol (docs/ARCHITECTURE.md), numpy float64 (the same definitions as src/metrics in TypeScript;
tests/fixtures/shared_vectors.json pins the numbers both suites must reproduce).

All functions take canonical clips: rotations ``(F, 22, 4)`` (local, root global), root ``(F, 3)`` cm, offsets
``(22, 3)`` cm (the root row is ignored), world positions ``(F, 22, 3)`` cm, Y up.

Definitions
- H(s) and the hip height are training/geometry/height.py's (``height_np``, ``hip_height_np``): the sum of the
  offset lengths of canonical.json's ``heightJoints``, and the rest-pose (identity rotations) ``y(Hips) - min
  y(LeftFoot, LeftToeBase, RightFoot, RightToeBase)``. World positions are training/geometry/fk.py's
  ``forward_kinematics_np`` (float64).
- ``copy_retarget``: the local rotations are copied; the root becomes ``(x0 + k (x - x0), k y, z0 + k (z - z0))``
  with ``k = hip_height(target) / hip_height(source)`` and ``(x0, z0)`` the first frame's horizontal root
  (src/retarget/copy.ts).
(docs/ARCHITECTURE.md, "Metric definitions", is the contract; src/metrics/index.ts is the TypeScript side.)
- ``mse_h(p, p_ref, H)``: translate ``p`` so that its first-frame root equals ``p_ref``'s, then the mean over
  frames and joints of ``||p - p_ref||^2 / H`` (cm^2 / cm = cm). ``mse_h_short``: the same on consecutive
  non-overlapping SHORT_WINDOW-frame windows (each aligned at its own first frame; a shorter tail window is kept if
  it has >= SHORT_MIN_TAIL frames, else dropped; a shorter clip is one window), averaged over windows.
  ``long``: the whole clip as one window.
- Foot contact (``foot_contacts``, ``(F, 4)``) of each foot joint (LeftFoot, LeftToeBase, RightFoot,
  RightToeBase) at frame t: speed (central difference ``||p[t + 1] - p[t - 1]|| * fps / 2``, one-sided at the
  ends) divided by H(source) below ``CONTACT_SPEED`` per second, and height above the clip's floor for that
  joint (the FLOOR_PERCENTILE q of its y over the clip: sorted, index ``floor(q (F - 1))``) below
  ``CONTACT_HEIGHT`` H(source). The numbers are the contract's (contract/protocol.json).
- ``foot_skate(target_positions, source_contacts, fps, H_target)``: the mean over every (joint, t) where the
  *source's* same joint is in contact of the target joint's horizontal (x, z) speed (central difference, as
  above), in cm/s and in heights/s (divided by H(target)); 0 with ``contactFrames`` 0 when the source has no
  contact.
- ``floor_height(positions)``: a clip's floor (cm), the FLOOR_PERCENTILE of the per-frame lowest foot or toe joint
  y (sorted, index ``floor(q (F - 1))``). ``target_floor`` = the source's floor times the hip-height ratio
  ``k = hip_height(target) / hip_height(source)`` (where the copy puts it).
- ``contact_metrics(out, source, contacts, k)``: ``footPenetrationCm`` / ``footPenetrationMaxCm``, mean / max over
  frames of ``max(0, floor_target - min y of the output's foot and toe joints)``; ``footBelowFloorFrac``, the
  fraction of the source's (joint, t) contacts where the output's joint is more than 1 cm
  (BELOW_FLOOR_TOLERANCE_CM) below the target floor; ``contactHeightErrCm``, the mean ``|y_out - floor_target|``
  over those contacts minus ``k`` times the source's mean ``|y_src - floor_source|`` over the same contacts.
- ``knee_angles(positions)`` ``(F, 2)`` degrees (left, right): the angle at the knee (Leg) between knee -> hip
  (UpLeg) and knee -> ankle (Foot), 180 = straight; ``knee_pop``: the largest ``|angle[t] - angle[t - 1]|`` over
  both knees (degrees), reported against the source's own.
- ``uniform_scale_error``: ``sqrt(mean over frames and joints ||p - p_exact||^2) / H(target)`` where the exact
  answer for the target ``s * offsets`` is the same rotations and the root scaled by s about the first frame's
  horizontal root (the copy retarget's convention: ``(x0 + s (x - x0), s y, z0 + s (z - z0))``). "Root times s"
  about the world origin would make the error depend on where the clip starts (a constant (1 - s)(x0, 0, z0)
  offset that no retargeter given the features' origin convention can produce), so the scaling is about the
  same origin the network's r input and output use.
- ``cycle_error``: ``sqrt(mean ||p_cycle - p_A||^2) / H(A)`` of A -> B -> A against A.
- Self-contact (src/metrics/capsules.ts, self-contact.ts): capsules on the canonical bones (contract
  ``evaluation.selfContact``; segment ``from`` -> ``to``, the end moved on by ``extend * H`` along the bone into
  ``to``; radius ``radius * H``). ``penetration_metrics(positions, H)``: per frame the deepest
  ``max(0, r1 + r2 - segment distance)`` over ``PENETRATION_PAIRS`` (a limb against each body capsule and each
  capsule of the other side's limbs, unless their joints are within ``CAPSULE_NEIGHBOUR_HOPS`` bones); mean and
  max over frames (cm) and the fraction of frames with any overlap. ``hand_contact_metrics``: over the (frame,
  pair)s of ``HAND_CONTACT_PAIRS`` (the hands; each hand and each body capsule) where the source's surfaces are
  less than ``HAND_CONTACT * H_src`` apart, the mean ``|g_out / hip_out - g_src / hip_src|`` of the signed surface
  gaps ``g = segment distance - r1 - r2`` (each character's own radii); None without contacts.
- ``smoothness``: ``mean ||p[t + 1] - 2 p[t] + p[t - 1]|| * fps^2 / H`` of the output divided by the same of the
  source (1 = as smooth as the source; both height-normalised).
"""

from __future__ import annotations

import math

import numpy as np

from .geometry.fk import forward_kinematics_np
from .geometry.height import FOOT_INDICES, hip_height_np, root_scale_np
from .geometry.quaternion import qconj_np, qrot_np, standardize_quaternion_np

# The protocol constants are the contract's (contract/protocol.json); the metrics re-export them.
from .contract import (  # noqa: F401
    BELOW_FLOOR_TOLERANCE_CM,
    CANONICAL,
    CAPSULE_NEIGHBOUR_HOPS,
    CAPSULES,
    HAND_CAPSULES,
    HAND_CONTACT,
    CONTACT_HEIGHT,
    CONTACT_SPEED,
    FLOOR_PERCENTILE,
    FOOT_JOINTS,
    HEIGHT_JOINTS,
    JOINTS,
    PARENTS,
    SHORT_MIN_TAIL,
    SHORT_WINDOW,
    UNIFORM_SCALES,
)

#: (hip, knee, ankle) per leg, left then right.
LEG_CHAINS = (("LeftUpLeg", "LeftLeg", "LeftFoot"), ("RightUpLeg", "RightLeg", "RightFoot"))

__all__ = [
    "JOINTS", "PARENTS", "FOOT_JOINTS", "CONTACT_SPEED", "CONTACT_HEIGHT", "SHORT_WINDOW", "UNIFORM_SCALES",
    "origin_of", "copy_retarget", "scaled_exact",
    "mse_h", "mse_h_short", "joint_speed", "foot_contacts", "foot_skate", "FLOOR_PERCENTILE", "BELOW_FLOOR_TOLERANCE_CM",
    "floor_height", "target_floor", "contact_metrics", "knee_angles", "knee_pop", "rms_error", "uniform_scale_error", "cycle_error",
    "mean_acceleration", "smoothness", "input_features", "definitions",
    "CAPSULES", "HAND_CONTACT", "SEGMENT_EPS", "PARALLEL_EPS", "segment_distance", "PENETRATION_PAIRS",
    "HAND_CONTACT_PAIRS", "capsule_radii", "capsule_segments", "penetration_depths", "penetration_metrics",
    "hand_contact_metrics",
]


def origin_of(root) -> np.ndarray:
    """``(x0, 0, z0)`` cm, the first frame's horizontal root, of a root path ``(F, 3)`` cm -> ``(3,)``."""
    r = np.asarray(root, dtype=np.float64)
    return np.array([r[0, 0], 0.0, r[0, 2]]) if len(r) else np.zeros(3)


def _scale_root(root, k: float) -> np.ndarray:
    r = np.asarray(root, dtype=np.float64)
    o = origin_of(r)
    return o + (r - o) * k


def copy_retarget(rotations, root, offsets_source, offsets_target):
    """The reference retarget (see the module doc): rotations ``(F, 22, 4)``, root ``(F, 3)`` cm, offsets
    ``(22, 3)`` cm -> ``(rotations (F, 22, 4), root (F, 3) cm)`` on the target, float64."""
    k = hip_height_np(offsets_target) / hip_height_np(offsets_source)
    if not (np.isfinite(k) and k > 0):
        raise ValueError("copy_retarget: a skeleton has no positive hip height")
    return np.array(rotations, dtype=np.float64, copy=True), _scale_root(root, k)


def scaled_exact(rotations, root, offsets, s: float):
    """The exact answer for the target ``s * offsets``: ``(rotations (F, 22, 4), root (F, 3) cm, s * offsets
    (22, 3) cm)``, float64."""
    return np.array(rotations, dtype=np.float64, copy=True), _scale_root(root, s), np.asarray(offsets, np.float64) * s


def _windows(F: int, window: int | None) -> list[tuple[int, int]]:
    if window is None or F <= window:
        return [(0, F)]
    out = []
    for a in range(0, F, window):
        b = min(F, a + window)
        if b - a == window or b - a >= SHORT_MIN_TAIL:
            out.append((a, b))
    return out


def mse_h(positions, positions_ref, H: float, window: int | None = None) -> float:
    """MSE_h (see the module doc) in cm: positions and positions_ref ``(F, J, 3)`` cm, H cm; ``window=None``: long
    (the whole clip)."""
    p = np.asarray(positions, dtype=np.float64)
    r = np.asarray(positions_ref, dtype=np.float64)
    if p.shape != r.shape:
        raise ValueError(f"mse_h: shapes differ {p.shape} vs {r.shape}")
    vals = []
    for a, b in _windows(p.shape[0], window):
        pa = p[a:b] - p[a, 0] + r[a, 0]
        vals.append(float(np.mean(np.sum((pa - r[a:b]) ** 2, axis=-1)) / H))
    return float(np.mean(vals))


def mse_h_short(positions, positions_ref, H: float, window: int = SHORT_WINDOW) -> float:
    """MSE_h short: ``mse_h`` on consecutive SHORT_WINDOW-frame windows (cm); positions ``(F, 22, 3)`` cm, H cm."""
    return mse_h(positions, positions_ref, H, window)


def joint_speed(positions, fps: float, horizontal: bool = False) -> np.ndarray:
    """Speed ``(F, ...)`` (cm/s) by central differences, one-sided at the ends (0 for a single frame)."""
    p = np.asarray(positions, dtype=np.float64)
    F = p.shape[0]
    if F < 2:
        return np.zeros(p.shape[:-1])
    a = np.maximum(np.arange(F) - 1, 0)
    b = np.minimum(np.arange(F) + 1, F - 1)
    d = p[b] - p[a]
    if horizontal:
        d = d[..., [0, 2]]
    steps = (b - a).astype(np.float64).reshape((F,) + (1,) * (p.ndim - 2))
    return np.linalg.norm(d, axis=-1) * fps / steps


def _floor(y: np.ndarray) -> np.ndarray:
    """Per column: the FLOOR_PERCENTILE value (sorted, index floor(q (F - 1)))."""
    F = y.shape[0]
    k = min(F - 1, max(0, int(math.floor(FLOOR_PERCENTILE * (F - 1)))))
    return np.sort(y, axis=0)[k]


def foot_contacts(positions, fps: float, H: float, speed: float = CONTACT_SPEED, height_frac: float = CONTACT_HEIGHT):
    """Contacts ``(F, 4)`` bool of LeftFoot, LeftToeBase, RightFoot, RightToeBase (see the module doc)."""
    p = np.asarray(positions, dtype=np.float64)[:, FOOT_INDICES]
    if p.shape[0] == 0:
        return np.zeros((0, len(FOOT_INDICES)), dtype=bool)
    v = joint_speed(p, fps) / H
    y = p[:, :, 1] - _floor(p[:, :, 1])
    return (v < speed) & (y < height_frac * H)


def foot_skate(positions_target, contacts_source, fps: float, H_target: float) -> dict:
    """Mean horizontal speed of the target's foot joints where the source's same joint is in contact:
    positions_target ``(F, 22, 3)`` cm, contacts_source ``(F, 4)`` bool -> ``{cmPerSecond, heightsPerSecond,
    contactFrames}``."""
    p = np.asarray(positions_target, dtype=np.float64)[:, FOOT_INDICES]
    c = np.asarray(contacts_source, dtype=bool)
    hs = joint_speed(p, fps, horizontal=True)
    n = int(c.sum())
    cm = float(hs[c].mean()) if n else 0.0
    return {"cmPerSecond": cm, "heightsPerSecond": cm / H_target, "contactFrames": n}


def floor_height(positions) -> float:
    """A clip's floor (cm): FLOOR_PERCENTILE of the per-frame lowest foot or toe joint y; positions ``(F, 22, 3)``."""
    p = np.asarray(positions, dtype=np.float64)
    if p.shape[0] == 0:
        return 0.0
    return float(_floor(p[:, FOOT_INDICES, 1].min(axis=1)))


def target_floor(source_positions, hip_ratio: float) -> float:
    """The target's floor (cm): ``floor_height(source) * hip_ratio`` (hip_ratio = hip_height(B) / hip_height(A))."""
    return floor_height(source_positions) * hip_ratio


def contact_metrics(positions_out, positions_source, contacts_source, hip_ratio: float) -> dict:
    """Foot penetration (mean, max; cm), below-floor fraction and contact height error (cm) of an output.

    ``positions_out`` ``(F, 22, 3)`` cm on the target, ``positions_source`` ``(F, 22, 3)`` cm, ``contacts_source``
    ``(F, 4)`` (foot_contacts of the source), ``hip_ratio`` = hip_height(target) / hip_height(source).
    """
    p = np.asarray(positions_out, dtype=np.float64)
    s = np.asarray(positions_source, dtype=np.float64)
    if p.shape != s.shape:
        raise ValueError(f"contact_metrics: shapes differ {p.shape} vs {s.shape}")
    c = np.asarray(contacts_source, dtype=bool)
    if c.shape != (p.shape[0], len(FOOT_INDICES)):
        raise ValueError(f"contact_metrics: contacts have shape {c.shape}, expected {(p.shape[0], len(FOOT_INDICES))}")
    floor_s = floor_height(s)
    floor_t = floor_s * hip_ratio
    pen = np.maximum(0.0, floor_t - p[:, FOOT_INDICES, 1].min(axis=1)) if p.shape[0] else np.zeros(0)
    y_out = p[:, FOOT_INDICES, 1][c]
    y_src = s[:, FOOT_INDICES, 1][c]
    n = int(c.sum())
    return {
        "footPenetrationCm": float(pen.mean()) if len(pen) else 0.0,
        "footPenetrationMaxCm": float(pen.max()) if len(pen) else 0.0,
        "footBelowFloorFrac": float((y_out < floor_t - BELOW_FLOOR_TOLERANCE_CM).mean()) if n else 0.0,
        "contactHeightErrCm": float(np.abs(y_out - floor_t).mean() - hip_ratio * np.abs(y_src - floor_s).mean()) if n else 0.0,
        "contactFrames": n,
    }


def knee_angles(positions) -> np.ndarray:
    """Knee angles ``(F, 2)`` (left, right) in degrees: at the knee, between knee -> hip and knee -> ankle."""
    p = np.asarray(positions, dtype=np.float64)
    out = []
    for chain in LEG_CHAINS:
        h, k, a = (JOINTS.index(n) for n in chain)
        u, v = p[:, h] - p[:, k], p[:, a] - p[:, k]
        out.append(np.degrees(np.arctan2(np.linalg.norm(np.cross(u, v), axis=-1), np.sum(u * v, axis=-1))))
    return np.stack(out, axis=-1)


def knee_pop(positions) -> float:
    """The largest frame-to-frame change of either knee angle (degrees) of positions ``(F, 22, 3)``; 0 below two
    frames."""
    a = knee_angles(positions)
    return float(np.abs(np.diff(a, axis=0)).max()) if a.shape[0] > 1 else 0.0


def uniform_scale_error(positions, positions_exact, H_target: float) -> float:
    """``rms_error`` of a retarget onto ``s * offsets`` against the exact answer, in target heights."""
    return rms_error(positions, positions_exact, H_target)


def rms_error(positions, positions_ref, H: float) -> float:
    """``sqrt(mean over frames and joints ||p - p_ref||^2) / H``: positions ``(F, J, 3)`` cm, H cm -> heights."""
    p = np.asarray(positions, dtype=np.float64)
    r = np.asarray(positions_ref, dtype=np.float64)
    return float(np.sqrt(np.mean(np.sum((p - r) ** 2, axis=-1))) / H)


def cycle_error(positions_cycle, positions_source, H_source: float) -> float:
    """``sqrt(mean ||p_cycle - p_A||^2) / H(A)`` (heights): positions ``(F, 22, 3)`` cm, H_source cm."""
    return rms_error(positions_cycle, positions_source, H_source)


def mean_acceleration(positions, fps: float, H: float) -> float:
    """``mean ||p[t + 1] - 2 p[t] + p[t - 1]|| * fps^2 / H`` (heights/s^2) of positions ``(F, J, 3)`` cm; NaN below
    three frames."""
    p = np.asarray(positions, dtype=np.float64)
    if p.shape[0] < 3:
        return float("nan")
    a = p[2:] - 2.0 * p[1:-1] + p[:-2]
    return float(np.linalg.norm(a, axis=-1).mean() * fps * fps / H)


def smoothness(positions_out, H_out: float, positions_src, H_src: float, fps: float) -> float:
    """``mean_acceleration`` of the output over that of the source (1 = as smooth), positions ``(F, 22, 3)`` cm."""
    src = mean_acceleration(positions_src, fps, H_src)
    return mean_acceleration(positions_out, fps, H_out) / src if src > 0 else float("nan")


# ------------------------------------------------------------------------------------------------ self-contact

#: Squared segment length (cm^2) below which a segment is a point, and the relative squared sine below which two
#: segments are parallel (src/metrics/segment-distance.ts: the same rule).
SEGMENT_EPS = 1e-12
PARALLEL_EPS = 1e-12


def segment_distance(p1, q1, p2, q2) -> np.ndarray:
    """Distance (cm) between segments ``p1 q1`` and ``p2 q2``, points ``(..., 3)`` cm (broadcast) -> ``(...)``.

    The closest points of Ericson (Real-Time Collision Detection, 5.1.9) with the degenerate cases explicit: a
    zero-length segment is a point; parallel segments (``a e - b^2 <= PARALLEL_EPS a e``) take the first one's
    start, then clamp. Exactly src/metrics/segment-distance.ts ``segmentDistanceAt``.
    """
    p1, q1, p2, q2 = (np.asarray(x, dtype=np.float64) for x in (p1, q1, p2, q2))
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a = np.sum(d1 * d1, -1)
    e = np.sum(d2 * d2, -1)
    f = np.sum(d2 * r, -1)
    c = np.sum(d1 * r, -1)
    b = np.sum(d1 * d2, -1)
    pa, pe = a <= SEGMENT_EPS, e <= SEGMENT_EPS
    with np.errstate(divide="ignore", invalid="ignore"):
        denom = a * e - b * b
        s = np.where(denom > PARALLEL_EPS * a * e, np.clip((b * f - c * e) / denom, 0.0, 1.0), 0.0)
        t = (b * s + f) / e
        lo, hi = t < 0, t > 1
        s = np.where(lo, np.clip(-c / a, 0.0, 1.0), np.where(hi, np.clip((b - c) / a, 0.0, 1.0), s))
        t = np.clip(t, 0.0, 1.0)
        # the degenerate cases, in the TypeScript order: both points, the first a point, the second a point
        s_only = np.clip(-c / a, 0.0, 1.0)
        t_only = np.clip(f / e, 0.0, 1.0)
    s = np.where(pe, s_only, s)
    t = np.where(pe, 0.0, t)
    s = np.where(pa, 0.0, s)
    t = np.where(pa, np.where(pe, 0.0, t_only), t)
    v = r + d1 * s[..., None] - d2 * t[..., None]
    return np.sqrt(np.sum(v * v, -1))


_CAP_FROM = [JOINTS.index(c["from"]) for c in CAPSULES]
_CAP_TO = [JOINTS.index(c["to"]) for c in CAPSULES]


def _hops(a: int, b: int) -> int:
    def up(j):
        path = []
        while j >= 0:
            path.append(j)
            j = PARENTS[j]
        return path

    pa, pb = up(a), up(b)
    common = next(k for k in pa if k in pb)
    return pa.index(common) + pb.index(common)


def _penetration_pairs() -> list[tuple[int, int]]:
    out = []
    for i, ci in enumerate(CAPSULES):
        for k in range(i + 1, len(CAPSULES)):
            if ci["group"] == CAPSULES[k]["group"]:  # body-body, or one side's own limbs
                continue
            hops = min(_hops(x, y) for x in (_CAP_FROM[i], _CAP_TO[i]) for y in (_CAP_FROM[k], _CAP_TO[k]))
            if hops > CAPSULE_NEIGHBOUR_HOPS:
                out.append((i, k))
    return out


#: Capsule pairs ``(i, k)`` (indices into CAPSULES, i < k) tested for penetration: a limb against each body capsule
#: and each capsule of the other side's limbs, unless their joints are within CAPSULE_NEIGHBOUR_HOPS bones.
PENETRATION_PAIRS: list[tuple[int, int]] = _penetration_pairs()
_HAND_INDEX = [next(i for i, c in enumerate(CAPSULES) if c["name"] == n) for n in HAND_CAPSULES]
#: Hand-contact pairs ``(hand, other)``: the two hands, then each hand against each body capsule.
HAND_CONTACT_PAIRS: list[tuple[int, int]] = [(_HAND_INDEX[0], _HAND_INDEX[1])] + [
    (h, k) for h in _HAND_INDEX for k, c in enumerate(CAPSULES) if c["group"] == "body"]


def capsule_radii(H: float) -> np.ndarray:
    """Capsule radii ``(C,)`` cm of a character of height ``H`` cm."""
    return np.array([c["radius"] for c in CAPSULES], dtype=np.float64) * H


def capsule_segments(positions, H: float) -> np.ndarray:
    """The capsules' segments ``(F, C, 2, 3)`` cm (start, end) of world positions ``(F, 22, 3)`` cm, height ``H`` cm:
    ``from`` -> ``to`` moved on by ``extend * H`` along the unit bone direction parent(to) -> to (not where that
    bone has no length)."""
    p = np.asarray(positions, dtype=np.float64)
    a = p[:, _CAP_FROM]
    b = p[:, _CAP_TO]
    d = b - p[:, [PARENTS[j] for j in _CAP_TO]]
    n = np.linalg.norm(d, axis=-1, keepdims=True)
    ext = np.array([c["extend"] for c in CAPSULES], dtype=np.float64)[None, :, None] * H
    with np.errstate(divide="ignore", invalid="ignore"):
        move = np.where((n > 0) & (ext != 0), d / n * ext, 0.0)
    return np.stack([a, b + move], axis=2)


def _pair_distances(seg: np.ndarray, pairs) -> np.ndarray:
    i = [x for x, _ in pairs]
    k = [y for _, y in pairs]
    return segment_distance(seg[:, i, 0], seg[:, i, 1], seg[:, k, 0], seg[:, k, 1])  # (F, P)


def penetration_depths(positions, H: float) -> np.ndarray:
    """Per frame the deepest ``max(0, r1 + r2 - d)`` over PENETRATION_PAIRS: ``(F,)`` cm; positions ``(F, 22, 3)``."""
    p = np.asarray(positions, dtype=np.float64)
    if p.shape[0] == 0:
        return np.zeros(0)
    r = capsule_radii(H)
    need = np.array([r[i] + r[k] for i, k in PENETRATION_PAIRS])
    return np.maximum(0.0, (need - _pair_distances(capsule_segments(p, H), PENETRATION_PAIRS)).max(axis=1))


def penetration_metrics(positions, H: float) -> dict:
    """``{meanCm, maxCm, frameFrac, worstPair}`` of ``penetration_depths``: mean and max over frames (cm), fraction
    of frames with depth > 0 (0 for an empty clip), and the pair ``name-name`` of the deepest overlap (the first
    such frame and pair; None when nothing overlaps); positions ``(F, 22, 3)`` cm, H cm."""
    p = np.asarray(positions, dtype=np.float64)
    if p.shape[0] == 0:
        return {"meanCm": 0.0, "maxCm": 0.0, "frameFrac": 0.0, "worstPair": None}
    r = capsule_radii(H)
    need = np.array([r[i] + r[k] for i, k in PENETRATION_PAIRS])
    over = need - _pair_distances(capsule_segments(p, H), PENETRATION_PAIRS)  # (F, P)
    d = np.maximum(0.0, over.max(axis=1))
    worst = None
    if d.max() > 0:
        i, k = PENETRATION_PAIRS[int(np.argmax(over[int(np.argmax(d))]))]
        worst = f"{CAPSULES[i]['name']}-{CAPSULES[k]['name']}"
    return {"meanCm": float(d.mean()), "maxCm": float(d.max()), "frameFrac": float((d > 0).mean()), "worstPair": worst}


def hand_contact_metrics(positions_out, H_out: float, hip_out: float, positions_source, H_src: float,
                         hip_src: float) -> dict:
    """Hand-contact preservation ``{error, contactFrames, contactPairs}`` (see the module doc): positions
    ``(F, 22, 3)`` cm of the output (height H_out, hip height hip_out, cm) and of the source; ``error`` is in hip
    heights, None without source contacts."""
    p = np.asarray(positions_out, dtype=np.float64)
    s = np.asarray(positions_source, dtype=np.float64)
    if p.shape != s.shape:
        raise ValueError(f"hand_contact_metrics: shapes differ {p.shape} vs {s.shape}")
    if p.shape[0] == 0:
        return {"error": None, "contactFrames": 0, "contactPairs": 0}
    def gaps(pos, H):
        r = capsule_radii(H)
        return _pair_distances(capsule_segments(pos, H), HAND_CONTACT_PAIRS) - np.array(
            [r[i] + r[k] for i, k in HAND_CONTACT_PAIRS])

    gs, go = gaps(s, H_src), gaps(p, H_out)
    c = gs < HAND_CONTACT * H_src
    n = int(c.sum())
    err = float(np.abs(go / hip_out - gs / hip_src)[c].mean()) if n else None
    return {"error": err, "contactFrames": int(c.any(axis=1).sum()), "contactPairs": n}


def input_features(rotations, root, offsets_source, offsets_target, origin=None, root_norm: str = "height") -> np.ndarray:
    """The 223 network input channels (docs/ARCHITECTURE.md), numpy, un-normalised: ``(F, 223)``; r is in
    ``root_scale(offsets_source, root_norm)``.

    An independent implementation of training/features.py ``build_features`` (tests assert they agree).
    """
    q = np.asarray(rotations, dtype=np.float64)
    F = q.shape[0]
    pos = forward_kinematics_np(PARENTS, offsets_source, q, root)[0]
    g_root = q[:, 0]
    p = qrot_np(qconj_np(g_root)[:, None, :], pos - pos[:, :1]).reshape(F, -1)
    qq = standardize_quaternion_np(q).reshape(F, -1)
    o = origin_of(root) if origin is None else np.asarray(origin, dtype=np.float64)
    r = (np.asarray(root, dtype=np.float64) - o) / root_scale_np(offsets_source, root_norm)
    s = np.asarray(offsets_target, dtype=np.float64).copy()
    s[0] = 0.0
    s = np.broadcast_to(s.reshape(1, -1), (F, s.size))
    return np.concatenate([p, qq, r, s], axis=1)


def definitions() -> dict:
    """The metric definitions and thresholds, for JSON reports and model cards."""
    return {
        "height": "sum of offset lengths of " + ", ".join(CANONICAL["heightJoints"]),
        "hipHeight": "rest-pose y(Hips) - min y(" + ", ".join(FOOT_JOINTS) + ")",
        "copy": "local rotations copied; root = (x0 + k(x - x0), k y, z0 + k(z - z0)), k = hipHeight(B) / hipHeight(A)",
        "mseH": "mean over frames and joints of ||p - p_ref||^2 / H(target), cm, after aligning the first frame's root; "
                f"short = non-overlapping {SHORT_WINDOW}-frame windows (tail kept if >= {SHORT_MIN_TAIL} frames), "
                "long = whole clip",
        "footContact": f"source joint speed / H(source) < {CONTACT_SPEED} per second (central differences) and height "
                       f"above the joint's floor (its {FLOOR_PERCENTILE:.0%} percentile y in the clip) < "
                       f"{CONTACT_HEIGHT} H(source), per foot joint (" + ", ".join(FOOT_JOINTS) + ")",
        "footSkate": "mean horizontal speed of the target's foot joints over the source's contact frames (cm/s; /H(target))",
        "uniformScale": "RMS world error / H(target) against the exact answer (same rotations, root scaled by s about "
                        "the first frame's horizontal root) for the target s * source, s in "
                        + ", ".join(str(s) for s in UNIFORM_SCALES),
        "cycle": "RMS world error / H(A) of A -> B -> A against A",
        "smoothness": "mean joint acceleration / H of the output divided by the same of the source",
        "targetFloor": f"the source's floor (the {FLOOR_PERCENTILE:.0%} percentile over frames of its lowest foot or toe "
                       "joint's y) times hipHeight(B) / hipHeight(A)",
        "footPenetration": "mean and max over frames of how far (cm) the output's lowest foot or toe joint is below the "
                           "target floor",
        "footBelowFloor": f"fraction of the source's (joint, frame) contacts where the output's joint is more than "
                          f"{BELOW_FLOOR_TOLERANCE_CM:g} cm below the target floor",
        "contactHeightErr": "mean |y - target floor| (cm) of the output's contacting joints over the source's contacts, "
                            "minus the source's own mean |y - floor| over them times hipHeight(B) / hipHeight(A)",
        "kneePop": "largest frame-to-frame change (degrees) of either knee angle (thigh vs shin at the knee), "
                   "reported next to the source's",
        "selfPenetration": "capsules on the canonical bones (" + ", ".join(
            f"{c['name']} {c['from']}-{c['to']}" + (f" +{c['extend']:g} H" if c["extend"] else "") + f" r {c['radius']:g} H"
            for c in CAPSULES) + "); per frame the deepest max(0, r1 + r2 - segment distance) over each limb against "
            "the body capsules and the other side's limbs (never within " + str(CAPSULE_NEIGHBOUR_HOPS) + " bones); mean and "
            "max over frames (cm), fraction of frames with any overlap",
        "handContact": f"over the (frame, pair)s where the source's hand capsules are within {HAND_CONTACT:g} H(source) "
                       "(surface gap) of each other or of a body capsule, the mean |g_out / hipHeight(B) - g_src / "
                       "hipHeight(A)| of the signed surface gaps g = segment distance - r1 - r2 (hip heights); None "
                       "without contacts",
    }


def nan_to_none(x):
    """JSON-friendly copy of nested dicts/lists of numbers (NaN/inf -> None, numpy scalars -> Python)."""
    if isinstance(x, dict):
        return {k: nan_to_none(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [nan_to_none(v) for v in x]
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(float(x)) else None
    if isinstance(x, np.integer):
        return int(x)
    return x
