"""The six loss terms of Eq. 6: ``L_c + 10 L_t + 10 L_h + 1 L_a + 0.1 L_r + 1 L_o``.

Shapes: B batch, T frames, J = 22 joints. Positions in cm, heights ``H`` in cm (``geometry.height.height``).
Decisions where the paper leaves units open:
- motion distances (cycle, reconstruction) are mean squared errors on the p, q (sign-aligned) and r features,
  per channel divided by the input normalisation std (training; ``loss.distance = "normalised"``) or with p
  divided by H (``"heights"``);
- the height loss and the discriminator use frame-to-frame displacement magnitudes divided by H and
  multiplied by ``per_second`` (the fps: heights per second), root-relative for the joints, world for the root;
- smooth-L1 uses ``beta`` (1.0 by default, the usual Huber threshold);
- the twist hinge is in radians squared.
- the root term of the height loss (Eq. 15-17) and the discriminator's root displacement are divided by the
  root length scale L (``geometry.height.root_scale``: the hip height with ``model.root_norm = "hip"``, a project
  departure; H with ``"height"``, the paper); the joint displacements (Eq. 11-12) keep H.

Contact losses (beyond the paper, issue 11; ``contact_losses``): from the source's foot contacts (the
evaluation's definition, ``metrics.foot_contacts``) and the target floor (the source's floor times the
hip-height ratio, where the copy puts it):
- ``contact_velocity``: mean horizontal speed (heights per second, H of the target) of the output's foot and
  toe joints over the source's contact (joint, frame)s (an L1 towards zero: foot skate itself);
- ``contact_height``: over the same contacts, the mean absolute difference of the output joint's height
  above the target floor and the source's height above its floor times the hip ratio (target heights);
- ``penetration``: the mean over every frame and foot/toe joint of a hinge on how far the output joint is
  below the target floor beyond the source's own depth below its floor (scaled), in target heights.

Self-contact losses (beyond the paper, issue 19; ``self_contact_losses``), on the capsules of the self-contact
metrics (contract/protocol.json ``evaluation.selfContact``: the same capsules, radii, pairs and threshold as
``metrics.penetration_metrics`` / ``hand_contact_metrics``), each character with its own radii (fractions of
its height H):
- ``self_penetration``: per frame and capsule pair of ``metrics.PENETRATION_PAIRS``, a hinge on the output's
  overlap ``max(0, r1 + r2 - d) / H(B)`` beyond the source's own overlap ``/ H(A)`` (the capsules are a coarse
  body model: a source that already overlaps, hands on hips, is not pushed apart, and B = A costs nothing);
  summed over pairs, averaged over frames (heights);
- ``hand_contact``: over the (frame, pair)s of ``metrics.HAND_CONTACT_PAIRS`` where the source's surfaces are
  within ``HAND_CONTACT`` H(A) of each other, the mean ``|g_B / hip(B) - g_A / hip(A)|`` of the signed surface
  gaps ``g = d - r1 - r2`` (the metric's error, in hip heights); 0 where the source has no hand contact.
Distances are ``segment_distance``, the metric's closest-point rule in torch with finite gradients.
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F

from .contract import CAPSULES, HAND_CONTACT, JOINTS, PARENTS
from .features import local_positions
from .geometry.height import FOOT_INDICES, height, hip_height, root_scale
from .metrics import HAND_CONTACT_PAIRS, PENETRATION_PAIRS
from .geometry.quaternion import qtwist_angle, qyaw, wrap_angle
from .skeleton import TWIST_AXES, bone_lengths

__all__ = [
    "motion_distance",
    "distance_scale",
    "cycle_loss",
    "twist_angles",
    "twist_loss",
    "displacement_features",
    "height_loss",
    "disc_features",
    "lsgan_discriminator_loss",
    "lsgan_generator_loss",
    "adversarial_loss",
    "quat_norm_loss",
    "orientation_loss",
    "contact_losses",
    "segment_distance",
    "capsule_segments",
    "capsule_overlap",
    "self_contact_losses",
    "CONTACT_TERMS",
    "SELF_CONTACT_TERMS",
    "LOSS_TERMS",
    "DEFAULT_WEIGHTS",
]

DEFAULT_WEIGHTS = {"cycle": 1.0, "twist": 10.0, "height": 10.0, "adversarial": 1.0, "quat_norm": 0.1, "orientation": 1.0}


# ------------------------------------------------------------------------------------------- cycle / recon


def _quat_align(q1: torch.Tensor, q2: torch.Tensor) -> torch.Tensor:
    """q2 with its sign flipped where ``q1 . q2 < 0`` (q and -q are the same rotation). ``(..., 4)``."""
    sign = torch.where((q1 * q2).sum(-1, keepdim=True) < 0, -1.0, 1.0).to(q2.dtype).detach()
    return sign * q2


def motion_distance(
    pos1: torch.Tensor,
    rot1: torch.Tensor,
    r1: torch.Tensor,
    pos2: torch.Tensor,
    rot2: torch.Tensor,
    r2: torch.Tensor,
    h: torch.Tensor,
    scale: dict | None = None,
) -> torch.Tensor:
    """Per-sample distance between two motions on the same skeleton -> ``(B,)``.

    pos ``(B, T, J, 3)`` world positions (cm), rot ``(B, T, J, 4)`` unit local rotations, r ``(B, T, 3)``
    root in heights, h ``(B,)`` H of the skeleton (cm). The motions are compared as the network's p, q and r
    features (p: root-relative positions in the root frame; q sign-aligned): the sum over the three blocks of
    the mean squared difference per channel.
    - ``scale=None``: p is divided by H, q and r are used as they are (all in "heights");
    - ``scale={"p": [J, 3], "q": [J, 4], "r": [3]}``: every channel is divided by its scale (the training
      loop passes the input normalisation std, so the distance is measured in the normalised input space).
    """
    p1 = local_positions(pos1, rot1[..., 0, :])
    p2 = local_positions(pos2, rot2[..., 0, :])
    dq = rot1 - _quat_align(rot1, rot2)
    dr = r1 - r2
    if scale is None:
        dp = (p1 - p2) / h[:, None, None, None]
    else:
        dp = (p1 - p2) / scale["p"]
        dq = dq / scale["q"]
        dr = dr / scale["r"]
    return (dp**2).mean((1, 2, 3)) + (dq**2).mean((1, 2, 3)) + (dr**2).mean((1, 2))


def distance_scale(std: torch.Tensor, floor: float = 0.1) -> dict:
    """Per-channel scales for ``motion_distance`` from the input normalisation std ``(223,)``: the p, q and r
    blocks, each channel's std clamped from below to ``floor`` times the block's median std (a channel that
    barely varies in the data must not dominate the loss). -> ``{"p": [J, 3], "q": [J, 4], "r": [3]}``."""
    from .features import SLICES

    out = {}
    for name, width in (("p", 3), ("q", 4), ("r", 3)):
        block = std[SLICES[name]]
        lo = floor * block.median()
        out[name] = block.clamp_min(float(lo)).reshape(-1, width) if name != "r" else block.clamp_min(float(lo))
    return out


def cycle_loss(pos_a, rot_a, r_a, pos_cyc, rot_cyc, r_cyc, h_a, scale: dict | None = None) -> torch.Tensor:
    """L_c (Eq. 7): A -> B -> A' against A, batch mean of ``motion_distance`` (same arguments, ``(B, T, ...)``)."""
    return motion_distance(pos_a, rot_a, r_a, pos_cyc, rot_cyc, r_cyc, h_a, scale).mean()


# ------------------------------------------------------------------------------------------------- twist


def twist_angles(rotations: torch.Tensor) -> torch.Tensor:
    """Twist angle about each non-root joint's bone axis (``skeleton.TWIST_AXES``).

    rotations ``(..., J, 4)`` unit local -> ``(..., J - 1)`` radians in [0, pi].
    """
    axes = TWIST_AXES.to(rotations.device, rotations.dtype)[1:]
    return qtwist_angle(rotations[..., 1:, :], axes)


def twist_loss(rotations: torch.Tensor, alpha_deg: float = 100.0) -> torch.Tensor:
    """L_t (Eq. 8): mean over frames and non-root joints of ``max(0, twist - alpha)^2`` (radians^2).

    rotations ``(B, T, J, 4)`` unit (or a list/tuple of such tensors: the mean of their losses).
    """
    if isinstance(rotations, (list, tuple)):
        return sum(twist_loss(r, alpha_deg) for r in rotations) / len(rotations)
    excess = F.relu(twist_angles(rotations) - math.radians(alpha_deg))
    return (excess**2).mean()


# ------------------------------------------------------------------------------------------------ height


def displacement_features(
    positions: torch.Tensor, offsets: torch.Tensor, per_second: float = 1.0, root_norm: str = "height"
):
    """Normalised frame-to-frame displacement magnitudes (Eq. 11, 12, 18).

    positions ``(B, T, J, 3)`` world (cm), offsets ``(B, J, 3)`` -> (joints ``(B, T-1, J-1)``: the magnitude of
    the change of each non-root joint's root-relative position divided by H, root ``(B, T-1)``: the magnitude
    of the root's world displacement divided by L = ``root_scale(offsets, root_norm)``), both multiplied by
    ``per_second``.
    """
    h = height(offsets)[:, None, None]
    rel = positions[:, :, 1:, :] - positions[:, :, :1, :]
    dj = _norm(rel[:, 1:] - rel[:, :-1]) / h * per_second
    root = positions[:, :, 0, :]
    dr = _norm(root[:, 1:] - root[:, :-1]) / root_scale(offsets, root_norm)[:, None] * per_second
    return dj, dr


def _norm(v: torch.Tensor, eps: float = 1e-9) -> torch.Tensor:
    """Euclidean norm over the last dim with a finite gradient at zero."""
    return torch.sqrt((v * v).sum(-1) + eps) - math.sqrt(eps)


def height_loss(
    pos_a: torch.Tensor,
    offsets_a: torch.Tensor,
    pos_b: torch.Tensor,
    offsets_b: torch.Tensor,
    lambda_g: float = 5.0,
    per_second: float = 1.0,
    beta: float = 1.0,
    root_norm: str = "height",
) -> torch.Tensor:
    """L_h (Eq. 9-17): smooth-L1 between A's and B's height-normalised joint displacement magnitudes plus
    ``lambda_g`` times the same on the root (in L, ``root_norm``). pos ``(B, T, J, 3)`` world cm (same T),
    offsets ``(B, J, 3)``."""
    ja, ra = displacement_features(pos_a, offsets_a, per_second, root_norm)
    jb, rb = displacement_features(pos_b, offsets_b, per_second, root_norm)
    return F.smooth_l1_loss(jb, ja, beta=beta) + lambda_g * F.smooth_l1_loss(rb, ra, beta=beta)


def disc_features(
    positions: torch.Tensor, offsets: torch.Tensor, per_second: float = 1.0, root_norm: str = "height"
) -> torch.Tensor:
    """Discriminator input per frame ``(B, T-1, 43)``: joint displacements (21) and root displacement (1) as in
    ``displacement_features``, then the bone lengths in metres (21, the same every frame)."""
    dj, dr = displacement_features(positions, offsets, per_second, root_norm)
    bl = (bone_lengths(offsets) / 100.0)[:, None, :].expand(-1, dj.shape[1], -1)
    return torch.cat((dj, dr[..., None], bl), dim=-1)


# ------------------------------------------------------------------------------------------- adversarial


def lsgan_discriminator_loss(
    real_scores: torch.Tensor,
    fake_scores: torch.Tensor | None,
    fake_mask: torch.Tensor | None = None,
    real_label: float = 1.0,
) -> torch.Tensor:
    """Least-squares GAN discriminator loss ``0.5 (mean (D(real) - real_label)^2 + mean D(fake)^2)``.

    Scores ``(B, T)``; ``fake_mask`` ``(B_fake,)`` bool selects the fakes that count (None: all). With no
    fake counted, only the real term is used. ``real_label < 1`` is one-sided label smoothing.
    """
    loss = ((real_scores - real_label) ** 2).mean()
    if fake_scores is not None and fake_scores.numel() > 0:
        per = (fake_scores**2).mean(-1)
        if fake_mask is None:
            loss = loss + per.mean()
        else:
            m = fake_mask.to(per.dtype)
            loss = loss + (per * m).sum() / m.sum().clamp_min(1.0)
    return 0.5 * loss


def lsgan_generator_loss(fake_scores: torch.Tensor) -> torch.Tensor:
    """Per-sample LSGAN generator loss ``mean_t (D(fake) - 1)^2``: ``(B, T)`` -> ``(B,)``."""
    return ((fake_scores - 1.0) ** 2).mean(-1)


def adversarial_loss(adv: torch.Tensor, recon: torch.Tensor, same: torch.Tensor) -> torch.Tensor:
    """L_a (Eq. 21): per pair, the reconstruction loss when B = A, else the LSGAN generator loss; batch mean.

    adv ``(B,)`` (values where ``same`` is True are ignored), recon ``(B,)``, same ``(B,)`` bool.
    """
    return torch.where(same, recon, adv).mean()


# ------------------------------------------------------------------------------------- regulariser, heading


def quat_norm_loss(raw_quats: torch.Tensor) -> torch.Tensor:
    """L_r (Eq. 22): mean of ``(|q| - 1)^2`` over the raw (un-normalised) output quaternions ``(..., 4)``
    (or a list/tuple of such tensors: the mean of their losses)."""
    if isinstance(raw_quats, (list, tuple)):
        return sum(quat_norm_loss(q) for q in raw_quats) / len(raw_quats)
    return ((raw_quats.norm(dim=-1) - 1.0) ** 2).mean()


def yaw_difference(root_rot_a: torch.Tensor, root_rot_b: torch.Tensor) -> torch.Tensor:
    """Heading of B minus heading of A, wrapped to (-pi, pi]. ``(..., 4)`` root rotations -> ``(...)``."""
    return wrap_angle(qyaw(root_rot_b) - qyaw(root_rot_a))


def orientation_loss(root_rot_a: torch.Tensor, root_rot_b: torch.Tensor, beta: float = 1.0) -> torch.Tensor:
    """L_o (Eq. 23): smooth-L1 of the wrapped yaw difference of the root rotations ``(..., 4)`` (radians)."""
    d = yaw_difference(root_rot_a, root_rot_b)
    return F.smooth_l1_loss(d, torch.zeros_like(d), beta=beta)


# ---------------------------------------------------------------------------------------------- contacts

#: The contact loss terms ``contact_losses`` returns (config ``loss.weights`` keys).
CONTACT_TERMS = ("contact_velocity", "contact_height", "penetration")
#: The self-contact loss terms ``self_contact_losses`` returns (config ``loss.weights`` keys).
SELF_CONTACT_TERMS = ("self_penetration", "hand_contact")
#: Every weighted term of the generator loss, in the order the trainer logs them (config ``loss.weights`` keys).
LOSS_TERMS = ["cycle", "twist", "height", "adversarial", "quat_norm", "orientation", *CONTACT_TERMS,
              *SELF_CONTACT_TERMS]


def contact_losses(
    pos_a: torch.Tensor,
    offsets_a: torch.Tensor,
    pos_b: torch.Tensor,
    offsets_b: torch.Tensor,
    contacts: torch.Tensor,
    floor_a: torch.Tensor,
    per_second: float = 1.0,
) -> dict:
    """The three contact terms (module doc) -> ``{name: scalar}``.

    pos_a ``(B, T, J, 3)`` the source (cm), pos_b the output on offsets_b (same T), offsets ``(B, J, 3)``,
    contacts ``(B, T, 4)`` bool (the source's, for LeftFoot, LeftToeBase, RightFoot, RightToeBase), floor_a
    ``(B,)`` the source clip's floor y (cm). The target floor is ``floor_a * k`` with
    ``k = hip_height(B) / hip_height(A)``; speeds are central differences (one-sided at the window ends).
    """
    feet = list(FOOT_INDICES)
    k = (hip_height(offsets_b) / hip_height(offsets_a))[:, None, None]  # (B, 1, 1)
    h_b = height(offsets_b)[:, None, None]
    fa = pos_a[:, :, feet, :]
    fb = pos_b[:, :, feet, :]  # (B, T, 4, 3)
    floor_b = floor_a[:, None, None] * k
    # horizontal speed of the output's feet, central differences like metrics.joint_speed
    T = fb.shape[1]
    i = torch.arange(T, device=fb.device)
    lo, hi = (i - 1).clamp_min(0), (i + 1).clamp_max(T - 1)
    d = fb[:, hi][..., [0, 2]] - fb[:, lo][..., [0, 2]]
    steps = (hi - lo).clamp_min(1).to(fb.dtype)[None, :, None]
    speed = _norm(d) / steps * per_second / h_b  # (B, T, 4) heights/s
    m = contacts.to(fb.dtype)
    n = m.sum().clamp_min(1.0)
    vel = (speed * m).sum() / n
    above_a = fa[..., 1] - floor_a[:, None, None]
    above_b = fb[..., 1] - floor_b
    hgt = (_norm((above_b - above_a * k)[..., None]) / h_b * m).sum() / n
    depth = F.relu(-above_b) - k * F.relu(-above_a)  # cm below the target floor beyond the source's own, scaled
    pen = (F.relu(depth) / h_b).mean()
    return {"contact_velocity": vel, "contact_height": hgt, "penetration": pen}


# ------------------------------------------------------------------------------------------ self-contact

#: Squared length (cm^2) below which a segment counts as a point, and the relative squared sine below which two
#: segments count as parallel (the metric's rule, metrics.SEGMENT_EPS / PARALLEL_EPS).
_SEG_EPS = 1e-12


def segment_distance(p1: torch.Tensor, q1: torch.Tensor, p2: torch.Tensor, q2: torch.Tensor) -> torch.Tensor:
    """Distance between segments ``p1 q1`` and ``p2 q2``, points ``(..., 3)`` (broadcast) -> ``(...)``, same unit.

    ``metrics.segment_distance`` (Ericson 5.1.9, degenerate cases explicit) in torch: every division has a guarded
    denominator so that the branches ``torch.where`` does not take cannot put NaN into the gradient; the
    distance itself has a finite gradient at 0 (``_norm`` with eps 1e-12: 1e-6 below the exact distance)."""
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a = (d1 * d1).sum(-1)
    e = (d2 * d2).sum(-1)
    f = (d2 * r).sum(-1)
    c = (d1 * r).sum(-1)
    b = (d1 * d2).sum(-1)
    pa, pe = a <= _SEG_EPS, e <= _SEG_EPS
    a_s = torch.where(pa, torch.ones_like(a), a)
    e_s = torch.where(pe, torch.ones_like(e), e)
    denom = a * e - b * b
    general = denom > _SEG_EPS * a * e
    s = torch.where(general, ((b * f - c * e) / torch.where(general, denom, torch.ones_like(denom))).clamp(0, 1),
                    torch.zeros_like(a))
    t = (b * s + f) / e_s
    s = torch.where(t < 0, (-c / a_s).clamp(0, 1), torch.where(t > 1, ((b - c) / a_s).clamp(0, 1), s))
    t = t.clamp(0, 1)
    s_only, t_only = (-c / a_s).clamp(0, 1), (f / e_s).clamp(0, 1)
    s = torch.where(pe, s_only, s)
    t = torch.where(pe, torch.zeros_like(t), t)
    s = torch.where(pa, torch.zeros_like(s), s)
    t = torch.where(pa, torch.where(pe, torch.zeros_like(t), t_only), t)
    return _norm(r + d1 * s[..., None] - d2 * t[..., None], 1e-12)


_CAP_FROM = [JOINTS.index(c["from"]) for c in CAPSULES]
_CAP_TO = [JOINTS.index(c["to"]) for c in CAPSULES]
_CAP_TO_PARENT = [PARENTS[j] for j in _CAP_TO]
_CAP_EXTEND = [float(c["extend"]) for c in CAPSULES]
_CAP_RADIUS = [float(c["radius"]) for c in CAPSULES]


def capsule_segments(positions: torch.Tensor, h: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """The capsules' segments of world positions ``(B, T, J, 3)`` cm on a skeleton of height ``h`` ``(B,)`` cm ->
    (starts, ends) ``(B, T, C, 3)`` cm: ``from`` -> ``to`` moved on by ``extend * H`` along parent(to) -> to
    (``metrics.capsule_segments``)."""
    a = positions[..., _CAP_FROM, :]
    b = positions[..., _CAP_TO, :]
    d = b - positions[..., _CAP_TO_PARENT, :]
    ext = torch.tensor(_CAP_EXTEND, dtype=positions.dtype, device=positions.device)
    n = torch.sqrt((d * d).sum(-1, keepdim=True) + 1e-12)
    move = d / n * (ext[:, None] * h[:, None, None, None])  # zero where extend is 0
    return a, b + move


def capsule_overlap(starts: torch.Tensor, ends: torch.Tensor, h: torch.Tensor, pairs) -> torch.Tensor:
    """Signed surface gaps of capsule ``pairs`` (list of (i, k)) in heights: ``(d - r_i - r_k) / H``, segments
    ``(B, T, C, 3)`` cm, h ``(B,)`` cm -> ``(B, T, P)`` (negative: the capsules overlap by that much)."""
    i = [x for x, _ in pairs]
    k = [y for _, y in pairs]
    d = segment_distance(starts[..., i, :], ends[..., i, :], starts[..., k, :], ends[..., k, :])
    rad = torch.tensor(_CAP_RADIUS, dtype=d.dtype, device=d.device)
    return d / h[:, None, None] - (rad[i] + rad[k])


def self_contact_losses(pos_a: torch.Tensor, offsets_a: torch.Tensor, pos_b: torch.Tensor,
                        offsets_b: torch.Tensor) -> dict:
    """The two self-contact terms (module doc) -> ``{"self_penetration", "hand_contact"}`` scalars.

    pos_a ``(B, T, J, 3)`` the source's world positions (cm; no gradient is taken through it), pos_b the output
    on offsets_b (same T), offsets ``(B, J, 3)`` cm."""
    h_a, h_b = height(offsets_a), height(offsets_b)
    with torch.no_grad():
        sa, ea = capsule_segments(pos_a.detach(), h_a)
        over_a = F.relu(-capsule_overlap(sa, ea, h_a, PENETRATION_PAIRS))  # (B, T, P) heights of A
        gap_a = capsule_overlap(sa, ea, h_a, HAND_CONTACT_PAIRS)  # heights of A
        mask = (gap_a < HAND_CONTACT).to(pos_b.dtype)
        gap_a_hip = gap_a * (h_a / hip_height(offsets_a))[:, None, None]
    sb, eb = capsule_segments(pos_b, h_b)
    over_b = F.relu(-capsule_overlap(sb, eb, h_b, PENETRATION_PAIRS))
    pen = F.relu(over_b - over_a).sum(-1).mean()
    gap_b_hip = capsule_overlap(sb, eb, h_b, HAND_CONTACT_PAIRS) * (h_b / hip_height(offsets_b))[:, None, None]
    hand = (_norm((gap_b_hip - gap_a_hip)[..., None], 1e-12) * mask).sum() / mask.sum().clamp_min(1.0)
    return {"self_penetration": pen, "hand_contact": hand}
