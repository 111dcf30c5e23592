"""An independent numpy BVH reader: BVH text -> hierarchy, raw channel values, and each joint's local rotations
and translations per frame (``local_transforms``). Forward kinematics is training/geometry/fk.py's.

This module does not share code with the TypeScript reader on purpose: `prepare` uses it to check the
canonical clip file the TypeScript canonicaliser writes against the BVH file itself (docs/ARCHITECTURE.md,
"The canonical clip file").

Conventions (docs/ARCHITECTURE.md; quaternions as training/geometry/quaternion.py):
- a joint's rotation is the product of its rotation channels in file order: `Zrotation Yrotation
  Xrotation` means R = Rz * Ry * Rx; angles in degrees; any order and any subset of the channels;
- a joint's translation from its parent (the root's: its world position) is its OFFSET; position channels
  replace the OFFSET component by component ("absolute", a channel that is absent keeps the OFFSET value) or are
  added to it ("relative"). `position_channels="auto"` (the default, as src/bvh/units.ts
  `positionChannelsRelative`) decides per joint: relative exactly when the frame-0 channel values are strictly
  closer to zero than to the OFFSET (squared distance over the channelled components); a zero OFFSET is a tie
  and reads as absolute. (LAFAN1's root OFFSET is its first frame's position: absolute; the FreeMoCap/Rigify
  test3.bvh root writes channels about zero next to a 0.718 m OFFSET: relative.)
- frame lines after the `Frames:` count are ignored (with a warning in `Bvh.warnings`), as the TypeScript reader.

Lengths are multiplied by `scale` while reading (e.g. 100 for metres -> cm), so everything after reading is in
the caller's units.
"""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import numpy as np

from .geometry.quaternion import qfrom_euler_np

__all__ = [
    "BvhError",
    "Bvh",
    "parse_bvh",
    "read_bvh",
    "local_transforms",
    "position_channels_relative",
    "descendants",
    "UNIT_SCALES",
]

#: Length of one unit in centimetres.
UNIT_SCALES = {"cm": 1.0, "m": 100.0, "mm": 0.1, "inch": 2.54, "cmu": 2.54 / 0.45}


class BvhError(ValueError):
    """A malformed BVH file. `line` is the 1-based line number when known."""

    def __init__(self, message: str, line: int | None = None, file_name: str | None = None):
        where = ""
        if file_name:
            where += f"{file_name}"
        if line is not None:
            where += f":{line}" if where else f"line {line}"
        super().__init__(f"{where}: {message}" if where else message)
        self.line = line
        self.file_name = file_name


@dataclasses.dataclass
class Bvh:
    """A parsed BVH file (lengths already multiplied by the reader's scale)."""

    names: list[str]
    parents: np.ndarray  # (J,) int, -1 for the root, parents[j] < j
    offsets: np.ndarray  # (J, 3) float64
    channels: list[list[str]]  # per joint, e.g. ["Xposition", ..., "Zrotation"]
    end_sites: list[np.ndarray | None]  # first End Site offset per joint (scaled) or None
    frame_time: float
    motion: np.ndarray  # (F, C) float64 raw channel values (positions scaled, angles in degrees)
    channel_start: np.ndarray  # (J,) index of the joint's first channel in a motion row
    scale: float = 1.0
    file_name: str | None = None
    warnings: list[str] = dataclasses.field(default_factory=list)

    @property
    def frame_count(self) -> int:
        """F, the number of frames read (the `Frames:` count)."""
        return int(self.motion.shape[0])

    @property
    def joint_count(self) -> int:
        """J, the number of joints (End Sites are not joints)."""
        return len(self.names)

    @property
    def fps(self) -> float:
        """Frames per second, 1 / `Frame Time` (0 when the frame time is not positive)."""
        return 1.0 / self.frame_time if self.frame_time > 0 else 0.0

    def index(self, name: str) -> int:
        """The index of the joint called ``name`` (ValueError when there is none)."""
        return self.names.index(name)


_TOKEN = re.compile(r"\S+")
_POS = {"Xposition": 0, "Yposition": 1, "Zposition": 2}
_ROT = {"Xrotation": 0, "Yrotation": 1, "Zrotation": 2}


def _tokens(text: str):
    for lineno, line in enumerate(text.splitlines(), start=1):
        for m in _TOKEN.finditer(line):
            yield m.group(0), lineno


def parse_bvh(text: str, scale: float = 1.0, file_name: str | None = None) -> Bvh:
    """Parse BVH text. `scale` multiplies every length (offsets, End Sites and position channels), e.g. 100 for
    metres -> cm; angles stay in degrees. BvhError (with the line) on a malformed file."""
    toks = list(_tokens(text))
    n = len(toks)
    i = 0

    def err(msg: str, at: int | None = None):
        k = i if at is None else at
        line = toks[min(k, n - 1)][1] if n else None
        raise BvhError(msg, line, file_name)

    def take() -> str:
        nonlocal i
        if i >= n:
            err("unexpected end of file")
        t = toks[i][0]
        i += 1
        return t

    def expect(word: str):
        t = take()
        if t.upper() != word.upper():
            err(f"expected '{word}', found '{t}'", i - 1)

    def number() -> float:
        t = take()
        try:
            return float(t)
        except ValueError:
            err(f"expected a number, found '{t}'", i - 1)

    names: list[str] = []
    parents: list[int] = []
    offsets: list[list[float]] = []
    channels: list[list[str]] = []
    end_sites: list[np.ndarray | None] = []

    expect("HIERARCHY")
    t = take()
    if t.upper() != "ROOT":
        err(f"expected 'ROOT', found '{t}'", i - 1)

    def read_joint(parent: int):
        nonlocal i
        # name may contain spaces (e.g. "Bip01 Pelvis"): everything up to '{' on the same line
        start_line = toks[i][1] if i < n else None
        parts = []
        while i < n and toks[i][0] != "{":
            if toks[i][1] != start_line:
                err("expected '{' after the joint name")
            parts.append(toks[i][0])
            i += 1
        if not parts:
            err("a joint without a name")
        name = " ".join(parts)
        expect("{")
        j = len(names)
        names.append(name)
        parents.append(parent)
        offsets.append([0.0, 0.0, 0.0])
        channels.append([])
        end_sites.append(None)
        seen_offset = False
        while True:
            t = take()
            tu = t.upper()
            if tu == "OFFSET":
                offsets[j] = [number() * scale, number() * scale, number() * scale]
                seen_offset = True
            elif tu == "CHANNELS":
                cnt_tok = take()
                try:
                    cnt = int(cnt_tok)
                except ValueError:
                    err(f"expected a channel count, found '{cnt_tok}'", i - 1)
                chans = []
                for _ in range(cnt):
                    c = take()
                    cn = c[0].upper() + c[1:].lower()
                    if cn not in _POS and cn not in _ROT:
                        err(f"unknown channel '{c}'", i - 1)
                    chans.append(cn)
                channels[j] = chans
            elif tu == "JOINT":
                read_joint(j)
            elif tu == "END":
                t2 = take()
                if t2.upper() != "SITE":
                    err(f"expected 'Site' after 'End', found '{t2}'", i - 1)
                expect("{")
                off = None
                while True:
                    t3 = take()
                    if t3 == "}":
                        break
                    if t3.upper() == "OFFSET":
                        off = np.array([number(), number(), number()], dtype=np.float64) * scale
                    else:
                        err(f"unexpected '{t3}' in End Site", i - 1)
                if end_sites[j] is None and off is not None:
                    end_sites[j] = off
            elif t == "}":
                break
            else:
                err(f"unexpected '{t}' in joint '{name}'", i - 1)
        if not seen_offset:
            err(f"joint '{name}' has no OFFSET")

    read_joint(-1)
    expect("MOTION")
    t = take()
    if t.upper() == "FRAMES:":
        frames_tok = take()
    elif t.upper() == "FRAMES" and i < n and toks[i][0] == ":":
        i += 1
        frames_tok = take()
    else:
        err(f"expected 'Frames:', found '{t}'", i - 1)
    try:
        frame_count = int(frames_tok)
    except ValueError:
        err(f"expected a frame count, found '{frames_tok}'", i - 1)
    t1 = take()
    t2 = take()
    if t1.upper() != "FRAME" or t2.upper() != "TIME:":
        err("expected 'Frame Time:'", i - 2)
    frame_time = number()
    nch = sum(len(c) for c in channels)
    rest = [tok for tok, _ in toks[i:]]
    try:
        values = np.array(rest, dtype=np.float64)
    except ValueError:
        bad = next(k for k, tok in enumerate(rest) if not _is_float(tok))
        i += bad
        err(f"expected a number in the motion data, found '{rest[bad]}'")
    need = frame_count * nch
    warnings: list[str] = []
    if values.size < need:
        err(f"the motion has {values.size} numbers, {frame_count} frames x {nch} channels need {need}")
    if values.size > need:
        extra = values.size - need
        if nch == 0 or extra % nch:
            err(f"the motion has {extra} numbers more than {frame_count} frames x {nch} channels")
        warnings.append(f"{extra // nch} frame(s) after the {frame_count} declared by 'Frames:' were ignored")
        values = values[:need]
    motion = values.reshape(frame_count, nch) if nch else np.zeros((frame_count, 0))
    starts = np.cumsum([0] + [len(c) for c in channels])[:-1].astype(np.int64)
    motion = motion.copy()
    for j, chans in enumerate(channels):
        for k, c in enumerate(chans):
            if c in _POS:
                motion[:, starts[j] + k] *= scale
    return Bvh(
        names=names,
        parents=np.array(parents, dtype=np.int64),
        offsets=np.array(offsets, dtype=np.float64).reshape(-1, 3),
        channels=channels,
        end_sites=end_sites,
        frame_time=float(frame_time),
        motion=motion,
        channel_start=starts,
        scale=float(scale),
        file_name=file_name,
        warnings=warnings,
    )


def _is_float(s: str) -> bool:
    try:
        float(s)
        return True
    except ValueError:
        return False


def read_bvh(path: str | Path, scale: float = 1.0) -> Bvh:
    """Read a BVH file; `scale` multiplies every length (e.g. UNIT_SCALES['m'] = 100 for metres -> cm)."""
    p = Path(path)
    text = p.read_text(encoding="utf-8", errors="replace")
    return parse_bvh(text, scale=scale, file_name=p.name)


def position_channels_relative(bvh: Bvh, j: int, mode: str = "auto") -> bool:
    """Whether joint j's position channels are added to its OFFSET (see the module doc); ``mode`` "auto" decides
    from frame 0, "absolute" / "relative" force the answer (False for a joint without position channels)."""
    if mode not in ("auto", "absolute", "relative"):
        raise ValueError(f"position_channels must be auto, absolute or relative, not {mode!r}")
    s = int(bvh.channel_start[j])
    to_off = to_zero = 0.0
    anyp = False
    for k, c in enumerate(bvh.channels[j]):
        if c not in _POS:
            continue
        anyp = True
        v = float(bvh.motion[0, s + k]) if bvh.frame_count else 0.0
        o = float(bvh.offsets[j, _POS[c]])
        to_off += (v - o) ** 2
        to_zero += v * v
    if not anyp or mode == "absolute":
        return False
    if mode == "relative":
        return True
    return to_zero < to_off


def local_transforms(bvh: Bvh, position_channels: str = "auto") -> tuple[np.ndarray, np.ndarray]:
    """Per-frame local rotations ``(F, J, 4)`` (unit, w x y z) and translations ``(F, J, 3)`` (the reader's units)
    of every file joint, float64.

    The root's translation is its world position. `position_channels`: "auto" | "absolute" | "relative".
    """
    F, J = bvh.frame_count, bvh.joint_count
    rots = np.zeros((F, J, 4))
    rots[..., 0] = 1.0
    trans = np.broadcast_to(bvh.offsets, (F, J, 3)).copy()
    for j, chans in enumerate(bvh.channels):
        s = int(bvh.channel_start[j])
        rel = position_channels_relative(bvh, j, position_channels)
        order = ""
        cols = []
        for k, c in enumerate(chans):
            if c in _POS:
                a = _POS[c]
                trans[:, j, a] = bvh.motion[:, s + k] + (bvh.offsets[j, a] if rel else 0.0)
            else:
                order += c[0]
                cols.append(s + k)
        if order:
            rots[:, j] = qfrom_euler_np(order, bvh.motion[:, cols])
    return rots, trans


def descendants(parents, j: int, include_self: bool = True) -> set[int]:
    """Indices of joint j's descendants, given ``parents`` ``(J,)`` with parents[k] < k (and j itself unless
    ``include_self`` is False)."""
    out = {j}
    for k, p in enumerate(parents):
        if p in out and k != j:
            out.add(k)
    if not include_self:
        out.discard(j)
    return out
