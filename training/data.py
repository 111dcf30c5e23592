"""Training data: prepared canonical clips -> random windows with source and target skeletons.

Prepared files (docs/ARCHITECTURE.md): ``<dir>/<clip>.npz`` with ``rotations (F, 22, 4)`` (w >= 0), ``root
(F, 3)`` cm, ``offsets (22, 3)`` cm (root row 0), ``fps``, ``source`` (file name). Clips whose fps differs from
the config's are resampled on load (slerp rotations, linear root).

``data.subfolders`` (optional, default none): folders under the data folder whose ``*.npz`` are loaded too
(``load_data_clips``; ``python -m training prepare`` writes every ASF/AMC clip to ``asfamc/``, so that its names
never meet a BVH clip's, e.g. CMU 01_01 in both formats, and the configs without it train on what they did).
``data.include`` (optional): glob patterns (``fnmatch``, e.g. ``"131_*.bvh"``) of the source names to train and
validate on; clips that match none are not used (the CMU-only model uses it). Each clip carries the source's
foot contacts ``(F, 4)`` (``metrics.foot_contacts``, the evaluation's definition) and its floor (cm, the
evaluation's floor, ``metrics.floor_height``), for the contact losses.

Split (config ``data.split``, by source file name, case-insensitive, with or without directory; a name with
``*``, ``?`` or ``[`` is a glob pattern):
- ``val_tail``: ``{name: fraction}`` -> the last ``fraction`` of that clip's frames are validation (unseen
  motion), the rest training;
- ``val_whole``: names whose whole clip is validation (unseen motion);
- ``unseen_skeleton``: names kept out of training entirely; their skeletons are validation targets (unseen
  skeletons) and their motion is validation motion;
- everything else is training.

One item (``sample_batch``) is a window of ``window`` output frames with ``pad_left``/``pad_right`` frames of
real context around it (edge-padded with the segment's first/last frame where the segment ends), so the
generator's valid convolutions return exactly ``window`` frames. Augmentation (training):
- random rotation of the whole segment about +Y through its origin (``random_yaw``);
- mirror image across the body's sagittal plane with probability ``mirror_prob`` (default 0; training/mirror.py:
  joints swapped left/right, local rotations reflected, root x negated, the source skeleton mirrored and the
  foot contact columns swapped), so that the data has no side the network could prefer; a target skeleton of
  another clip is mirrored with the same probability, independently;
- random global scale of the source skeleton and its root trajectory, uniform in ``scale_range`` (p scales
  with it; r is in heights and does not change);
- target B: with probability ``same_prob`` B = A (the same scaled skeleton); otherwise the skeleton of a
  random training clip, with probability ``proportion.prob`` given per-bone proportion changes (log-uniform
  factor per bone group in ``proportion.range``, the same left and right) and its own global scale in
  ``scale_range``.
Validation targets: B = A, the unseen skeletons (global scale 1), and proportion changes outside the training
range (log-uniform in ``val_proportion_range`` minus ``proportion.range``).
"""

from __future__ import annotations

import fnmatch
import glob
import math
import os
from dataclasses import dataclass, field

import numpy as np
import torch

from .contract import JOINTS, PARENTS
from .geometry.fk import forward_kinematics_np
from .geometry.height import height_np
from .geometry.quaternion import qmul_np, qnormalize_np, standardize_quaternion_np
from .metrics import floor_height, foot_contacts
from .mirror import mirror_contacts, mirror_motion, mirror_offsets, mirror_points
from .resample import resample_clip

__all__ = [
    "PROPORTION_GROUPS",
    "DEFAULT_DATA_CONFIG",
    "Clip",
    "Segment",
    "load_clips",
    "load_data_clips",
    "split_clips",
    "proportion_change",
    "MotionDataset",
    "clip_contacts",
]

# Bone groups whose lengths change together (the offset of each named joint from its parent is scaled).
PROPORTION_GROUPS: dict[str, list[str]] = {
    "spine": ["Spine", "Spine1", "Spine2"],
    "neck": ["Neck"],
    "head": ["Head"],
    "hip_width": ["LeftUpLeg", "RightUpLeg"],
    "thigh": ["LeftLeg", "RightLeg"],
    "shin": ["LeftFoot", "RightFoot"],
    "foot": ["LeftToeBase", "RightToeBase"],
    "clavicle": ["LeftShoulder", "RightShoulder"],
    "shoulder": ["LeftArm", "RightArm"],
    "upper_arm": ["LeftForeArm", "RightForeArm"],
    "forearm": ["LeftHand", "RightHand"],
}

DEFAULT_DATA_CONFIG: dict = {
    "window": 81,
    "same_prob": 0.5,
    "scale_range": [0.5, 1.5],
    "random_yaw": True,
    "mirror_prob": 0.0,
    "proportion": {"enabled": True, "prob": 0.8, "range": [0.8, 1.25]},
    "val_proportion_range": [0.6, 1.6],
    "split": {
        "val_tail": {"test.bvh": 0.2, "test2.bvh": 0.2},
        "val_whole": ["01_03.bvh"],
        "unseen_skeleton": ["test3.bvh"],
    },
    "val_items": 64,
}


def _merged(cfg: dict | None) -> dict:
    out = {k: (dict(v) if isinstance(v, dict) else v) for k, v in DEFAULT_DATA_CONFIG.items()}
    for k, v in (cfg or {}).items():
        if isinstance(v, dict) and isinstance(out.get(k), dict) and k != "split":
            out[k] = {**out[k], **v}
        else:
            out[k] = v
    return out


@dataclass
class Clip:
    """A prepared clip at the training frame rate (lengths in cm), with the source's foot contacts and floor."""

    name: str  # npz stem
    source: str  # source file name
    rotations: np.ndarray  # (F, 22, 4) float32
    root: np.ndarray  # (F, 3) float32 cm
    offsets: np.ndarray  # (22, 3) float32 cm
    fps: float
    contacts: np.ndarray = field(default=None)  # (F, 4) bool, foot contacts of the clip (metrics.foot_contacts)
    floor: float = 0.0  # cm, the clip's floor y (clip_floor)

    def __post_init__(self):
        if self.contacts is None:
            self.contacts, self.floor = clip_contacts(self.rotations, self.root, self.offsets, self.fps)

    @property
    def frames(self) -> int:
        """F, the clip's frame count."""
        return int(self.rotations.shape[0])


def clip_contacts(rotations: np.ndarray, root: np.ndarray, offsets: np.ndarray, fps: float) -> tuple[np.ndarray, float]:
    """The evaluation's foot contacts and floor of a clip: rotations ``(F, 22, 4)``, root ``(F, 3)`` cm, offsets
    ``(22, 3)`` cm -> (contacts ``(F, 4)`` bool, ``metrics.foot_contacts`` with H of the clip's skeleton; floor
    cm, ``metrics.floor_height``, the source floor of the contact metrics). FK in float64."""
    pos = forward_kinematics_np(PARENTS, offsets, rotations, root)[0]
    contacts = foot_contacts(pos, fps, height_np(offsets))
    return np.asarray(contacts, bool), floor_height(pos)


@dataclass
class Segment:
    """Frames ``[start, end)`` of a clip with the role the split gives them."""

    clip: Clip
    start: int
    end: int  # exclusive
    role: str = "train"  # train | val_motion | unseen_skeleton

    @property
    def frames(self) -> int:
        """The segment's frame count."""
        return self.end - self.start


# --------------------------------------------------------------------------------------------------- loading


def load_clips(data_dir: str, fps: float | None = 30.0) -> list[Clip]:
    """All ``*.npz`` in ``data_dir`` (sorted by name) as Clips: resampled to ``fps`` (None: keep), rotations
    ``(F, 22, 4)`` normalised with w >= 0, root ``(F, 3)`` cm, offsets ``(22, 3)`` cm with the root row zeroed."""
    paths = sorted(glob.glob(os.path.join(data_dir, "*.npz")))
    clips = []
    for p in paths:
        with np.load(p, allow_pickle=False) as z:
            rot = np.asarray(z["rotations"], np.float32)
            root = np.asarray(z["root"], np.float32)
            off = np.asarray(z["offsets"], np.float32).copy()
            clip_fps = float(z["fps"]) if "fps" in z else float(fps or 30.0)
            source = str(z["source"]) if "source" in z else os.path.basename(p)[:-4] + ".bvh"
        if rot.ndim != 3 or rot.shape[1:] != (len(JOINTS), 4):
            raise ValueError(f"{p}: rotations must be [F, {len(JOINTS)}, 4], got {rot.shape}")
        if fps is not None and abs(clip_fps - fps) > 1e-3 * fps:
            rot, root = (a.astype(np.float32) for a in resample_clip(rot, root, clip_fps, fps))
            clip_fps = float(fps)
        rot = standardize_quaternion_np(qnormalize_np(rot)).astype(np.float32)
        off[0] = 0.0
        clips.append(Clip(os.path.basename(p)[:-4], source, rot, root.astype(np.float32), off, clip_fps))
    return clips


def load_data_clips(data_dir: str, data_config: dict | None, fps: float | None = 30.0) -> list[Clip]:
    """The clips a data config trains and validates on before ``include`` and the split: ``load_clips(data_dir)``
    and, for each name in ``data.subfolders``, ``load_clips(data_dir / name)`` with the clip names prefixed
    ``name/``. Raises FileNotFoundError naming a subfolder that does not exist or holds no clips."""
    clips = load_clips(data_dir, fps)
    for sub in (data_config or {}).get("subfolders") or []:
        d = os.path.join(data_dir, str(sub))
        extra = load_clips(d, fps) if os.path.isdir(d) else []
        if not extra:
            raise FileNotFoundError(f"data.subfolders: {d} has no prepared clips (*.npz); `python -m training prepare` "
                                    "writes the ASF/AMC clips of the mirror (../shared/data/cmu-asfamc) to asfamc/")
        for c in extra:
            c.name = f"{sub}/{c.name}"
        clips += extra
    return clips


def _key(name: str) -> str:
    return os.path.basename(str(name)).strip().lower()


def _is_glob(name: str) -> bool:
    return any(ch in name for ch in "*?[")


def _matches(clip: Clip, names) -> bool:
    keys = {_key(n) for n in names}
    src = _key(clip.source)
    for k in keys:
        # a glob with an extension ("*.amc") names source files only: its stem ("*") would match every clip name
        if _is_glob(k) and (fnmatch.fnmatchcase(src, k) or (
                not os.path.splitext(k)[1] and fnmatch.fnmatchcase(_key(clip.name), k))):
            return True
    keys = {k for k in keys if not _is_glob(k)}
    keys_stem = {os.path.splitext(k)[0] for k in keys}
    return src in keys or os.path.splitext(src)[0] in keys_stem or _key(clip.name) in keys_stem


def split_clips(clips: list[Clip], split: dict) -> dict[str, list[Segment]]:
    """-> ``{"train": [...], "val": [...], "unseen_skeleton": [...]}`` of segments (see the module doc)."""
    tail = {_key(k): float(v) for k, v in (split.get("val_tail") or {}).items()}
    whole = list(split.get("val_whole") or [])
    unseen = list(split.get("unseen_skeleton") or [])
    out: dict[str, list[Segment]] = {"train": [], "val": [], "unseen_skeleton": []}
    for c in clips:
        if _matches(c, unseen):
            out["unseen_skeleton"].append(Segment(c, 0, c.frames, "unseen_skeleton"))
            continue
        if _matches(c, whole):
            out["val"].append(Segment(c, 0, c.frames, "val_motion"))
            continue
        frac = next((f for k, f in tail.items() if _matches(c, [k])), 0.0)
        if frac > 0:
            cut = int(round(c.frames * (1.0 - frac)))
            cut = min(max(cut, 1), c.frames)
            out["train"].append(Segment(c, 0, cut, "train"))
            if cut < c.frames:
                out["val"].append(Segment(c, cut, c.frames, "val_motion"))
        else:
            out["train"].append(Segment(c, 0, c.frames, "train"))
    return out


# ---------------------------------------------------------------------------------------------- skeletons


def _group_indices() -> dict[str, list[int]]:
    return {g: [JOINTS.index(n) for n in names] for g, names in PROPORTION_GROUPS.items()}


_GROUPS = _group_indices()


def _loguniform(rng: np.random.Generator, lo: float, hi: float, size=None):
    return np.exp(rng.uniform(math.log(lo), math.log(hi), size))


def proportion_change(
    offsets: np.ndarray, rng: np.random.Generator, lo: float = 0.8, hi: float = 1.25, exclude=None
) -> np.ndarray:
    """Scale each bone group of ``PROPORTION_GROUPS`` by its own factor (log-uniform in [lo, hi]; with
    ``exclude=(a, b)`` the factor is drawn from [lo, a] U [b, hi] instead, for out-of-range validation targets).
    offsets ``(22, 3)`` -> ``(22, 3)``."""
    off = np.array(offsets, dtype=np.float32, copy=True)
    for idx in _GROUPS.values():
        if exclude is None:
            f = _loguniform(rng, lo, hi)
        else:
            a, b = exclude
            wa, wb = math.log(a / lo), math.log(hi / b)
            f = _loguniform(rng, lo, a) if rng.uniform() * (wa + wb) < wa else _loguniform(rng, b, hi)
        off[idx] *= np.float32(f)
    return off


# ------------------------------------------------------------------------------------------------- dataset


def _yaw_quat(a: float) -> np.ndarray:
    return np.array([math.cos(a / 2), 0.0, math.sin(a / 2), 0.0], np.float32)


class MotionDataset:
    """Windows of prepared clips with source/target skeletons.

    ``MotionDataset(data_dir, data_config, pad_left, pad_right, fps=30, split="train")`` with the generator's
    ``pad_left``/``pad_right`` (its receptive field; required); ``clips`` may
    be given instead of ``data_dir``. ``split`` is "train" (training segments, augmentation on) or "val"
    (validation motion + unseen-skeleton motion, no yaw/scale augmentation; targets as in the module doc).
    ``sample_batch(batch_size, rng)`` -> dict of torch tensors:
      ``rotations (B, L, 22, 4)``, ``root (B, L, 3)`` (cm), ``origin (B, 3)`` (x0, 0, z0),
      ``offsets_a (B, 22, 3)``, ``offsets_b (B, 22, 3)``, ``contacts (B, L, 4)`` bool (the source's foot
      contacts), ``floor (B,)`` (cm, the source clip's floor, scaled with it), ``same (B,)`` bool, with
      ``L = pad_left + window + pad_right``; the window's output frames are ``[pad_left, pad_left + window)``.
    """

    def __init__(
        self,
        data_dir: str | None = None,
        data_config: dict | None = None,
        pad_left: int | None = None,
        pad_right: int | None = None,
        fps: float = 30.0,
        split: str = "train",
        clips: list[Clip] | None = None,
    ):
        self.cfg = _merged(data_config)
        self.window = int(self.cfg["window"])
        self.mirror_prob = float(self.cfg.get("mirror_prob", 0.0) or 0.0)
        if not 0.0 <= self.mirror_prob <= 1.0:
            raise ValueError(f"data.mirror_prob must be in [0, 1], got {self.cfg.get('mirror_prob')!r}")
        if pad_left is None or pad_right is None:
            raise TypeError("MotionDataset: pad_left and pad_right are required (the generator's pad_left, pad_right)")
        self.pad_left, self.pad_right = int(pad_left), int(pad_right)
        self.fps = float(fps)
        if clips is None:
            if data_dir is None:
                raise ValueError("data_dir or clips required")
            clips = load_data_clips(data_dir, self.cfg, fps)
        if not clips:
            raise FileNotFoundError(f"no prepared clips (*.npz) in {data_dir}")
        include = self.cfg.get("include")
        if include:
            kept = [c for c in clips if _matches(c, include)]
            if not kept:
                raise ValueError(f"data.include {include} matches none of the {len(clips)} clips in {data_dir}")
            clips = kept
        self.clips = clips
        self.splits = split_clips(clips, self.cfg["split"])
        self.split = split
        if split == "train":
            self.segments = self.splits["train"]
        elif split == "val":
            self.segments = self.splits["val"] + self.splits["unseen_skeleton"]
        else:
            raise ValueError(split)
        if split == "train" and not self.segments:
            raise ValueError("no training segments: every clip is held out by the split config")
        # target skeleton pool: one entry per distinct training skeleton
        self.train_skeletons = _distinct([s.clip.offsets for s in self.splits["train"]])
        self.unseen_skeletons = _distinct([s.clip.offsets for s in self.splits["unseen_skeleton"]])
        w = np.array([max(s.frames, 1) for s in self.segments], np.float64)
        self.weights = w / w.sum() if len(w) else w

    @property
    def length(self) -> int:
        """L, the frames of one item: ``pad_left + window + pad_right``."""
        return self.pad_left + self.window + self.pad_right

    def __len__(self) -> int:
        return int(sum(s.frames for s in self.segments))

    def describe(self) -> dict:
        """The split for split.json: per split the segments as ``source[start:end]``, and the skeleton counts."""
        return {
            k: [f"{s.clip.source}[{s.start}:{s.end}]" for s in v] for k, v in self.splits.items()
        } | {"train_skeletons": len(self.train_skeletons), "unseen_skeletons": len(self.unseen_skeletons)}

    # ------------------------------------------------------------------------------------------ one item
    def _window(self, seg: Segment, rng: np.random.Generator):
        n = seg.frames
        start = int(rng.integers(0, max(n - self.window, 0) + 1))
        idx = np.arange(start - self.pad_left, start + self.window + self.pad_right)
        idx = np.clip(idx, 0, n - 1) + seg.start
        rot = seg.clip.rotations[idx].astype(np.float32)
        root = seg.clip.root[idx].astype(np.float32)
        origin = seg.clip.root[seg.start].astype(np.float32).copy()
        origin[1] = 0.0
        return rot, root, origin, seg.clip.contacts[idx]

    def _target(self, off_a: np.ndarray, rng: np.random.Generator, train: bool):
        cfg = self.cfg
        if rng.uniform() < float(cfg["same_prob"]):
            return off_a.copy(), True
        lo_s, hi_s = cfg["scale_range"]
        prop = cfg["proportion"]
        if train:
            base = self.train_skeletons[int(rng.integers(len(self.train_skeletons)))]
            off = base.copy()
            if prop.get("enabled", True) and rng.uniform() < float(prop.get("prob", 1.0)):
                off = proportion_change(off, rng, *prop["range"])
            if self.mirror_prob > 0 and rng.uniform() < self.mirror_prob:
                off = mirror_offsets(off)
            return off * np.float32(rng.uniform(lo_s, hi_s)), False
        # validation: unseen skeleton if any (half of the time), else out-of-range proportions
        if self.unseen_skeletons and rng.uniform() < 0.5:
            return self.unseen_skeletons[int(rng.integers(len(self.unseen_skeletons)))].copy(), False
        base = self.train_skeletons[int(rng.integers(len(self.train_skeletons)))] if self.train_skeletons else off_a
        lo, hi = cfg["val_proportion_range"]
        return proportion_change(base, rng, lo, hi, exclude=tuple(prop["range"])), False

    def sample_item(self, rng: np.random.Generator) -> dict:
        """One item as numpy arrays, the keys and shapes of ``sample_batch`` without the batch axis."""
        train = self.split == "train"
        seg = self.segments[int(rng.choice(len(self.segments), p=self.weights))]
        rot, root, origin, contacts = self._window(seg, rng)
        off_a = seg.clip.offsets.astype(np.float32).copy()
        floor = np.float32(seg.clip.floor)
        # no draw at mirror_prob 0, so older configs sample exactly the batches they did
        if train and self.mirror_prob > 0 and rng.uniform() < self.mirror_prob:
            rot, root, off_a = mirror_motion(rot, root, off_a)
            origin, contacts = mirror_points(origin), mirror_contacts(contacts)
        if train and self.cfg.get("random_yaw", True):
            a = float(rng.uniform(-math.pi, math.pi))
            qy = _yaw_quat(a)
            rot = rot.copy()
            rot[:, 0] = standardize_quaternion_np(qmul_np(qy[None], rot[:, 0]))
            c, s = math.cos(a), math.sin(a)
            d = root - origin
            root = np.stack((origin[0] + c * d[:, 0] + s * d[:, 2], root[:, 1], origin[2] - s * d[:, 0] + c * d[:, 2]), -1)
        if train:
            lo_s, hi_s = self.cfg["scale_range"]
            sa = np.float32(rng.uniform(lo_s, hi_s))
            off_a *= sa
            root = root * sa
            origin = origin * sa
            floor = floor * sa
        off_b, same = self._target(off_a, rng, train)
        off_b[0] = 0.0
        return {
            "rotations": rot.astype(np.float32),
            "root": root.astype(np.float32),
            "origin": origin.astype(np.float32),
            "offsets_a": off_a.astype(np.float32),
            "offsets_b": off_b.astype(np.float32),
            "contacts": np.asarray(contacts, bool),
            "floor": np.float32(floor),
            "same": bool(same),
        }

    def sample_batch(self, batch_size: int, rng: np.random.Generator) -> dict:
        """``batch_size`` items stacked into torch tensors (the class doc lists the keys and shapes)."""
        items = [self.sample_item(rng) for _ in range(batch_size)]
        out = {k: torch.from_numpy(np.stack([it[k] for it in items])) for k in items[0] if k != "same"}
        out["same"] = torch.tensor([it["same"] for it in items], dtype=torch.bool)
        return out

    def fixed_batches(self, n_items: int, batch_size: int, seed: int) -> list[dict]:
        """Deterministic batches (validation): ``n_items`` items from ``seed``."""
        if not self.segments:
            return []
        rng = np.random.default_rng(seed)
        batches, left = [], n_items
        while left > 0:
            b = min(batch_size, left)
            batches.append(self.sample_batch(b, rng))
            left -= b
        return batches


def _distinct(offsets_list) -> list[np.ndarray]:
    out: list[np.ndarray] = []
    for o in offsets_list:
        if not any(o.shape == u.shape and np.allclose(o, u, atol=1e-4) for u in out):
            out.append(np.asarray(o, np.float32).copy())
    return out
